//! The edge list a shadow volume is extruded from, built once per mesh (pure Rust).
//!
//! Consumes a `MeshData` (an indexed triangle list whose vertices may be split at normal or
//! UV seams); produces a [`VolumeMesh`]: positions welded (positions within
//! [`WELD_TOLERANCE_REL`] of the mesh's size are one vertex, so seams do not break adjacency), the non-degenerate triangles over them, and for
//! a **closed** mesh every edge with its two faces. Invariants: a mesh is closed when every
//! edge has exactly two faces that traverse it in opposite directions (a consistently
//! oriented 2-manifold); `edges[i].faces[0]` traverses `v[0] → v[1]`, `faces[1]` the
//! reverse. Open meshes (an edge with one face, more than two, or two faces in the same
//! direction) keep no edge list: the GPU pass gives each of their triangles its own closed
//! volume (`silhouette.wgsl`, `tri`), which is correct for any triangle soup.
//! Why: a silhouette edge is an edge between a light-facing and a back-facing face; that
//! needs both faces per edge, and welding first, or a UV seam would look like a boundary.

use std::collections::HashMap;

use crate::mesh::MeshData;

/// One edge of a closed mesh: its welded vertices and its two faces.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Edge {
    /// `faces[0]` traverses `v[0] → v[1]`, `faces[1]` traverses `v[1] → v[0]`.
    pub v: [u32; 2],
    /// Indices into [`VolumeMesh::triangles`].
    pub faces: [u32; 2],
}

/// A mesh as the shadow-volume pass reads it.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct VolumeMesh {
    /// Welded local-space positions.
    pub positions: Vec<[f32; 3]>,
    /// Non-degenerate triangles over `positions`, in the mesh's winding (CCW = front).
    pub triangles: Vec<[u32; 3]>,
    /// Every edge with both faces when `closed`; empty otherwise.
    pub edges: Vec<Edge>,
    /// A consistently oriented 2-manifold: silhouette extrusion is exact.
    pub closed: bool,
    /// Edges with one face (holes, boundaries).
    pub boundary_edges: u32,
    /// Edges with more than two faces, or two faces traversing them the same way.
    pub nonmanifold_edges: u32,
    /// Local-space bounds of the welded positions (min, max).
    pub aabb: ([f32; 3], [f32; 3]),
}

/// Positions closer than this fraction of the mesh's bounding-box diagonal (in every
/// coordinate) weld: generated and exported meshes close their seams up to rounding
/// (`primitives::uv_sphere`'s seam is sin(2π) ≈ 1.7e-7 r off, its south pole a ring of that
/// radius), far below any feature a shadow could show.
pub const WELD_TOLERANCE_REL: f32 = 1e-5;

/// Welds positions within `tol` (per coordinate) of an earlier one: a grid of `tol` cells,
/// each point compared with the points of the 27 cells around its own.
struct Welder {
    tol: f32,
    cells: HashMap<[i64; 3], Vec<u32>>,
    positions: Vec<[f32; 3]>,
}

impl Welder {
    fn cell(&self, p: [f32; 3]) -> [i64; 3] {
        p.map(|c| (c as f64 / self.tol as f64).floor() as i64)
    }

    fn add(&mut self, p: [f32; 3]) -> u32 {
        let c = self.cell(p);
        for dx in -1..=1 {
            for dy in -1..=1 {
                for dz in -1..=1 {
                    let Some(ids) = self.cells.get(&[c[0] + dx, c[1] + dy, c[2] + dz]) else {
                        continue;
                    };
                    for &id in ids {
                        let q = self.positions[id as usize];
                        if (0..3).all(|i| (p[i] - q[i]).abs() <= self.tol) {
                            return id;
                        }
                    }
                }
            }
        }
        let id = self.positions.len() as u32;
        self.positions.push(p);
        self.cells.entry(c).or_default().push(id);
        id
    }
}

