//! The froxel assignment's data movement: each light binned once per slice it spans into runs
//! of consecutive clusters, counted, then written straight into the flat list.
//!
//! Consumes what `assign` computes per light (view sphere, slice span: `view_sphere`,
//! `slice_of`) and per slice (`SliceBoxes`); produces the same [`ClusterLists`] as the pair
//! sort it replaced (`assign_reference.rs`, the tests' oracle), bit for bit. Steps per frame:
//!
//! 1. per light (list order), its view sphere and slice span; the light's index is appended to
//!    each slice it spans (so each slice's lights are ascending);
//! 2. per slice (rayon): the slice's boxes, then per light one run per tile row
//!    (`SliceBoxes::bin_runs`: first tile, length) and the per-tile counts from the runs
//!    through a difference array (cost per run, not per entry);
//! 3. sequentially, the table: per cluster (slice, row, column order) `min(count, cap, budget
//!    left)` and its offset, so the entries dropped are those the pair sort dropped;
//! 4. per slice (rayon), each light's runs in list order write the light index at each tile's
//!    cursor within the slice's own part of the flat list: the only per-entry work, one store
//!    and one increment. A slice where nothing is dropped skips the capacity check.
//!
//! Why: the pair sort pushed 8 bytes per entry, sorted them and copied them again (≈ 15 ns per
//! entry in the dev build, 28 ms at 1,024 lights); this writes each entry once. All buffers
//! (runs, counts, cursors, the lists) live in a [`ClusterAssigner`] and the [`ClusterLists`]
//! the renderer keeps between frames: nothing is allocated per frame once they have grown.

use glam::Vec3;
use rayon::prelude::*;

use super::assign::{
    ClusterGrid, ClusterLists, ClusterView, SliceBoxes, light_depth_range, slice_depth, slice_of,
    view_sphere,
};
use crate::render::clustered::area_bounds::AreaBox;
use crate::render::gpu_types::{GpuLight, LIGHT_DIRECTIONAL};

/// `len` consecutive tiles of one slice from `tile`, all touched by light `light`.
#[derive(Clone, Copy, Debug)]
struct Run {
    tile: u32,
    len: u32,
    light: u32,
}

/// A light to bin: index, view sphere (`None`: every cluster), first and last slice.
type Span = (u32, Option<(Vec3, f32)>, u32, u32);

/// One slice's scratch, kept between frames.
#[derive(Default)]
struct SliceWork {
    /// Indices into `ClusterAssigner::spans` of the lights spanning this slice, ascending.
    lights: Vec<u32>,
    boxes: SliceBoxes,
    runs: Vec<Run>,
    /// Per tile, the lights touching it (a difference array of `tiles + 1` while counting).
    counts: Vec<u32>,
    /// Per tile, the next free slot within this slice's part of the list.
    cursor: Vec<u32>,
    /// First entry of this slice in the flat list, and its number of entries.
    base: u32,
    len: u32,
    /// No cluster of this slice dropped an entry.
    exact: bool,
}

/// The froxel assignment with its scratch buffers kept between frames (the clustered mode
/// holds one). See the module docs for the steps and [`super::assign::assign_lights`] for
/// what the lists hold.
#[derive(Default)]
pub struct ClusterAssigner {
    spheres: Vec<Option<(Vec3, f32)>>,
    /// Per light, an area light's range box in view space (x, y, depth), widened like the
    /// spheres: its runs are trimmed to the clusters that touch it.
    area_boxes: Vec<Option<AreaBox>>,
    spans: Vec<Span>,
    slices: Vec<SliceWork>,
}

