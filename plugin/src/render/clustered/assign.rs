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
use rayon::prelude::*;

use crate::camera::ExtractedView;
use crate::light::spot_bounding_sphere;
use crate::render::clustered::area_bounds::AreaBox;
use crate::render::gpu_types::{GpuLight, LIGHT_DIRECTIONAL, LIGHT_POINT, LIGHT_SPOT};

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
    fn edges(&self) -> (Vec<f32>, Vec<f32>) {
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
fn view_sphere(view: &ClusterView, light: &GpuLight) -> Option<(Vec3, f32)> {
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
fn light_depth_range(near: f32, spheres: impl Iterator<Item = (Vec3, f32)>) -> (f32, f32) {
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
/// Slices are binned in parallel (rayon): a slice's clusters are contiguous in the table, so
/// each slice sorts its own few thousand clusters and the slices are concatenated in order;
/// lights are visited in list order, so each cluster's lights come out ascending.
pub fn assign_lights(view: &ClusterView, lights: &[GpuLight], grid: &ClusterGrid) -> ClusterLists {
    let [gx, gy, gz] = grid.dims;
    // Each light's view sphere once: the depth range and the binning both need it.
    let spheres: Vec<Option<(Vec3, f32)>> = lights.iter().map(|l| view_sphere(view, l)).collect();
    let (start, far) = light_depth_range(view.near, spheres.iter().flatten().copied());
    let mut lists = ClusterLists {
        start,
        far,
        directional: lights
            .iter()
            .take_while(|l| l.kind == LIGHT_DIRECTIONAL)
            .count() as u32,
        ..Default::default()
    };
    let scale = lists.slice_scale(gz);
    let slice_depths: Vec<f32> = (0..=gz).map(|k| slice_depth(k, start, far, gz)).collect();
    let edges = grid.edges();
    // Per light in list order: its view sphere and slice span (`None`: in every cluster).
    let spans: Vec<(u32, Option<(Vec3, f32)>, u32, u32)> = lights
        .iter()
        .zip(&spheres)
        .enumerate()
        .skip(lists.directional as usize)
        .filter_map(|(li, (light, &sphere))| match sphere {
            None => (light.kind == LIGHT_DIRECTIONAL).then_some((li as u32, None, 0, gz - 1)),
            Some((c, r)) if c.z + r >= view.near => Some((
                li as u32,
                Some((c, r)),
                slice_of((c.z - r).max(start), start, scale, gz),
                slice_of(c.z + r, start, scale, gz),
            )),
            Some(_) => None,
        })
        .collect();
    let tiles = (gx * gy) as usize;
    // Area lights: their range box in view space (x, y, depth), widened like the spheres.
    let area_boxes: Vec<Option<AreaBox>> = lights
        .iter()
        .map(|l| {
            let b = AreaBox::of(l)?.transformed(&view.view_from_world, true);
            let widen = 1e-4 * (b.half.max_element() + b.center.length());
            Some(AreaBox {
                half: b.half + Vec3::splat(widen),
                ..b
            })
        })
        .collect();
    let slices: Vec<SliceLists> = (0..gz)
        .into_par_iter()
        .map(|k| {
            let boxes = SliceBoxes::new(
                view,
                &edges,
                slice_depths[k as usize],
                slice_depths[k as usize + 1],
            );
            let mut pairs: Vec<(u32, u32)> = Vec::new();
            for &(li, sphere, k0, k1) in &spans {
                if k < k0 || k > k1 {
                    continue;
                }
                match (sphere, &area_boxes[li as usize]) {
                    (Some((c, r)), Some(area)) => boxes.bin(c, r, |t| {
                        let (lo, hi) = boxes.tile_box(t);
                        if area.touches_aabb(lo, hi) {
                            pairs.push((t, li));
                        }
                    }),
                    (Some((c, r)), None) => boxes.bin(c, r, |t| pairs.push((t, li))),
                    (None, _) => pairs.extend((0..tiles as u32).map(|t| (t, li))),
                }
            }
            SliceLists::sort(pairs, tiles, grid.max_per_cluster)
        })
        .collect();
    let mut offset = 0u32;
    lists.offsets_counts.reserve(grid.count());
    lists
        .indices
        .reserve(slices.iter().map(|s| s.indices.len()).sum());
    for slice in &slices {
        lists.overflow += slice.dropped;
        let mut pos = 0usize;
        for &n in &slice.counts {
            let kept = n.min(grid.index_budget - offset);
            lists.overflow += n - kept;
            lists.offsets_counts.push([offset, kept]);
            lists
                .indices
                .extend_from_slice(&slice.indices[pos..pos + kept as usize]);
            pos += n as usize;
            offset += kept;
        }
    }
    lists
}

/// One slice's lists: per tile a count (capped), the indices tile by tile, and the entries
/// the cap dropped.
struct SliceLists {
    counts: Vec<u32>,
    indices: Vec<u32>,
    dropped: u32,
}

impl SliceLists {
    /// Counting sort of `(tile, light)` pairs (lights ascending per tile as given), keeping at
    /// most `cap` per tile.
    fn sort(pairs: Vec<(u32, u32)>, tiles: usize, cap: u32) -> Self {
        let mut counts = vec![0u32; tiles];
        for &(t, _) in &pairs {
            counts[t as usize] += 1;
        }
        let mut dropped = 0;
        let mut next = vec![0u32; tiles];
        let mut total = 0u32;
        for (t, n) in counts.iter_mut().enumerate() {
            dropped += n.saturating_sub(cap);
            *n = (*n).min(cap);
            next[t] = total;
            total += *n;
        }
        let mut indices = vec![0u32; total as usize];
        let ends: Vec<u32> = next.iter().zip(&counts).map(|(o, n)| o + n).collect();
        for (t, li) in pairs {
            let slot = &mut next[t as usize];
            if *slot < ends[t as usize] {
                indices[*slot as usize] = li;
                *slot += 1;
            }
        }
        Self {
            counts,
            indices,
            dropped,
        }
    }
}

/// The view-space AABBs of one slice's clusters, per column (x range) and per row (y range),
/// computed once per slice for every light tested against it. Ranges grow with the column and
/// shrink with the row (rows run down the screen).
struct SliceBoxes {
    zn: f32,
    zf: f32,
    col_lo: Vec<f32>,
    col_hi: Vec<f32>,
    row_lo: Vec<f32>,
    row_hi: Vec<f32>,
}

impl SliceBoxes {
    fn new(view: &ClusterView, (xs, ys): &(Vec<f32>, Vec<f32>), zn: f32, zf: f32) -> Self {
        let (sx, sy) = (view.proj_scale.x, view.proj_scale.y);
        let lo = |n: f32, s: f32| (n * zn).min(n * zf) / s;
        let hi = |n: f32, s: f32| (n * zn).max(n * zf) / s;
        let (gx, gy) = (xs.len() - 1, ys.len() - 1);
        Self {
            zn,
            zf,
            col_lo: (0..gx).map(|i| lo(xs[i], sx)).collect(),
            col_hi: (0..gx).map(|i| hi(xs[i + 1], sx)).collect(),
            row_lo: (0..gy).map(|j| lo(ys[j + 1], sy)).collect(),
            row_hi: (0..gy).map(|j| hi(ys[j], sy)).collect(),
        }
    }

    /// View-space AABB (`x, y, depth`) of tile `t`'s cluster in this slice.
    fn tile_box(&self, t: u32) -> (Vec3, Vec3) {
        let gx = self.col_lo.len();
        let (i, j) = (t as usize % gx, t as usize / gx);
        (
            Vec3::new(self.col_lo[i], self.row_lo[j], self.zn),
            Vec3::new(self.col_hi[i], self.row_hi[j], self.zf),
        )
    }

    /// Calls `push(tile)` (tile = row · columns + column) for every cluster of this slice whose
    /// AABB the view sphere (`c`, `r`) touches: per row, the squared radius left after the
    /// row's y and the slice's z distance gives the x interval, and the columns whose boxes
    /// overlap it are a contiguous run (the same test as [`sphere_touches_aabb`] per cluster).
    fn bin(&self, c: Vec3, r: f32, mut push: impl FnMut(u32)) {
        let dz = (self.zn - c.z).max(c.z - self.zf).max(0.0);
        let rem_z = r * r - dz * dz;
        if rem_z < 0.0 {
            return;
        }
        let gx = self.col_lo.len();
        // Rows whose y range reaches c.y ± r: row_hi descends, row_lo descends.
        let j0 = self.row_lo.partition_point(|&lo| lo > c.y + r);
        let j1 = self.row_hi.partition_point(|&hi| hi >= c.y - r);
        for j in j0..j1 {
            let dy = (self.row_lo[j] - c.y).max(c.y - self.row_hi[j]).max(0.0);
            let rem = rem_z - dy * dy;
            if rem < 0.0 {
                continue;
            }
            let rx = rem.sqrt();
            let i0 = self.col_hi.partition_point(|&hi| hi < c.x - rx);
            let i1 = self.col_lo.partition_point(|&lo| lo <= c.x + rx).min(gx);
            for i in i0..i1 {
                push((j * gx + i) as u32);
            }
        }
    }
}

#[cfg(test)]
#[path = "assign_tests.rs"]
mod tests;
