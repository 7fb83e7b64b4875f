//! `stress [--quick] [--soak N]`: hostile scenes in every render mode.
//!
//! Consumes nothing but the plugin; produces one line per scene and mode,
//! `stress scene=<name> mode=<mode> nonfinite_pixels=<n> validation_errors=<n> warnings=<n> ms=<t>`,
//! where `nonfinite_pixels` counts pixels of the linear HDR target (`Renderer::read_hdr`) with an
//! Inf/NaN channel and `validation_errors` the wgpu errors the renderer's uncaptured-error sink
//! caught during that scene and mode. Warnings (refused lights, overflowing light lists, lowered
//! or dropped shadow views) are allowed; each distinct one is said once, in words, at the end.
//! Exits non-zero when any line has a non-zero first two counts. `--soak N` runs the soak
//! instead (see `soak`).

use std::collections::BTreeSet;

use antumbra::prelude::*;
use antumbra::render::{RenderMode, Renderer};
use antumbra::scene::format::{Orientation, SceneDesc};
use glam::{UVec2, Vec3};

use crate::args::StressArgs;
use crate::setup::Game;

// Shared with tests/robust.rs (included there by path), so it uses only the plugin's API.
#[path = "soak.rs"]
pub mod soak;

/// One hostile scene: a name, its image size and how to fill a fresh world.
pub struct Scene {
    pub name: &'static str,
    pub size: UVec2,
    pub build: fn(&mut Game),
}

/// The scene set. `quick` shrinks the costly ones (light counts stay what the name says).
pub fn scenes(quick: bool) -> Vec<Scene> {
    let small = if quick {
        UVec2::new(96, 64)
    } else {
        UVec2::new(320, 180)
    };
    let big = UVec2::new(4096, 4096);
    vec![
        Scene {
            name: "far-from-origin",
            size: small,
            build: far_from_origin,
        },
        Scene {
            name: "huge-intensity",
            size: small,
            build: huge_intensity,
        },
        Scene {
            name: "tiny-intensity",
            size: small,
            build: tiny_intensity,
        },
        Scene {
            name: "zero-and-huge-ranges",
            size: small,
            build: ranges,
        },
        Scene {
            name: "extreme-spot-angles",
            size: small,
            build: spot_angles,
        },
        Scene {
            name: "light-parallel-up",
            size: small,
            build: light_parallel_up,
        },
        Scene {
            name: "100k-lights",
            size: UVec2::new(64, 64),
            build: hundred_k_lights,
        },
        Scene {
            name: "1000-shadowed-spots",
            size: UVec2::new(64, 64),
            build: thousand_shadowed_spots,
        },
        Scene {
            name: "degenerate-geometry",
            size: small,
            build: degenerate_geometry,
        },
        Scene {
            name: "camera-inside-lights",
            size: small,
            build: camera_inside_lights,
        },
        Scene {
            name: "near-1e-4-far-1e5",
            size: small,
            build: near_and_far,
        },
        Scene {
            name: "nonfinite-transforms",
            size: small,
            build: nonfinite_transforms,
        },
        Scene {
            name: "cascade-boundaries",
            size: small,
            build: cascade_boundaries,
        },
        Scene {
            name: "resize-1x1",
            size: UVec2::new(1, 1),
            build: base_scene,
        },
        Scene {
            name: "resize-4096x4096",
            size: big,
            build: base_scene,
        },
    ]
}

/// Spawns a camera at `eye` looking at `target`.
fn camera(game: &mut Game, eye: Vec3, target: Vec3, near_m: f32) {
    game.world.spawn((
        Camera {
            near_m,
            exposure: Exposure::Ev100(9.0),
            ..Default::default()
        },
        Transform::looking_at(eye, target, Vec3::Y),
    ));
}

