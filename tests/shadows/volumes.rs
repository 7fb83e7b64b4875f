//! Stencil shadow volumes (`ShadowTechnique::Volume`, `render::shadow::volume`) against the
//! reference's ray-traced hard shadows, through the screen-space mask every mode reads.
//!
//! Measured with `metrics::visibility_mismatch_against` (the measure `compare --technique`
//! prints): GPU V of a light L per pixel = (A − D) / (U − D), A the frame with L's volumes, U
//! with L unshadowed, D without L — so other lights, ambient and sky cancel and one scene can
//! test each of its lights; compared where L contributes (U − D above the dark threshold),
//! outside the reference's silhouette edges ±1 px (`metrics::edge_mask`). The bound:
//! |ΔV| > 0.5 on at most 0.2 % of those pixels.
//! Every scene asserts it has shadow to get right and, where it matters, which counting
//! method (z-pass / z-fail) the pass chose.

use antumbra::render::RenderMode;

use super::*;

/// The bound on the fraction of compared pixels with |ΔV| > 0.5.
const MAX_FRAC_OVER_HALF: f32 = 0.002;

/// The tests' camera: EV100 6, at `eye` looking at `at`.
fn spawn_camera(world: &mut World, eye: Vec3, at: Vec3) {
    world.spawn((
        Camera {
            exposure: Exposure::Ev100(6.0),
            ..Default::default()
        },
        Transform::looking_at(eye, at, Vec3::Y),
    ));
}

fn volume() -> ShadowSettings {
    ShadowSettings {
        technique: ShadowTechnique::Volume,
        ..Default::default()
    }
}

fn frame_in(
    r: &mut Renderer,
    mode: RenderMode,
    world: &mut World,
    schedule: &mut Schedule,
) -> HdrImage {
    schedule.run(world);
    r.set_mode(mode);
    let size = world.resource::<ViewportSize>().0;
    r.render_world_to_image(world, size.x, size.y)
        .expect("render");
    r.read_hdr().expect("hdr readback")
}

/// One light in one mode against the reference.
#[derive(Clone)]
struct VolumeCheck {
    mode: RenderMode,
    light: Entity,
    /// `metrics::visibility_mismatch`'s comparison of that light (fraction |ΔV| > 0.5,
    /// mean |ΔV|, compared pixels).
    vis: metrics::LightMismatch,
    /// Fraction of the compared pixels the reference has in shadow.
    shadowed: f32,
    counts: antumbra::render::shadow::volume::VolumeCounts,
}

/// Measures `light` (already `Volume`) in each of `modes` against the reference.
fn check_light(
    world: &mut World,
    schedule: &mut Schedule,
    light: Entity,
    modes: &[RenderMode],
) -> Vec<VolumeCheck> {
    check_lights(world, schedule, &[light], modes)
}

/// Measures each of `lights` (already `Volume`) in each of `modes` against the reference, with
/// `metrics::visibility_mismatch_against` (GPU V = (A − D)/(U − D) from the frame as is, with
/// the light unshadowed and without it; compared where the light contributes, outside the
/// silhouettes ±1 px): one reference, one metric run per mode for every light. Checks in mode
/// order, then light order.
fn check_lights(
    world: &mut World,
    schedule: &mut Schedule,
    lights: &[Entity],
    modes: &[RenderMode],
) -> Vec<VolumeCheck> {
    // Volumes cast the hard shadow of a point (or a direction): the reference's lights get
    // no size, so their V is the hard shadow too.
    for &light in lights {
        if let Some(mut l) = world.get_mut::<DirectionalLight>(light) {
            l.angular_diameter_rad = 0.0;
        }
        if let Some(mut l) = world.get_mut::<PointLight>(light) {
            l.radius_m = 0.0;
        }
        if let Some(mut l) = world.get_mut::<SpotLight>(light) {
            l.radius_m = 0.0;
        }
    }
    schedule.run(world);
    let size = world.resource::<ViewportSize>().0;
    let scene = reference::ReferenceScene::from_world(world).expect("reference scene");
    let image = reference::trace(
        &scene,
        &ReferenceOptions {
            width: size.x,
            height: size.y,
            samples_per_light: 1,
            shadows: true,
        },
    );
    let mut r = renderer();
    let mut out = Vec::new();
    for &mode in modes {
        // The counts of the frame as it is (the metric's last frame has a light taken off).
        frame_in(&mut r, mode, world, schedule);
        let counts = r.shadow_volume_counts();
        let mut run = |w: &mut World| schedule.run(w);
        let m = metrics::visibility_mismatch_against(&mut r, world, &mut run, &scene, &image)
            .expect("visibility mismatch");
        for &light in lights {
            let vis = m
                .lights
                .iter()
                .find(|l| l.light == light)
                .cloned()
                .expect("light compared");
            dump(size, &vis.reference_v, &vis.gpu_v, &vis.compared);
            let in_shadow = (0..vis.compared.len())
                .filter(|&i| vis.compared[i] && vis.reference_v[i] < 0.5)
                .count();
            out.push(VolumeCheck {
                mode,
                light,
                shadowed: in_shadow as f32 / vis.pixels.max(1) as f32,
                vis,
                counts,
            });
        }
    }
    r.set_mode(RenderMode::Forward);
    out
}

