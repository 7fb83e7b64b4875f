//! The shadow atlas allocator: pure, deterministic, no ECS or GPU.
//!
//! Consumes the frame's tile requests (key = light entity + view index, desired edge,
//! importance) and last frame's [`AtlasLayout`]; produces this frame's layout (one square,
//! power-of-two, size-aligned rect per surviving tile) plus what was lowered or dropped.
//!
//! ## Packing: a quadtree buddy allocator
//! The atlas (edge `S`, a power of two) is the root of a quadtree; a node of edge `e` splits
//! into four of edge `e/2`. Each tile occupies exactly one node, so rects are aligned to their
//! own size and never overlap. Free space is kept as per-level free lists; a tile of edge `e`
//! takes a free node of edge `e` (lowest `(y, x)` first), or splits the smallest larger free
//! node, returning the other three quarters to the free lists.
//!
//! Squares of power-of-two edges `≤ S` placed largest first always fit when their total area is
//! `≤ S²` (every free region stays a union of nodes at least as large as the next tile), so the
//! allocator budgets by area and then places.
//!
//! ## Per frame
//! 1. Sizes: each request is rounded up to a power of two and clamped to `[min_tile, max_tile]`.
//! 2. Overflow (total area > S²), by light: all tiles of one light (cube faces, cascades) are
//!    lowered and dropped together, so a cube keeps one resolution. Repeatedly halve the light
//!    whose texels are least important — smallest `importance / edge`, ties → lower importance →
//!    greater `Entity` (in `Entity`'s `Ord`) — until it fits or every light is at `min_tile`; then drop lights from least
//!    important upward until it fits.
//! 3. Stability: a tile whose key was in the previous layout with the same final edge keeps its
//!    rect (those rects were disjoint, so all can be reserved); the rest are placed largest
//!    first. If kept rects fragment the atlas so that no whole free node is left for a new
//!    tile, the node whose kept tiles cover the least area is cleared and those tiles are placed
//!    again (reported in `moved`; they must re-render). This always succeeds (see
//!    `evict_cheapest`), so the allocator never fails and never repacks everything.

use std::cmp::Ordering;
use std::collections::{BTreeMap, BTreeSet, BinaryHeap};

use bevy_ecs::entity::Entity;

/// Atlas dimensions. All three are powers of two with `min_tile ≤ max_tile ≤ size`
/// ([`AtlasConfig::normalized`] enforces it).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct AtlasConfig {
    /// Edge of the square atlas texture, texels.
    pub size: u32,
    /// Smallest tile edge: lights are dropped rather than lowered below it.
    pub min_tile: u32,
    /// Largest tile edge any one view may get.
    pub max_tile: u32,
}

impl Default for AtlasConfig {
    fn default() -> Self {
        Self {
            size: 4096,
            min_tile: 64,
            max_tile: 2048,
        }
    }
}

impl AtlasConfig {
    /// Rounds each field to a power of two (size down, tiles up) and orders them.
    pub fn normalized(&self) -> Self {
        let size = pow2_floor(self.size.clamp(1, 1 << 16));
        let min_tile = self.min_tile.clamp(1, size).next_power_of_two().min(size);
        let max_tile = pow2_floor(self.max_tile.clamp(min_tile, size));
        Self {
            size,
            min_tile,
            max_tile,
        }
    }
}

/// Identifies one tile: the light and which of its views (cube face 0..6, cascade 0..4, 0 for
/// a spot).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct TileKey {
    pub light: Entity,
    pub view: u32,
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TileRequest {
    pub key: TileKey,
    /// Desired edge, texels (rounded up to a power of two and clamped to the config).
    pub size: u32,
    /// Larger is more important; NaN or negative counts as 0. A light's importance is the
    /// largest of its tiles'.
    pub importance: f32,
}

/// A tile's place in the atlas, texels; `(x, y)` is the top-left corner.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct AtlasRect {
    pub x: u32,
    pub y: u32,
    pub size: u32,
}

impl AtlasRect {
    pub fn overlaps(&self, o: &AtlasRect) -> bool {
        self.x < o.x + o.size
            && o.x < self.x + self.size
            && self.y < o.y + o.size
            && o.y < self.y + self.size
    }
}

/// Where every placed tile is.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct AtlasLayout {
    /// Atlas edge the layout was made for (a layout for another size is not reused).
    pub size: u32,
    pub rects: BTreeMap<TileKey, AtlasRect>,
}

/// A tile that got less than it asked for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Lowered {
    pub key: TileKey,
    /// Edge after rounding and clamping, before overflow handling.
    pub requested: u32,
    pub granted: u32,
}