/// A floor, a cube and a sphere around `origin`, through the scene loader (so meshes are real).
fn props(game: &mut Game, origin: Vec3) {
    use antumbra::scene::format::{MeshDesc, ObjectDesc};
    let object = |name: &str, mesh, position: Vec3| ObjectDesc {
        name: name.into(),
        mesh,
        casts_shadows: true,
        receives_shadows: true,
        material: None,
        position: origin + position,
        orientation: Orientation::default(),
        scale: Vec3::ONE,
    };
    let mut desc = empty_desc();
    desc.objects = vec![
        object("floor", MeshDesc::Plane(20.0, 20.0), Vec3::ZERO),
        object(
            "cube",
            MeshDesc::Cube(1.0, 1.0, 1.0),
            Vec3::new(-1.0, 0.5, 0.0),
        ),
        object("sphere", MeshDesc::Sphere(0.6), Vec3::new(1.2, 0.6, 0.5)),
    ];
    antumbra::scene::spawn_scene(&mut game.world, &desc, std::path::Path::new("."))
        .expect("generated props are valid");
}

fn empty_desc() -> SceneDesc {
    let mut d = antumbra::scene::many_lights_scene(0);
    d.objects.clear();
    d.lights.clear();
    d
}

fn point(game: &mut Game, p: Vec3, cd: f32, range_m: f32) {
    game.world.spawn((
        PointLight {
            intensity: LuminousIntensity::Candela(cd),
            range_m,
            ..Default::default()
        },
        Transform::from_translation(p),
    ));
}

fn spot(game: &mut Game, p: Vec3, target: Vec3, outer_deg: f32, inner_deg: f32, mode: SpotMode) {
    game.world.spawn((
        SpotLight {
            intensity: LuminousIntensity::Candela(500.0),
            range_m: 12.0,
            inner_angle_rad: inner_deg.to_radians(),
            outer_angle_rad: outer_deg.to_radians(),
            mode,
            ..Default::default()
        },
        Transform::looking_at(p, target, Vec3::Y),
    ));
}

fn sun(game: &mut Game, lux: f32, dir: Vec3) {
    game.world.spawn((
        DirectionalLight {
            illuminance_lux: lux,
            ..Default::default()
        },
        Transform::looking_at(Vec3::ZERO, dir, Vec3::Y),
    ));
}

pub fn base_scene(game: &mut Game) {
    props(game, Vec3::ZERO);
    camera(game, Vec3::new(0.0, 3.0, 6.0), Vec3::ZERO, 0.1);
    point(game, Vec3::new(0.0, 2.0, 1.0), 100.0, 8.0);
    spot(
        game,
        Vec3::new(2.0, 3.0, 2.0),
        Vec3::ZERO,
        30.0,
        20.0,
        SpotMode::Smooth,
    );
    sun(game, 2000.0, Vec3::new(-0.3, -1.0, -0.2));
}

fn far_from_origin(game: &mut Game) {
    let o = Vec3::new(1.0e6, 0.0, 1.0e6);
    props(game, o);
    camera(game, o + Vec3::new(0.0, 3.0, 6.0), o, 0.1);
    point(game, o + Vec3::new(0.0, 2.0, 1.0), 100.0, 8.0);
    spot(
        game,
        o + Vec3::new(2.0, 3.0, 2.0),
        o,
        30.0,
        20.0,
        SpotMode::Smooth,
    );
    sun(game, 2000.0, Vec3::new(-0.3, -1.0, -0.2));
    shadow_all(game);
}

fn huge_intensity(game: &mut Game) {
    props(game, Vec3::ZERO);
    camera(game, Vec3::new(0.0, 3.0, 6.0), Vec3::ZERO, 0.1);
    sun(game, 1.0e9, Vec3::new(-0.3, -1.0, -0.2));
    point(game, Vec3::new(0.0, 1.0, 0.9), 1.0e9, 8.0);
    // Sixteen overlapping 1e9 cd lights: additive modes sum sixteen saturated contributions.
    for i in 0..16 {
        point(game, Vec3::new(0.1 * i as f32 - 0.8, 0.3, 2.0), 1.0e9, 8.0);
    }
    spot(
        game,
        Vec3::new(1.2, 1.2, 1.2),
        Vec3::new(1.2, 0.6, 0.5),
        20.0,
        10.0,
        SpotMode::Hard,
    );
    shadow_all(game);
}

