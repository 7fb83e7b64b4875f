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

use glam::{Mat4, Vec2, Vec3};

use crate::camera::ExtractedView;
use crate::gpu_types::{GpuLight, LIGHT_DIRECTIONAL, LIGHT_POINT, LIGHT_SPOT};
use crate::light::spot_bounding_sphere;

/// Tiles across the screen.
pub const GRID_X: u32 = 16;
/// Tiles down the screen.
pub const GRID_Y: u32 = 9;
/// Exponential depth slices.
pub const GRID_Z: u32 = 24;
pub const CLUSTER_COUNT: usize = (GRID_X * GRID_Y * GRID_Z) as usize;
/// Lights one cluster holds; further lights of that cluster are dropped (and counted).
pub const MAX_LIGHTS_PER_CLUSTER: u32 = 256;
/// Entries of the flat index list over all clusters (4 MiB of `u32`).
pub const MAX_LIGHT_INDICES: u32 = 1 << 20;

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
    pub max_per_cluster: u32,
    pub index_budget: u32,
}

impl Default for ClusterGrid {
    fn default() -> Self {
        Self {
            dims: [GRID_X, GRID_Y, GRID_Z],
            max_per_cluster: MAX_LIGHTS_PER_CLUSTER,
            index_budget: MAX_LIGHT_INDICES,
        }
    }
}

impl ClusterGrid {
    pub fn count(&self) -> usize {
        (self.dims[0] * self.dims[1] * self.dims[2]) as usize
    }

