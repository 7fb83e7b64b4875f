//! Native stencil shadow volumes in forward multi-pass and deferred
//! (`render::shadow::volume::native`): each `Volume` light's additive draws (multi-pass) or
//! its light volume (deferred) stencil-tested against its volumes' counts, instead of the
//! volumes writing V into the screen-space mask the light shader reads. Same scene, same
//! renderer, native against mask path: the images agree (HDR and ꟻLIP, bounds from the
//! measured values) and `metrics::visibility_mismatch` against the reference is unchanged,
//! for a point, a spot and a directional light.

use antumbra::metrics::visibility_mismatch;
use antumbra::render::RenderMode;

use super::*;

fn volume() -> ShadowSettings {
    ShadowSettings {
        technique: ShadowTechnique::Volume,
        ..Default::default()
    }
}

/// The frame (LDR and HDR) in `mode`.
pub(super) fn frame_in(
    r: &mut Renderer,
    world: &mut World,
    schedule: &mut Schedule,
    mode: RenderMode,
) -> (image::RgbaImage, HdrImage) {
    schedule.run(world);
    r.set_mode(mode);
    let ldr = r
        .render_world_to_image(world, SIZE.x, SIZE.y)
        .expect("render");
    (ldr, r.read_hdr().expect("hdr readback"))
}

#[test]
fn native_stencil_in_multipass_equals_the_mask_path() {
    native_equals_mask_path(RenderMode::ForwardMultiPass);
}

#[test]
fn native_stencil_in_deferred_equals_the_mask_path() {
    native_equals_mask_path(RenderMode::Deferred);
}

/// Two unshadowed lights of `kind` beside the `Volume` one, so deferred's instanced draw of
/// that kind is split around the native light (for spots: a narrow one, drawn as a cone, and
/// a wide one, drawn as a sphere).
pub(super) fn spawn_unshadowed_neighbours(world: &mut World, kind: &str) {
    for (i, at) in [Vec3::new(-2.5, 4.0, 2.0), Vec3::new(2.5, 3.0, -2.0)]
        .into_iter()
        .enumerate()
    {
        let aim = Transform::looking_at(at, Vec3::ZERO, Vec3::Y);
        match kind {
            "point" => world.spawn((
                PointLight {
                    intensity: LuminousIntensity::Lumens(3000.0),
                    range_m: 10.0,
                    ..Default::default()
                },
                aim,
            )),
            "spot" => world.spawn((
                SpotLight {
                    intensity: LuminousIntensity::Candela(600.0),
                    range_m: 12.0,
                    inner_angle_rad: (20.0 + 45.0 * i as f32).to_radians(),
                    outer_angle_rad: (30.0 + 45.0 * i as f32).to_radians(),
                    ..Default::default()
                },
                aim,
            )),
            _ => world.spawn((
                DirectionalLight {
                    illuminance_lux: 60.0,
                    ..Default::default()
                },
                aim,
            )),
        };
    }
}

fn native_equals_mask_path(mode: RenderMode) {
    let mut failures = Vec::new();
    for kind in ["point", "spot", "directional"] {
        let (mut world, mut schedule, light, _) = sphere_over_plane(kind, volume());
        // Hard shadows in the reference too (volumes shadow from a point or a direction).
        if let Some(mut l) = world.get_mut::<DirectionalLight>(light) {
            l.angular_diameter_rad = 0.0;
        }
        if let Some(mut l) = world.get_mut::<PointLight>(light) {
            l.radius_m = 0.0;
        }
        if let Some(mut l) = world.get_mut::<SpotLight>(light) {
            l.radius_m = 0.0;
        }
        if mode == RenderMode::Deferred {
            spawn_unshadowed_neighbours(&mut world, kind);
        }
        let mut r = renderer();
        let mut measure = |r: &mut Renderer, native: bool| {
            r.set_native_stencil(native);
            let (ldr, hdr) = frame_in(r, &mut world, &mut schedule, mode);
            let counts = r.shadow_volume_counts();
            let mut run = |w: &mut World| schedule.run(w);
            let m = visibility_mismatch(r, &mut world, &mut run, SIZE, 1).expect("measured");
            (ldr, hdr, counts, m)
        };
        let (n_ldr, n_hdr, n_counts, n_m) = measure(&mut r, true);
        let (m_ldr, m_hdr, m_counts, m_m) = measure(&mut r, false);
        r.set_native_stencil(true);
        r.set_mode(RenderMode::Forward);
        drop(r);
        let (mut largest, mut differing) = (0.0f32, 0usize);
        for (a, b) in n_hdr.rgb.iter().zip(&m_hdr.rgb) {
            let (la, lb) = (metrics::luminance(*a), metrics::luminance(*b));
            let d = (la - lb).abs() / lb.abs().max(1e-3);
            largest = largest.max(d);
            differing += usize::from(d > 1e-3);
        }
        let flip = flip_mean(&m_ldr, &n_ldr);
        println!(
            "native {mode:?} {kind}: native lights {} / mask {}, hdr largest rel diff {largest:.5}, pixels > 1e-3 {differing}, flip mean {flip:.5}, visibility_mismatch native {:.5} ({} of {}) mask {:.5} ({} of {})",
            n_counts.native,
            m_counts.native,
            n_m.fraction,
            n_m.mismatched,
            n_m.pixels,
            m_m.fraction,
            m_m.mismatched,
            m_m.pixels
        );
        if n_counts.native != 1 || m_counts.native != 0 {
            failures.push(format!(
                "{kind}: native lights {} / {}",
                n_counts.native, m_counts.native
            ));
        }
        if differing > 0 || flip > 1e-4 {
            failures.push(format!(
                "{kind}: images differ: {differing} px, largest {largest}, flip {flip}"
            ));
        }
        if n_m.mismatched != m_m.mismatched || n_m.pixels != m_m.pixels || n_m.fraction > 0.002 {
            failures.push(format!(
                "{kind}: visibility mismatch native {} / mask {}",
                n_m.line(),
                m_m.line()
            ));
        }
        if m_m
            .lights
            .iter()
            .all(|l| l.reference_v.iter().all(|v| *v > 0.5))
        {
            failures.push(format!("{kind}: no shadow to get right"));
        }
    }
    assert!(failures.is_empty(), "{failures:#?}");
}