fn tiny_intensity(game: &mut Game) {
    props(game, Vec3::ZERO);
    camera(game, Vec3::new(0.0, 3.0, 6.0), Vec3::ZERO, 0.1);
    sun(game, 1.0e-3, Vec3::new(-0.3, -1.0, -0.2));
    point(game, Vec3::new(0.0, 2.0, 1.0), 1.0e-3, 8.0);
    // Denormal intensities: the f32 path must not produce NaN from 0·Inf.
    point(game, Vec3::new(-1.0, 1.0, 1.0), 1.0e-40, 8.0);
}

fn ranges(game: &mut Game) {
    props(game, Vec3::ZERO);
    camera(game, Vec3::new(0.0, 3.0, 6.0), Vec3::ZERO, 0.1);
    point(game, Vec3::new(0.0, 1.0, 0.0), 100.0, 0.0); // refused: range must be > 0
    point(game, Vec3::new(0.5, 0.7, 0.5), 100.0, 1.0e-6);
    point(game, Vec3::new(-0.5, 0.7, 0.5), 100.0, 1.0e-30);
    point(game, Vec3::new(-1.5, 2.0, 1.5), 100.0, 1.0e30);
    point(game, Vec3::new(1.5, 2.0, -1.5), 100.0, f32::MAX);
    shadow_all(game);
}

fn spot_angles(game: &mut Game) {
    props(game, Vec3::ZERO);
    camera(game, Vec3::new(0.0, 3.0, 6.0), Vec3::ZERO, 0.1);
    spot(
        game,
        Vec3::new(0.0, 3.0, 0.0),
        Vec3::ZERO,
        0.001,
        0.0005,
        SpotMode::Smooth,
    );
    spot(
        game,
        Vec3::new(1.0, 3.0, 0.0),
        Vec3::new(1.0, 0.0, 0.0),
        0.001,
        0.001,
        SpotMode::Hard,
    );
    spot(
        game,
        Vec3::new(-1.0, 2.0, 0.0),
        Vec3::new(-1.0, 0.0, 0.0),
        89.9,
        89.8,
        SpotMode::Smooth,
    );
    spot(
        game,
        Vec3::new(-2.0, 2.0, 1.0),
        Vec3::new(-2.0, 0.0, 1.0),
        89.9,
        0.0,
        SpotMode::Hard,
    );
    shadow_all(game);
}

fn light_parallel_up(game: &mut Game) {
    props(game, Vec3::ZERO);
    // Camera straight down: its forward ∥ up.
    camera(game, Vec3::new(0.0, 8.0, 0.0), Vec3::ZERO, 0.1);
    sun(game, 5000.0, Vec3::NEG_Y);
    sun(game, 500.0, Vec3::Y);
    spot(
        game,
        Vec3::new(0.0, 3.0, 0.0),
        Vec3::ZERO,
        30.0,
        20.0,
        SpotMode::Smooth,
    );
    spot(
        game,
        Vec3::new(1.0, 0.1, 0.0),
        Vec3::new(1.0, 5.0, 0.0),
        30.0,
        20.0,
        SpotMode::Hard,
    );
    shadow_all(game);
}

fn hundred_k_lights(game: &mut Game) {
    props(game, Vec3::ZERO);
    camera(game, Vec3::new(0.0, 6.0, 9.0), Vec3::ZERO, 0.1);
    let mut s = 0x9e37_79b9u32;
    let mut rnd = move || {
        s ^= s << 13;
        s ^= s >> 17;
        s ^= s << 5;
        s as f32 / u32::MAX as f32
    };
    let batch: Vec<_> = (0..100_000)
        .map(|_| {
            let p = Vec3::new(rnd() * 16.0 - 8.0, rnd() * 2.0 + 0.1, rnd() * 16.0 - 8.0);
            (
                PointLight {
                    intensity: LuminousIntensity::Candela(0.05),
                    range_m: 1.0 + rnd() * 2.0,
                    color: Vec3::new(rnd(), rnd(), rnd()),
                    ..Default::default()
                },
                Transform::from_translation(p),
            )
        })
        .collect();
    game.world.spawn_batch(batch);
}