/// With `ANTUMBRA_VOLUME_DUMP=DIR`: writes reference V | GPU V | mismatches (red: |ΔV| >
/// 0.5, blue: not compared) as one PNG per call, for looking at a failure.
fn dump(size: UVec2, reference: &[f32], gpu: &[f32], compared: &[bool]) {
    let Ok(dir) = std::env::var("ANTUMBRA_VOLUME_DUMP") else {
        return;
    };
    static N: std::sync::atomic::AtomicU32 = std::sync::atomic::AtomicU32::new(0);
    let n = N.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let mut img = image::RgbImage::new(size.x * 3, size.y);
    for y in 0..size.y {
        for x in 0..size.x {
            let i = (y * size.x + x) as usize;
            let g = |v: f32| image::Rgb([(v * 255.0) as u8; 3]);
            img.put_pixel(x, y, g(reference[i]));
            img.put_pixel(x + size.x, y, g(gpu[i]));
            let d = if !compared[i] {
                image::Rgb([0, 0, 90])
            } else if (reference[i] - gpu[i]).abs() > 0.5 {
                image::Rgb([255, 0, 0])
            } else {
                g(0.5 * gpu[i])
            };
            img.put_pixel(x + 2 * size.x, y, d);
        }
    }
    img.save(format!("{dir}/volume-{n:02}.png")).expect("dump");
}

/// Asserts every check is within the bound, has `min_pixels` compared and a shadowed
/// fraction in `shadowed`.
fn assert_checks(name: &str, checks: &[VolumeCheck], min_pixels: usize, shadowed: (f32, f32)) {
    let mut failures = Vec::new();
    for c in checks {
        println!(
            "volume {name} {:?} {:?}: vis_frac_over_half {:.5} mean_abs {:.5} pixels {} in_shadow {:.3} zpass {} zfail {} open {}",
            c.mode,
            c.light,
            c.vis.fraction,
            c.vis.mean_abs,
            c.vis.pixels,
            c.shadowed,
            c.counts.zpass,
            c.counts.zfail,
            c.counts.open
        );
        if c.vis.fraction > MAX_FRAC_OVER_HALF
            || c.vis.pixels < min_pixels
            || !(shadowed.0..=shadowed.1).contains(&c.shadowed)
        {
            failures.push(format!(
                "{:?} {:?}: frac {} pixels {} shadowed {}",
                c.mode, c.light, c.vis.fraction, c.vis.pixels, c.shadowed
            ));
        }
    }
    assert!(failures.is_empty(), "{name}: {failures:#?}");
}

/// The sphere-and-cube stage under each light kind (Forward), and the spot in all seven
/// modes: every mode reads the mask the volumes wrote.
#[test]
fn volumes_match_the_reference_for_each_light_kind_and_mode() {
    for kind in ["directional", "point", "spot"] {
        let (mut world, mut schedule, light, _) = sphere_over_plane(kind, volume());
        let modes: &[RenderMode] = if kind == "spot" {
            &RenderMode::ALL
        } else {
            &[RenderMode::Forward]
        };
        let checks = check_light(&mut world, &mut schedule, light, modes);
        assert_eq!(checks.len(), modes.len());
        assert!(
            checks
                .iter()
                .all(|c| c.counts.zpass == 2 && c.counts.zfail == 1),
            "{kind}: the camera is outside every volume: z-pass for the sphere and cube, \
             z-fail for the open floor"
        );
        assert_checks(kind, &checks, 4000, (0.02, 0.9));
    }
}

