//! Tests of the tangents a glTF mesh without `TANGENT` gets (`surface::mesh_tangents`,
//! MikkTSpace) on a curved, non-uniformly and shear-mapped cylinder patch.
//!
//! Consumes meshes built here and .glb files written to a per-test temp directory; produces
//! only test results. The checks: the tangent is ∂p/∂u in the surface (orthogonal to the
//! normal, along the analytic UV gradient), its sign puts the bitangent up the image (and
//! flips for mirrored UVs), and it equals what MikkTSpace returns when run directly on the
//! file's UVs, also after a round trip through a .glb written with that `TANGENT`.

use glam::{Vec3, Vec4};

use super::load_gltf;
use crate::mesh::{MeshData, Vertex};
use crate::scene::glb_writer::GlbBuilder;
use crate::scene::tests::temp_dir;
use crate::surface::{mesh_tangents, perturb_normal};

/// Angle of the cylinder patch, radians, and its grid.
const THETA: f32 = 1.5;
const COLS: u32 = 33;
const ROWS: u32 = 17;

/// The patch's UVs at parameters `s = θ/THETA`, `t = height`, both in [0, 1]: u grows
/// quadratically along the arc and shears with height, v (down the image) shrinks
/// quadratically with height and shears along the arc. `mirror` flips u.
fn uv(s: f32, t: f32, mirror: bool) -> [f32; 2] {
    let u = 0.1 + 0.3 * s + 0.5 * s * s + 0.15 * t;
    let v = 0.9 - 0.5 * t - 0.3 * t * t + 0.1 * s;
    [if mirror { 1.0 - u } else { u }, v]
}

/// The partial derivatives (∂u/∂s, ∂u/∂t, ∂v/∂s, ∂v/∂t) of [`uv`].
fn uv_jacobian(s: f32, t: f32, mirror: bool) -> [f32; 4] {
    let sign = if mirror { -1.0 } else { 1.0 };
    [sign * (0.3 + s), sign * 0.15, 0.1, -0.5 - 0.6 * t]
}

/// Unit-radius cylinder patch about +Y: p(s, t) = (sin θ, t, cos θ), θ = THETA·s, with the
/// analytic outward normals, wound counter-clockwise seen from outside.
fn cylinder_patch(mirror: bool) -> MeshData {
    let mut vertices = Vec::new();
    for j in 0..ROWS {
        for i in 0..COLS {
            let (s, t) = (i as f32 / (COLS - 1) as f32, j as f32 / (ROWS - 1) as f32);
            let theta = THETA * s;
            vertices.push(Vertex {
                position: [theta.sin(), t, theta.cos()],
                normal: [theta.sin(), 0.0, theta.cos()],
                uv: uv(s, t, mirror),
            });
        }
    }
    let mut indices = Vec::new();
    for j in 0..ROWS - 1 {
        for i in 0..COLS - 1 {
            let a = j * COLS + i;
            let (b, c, d) = (a + 1, a + COLS, a + COLS + 1);
            indices.extend_from_slice(&[a, b, d, a, d, c]);
        }
    }
    let mesh = MeshData {
        name: "cylinder patch".into(),
        vertices,
        indices,
        tangents: Vec::new(),
    };
    for tri in mesh.indices.chunks_exact(3) {
        let p = [0, 1, 2].map(|k| Vec3::from_array(mesh.vertices[tri[k] as usize].position));
        let n = Vec3::from_array(mesh.vertices[tri[0] as usize].normal);
        assert!((p[1] - p[0]).cross(p[2] - p[0]).dot(n) > 0.0, "winding");
    }
    mesh
}

