//! The casters' BVH as the ray-tracing compute pass reads it: a BVH2 built on the CPU with a
//! binned surface-area heuristic (12 bins on the widest centroid axis, leaves of ≤ 4
//! triangles, up to 8 where splitting costs more), 32-byte nodes and Möller–Trumbore
//! triangles, camera-relative. Built here rather than with obvhs (the reference's BVH): the
//! renderer's runtime links no lab crate (`tests/features.rs`, docs/cargo-features.md).
//!
//! Consumes the frame's caster draws (mesh, `world_from_local`) and the render origin;
//! produces [`GpuBvhNode`]s and [`GpuRtTriangle`]s (`trace.wgsl` `BvhNode`, `RtTriangle`,
//! checked with naga). Layout: node 0 is the root; an inner node's children are
//! `first` and `first + 1` (siblings are allocated together) and its `count` is 0; a leaf's
//! triangles are `triangles[first .. first + count]` (triangles stored in leaf order, so no
//! index indirection). Every node's box is tested when it is popped.
//!
//! Invariants. Positions are `world_from_local · p` with the translation measured from the
//! render origin in f64 and rounded to f32 once, as the draws are (`prepare::pack_draw`):
//! the rays' precision does not depend on the distance from the world origin. Triangles with
//! a non-finite corner are left out. [`SceneBvhGpu::refit`] keeps the tree and recomputes
//! the triangles and boxes bottom-up (the casters moved, or the origin did); a changed
//! caster set needs [`SceneBvhGpu::build`] (see `mod.rs` for which is done when).

use std::time::{Duration, Instant};

use bytemuck::{Pod, Zeroable};
use glam::{DMat4, DVec3, Mat4, Vec3};

use crate::mesh::MeshData;

/// One BVH2 node (32 B). Inner: `count == 0`, children `first`, `first + 1`. Leaf:
/// `count` triangles from `first`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct GpuBvhNode {
    pub min: [f32; 3],
    pub first: u32,
    pub max: [f32; 3],
    pub count: u32,
}

/// One triangle as Möller–Trumbore wants it: a corner and the two edges from it (w unused).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct GpuRtTriangle {
    pub v0: [f32; 4],
    pub e1: [f32; 4],
    pub e2: [f32; 4],
}

/// The deepest tree the shader's traversal stack holds (`trace.wgsl` `STACK_SIZE` − 1).
pub const MAX_DEPTH: u32 = 63;

/// A caster: its mesh and world matrix (f32, as `DrawItem::world_from_local`).
#[derive(Clone, Copy)]
pub struct Caster<'a> {
    pub mesh: &'a MeshData,
    pub world_from_local: Mat4,
}

/// `world_from_local` measured from `origin`, in f64 (the rebased translation).
pub fn rebased_matrix(m: &Mat4, origin: DVec3) -> DMat4 {
    let mut d = m.as_dmat4();
    d.w_axis = (d.w_axis.truncate() - origin).extend(1.0);
    d
}

/// The flattened tree and where each triangle came from.
#[derive(Clone, Debug, Default)]
pub struct SceneBvhGpu {
    pub nodes: Vec<GpuBvhNode>,
    /// In leaf order.
    pub triangles: Vec<GpuRtTriangle>,
    /// Per leaf-order triangle: (caster, first index of the triangle in the mesh's indices).
    source: Vec<(u32, u32)>,
    /// Inner nodes, every node after its children (the refit order).
    refit_order: Vec<u32>,
    /// Longest root-to-leaf path (edges).
    pub depth: u32,
    /// Wall time of the last build or refit.
    pub last: Duration,
}

fn corners(caster: &Caster, m: &DMat4, first: usize) -> Option<[Vec3; 3]> {
    let idx = caster.mesh.indices.get(first..first + 3)?;
    let mut out = [Vec3::ZERO; 3];
    for (o, &i) in out.iter_mut().zip(idx) {
        let v = caster.mesh.vertices.get(i as usize)?;
        let p = m
            .transform_point3(Vec3::from_array(v.position).as_dvec3())
            .as_vec3();
        if !p.is_finite() {
            return None;
        }
        *o = p;
    }
    Some(out)
}

