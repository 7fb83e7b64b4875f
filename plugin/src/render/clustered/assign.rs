//! CPU light assignment to the froxel grid: pure functions over plain data.
//!
//! Consumes the view (`ClusterView`), the frame's `GpuLight`s (directional, then point, then
//! spot) and a [`ClusterGrid`]; produces [`ClusterLists`]: per cluster an (offset, count) into
//! one flat index list, plus the number of entries dropped for lack of room.
//!
//! Coordinates: view space with `depth = −z_view > 0`; NDC x right, NDC y up; tile row 0 is the
//! top of the screen (as `@builtin(position).y`). Slice `k` covers view depths
//! `start·(far/start)^(k/Z) … start·(far/start)^((k+1)/Z)`; `far` and `start` are the largest
//! and smallest view depth (≥ near) any point/spot light's bounding sphere reaches (no light
//! lights anything outside, so depths past `far` fall into the last slice and depths before
//! `start` into the first without losing a light). The shader bins a fragment with the same
//! formula; spheres are widened by 10⁻⁴ of their distance so its rounding cannot lose a light.

use glam::{Mat4, UVec2, Vec2, Vec3};

pub use super::binning::ClusterAssigner;
use crate::camera::ExtractedView;
use crate::light::spot_bounding_sphere;
use crate::render::gpu_types::{GpuLight, LIGHT_POINT, LIGHT_SPOT};

/// Pixels per side of a cluster's screen tile, at most [`MAX_TILES`] across: larger targets
/// get tiles of a multiple of this size, so the grid (and its CPU cost and memory) stays that
/// of 960×540 while each tile covers the same share of the screen.
pub const TILE_PX: u32 = 16;
/// Most tiles across and down ([`TILE_PX`] tiles of a 960×540 target).
pub const MAX_TILES: [u32; 2] = [60, 34];
/// Exponential depth slices.
pub const SLICES: u32 = 96;
/// Lights one cluster holds; further lights of that cluster are dropped (and counted).
pub const MAX_LIGHTS_PER_CLUSTER: u32 = 512;
/// Entries of the flat index list over all clusters (32 MiB of `u32`).
pub const MAX_LIGHT_INDICES: u32 = 1 << 23;

/// What assignment needs of the view.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ClusterView {
    pub view_from_world: Mat4,
    /// `clip_from_view[0][0]`, `[1][1]`: `ndc = scale · view.xy / depth`.
    pub proj_scale: Vec2,
    /// Near plane, metres (depth 1 in reverse Z).
    pub near: f32,
}

impl ClusterView {
    pub fn new(view: &ExtractedView) -> Self {
        Self {
            view_from_world: view.view_from_world,
            proj_scale: Vec2::new(view.clip_from_view.x_axis.x, view.clip_from_view.y_axis.y),
            near: view.near_m,
        }
    }
}

/// Grid size and capacities.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ClusterGrid {
    /// x × y × depth slices.
    pub dims: [u32; 3],
    /// NDC width and height of one screen tile (tile `i` starts at NDC x `−1 + i·w`, row `j`
    /// at NDC y `1 − j·h`); the last column and row may reach past the screen's edge.
    pub tile_ndc: Vec2,
    pub max_per_cluster: u32,
    pub index_budget: u32,
}

impl ClusterGrid {
    /// The renderer's grid for a `size` target: square tiles of [`TILE_PX`] pixels, or the
    /// smallest multiple of it that keeps the grid within [`MAX_TILES`] (the last column and row
    /// cut by the edge), × [`SLICES`].
    pub fn for_viewport(size: UVec2) -> Self {
        let size = size.max(UVec2::ONE);
        let scale = (size.x.div_ceil(TILE_PX * MAX_TILES[0]))
            .max(size.y.div_ceil(TILE_PX * MAX_TILES[1]))
            .max(1);
        let tile = TILE_PX * scale;
        Self {
            dims: [size.x.div_ceil(tile), size.y.div_ceil(tile), SLICES],
            tile_ndc: 2.0 * tile as f32 / size.as_vec2(),
            max_per_cluster: MAX_LIGHTS_PER_CLUSTER,
            index_budget: MAX_LIGHT_INDICES,
        }
    }

    /// `dims` tiles and slices splitting the screen evenly, with the renderer's capacities.
    pub fn uniform(dims: [u32; 3]) -> Self {
        Self {
            dims,
            tile_ndc: Vec2::new(2.0 / dims[0] as f32, 2.0 / dims[1] as f32),
            max_per_cluster: MAX_LIGHTS_PER_CLUSTER,
            index_budget: MAX_LIGHT_INDICES,
        }
    }

    pub fn count(&self) -> usize {
        (self.dims[0] * self.dims[1] * self.dims[2]) as usize
    }