/// The analytic ∂p/∂u and ∂p/∂v at vertex `(i, j)`: the columns of ∂p/∂(s,t) times the
/// inverse of the UV Jacobian.
fn analytic_dp_du_dv(i: u32, j: u32, mirror: bool) -> (Vec3, Vec3) {
    let (s, t) = (i as f32 / (COLS - 1) as f32, j as f32 / (ROWS - 1) as f32);
    let theta = THETA * s;
    let p_s = Vec3::new(theta.cos(), 0.0, -theta.sin()) * THETA;
    let p_t = Vec3::Y;
    let [u_s, u_t, v_s, v_t] = uv_jacobian(s, t, mirror);
    let det = u_s * v_t - u_t * v_s;
    let dp_du = (p_s * v_t - p_t * v_s) / det;
    let dp_dv = (p_t * u_s - p_s * u_t) / det;
    (dp_du, dp_dv)
}

/// MikkTSpace run directly on the file's UVs (v down), its sign negated for the normal
/// map's +Y up (three.js's `negateSign` for glTF): an independent path to the same tangents.
fn mikktspace_on_file_uvs(mesh: &MeshData) -> Vec<[f32; 4]> {
    struct Direct<'a>(&'a MeshData, Vec<[f32; 4]>);
    impl Direct<'_> {
        fn at(&self, face: usize, vert: usize) -> &Vertex {
            &self.0.vertices[self.0.indices[face * 3 + vert] as usize]
        }
    }
    impl bevy_mikktspace::Geometry for Direct<'_> {
        fn num_faces(&self) -> usize {
            self.0.indices.len() / 3
        }
        fn num_vertices_of_face(&self, _: usize) -> usize {
            3
        }
        fn position(&self, face: usize, vert: usize) -> [f32; 3] {
            self.at(face, vert).position
        }
        fn normal(&self, face: usize, vert: usize) -> [f32; 3] {
            self.at(face, vert).normal
        }
        fn tex_coord(&self, face: usize, vert: usize) -> [f32; 2] {
            self.at(face, vert).uv
        }
        fn set_tangent(
            &mut self,
            t: Option<bevy_mikktspace::TangentSpace>,
            face: usize,
            vert: usize,
        ) {
            let [x, y, z, w] = t.expect("a tangent space").tangent_encoded();
            self.1[self.0.indices[face * 3 + vert] as usize] = [x, y, z, -w];
        }
    }
    let mut d = Direct(mesh, vec![[f32::NAN; 4]; mesh.vertices.len()]);
    bevy_mikktspace::generate_tangents(&mut d).unwrap();
    d.1
}

/// The largest difference between two tangent lists (xyz distance; w must match exactly).
fn max_difference(a: &[[f32; 4]], b: &[[f32; 4]]) -> f32 {
    assert_eq!(a.len(), b.len());
    a.iter()
        .zip(b)
        .map(|(a, b)| {
            assert_eq!(a[3], b[3], "sign {a:?} vs {b:?}");
            (Vec4::from_array(*a) - Vec4::from_array(*b)).length()
        })
        .fold(0.0, f32::max)
}

#[test]
fn curved_stretched_uv_tangents_are_dp_du_in_the_surface_with_the_image_up_sign() {
    for mirror in [false, true] {
        let mesh = cylinder_patch(mirror);
        let tangents = mesh_tangents(&mesh);
        let mut worst_cos = 1.0f32;
        for j in 0..ROWS {
            for i in 0..COLS {
                let k = (j * COLS + i) as usize;
                let t = Vec4::from_array(tangents[k]);
                let n = Vec3::from_array(mesh.vertices[k].normal);
                assert!((t.truncate().length() - 1.0).abs() < 1e-5, "{t}");
                assert!(t.truncate().dot(n).abs() < 1e-5, "{t} not ⟂ {n}");
                let (dp_du, dp_dv) = analytic_dp_du_dv(i, j, mirror);
                let along = (dp_du - n * n.dot(dp_du)).normalize();
                worst_cos = worst_cos.min(t.truncate().dot(along));
                // The bitangent w·(N × T) points up the image: along −∂p/∂v.
                let expected_w = (n.cross(t.truncate()).dot(-dp_dv)).signum();
                assert_eq!(t.w, expected_w, "mirror {mirror} vertex ({i}, {j})");
            }
        }
        // Measured: worst cos 0.999989 (0.27°), unmirrored and mirrored: the per-vertex
        // average over a 33×17 grid against the analytic gradient; 0.9999 is 0.81°.
        assert!(worst_cos > 0.9999, "mirror {mirror}: worst cos {worst_cos}");
        // Mirrored UVs flip the sign everywhere (the patch's u runs the other way).
        let w = tangents[0][3];
        assert!(tangents.iter().all(|t| t[3] == w));
        assert_eq!(w, if mirror { -1.0 } else { 1.0 }, "mirror {mirror}");
    }
}