fn pack_triangle(p: [Vec3; 3]) -> GpuRtTriangle {
    GpuRtTriangle {
        v0: p[0].extend(0.0).to_array(),
        e1: (p[1] - p[0]).extend(0.0).to_array(),
        e2: (p[2] - p[0]).extend(0.0).to_array(),
    }
}

fn triangle_box(t: &GpuRtTriangle) -> (Vec3, Vec3) {
    let v0 = Vec3::from_slice(&t.v0);
    let v1 = v0 + Vec3::from_slice(&t.e1);
    let v2 = v0 + Vec3::from_slice(&t.e2);
    (v0.min(v1).min(v2), v0.max(v1).max(v2))
}

impl SceneBvhGpu {
    /// Builds the tree over every caster's triangles, rebased to `origin`.
    pub fn build(casters: &[Caster], origin: DVec3) -> Self {
        let start = Instant::now();
        let mut tris: Vec<[Vec3; 3]> = Vec::new();
        let mut source = Vec::new();
        for (c, caster) in casters.iter().enumerate() {
            let m = rebased_matrix(&caster.world_from_local, origin);
            for first in (0..caster.mesh.indices.len() / 3).map(|t| 3 * t) {
                if let Some(p) = corners(caster, &m, first) {
                    tris.push(p);
                    source.push((c as u32, first as u32));
                }
            }
        }
        if tris.is_empty() {
            return Self {
                last: start.elapsed(),
                ..Default::default()
            };
        }
        let (nodes, order) = build_sah(&tris);
        let triangles = order
            .iter()
            .map(|&i| pack_triangle(tris[i as usize]))
            .collect();
        let source = order.iter().map(|&i| source[i as usize]).collect();
        // Pre-order walk: depth, and (reversed) an order with children before parents.
        let mut pre = Vec::with_capacity(nodes.len());
        let mut stack = vec![(0u32, 0u32)];
        let mut depth = 0;
        while let Some((i, d)) = stack.pop() {
            let Some(n) = nodes.get(i as usize) else {
                continue;
            };
            depth = depth.max(d);
            if n.count == 0 {
                pre.push(i);
                stack.push((n.first, d + 1));
                stack.push((n.first + 1, d + 1));
            }
        }
        pre.reverse();
        Self {
            nodes,
            triangles,
            source,
            refit_order: pre,
            depth,
            last: start.elapsed(),
        }
    }