    pub fn index(&self, x: u32, y: u32, z: u32) -> usize {
        ((z * self.dims[1] + y) * self.dims[0] + x) as usize
    }

    /// The screen tile (column, row) holding NDC point (`nx`, `ny`) (the shader's binning).
    pub fn tile_of_ndc(&self, nx: f32, ny: f32) -> (u32, u32) {
        let t = |v: f32, w: f32, n: u32| ((v / w).max(0.0) as u32).min(n - 1);
        (
            t(nx + 1.0, self.tile_ndc.x, self.dims[0]),
            t(1.0 - ny, self.tile_ndc.y, self.dims[1]),
        )
    }

    /// NDC x of the left edges of the columns (`dims[0] + 1` values) and y of the top edges
    /// of the rows (`dims[1] + 1`), clamped to the screen.
    pub(super) fn edges(&self) -> (Vec<f32>, Vec<f32>) {
        let xs = (0..=self.dims[0])
            .map(|i| (-1.0 + i as f32 * self.tile_ndc.x).min(1.0))
            .collect();
        let ys = (0..=self.dims[1])
            .map(|j| (1.0 - j as f32 * self.tile_ndc.y).max(-1.0))
            .collect();
        (xs, ys)
    }
}

/// The per-cluster light lists of one frame.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ClusterLists {
    /// Per cluster (x fastest, then y, then slice): offset into `indices`, count.
    pub offsets_counts: Vec<[u32; 2]>,
    /// Indices into the frame's light list, ascending within each cluster.
    pub indices: Vec<u32>,
    /// (cluster, light) entries dropped: cluster full or index budget spent.
    pub overflow: u32,
    /// View depth where slice 0 begins, metres: the nearest reach of any light sphere (at least
    /// `near`). Nearer fragments fall into slice 0; no punctual light reaches them.
    pub start: f32,
    /// View depth of the end of the last slice, metres.
    pub far: f32,
    /// Leading directional lights (not in any list: the shader loops over them for every
    /// fragment).
    pub directional: u32,
}

impl ClusterLists {
    /// `slices / ln(far / start)`: a view depth's slice is `floor(ln(depth / start) · scale)`.
    pub fn slice_scale(&self, slices: u32) -> f32 {
        slices as f32 / (self.far / self.start).ln()
    }
}

/// World-space bounding sphere of a point, spot or area light; `None` for directional lights.
pub fn light_sphere(light: &GpuLight) -> Option<(Vec3, f32)> {
    let position = Vec3::from_array(light.position);
    match light.kind {
        LIGHT_POINT => Some((position, light.range)),
        // Cones wider than a hemisphere: the point-light sphere still bounds them.
        LIGHT_SPOT if light.spot_cos_outer < 0.0 => Some((position, light.range)),
        LIGHT_SPOT => Some(spot_bounding_sphere(
            position,
            Vec3::from_array(light.direction),
            light.range,
            light.spot_cos_outer.min(1.0).acos(),
        )),
        // Area lights: around the centre, range + half-diagonal.
        _ if light.is_area() => light.area_sphere(),
        _ => None,
    }
}

/// View-space sphere `(x, y, depth)` and radius, widened by a hair so that fragments binned
/// into a neighbouring cluster by GPU rounding still find every light that reaches them.
pub(super) fn view_sphere(view: &ClusterView, light: &GpuLight) -> Option<(Vec3, f32)> {
    let (center, radius) = light_sphere(light)?;
    let c = view.view_from_world.transform_point3(center);
    let c = Vec3::new(c.x, c.y, -c.z);
    Some((c, radius + 1e-4 * (radius + c.length())))
}

/// Depth where slice `k` starts (`k = slices` gives `far`).
pub fn slice_depth(k: u32, start: f32, far: f32, slices: u32) -> f32 {
    if k >= slices {
        far
    } else {
        start * (far / start).powf(k as f32 / slices as f32)
    }
}

/// The slice holding view depth `depth` (the CPU mirror of the shader's formula).
pub fn slice_of(depth: f32, start: f32, scale: f32, slices: u32) -> u32 {
    ((depth / start).ln() * scale)
        .floor()
        .clamp(0.0, (slices - 1) as f32) as u32
}

/// View-space AABB (`x, y, depth`) of cluster (x, y, slice) with slice depths `zn..zf`,
/// computed cluster by cluster: the tests' oracle for [`SliceBoxes::bin`]'s per-row runs.
#[cfg(test)]
pub fn cluster_aabb(
    view: &ClusterView,
    grid: &ClusterGrid,
    x: u32,
    y: u32,
    zn: f32,
    zf: f32,
) -> (Vec3, Vec3) {
    let nx0 = (-1.0 + x as f32 * grid.tile_ndc.x).min(1.0);
    let nx1 = (-1.0 + (x + 1) as f32 * grid.tile_ndc.x).min(1.0);
    let ny1 = (1.0 - y as f32 * grid.tile_ndc.y).max(-1.0);
    let ny0 = (1.0 - (y + 1) as f32 * grid.tile_ndc.y).max(-1.0);
    ndc_box_aabb(view, [nx0, nx1], [ny0, ny1], zn, zf)
}

