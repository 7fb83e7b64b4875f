//! The froxel assignment as it was before `binning::ClusterAssigner`: per slice, every
//! (tile, light) pair pushed, then a counting sort per slice and a copy into the flat list. Kept
//! as the tests' oracle: the new assignment must produce exactly these lists (bit for bit, so
//! every mode's image stays what it was); `bench cpu --compare` times it beside the new one in
//! the same run.

use glam::Vec3;
use rayon::prelude::*;

use super::*;
use crate::render::gpu_types::LIGHT_DIRECTIONAL;

/// Assigns every point/spot light to each cluster its bounding sphere touches (sphere vs the
/// cluster's view-space AABB), testing per depth slice only the tiles under the sphere's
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
pub fn assign_lights_reference(
    view: &ClusterView,
    lights: &[GpuLight],
    grid: &ClusterGrid,
) -> ClusterLists {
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
                match sphere {
                    Some((c, r)) => bin(&boxes, c, r, |t| pairs.push((t, li))),
                    None => pairs.extend((0..tiles as u32).map(|t| (t, li))),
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

/// `SliceBoxes`' binning as it was, tile by tile with bisections: calls `push(tile)` (tile =
/// row · columns + column) for every cluster of this slice whose AABB the view sphere (`c`,
/// `r`) touches; per row, the squared radius left after the row's y and the slice's z distance
/// gives the x interval, and the columns whose boxes overlap it are a contiguous run.
fn bin(b: &SliceBoxes, c: Vec3, r: f32, mut push: impl FnMut(u32)) {
    let dz = (b.zn - c.z).max(c.z - b.zf).max(0.0);
    let rem_z = r * r - dz * dz;
    if rem_z < 0.0 {
        return;
    }
    let gx = b.col_lo.len();
    let j0 = b.row_lo.partition_point(|&lo| lo > c.y + r);
    let j1 = b.row_hi.partition_point(|&hi| hi >= c.y - r);
    for j in j0..j1 {
        let dy = (b.row_lo[j] - c.y).max(c.y - b.row_hi[j]).max(0.0);
        let rem = rem_z - dy * dy;
        if rem < 0.0 {
            continue;
        }
        let rx = rem.sqrt();
        let i0 = b.col_hi.partition_point(|&hi| hi < c.x - rx);
        let i1 = b.col_lo.partition_point(|&lo| lo <= c.x + rx).min(gx);
        for i in i0..i1 {
            push((j * gx + i) as u32);
        }
    }
}
