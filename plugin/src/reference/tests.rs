//! Reference-renderer tests against closed-form answers. Test worlds are built with the
//! plugin's own API (components + `add_plugin` + `schedule.run`), so the ECS input path is
//! exercised too. Images are small so the set runs in about a second in the dev profile.

use bevy_ecs::prelude::*;
use glam::{DVec3, UVec2, Vec3};

use super::*;
use crate::camera::ViewportSize;
use crate::mesh::{MeshData, primitives};
use crate::prelude::*;

fn app(viewport: UVec2) -> (World, Schedule) {
    let mut world = World::new();
    let mut schedule = Schedule::default();
    add_plugin(&mut world, &mut schedule);
    world.insert_resource(ViewportSize(viewport));
    (world, schedule)
}

fn spawn_mesh(
    world: &mut World,
    mesh: MeshData,
    material: Material,
    transform: Transform,
) -> Entity {
    let id = world.resource_mut::<MeshStore>().add(mesh);
    world.spawn((Mesh3d(id), material, transform)).id()
}

fn lambert(rgb: Vec3) -> Material {
    Material {
        base_color: rgb.extend(1.0),
        metallic: 0.0,
        reflectance: 0.0,
        roughness: 0.5,
        ..Default::default()
    }
}

fn render(
    world: &mut World,
    schedule: &mut Schedule,
    samples: u32,
) -> (ReferenceScene, ReferenceImage) {
    schedule.run(world);
    let scene = ReferenceScene::from_world(world).expect("scene");
    let options = ReferenceOptions {
        samples_per_light: samples,
        ..ReferenceOptions::matching(&scene)
    };
    let image = trace(&scene, &options);
    (scene, image)
}

/// (1) Lambertian plane under one point light: L = E·albedo/π with E = I·cosθ/r²·window(r),
/// computed here independently of `shading` and of the tracer's ray set-up.
#[test]
fn reference_lambert_plane_matches_analytic_point_light() {
    let (mut world, mut schedule) = app(UVec2::new(64, 64));
    world.spawn((
        Camera::default(),
        Transform::looking_at(Vec3::new(0.0, 3.0, 4.0), Vec3::ZERO, Vec3::Y),
    ));
    let albedo = Vec3::new(0.6, 0.5, 0.4);
    let plane = spawn_mesh(
        &mut world,
        primitives::plane(200.0, 200.0),
        lambert(albedo),
        Transform::IDENTITY,
    );
    let (light_pos, color, cd, range) = (
        Vec3::new(0.5, 2.0, -0.3),
        Vec3::new(1.0, 0.9, 0.8),
        500.0f32,
        30.0f32,
    );
    world.spawn((
        PointLight {
            color,
            intensity: LuminousIntensity::Candela(cd),
            range_m: range,
            radius_m: 0.0,
        },
        Transform::from_translation(light_pos),
    ));
    let (scene, image) = render(&mut world, &mut schedule, 4);
    assert_eq!(image.light_entities.len(), 1);
    let plane_draw = scene
        .draws
        .iter()
        .position(|d| d.entity == Some(plane))
        .unwrap() as u32;

    let view = world.resource::<ExtractedView>();
    let world_from_clip = view.clip_from_world.as_dmat4().inverse();
    for (x, y) in [(32, 32), (5, 60), (60, 40), (20, 25), (45, 10), (0, 63)] {
        let i = image.index(x, y);
        let ndc = (x as f64 + 0.5) / 64.0 * 2.0 - 1.0;
        let ndc_y = 1.0 - (y as f64 + 0.5) / 64.0 * 2.0;
        let a = world_from_clip.project_point3(DVec3::new(ndc, ndc_y, 1.0));
        let b = world_from_clip.project_point3(DVec3::new(ndc, ndc_y, 0.5));
        let p = a + (b - a) * (-a.y / (b.y - a.y));
        let to = light_pos.as_dvec3() - p;
        let r2 = to.length_squared();
        let cos = to.y / r2.sqrt();
        let q = r2 / (range as f64 * range as f64);
        let window = (1.0 - q * q).clamp(0.0, 1.0).powi(2);
        let e = cd as f64 * cos / r2 * window;
        assert_eq!(image.hit_draw[i], plane_draw);
        assert!((DVec3::from_array(image.position[i].map(f64::from)) - p).length() < 1e-4);
        for c in 0..3 {
            let expected = e * (color[c] * albedo[c]) as f64 / std::f64::consts::PI;
            let got = image.radiance[i][c] as f64;
            assert!(
                expected > 0.1,
                "pixel ({x},{y}) should be lit, expected {expected}"
            );
            assert!(
                ((got - expected) / expected).abs() < 1e-4,
                "pixel ({x},{y}) ch {c}: {got} vs {expected}"
            );
        }
        // Shadow rays leave the plane cleanly: no self-shadowing.
        assert_eq!(image.visibility[0][i], 1.0);
        assert_eq!(image.radiance[i], image.unshadowed[i]);
    }
}

