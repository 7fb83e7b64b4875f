//! `visibility_mismatch`: how often a GPU technique's hard shadow is on the wrong side of the
//! reference's, per light and per scene (issue 17's measure for planar shadows and shadow
//! volumes, printed by `example_game compare` as `visibility_mismatch=F`).
//!
//! Consumes a world (after the plugin's schedule ran, with a camera and its `ViewportSize`), a
//! renderer in the render mode to measure, and a way to run the schedule again; produces, for
//! every light with enabled `ShadowSettings`, the GPU's per-pixel V_L, the reference's (CPU ray
//! traced, `samples_per_light` rays) and the fraction of compared pixels where they differ by
//! more than 0.5 ([`super::visibility_error`]'s `frac_over_half`).
//!
//! GPU V_L of light `i` = `(A − D) / (U − D)` per pixel (luminance): `A` the frame as it is,
//! `U` with light `i`'s shadows off, `D` without light `i` (its light component taken off for
//! one frame and put back), so ambient, emission and the other lights cancel out. Compared
//! pixels: the receivers of that light (`NotShadowReceiver` draws left out; for a
//! `ShadowTechnique::Planar` light only the `PlanarShadowReceiver` draws, the only surfaces
//! it shadows), minus silhouettes ±1 px ([`super::edge_mask`]) and minus pixels the light
//! leaves dark (`U − D` below 1e-3 / exposure, where V does not matter). The world is left as
//! it was (settings and components restored, the schedule run again).

use bevy_ecs::prelude::*;
use glam::UVec2;

use super::{edge_mask, luminance, visibility_error};
use crate::light::{DirectionalLight, PointLight, SpotLight};
use crate::reference::{self, ReferenceImage, ReferenceOptions, ReferenceScene};
use crate::render::Renderer;
use crate::shadow::{NotShadowReceiver, PlanarShadowReceiver, ShadowSettings, ShadowTechnique};

/// One light's comparison.
#[derive(Clone, Debug, PartialEq)]
pub struct LightMismatch {
    pub light: Entity,
    /// `ShadowTechnique::name` of the light's technique.
    pub technique: &'static str,
    /// Pixels compared and those with |ΔV| > 0.5.
    pub pixels: usize,
    pub mismatched: usize,
    /// `mismatched / pixels` (0 without pixels).
    pub fraction: f32,
    /// Mean |ΔV| over the compared pixels.
    pub mean_abs: f32,
    /// Per pixel (row-major): GPU V, reference V, compared or not.
    pub gpu_v: Vec<f32>,
    pub reference_v: Vec<f32>,
    pub compared: Vec<bool>,
}

/// Every shadowed light's comparison, and the pooled fraction.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SceneMismatch {
    pub lights: Vec<LightMismatch>,
    /// Σ mismatched / Σ pixels over the lights (0 without pixels).
    pub fraction: f32,
    pub pixels: usize,
    pub mismatched: usize,
}

impl SceneMismatch {
    /// `visibility_mismatch=0.00123 pixels=N lights=L` (the line `compare` prints).
    pub fn line(&self) -> String {
        format!(
            "visibility_mismatch={:.5} pixels={} lights={}",
            self.fraction,
            self.pixels,
            self.lights.len()
        )
    }
}

/// A light component taken off an entity for one frame.
enum Taken {
    Directional(DirectionalLight),
    Point(PointLight),
    Spot(SpotLight),
    Rect(crate::light::RectLight),
    Disk(crate::light::DiskLight),
}

fn take_light(world: &mut World, e: Entity) -> Option<Taken> {
    let mut entity = world.get_entity_mut(e).ok()?;
    if let Some(l) = entity.take::<DirectionalLight>() {
        return Some(Taken::Directional(l));
    }
    if let Some(l) = entity.take::<PointLight>() {
        return Some(Taken::Point(l));
    }
    if let Some(l) = entity.take::<SpotLight>() {
        return Some(Taken::Spot(l));
    }
    if let Some(l) = entity.take::<crate::light::RectLight>() {
        return Some(Taken::Rect(l));
    }
    entity.take::<crate::light::DiskLight>().map(Taken::Disk)
}

fn put_light(world: &mut World, e: Entity, light: Taken) {
    let mut entity = world.entity_mut(e);
    match light {
        Taken::Directional(l) => entity.insert(l),
        Taken::Point(l) => entity.insert(l),
        Taken::Spot(l) => entity.insert(l),
        Taken::Rect(l) => entity.insert(l),
        Taken::Disk(l) => entity.insert(l),
    };
}

