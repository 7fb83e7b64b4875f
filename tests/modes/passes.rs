//! Every render mode records its frame as the expected list of named passes, through
//! `render::pass` (which counts them into `FrameStats::pass_names` and `passes`): one shadowed
//! spot light (so the `shadows` pass runs), opaque meshes and one alpha-blended quad (so the
//! transparent passes run), a fresh world per mode (the shadow atlas is rendered, not cached).

use super::*;

/// The passes of a frame in `mode`, in recording order (shadows, the mode's, tonemap).
fn expected(mode: RenderMode) -> Vec<&'static str> {
    let own: &[&str] = match mode {
        RenderMode::Forward => &["forward", "transparent"],
        // Its depth pre-pass is opt-in (`ANTUMBRA_CLUSTERED_PREPASS`).
        RenderMode::Clustered if clustered_prepass() => {
            &["depth pre-pass", "clustered", "transparent"]
        }
        RenderMode::Clustered => &["clustered", "transparent"],
        RenderMode::ForwardMultiPass => &["base", "lights", "resolve", "transparent"],
        RenderMode::Deferred => &["gbuffer", "lights", "resolve", "transparent"],
        RenderMode::DeferredLighting => {
            &["normals", "light accumulation", "material", "transparent"]
        }
        RenderMode::TiledForward => &[
            "depth pre-pass",
            "tile cull",
            "tiled forward",
            "transparent tile cull",
            "transparent",
        ],
        RenderMode::TiledDeferred => &[
            "tiled g-buffer",
            "tile cull + shade",
            "tiled deferred copy",
            "transparent tile cull",
            "transparent",
        ],
        other => panic!("no pass list for {other}"),
    };
    let mut all = vec!["shadows"];
    all.extend_from_slice(own);
    all.push("tonemap");
    all
}

/// Whether Clustered runs its depth pre-pass (as `ClusteredMode::new` decides).
fn clustered_prepass() -> bool {
    std::env::var("ANTUMBRA_CLUSTERED_PREPASS")
        .map(|v| v == "1")
        .unwrap_or(antumbra::render::clustered::DEPTH_PREPASS_DEFAULT)
}

fn frame_passes(mode: RenderMode) -> (Vec<&'static str>, u32) {
    let (mut world, mut schedule) = world(UVec2::new(64, 48));
    spawn_sphere_and_cube_over_plane(&mut world, (16, 8));
    let glass = Material {
        base_color: Vec4::new(0.2, 0.4, 0.9, 0.5),
        blend: true,
        ..Default::default()
    };
    spawn_mesh(
        &mut world,
        primitives::cuboid(Vec3::splat(0.6)),
        glass,
        Transform::from_translation(Vec3::new(1.8, 0.6, 1.0)),
    );
    world.spawn((
        Camera::default(),
        Transform::looking_at(Vec3::new(0.0, 4.0, 7.0), Vec3::new(0.0, 0.5, 0.0), Vec3::Y),
    ));
    world.spawn((stage_spot(), ShadowSettings::default()));
    schedule.run(&mut world);
    let mut r = renderer();
    r.set_mode(mode);
    r.render_world_to_image(&mut world, 64, 48).expect("render");
    let stats = world.resource::<FrameStats>();
    (stats.pass_names.clone(), stats.passes)
}

#[test]
fn every_mode_records_its_named_passes() {
    for mode in RenderMode::ALL {
        let (names, passes) = frame_passes(mode);
        let want = expected(mode);
        assert_eq!(names, want, "{mode}: the frame's passes");
        assert_eq!(passes as usize, want.len(), "{mode}: the pass counter");
    }
}
