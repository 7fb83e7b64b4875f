//! Golden images: the showcase (shadowed, under its sky) at 256×256 through the forward
//! renderer, compared with FLIP.
//!
//! Threshold: FLIP mean ≤ 0.002. Measured on lavapipe: 0.00000 run-to-run (deterministic);
//! moving the hard spot light 0.5 m gives 0.0053 (the second test checks that it fails the
//! threshold), so 0.002 catches a real change with a 2.6× margin.

use antumbra_tests::*;
use glam::UVec2;

const GOLDEN_MAX_FLIP: f32 = 0.002;

#[test]
fn showcase_matches_golden() {
    let size = UVec2::new(256, 256);
    let (mut world, mut schedule) = load_scene("showcase.ron", size);
    schedule.run(&mut world);
    let image = renderer()
        .render_world_to_image(&mut world, size.x, size.y)
        .expect("render");
    let flip = check_golden("showcase", &image, GOLDEN_MAX_FLIP);
    println!("showcase FLIP mean {flip:.5}");
}

#[test]
fn golden_check_detects_a_small_lighting_change() {
    // The same comparison must fail when one light moves: the threshold is not vacuous.
    let size = UVec2::new(256, 256);
    let (mut world, mut schedule) = load_scene("showcase.ron", size);
    let mut q = world.query::<(bevy_ecs::entity::Entity, &antumbra::light::SpotLight)>();
    let spot = q
        .iter(&world)
        .map(|(e, _)| e)
        .min()
        .expect("showcase has a spot light");
    world
        .get_mut::<antumbra::transform::Transform>(spot)
        .unwrap()
        .translation
        .x += 0.5;
    schedule.run(&mut world);
    let image = renderer()
        .render_world_to_image(&mut world, size.x, size.y)
        .expect("render");
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("golden");
    let golden = image::open(dir.join("showcase.png")).unwrap().to_rgba8();
    let mean = flip_mean(&golden, &image);
    println!("FLIP mean after moving a spot light 0.5 m: {mean:.5}");
    assert!(
        mean > GOLDEN_MAX_FLIP,
        "moving a spot light 0.5 m gave FLIP mean {mean}, not above the golden threshold"
    );
}
