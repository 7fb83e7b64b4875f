//! Allocator properties: proptest over random configs and request sets (fits → every tile
//! at its size; overflow → lowered before dropped, least important dropped first; unchanged
//! requests → identical layout; never an overlap), plus seeded churn and hand-made cases.

use std::collections::BTreeMap;

use proptest::prelude::*;

use super::*;
use crate::shadow::test_rng::Rng;

fn key(light: u32, view: u32) -> TileKey {
    TileKey {
        light: Entity::from_raw_u32(light).unwrap(),
        view,
    }
}

fn random_config(rng: &mut Rng) -> AtlasConfig {
    let size = 1 << rng.range(8, 13); // 256..4096
    let min_tile = 1 << rng.range(3, 7); // 8..64
    let max_tile = (size >> rng.range(0, 3)).max(min_tile);
    AtlasConfig {
        size,
        min_tile,
        max_tile,
    }
}

/// Lights with 1 (spot), 6 (point) or 1..=4 (cascades) tiles; sizes often non-powers of two.
fn random_requests(rng: &mut Rng, max_lights: u32) -> Vec<TileRequest> {
    let mut out = Vec::new();
    let lights = rng.range(0, max_lights + 1);
    for l in 0..lights {
        let views = match rng.range(0, 3) {
            0 => 1,
            1 => 6,
            _ => rng.range(1, 5),
        };
        let size = if rng.chance(0.5) {
            1 << rng.range(2, 13)
        } else {
            rng.range(1, 5000)
        };
        let importance = if rng.chance(0.05) {
            f32::NAN
        } else {
            rng.f32_in(0.0, 2.0)
        };
        for v in 0..views {
            out.push(TileRequest {
                key: key(l + 1, v),
                size,
                importance,
            });
        }
    }
    out
}

fn normalized_size(c: &AtlasConfig, size: u32) -> u32 {
    let c = c.normalized();
    size.max(1)
        .next_power_of_two()
        .clamp(c.min_tile, c.max_tile)
}

/// The invariants every allocation must satisfy.
fn check(seed: u64, c: &AtlasConfig, reqs: &[TileRequest], a: &AtlasAllocation) {
    let c = c.normalized();
    let rects: Vec<(TileKey, AtlasRect)> = a.layout.rects.iter().map(|(k, r)| (*k, *r)).collect();
    let mut used = 0u64;
    for (k, r) in &rects {
        assert!(
            r.size.is_power_of_two(),
            "seed {seed}: {k:?} size {}",
            r.size
        );
        assert!(
            (c.min_tile..=c.max_tile).contains(&r.size),
            "seed {seed}: {k:?} {r:?}"
        );
        assert!(
            r.x + r.size <= c.size && r.y + r.size <= c.size,
            "seed {seed}: {r:?} outside"
        );
        assert!(
            r.x % r.size == 0 && r.y % r.size == 0,
            "seed {seed}: {r:?} unaligned"
        );
        used += u64::from(r.size) * u64::from(r.size);
    }
    assert!(used <= u64::from(c.size) * u64::from(c.size));
    for i in 0..rects.len() {
        for j in i + 1..rects.len() {
            assert!(
                !rects[i].1.overlaps(&rects[j].1),
                "seed {seed}: {:?} overlaps {:?}",
                rects[i],
                rects[j]
            );
        }
    }
    // Every request is placed or dropped, exactly once.
    for r in reqs {
        let placed = a.layout.rects.contains_key(&r.key);
        let dropped = a.dropped.contains(&r.key);
        assert!(
            placed != dropped,
            "seed {seed}: {:?} placed={placed} dropped={dropped}",
            r.key
        );
    }
    let want: u64 = reqs
        .iter()
        .map(|r| u64::from(normalized_size(&c, r.size)).pow(2))
        .sum();
    if want <= u64::from(c.size).pow(2) {
        assert!(
            a.lowered.is_empty() && a.dropped.is_empty(),
            "seed {seed}: fits but lowered/dropped"
        );
        for r in reqs {
            assert_eq!(
                a.layout.rects[&r.key].size,
                normalized_size(&c, r.size),
                "seed {seed}"
            );
        }
    }
    for l in &a.lowered {
        assert!(
            l.granted < l.requested && a.layout.rects[&l.key].size == l.granted,
            "seed {seed}"
        );
    }
    if !a.dropped.is_empty() {
        // Lights are only dropped once every light is at the minimum.
        assert!(
            rects.iter().all(|(_, r)| r.size == c.min_tile),
            "seed {seed}: dropped before lowering"
        );
        let imp = |k: &TileKey| {
            let i = reqs.iter().find(|r| r.key == *k).unwrap().importance;
            if i.is_nan() { 0.0 } else { i.max(0.0) }
        };
        let kept = rects
            .iter()
            .map(|(k, _)| imp(k))
            .fold(f32::INFINITY, f32::min);
        let gone = a.dropped.iter().map(imp).fold(0.0, f32::max);
        assert!(kept >= gone, "seed {seed}: kept {kept} < dropped {gone}");
    }
}

