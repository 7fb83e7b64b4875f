//! Lights: components, validation, bounds, culling and the per-frame light list.
//!
//! Consumes light components (+ `GlobalTransform`) and the `ExtractedViews`; produces
//! `LightBounds` on each punctual light and the `FrameLights` resource: GPU-ready structs for
//! exactly the valid lights that can affect any view. When no light, transform or view
//! changed, `FrameLights` is left untouched (its change tick does not move).

mod bounds;
mod components;
mod cookie_ktx2;
pub mod environment_light;
pub mod shaping;
mod shaping_frame;
mod shaping_gpu;
mod shaping_tiled;

pub use bounds::spot_bounding_sphere;
pub use components::*;
pub use environment_light::{EnvironmentData, EnvironmentDiffuse, EnvironmentLight};
pub use shaping::{
    Cookie, CookieClock, CookieImage, CookieKind, CookieTiling, LightProfile, LightShape,
    ProfileIntensity, ShapingError,
};
pub use shaping_frame::{FrameEnvironment, FrameShaping, ShapingBuilder, ShapingCache, SpotCone};

use bevy_ecs::prelude::*;
use glam::Vec3;

use crate::gpu_types::*;
use crate::stats::FrameStats;
use crate::transform::GlobalTransform;
use crate::views::ExtractedViews;
use shaping::LIGHT_FLAG_SHAPED;

/// Which kinds of light a frame contains: the renderer builds shader permutations from it.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub struct LightKinds {
    pub ambient: bool,
    pub directional: bool,
    pub point: bool,
    pub spot: bool,
    /// Some light has an IES profile (`LightProfile`).
    pub ies: bool,
    /// Some spot light has a projected cookie.
    pub cookie_projected: bool,
    /// Some point light has a cube cookie.
    pub cookie_cube: bool,
    /// Some directional light has a tiling light-space cookie (cloud shadows).
    pub cookie_tiled: bool,
    /// The environment light's diffuse mode, if the frame has one.
    pub environment: Option<EnvironmentDiffuse>,
    /// The frame has baked irradiance volumes.
    pub irradiance_volume: bool,
}

impl LightKinds {
    /// Whether any light-shaping feature (IES, cookies) is on.
    pub fn shaped(&self) -> bool {
        self.ies || self.cookie_projected || self.cookie_cube || self.cookie_tiled
    }

    /// The per-light parts only (kinds, IES, cookies): what a light pass evaluates; the
    /// environment and volumes are the unlit term, written by another pass.
    pub fn lights_only(self) -> LightKinds {
        LightKinds {
            ambient: false,
            environment: None,
            irradiance_volume: false,
            ..self
        }
    }

    /// The light-independent parts only (ambient, environment, volumes): what an unlit /
    /// G-buffer / material pass evaluates.
    pub fn unlit_only(self) -> LightKinds {
        LightKinds {
            ambient: self.ambient,
            environment: self.environment,
            irradiance_volume: self.irradiance_volume,
            ..Default::default()
        }
    }
}

/// The lights of this frame, ready to upload.
#[derive(Resource, Clone, Debug, Default, PartialEq)]
pub struct FrameLights {
    /// Visible lights, directional first, then point, then spot; each group in entity order.
    pub lights: Vec<GpuLight>,
    /// Entity of each entry of `lights`.
    pub entities: Vec<Entity>,
    /// Sum of ambient lights, nits.
    pub ambient_nits: Vec3,
    pub kinds: LightKinds,
    /// Valid lights in the world (ambient excluded).
    pub total: u32,
    /// Valid lights outside the view.
    pub culled: u32,
    /// Lights refused by validation.
    pub invalid: u32,
    /// Cookies, IES profiles and the environment light (see `light::shaping`).
    pub shaping: FrameShaping,
}

/// Validates every inserted or changed light, marking refused ones with `InvalidLight`.
pub fn validate_lights(
    mut commands: Commands,
    ambient: Query<(Entity, &AmbientLight, Has<InvalidLight>), Changed<AmbientLight>>,
    directional: Query<(Entity, &DirectionalLight, Has<InvalidLight>), Changed<DirectionalLight>>,
    point: Query<(Entity, &PointLight, Has<InvalidLight>), Changed<PointLight>>,
    spot: Query<(Entity, &SpotLight, Has<InvalidLight>), Changed<SpotLight>>,
) {
    let mut apply = |e: Entity, result: Result<(), LightError>, was_invalid: bool| match result {
        Ok(()) if was_invalid => {
            commands.entity(e).remove::<InvalidLight>();
        }
        Ok(()) => {}
        Err(error) => {
            log::error!("light {e}: refused, {error}");
            commands.entity(e).insert(InvalidLight(error));
        }
    };
    for (e, l, bad) in &ambient {
        apply(e, l.validate(), bad);
    }
    for (e, l, bad) in &directional {
        apply(e, l.validate(), bad);
    }
    for (e, l, bad) in &point {
        apply(e, l.validate(), bad);
    }
    for (e, l, bad) in &spot {
        apply(e, l.validate(), bad);
    }
}