    /// Recomputes every triangle from `casters` (the same set, in the same order, as the
    /// build's; only their matrices or the origin changed) and refits every box bottom-up.
    /// Returns false (nothing changed) if the set does not match.
    pub fn refit(&mut self, casters: &[Caster], origin: DVec3) -> bool {
        let start = Instant::now();
        let matrices: Vec<DMat4> = casters
            .iter()
            .map(|c| rebased_matrix(&c.world_from_local, origin))
            .collect();
        let mut fresh = Vec::with_capacity(self.triangles.len());
        for &(c, first) in &self.source {
            let (Some(caster), Some(m)) = (casters.get(c as usize), matrices.get(c as usize))
            else {
                return false;
            };
            // A corner turned non-finite: the triangle collapses to a point at the origin
            // of its old box (it can hit nothing) instead of poisoning the boxes.
            let p = corners(caster, m, first as usize).unwrap_or([Vec3::splat(f32::MAX); 3]);
            fresh.push(pack_triangle(p));
        }
        self.triangles = fresh;
        for i in 0..self.nodes.len() {
            let n = self.nodes[i];
            if n.count == 0 {
                continue;
            }
            let (mut lo, mut hi) = (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY));
            for t in self
                .triangles
                .get(n.first as usize..(n.first + n.count) as usize)
                .unwrap_or_default()
            {
                let (a, b) = triangle_box(t);
                lo = lo.min(a);
                hi = hi.max(b);
            }
            self.nodes[i].min = lo.to_array();
            self.nodes[i].max = hi.to_array();
        }
        for &i in &self.refit_order {
            let n = self.nodes[i as usize];
            let (a, b) = (
                self.nodes[n.first as usize],
                self.nodes[n.first as usize + 1],
            );
            let lo = Vec3::from_array(a.min).min(Vec3::from_array(b.min));
            let hi = Vec3::from_array(a.max).max(Vec3::from_array(b.max));
            self.nodes[i as usize].min = lo.to_array();
            self.nodes[i as usize].max = hi.to_array();
        }
        self.last = start.elapsed();
        true
    }

    /// Is anything on the segment `o + t·d`, `0 < t < tmax`? The shader's traversal
    /// (`trace.wgsl` `occluded`), on the CPU: for tests of the layout.
    pub fn occluded(&self, o: Vec3, d: Vec3, tmax: f32) -> bool {
        if self.nodes.is_empty() {
            return false;
        }
        let safe = |x: f32| if x.abs() > 1e-20 { x } else { 1e-20 };
        let inv = Vec3::ONE / Vec3::new(safe(d.x), safe(d.y), safe(d.z));
        let mut stack = vec![0u32];
        while let Some(i) = stack.pop() {
            let n = self.nodes[i as usize];
            let t0 = (Vec3::from_array(n.min) - o) * inv;
            let t1 = (Vec3::from_array(n.max) - o) * inv;
            let near = t0.min(t1).max_element();
            let far = t0.max(t1).min_element();
            if near > far || far < 0.0 || near > tmax {
                continue;
            }
            if n.count == 0 {
                stack.push(n.first);
                stack.push(n.first + 1);
                continue;
            }
            for t in &self.triangles[n.first as usize..(n.first + n.count) as usize] {
                if intersect(t, o, d, tmax) {
                    return true;
                }
            }
        }
        false
    }
}

/// Triangles per leaf below which no split is tried, and the most a leaf may hold.
const LEAF_MIN: usize = 4;
const LEAF_MAX: usize = 8;
/// Bins of the SAH sweep.
const BINS: usize = 12;

/// Half the surface area of a box (0 for an empty or inverted one).
fn half_area(lo: Vec3, hi: Vec3) -> f32 {
    let d = (hi - lo).max(Vec3::ZERO);
    d.x * d.y + d.y * d.z + d.z * d.x
}

#[derive(Clone, Copy)]
struct Bin {
    lo: Vec3,
    hi: Vec3,
    count: usize,
}

impl Default for Bin {
    fn default() -> Self {
        Self {
            lo: Vec3::splat(f32::INFINITY),
            hi: Vec3::splat(f32::NEG_INFINITY),
            count: 0,
        }
    }
}

impl Bin {
    fn grow(&mut self, lo: Vec3, hi: Vec3, count: usize) {
        self.lo = self.lo.min(lo);
        self.hi = self.hi.max(hi);
        self.count += count;
    }
}

