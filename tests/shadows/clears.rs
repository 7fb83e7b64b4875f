//! Tile clears limited to the casters' footprints (`render/shadow/depth.rs`,
//! `shadow::footprint`): with caching off every view is re-rendered each frame, but a tile is
//! cleared only in the cells its casters cover now or covered at its last render. A caster that
//! moves must leave no depth behind where it was.

use super::*;

/// A sphere moved by 1.5 m after two frames: the third frame on the same renderer (its tiles
/// cleared only in the old and new footprints) against the same scene on a fresh renderer
/// (every tile new: cleared whole). A stale footprint would leave the old sphere's depth in the
/// tile and a ghost shadow on the floor. Measured on lavapipe (2026-12-25): identical images
/// for the spot, point and directional light. Limit: largest |ΔL| 1e-4 of the mean.
#[test]
fn a_moved_caster_leaves_no_depth_behind() {
    let moved = Vec3::new(-1.0, 1.0, 0.5);
    let lum = |c: &[f32; 3]| 0.2126 * c[0] + 0.7152 * c[1] + 0.0722 * c[2];
    for kind in ["spot", "point", "directional"] {
        let (mut world, mut schedule, _, sphere) = sphere_over_plane(kind, pcf());
        world.resource_mut::<ShadowConfig>().static_caching = false;
        let mut r = renderer();
        let before = frame(&mut r, &mut world, &mut schedule);
        let _ = frame(&mut r, &mut world, &mut schedule);
        world.get_mut::<Transform>(sphere).unwrap().translation = moved;
        let after = frame(&mut r, &mut world, &mut schedule);
        drop(r);

        let (mut fresh_world, mut fresh_schedule, _, fresh_sphere) = sphere_over_plane(kind, pcf());
        fresh_world.resource_mut::<ShadowConfig>().static_caching = false;
        fresh_world
            .get_mut::<Transform>(fresh_sphere)
            .unwrap()
            .translation = moved;
        let mut fresh = Renderer::headless().expect("a second headless renderer");
        let reference = frame(&mut fresh, &mut fresh_world, &mut fresh_schedule);

        let mean = reference.rgb.iter().map(lum).sum::<f32>() / reference.rgb.len() as f32;
        let largest = |a: &HdrImage, b: &HdrImage| {
            a.rgb
                .iter()
                .zip(&b.rgb)
                .map(|(x, y)| (lum(x) - lum(y)).abs() / mean.max(1e-12))
                .fold(0.0, f32::max)
        };
        let (moved_vs_fresh, moved_vs_before) =
            (largest(&after, &reference), largest(&after, &before));
        println!(
            "{kind}: after move vs fresh {moved_vs_fresh:.6}, vs before the move {moved_vs_before:.4}"
        );
        // The move is visible (the test can fail), and nothing of the old position is left.
        assert!(moved_vs_before > 0.05, "{kind}: the move changed nothing");
        assert!(moved_vs_fresh <= 1e-4, "{kind}: {moved_vs_fresh}");
    }
}
