//! Shader validation without a GPU (every permutation through naga), the volume meshes, and
//! on the GPU: the camera inside light volumes matches Forward. Helpers are shared with
//! deferred_lighting.
// The scene-and-metrics tests below need both features (`cargo test --workspace` has them).
#![cfg_attr(
    not(all(feature = "scene", feature = "metrics")),
    allow(unused_imports)
)]

use bevy_ecs::prelude::*;
use glam::UVec2;

use super::volumes::{LightVolumes, VolumeDraw};
use super::*;
#[cfg(all(feature = "scene", feature = "metrics"))]
use crate::metrics::{self, CompareOptions};
use crate::render::{RenderMode, Renderer};

pub(crate) fn validate(label: &str, source: &crate::render::shaders::ShaderSpec) {
    crate::render::tests::validate(label, source);
}

#[test]
fn every_gbuffer_permutation_validates() {
    for key in GBufferKey::all() {
        validate(
            &format!("deferred gbuffer {:?}", key.features()),
            &key.source(),
        );
    }
}

#[test]
fn every_gbuffer_permutation_writes_the_remainder_unless_told_not_to() {
    for key in GBufferKey::all() {
        let source = key.source();
        assert_eq!(source.contains("unlit_lo"), !key.no_remainder, "{key:?}");
    }
}

#[test]
fn every_light_volume_permutation_validates() {
    for compose in [light_source, light_source_no_remainder] {
        light_volume_permutations_validate(compose);
    }
    let plain = LightVolumes::source_of(
        light_source_no_remainder,
        VolumeDraw::Point,
        true,
        Default::default(),
    );
    assert!(!plain.contains("@location(1) lo:") && !plain.contains("= split_hi("));
    let split = LightVolumes::source_of(light_source, VolumeDraw::Point, true, Default::default());
    assert!(split.contains("@location(1) lo:") && split.contains("= split_hi("));
}

fn light_volume_permutations_validate(light_source: fn(ShaderDefs) -> ShaderSpec) {
    // Shaped permutations: each draw with every shaping feature its kind can have.
    for kinds in crate::render::shaping::validation_kinds() {
        for draw in VolumeDraw::ALL {
            let source = LightVolumes::source_of(light_source, draw, false, kinds);
            validate(&format!("deferred light {draw:?} {kinds:?}"), &source);
            let shaped = draw.shaping_of(kinds).shaped();
            assert_eq!(source.contains("= light_shaping_factor("), shaped);
        }
    }
    for draw in VolumeDraw::ALL {
        let shadowed = LightVolumes::source_of(light_source, draw, true, Default::default());
        validate(&format!("deferred light {draw:?}+shadows"), &shadowed);
        assert!(shadowed.contains("shadow_factor(in.light"));
        let source = LightVolumes::source_of(light_source, draw, false, Default::default());
        validate(&format!("deferred light {draw:?}"), &source);
        assert!(!source.contains("shadow_atlas"));
        // One kind per module: the other kinds' code is absent.
        for other in [
            "= shade_directional(",
            "= shade_point(",
            "= shade_spot(",
            "= shade_area(",
        ] {
            let here = match draw {
                VolumeDraw::Directional => "= shade_directional(",
                VolumeDraw::Point => "= shade_point(",
                VolumeDraw::Area => "= shade_area(",
                VolumeDraw::SpotCone | VolumeDraw::SpotSphere => "= shade_spot(",
            };
            assert_eq!(source.contains(other), other == here, "{draw:?}");
        }
    }
}

#[cfg(all(feature = "scene", feature = "metrics"))]
fn assets_dir() -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../assets")
}

#[cfg(all(feature = "scene", feature = "metrics"))]
fn render(
    r: &mut Renderer,
    world: &mut World,
    mode: RenderMode,
    size: UVec2,
) -> crate::render::HdrImage {
    r.set_mode(mode);
    // Twice: the first frame after a switch must already be right, the second checks reuse.
    r.render_world_to_image(world, size.x, size.y)
        .expect("render");
    r.render_world_to_image(world, size.x, size.y)
        .expect("render");
    r.read_hdr().expect("hdr")
}

