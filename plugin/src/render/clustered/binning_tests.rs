//! The run binning against the pair sort it replaced (`assign_reference.rs`): identical lists,
//! bit for bit, on random light sets with spots, huge and tiny ranges, lights on tile and
//! slice boundaries, behind the camera, directional lights out of order, full clusters and a
//! spent index budget; one assigner reused across all of them (shrinking and growing lists).

use glam::{UVec2, Vec3};

use super::ClusterAssigner;
use crate::render::clustered::assign::reference::assign_lights_reference;
use crate::render::clustered::assign::tests::{Rng, random_point_or_spot, view_of_size as view};
use crate::render::clustered::assign::{
    ClusterGrid, ClusterLists, ClusterView, assign_lights, slice_depth,
};
use crate::render::gpu_types::{GpuLight, LIGHT_DIRECTIONAL, LIGHT_POINT};

/// Lights centred on tile edges (NDC multiples of the tile size) at depths on the slice
/// boundaries of `lists`, with radii that end on the next edge or are tiny.
fn boundary_lights(
    cv: &ClusterView,
    grid: &ClusterGrid,
    lists: &ClusterLists,
    rng: &mut Rng,
) -> Vec<GpuLight> {
    let world_from_view = cv.view_from_world.inverse();
    let [gx, gy, gz] = grid.dims;
    (0..60)
        .map(|_| {
            let i = (rng.next() * gx as f32) as u32;
            let j = (rng.next() * gy as f32) as u32;
            let k = (rng.next() * gz as f32) as u32;
            let depth = slice_depth(k, lists.start, lists.far, gz);
            let nx = -1.0 + i as f32 * grid.tile_ndc.x;
            let ny = 1.0 - j as f32 * grid.tile_ndc.y;
            let p = Vec3::new(
                nx * depth / cv.proj_scale.x,
                ny * depth / cv.proj_scale.y,
                -depth,
            );
            let next = slice_depth(k + 1, lists.start, lists.far, gz);
            let radius = if rng.next() < 0.5 { 1e-5 } else { next - depth };
            GpuLight {
                position: world_from_view.transform_point3(p).to_array(),
                range: radius,
                kind: LIGHT_POINT,
                ..Default::default()
            }
        })
        .collect()
}

fn check(
    assigner: &mut ClusterAssigner,
    out: &mut ClusterLists,
    cv: &ClusterView,
    lights: &[GpuLight],
    grid: &ClusterGrid,
    what: &str,
) {
    let want = assign_lights_reference(cv, lights, grid);
    assigner.assign(cv, lights, grid, out);
    assert_eq!(
        out.offsets_counts.len(),
        want.offsets_counts.len(),
        "{what}: table size"
    );
    assert!(
        out.offsets_counts == want.offsets_counts,
        "{what}: cluster table differs"
    );
    assert!(out.indices == want.indices, "{what}: index list differs");
    assert_eq!(*out, want, "{what}");
    assert_eq!(
        assign_lights(cv, lights, grid),
        want,
        "{what}: fresh assigner"
    );
}

#[test]
fn runs_give_the_pair_sorts_lists_bit_for_bit() {
    let mut rng = Rng(0x2545_f491);
    let (mut assigner, mut out) = (ClusterAssigner::default(), ClusterLists::default());
    let mut entries = 0;
    for (case, size) in [
        UVec2::new(320, 180),
        UVec2::new(960, 540),
        UVec2::new(37, 23),
    ]
    .into_iter()
    .cycle()
    .take(12)
    .enumerate()
    {
        let cv = ClusterView::new(&view(size));
        let grid = ClusterGrid::for_viewport(size);
        let n = [0, 1, 40, 300][case % 4];
        let mut lights = vec![
            GpuLight {
                kind: LIGHT_DIRECTIONAL,
                ..Default::default()
            };
            case % 3
        ];
        lights
            .extend((0..n).map(|_| {
                random_point_or_spot(&mut rng, [(1e-4, 1e-2), (30.0, 200.0), (0.2, 8.0)])
            }));
        if case % 5 == 4 {
            // A directional light out of order goes in every cluster.
            lights.insert(
                lights.len() / 2,
                GpuLight {
                    kind: LIGHT_DIRECTIONAL,
                    ..Default::default()
                },
            );
        }
        check(
            &mut assigner,
            &mut out,
            &cv,
            &lights,
            &grid,
            &format!("case {case}"),
        );
        let first = out.clone();
        lights.extend(boundary_lights(&cv, &grid, &first, &mut rng));
        check(
            &mut assigner,
            &mut out,
            &cv,
            &lights,
            &grid,
            &format!("case {case} + boundaries"),
        );
        entries += out.indices.len();
        // Full clusters and a spent budget: the same entries dropped.
        let capped = ClusterGrid {
            max_per_cluster: 3,
            ..grid
        };
        check(
            &mut assigner,
            &mut out,
            &cv,
            &lights,
            &capped,
            &format!("case {case} capped"),
        );
        let budget = ClusterGrid {
            index_budget: (first.indices.len() as u32 / 3).max(1),
            ..grid
        };
        check(
            &mut assigner,
            &mut out,
            &cv,
            &lights,
            &budget,
            &format!("case {case} budget"),
        );
        if n > 0 {
            assert!(out.overflow > 0, "case {case}: the budget drops entries");
        }
    }
    assert!(entries > 100_000, "entries compared: {entries}");
}