/// Keeps each punctual light's world-space bounding sphere current.
pub fn compute_light_bounds(
    mut point: Query<
        (&PointLight, &GlobalTransform, &mut LightBounds),
        Or<(Changed<PointLight>, Changed<GlobalTransform>)>,
    >,
    mut spot: Query<
        (&SpotLight, &GlobalTransform, &mut LightBounds),
        (
            Or<(Changed<SpotLight>, Changed<GlobalTransform>)>,
            Without<PointLight>,
        ),
    >,
) {
    // An unbounded light's sphere is infinite here (a spot's sector sphere would be NaN); its
    // finite culling radius needs the shaped intensity and is applied in the packing below.
    for (light, transform, mut bounds) in &mut point {
        bounds.set_if_neq(LightBounds {
            center: transform.translation(),
            radius: light.range_m,
        });
    }
    for (light, transform, mut bounds) in &mut spot {
        let (center, radius) = if light.range_m == f32::INFINITY {
            (transform.translation(), f32::INFINITY)
        } else {
            spot_bounding_sphere(
                transform.translation(),
                transform.forward(),
                light.range_m,
                light.outer_angle_rad,
            )
        };
        bounds.set_if_neq(LightBounds { center, radius });
    }
}

type LightChanged = Or<(
    Changed<AmbientLight>,
    Changed<DirectionalLight>,
    Changed<PointLight>,
    Changed<SpotLight>,
    Changed<GlobalTransform>,
    Changed<LightBounds>,
    Changed<InvalidLight>,
    Changed<LightProfile>,
    Changed<Cookie>,
    Changed<EnvironmentLight>,
    Changed<crate::irradiance::IrradianceVolume>,
)>;

/// A light's optional shaping components.
type Shaping = (Option<&'static LightProfile>, Option<&'static Cookie>);

/// The world's environment light: the lowest entity (others are ignored, with a warning).
pub fn first_environment(q: &Query<(Entity, &EnvironmentLight)>) -> Option<EnvironmentLight> {
    let mut all: Vec<_> = q.iter().collect();
    all.sort_by_key(|(e, _)| *e);
    if all.len() > 1 {
        log::warn!(
            "{} EnvironmentLights: only the first ({}) is used",
            all.len(),
            all[0].0
        );
    }
    all.first().map(|(_, l)| (*l).clone())
}