#[derive(Clone, Debug, Default, PartialEq)]
pub struct AtlasAllocation {
    pub layout: AtlasLayout,
    /// Tiles lowered under overflow, in key order.
    pub lowered: Vec<Lowered>,
    /// Tiles dropped under overflow, in key order.
    pub dropped: Vec<TileKey>,
    /// Tiles that had the same key and edge last frame but had to move (fragmentation), in key
    /// order. Every other such tile kept its rect.
    pub moved: Vec<TileKey>,
}

/// The atlas texture's width and height for `layout`: the bounding box of its rects, each
/// axis rounded up to a multiple of `max_tile` (at least one), at most the square's edge.
/// Largest-first placement at the lowest free `(y, x)` keeps the tiles in the top-left of the
/// square, so the box is what they need: on lavapipe a render pass and a `LoadOp::Clear` cost
/// per texel of the texture, and the square wasted most of it (16 spot maps and 4 cascades of
/// 2048² need a 16384² square, 31 % used; their box is 12288 × 8192, 84 % used).
/// Hysteresis: an axis keeps `previous` while the box fits in it and needs more than half of
/// it, so a light that comes and goes does not recreate the texture (and re-render every tile)
/// each frame.
pub fn texture_extent(layout: &AtlasLayout, config: &AtlasConfig, previous: [u32; 2]) -> [u32; 2] {
    let cfg = config.normalized();
    let step = cfg.max_tile.max(1);
    let (mut w, mut h) = (0, 0);
    for r in layout.rects.values() {
        w = w.max(r.x + r.size);
        h = h.max(r.y + r.size);
    }
    let fit = |need: u32, prev: u32| {
        let need = need
            .div_ceil(step)
            .max(1)
            .saturating_mul(step)
            .min(cfg.size);
        if prev <= cfg.size && need <= prev && need * 2 > prev {
            prev
        } else {
            need
        }
    };
    [fit(w, previous[0]), fit(h, previous[1])]
}

/// Allocates this frame's tiles. Duplicate keys keep their first request.
pub fn allocate(
    config: &AtlasConfig,
    requests: &[TileRequest],
    previous: &AtlasLayout,
) -> AtlasAllocation {
    let config = config.normalized();
    let mut seen = BTreeSet::new();
    let mut tiles: Vec<Tile> = requests
        .iter()
        .filter(|r| seen.insert(r.key))
        .map(|r| {
            let size = r
                .size
                .max(1)
                .next_power_of_two()
                .clamp(config.min_tile, config.max_tile);
            let importance = if r.importance.is_nan() {
                0.0
            } else {
                r.importance.max(0.0)
            };
            Tile {
                key: r.key,
                requested: size,
                size,
                importance,
            }
        })
        .collect();
    tiles.sort_by_key(|t| t.key);
    let budget = u64::from(config.size) * u64::from(config.size);
    let dropped = fit_budget(&mut tiles, config.min_tile, budget);

    let mut lowered: Vec<Lowered> = tiles
        .iter()
        .filter(|t| t.size < t.requested)
        .map(|t| Lowered {
            key: t.key,
            requested: t.requested,
            granted: t.size,
        })
        .collect();
    lowered.sort_by_key(|l| l.key);

    let (rects, moved) = place(&config, &tiles, previous);
    AtlasAllocation {
        layout: AtlasLayout {
            size: config.size,
            rects,
        },
        lowered,
        dropped,
        moved,
    }
}

#[derive(Clone, Copy, Debug)]
struct Tile {
    key: TileKey,
    requested: u32,
    size: u32,
    importance: f32,
}

fn pow2_floor(x: u32) -> u32 {
    1 << (31 - x.max(1).leading_zeros())
}

fn area(tiles: &[Tile]) -> u64 {
    tiles
        .iter()
        .map(|t| u64::from(t.size) * u64::from(t.size))
        .sum()
}

/// One light's tiles (a contiguous run of `tiles`, which is sorted by key).
#[derive(Clone, Copy, Debug)]
struct Group {
    light: Entity,
    start: usize,
    end: usize,
    importance: f32,
    edge: u32,
}

/// Heap entry; the heap pops the light to lower next (see the module docs for the order).
struct Lowest(f32, f32, Entity, usize);

impl Ord for Lowest {
    fn cmp(&self, o: &Self) -> Ordering {
        // BinaryHeap is a max-heap: "greater" means "lower me first".
        o.0.total_cmp(&self.0)
            .then(o.1.total_cmp(&self.1))
            .then(self.2.cmp(&o.2))
    }
}
impl PartialOrd for Lowest {
    fn partial_cmp(&self, o: &Self) -> Option<Ordering> {
        Some(self.cmp(o))
    }
}
impl PartialEq for Lowest {
    fn eq(&self, o: &Self) -> bool {
        self.cmp(o) == Ordering::Equal
    }
}
impl Eq for Lowest {}

