//! Z-binned light lists (Drobot, "Improved Culling for Tiled and Clustered Rendering",
//! SIGGRAPH 2017): what the clustered mode's shader walks.
//!
//! Consumes the view ([`ClusterView`]), the frame's `GpuLight`s (directional lights first) and
//! the screen tiles of a [`ClusterGrid`] (its `dims[0..2]`, `tile_ndc`); produces
//! [`ZBinLists`]:
//!
//! - `order`: the point/spot/area lights that reach in front of the near plane, sorted by the
//!   view depth of their bounding sphere's centre (position `p` → index into the light list);
//! - `bins`: per exponential depth bin ([`ZBINS`], fitted to the lights' depth range as the
//!   froxel slices were: `start`, `far`), the first and last sorted position of the lights whose
//!   depth range touches the bin (`first > last`: none);
//! - `words`: per screen tile, one bit per sorted position, set when the light's sphere (and an
//!   area light's range box) touches the tile's frustum anywhere in the light's depth range;
//!   word-major (`words[w · tiles + t]` holds positions `32w … 32w + 31` of tile `t`).
//!
//! A fragment in tile `t` and bin `k` shades the set bits of `t`'s words between `bins[k]`'s
//! first and last position: every light that reaches it (its tile's bit is set, its depth is
//! in the bin's range) and possibly some that do not, which add exact zeros (the light math
//! windows to 0 beyond the range). Nothing is ever dropped: the memory is
//! `4 · tiles · ⌈lights / 32⌉ + 8 · ZBINS` bytes (2.5 MiB at 10,000 lights and 960×540),
//! independent of how much the lights overlap, and the renderer grows its buffers to fit.
//!
//! CPU work: a sort of the lights, one pass over each light's depth span (filled once per bin
//! through a skip list), per (light, tile row) one run of columns (its bit marked where the
//! run starts and ends), and one sweep per word along each row that carries the marked bits
//! into the words; the words of 32 lights are independent, so they are built in parallel
//! (rayon) by word.
//! Invariants: spheres come from `assign::view_sphere` (widened so GPU rounding cannot lose a
//! light), tile edges are `ClusterGrid::edges`, and bins use `slice_of`'s formula, which the
//! shader mirrors.

use glam::Vec3;
use rayon::prelude::*;

use super::area_bounds::AreaBox;
use super::assign::{ClusterGrid, ClusterView, light_depth_range, slice_depth, slice_of};
use super::binning::view_bounds;
use crate::render::gpu_types::{GpuLight, LIGHT_DIRECTIONAL};

/// Exponential depth bins (8 bytes each on the GPU).
pub const ZBINS: u32 = 512;

/// Tile-edge slack, in tiles, so a float rounding in the run bounds cannot lose a tile.
const EDGE_SLACK: f32 = 1e-3;

/// One frame's z-binned lists (see the module docs).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ZBinLists {
    /// Per bin: first and last sorted position of the lights touching it (`[u32::MAX, 0]`: none).
    pub bins: Vec<[u32; 2]>,
    /// Per (word, tile), word-major: bit `b` of `words[w · tiles + t]` is sorted position
    /// `32w + b` touching tile `t`.
    pub words: Vec<u32>,
    /// Sorted position → index into the frame's light list.
    pub order: Vec<u32>,
    /// Screen tiles (`dims[0] · dims[1]`).
    pub tiles: u32,
    /// View depth where bin 0 begins and the last bin ends, metres.
    pub start: f32,
    pub far: f32,
    /// Leading directional lights (in no list: the shader loops over them for every fragment).
    pub directional: u32,
}

impl ZBinLists {
    /// `bins / ln(far / start)`: a view depth's bin is `floor(ln(depth / start) · scale)`.
    pub fn bin_scale(&self) -> f32 {
        ZBINS as f32 / (self.far / self.start).ln()
    }

    /// Words per tile (`⌈sorted lights / 32⌉`).
    pub fn words_per_tile(&self) -> usize {
        self.order.len().div_ceil(32)
    }