impl VolumeMesh {
    /// Welds `mesh`'s positions (within [`WELD_TOLERANCE_REL`]), drops degenerate triangles (a repeated welded vertex, or an
    /// index out of range) and builds the edge list; see the module docs.
    pub fn build(mesh: &MeshData) -> Self {
        let (lo, hi) = mesh.aabb();
        let diagonal = (hi - lo).length();
        let tol = if diagonal.is_finite() && diagonal > 0.0 {
            diagonal * WELD_TOLERANCE_REL
        } else {
            f32::MIN_POSITIVE
        };
        let mut welder = Welder {
            tol,
            cells: HashMap::new(),
            positions: Vec::new(),
        };
        let remap: Vec<u32> = mesh
            .vertices
            .iter()
            .map(|v| welder.add(v.position))
            .collect();
        let positions = welder.positions;
        let mut triangles = Vec::with_capacity(mesh.indices.len() / 3);
        for t in mesh.indices.chunks_exact(3) {
            let Some(w) = t
                .iter()
                .map(|&i| remap.get(i as usize).copied())
                .collect::<Option<Vec<u32>>>()
            else {
                continue;
            };
            if w[0] != w[1] && w[1] != w[2] && w[0] != w[2] {
                triangles.push([w[0], w[1], w[2]]);
            }
        }
        // (lo, hi) → faces traversing lo → hi, faces traversing hi → lo.
        let mut map: HashMap<(u32, u32), (Vec<u32>, Vec<u32>)> = HashMap::new();
        for (f, t) in triangles.iter().enumerate() {
            for k in 0..3 {
                let (a, b) = (t[k], t[(k + 1) % 3]);
                let entry = map.entry((a.min(b), a.max(b))).or_default();
                if a < b {
                    entry.0.push(f as u32);
                } else {
                    entry.1.push(f as u32);
                }
            }
        }
        let (mut boundary_edges, mut nonmanifold_edges) = (0, 0);
        let mut edges = Vec::with_capacity(map.len());
        for (&(lo, hi), (forward, backward)) in &map {
            match (forward.len(), backward.len()) {
                (1, 1) => edges.push(Edge {
                    v: [lo, hi],
                    faces: [forward[0], backward[0]],
                }),
                (f, b) if f + b == 1 => boundary_edges += 1,
                _ => nonmanifold_edges += 1,
            }
        }
        // Deterministic order (the map's is not): by vertex pair.
        edges.sort_unstable_by_key(|e| (e.v[0].min(e.v[1]), e.v[0].max(e.v[1])));
        let closed = boundary_edges == 0 && nonmanifold_edges == 0;
        if !closed {
            edges.clear();
        }
        let mut lo = [f32::INFINITY; 3];
        let mut hi = [f32::NEG_INFINITY; 3];
        for p in &positions {
            for i in 0..3 {
                lo[i] = lo[i].min(p[i]);
                hi[i] = hi[i].max(p[i]);
            }
        }
        if positions.is_empty() {
            (lo, hi) = ([0.0; 3], [0.0; 3]);
        }
        VolumeMesh {
            positions,
            triangles,
            edges,
            closed,
            boundary_edges,
            nonmanifold_edges,
            aabb: (lo, hi),
        }
    }

