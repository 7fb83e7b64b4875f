//! `cull_and_collect_lights`: the per-frame light list, as its steps.
//!
//! Consumes light components (+ `GlobalTransform`, `LightBounds`, shaping components), the
//! `ExtractedViews`, the environment light and irradiance volumes; produces `FrameLights`:
//! CPU-typed [`ExtractedLight`]s (f64 positions, radians, an enum kind) for exactly the valid
//! lights that can affect any view, directional first, then point, then spot, each group in
//! entity order. Steps: (1) skip when nothing that affects the result changed, (2) ambient sum,
//! (3) directional lights, (4) point and (5) spot lights culled against every view (kept if one sees them), (6) the last
//! guard (`sanitize_frame_lights`), (7) shaping, environment and volumes, and the kinds.
//! The per-light extraction ([`extract_directional`], [`extract_point`], [`extract_spot`]) is
//! pure. No GPU layout here: the renderer packs these (`render::prepare`).

use bevy_ecs::prelude::*;
use glam::Vec3;

use super::*;
use crate::stats::FrameStats;
use crate::transform::GlobalTransform;
use crate::views::ExtractedViews;

pub(super) type LightChanged = Or<(
    Changed<AmbientLight>,
    Changed<DirectionalLight>,
    Changed<PointLight>,
    Changed<SpotLight>,
    Changed<RectLight>,
    Changed<DiskLight>,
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

type DirectionalQuery<'w, 's> = Query<
    'w,
    's,
    (
        Entity,
        &'static DirectionalLight,
        &'static GlobalTransform,
        Option<&'static Cookie>,
    ),
    Without<InvalidLight>,
>;
type PunctualQuery<'w, 's, L> = Query<
    'w,
    's,
    (
        Entity,
        &'static L,
        &'static GlobalTransform,
        &'static LightBounds,
        Shaping,
    ),
    Without<InvalidLight>,
>;

/// Removal events that change the light list.
type Removed<'w, 's> = (
    RemovedComponents<'w, 's, AmbientLight>,
    RemovedComponents<'w, 's, DirectionalLight>,
    RemovedComponents<'w, 's, PointLight>,
    RemovedComponents<'w, 's, SpotLight>,
    RemovedComponents<'w, 's, LightProfile>,
    RemovedComponents<'w, 's, Cookie>,
    RemovedComponents<'w, 's, EnvironmentLight>,
    RemovedComponents<'w, 's, crate::irradiance::IrradianceVolume>,
    RemovedComponents<'w, 's, RectLight>,
    RemovedComponents<'w, 's, DiskLight>,
);

type AreaQuery<'w, 's, L> = Query<
    'w,
    's,
    (
        Entity,
        &'static L,
        &'static GlobalTransform,
        &'static LightBounds,
        Option<&'static crate::shadow::ShadowSettings>,
    ),
    (
        Without<InvalidLight>,
        Without<PointLight>,
        Without<SpotLight>,
    ),
>;

/// A directional light travelling along `forward`.
pub fn extract_directional(
    light: &DirectionalLight,
    forward: Vec3,
    shaping: Option<u32>,
) -> ExtractedLight {
    ExtractedLight {
        shaping,
        ..ExtractedLight::directional(forward, light.color * light.illuminance_lux)
    }
}

/// A point light at `position`; `intensity` is colour × cd after shaping normalisation.
pub fn extract_point(
    light: &PointLight,
    position: Vec3,
    intensity: Vec3,
    shaping: Option<u32>,
) -> ExtractedLight {
    ExtractedLight {
        shaping,
        ..ExtractedLight::point(
            position.as_dvec3(),
            light.range_m,
            intensity,
            light.radius_m,
        )
    }
}

/// A spot light at `position` along `forward`; `intensity` as for [`extract_point`]. A hard
/// spot's inner angle is its outer one (no falloff).
pub fn extract_spot(
    light: &SpotLight,
    position: Vec3,
    forward: Vec3,
    intensity: Vec3,
    shaping: Option<u32>,
) -> ExtractedLight {
    let hard = light.mode == SpotMode::Hard;
    ExtractedLight {
        kind: ExtractedLightKind::Spot {
            inner_angle_rad: if hard {
                light.outer_angle_rad
            } else {
                light.inner_angle_rad
            },
            outer_angle_rad: light.outer_angle_rad,
            hard,
        },
        direction: forward,
        shaping,
        ..ExtractedLight::point(
            position.as_dvec3(),
            light.range_m,
            intensity,
            light.radius_m,
        )
    }
}

/// Step 1: whether anything that affects `FrameLights` changed (reads the removal events).
fn anything_changed(
    changed: &Query<(), LightChanged>,
    removed_invalid: &mut RemovedComponents<InvalidLight>,
    removed: &mut Removed,
    view_changed: bool,
    frame_added: bool,
    scrolling: bool,
) -> bool {
    let removed = removed_invalid.read().count()
        + removed.0.read().count()
        + removed.1.read().count()
        + removed.2.read().count()
        + removed.3.read().count()
        + removed.4.read().count()
        + removed.5.read().count()
        + removed.6.read().count()
        + removed.7.read().count()
        + removed.8.read().count()
        + removed.9.read().count();
    !changed.is_empty() || removed != 0 || view_changed || frame_added || scrolling
}

/// Step 3: every valid directional light (none is culled), in entity order.
fn collect_directional(
    directional: &DirectionalQuery,
    shaping: &mut ShapingBuilder,
    elapsed_s: f64,
    next: &mut FrameLights,
) {
    let mut dirs: Vec<_> = directional.iter().collect();
    dirs.sort_by_key(|(e, ..)| *e);
    for (e, light, transform, cookie) in dirs {
        next.total += 1;
        next.kinds.directional = true;
        next.entities.push(e);
        let shape = shaping.add_directional(transform, cookie, elapsed_s);
        next.lights
            .push(extract_directional(light, transform.forward(), shape));
    }
}

/// Steps 4 and 5: the valid point (`cone: None`) or spot lights whose bounds meet the view, in
/// entity order; `parts` gives a light's colour, candela and cone, `extract` makes one from (light, transform, shaped intensity, shaping index).
fn collect_punctual<L: Component>(
    lights: &PunctualQuery<L>,
    view: &ExtractedViews,
    shaping: &mut ShapingBuilder,
    next: &mut FrameLights,
    parts: impl Fn(&L) -> (Vec3, f32, Option<SpotCone>),
    extract: impl Fn(&L, &GlobalTransform, Vec3, Option<u32>) -> ExtractedLight,
) {
    let mut sorted: Vec<_> = lights.iter().collect();
    sorted.sort_by_key(|(e, ..)| *e);
    for (e, light, transform, bounds, (profile, cookie)) in sorted {
        next.total += 1;
        if !view.sphere_visible(bounds.center, bounds.radius) {
            next.culled += 1;
            continue;
        }
        next.entities.push(e);
        let (color, candela, cone) = parts(light);
        let (intensity, shape) =
            shaping.add(transform, cone, color, color * candela, profile, cookie);
        next.lights
            .push(extract(light, transform, intensity, shape));
    }
}

/// Step 5b: the valid rectangle and disk lights whose bounds meet the view, rectangles first,
/// each group in entity order (after the spots: `GpuLight::kind` order). A `ShadowSettings`
/// whose technique cannot shadow an area light (`shadow::area::area_technique_supported`: the
/// screen-mask techniques other than `Raytraced`) is warned about once per entity and ignored.
fn collect_area<L: Component>(
    lights: &AreaQuery<L>,
    view: &ExtractedViews,
    next: &mut FrameLights,
    warned: &mut std::collections::HashSet<Entity>,
    extract: impl Fn(&L, &GlobalTransform) -> Option<ExtractedLight>,
) {
    let mut sorted: Vec<_> = lights.iter().collect();
    sorted.sort_by_key(|(e, ..)| *e);
    for (e, light, transform, bounds, shadow) in sorted {
        if let Some(s) = shadow.filter(|s| s.enabled)
            && !crate::shadow::area::area_technique_supported(s.technique)
            && warned.insert(e)
        {
            log::warn!(
                "light {e}: area lights are shadowed by `raytraced` or a shadow-map technique, \
                 not `{}`; its ShadowSettings is ignored",
                s.technique.name()
            );
        }
        next.total += 1;
        if !view.sphere_visible(bounds.center, bounds.radius) {
            next.culled += 1;
            continue;
        }
        // A degenerate transform (no local X) has no emitter: left out like a NaN light.
        let Some(l) = extract(light, transform) else {
            continue;
        };
        next.entities.push(e);
        next.lights.push(l);
    }
}

/// Culls punctual lights against the view frustum and collects the survivors into
/// `FrameLights` (see the module docs for the steps). Skipped entirely when nothing that
/// affects the result changed.
#[allow(clippy::too_many_arguments)]
pub fn cull_and_collect_lights(
    changed: Query<(), LightChanged>,
    mut removed_invalid: RemovedComponents<InvalidLight>,
    mut removed_lights: Removed,
    view: Res<ExtractedViews>,
    ambient: Query<&AmbientLight, Without<InvalidLight>>,
    directional: DirectionalQuery,
    clock: Res<CookieClock>,
    point: PunctualQuery<PointLight>,
    spot: PunctualQuery<SpotLight>,
    area: (AreaQuery<RectLight>, AreaQuery<DiskLight>),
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
    mut cache: Local<(ShapingCache, std::collections::HashSet<Entity>)>,
) {
    // 1. The clock matters only while a tiled cookie scrolls.
    let scrolling = clock.is_changed() && frame.kinds.cookie_tiled;
    if !anything_changed(
        &changed,
        &mut removed_invalid,
        &mut removed_lights,
        view.is_changed(),
        frame.is_added(),
        scrolling,
    ) {
        return;
    }
    let start = std::time::Instant::now();
    let mut next = FrameLights::default();
    // 2. Ambient.
    for a in &ambient {
        next.ambient_nits += a.color * a.intensity_nits;
        next.kinds.ambient = true;
    }
    // 3.–5. Directional, point, spot.
    let mut shaping = ShapingBuilder::default();
    collect_directional(&directional, &mut shaping, clock.elapsed_s, &mut next);
    let before = next.lights.len();
    collect_punctual(
        &point,
        &view,
        &mut shaping,
        &mut next,
        |l: &PointLight| (l.color, l.intensity.candela(), None),
        |l, t, intensity, shape| extract_point(l, t.translation(), intensity, shape),
    );
    next.kinds.point = next.lights.len() > before;
    let before = next.lights.len();
    collect_punctual(
        &spot,
        &view,
        &mut shaping,
        &mut next,
        |l: &SpotLight| {
            let cone = SpotCone {
                outer_angle_rad: l.outer_angle_rad,
                range_m: l.range_m,
            };
            (l.color, l.intensity.candela(), Some(cone))
        },
        |l, t, intensity, shape| extract_spot(l, t.translation(), t.forward(), intensity, shape),
    );
    next.kinds.spot = next.lights.len() > before;
    let before = next.lights.len();
    let (cache, warned) = &mut *cache;
    collect_area(&area.0, &view, &mut next, warned, |l, t| l.extract(t));
    collect_area(&area.1, &view, &mut next, warned, |l, t| l.extract(t));
    next.kinds.area = next.lights.len() > before;
    // 6. Last guard: nothing non-finite reaches the GPU; dropped lights count as invalid.
    let dropped = sanitize_frame_lights(&mut next.lights, &mut next.entities);
    next.ambient_nits = crate::shading::sanitize::sanitize_ambient(next.ambient_nits);
    // 7. Shaping, environment, volumes.
    let env = first_environment(&environment.0).map(|light| FrameEnvironment { light });
    next.kinds.environment = env.as_ref().map(|e| e.light.diffuse);
    next.shaping = shaping.finish(cache, env);
    next.shaping.volumes = crate::irradiance::FrameVolumes::collect(
        environment
            .1
            .iter()
            .map(|(e, v, t)| (e, v.clone(), *t))
            .collect(),
    );
    next.kinds.irradiance_volume = !next.shaping.volumes.volumes.is_empty();
    next.kinds.area = next.lights.iter().any(ExtractedLight::is_area);
    next.kinds.ies = next.shaping.has_ies();
    next.kinds.cookie_projected = next.shaping.has_cookie(CookieKind::Projected);
    next.kinds.cookie_cube = next.shaping.has_cookie(CookieKind::Cube);
    next.kinds.cookie_tiled = next.shaping.has_cookie(CookieKind::Tiled);
    next.invalid = invalid.iter().count() as u32 + dropped;
    frame.set_if_neq(next);
    stats.light_list_rebuilds += 1;
    stats.record_cpu("cull_and_collect_lights", start.elapsed());
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The extraction keeps physical units: radians, metres, colour × lux or cd, f64
    /// positions exact for any f32 transform.
    #[test]
    fn extraction_keeps_units_angles_and_positions() {
        let sun = DirectionalLight {
            color: Vec3::new(1.0, 0.5, 0.25),
            illuminance_lux: 1000.0,
            ..Default::default()
        };
        let d = extract_directional(&sun, Vec3::NEG_Y, Some(3));
        assert_eq!(d.kind, ExtractedLightKind::Directional);
        assert_eq!(d.intensity, Vec3::new(1000.0, 500.0, 250.0));
        assert_eq!((d.direction, d.shaping), (Vec3::NEG_Y, Some(3)));
        let p = Vec3::new(1e6 + 0.25, -3.5, 7.0);
        let point = PointLight {
            range_m: 12.0,
            radius_m: 0.1,
            ..Default::default()
        };
        let l = extract_point(&point, p, Vec3::splat(40.0), None);
        assert_eq!(l.position.as_vec3(), p, "f32 → f64 is exact");
        assert_eq!(
            (l.range_m, l.radius_m, l.direction),
            (12.0, 0.1, Vec3::ZERO)
        );
        let soft = SpotLight {
            inner_angle_rad: 0.2,
            outer_angle_rad: 0.6,
            mode: SpotMode::Smooth,
            ..Default::default()
        };
        let s = extract_spot(&soft, p, Vec3::X, Vec3::ONE, None);
        assert_eq!(s.spot_angles_rad(), Some((0.2, 0.6)));
        assert_eq!(s.direction, Vec3::X);
        // A hard spot has no falloff: its inner angle is the outer one.
        let hard = SpotLight {
            mode: SpotMode::Hard,
            ..soft
        };
        let h = extract_spot(&hard, p, Vec3::X, Vec3::ONE, None);
        assert_eq!(h.spot_angles_rad(), Some((0.6, 0.6)));
        assert!(matches!(
            h.kind,
            ExtractedLightKind::Spot { hard: true, .. }
        ));
    }
}