    /// The lights (indices into the light list) the shader shades for a fragment in tile `t`
    /// and bin `k`, in its order (ascending sorted position).
    pub fn walk(&self, t: u32, k: u32) -> impl Iterator<Item = u32> + '_ {
        let [first, last] = self.bins[k as usize];
        let positions = if first > last { 1..1 } else { first..last + 1 };
        positions
            .filter(move |&p| self.words[(p / 32 * self.tiles + t) as usize] & (1 << (p % 32)) != 0)
            .map(|p| self.order[p as usize])
    }
}

/// A light to bin: index into the light list, view sphere (`None`: an out-of-order
/// directional light, in every tile and bin), its first and last bin and their depth span.
#[derive(Clone, Copy, Debug)]
struct Binned {
    light: u32,
    sphere: Option<(Vec3, f32)>,
    depths: [f32; 2],
    bins: [u32; 2],
}

/// The z-binning with its scratch kept between frames (the clustered mode holds one).
#[derive(Default)]
pub struct ZBinner {
    spheres: Vec<Option<(Vec3, f32)>>,
    area_boxes: Vec<Option<AreaBox>>,
    binned: Vec<Binned>,
    keys: Vec<u64>,
    sorted: Vec<Binned>,
    next: Vec<u32>,
}

/// An f32's bits as a u32 that orders like the float (negative below positive).
fn ordered_bits(v: f32) -> u32 {
    let b = v.to_bits();
    if b >> 31 == 1 { !b } else { b | (1 << 31) }
}