/// A floor, a slab overhead and a sun straight down: the camera stands in the slab's shadow
/// (inside its volume), or at its edge (the volume's side crosses the near plane). z-fail
/// for the slab in both.
#[test]
fn camera_inside_a_volume_and_a_volume_across_the_near_plane() {
    for (name, eye, at) in [
        (
            "camera-inside",
            Vec3::new(0.0, 1.5, 2.0),
            Vec3::new(0.0, 0.0, -8.0),
        ),
        (
            "near-plane",
            Vec3::new(3.0, 1.5, 2.0),
            Vec3::new(3.0, 0.0, -8.0),
        ),
    ] {
        let (mut world, mut schedule) = world(SIZE);
        spawn_mesh(
            &mut world,
            primitives::plane(40.0, 40.0),
            lambert(0.7),
            Transform::default(),
        );
        spawn_mesh(
            &mut world,
            primitives::cuboid(Vec3::new(6.0, 0.2, 6.0)),
            lambert(0.5),
            Transform::from_translation(Vec3::new(0.0, 3.0, 0.0)),
        );
        spawn_mesh(
            &mut world,
            primitives::uv_sphere(0.6, 32, 16),
            lambert(0.5),
            Transform::from_translation(Vec3::new(1.5, 0.6, -6.0)),
        );
        spawn_camera(&mut world, eye, at);
        let light = world
            .spawn((
                DirectionalLight {
                    illuminance_lux: 300.0,
                    ..Default::default()
                },
                // Not exactly in the x = 0 plane: the reference's BVH misses shadow rays with a
                // zero direction component (seen here: V = 1 under the slab).
                Transform::looking_at(Vec3::new(0.02, 10.0, 0.3), Vec3::ZERO, Vec3::Y),
                volume(),
            ))
            .id();
        let checks = check_light(&mut world, &mut schedule, light, &[RenderMode::Forward]);
        let c = checks[0].counts;
        assert!(
            (c.zpass, c.zfail) == (1, 2),
            "{name}: the slab (and the open floor) z-fail, the sphere z-pass: {c:?}"
        );
        assert_checks(name, &checks, 4000, (0.1, 0.95));
    }
}

/// A point light inside a closed cube: every face faces away from it, the volume is all
/// outside the cube (the back-facing caps make it so), the floor around it is dark. A second,
/// spot light outside lights the same floor with the cube's ordinary shadow.
#[test]
fn a_light_inside_a_closed_caster_shadows_everything_outside() {
    let (mut world, mut schedule) = world(SIZE);
    spawn_mesh(
        &mut world,
        primitives::plane(20.0, 20.0),
        lambert(0.7),
        Transform::default(),
    );
    spawn_mesh(
        &mut world,
        primitives::cuboid(Vec3::new(1.0, 1.0, 1.0)),
        lambert(0.5),
        Transform::from_translation(Vec3::new(0.0, 1.0, 0.0)),
    );
    spawn_camera(&mut world, Vec3::new(0.0, 5.0, 6.0), Vec3::ZERO);
    let inside = world
        .spawn((
            PointLight {
                intensity: LuminousIntensity::Lumens(12000.0),
                range_m: 14.0,
                ..Default::default()
            },
            Transform::from_translation(Vec3::new(0.1, 1.05, -0.1)),
            volume(),
        ))
        .id();
    let (spot, at) = stage_spot();
    let outside = world.spawn((spot, at, volume())).id();
    let checks = check_light(&mut world, &mut schedule, inside, &[RenderMode::Forward]);
    let c = checks[0].counts;
    assert!(
        (c.zpass, c.zfail) == (1, 3),
        "z-fail: the cube for the light inside it, the open floor for both; z-pass: the \
         cube for the spot: {c:?}"
    );
    assert_checks("light-inside", &checks, 4000, (0.98, 1.0));
    let checks = check_light(&mut world, &mut schedule, outside, &[RenderMode::Forward]);
    assert_checks("light-inside-spot", &checks, 4000, (0.01, 0.5));
}