fn config_strategy() -> impl Strategy<Value = AtlasConfig> {
    (8u32..13, 3u32..7, 0u32..3).prop_map(|(size, min, shift)| {
        let size = 1 << size; // 256..4096
        let min_tile = 1 << min; // 8..64
        AtlasConfig {
            size,
            min_tile,
            max_tile: (size >> shift).max(min_tile),
        }
    })
}

/// Up to `max_lights` lights of 1 (spot), 6 (point) or 1..=4 (cascades) tiles, sizes often
/// non-powers of two, importance sometimes NaN.
fn requests_strategy(max_lights: usize) -> impl Strategy<Value = Vec<TileRequest>> {
    let size = prop_oneof![(2u32..13).prop_map(|e| 1 << e), 1u32..5000];
    let importance = prop_oneof![1 => Just(f32::NAN), 19 => 0.0f32..2.0];
    let views = prop_oneof![Just(1u32), Just(6u32), 1u32..5];
    proptest::collection::vec((views, size, importance), 0..=max_lights).prop_map(|lights| {
        lights
            .into_iter()
            .enumerate()
            .flat_map(|(l, (views, size, importance))| {
                (0..views).map(move |v| TileRequest {
                    key: key(l as u32 + 1, v),
                    size,
                    importance,
                })
            })
            .collect()
    })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(2000))]

    /// Fits, overflow order, no overlap, alignment, every request placed xor dropped.
    #[test]
    fn random_request_sets_satisfy_all_invariants(
        c in config_strategy(),
        reqs in requests_strategy(40),
    ) {
        let a = allocate(&c, &reqs, &AtlasLayout::default());
        check(0, &c, &reqs, &a);
    }

    /// Frame-to-frame stability: the same requests on the previous layout change nothing.
    #[test]
    fn unchanged_requests_keep_every_rect(
        c in config_strategy(),
        reqs in requests_strategy(40),
    ) {
        let first = allocate(&c, &reqs, &AtlasLayout::default());
        let second = allocate(&c, &reqs, &first.layout);
        prop_assert_eq!(&first.layout, &second.layout);
        prop_assert!(second.moved.is_empty());
    }
}

#[test]
fn removals_and_additions_keep_surviving_rects() {
    let (mut moved, mut kept) = (0usize, 0usize);
    for seed in 0..2000u64 {
        let mut rng = Rng::new(seed ^ 0x5EED);
        let c = random_config(&mut rng);
        let reqs = random_requests(&mut rng, 30);
        let mut layout = allocate(&c, &reqs, &AtlasLayout::default()).layout;
        let mut current = reqs;
        for frame in 0..4u32 {
            // Remove some lights, add some new ones (fresh entity ids), keep the rest as is.
            let gone = rng.range(0, 5);
            let mut next: Vec<TileRequest> = current
                .iter()
                .filter(|r| r.key.light.index_u32() % 5 != gone)
                .copied()
                .collect();
            for mut r in random_requests(&mut rng, 6) {
                r.key.light =
                    Entity::from_raw_u32(r.key.light.index_u32() + 1000 * (frame + 1)).unwrap();
                next.push(r);
            }
            let a = allocate(&c, &next, &layout);
            check(seed, &c, &next, &a);
            for (k, r) in &a.layout.rects {
                if let Some(old) = layout.rects.get(k).filter(|o| o.size == r.size) {
                    if a.moved.contains(k) {
                        moved += 1;
                        assert_ne!(old, r, "seed {seed}: {k:?} reported moved");
                    } else {
                        kept += 1;
                        assert_eq!(old, r, "seed {seed}: {k:?} moved unreported");
                    }
                }
            }
            layout = a.layout;
            current = next;
        }
    }
    // Eviction is a fallback: nearly every surviving tile keeps its place (measured ≈ 2.6 % moved
    // under this heavy churn, most frames overflowing).
    assert!(moved * 20 < kept, "{moved} moved, {kept} kept");
}

#[test]
fn fragmentation_moves_few_tiles() {
    // Fill a 256² atlas with 64² tiles, free every other one (checkerboard in each 128² node),
    // then ask for a 128²: one 128² node's kept tiles must move, no more.
    let c = AtlasConfig {
        size: 256,
        min_tile: 64,
        max_tile: 256,
    };
    let all: Vec<_> = (1..=16)
        .map(|l| TileRequest {
            key: key(l, 0),
            size: 64,
            importance: 1.0,
        })
        .collect();
    let first = allocate(&c, &all, &AtlasLayout::default());
    let mut half: Vec<TileRequest> = all
        .iter()
        .filter(|r| {
            let rect = first.layout.rects[&r.key];
            (rect.x / 64 + rect.y / 64).is_multiple_of(2)
        })
        .copied()
        .collect();
    half.push(TileRequest {
        key: key(99, 0),
        size: 128,
        importance: 1.0,
    });
    let a = allocate(&c, &half, &first.layout);
    check(0, &c, &half, &a);
    assert_eq!(a.moved.len(), 2, "{:?}", a.moved);
    assert_eq!(a.layout.rects[&key(99, 0)].size, 128);
}