/// View-space AABB of the screen rectangle `nx × ny` (NDC, ascending) between depths `zn..zf`.
#[cfg(test)]
fn ndc_box_aabb(view: &ClusterView, nx: [f32; 2], ny: [f32; 2], zn: f32, zf: f32) -> (Vec3, Vec3) {
    let (sx, sy) = (view.proj_scale.x, view.proj_scale.y);
    let lo = Vec3::new(
        (nx[0] * zn).min(nx[0] * zf) / sx,
        (ny[0] * zn).min(ny[0] * zf) / sy,
        zn,
    );
    let hi = Vec3::new(
        (nx[1] * zn).max(nx[1] * zf) / sx,
        (ny[1] * zn).max(ny[1] * zf) / sy,
        zf,
    );
    (lo, hi)
}

/// Does the sphere touch the box?
pub fn sphere_touches_aabb(center: Vec3, radius: f32, lo: Vec3, hi: Vec3) -> bool {
    let d = center - center.clamp(lo, hi);
    d.length_squared() <= radius * radius
}

/// The depth range `(start, far)` the slices span for these view spheres (`view_sphere`): the
/// nearest and deepest reach of any sphere, clamped to `near…` (`far` at least `2·near`,
/// `start` below `far`).
pub(super) fn light_depth_range(
    near: f32,
    spheres: impl Iterator<Item = (Vec3, f32)>,
) -> (f32, f32) {
    let (lo, hi) = spheres
        .filter(|(c, r)| c.z + r >= near)
        .fold((f32::INFINITY, 0.0f32), |(lo, hi), (c, r)| {
            (lo.min(c.z - r), hi.max(c.z + r))
        });
    let far = (hi * 1.001).max(2.0 * near);
    let start = if lo.is_finite() {
        (lo * 0.999).max(near)
    } else {
        near
    };
    (start.min(far / 1.01), far)
}

/// Assigns every point/spot/area light to each cluster its bounding sphere touches (sphere vs
/// the cluster's view-space AABB; an area light's cluster must also touch its range box,
/// `area_bounds::AreaBox`), testing per depth slice only the tiles under the sphere's
/// cross-section in that slice (the disc of radius √(r² − d²), d the distance from the centre
/// to the slice's nearest depth). Directional lights lead the list and go in no cluster list
/// (`directional` counts them); a directional light out of that order is put in every
/// cluster. A cluster keeps its first `max_per_cluster` lights in list order; entries past
/// that or past the index budget (spent slice by slice, tile by tile) are dropped and counted
/// in `overflow`.
///
/// A new [`ClusterAssigner`] each call; the renderer keeps one (and the lists) between frames.
pub fn assign_lights(view: &ClusterView, lights: &[GpuLight], grid: &ClusterGrid) -> ClusterLists {
    let mut lists = ClusterLists::default();
    ClusterAssigner::default().assign(view, lights, grid, &mut lists);
    lists
}

/// [`assign_lights`] into `out` (its allocations reused) with a fresh [`ClusterAssigner`].
pub fn assign_lights_into(
    view: &ClusterView,
    lights: &[GpuLight],
    grid: &ClusterGrid,
    out: &mut ClusterLists,
) {
    ClusterAssigner::default().assign(view, lights, grid, out);
}

/// The view-space AABBs of one slice's clusters, per column (x range) and per row (y range),
/// computed once per slice for every light tested against it. Ranges grow with the column and
/// shrink with the row (rows run down the screen). Reusable: [`SliceBoxes::set`] refills the
/// allocations.
#[derive(Clone, Debug, Default)]
pub(super) struct SliceBoxes {
    zn: f32,
    zf: f32,
    /// `proj_scale`, and 1 / the tile's NDC size (the searches' starting guesses).
    scale: Vec2,
    inv_tile: Vec2,
    col_lo: Vec<f32>,
    col_hi: Vec<f32>,
    row_lo: Vec<f32>,
    row_hi: Vec<f32>,
}

impl SliceBoxes {
    pub(super) fn new(view: &ClusterView, edges: &(Vec<f32>, Vec<f32>), zn: f32, zf: f32) -> Self {
        let mut boxes = Self::default();
        boxes.set(view, edges, zn, zf);
        boxes
    }