#[test]
fn generated_tangents_equal_mikktspace_and_a_glb_written_with_them() {
    for mirror in [false, true] {
        let mesh = cylinder_patch(mirror);
        let ours = mesh_tangents(&mesh);
        let direct = mikktspace_on_file_uvs(&mesh);
        // Measured: 6.5e-7 (the rounding of 1 − v).
        let d = max_difference(&ours, &direct);
        assert!(d < 1e-5, "mirror {mirror}: {d}");

        // The same mesh written twice, with the MikkTSpace TANGENT and without.
        let dir = temp_dir(&format!("tangents-{mirror}"));
        let loaded = [true, false].map(|with_tangents| {
            let mut b = GlbBuilder::default();
            let p = b.vec3(
                &mesh.vertices.iter().map(|v| v.position).collect::<Vec<_>>(),
                true,
            );
            let n = b.vec3(
                &mesh.vertices.iter().map(|v| v.normal).collect::<Vec<_>>(),
                false,
            );
            let uv = b.vec2(&mesh.vertices.iter().map(|v| v.uv).collect::<Vec<_>>());
            let tangent = if with_tangents {
                format!(",\"TANGENT\":{}", b.vec4(&direct))
            } else {
                String::new()
            };
            let idx = b.indices_u32(&mesh.indices);
            let rest = format!(
                "\"scenes\":[{{\"nodes\":[0]}}],\"nodes\":[{{\"name\":\"Patch\",\"mesh\":0}}],\
                 \"meshes\":[{{\"primitives\":[{{\"attributes\":{{\"POSITION\":{p},\
                 \"NORMAL\":{n},\"TEXCOORD_0\":{uv}{tangent}}},\"indices\":{idx}}}]}}]"
            );
            let path = dir.join(format!("models/patch-{with_tangents}.glb"));
            std::fs::write(&path, b.glb(&rest)).unwrap();
            let mut model = load_gltf(&path, None).unwrap();
            model.primitives.remove(0).mesh
        });
        assert_eq!(loaded[1].vertices.len(), mesh.vertices.len());
        assert_eq!(loaded[0].tangents, direct, "TANGENT round trip");
        assert!(loaded[1].tangents.is_empty());
        let d = max_difference(&mesh_tangents(&loaded[1]), &mesh_tangents(&loaded[0]));
        assert!(d < 1e-5, "mirror {mirror}: {d}");
    }
}

#[test]
fn all_zero_uvs_give_finite_tangents_and_normals() {
    let mut mesh = cylinder_patch(false);
    for v in &mut mesh.vertices {
        v.uv = [0.0, 0.0];
    }
    let tangents = mesh_tangents(&mesh);
    assert_eq!(tangents.len(), mesh.vertices.len());
    for (v, t) in mesh.vertices.iter().zip(&tangents) {
        assert!(t.iter().all(|c| c.is_finite()), "{t:?}");
        let n = Vec3::from_array(v.normal);
        let out = perturb_normal(n, Vec4::from_array(*t), Vec3::new(0.7, 0.4, 0.8), 1.0);
        assert!(
            out.is_finite() && (out.length() - 1.0).abs() < 1e-5,
            "{out}"
        );
    }
}