/// The binned-SAH BVH2 over `tris`: nodes (root 0, siblings adjacent) and the triangle
/// order the leaves index.
fn build_sah(tris: &[[Vec3; 3]]) -> (Vec<GpuBvhNode>, Vec<u32>) {
    let boxes: Vec<(Vec3, Vec3)> = tris
        .iter()
        .map(|p| (p[0].min(p[1]).min(p[2]), p[0].max(p[1]).max(p[2])))
        .collect();
    let centre = |i: u32| {
        let (lo, hi) = boxes[i as usize];
        0.5 * (lo + hi)
    };
    let mut order: Vec<u32> = (0..tris.len() as u32).collect();
    let mut nodes = vec![GpuBvhNode::default()];
    let mut stack = vec![(0usize, 0usize, tris.len())];
    while let Some((ni, s, e)) = stack.pop() {
        let mut all = Bin::default();
        let mut cent = Bin::default();
        for &i in &order[s..e] {
            let (lo, hi) = boxes[i as usize];
            all.grow(lo, hi, 1);
            cent.grow(centre(i), centre(i), 0);
        }
        nodes[ni].min = all.lo.to_array();
        nodes[ni].max = all.hi.to_array();
        let count = e - s;
        let leaf = |nodes: &mut Vec<GpuBvhNode>| {
            nodes[ni].first = s as u32;
            nodes[ni].count = count as u32;
        };
        if count <= LEAF_MIN {
            leaf(&mut nodes);
            continue;
        }
        let extent = cent.hi - cent.lo;
        let axis = if extent.x >= extent.y && extent.x >= extent.z {
            0
        } else if extent.y >= extent.z {
            1
        } else {
            2
        };
        let mid = if extent[axis] > 0.0 {
            let scale = BINS as f32 / extent[axis];
            let bin_of =
                |i: u32| (((centre(i)[axis] - cent.lo[axis]) * scale) as usize).min(BINS - 1);
            let mut bins = [Bin::default(); BINS];
            for &i in &order[s..e] {
                let (lo, hi) = boxes[i as usize];
                bins[bin_of(i)].grow(lo, hi, 1);
            }
            // Sweep: cost of splitting after bin k (traversal 1 + SAH-weighted triangles).
            let mut right = [Bin::default(); BINS];
            let mut acc = Bin::default();
            for k in (1..BINS).rev() {
                acc.grow(bins[k].lo, bins[k].hi, bins[k].count);
                right[k] = acc;
            }
            let parent = half_area(all.lo, all.hi).max(f32::MIN_POSITIVE);
            let mut left = Bin::default();
            let mut best = (f32::INFINITY, 0);
            for k in 1..BINS {
                left.grow(bins[k - 1].lo, bins[k - 1].hi, bins[k - 1].count);
                let r = right[k];
                if left.count == 0 || r.count == 0 {
                    continue;
                }
                let cost = 1.0
                    + (half_area(left.lo, left.hi) * left.count as f32
                        + half_area(r.lo, r.hi) * r.count as f32)
                        / parent;
                if cost < best.0 {
                    best = (cost, k);
                }
            }
            if best.0 >= count as f32 && count <= LEAF_MAX {
                leaf(&mut nodes);
                continue;
            }
            if best.1 == 0 {
                (s + e) / 2
            } else {
                let range = &mut order[s..e];
                let mut m = 0;
                for j in 0..range.len() {
                    if bin_of(range[j]) < best.1 {
                        range.swap(j, m);
                        m += 1;
                    }
                }
                s + m
            }
        } else {
            // Every centroid in one point: split the range in half.
            (s + e) / 2
        };
        let first = nodes.len();
        nodes.push(GpuBvhNode::default());
        nodes.push(GpuBvhNode::default());
        nodes[ni].first = first as u32;
        nodes[ni].count = 0;
        stack.push((first, s, mid));
        stack.push((first + 1, mid, e));
    }
    (nodes, order)
}

/// Barycentric slack of the ray/triangle test, as the reference's (`reference::bvh`).
pub const BARY_EPS: f32 = 1e-6;

/// Two-sided Möller–Trumbore, `0 < t < tmax` (`trace.wgsl` `hit_triangle`).
pub fn intersect(t: &GpuRtTriangle, o: Vec3, d: Vec3, tmax: f32) -> bool {
    let (v0, e1, e2) = (
        Vec3::from_slice(&t.v0),
        Vec3::from_slice(&t.e1),
        Vec3::from_slice(&t.e2),
    );
    let p = d.cross(e2);
    let det = e1.dot(p);
    if det == 0.0 || !det.is_finite() {
        return false;
    }
    let inv = 1.0 / det;
    let s = o - v0;
    let u = s.dot(p) * inv;
    if !(-BARY_EPS..=1.0 + BARY_EPS).contains(&u) {
        return false;
    }
    let q = s.cross(e1);
    let v = d.dot(q) * inv;
    if v < -BARY_EPS || u + v > 1.0 + BARY_EPS {
        return false;
    }
    let dist = e2.dot(q) * inv;
    dist > 0.0 && dist < tmax
}