/// Culls punctual lights against the view frustum and packs the survivors into `FrameLights`.
/// Skipped entirely when nothing that affects the result changed.
#[allow(clippy::too_many_arguments)]
pub fn cull_and_collect_lights(
    changed: Query<(), LightChanged>,
    mut removed_invalid: RemovedComponents<InvalidLight>,
    mut removed_lights: (
        RemovedComponents<AmbientLight>,
        RemovedComponents<DirectionalLight>,
        RemovedComponents<PointLight>,
        RemovedComponents<SpotLight>,
        RemovedComponents<LightProfile>,
        RemovedComponents<Cookie>,
        RemovedComponents<EnvironmentLight>,
        RemovedComponents<crate::irradiance::IrradianceVolume>,
    ),
    view: Res<ExtractedViews>,
    ambient: Query<&AmbientLight, Without<InvalidLight>>,
    directional: Query<
        (Entity, &DirectionalLight, &GlobalTransform, Option<&Cookie>),
        Without<InvalidLight>,
    >,
    clock: Res<CookieClock>,
    point: Query<
        (Entity, &PointLight, &GlobalTransform, &LightBounds, Shaping),
        Without<InvalidLight>,
    >,
    spot: Query<
        (Entity, &SpotLight, &GlobalTransform, &LightBounds, Shaping),
        Without<InvalidLight>,
    >,
    environment: (
        Query<(Entity, &EnvironmentLight)>,
        Query<(
            Entity,
            &crate::irradiance::IrradianceVolume,
            &GlobalTransform,
        )>,
    ),
    invalid: Query<(), With<InvalidLight>>,
    mut frame: ResMut<FrameLights>,
    mut stats: ResMut<FrameStats>,
    mut cache: Local<ShapingCache>,
) {
    let removed = removed_invalid.read().count()
        + removed_lights.0.read().count()
        + removed_lights.1.read().count()
        + removed_lights.2.read().count()
        + removed_lights.3.read().count()
        + removed_lights.4.read().count()
        + removed_lights.5.read().count()
        + removed_lights.6.read().count()
        + removed_lights.7.read().count();
    // The clock matters only while a tiled cookie scrolls.
    let scrolling = clock.is_changed() && frame.kinds.cookie_tiled;
    if changed.is_empty() && removed == 0 && !view.is_changed() && !frame.is_added() && !scrolling {
        return;
    }
    let start = std::time::Instant::now();
    let mut next = FrameLights::default();
    for a in &ambient {
        next.ambient_nits += a.color * a.intensity_nits;
        next.kinds.ambient = true;
    }
    let mut dirs: Vec<_> = directional.iter().collect();
    dirs.sort_by_key(|(e, ..)| *e);
    let mut shaping = ShapingBuilder::default();
    for (e, light, transform, cookie) in dirs {
        next.total += 1;
        next.kinds.directional = true;
        next.entities.push(e);
        let shape = shaping.add_directional(transform, cookie, clock.elapsed_s);
        next.lights.push(GpuLight {
            direction: transform.forward().to_array(),
            kind: LIGHT_DIRECTIONAL,
            intensity: (light.color * light.illuminance_lux).to_array(),
            flags: if shape.is_some() {
                LIGHT_FLAG_SHAPED
            } else {
                0
            },
            shaping: shape.unwrap_or(0),
            ..Default::default()
        });
    }
    let mut points: Vec<_> = point.iter().collect();
    points.sort_by_key(|(e, ..)| *e);
    for (e, light, transform, bounds, (profile, cookie)) in points {
        next.total += 1;
        if !view.sphere_visible(bounds.center, bounds.radius) {
            next.culled += 1;
            continue;
        }
        next.kinds.point = true;
        next.entities.push(e);
        let (intensity, shape) = shaping.add(
            transform,
            None,
            light.color,
            light.color * light.intensity.candela(),
            profile,
            cookie,
        );
        next.lights.push(GpuLight {
            position: transform.translation().to_array(),
            range: light.range_m,
            kind: LIGHT_POINT,
            intensity: intensity.to_array(),
            radius: light.radius_m,
            flags: if shape.is_some() {
                LIGHT_FLAG_SHAPED
            } else {
                0
            },
            shaping: shape.unwrap_or(0),
            ..Default::default()
        });
    }
    let mut spots: Vec<_> = spot.iter().collect();
    spots.sort_by_key(|(e, ..)| *e);
    for (e, light, transform, bounds, (profile, cookie)) in spots {
        next.total += 1;
        if !view.sphere_visible(bounds.center, bounds.radius) {
            next.culled += 1;
            continue;
        }
        next.kinds.spot = true;
        next.entities.push(e);
        let hard = light.mode == SpotMode::Hard;
        let cone = SpotCone {
            outer_angle_rad: light.outer_angle_rad,
            range_m: light.range_m,
        };
        let (intensity, shape) = shaping.add(
            transform,
            Some(cone),
            light.color,
            light.color * light.intensity.candela(),
            profile,
            cookie,
        );
        let shaped = if shape.is_some() {
            LIGHT_FLAG_SHAPED
        } else {
            0
        };
        next.lights.push(GpuLight {
            position: transform.translation().to_array(),
            range: light.range_m,
            direction: transform.forward().to_array(),
            kind: LIGHT_SPOT,
            intensity: intensity.to_array(),
            spot_cos_outer: light.outer_angle_rad.cos(),
            spot_cos_inner: if hard {
                light.outer_angle_rad.cos()
            } else {
                light.inner_angle_rad.cos()
            },
            radius: light.radius_m,
            flags: if hard { LIGHT_FLAG_SPOT_HARD } else { 0 } | shaped,
            shaping: shape.unwrap_or(0),
        });
    }
    // Last guard: nothing non-finite reaches the GPU (shading::sanitize); dropped lights
    // count as invalid.
    let dropped =
        crate::shading::sanitize::sanitize_frame_lights(&mut next.lights, &mut next.entities);
    next.ambient_nits = crate::shading::sanitize::sanitize_ambient(next.ambient_nits);
    let env = first_environment(&environment.0).map(|light| FrameEnvironment { light });
    next.kinds.environment = env.as_ref().map(|e| e.light.diffuse);
    next.shaping = shaping.finish(&mut cache, env);
    next.shaping.volumes = crate::irradiance::FrameVolumes::collect(
        environment
            .1
            .iter()
            .map(|(e, v, t)| (e, v.clone(), *t))
            .collect(),
    );
    next.kinds.irradiance_volume = !next.shaping.volumes.volumes.is_empty();
    next.kinds.ies = next.shaping.has_ies();
    next.kinds.cookie_projected = next.shaping.has_cookie(CookieKind::Projected);
    next.kinds.cookie_cube = next.shaping.has_cookie(CookieKind::Cube);
    next.kinds.cookie_tiled = next.shaping.has_cookie(CookieKind::Tiled);
    next.invalid = invalid.iter().count() as u32 + dropped;
    frame.set_if_neq(next);
    stats.light_list_rebuilds += 1;
    stats.record_cpu("cull_and_collect_lights", start.elapsed());
}