#[cfg(all(feature = "scene", feature = "metrics"))]
/// The camera within every light's range and inside the cones of a narrow (pyramid) and a wide
/// (sphere-bounded) spot, plus a hard spot edge across the floor: volumes seen from inside.
const INSIDE_VOLUMES_RON: &str = r#"(
    camera: (position: (0, 1.5, 4), look_at: (0, 0.5, 0), fov_y_deg: 70, near_m: 0.1, exposure: Ev100(6)),
    ambient: (color: (0.5, 0.6, 1.0), intensity_nits: 2),
    lights: [
        Directional(orientation: Direction(-0.5, -1, -0.3), illuminance_lux: 200),
        Point(position: (0.5, 2, 3.5), intensity: Lumens(6000), range_m: 8),
        Spot(position: (0, 2.5, 5), orientation: LookAt(0, 0, 0), intensity: Candela(3000),
            range_m: 12, inner_angle_deg: 10, outer_angle_deg: 40),
        Spot(position: (-1, 3, 4.5), orientation: LookAt(0, 0, 0), intensity: Candela(1500),
            range_m: 10, inner_angle_deg: 60, outer_angle_deg: 70),
        Spot(position: (2, 3, 1), orientation: LookAt(1, 0, -1), color: (1, 0.5, 0.2),
            intensity: Candela(4000), range_m: 6, outer_angle_deg: 25, mode: Hard),
    ],
    objects: [
        (mesh: Plane(12, 12), material: (base_color: (0.6, 0.6, 0.6), roughness: 0.5)),
        (mesh: Cube(1, 1, 1), position: (0.3, 0.5, 0), material: (base_color: (0.8, 0.3, 0.2), roughness: 0.3)),
        (mesh: Sphere(0.5), position: (-1.2, 0.5, 1), material: (base_color: (0.9, 0.8, 0.5), metallic: 1, roughness: 0.3)),
    ],
)"#;

#[cfg(all(feature = "scene", feature = "metrics"))]
/// `mode` against Forward with the camera inside light volumes, within FLIP mean / HDR p99.
pub(crate) fn inside_volumes_match_forward(mode: RenderMode, max_flip: f32, max_p99: f32) {
    let size = UVec2::new(160, 120);
    let mut world = World::new();
    let mut schedule = Schedule::default();
    crate::add_plugin(&mut world, &mut schedule);
    world.insert_resource(crate::camera::ViewportSize(size));
    let desc = crate::scene::load_scene_str(INSIDE_VOLUMES_RON, "inside_volumes", &assets_dir())
        .expect("scene");
    crate::scene::spawn_scene(&mut world, &desc, &assets_dir()).expect("spawn");
    schedule.run(&mut world);
    let view = world.resource::<crate::camera::ExtractedView>().clone();
    let lights = world.resource::<crate::light::FrameLights>().lights.clone();
    assert_eq!(lights.len(), 5, "no light is culled");
    for l in lights.iter().filter(|l| !l.is_directional()) {
        assert!(
            l.position_f32().distance(view.position_f32()) < l.range_m,
            "camera inside each range"
        );
    }
    let mut r = Renderer::headless().expect("adapter");
    let forward = render(&mut r, &mut world, RenderMode::Forward, size);
    let test = render(&mut r, &mut world, mode, size);
    let c = metrics::compare(
        size.x,
        size.y,
        &forward.rgb,
        &test.rgb,
        &CompareOptions::new(view.exposure),
    );
    println!(
        "{mode} inside volumes: flip_mean {:.5} hdr_rel_p99 {:.5}",
        c.flip_mean, c.hdr_rel_p99
    );
    assert!(
        c.flip_mean <= max_flip && c.hdr_rel_p99 <= max_p99,
        "{mode}: {c:?}"
    );
}

#[cfg(all(feature = "scene", feature = "metrics"))]
#[test]
fn deferred_camera_inside_volumes_matches_forward() {
    // Measured 0.0020 / 0.0008; the bounds are tests/modes.rs's for every mode but DL.
    inside_volumes_match_forward(RenderMode::Deferred, 0.005, 0.01);
}