fn thousand_shadowed_spots(game: &mut Game) {
    props(game, Vec3::ZERO);
    camera(game, Vec3::new(0.0, 6.0, 9.0), Vec3::ZERO, 0.1);
    for i in 0..1000 {
        let (x, z) = ((i % 32) as f32 * 0.5 - 8.0, (i / 32) as f32 * 0.5 - 8.0);
        let p = Vec3::new(x, 3.0, z);
        game.world.spawn((
            SpotLight {
                intensity: LuminousIntensity::Candela(5.0),
                range_m: 6.0,
                ..Default::default()
            },
            Transform::looking_at(p, Vec3::new(x, 0.0, z + 0.1), Vec3::Y),
            ShadowSettings {
                resolution: 1024,
                ..Default::default()
            },
        ));
    }
}

fn degenerate_geometry(game: &mut Game) {
    use antumbra::mesh::{MeshData, MeshStore, Vertex};
    props(game, Vec3::ZERO);
    camera(game, Vec3::new(0.0, 3.0, 6.0), Vec3::ZERO, 0.1);
    base_lights(game);
    let v = |p: [f32; 3], n: [f32; 3]| Vertex {
        position: p,
        normal: n,
        uv: [0.0, 0.0],
    };
    let mesh = MeshData {
        name: "degenerate".into(),
        vertices: vec![
            // A zero-area triangle (all three on a line) and one collapsed to a point.
            v([0.0, 0.0, 0.0], [0.0, 1.0, 0.0]),
            v([1.0, 0.0, 0.0], [0.0, 1.0, 0.0]),
            v([2.0, 0.0, 0.0], [0.0, 1.0, 0.0]),
            v([0.5, 0.5, 0.5], [0.0, 0.0, 0.0]),
            // A proper triangle with zero-length and denormal normals.
            v([-1.0, 0.0, 0.0], [0.0, 0.0, 0.0]),
            v([0.0, 1.0, 0.0], [1.0e-40, 0.0, 0.0]),
            v([1.0, 1.0, 0.0], [0.0, -1.0e-39, 0.0]),
        ],
        indices: vec![0, 1, 2, 3, 3, 3, 4, 5, 6],
        tangents: Vec::new(),
    };
    let id = game.world.resource_mut::<MeshStore>().add(mesh);
    for (t, s) in [
        (Vec3::new(0.0, 1.0, 1.0), Vec3::ONE),
        (Vec3::new(-1.5, 1.0, 1.0), Vec3::new(3.0, 0.01, 1.0)),
        (Vec3::new(1.5, 1.0, 1.0), Vec3::new(-1.0, 2.0, 1.0)),
        (Vec3::new(0.0, 2.0, 0.0), Vec3::new(-1.0, -1.0, -1.0)),
        (Vec3::new(0.0, 2.0, 2.0), Vec3::ZERO),
        (Vec3::new(0.0, 2.0, 2.0), Vec3::new(1.0e-20, 1.0, 1.0)),
    ] {
        game.world.spawn((
            antumbra::mesh::Mesh3d(id),
            Material::default(),
            Transform::from_translation(t).with_scale(s),
        ));
    }
    shadow_all(game);
}

/// Puts default shadow settings on every light that has none: the shadow views of hostile
/// lights (huge ranges, 89.9° cones, light ∥ up, 10⁶ m away) must stay finite too.
fn shadow_all(game: &mut Game) {
    let mut q = game.world.query_filtered::<bevy_ecs::entity::Entity, (
        bevy_ecs::query::Or<(
            bevy_ecs::query::With<PointLight>,
            bevy_ecs::query::With<SpotLight>,
            bevy_ecs::query::With<DirectionalLight>,
        )>,
        bevy_ecs::query::Without<ShadowSettings>,
    )>();
    let lights: Vec<_> = q.iter(&game.world).collect();
    for e in lights {
        game.world.entity_mut(e).insert(ShadowSettings {
            resolution: 256,
            ..Default::default()
        });
    }
}