fn luminance_frame(
    renderer: &mut Renderer,
    world: &mut World,
    run: &mut dyn FnMut(&mut World),
    size: UVec2,
) -> Result<Vec<f32>, String> {
    run(world);
    renderer
        .render_world_to_image(world, size.x, size.y)
        .map_err(|e| e.to_string())?;
    let hdr = renderer.read_hdr().map_err(|e| e.to_string())?;
    Ok(hdr.rgb.iter().map(|c| luminance(*c)).collect())
}

fn set_enabled(world: &mut World, e: Entity, enabled: bool) {
    if let Some(mut s) = world.get_mut::<ShadowSettings>(e) {
        s.enabled = enabled;
    }
}

/// Compares every light with enabled `ShadowSettings` in `world` against the reference (see
/// the module docs). `run` runs the plugin's schedule on `world`; `size` must be the world's
/// `ViewportSize`; the renderer draws in its current mode.
pub fn visibility_mismatch(
    renderer: &mut Renderer,
    world: &mut World,
    run: &mut dyn FnMut(&mut World),
    size: UVec2,
    samples_per_light: u32,
) -> Result<SceneMismatch, String> {
    run(world);
    let scene = ReferenceScene::from_world(world).map_err(|e| e.to_string())?;
    let options = ReferenceOptions {
        width: size.x,
        height: size.y,
        samples_per_light: samples_per_light.max(1),
        shadows: true,
    };
    let image = reference::trace(&scene, &options);
    visibility_mismatch_against(renderer, world, run, &scene, &image)
}

/// [`visibility_mismatch`] against a reference already traced from `world` (`scene` its
/// snapshot, `image` traced with shadows at the world's viewport size).
pub fn visibility_mismatch_against(
    renderer: &mut Renderer,
    world: &mut World,
    run: &mut dyn FnMut(&mut World),
    scene: &ReferenceScene,
    image: &ReferenceImage,
) -> Result<SceneMismatch, String> {
    let size = UVec2::new(image.width, image.height);
    let edges = edge_mask(size.x, size.y, &image.hit_id);
    let hit_entity: Vec<Option<Entity>> = image
        .hit_draw
        .iter()
        .map(|&d| scene.draws.get(d as usize).and_then(|d| d.entity))
        .collect();
    let dark = 1e-3 / image.exposure.max(1e-30);

    let mut shadowed: Vec<(Entity, ShadowTechnique)> = world
        .query::<(Entity, &ShadowSettings)>()
        .iter(world)
        .filter(|(_, s)| s.enabled)
        .map(|(e, s)| (e, s.technique))
        .collect();
    shadowed.sort_by_key(|(e, _)| *e);
    let all = luminance_frame(renderer, world, run, size)?;
    let mut out = SceneMismatch::default();
    for (light, technique) in shadowed {
        let Some(li) = image.light_entities.iter().position(|e| *e == Some(light)) else {
            continue; // not traced (invalid or culled): nothing to compare
        };
        set_enabled(world, light, false);
        let unshadowed = luminance_frame(renderer, world, run, size);
        set_enabled(world, light, true);
        let unshadowed = unshadowed?;
        let taken = take_light(world, light);
        let without = luminance_frame(renderer, world, run, size);
        if let Some(t) = taken {
            put_light(world, light, t);
        }
        let without = without?;
        let planar = matches!(technique, ShadowTechnique::Planar { .. });
        let receives = |e: Option<Entity>| {
            e.is_some_and(|e| {
                world.get::<NotShadowReceiver>(e).is_none()
                    && (!planar || world.get::<PlanarShadowReceiver>(e).is_some())
            })
        };
        let mut exclude = edges.clone();
        let gpu_v: Vec<f32> = (0..all.len())
            .map(|i| {
                let contribution = unshadowed[i] - without[i];
                if contribution < dark || !receives(hit_entity[i]) {
                    exclude[i] = true;
                }
                if contribution > 0.0 {
                    ((all[i] - without[i]) / contribution).clamp(0.0, 1.0)
                } else {
                    1.0
                }
            })
            .collect();
        let reference_v = image.visibility[li].clone();
        let report = visibility_error(&reference_v, &gpu_v, Some(&exclude));
        let mismatched = (report.frac_over_half * report.pixels as f32).round() as usize;
        out.pixels += report.pixels;
        out.mismatched += mismatched;
        out.lights.push(LightMismatch {
            light,
            technique: technique.name(),
            pixels: report.pixels,
            mismatched,
            fraction: report.frac_over_half,
            mean_abs: report.mean_abs,
            gpu_v,
            reference_v,
            compared: exclude.iter().map(|x| !x).collect(),
        });
    }
    run(world);
    out.fraction = if out.pixels > 0 {
        out.mismatched as f32 / out.pixels as f32
    } else {
        0.0
    };
    Ok(out)
}