/// (2) A sphere between a point light (radius 0) and a plane: V = 0 exactly where the segment
/// from the plane point to the light passes through the sphere, 1 where it clearly misses.
#[test]
fn reference_sphere_shadow_is_exact_for_a_point_light() {
    let (mut world, mut schedule) = app(UVec2::new(64, 64));
    world.spawn((
        Camera::default(),
        Transform::looking_at(Vec3::new(3.0, 5.0, 3.0), Vec3::new(1.4, 0.0, 0.0), Vec3::Y),
    ));
    let plane = spawn_mesh(
        &mut world,
        primitives::plane(40.0, 40.0),
        lambert(Vec3::splat(0.5)),
        Transform::IDENTITY,
    );
    let (center, radius) = (Vec3::new(0.8, 2.0, 0.0), 0.5f32);
    spawn_mesh(
        &mut world,
        primitives::uv_sphere(radius, 32, 16),
        lambert(Vec3::ONE),
        Transform::from_translation(center),
    );
    let light = Vec3::new(0.0, 4.0, 0.0);
    world.spawn((
        PointLight {
            intensity: LuminousIntensity::Candela(100.0),
            range_m: 50.0,
            radius_m: 0.0,
            ..Default::default()
        },
        Transform::from_translation(light),
    ));
    let (scene, image) = render(&mut world, &mut schedule, 1);
    let plane_draw = scene
        .draws
        .iter()
        .position(|d| d.entity == Some(plane))
        .unwrap() as u32;
    // The tessellated sphere lies between its inscribed sphere (≥ 0.97 r for 32×16) and r.
    let (r_in, r_out) = (0.97 * 0.98 * radius, 1.02 * radius);
    let (mut inside, mut outside) = (0, 0);
    for i in 0..image.radiance.len() {
        if image.hit_draw[i] != plane_draw {
            continue;
        }
        let p = Vec3::from_array(image.position[i]);
        let seg = light - p;
        let s = ((center - p).dot(seg) / seg.length_squared()).clamp(0.0, 1.0);
        let d = (p + seg * s - center).length();
        let v = image.visibility[0][i];
        if d < r_in {
            inside += 1;
            assert_eq!(v, 0.0, "pixel {i} at {p} is in the umbra");
            assert_eq!(image.radiance[i], [0.0; 3]);
        } else if d > r_out {
            outside += 1;
            assert_eq!(v, 1.0, "pixel {i} at {p} is lit");
        }
    }
    assert!(
        inside > 40 && outside > 1000,
        "inside {inside}, outside {outside}"
    );
}

/// Fraction of a uniformly bright disc on the lit side of a straight occluder edge whose
/// projection lies at `s` disc radii from the centre (s = −1: fully lit, s = 1: umbra).
fn disc_visible_fraction(s: f64) -> f64 {
    let s = s.clamp(-1.0, 1.0);
    (s.acos() - s * (1.0 - s * s).sqrt()) / std::f64::consts::PI
}