/// Overlapping casters: boxes that intersect each other and a row of spheres whose shadows
/// overlap on the floor (stencil counts of 2 and more), under a point light.
#[test]
fn overlapping_casters_and_intersecting_volumes() {
    let (mut world, mut schedule) = world(SIZE);
    spawn_mesh(
        &mut world,
        primitives::plane(20.0, 20.0),
        lambert(0.7),
        Transform::default(),
    );
    for (x, y, z) in [(-1.0, 1.2, 0.0), (-0.6, 1.5, 0.3), (-0.3, 1.1, -0.2)] {
        spawn_mesh(
            &mut world,
            primitives::cuboid(Vec3::new(0.8, 0.4, 0.8)),
            lambert(0.5),
            Transform::from_translation(Vec3::new(x, y, z)),
        );
    }
    for i in 0..3 {
        spawn_mesh(
            &mut world,
            primitives::uv_sphere(0.35, 24, 12),
            lambert(0.5),
            Transform::from_translation(Vec3::new(1.0, 1.0 + 0.6 * i as f32, 0.2 * i as f32)),
        );
    }
    spawn_camera(&mut world, Vec3::new(0.0, 6.0, 6.0), Vec3::ZERO);
    let light = world
        .spawn((
            PointLight {
                intensity: LuminousIntensity::Lumens(12000.0),
                range_m: 14.0,
                ..Default::default()
            },
            Transform::from_translation(Vec3::new(0.5, 4.5, 0.5)),
            volume(),
        ))
        .id();
    let checks = check_light(&mut world, &mut schedule, light, &[RenderMode::Forward]);
    assert_eq!(
        checks[0].counts.zpass + checks[0].counts.zfail,
        7,
        "floor, 3 boxes, 3 spheres"
    );
    assert_checks("overlapping", &checks, 4000, (0.03, 0.6));
}

/// The lower half of a UV sphere: a bowl, open at its rim.
fn bowl() -> MeshData {
    let mut m = primitives::uv_sphere(0.8, 32, 16);
    let lower: Vec<u32> = m
        .indices
        .chunks_exact(3)
        .filter(|t| {
            t.iter()
                .all(|&i| m.vertices[i as usize].position[1] <= 1e-4)
        })
        .flatten()
        .copied()
        .collect();
    m.indices = lower;
    m.name = "bowl".into();
    m
}

/// Open meshes (a bowl, a tilted card, and the floor itself) get per-triangle volumes: the
/// same shadows as the reference under a spot light and a sun.
#[test]
fn open_meshes_are_shadowed_correctly() {
    for kind in ["spot", "directional"] {
        let (mut world, mut schedule) = world(SIZE);
        spawn_mesh(
            &mut world,
            primitives::plane(20.0, 20.0),
            lambert(0.7),
            Transform::default(),
        );
        spawn_mesh(
            &mut world,
            bowl(),
            lambert(0.5),
            Transform::from_translation(Vec3::new(-1.0, 1.6, 0.0)),
        );
        spawn_mesh(
            &mut world,
            primitives::plane(1.2, 0.8),
            lambert(0.5),
            Transform {
                translation: Vec3::new(1.3, 1.2, 0.5),
                rotation: glam::Quat::from_rotation_z(0.5) * glam::Quat::from_rotation_x(0.3),
                ..Default::default()
            },
        );
        spawn_camera(&mut world, Vec3::new(0.0, 5.0, 6.0), Vec3::ZERO);
        let light = if kind == "spot" {
            let (spot, at) = stage_spot();
            world.spawn((spot, at, volume())).id()
        } else {
            world
                .spawn((
                    DirectionalLight {
                        illuminance_lux: 300.0,
                        ..Default::default()
                    },
                    Transform::looking_at(Vec3::new(2.0, 4.0, 1.5), Vec3::ZERO, Vec3::Y),
                    volume(),
                ))
                .id()
        };
        let checks = check_light(&mut world, &mut schedule, light, &[RenderMode::Forward]);
        assert_eq!(
            checks[0].counts.open, 3,
            "{kind}: floor, bowl, card are open"
        );
        assert_checks(&format!("open-{kind}"), &checks, 4000, (0.02, 0.6));
    }
}