/// Lowers, then drops, whole lights until the tiles' area fits `budget`. Returns dropped keys.
fn fit_budget(tiles: &mut Vec<Tile>, min_tile: u32, budget: u64) -> Vec<TileKey> {
    let mut total = area(tiles);
    if total <= budget {
        return Vec::new();
    }
    let mut groups: Vec<Group> = Vec::new();
    for (i, t) in tiles.iter().enumerate() {
        match groups.last_mut() {
            Some(g) if g.light == t.key.light => {
                g.end = i + 1;
                g.importance = g.importance.max(t.importance);
                g.edge = g.edge.max(t.size);
            }
            _ => groups.push(Group {
                light: t.key.light,
                start: i,
                end: i + 1,
                importance: t.importance,
                edge: t.size,
            }),
        }
    }
    let ratio = |g: &Group| g.importance / g.edge as f32;
    let mut heap: BinaryHeap<Lowest> = groups
        .iter()
        .enumerate()
        .filter(|(_, g)| g.edge > min_tile)
        .map(|(i, g)| Lowest(ratio(g), g.importance, g.light, i))
        .collect();
    while total > budget {
        let Some(Lowest(_, _, _, gi)) = heap.pop() else {
            break;
        };
        let g = &mut groups[gi];
        for t in &mut tiles[g.start..g.end] {
            if t.size > min_tile {
                let before = u64::from(t.size) * u64::from(t.size);
                t.size /= 2;
                total -= before - u64::from(t.size) * u64::from(t.size);
            }
        }
        g.edge /= 2;
        if g.edge > min_tile {
            heap.push(Lowest(ratio(g), g.importance, g.light, gi));
        }
    }
    if total <= budget {
        return Vec::new();
    }
    // Everything is at min_tile: drop least important lights (ties → greater Entity first).
    let mut order: Vec<&Group> = groups.iter().collect();
    order.sort_by(|a, b| {
        a.importance
            .total_cmp(&b.importance)
            .then(b.light.cmp(&a.light))
    });
    let mut drop_lights = BTreeSet::new();
    for g in order {
        if total <= budget {
            break;
        }
        total -= area(&tiles[g.start..g.end]);
        drop_lights.insert(g.light);
    }
    let mut dropped = Vec::new();
    tiles.retain(|t| {
        let keep = !drop_lights.contains(&t.key.light);
        if !keep {
            dropped.push(t.key);
        }
        keep
    });
    dropped
}

/// Quadtree free lists: `free[l]` holds the top-left corners of free nodes of edge `size >> l`.
struct Quadtree {
    size: u32,
    free: Vec<BTreeSet<(u32, u32)>>,
}

impl Quadtree {
    fn new(size: u32, min_tile: u32) -> Self {
        let levels = (size / min_tile).trailing_zeros() as usize + 1;
        let mut free = vec![BTreeSet::new(); levels];
        free[0].insert((0, 0));
        Self { size, free }
    }

    fn level(&self, edge: u32) -> usize {
        (self.size / edge).trailing_zeros() as usize
    }

    /// Splits the free node `(y, x)` at `from` down to `to`, keeping the quarter that contains
    /// `target` and freeing the other three at each level.
    fn split_down(
        &mut self,
        (mut y, mut x): (u32, u32),
        from: usize,
        to: usize,
        target: (u32, u32),
    ) {
        for l in from..to {
            let half = self.size >> (l + 1);
            let (ty, tx) = (
                y + if target.0 >= y + half { half } else { 0 },
                x + if target.1 >= x + half { half } else { 0 },
            );
            for (cy, cx) in [(y, x), (y, x + half), (y + half, x), (y + half, x + half)] {
                if (cy, cx) != (ty, tx) {
                    self.free[l + 1].insert((cy, cx));
                }
            }
            (y, x) = (ty, tx);
        }
    }

    /// Claims exactly `rect` (which must be aligned to its size); false if any of it is taken.
    fn reserve(&mut self, rect: AtlasRect) -> bool {
        let level = self.level(rect.size);
        for a in (0..=level).rev() {
            let e = self.size >> a;
            let node = (rect.y / e * e, rect.x / e * e);
            if self.free[a].remove(&node) {
                self.split_down(node, a, level, (rect.y, rect.x));
                return true;
            }
        }
        false
    }