    /// The boxes of the slice `zn..zf` of the grid with these column and row `edges`
    /// ([`ClusterGrid::edges`]).
    pub(super) fn set(
        &mut self,
        view: &ClusterView,
        (xs, ys): &(Vec<f32>, Vec<f32>),
        zn: f32,
        zf: f32,
    ) {
        let (sx, sy) = (view.proj_scale.x, view.proj_scale.y);
        let lo = |n: f32, s: f32| (n * zn).min(n * zf) / s;
        let hi = |n: f32, s: f32| (n * zn).max(n * zf) / s;
        let (gx, gy) = (xs.len() - 1, ys.len() - 1);
        (self.zn, self.zf) = (zn, zf);
        self.scale = view.proj_scale;
        // Tile sizes from the first edges (the last tile may be cut: the guesses only).
        self.inv_tile = Vec2::new(1.0 / (xs[1] - xs[0]), 1.0 / (ys[0] - ys[1]));
        let refill = |v: &mut Vec<f32>, n: usize, f: &dyn Fn(usize) -> f32| {
            v.clear();
            v.extend((0..n).map(f));
        };
        refill(&mut self.col_lo, gx, &|i| lo(xs[i], sx));
        refill(&mut self.col_hi, gx, &|i| hi(xs[i + 1], sx));
        refill(&mut self.row_lo, gy, &|j| lo(ys[j + 1], sy));
        refill(&mut self.row_hi, gy, &|j| hi(ys[j], sy));
    }

    /// View-space AABB (`x, y, depth`) of tile `t`'s cluster in this slice.
    pub(super) fn tile_box(&self, t: u32) -> (Vec3, Vec3) {
        let gx = self.col_lo.len();
        let (i, j) = (t as usize % gx, t as usize / gx);
        (
            Vec3::new(self.col_lo[i], self.row_lo[j], self.zn),
            Vec3::new(self.col_hi[i], self.row_hi[j], self.zf),
        )
    }

    /// Calls `push(first_tile, count)` once per tile row for the run of consecutive clusters of
    /// that row (tile = row · columns + column) whose AABB the view sphere (`c`, `r`) touches,
    /// rows top to bottom: per row, the squared radius left after the row's y and the slice's z
    /// distance gives the x interval, and the columns whose boxes overlap it are a contiguous
    /// run (the same test as [`sphere_touches_aabb`] per cluster). Empty runs are not pushed.
    pub(super) fn bin_runs(&self, c: Vec3, r: f32, mut push: impl FnMut(u32, u32)) {
        let dz = (self.zn - c.z).max(c.z - self.zf).max(0.0);
        let rem_z = r * r - dz * dz;
        if rem_z < 0.0 {
            return;
        }
        let gx = self.col_lo.len();
        // Where the search starts: the tile under a view-space x (y) at the sphere's depth
        // within the slice. Only a guess (a rounding away from the exact boundary, or a cut
        // last tile, costs a step or two): `seek_*` walk from it to the exact `partition_point`.
        let depth = c.z.clamp(self.zn, self.zf);
        let (kx, ky) = (self.scale.x / depth, self.scale.y / depth);
        let col = |x: f32| (x * kx + 1.0) * self.inv_tile.x;
        let row = |y: f32| (1.0 - y * ky) * self.inv_tile.y;
        // Rows whose y range reaches c.y ± r: row_hi descends, row_lo descends.
        let j0 = seek(&self.row_lo, row(c.y + r), |lo| lo > c.y + r);
        let j1 = seek(&self.row_hi, row(c.y - r) + 1.0, |hi| hi >= c.y - r);
        for j in j0..j1 {
            let dy = (self.row_lo[j] - c.y).max(c.y - self.row_hi[j]).max(0.0);
            let rem = rem_z - dy * dy;
            if rem < 0.0 {
                continue;
            }
            let rx = rem.sqrt();
            let (x0, x1) = (c.x - rx, c.x + rx);
            let i0 = seek(&self.col_hi, col(x0), |hi| hi < x0);
            let i1 = seek(&self.col_lo, col(x1) + 1.0, |lo| lo <= x1).min(gx);
            if i1 > i0 {
                push((j * gx + i0) as u32, (i1 - i0) as u32);
            }
        }
    }
}

/// `a.partition_point(pred)` (`pred` true on a prefix of `a`, false after), found by walking
/// from `guess` (any value: clamped, NaN is 0) instead of bisecting: the binning's guesses are
/// within a step or two, and this is its inner loop.
#[inline(always)]
fn seek(a: &[f32], guess: f32, pred: impl Fn(f32) -> bool) -> usize {
    let mut i = (guess.max(0.0) as usize).min(a.len());
    while i > 0 && !pred(a[i - 1]) {
        i -= 1;
    }
    while i < a.len() && pred(a[i]) {
        i += 1;
    }
    i
}

/// The assignment before [`ClusterAssigner`]: the tests' oracle and `bench cpu --compare`'s
/// "before" (not for rendering).
#[doc(hidden)]
#[path = "assign_reference.rs"]
pub mod reference;
#[cfg(test)]
#[path = "assign_tests.rs"]
pub(crate) mod tests;