/// The shipped showcase with every shadowed light switched to volumes: each light's V
/// against the reference, in Forward and Deferred.
#[test]
fn showcase_with_volumes_matches_the_reference() {
    let (mut world, mut schedule) = load_scene("showcase.ron", SIZE);
    let lights: Vec<Entity> = world
        .query::<(Entity, &ShadowSettings)>()
        .iter(&world)
        .filter(|(_, s)| s.enabled)
        .map(|(e, _)| e)
        .collect();
    assert!(lights.len() >= 4, "the showcase shadows several lights");
    for &l in &lights {
        world.get_mut::<ShadowSettings>(l).unwrap().technique = ShadowTechnique::Volume;
    }
    let modes = [RenderMode::Forward, RenderMode::Deferred];
    let checks = check_lights(&mut world, &mut schedule, &lights, &modes);
    assert_eq!(checks.len(), lights.len() * modes.len());
    let mut shadowed_somewhere = 0;
    for &l in &lights {
        let of_light: Vec<VolumeCheck> = checks.iter().filter(|c| c.light == l).cloned().collect();
        shadowed_somewhere += u32::from(of_light[0].shadowed > 0.01);
        assert_checks(&format!("showcase {l:?}"), &of_light, 300, (0.0, 1.0));
    }
    assert!(
        shadowed_somewhere >= 2,
        "the showcase has shadows to get right"
    );
}

/// One open mesh of `n` stacked cards over a floor under a sun straight down: floor pixels
/// under the stack are inside `n` volumes.
fn stack(n: u32) -> Vec<VolumeCheck> {
    let (mut world, mut schedule) = world(SIZE);
    spawn_mesh(
        &mut world,
        primitives::plane(20.0, 20.0),
        lambert(0.7),
        Transform::default(),
    );
    let card = primitives::plane(2.0, 2.0);
    let mut cards = MeshData {
        name: format!("{n} cards"),
        ..Default::default()
    };
    for k in 0..n {
        let base = cards.vertices.len() as u32;
        cards.vertices.extend(card.vertices.iter().map(|v| {
            let mut v = *v;
            v.position[1] += 0.002 * k as f32;
            v
        }));
        cards.indices.extend(card.indices.iter().map(|i| i + base));
    }
    spawn_mesh(
        &mut world,
        cards,
        lambert(0.5),
        Transform::from_translation(Vec3::new(0.0, 1.0, 0.0)),
    );
    spawn_camera(&mut world, Vec3::new(0.0, 5.0, 6.0), Vec3::ZERO);
    let light = world
        .spawn((
            DirectionalLight {
                illuminance_lux: 300.0,
                ..Default::default()
            },
            Transform::looking_at(Vec3::new(0.3, 10.0, 0.2), Vec3::ZERO, Vec3::Y),
            volume(),
        ))
        .id();
    check_light(&mut world, &mut schedule, light, &[RenderMode::Forward])
}

/// The 8-bit stencil counts modulo 256 (wrap ops): 255 overlapping volumes still count as
/// shadow; at exactly 256 the count wraps to 0 and the floor under the stack reads lit (the
/// documented limit: docs/shadow-volumes.md). 257 is shadow again.
#[test]
fn stencil_counts_wrap_at_256_overlapping_volumes() {
    for n in [255, 257] {
        assert_checks(&format!("stack {n}"), &stack(n), 4000, (0.02, 0.5));
    }
    let wrapped = stack(256);
    println!(
        "volume stack 256: vis_frac_over_half {:.4} in_shadow {:.3}",
        wrapped[0].vis.fraction, wrapped[0].shadowed
    );
    assert!(
        wrapped[0].vis.fraction > 0.5 * wrapped[0].shadowed,
        "256 volumes wrap to 0: the stack's shadow reads lit"
    );
}

/// Stencil fill (volume pixels rasterized per screen pixel, `Renderer::shadow_volume_fill`)
/// of the sphere-and-cube stage under the spot, at 960×540 and 1920×1080: a ratio, so the
/// same at both sizes (within 3 %), and not nothing (measured 2.494 at both).
#[test]
fn stencil_fill_is_measured_per_screen_pixel() {
    let (mut world, mut schedule, _, _) = sphere_over_plane("spot", volume());
    let mut fills = Vec::new();
    for size in [UVec2::new(960, 540), UVec2::new(1920, 1080)] {
        world.insert_resource(ViewportSize(size));
        let mut r = renderer();
        frame_in(&mut r, RenderMode::Forward, &mut world, &mut schedule);
        let fill = r.shadow_volume_fill().expect("a volume frame");
        println!("volume stencil_fill {}x{} = {fill:.3}", size.x, size.y);
        fills.push(fill);
    }
    assert!(fills[0] > 0.05 && fills[0].is_finite(), "{fills:?}");
    assert!((fills[1] / fills[0] - 1.0).abs() < 0.03, "{fills:?}");
}