impl ZBinner {
    /// Bins `lights` for `grid`'s tiles seen from `view` into `out` (every field replaced, its
    /// allocations reused).
    pub fn bin(
        &mut self,
        view: &ClusterView,
        lights: &[GpuLight],
        grid: &ClusterGrid,
        out: &mut ZBinLists,
    ) {
        let [gx, gy, _] = grid.dims;
        let tiles = (gx * gy) as usize;
        view_bounds(view, lights, &mut self.spheres, &mut self.area_boxes);
        let (start, far) = light_depth_range(view.near, self.spheres.iter().flatten().copied());
        out.start = start;
        out.far = far;
        out.tiles = tiles as u32;
        out.directional = lights
            .iter()
            .take_while(|l| l.kind == LIGHT_DIRECTIONAL)
            .count() as u32;
        let scale = out.bin_scale();
        // 1. The lights in front of the near plane, their depth spans and bins.
        self.binned.clear();
        for (li, light) in lights.iter().enumerate().skip(out.directional as usize) {
            let b = match self.spheres[li] {
                None if light.kind == LIGHT_DIRECTIONAL => Binned {
                    light: li as u32,
                    sphere: None,
                    depths: [0.0, f32::INFINITY],
                    bins: [0, ZBINS - 1],
                },
                Some((c, r)) if c.z + r >= view.near => {
                    let (mut zn, mut zf) = ((c.z - r).max(view.near), c.z + r);
                    if let Some(a) = &self.area_boxes[li] {
                        let reach: f32 = (0..3).map(|i| a.axes[i].z.abs() * a.half[i]).sum();
                        zn = zn.max(a.center.z - reach);
                        zf = zf.min(a.center.z + reach);
                        if zf < zn {
                            continue;
                        }
                    }
                    let k0 = slice_of(zn.max(start), start, scale, ZBINS);
                    let k1 = slice_of(zf, start, scale, ZBINS);
                    Binned {
                        light: li as u32,
                        sphere: Some((c, r)),
                        // The tiles are tested over the whole bins: every (tile, bin) cell's
                        // box lies within the tile's box over these depths.
                        depths: [
                            slice_depth(k0, start, far, ZBINS),
                            slice_depth(k1 + 1, start, far, ZBINS),
                        ],
                        bins: [k0, k1],
                    }
                }
                _ => continue,
            };
            self.binned.push(b);
        }
        // 2. Sorted by the depth of the sphere's centre (out-of-order directional lights first).
        self.keys.clear();
        self.keys
            .extend(self.binned.iter().enumerate().map(|(i, b)| {
                let depth = b.sphere.map_or(f32::NEG_INFINITY, |(c, _)| c.z);
                ((ordered_bits(depth) as u64) << 32) | i as u64
            }));
        self.keys.sort_unstable();
        self.sorted.clear();
        self.sorted
            .extend(self.keys.iter().map(|&k| self.binned[k as u32 as usize]));
        out.order.clear();
        out.order.extend(self.sorted.iter().map(|b| b.light));
        // 3. Per bin the first and the last sorted light touching it: each bin filled once,
        // the filled bins skipped through `next` (a union-find with path halving).
        out.bins.clear();
        out.bins.resize(ZBINS as usize, [u32::MAX, 0]);
        for pass in 0..2 {
            self.next.clear();
            self.next.extend(0..=ZBINS);
            let find = |next: &mut [u32], mut k: u32| {
                while next[k as usize] != k {
                    let up = next[next[k as usize] as usize];
                    next[k as usize] = up;
                    k = up;
                }
                k
            };
            let n = self.sorted.len();
            for i in 0..n {
                let p = if pass == 0 { i } else { n - 1 - i };
                let [k0, k1] = self.sorted[p].bins;
                let mut k = find(&mut self.next, k0);
                while k <= k1 {
                    out.bins[k as usize][pass] = p as u32;
                    self.next[k as usize] = k + 1;
                    k = find(&mut self.next, k + 1);
                }
            }
        }
        // 4. The tile bits, 32 lights (one word per tile) at a time: per tile row, each
        // light's run of columns marks its bit where the run starts and where it ends, and a
        // sweep along the row carries the bits between (cost per (light, row) and per word,
        // not per (light, tile)).
        // Every word is written below: a longer list from an earlier frame is only cut.
        let words = self.sorted.len().div_ceil(32) * tiles;
        if out.words.len() < words {
            out.words.resize(words, 0);
        } else {
            out.words.truncate(words);
        }
        let screen = TileRuns::new(view, grid);
        let (sorted, area_boxes) = (&self.sorted, &self.area_boxes);
        let (gx, row) = (gx as usize, gx as usize + 1);
        out.words
            .par_chunks_mut(tiles.max(1))
            .enumerate()
            .for_each_init(
                || vec![0u32; 2 * row * gy as usize],
                |marks, (w, chunk)| {
                    marks.fill(0);
                    let (starts, ends) = marks.split_at_mut(row * gy as usize);
                    let lights = &sorted[w * 32..(w * 32 + 32).min(sorted.len())];
                    let mut everywhere = 0u32;
                    for (b, l) in lights.iter().enumerate() {
                        let bit = 1u32 << b;
                        let Some((c, r)) = l.sphere else {
                            everywhere |= bit;
                            continue;
                        };
                        let area = area_boxes[l.light as usize].as_ref();
                        screen.runs(c, r, l.depths, area, |j, i0, i1| {
                            starts[j * row + i0] |= bit;
                            ends[j * row + i1] |= bit;
                        });
                    }
                    for (j, words) in chunk.chunks_mut(gx).enumerate() {
                        let mut on = everywhere;
                        for (i, word) in words.iter_mut().enumerate() {
                            on = (on & !ends[j * row + i]) | starts[j * row + i];
                            *word = on;
                        }
                    }
                },
            );
    }
}

/// The screen tiles' edges and the projection: per light, the runs of tiles its sphere
/// touches, one per tile row.
struct TileRuns {
    gx: usize,
    gy: usize,
    /// 1 / the NDC size of a tile, and `proj_scale`.
    inv_tile: glam::Vec2,
    scale: glam::Vec2,
    /// NDC x of the columns' left edges, y of the rows' top edges (clamped to the screen).
    xs: Vec<f32>,
    ys: Vec<f32>,
}

