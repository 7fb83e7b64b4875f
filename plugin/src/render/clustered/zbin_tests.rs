//! The z-binned lists against the froxel oracle (`ClusterAssigner`, itself checked bit for bit
//! against the pair sort of `assign_reference.rs`) on a grid of one froxel per (tile, z-bin)
//! cell and no capacity limit: every light the oracle puts in a cell is walked by the cell's
//! fragments (so nothing is dropped), and the walk stays within a small factor of the oracle.

use glam::UVec2;

use super::*;
use crate::render::clustered::assign::tests::{Rng, random_point_or_spot, view_of_size as view};
use crate::render::clustered::assign::{ClusterAssigner, ClusterLists};

/// The renderer's tiles with one froxel slice per z-bin and no capacity limits.
pub(crate) fn cell_grid(size: UVec2) -> ClusterGrid {
    let g = ClusterGrid::for_viewport(size);
    ClusterGrid {
        dims: [g.dims[0], g.dims[1], ZBINS],
        max_per_cluster: u32::MAX,
        index_budget: u32::MAX,
        ..g
    }
}

/// Lights walked by a fragment of tile `t` in bin `k` (the shader's masked popcounts).
fn walk_len(lists: &ZBinLists, t: u32, k: u32) -> usize {
    let [first, last] = lists.bins[k as usize];
    if first > last {
        return 0;
    }
    (first / 32..=last / 32)
        .map(|w| {
            let lo = if w == first / 32 { first % 32 } else { 0 };
            let hi = if w == last / 32 { last % 32 } else { 31 };
            let mask = (u32::MAX << lo) & (u32::MAX >> (31 - hi));
            (lists.words[(w * lists.tiles + t) as usize] & mask).count_ones() as usize
        })
        .sum()
}

/// Asserts that every (cell, light) entry of `oracle` (on [`cell_grid`]) is walked by the
/// cell's fragments; returns (entries walked, oracle entries) over all cells.
pub(crate) fn check_covers(
    lists: &ZBinLists,
    oracle: &ClusterLists,
    lights: usize,
    what: &str,
) -> (usize, usize) {
    assert_eq!(oracle.overflow, 0, "{what}: the oracle drops nothing");
    assert_eq!(
        (lists.start, lists.far, lists.directional),
        (oracle.start, oracle.far, oracle.directional),
        "{what}"
    );
    let mut pos = vec![u32::MAX; lights];
    for (p, &l) in lists.order.iter().enumerate() {
        pos[l as usize] = p as u32;
    }
    let tiles = lists.tiles;
    let mut walked = 0;
    for k in 0..ZBINS {
        let [first, last] = lists.bins[k as usize];
        for t in 0..tiles {
            let [o, n] = oracle.offsets_counts[(k * tiles + t) as usize];
            for &l in &oracle.indices[o as usize..(o + n) as usize] {
                let p = pos[l as usize];
                let bit = p != u32::MAX
                    && lists.words[(p / 32 * tiles + t) as usize] & (1 << (p % 32)) != 0;
                assert!(
                    first <= p && p <= last && bit,
                    "{what}: cell (tile {t}, bin {k}) loses light {l} (position {p}, bin \
                     range {first}..={last}, tile bit {bit})"
                );
            }
            walked += walk_len(lists, t, k);
        }
    }
    (walked, oracle.indices.len())
}

#[test]
fn every_cell_walks_every_light_the_froxel_oracle_lists() {
    let mut rng = Rng(0x5eed_2b17);
    let (mut binner, mut lists) = (ZBinner::default(), ZBinLists::default());
    let mut oracle = ClusterLists::default();
    let (mut walked, mut entries) = (0, 0);
    for (case, size) in [
        UVec2::new(320, 180),
        UVec2::new(37, 23),
        UVec2::new(160, 90),
    ]
    .into_iter()
    .cycle()
    .take(9)
    .enumerate()
    {
        let cv = ClusterView::new(&view(size));
        let grid = cell_grid(size);
        let n = [1, 60, 400][case % 3];
        let mut lights = vec![
            GpuLight {
                kind: LIGHT_DIRECTIONAL,
                ..Default::default()
            };
            case % 2
        ];
        lights.extend(
            (0..n).map(|_| random_point_or_spot(&mut rng, [(1e-2, 0.1), (10.0, 40.0), (0.2, 6.0)])),
        );
        if case == 4 {
            // A directional light out of order: in every tile and bin.
            lights.insert(
                n / 2,
                GpuLight {
                    kind: LIGHT_DIRECTIONAL,
                    ..Default::default()
                },
            );
        }
        binner.bin(&cv, &lights, &grid, &mut lists);
        ClusterAssigner::default().assign(&cv, &lights, &grid, &mut oracle);
        let (w, e) = check_covers(&lists, &oracle, lights.len(), &format!("case {case}"));
        println!("case {case}: {n} lights, walked {w}, oracle {e}");
        if case != 4 {
            (walked, entries) = (walked + w, entries + e);
        }
    }
    let ratio = walked as f64 / entries as f64;
    println!("walked / oracle entries: {ratio:.3} ({walked} / {entries})");
    assert!(entries > 200_000, "entries compared: {entries}");
    // Measured 2.40: a tile's bits hold the light over its whole depth span, a bin's range
    // every light sorted between its first and last.
    assert!(ratio < 3.0, "the walk is {ratio:.2}× the froxel lists");
}