impl ClusterAssigner {
    /// Assigns `lights` to the clusters of `grid` seen from `view`, into `out` (every field
    /// replaced, its allocations reused).
    pub fn assign(
        &mut self,
        view: &ClusterView,
        lights: &[GpuLight],
        grid: &ClusterGrid,
        out: &mut ClusterLists,
    ) {
        let [gx, gy, gz] = grid.dims;
        let tiles = (gx * gy) as usize;
        // 1. View spheres, the depth range, spans, and each slice's lights.
        view_bounds(view, lights, &mut self.spheres, &mut self.area_boxes);
        let (start, far) = light_depth_range(view.near, self.spheres.iter().flatten().copied());
        out.start = start;
        out.far = far;
        out.overflow = 0;
        out.directional = lights
            .iter()
            .take_while(|l| l.kind == LIGHT_DIRECTIONAL)
            .count() as u32;
        let scale = out.slice_scale(gz);
        self.spans.clear();
        self.spans.extend(
            lights
                .iter()
                .zip(&self.spheres)
                .enumerate()
                .skip(out.directional as usize)
                .filter_map(|(li, (light, &sphere))| match sphere {
                    None => {
                        (light.kind == LIGHT_DIRECTIONAL).then_some((li as u32, None, 0, gz - 1))
                    }
                    Some((c, r)) if c.z + r >= view.near => Some((
                        li as u32,
                        Some((c, r)),
                        slice_of((c.z - r).max(start), start, scale, gz),
                        slice_of(c.z + r, start, scale, gz),
                    )),
                    Some(_) => None,
                }),
        );
        self.slices.resize_with(gz as usize, SliceWork::default);
        for s in &mut self.slices {
            s.lights.clear();
        }
        for (si, &(_, _, k0, k1)) in self.spans.iter().enumerate() {
            for s in &mut self.slices[k0 as usize..=k1 as usize] {
                s.lights.push(si as u32);
            }
        }
        // 2. Runs and counts, slice by slice.
        let edges = grid.edges();
        let (spans, area_boxes) = (&self.spans, &self.area_boxes);
        self.slices.par_iter_mut().enumerate().for_each(|(k, s)| {
            let k = k as u32;
            s.boxes.set(
                view,
                &edges,
                slice_depth(k, start, far, gz),
                slice_depth(k + 1, start, far, gz),
            );
            s.runs.clear();
            for &si in &s.lights {
                let (light, sphere, _, _) = spans[si as usize];
                match (sphere, &area_boxes[light as usize]) {
                    // A row's clusters share their y and depth extent, so those touching the
                    // (convex) box are consecutive: the run is trimmed at both ends.
                    (Some((c, r)), Some(area)) => {
                        let boxes = &s.boxes;
                        let touches = |t: u32| {
                            let (lo, hi) = boxes.tile_box(t);
                            area.touches_aabb(lo, hi)
                        };
                        let runs = &mut s.runs;
                        boxes.bin_runs(c, r, |tile, len| {
                            let (mut lo, mut hi) = (tile, tile + len);
                            while lo < hi && !touches(lo) {
                                lo += 1;
                            }
                            while hi > lo && !touches(hi - 1) {
                                hi -= 1;
                            }
                            if hi > lo {
                                runs.push(Run {
                                    tile: lo,
                                    len: hi - lo,
                                    light,
                                });
                            }
                        })
                    }
                    (Some((c, r)), None) => s
                        .boxes
                        .bin_runs(c, r, |tile, len| s.runs.push(Run { tile, len, light })),
                    (None, _) => s.runs.push(Run {
                        tile: 0,
                        len: tiles as u32,
                        light,
                    }),
                }
            }
            s.counts.clear();
            s.counts.resize(tiles + 1, 0);
            for r in &s.runs {
                let first = &mut s.counts[r.tile as usize];
                *first = first.wrapping_add(1);
                let end = &mut s.counts[(r.tile + r.len) as usize];
                *end = end.wrapping_sub(1);
            }
            let mut acc = 0u32;
            for n in &mut s.counts {
                acc = acc.wrapping_add(*n);
                *n = acc;
            }
        });
        // 3. The table: capacities spent in cluster order.
        out.offsets_counts.clear();
        out.offsets_counts.reserve(grid.count());
        let mut offset = 0u32;
        for s in &mut self.slices {
            s.base = offset;
            let mut exact = true;
            for &n in &s.counts[..tiles] {
                let kept = n.min(grid.max_per_cluster).min(grid.index_budget - offset);
                exact &= kept == n;
                out.overflow += n - kept;
                out.offsets_counts.push([offset, kept]);
                offset += kept;
            }
            s.len = offset - s.base;
            s.exact = exact;
        }
        // 4. The entries, each slice into its own part of the list. Every slot below `offset`
        // is written below, so a longer list from an earlier frame is only cut, not cleared.
        let total = offset as usize;
        if out.indices.len() < total {
            out.indices.resize(total, 0);
        } else {
            out.indices.truncate(total);
        }
        let mut parts = Vec::with_capacity(self.slices.len());
        let mut rest = out.indices.as_mut_slice();
        for s in &self.slices {
            let (part, tail) = rest.split_at_mut(s.len as usize);
            parts.push(part);
            rest = tail;
        }
        let table = &out.offsets_counts;
        self.slices
            .par_iter_mut()
            .zip(parts)
            .enumerate()
            .for_each(|(k, (s, part))| {
                if s.len == 0 {
                    return;
                }
                let table = &table[k * tiles..(k + 1) * tiles];
                s.cursor.clear();
                s.cursor.extend(table.iter().map(|&[o, _]| o - s.base));
                if s.exact {
                    for r in &s.runs {
                        let range = r.tile as usize..(r.tile + r.len) as usize;
                        for c in &mut s.cursor[range] {
                            part[*c as usize] = r.light;
                            *c += 1;
                        }
                    }
                } else {
                    for r in &s.runs {
                        let range = r.tile as usize..(r.tile + r.len) as usize;
                        for (c, &[o, n]) in s.cursor[range.clone()].iter_mut().zip(&table[range]) {
                            if *c < o - s.base + n {
                                part[*c as usize] = r.light;
                                *c += 1;
                            }
                        }
                    }
                }
            });
    }
}

/// Every light's view-space culling sphere and, for an area light, its range box in view space
/// (widened by 1e-4 of its size and distance, so f32 rounding of the transform never trims a
/// lit cluster): the bounds both clustered builders (`ClusterAssigner`, `zbin::ZBinner`) test,
/// written into `spheres` and `area_boxes` (cleared first, allocations reused).
pub(super) fn view_bounds(
    view: &ClusterView,
    lights: &[GpuLight],
    spheres: &mut Vec<Option<(Vec3, f32)>>,
    area_boxes: &mut Vec<Option<AreaBox>>,
) {
    spheres.clear();
    spheres.extend(lights.iter().map(|l| view_sphere(view, l)));
    area_boxes.clear();
    area_boxes.extend(lights.iter().map(|l| {
        let b = AreaBox::of(l)?.transformed(&view.view_from_world, true);
        let widen = 1e-4 * (b.half.max_element() + b.center.length());
        Some(AreaBox {
            half: b.half + Vec3::splat(widen),
            ..b
        })
    }));
}

#[cfg(test)]
#[path = "binning_tests.rs"]
mod tests;