    /// Takes the lowest free node of edge `edge`, splitting the smallest larger one if needed.
    fn alloc(&mut self, edge: u32) -> Option<AtlasRect> {
        let level = self.level(edge);
        let a = (0..=level).rev().find(|&a| !self.free[a].is_empty())?;
        let node = self.free[a].pop_first()?;
        self.split_down(node, a, level, node);
        Some(AtlasRect {
            x: node.1,
            y: node.0,
            size: edge,
        })
    }
}

/// Placement order: largest first (the packing guarantee), then most important, then key.
fn rank(a: &Tile, b: &Tile) -> Ordering {
    b.size
        .cmp(&a.size)
        .then(b.importance.total_cmp(&a.importance))
        .then(a.key.cmp(&b.key))
}

/// Places `tiles` (which fit by area), keeping previous rects where possible. Returns the rects
/// and the kept tiles that had to move.
fn place(
    config: &AtlasConfig,
    tiles: &[Tile],
    previous: &AtlasLayout,
) -> (BTreeMap<TileKey, AtlasRect>, Vec<TileKey>) {
    let valid_old = |t: &Tile| {
        previous.rects.get(&t.key).copied().filter(|r| {
            previous.size == config.size
                && r.size == t.size
                && r.x % r.size == 0
                && r.y % r.size == 0
                && r.x + r.size <= config.size
                && r.y + r.size <= config.size
        })
    };
    let mut tree = Quadtree::new(config.size, config.min_tile);
    let mut rects = BTreeMap::new();
    let mut kept = BTreeSet::new();
    let by_key: BTreeMap<TileKey, Tile> = tiles.iter().map(|t| (t.key, *t)).collect();
    // `queue.pop()` yields the next tile to place.
    let mut queue = Vec::new();
    for t in tiles {
        match valid_old(t) {
            Some(r) if tree.reserve(r) => {
                rects.insert(t.key, r);
                kept.insert(t.key);
            }
            _ => queue.push(*t),
        }
    }
    queue.sort_by(|a, b| rank(b, a));
    let mut moved = Vec::new();
    while let Some(t) = queue.pop() {
        let rect = match tree.alloc(t.size) {
            Some(r) => r,
            None => {
                let (node, evicted) = tree.evict_cheapest(t.size, &mut rects, &mut kept);
                for k in evicted {
                    let e = by_key[&k];
                    let at = queue.partition_point(|x| rank(x, &e) == Ordering::Greater);
                    queue.insert(at, e);
                    moved.push(k);
                }
                node
            }
        };
        rects.insert(t.key, rect);
    }
    moved.sort();
    (rects, moved)
}

impl Quadtree {
    /// Frees the `edge`-node whose kept tiles (all smaller than `edge`) cover the least area,
    /// returning it and the evicted keys.
    ///
    /// Such a node always exists when the tiles fit by area: tiles are placed largest first, so
    /// every placed new tile is ≥ `edge` and the space not covered by tiles ≥ `edge` is a union
    /// of `edge`-nodes holding only free space and smaller kept tiles — and since the free
    /// lists found no whole free node, the area budget leaves at least one such node.
    fn evict_cheapest(
        &mut self,
        edge: u32,
        rects: &mut BTreeMap<TileKey, AtlasRect>,
        kept: &mut BTreeSet<TileKey>,
    ) -> (AtlasRect, Vec<TileKey>) {
        let mut cost: BTreeMap<(u32, u32), u64> = BTreeMap::new();
        for k in kept.iter() {
            let r = rects[k];
            if r.size < edge {
                *cost
                    .entry((r.y / edge * edge, r.x / edge * edge))
                    .or_default() += u64::from(r.size).pow(2);
            }
        }
        let (&(ny, nx), _) = cost
            .iter()
            .min_by_key(|(node, c)| (**c, **node))
            .expect("area-budgeted tiles always pack");
        let node = AtlasRect {
            x: nx,
            y: ny,
            size: edge,
        };
        let inside = |r: &AtlasRect| r.x >= nx && r.x < nx + edge && r.y >= ny && r.y < ny + edge;
        let evicted: Vec<TileKey> = kept
            .iter()
            .filter(|k| inside(&rects[*k]))
            .copied()
            .collect();
        for k in &evicted {
            kept.remove(k);
            rects.remove(k);
        }
        // The node was split (it held tiles): forget its free fragments, it is now all ours.
        for l in self.level(edge) + 1..self.free.len() {
            let frags: Vec<(u32, u32)> = self.free[l]
                .range((ny, 0)..(ny + edge, 0))
                .filter(|(_, x)| *x >= nx && *x < nx + edge)
                .copied()
                .collect();
            for f in frags {
                self.free[l].remove(&f);
            }
        }
        (node, evicted)
    }
}

#[cfg(test)]
#[path = "atlas_tests.rs"]
mod tests;