/// A sun with 4 cascades over a long floor seen at a grazing angle: every split (and its
/// blend band) crosses the image, and the camera sits exactly at a split distance from a cube.
fn cascade_boundaries(game: &mut Game) {
    use antumbra::scene::format::{MeshDesc, ObjectDesc};
    let mut desc = empty_desc();
    desc.objects = vec![ObjectDesc {
        name: "long floor".into(),
        mesh: MeshDesc::Plane(40.0, 400.0),
        casts_shadows: true,
        receives_shadows: true,
        material: None,
        position: Vec3::new(0.0, 0.0, -150.0),
        orientation: Orientation::default(),
        scale: Vec3::ONE,
    }];
    antumbra::scene::spawn_scene(&mut game.world, &desc, std::path::Path::new(".")).expect("valid");
    props(game, Vec3::ZERO);
    camera(
        game,
        Vec3::new(0.0, 1.0, 4.0),
        Vec3::new(0.0, 0.0, -100.0),
        0.1,
    );
    game.world.spawn((
        DirectionalLight {
            illuminance_lux: 5000.0,
            ..Default::default()
        },
        Transform::looking_at(Vec3::ZERO, Vec3::new(-0.4, -1.0, -0.3), Vec3::Y),
        ShadowSettings {
            resolution: 512,
            ..Default::default()
        },
    ));
    // Light ∥ up with cascades: the cascade basis must not degenerate.
    game.world.spawn((
        DirectionalLight {
            illuminance_lux: 100.0,
            ..Default::default()
        },
        Transform::looking_at(Vec3::ZERO, Vec3::NEG_Y, Vec3::Y),
        ShadowSettings {
            resolution: 256,
            ..Default::default()
        },
    ));
}

/// Lights and meshes whose transforms hold NaN/Inf or a zero scale (a game bug the plugin
/// must contain: such entities are left out, the rest of the frame renders).
fn nonfinite_transforms(game: &mut Game) {
    base_scene(game);
    let bad = [
        Transform::from_translation(Vec3::new(f32::NAN, 1.0, 0.0)),
        Transform::from_translation(Vec3::new(f32::INFINITY, 1.0, 0.0)),
        Transform::from_translation(Vec3::new(0.0, 1.0, 0.0)).with_scale(Vec3::ZERO),
        Transform::from_translation(Vec3::new(0.0, 1.0, 0.0)).with_scale(Vec3::splat(f32::NAN)),
        Transform {
            rotation: glam::Quat::from_xyzw(0.0, 0.0, 0.0, 0.0),
            ..Transform::from_translation(Vec3::new(0.5, 1.0, 0.0))
        },
    ];
    let cube = {
        let mut store = game.world.resource_mut::<antumbra::mesh::MeshStore>();
        store.add(antumbra::mesh::primitives::cuboid(Vec3::ONE))
    };
    for t in bad {
        game.world.spawn((
            PointLight {
                range_m: 5.0,
                ..Default::default()
            },
            t,
        ));
        game.world
            .spawn((SpotLight::default(), t, ShadowSettings::default()));
        game.world
            .spawn((antumbra::mesh::Mesh3d(cube), Material::default(), t));
    }
}

fn base_lights(game: &mut Game) {
    point(game, Vec3::new(0.0, 2.0, 1.0), 100.0, 8.0);
    spot(
        game,
        Vec3::new(2.0, 3.0, 2.0),
        Vec3::ZERO,
        30.0,
        20.0,
        SpotMode::Smooth,
    );
    sun(game, 2000.0, Vec3::new(-0.3, -1.0, -0.2));
}