/// (3) Spherical light of radius R at height H above a straight edge at height h: the
/// penumbra on the ground is w = 2R·h/(H−h) wide. Measured as the 0–100 % width along x:
/// from the last pixel with V > 0 (every such pixel sees part of the light, so it is outside
/// the umbra) to the last with V < 1 (some ray blocked, so inside the penumbra). Both are
/// one-sided, so the measured width can only be smaller than the true one, by the gap
/// between the outermost light samples and the light's rim.
#[test]
fn reference_penumbra_width_matches_similar_triangles() {
    let (w_px, h_px) = (256u32, 8u32);
    let (mut world, mut schedule) = app(UVec2::new(w_px, h_px));
    let (cam_h, half_view) = (0.5f32, 0.08f32);
    let fov_y = 2.0 * (half_view / cam_h / (w_px as f32 / h_px as f32)).atan();
    world.spawn((
        Camera {
            fov_y_rad: fov_y,
            near_m: 0.05,
            ..Default::default()
        },
        Transform::looking_at(Vec3::new(0.0, cam_h, 0.0), Vec3::ZERO, Vec3::NEG_Z),
    ));
    spawn_mesh(
        &mut world,
        primitives::plane(4.0, 4.0),
        lambert(Vec3::splat(0.5)),
        Transform::IDENTITY,
    );
    let (r, h_light, h_edge) = (0.2f32, 5.0f32, 1.0f32);
    // Occluder: a 10 × 10 m sheet at height h covering x ∈ [−10, 0]; its edge is x = 0.
    let sheet = Transform::from_translation(Vec3::new(-5.0, h_edge, 0.0));
    spawn_mesh(
        &mut world,
        primitives::plane(10.0, 10.0),
        lambert(Vec3::splat(0.5)),
        sheet,
    );
    world.spawn((
        PointLight {
            intensity: LuminousIntensity::Candela(1000.0),
            range_m: 100.0,
            radius_m: r,
            ..Default::default()
        },
        Transform::from_translation(Vec3::new(0.0, h_light, 0.0)),
    ));
    let (_, image) = render(&mut world, &mut schedule, 1024);
    let expected = 2.0 * r * h_edge / (h_light - h_edge);

    let (mut umbra_edge, mut lit_edge) = (f32::INFINITY, f32::NEG_INFINITY);
    let (mut err_sum, mut err_max, mut count) = (0.0f64, 0.0f64, 0);
    for i in 0..image.radiance.len() {
        let x = image.position[i][0];
        let v = image.visibility[0][i];
        if v > 0.0 {
            umbra_edge = umbra_edge.min(x);
        }
        if v < 1.0 {
            lit_edge = lit_edge.max(x);
        }
        // Shape check: V follows the visible fraction of the light's disc.
        let err = (v as f64 - disc_visible_fraction(-2.0 * x as f64 / expected as f64)).abs();
        err_sum += err;
        err_max = err_max.max(err);
        count += 1;
    }
    let measured = lit_edge - umbra_edge;
    // The 5–95 % width: the disc model predicts 0.805·w (A(s) = 0.05 at s = 0.805).
    let row = &image.visibility[0][(w_px * (h_px / 2)) as usize..(w_px * (h_px / 2 + 1)) as usize];
    let xs: Vec<f32> = (0..w_px)
        .map(|x| image.position[(w_px * (h_px / 2) + x) as usize][0])
        .collect();
    let cross = |level: f32| {
        let k = row.iter().position(|&v| v >= level).unwrap();
        let t = (level - row[k - 1]) / (row[k] - row[k - 1]);
        xs[k - 1] + (xs[k] - xs[k - 1]) * t
    };
    let w_5_95 = cross(0.95) - cross(0.05);
    println!(
        "penumbra: expected {expected:.4} m, 0-100% {measured:.4} m ({:+.2}%), 5-95% {w_5_95:.4} m, |V - disc model| mean {:.4} max {:.4}, {:.2} Mrays/s",
        (measured / expected - 1.0) * 100.0,
        err_sum / count as f64,
        err_max,
        image.stats.rays_per_second() / 1e6
    );
    assert!(
        (measured / expected - 1.0).abs() < 0.05,
        "0-100% width {measured} vs {expected}"
    );
    assert!(
        (w_5_95 / (0.8054 * expected) - 1.0).abs() < 0.03,
        "5-95% width {w_5_95}"
    );
    assert!(
        (0.5 * (lit_edge + umbra_edge)).abs() < 0.05 * expected,
        "penumbra centred on the edge's shadow"
    );
    let err_mean = err_sum / count as f64;
    assert!(
        err_mean < 0.01 && err_max < 0.05,
        "V profile: mean {err_mean} max {err_max}"
    );
}