#[test]
fn overflow_lowers_least_important_first_then_drops() {
    let c = AtlasConfig {
        size: 1024,
        min_tile: 64,
        max_tile: 1024,
    };
    // Two lights wanting the whole atlas: the less important one is halved first, then both
    // share it evenly — not "one kept at full size, one at the minimum".
    let reqs = [
        TileRequest {
            key: key(1, 0),
            size: 1024,
            importance: 1.0,
        },
        TileRequest {
            key: key(2, 0),
            size: 1024,
            importance: 0.9,
        },
    ];
    let a = allocate(&c, &reqs, &AtlasLayout::default());
    assert_eq!(a.layout.rects[&key(1, 0)].size, 512);
    assert_eq!(a.layout.rects[&key(2, 0)].size, 512);
    assert_eq!(a.lowered.len(), 2);
    // 300 equal lights on a 256-tile atlas: all lowered to 64, the 44 greatest entities dropped.
    let reqs: Vec<_> = (1..=300)
        .map(|l| TileRequest {
            key: key(l, 0),
            size: 512,
            importance: 0.5,
        })
        .collect();
    let a = allocate(&c, &reqs, &AtlasLayout::default());
    check(0, &c, &reqs, &a);
    assert_eq!(a.layout.rects.len(), 256);
    assert_eq!(a.dropped.len(), 44);
    let mut keys: Vec<TileKey> = reqs.iter().map(|r| r.key).collect();
    keys.sort();
    assert_eq!(a.dropped, keys[256..].to_vec());
}

#[test]
fn cube_faces_are_lowered_and_dropped_together() {
    let c = AtlasConfig {
        size: 512,
        min_tile: 64,
        max_tile: 512,
    };
    let mut reqs = Vec::new();
    for l in 1..=3 {
        for f in 0..6 {
            reqs.push(TileRequest {
                key: key(l, f),
                size: 256,
                importance: l as f32,
            });
        }
    }
    let a = allocate(&c, &reqs, &AtlasLayout::default());
    check(0, &c, &reqs, &a);
    let mut per_light: BTreeMap<u32, Vec<u32>> = BTreeMap::new();
    for (k, r) in &a.layout.rects {
        per_light
            .entry(k.light.index_u32())
            .or_default()
            .push(r.size);
    }
    for sizes in per_light.values() {
        assert_eq!(sizes.len(), 6);
        assert!(sizes.iter().all(|s| *s == sizes[0]), "{sizes:?}");
    }
}

fn layout_of(rects: &[(u32, u32, u32)]) -> AtlasLayout {
    AtlasLayout {
        size: 16384,
        rects: rects
            .iter()
            .enumerate()
            .map(|(i, &(x, y, size))| {
                let key = TileKey {
                    light: Entity::from_raw_u32(i as u32 + 1).unwrap(),
                    view: 0,
                };
                (key, AtlasRect { x, y, size })
            })
            .collect(),
    }
}

#[test]
fn the_texture_is_the_tiles_bounding_box_in_whole_max_tiles() {
    let cfg = AtlasConfig {
        size: 16384,
        min_tile: 64,
        max_tile: 2048,
    };
    // 20 tiles of 2048² as the allocator places them: the top-left 8192² quadrant, then the
    // top-left 4096² of the top-right one.
    let mut rects: Vec<(u32, u32, u32)> = Vec::new();
    for q in 0..4u32 {
        for t in 0..4u32 {
            rects.push((
                (q % 2) * 4096 + (t % 2) * 2048,
                (q / 2) * 4096 + (t / 2) * 2048,
                2048,
            ));
        }
    }
    for t in 0..4u32 {
        rects.push((8192 + (t % 2) * 2048, (t / 2) * 2048, 2048));
    }
    let twenty = layout_of(&rects);
    assert_eq!(texture_extent(&twenty, &cfg, [0, 0]), [12288, 8192]);
    // A lone small tile still gets one max tile; nothing gets past the square.
    assert_eq!(
        texture_extent(&layout_of(&[(0, 0, 64)]), &cfg, [0, 0]),
        [2048, 2048]
    );
    assert_eq!(texture_extent(&layout_of(&[]), &cfg, [0, 0]), [2048, 2048]);
    let small = AtlasConfig { size: 1024, ..cfg };
    assert_eq!(
        texture_extent(&layout_of(&[(0, 0, 512)]), &small, [0, 0]),
        [1024, 1024]
    );
    // Hysteresis: kept while the box fits and needs more than half; otherwise it follows.
    assert_eq!(texture_extent(&twenty, &cfg, [16384, 8192]), [16384, 8192]);
    assert_eq!(
        texture_extent(&twenty, &cfg, [14336, 10240]),
        [14336, 10240]
    );
    assert_eq!(texture_extent(&twenty, &cfg, [8192, 8192]), [12288, 8192]);
    assert_eq!(texture_extent(&twenty, &cfg, [16384, 16384]), [16384, 8192]);
    // A previous extent for a larger square is not kept.
    assert_eq!(
        texture_extent(&layout_of(&[(0, 0, 512)]), &small, [2048, 2048]),
        [1024, 1024]
    );
}