impl TileRuns {
    fn new(view: &ClusterView, grid: &ClusterGrid) -> Self {
        let (xs, ys) = grid.edges();
        Self {
            gx: grid.dims[0] as usize,
            gy: grid.dims[1] as usize,
            inv_tile: grid.tile_ndc.recip(),
            scale: view.proj_scale,
            xs,
            ys,
        }
    }

    /// The NDC range of view-space coordinates `lo..hi` over depths `zn..zf` (`s`: the
    /// projection scale of that axis).
    fn ndc(lo: f32, hi: f32, [zn, zf]: [f32; 2], s: f32) -> (f32, f32) {
        let max = s * hi / if hi > 0.0 { zn } else { zf };
        let min = s * lo / if lo < 0.0 { zn } else { zf };
        (min, max)
    }

    /// Calls `push(row, first_column, end_column)` per tile row for the columns whose frustum (between
    /// depths `depths`) the sphere `c`, `r` (and `area`'s box) may touch: every tile holding a
    /// point of the sphere within those depths is in a run. Per row, the row's view-space y
    /// range over the depths leaves the radius `√(r² − dy² − dz²)` in x, whose NDC extent
    /// gives the columns.
    fn runs(
        &self,
        c: Vec3,
        r: f32,
        depths: [f32; 2],
        area: Option<&AreaBox>,
        mut push: impl FnMut(usize, usize, usize),
    ) {
        let [zn, zf] = depths;
        let dz = (zn - c.z).max(c.z - zf).max(0.0);
        let rem_z = r * r - dz * dz;
        if rem_z < 0.0 {
            return;
        }
        let (sx, sy) = (self.scale.x, self.scale.y);
        let (ny0, ny1) = Self::ndc(c.y - r, c.y + r, depths, sy);
        let row = |ny: f32| (1.0 - ny) * self.inv_tile.y;
        let (j0, j1) = (first(row(ny1), self.gy), end(row(ny0), self.gy));
        let col = |nx: f32| (nx + 1.0) * self.inv_tile.x;
        let span = |n0: f32, n1: f32, s: f32| {
            let lo = (n0 * zn).min(n0 * zf) / s;
            let hi = (n1 * zn).max(n1 * zf) / s;
            (lo, hi)
        };
        for j in j0..j1 {
            let (y_lo, y_hi) = span(self.ys[j + 1], self.ys[j], sy);
            let dy = (y_lo - c.y).max(c.y - y_hi).max(0.0);
            let rem = rem_z - dy * dy;
            if rem < 0.0 {
                continue;
            }
            let rx = rem.sqrt();
            let (nx0, nx1) = Self::ndc(c.x - rx, c.x + rx, depths, sx);
            let (mut i0, mut i1) = (first(col(nx0), self.gx), end(col(nx1), self.gx));
            if let Some(a) = area {
                // A row's tiles over these depths share their y and depth extent, so those
                // whose box touches the (convex) range box are consecutive: trimmed at both ends.
                let touches = |i: usize| {
                    let (x_lo, x_hi) = span(self.xs[i], self.xs[i + 1], sx);
                    a.touches_aabb(Vec3::new(x_lo, y_lo, zn), Vec3::new(x_hi, y_hi, zf))
                };
                while i0 < i1 && !touches(i0) {
                    i0 += 1;
                }
                while i1 > i0 && !touches(i1 - 1) {
                    i1 -= 1;
                }
            }
            if i1 > i0 {
                push(j, i0, i1);
            }
        }
    }
}

/// The first tile of `n` a run starting at tile coordinate `v` may touch.
fn first(v: f32, n: usize) -> usize {
    ((v - EDGE_SLACK).floor().max(0.0) as usize).min(n)
}

/// One past the last tile of `n` a run ending at tile coordinate `v` may touch.
fn end(v: f32, n: usize) -> usize {
    (((v + EDGE_SLACK).floor() + 1.0).max(0.0) as usize).min(n)
}

#[cfg(test)]
#[path = "zbin_tests.rs"]
pub(crate) mod tests;