/// Lights come from the components, not from the culled `FrameLights`; invalid lights and
/// "shadows: false" behave as documented; tracing is deterministic.
#[test]
fn reference_reads_all_valid_lights_and_is_deterministic() {
    let (mut world, mut schedule) = app(UVec2::new(24, 16));
    world.spawn((
        Camera::default(),
        Transform::looking_at(Vec3::new(0.0, 3.0, 4.0), Vec3::ZERO, Vec3::Y),
    ));
    spawn_mesh(
        &mut world,
        primitives::plane(50.0, 50.0),
        lambert(Vec3::splat(0.5)),
        Transform::IDENTITY,
    );
    spawn_mesh(
        &mut world,
        primitives::cuboid(Vec3::ONE),
        Material::default(),
        Transform::from_translation(Vec3::Y),
    );
    world.spawn(AmbientLight {
        color: Vec3::ONE,
        intensity_nits: 2.0,
    });
    world.spawn((
        DirectionalLight::default(),
        Transform::looking_at(Vec3::ZERO, Vec3::new(-1.0, -2.0, -0.5), Vec3::Y),
    ));
    // Behind the camera, but its range reaches into the view: lights and shadows the scene.
    let behind = world
        .spawn((
            PointLight {
                range_m: 20.0,
                radius_m: 0.1,
                ..Default::default()
            },
            Transform::from_translation(Vec3::new(0.0, 3.0, 8.0)),
        ))
        .id();
    // Out of view: culled from FrameLights, still part of the scene (contributing nothing).
    let far = world
        .spawn((
            PointLight {
                range_m: 10.0,
                ..Default::default()
            },
            Transform::from_translation(Vec3::new(0.0, 0.0, 100.0)),
        ))
        .id();
    world.spawn((
        PointLight {
            range_m: -1.0,
            ..Default::default()
        },
        Transform::default(),
    ));
    world.spawn((
        SpotLight {
            mode: SpotMode::Hard,
            radius_m: 0.05,
            ..Default::default()
        },
        Transform::looking_at(Vec3::new(1.0, 3.0, 0.0), Vec3::ZERO, Vec3::Y),
    ));
    let (scene, image) = render(&mut world, &mut schedule, 4);
    assert_eq!(world.resource::<FrameLights>().culled, 1);
    assert_eq!(
        scene.lights.len(),
        4,
        "directional + 3 valid punctual lights, the invalid one skipped"
    );
    // Point lights in `Entity` order (bevy's `Ord`, which need not be spawn order).
    let mut points = [behind, far];
    points.sort();
    assert_eq!(image.light_entities[1..3], points.map(Some));
    let far_index = image
        .light_entities
        .iter()
        .position(|&e| e == Some(far))
        .unwrap();
    let behind_index = image
        .light_entities
        .iter()
        .position(|&e| e == Some(behind))
        .unwrap();
    assert!(
        image.visibility[far_index].iter().all(|&v| v == 1.0),
        "the far light reaches no pixel"
    );
    assert_eq!(scene.ambient_nits, Vec3::splat(2.0));
    assert!(image.visibility.iter().all(|v| v.len() == 24 * 16));
    assert!(
        image.visibility[behind_index].iter().any(|&v| v < 1.0),
        "the cube shadows the light behind the camera"
    );

    let again = trace(
        &scene,
        &ReferenceOptions {
            samples_per_light: 4,
            ..ReferenceOptions::matching(&scene)
        },
    );
    assert_eq!(again.radiance, image.radiance);
    let flat = trace(
        &scene,
        &ReferenceOptions {
            shadows: false,
            ..ReferenceOptions::matching(&scene)
        },
    );
    assert_eq!(flat.radiance, flat.unshadowed);
    assert_eq!(flat.unshadowed, image.unshadowed);
    assert!(flat.visibility.iter().flatten().all(|&v| v == 1.0));
    assert_eq!(flat.stats.shadow_rays, 0);
}
