//! Shadow maps do not leak light whatever the light's `range_m` (issue 15): casters nearer
//! the light than `range/1000` used to be clipped out of the map (`shadow_near`), so a light
//! of `range_m: 1000` ("no limit") 0.2 m from a cube, or inside a closed cube, shone through
//! it. Each view's depth range now comes from its casters and receivers
//! (`shadow::views::fit_depth_range`). For point and spot lights, Hard and PCF 3×3, the GPU's
//! V against the reference's at ranges 10, 1000 and `f32::MAX`; the long ranges must give the
//! 10 m result within the noise. And a directional light's tall caster outside the camera's
//! frustum still casts into view (cascades extend their near plane to the casters).

use super::*;

/// What range the three runs use.
const RANGES: [f32; 3] = [10.0, 1000.0, f32::MAX];

/// Where the light sits relative to the unit cube.
#[derive(Clone, Copy, Debug)]
enum Case {
    /// 0.2 m beside a face of a cube resting on the floor (the cube fills ±Y, ±Z and −X cube
    /// faces of a point light: a caster straddling several faces).
    Beside,
    /// 0.2 m from a vertical edge of the cube (the cube straddles the −X and −Z faces).
    Edge,
    /// At the centre of a closed cube floating 0.5 m over the floor: no light gets out.
    Inside,
}

fn technique_name(t: &ShadowTechnique) -> &'static str {
    match t {
        ShadowTechnique::Hard => "hard",
        _ => "pcf3",
    }
}

/// The floor, the unit cube and one shadowed light of `kind` placed as `case` says.
fn cube_scene(
    kind: &str,
    case: Case,
    range_m: f32,
    technique: ShadowTechnique,
) -> (World, Schedule, Entity) {
    let (mut world, schedule) = world(SIZE);
    spawn_mesh(
        &mut world,
        primitives::plane(20.0, 20.0),
        lambert(0.7),
        Transform::default(),
    );
    let cube_y = match case {
        Case::Inside => 1.0,
        _ => 0.5,
    };
    spawn_mesh(
        &mut world,
        primitives::cuboid(Vec3::ONE),
        lambert(0.5),
        Transform::from_translation(Vec3::new(0.0, cube_y, 0.0)),
    );
    world.spawn((
        Camera {
            exposure: Exposure::Ev100(6.0),
            ..Default::default()
        },
        Transform::looking_at(Vec3::new(0.0, 4.0, 7.0), Vec3::new(0.0, 0.5, 0.0), Vec3::Y),
    ));
    let position = match case {
        Case::Beside => Vec3::new(0.7, 0.8, 0.0),
        Case::Edge => Vec3::new(0.64, 0.8, 0.64),
        Case::Inside => Vec3::new(0.0, 1.0, 0.0),
    };
    let settings = ShadowSettings {
        technique,
        ..Default::default()
    };
    let light = match kind {
        "point" => world.spawn((
            PointLight {
                intensity: LuminousIntensity::Lumens(3000.0),
                range_m,
                ..Default::default()
            },
            Transform::from_translation(position),
            settings,
        )),
        "spot" => {
            // Beside/edge: aimed past the cube, so part of the cone is blocked and part lights
            // the floor; inside: straight down onto the cube's bottom face.
            let target = match case {
                Case::Inside => position - Vec3::Y,
                _ => Vec3::new(-2.0, 0.0, 1.5),
            };
            world.spawn((
                SpotLight {
                    intensity: LuminousIntensity::Candela(500.0),
                    range_m,
                    inner_angle_rad: 40f32.to_radians(),
                    outer_angle_rad: 50f32.to_radians(),
                    ..Default::default()
                },
                Transform::looking_at(position, target, Vec3::Z),
                settings,
            ))
        }
        _ => unreachable!(),
    }
    .id();
    (world, schedule, light)
}

/// Upper bounds of (mean |ΔV|, fraction |ΔV| > 0.5) for every point/spot case, and how much
/// the 1000 m and `f32::MAX` results may differ from the 10 m one. Measured on lavapipe
/// (128×128, 1024² tiles, default bias), mean / fraction, the same at 10, 1000 and f32::MAX:
/// point beside hard 0.0002 / 0.0002, pcf3 0.0005 / 0.0000; point edge 0.0001 / 0.0001,
/// 0.0004 / 0.0003; point inside 0.0000 / 0.0000 (both); spot beside hard 0.0000 / 0.0000,
/// pcf3 0.0010 / 0.0000; spot inside 0.0000 / 0.0000 (both). Differences between the ranges:
/// below 0.0001 in every case.
const CUBE_LIMITS: (f32, f32) = (0.004, 0.003);
const RANGE_NOISE: f32 = 0.001;
/// The pillar: measured hard 0.0053 / 0.0006, pcf3 0.0034 / 0.0000.
const PILLAR_LIMITS: (f32, f32) = (0.01, 0.003);