    /// The most vertices one light's extrusion of this mesh writes: closed, a quad (6) per
    /// silhouette edge plus both caps (6 per triangle, z-fail); open, per triangle 3 quads
    /// and both caps (24).
    pub fn max_volume_vertices(&self) -> u64 {
        if self.closed {
            6 * self.edges.len() as u64 + 6 * self.triangles.len() as u64
        } else {
            24 * self.triangles.len() as u64
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::{Vertex, primitives};

    fn soup(positions: &[[f32; 3]], indices: &[u32]) -> MeshData {
        MeshData {
            name: "soup".into(),
            vertices: positions
                .iter()
                .map(|&position| Vertex {
                    position,
                    ..Default::default()
                })
                .collect(),
            indices: indices.to_vec(),
            tangents: Vec::new(),
        }
    }

    /// Every edge's faces traverse it as the invariant says.
    fn check_orientation(m: &VolumeMesh) {
        let traverses = |f: u32, a: u32, b: u32| {
            let t = m.triangles[f as usize];
            (0..3).any(|k| t[k] == a && t[(k + 1) % 3] == b)
        };
        for e in &m.edges {
            assert!(traverses(e.faces[0], e.v[0], e.v[1]), "{e:?}");
            assert!(traverses(e.faces[1], e.v[1], e.v[0]), "{e:?}");
        }
    }

    /// The primitives split vertices at normal/UV seams: welded, the cube and sphere are
    /// closed with E = 3F/2 and Euler characteristic V − E + F = 2.
    #[test]
    fn split_primitives_weld_into_closed_meshes() {
        for (name, mesh) in [
            ("cube", primitives::cuboid(glam::Vec3::ONE)),
            ("sphere", primitives::uv_sphere(0.5, 24, 12)),
        ] {
            assert!(mesh.vertices.len() > 8, "{name}: the primitive has seams");
            let m = VolumeMesh::build(&mesh);
            assert!(m.closed, "{name}: {m:?}");
            assert_eq!(2 * m.edges.len(), 3 * m.triangles.len(), "{name}");
            let euler = m.positions.len() as i64 - m.edges.len() as i64 + m.triangles.len() as i64;
            assert_eq!(euler, 2, "{name}");
            check_orientation(&m);
        }
        let cube = VolumeMesh::build(&primitives::cuboid(glam::Vec3::ONE));
        assert_eq!((cube.positions.len(), cube.triangles.len()), (8, 12));
        assert_eq!(cube.aabb, ([-0.5; 3], [0.5; 3]));
    }

    #[test]
    fn a_plane_is_open_with_its_border_as_boundary() {
        let m = VolumeMesh::build(&primitives::plane(2.0, 2.0));
        assert!(!m.closed);
        assert!(m.edges.is_empty());
        assert_eq!(m.boundary_edges, 4);
        assert_eq!(m.nonmanifold_edges, 0);
    }

    #[test]
    fn a_tetrahedron_with_a_missing_face_or_a_flipped_face_is_open() {
        let p = [
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [0.0, 0.0, 1.0],
        ];
        // Outward-facing (CCW from outside) faces.
        let closed = [0, 2, 1, 0, 1, 3, 1, 2, 3, 0, 3, 2];
        let m = VolumeMesh::build(&soup(&p, &closed));
        assert!(m.closed);
        assert_eq!(m.edges.len(), 6);
        check_orientation(&m);
        let m = VolumeMesh::build(&soup(&p, &closed[..9]));
        assert!(!m.closed);
        assert_eq!(m.boundary_edges, 3);
        let mut flipped = closed;
        flipped.swap(10, 11);
        let m = VolumeMesh::build(&soup(&p, &flipped));
        assert!(!m.closed, "two faces traversing an edge the same way");
        assert_eq!(m.nonmanifold_edges, 3);
        // A fin: a third face on one edge of the closed tetrahedron.
        let mut fin = p.to_vec();
        fin.push([1.0, 1.0, -1.0]);
        let mut idx = closed.to_vec();
        idx.extend([0, 1, 4]);
        let m = VolumeMesh::build(&soup(&fin, &idx));
        assert!(!m.closed);
        assert!(m.nonmanifold_edges >= 1);
    }

    #[test]
    fn degenerate_triangles_and_bad_indices_are_dropped_and_near_points_weld() {
        let p = [
            [0.0, 0.0, 0.0],
            [-1e-7, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
        ];
        let m = VolumeMesh::build(&soup(&p, &[0, 1, 2, 0, 2, 3, 1, 3, 9]));
        assert_eq!(m.positions.len(), 3, "points 1e-7 apart weld");
        assert_eq!(m.triangles, vec![[0, 1, 2]]);
        assert_eq!(VolumeMesh::build(&soup(&[], &[])).max_volume_vertices(), 0);
    }
}