fn camera_inside_lights(game: &mut Game) {
    props(game, Vec3::ZERO);
    let eye = Vec3::new(0.0, 1.5, 3.0);
    camera(game, eye, Vec3::ZERO, 0.1);
    // The camera sits inside a point light's range sphere, on a light, and inside a spot cone.
    point(game, eye + Vec3::new(0.2, 0.0, 0.0), 50.0, 10.0);
    point(game, eye, 50.0, 4.0);
    spot(
        game,
        eye + Vec3::new(0.0, 0.5, 1.0),
        Vec3::ZERO,
        40.0,
        30.0,
        SpotMode::Smooth,
    );
    spot(
        game,
        eye,
        Vec3::new(0.0, 0.0, 0.0),
        25.0,
        20.0,
        SpotMode::Hard,
    );
    shadow_all(game);
}

fn near_and_far(game: &mut Game) {
    use antumbra::scene::format::{MeshDesc, ObjectDesc};
    props(game, Vec3::ZERO);
    camera(
        game,
        Vec3::new(0.0, 1.0, 3.0),
        Vec3::new(0.0, 1.0, -1.0e5),
        1.0e-4,
    );
    base_lights(game);
    let mut desc = empty_desc();
    desc.objects = vec![ObjectDesc {
        name: "far wall".into(),
        mesh: MeshDesc::Cube(2.0e4, 2.0e4, 10.0),
        casts_shadows: true,
        receives_shadows: true,
        material: None,
        position: Vec3::new(0.0, 0.0, -1.0e5),
        orientation: Orientation::default(),
        scale: Vec3::ONE,
    }];
    antumbra::scene::spawn_scene(&mut game.world, &desc, std::path::Path::new(".")).expect("valid");
    point(game, Vec3::new(0.0, 1.0, -1.0e5 + 100.0), 1.0e7, 1.0e3);
    sun(game, 2000.0, Vec3::new(0.0, -0.2, -1.0));
    shadow_all(game);
}

/// One scene × mode result.
pub struct Line {
    pub nonfinite_pixels: usize,
    pub validation_errors: usize,
    pub warnings: Vec<String>,
    pub ms: f64,
}

/// Renders `game` once in `mode` at `size` and counts non-finite HDR pixels and new errors.
pub fn render_and_check(
    renderer: &mut Renderer,
    game: &mut Game,
    mode: RenderMode,
    size: UVec2,
) -> Result<Line, String> {
    let errors = renderer.validation_errors();
    let before = errors.lock().map(|e| e.len()).unwrap_or(0);
    renderer.set_mode(mode);
    game.set_viewport(size);
    let start = std::time::Instant::now();
    game.advance(0.0);
    let view = crate::bench::offscreen_view(renderer, size, "stress target");
    renderer
        .render_world(&mut game.world, &view, size.x, size.y)
        .map_err(|e| e.to_string())?;
    renderer.wait_idle();
    let ms = start.elapsed().as_secs_f64() * 1e3;
    let hdr = renderer.read_hdr().map_err(|e| e.to_string())?;
    let nonfinite_pixels = hdr
        .rgb
        .iter()
        .filter(|p| !p.iter().all(|c| c.is_finite()))
        .count();
    let after: Vec<String> = errors
        .lock()
        .map(|e| e[before..].to_vec())
        .unwrap_or_default();
    for e in &after {
        eprintln!(
            "validation error ({}): {}",
            mode.name(),
            e.lines().next().unwrap_or("")
        );
    }
    Ok(Line {
        nonfinite_pixels,
        validation_errors: after.len(),
        warnings: warnings_of(game),
        ms,
    })
}