/// Before the fix, at `range_m: 1000` the floor around a light inside a closed cube read
/// V ≈ 1 (mean |ΔV| ≈ 1 on the compared pixels), and a light beside a cube shone through it.
#[test]
fn point_and_spot_shadows_do_not_depend_on_the_range() {
    let mut failures = Vec::new();
    for kind in ["point", "spot"] {
        for case in [Case::Beside, Case::Edge, Case::Inside] {
            if kind == "spot" && matches!(case, Case::Edge) {
                continue; // the spot's one view has no faces to straddle
            }
            for technique in [ShadowTechnique::Hard, ShadowTechnique::Pcf { kernel: 3 }] {
                let name = technique_name(&technique);
                let mut means = Vec::new();
                for range in RANGES {
                    let (mut world, mut schedule, light) = cube_scene(kind, case, range, technique);
                    let m = measure_with(&mut world, &mut schedule, light, false);
                    // The last frame measured was unshadowed: prepare a shadowed one.
                    schedule.run(&mut world);
                    let fs = world.resource::<FrameShadows>();
                    let near = fs.lights[0]
                        .views
                        .iter()
                        .map(|v| v.near_m)
                        .fold(f32::INFINITY, f32::min);
                    let far = fs.lights[0]
                        .views
                        .iter()
                        .map(|v| v.far_m)
                        .fold(0.0, f32::max);
                    let finite = fs.lights[0]
                        .views
                        .iter()
                        .all(|v| v.clip_from_world.is_finite() && v.far_m.is_finite());
                    println!(
                        "{kind} {case:?} {name} range {range:e}: vis_mean_abs {:.4} vis_frac_over_half {:.4} pixels {} in_shadow {:.3} near_m {near:.4} far_m {far:.2}",
                        m.vis.mean_abs, m.vis.frac_over_half, m.vis.pixels, m.shadowed_frac
                    );
                    let what = format!("{kind} {case:?} {name} range {range:e}");
                    if !finite {
                        failures.push(format!("{what}: non-finite view"));
                    }
                    // The spot inside lights a disc of the floor mostly hidden under the cube:
                    // 330 pixels compared.
                    if m.vis.pixels < 300 || m.shadowed_frac < 0.05 {
                        failures.push(format!(
                            "{what}: {} pixels, {} in shadow: no shadow to get right",
                            m.vis.pixels, m.shadowed_frac
                        ));
                    }
                    if m.vis.mean_abs > CUBE_LIMITS.0 || m.vis.frac_over_half > CUBE_LIMITS.1 {
                        failures.push(format!(
                            "{what}: mean |ΔV| {} / > 0.5 on {} over {CUBE_LIMITS:?}",
                            m.vis.mean_abs, m.vis.frac_over_half
                        ));
                    }
                    means.push(m.vis.mean_abs);
                }
                for (range, mean) in RANGES.iter().zip(&means).skip(1) {
                    if (mean - means[0]).abs() > RANGE_NOISE {
                        failures.push(format!(
                            "{kind} {case:?} {name}: range {range:e} mean |ΔV| {mean} vs {} at 10 m",
                            means[0]
                        ));
                    }
                }
            }
        }
    }
    assert!(failures.is_empty(), "{failures:#?}");
}

/// A 12 m pillar behind the camera (outside its frustum) whose shadow falls onto the floor in
/// view: casters between the light and a cascade's sphere must still cast. Hard and PCF 3×3.
#[test]
fn directional_caster_outside_the_view_still_casts() {
    for technique in [ShadowTechnique::Hard, ShadowTechnique::Pcf { kernel: 3 }] {
        let (mut world, mut schedule) = world(SIZE);
        spawn_mesh(
            &mut world,
            primitives::plane(40.0, 40.0),
            lambert(0.7),
            Transform::default(),
        );
        spawn_mesh(
            &mut world,
            primitives::cuboid(Vec3::new(2.0, 12.0, 2.0)),
            lambert(0.5),
            Transform::from_translation(Vec3::new(0.0, 6.0, 12.0)),
        );
        world.spawn((
            Camera {
                exposure: Exposure::Ev100(6.0),
                ..Default::default()
            },
            Transform::looking_at(Vec3::new(0.0, 4.0, 7.0), Vec3::new(0.0, 0.5, 0.0), Vec3::Y),
        ));
        // Shining along (0, −1, −1): the pillar's shadow runs 12 m toward −z, into view.
        let light = world
            .spawn((
                DirectionalLight {
                    illuminance_lux: 300.0,
                    ..Default::default()
                },
                Transform::looking_at(Vec3::new(0.0, 1.0, 1.0), Vec3::ZERO, Vec3::Y),
                ShadowSettings {
                    technique,
                    ..Default::default()
                },
            ))
            .id();
        let m = measure_with(&mut world, &mut schedule, light, false);
        let name = technique_name(&technique);
        println!(
            "directional pillar {name}: vis_mean_abs {:.4} vis_frac_over_half {:.4} pixels {} in_shadow {:.3}",
            m.vis.mean_abs, m.vis.frac_over_half, m.vis.pixels, m.shadowed_frac
        );
        // The pillar is not in the camera's view, but its shadow is.
        let view = world.resource::<antumbra::camera::ExtractedView>();
        let pillar_in_view =
            antumbra::shadow::views::Frustum::from_clip(&view.clip_from_world.as_dmat4())
                .intersects_aabb(Vec3::new(-1.0, 0.0, 11.0), Vec3::new(1.0, 12.0, 13.0));
        assert!(
            !pillar_in_view,
            "the pillar must be outside the camera frustum"
        );
        assert!(
            m.shadowed_frac > 0.02,
            "{name}: the pillar's shadow is in view"
        );
        assert!(
            m.vis.mean_abs <= PILLAR_LIMITS.0 && m.vis.frac_over_half <= PILLAR_LIMITS.1,
            "{name}: mean |ΔV| {} / > 0.5 on {}",
            m.vis.mean_abs,
            m.vis.frac_over_half
        );
    }
}