    pub fn index(&self, x: u32, y: u32, z: u32) -> usize {
        ((z * self.dims[1] + y) * self.dims[0] + x) as usize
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

/// World-space bounding sphere of a point or spot light; `None` for directional lights.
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

/// View-space AABB (`x, y, depth`) of cluster (x, y, slice) with slice depths `zn..zf`.
pub fn cluster_aabb(
    view: &ClusterView,
    grid: &ClusterGrid,
    x: u32,
    y: u32,
    zn: f32,
    zf: f32,
) -> (Vec3, Vec3) {
    let [gx, gy, _] = grid.dims;
    let nx0 = -1.0 + 2.0 * x as f32 / gx as f32;
    let nx1 = -1.0 + 2.0 * (x + 1) as f32 / gx as f32;
    let ny0 = 1.0 - 2.0 * (y + 1) as f32 / gy as f32;
    let ny1 = 1.0 - 2.0 * y as f32 / gy as f32;
    let (sx, sy) = (view.proj_scale.x, view.proj_scale.y);
    let lo = Vec3::new(
        (nx0 * zn).min(nx0 * zf) / sx,
        (ny0 * zn).min(ny0 * zf) / sy,
        zn,
    );
    let hi = Vec3::new(
        (nx1 * zn).max(nx1 * zf) / sx,
        (ny1 * zn).max(ny1 * zf) / sy,
        zf,
    );
    (lo, hi)
}

/// Does the sphere touch the box?
pub fn sphere_touches_aabb(center: Vec3, radius: f32, lo: Vec3, hi: Vec3) -> bool {
    let d = center - center.clamp(lo, hi);
    d.length_squared() <= radius * radius
}

/// The depth range `(start, far)` the slices span for these lights: the nearest and deepest
/// reach of any light sphere, clamped to `near…` (`far` at least `2·near`, `start` below `far`).
pub fn light_depth_range(view: &ClusterView, lights: &[GpuLight]) -> (f32, f32) {
    let (lo, hi) = lights
        .iter()
        .filter_map(|l| view_sphere(view, l))
        .filter(|(c, r)| c.z + r >= view.near)
        .fold((f32::INFINITY, 0.0f32), |(lo, hi), (c, r)| {
            (lo.min(c.z - r), hi.max(c.z + r))
        });
    let far = (hi * 1.001).max(2.0 * view.near);
    let start = if lo.is_finite() {
        (lo * 0.999).max(view.near)
    } else {
        view.near
    };
    (start.min(far / 1.01), far)
}

/// Assigns every point/spot light to each cluster its bounding sphere touches (sphere vs the
/// cluster's view-space AABB, tested for the clusters under the sphere's screen and depth
/// extent). Directional lights lead the list and go in no cluster list (`directional` counts
/// them); a directional light out of that order is put in every cluster. A cluster keeps its
/// first `max_per_cluster` lights in list order; entries past that or past the index budget
/// are dropped and counted in `overflow`.
pub fn assign_lights(view: &ClusterView, lights: &[GpuLight], grid: &ClusterGrid) -> ClusterLists {
    let [gx, gy, gz] = grid.dims;
    let near = view.near;
    let (start, far) = light_depth_range(view, lights);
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
    // (cluster, light) pairs, light-major, so each cluster's lights come out ascending.
    let mut pairs: Vec<(u32, u32)> = Vec::new();
    for (li, light) in lights.iter().enumerate().skip(lists.directional as usize) {
        let li = li as u32;
        let Some((c, r)) = view_sphere(view, light) else {
            if light.kind == LIGHT_DIRECTIONAL {
                pairs.extend((0..grid.count() as u32).map(|cl| (cl, li)));
            }
            continue;
        };
        if c.z + r < near {
            continue;
        }
        let k0 = slice_of((c.z - r).max(start), start, scale, gz);
        let k1 = slice_of(c.z + r, start, scale, gz);
        for k in k0..=k1 {
            let (zn, zf) = (slice_depths[k as usize], slice_depths[k as usize + 1]);
            let (z0, z1) = ((c.z - r).max(zn), (c.z + r).min(zf));
            if z0 > z1 {
                continue;
            }
            // NDC extent of the sphere's box clipped to this slab (depths are > 0).
            let ndc = |v0: f32, v1: f32, s: f32| {
                let a = [s * v0 / z0, s * v0 / z1, s * v1 / z0, s * v1 / z1];
                (a[0].min(a[1]), a[2].max(a[3]))
            };
            let (xlo, xhi) = ndc(c.x - r, c.x + r, view.proj_scale.x);
            let (ylo, yhi) = ndc(c.y - r, c.y + r, view.proj_scale.y);
            if xhi < -1.0 || xlo > 1.0 || yhi < -1.0 || ylo > 1.0 {
                continue;
            }
            let tile = |t: f32, n: u32| ((t * n as f32).floor().clamp(0.0, (n - 1) as f32)) as u32;
            let (i0, i1) = (tile((xlo + 1.0) * 0.5, gx), tile((xhi + 1.0) * 0.5, gx));
            let (j0, j1) = (tile((1.0 - yhi) * 0.5, gy), tile((1.0 - ylo) * 0.5, gy));
            for j in j0..=j1 {
                for i in i0..=i1 {
                    let (lo, hi) = cluster_aabb(view, grid, i, j, zn, zf);
                    if sphere_touches_aabb(c, r, lo, hi) {
                        pairs.push((grid.index(i, j, k) as u32, li));
                    }
                }
            }
        }
    }
    // Counting sort by cluster, clamped to the per-cluster capacity and the index budget.
    let mut counts = vec![0u32; grid.count()];
    for &(cl, _) in &pairs {
        counts[cl as usize] += 1;
    }
    let mut offset = 0u32;
    lists.offsets_counts = counts
        .iter()
        .map(|&n| {
            let kept = n.min(grid.max_per_cluster).min(grid.index_budget - offset);
            lists.overflow += n - kept;
            let entry = [offset, kept];
            offset += kept;
            entry
        })
        .collect();
    lists.indices = vec![0; offset as usize];
    let mut filled = vec![0u32; grid.count()];
    for &(cl, li) in &pairs {
        let [start, kept] = lists.offsets_counts[cl as usize];
        let f = &mut filled[cl as usize];
        if *f < kept {
            lists.indices[(start + *f) as usize] = li;
            *f += 1;
        }
    }
    lists
}

#[cfg(test)]
#[path = "assign_tests.rs"]
mod tests;