/// The frame's warnings, in words (each a stable sentence so it can be said once).
fn warnings_of(game: &mut Game) -> Vec<String> {
    let mut out = Vec::new();
    let stats = game.world.resource::<FrameStats>().clone();
    if stats.lights_invalid > 0 {
        let mut q = game.world.query::<&antumbra::light::InvalidLight>();
        let mut refused = 0;
        for reason in q.iter(&game.world) {
            out.push(format!("a light was refused ({})", reason.0));
            refused += 1;
        }
        if stats.lights_invalid > refused {
            out.push(
                "lights with a non-finite transform (NaN/Inf position or direction) were left out"
                    .into(),
            );
        }
    }
    if stats.light_list_overflow > 0 {
        out.push(
            "tile/cluster light lists overflowed: lights beyond the list capacity were left out of those cells"
                .into(),
        );
    }
    if stats.shadow_views_lowered > 0 {
        out.push("shadow atlas pressure: some shadow views got lower resolution".into());
    }
    if stats.shadow_views_dropped > 0 {
        out.push("shadow atlas overflow: the least important shadow views were dropped (those lights render unshadowed)".into());
    }
    out
}

pub fn run(args: &StressArgs) -> Result<(), String> {
    if let Some(n) = args.soak {
        return soak(n);
    }
    let mut renderer = Renderer::headless().map_err(|e| e.to_string())?;
    println!("stress: adapter {}", renderer.adapter_name());
    let modes: Vec<RenderMode> = match args.mode {
        Some(m) => vec![m],
        None => RenderMode::ALL.to_vec(),
    };
    let start = std::time::Instant::now();
    let mut said = BTreeSet::new();
    let mut failures = 0;
    let only = args.scene.as_deref();
    for scene in scenes(args.quick) {
        if only.is_some_and(|o| o != scene.name) {
            continue;
        }
        let mut game = Game::empty(scene.size);
        (scene.build)(&mut game);
        for &mode in &modes {
            let line = render_and_check(&mut renderer, &mut game, mode, scene.size)?;
            println!(
                "stress scene={} mode={} nonfinite_pixels={} validation_errors={} warnings={} ms={:.1}",
                scene.name,
                mode.name(),
                line.nonfinite_pixels,
                line.validation_errors,
                line.warnings.len(),
                line.ms
            );
            failures += (line.nonfinite_pixels > 0 || line.validation_errors > 0) as usize;
            for w in line.warnings {
                if said.insert(w.clone()) {
                    println!("warning (scene {}): {w}", scene.name);
                }
            }
        }
    }
    println!(
        "stress: {failures} failing lines, {:.1} s",
        start.elapsed().as_secs_f64()
    );
    if failures > 0 {
        return Err(format!(
            "{failures} stress lines had non-finite pixels or validation errors"
        ));
    }
    Ok(())
}

/// `stress --soak N`: prints the soak figures; fails when memory grows over 5 % or tiles leak.
pub fn soak(frames: u32) -> Result<(), String> {
    let mut renderer = Renderer::headless().map_err(|e| e.to_string())?;
    let size = UVec2::new(160, 90);
    let start = std::time::Instant::now();
    let r = soak::run(&mut renderer, frames, size);
    let growth = r.rss_end_kib as f64 / r.rss_start_kib.max(1) as f64 - 1.0;
    println!(
        "soak frames={} size={}x{} max_lights={} rss_start_kib={} rss_end_kib={} rss_growth_pct={:.2} \
         ms_start={:.2} ms_end={:.2} gpu_buffers={}->{} gpu_textures={}->{} atlas_tiles_allocated={} atlas_tiles_in_use={} nonfinite_frames={} seconds={:.1}",
        r.frames,
        size.x,
        size.y,
        r.max_lights,
        r.rss_start_kib,
        r.rss_end_kib,
        growth * 100.0,
        r.ms_start,
        r.ms_end,
        r.buffers_start,
        r.buffers_end,
        r.textures_start,
        r.textures_end,
        r.tiles_allocated,
        r.tiles_in_use,
        r.nonfinite_frames,
        start.elapsed().as_secs_f64()
    );
    if growth > 0.05 || r.tiles_allocated as u64 > r.tiles_in_use as u64 || r.nonfinite_frames > 0 {
        return Err(
            "soak: memory grew over 5 %, atlas tiles leaked or a frame was non-finite".into(),
        );
    }
    Ok(())
}
