//! Material maps: per-vertex tangents and the textured surface both renderers build.
//!
//! Consumes a [`MeshData`] (and its material's textures); produces MikkTSpace tangents
//! ([`mesh_tangents`]), the set of textures one draw binds ([`MaterialTextures`]) and the
//! per-point surface from sampled texels ([`apply_maps`], [`perturb_normal`]). The WGSL twin of
//! the last two is `surface_point` in `render/shaders/mesh.inc.wgsl`; the CPU reference calls
//! these functions, so both follow one set of rules (glTF 2.0 §3.9):
//! - base colour × base-colour texture (sRGB-decoded);
//! - metallic × texture B, roughness × texture G (linear);
//! - emissive × emissive texture (sRGB-decoded); `emissive_nits` already holds
//!   emissiveFactor × KHR_materials_emissive_strength;
//! - normal: `t = (texel·2 − 1) × (scale, scale, 1)`, normalised, in the frame
//!   (T, B = w·(N × T), N) with T the tangent Gram–Schmidt-orthogonalised against the
//!   interpolated normal N.
//!
//! Tangents: a mesh's own (glTF `TANGENT`) when it has one per vertex; otherwise MikkTSpace
//! (`bevy_mikktspace`, byte-compatible with the reference C implementation): glTF 2.0 says
//! "client implementations SHOULD calculate tangents using default MikkTSpace algorithms" for
//! meshes without `TANGENT`, and it is what baking tools use, so the normal maps they bake
//! decode with the tangents they assumed. glTF UVs have v pointing down the image while the normal map's "+Y" is up, so
//! the generator is fed `(u, 1 − v)`: the tangent (∂p/∂u) is unchanged and the sign comes out
//! for the image's "up" (the same as negating MikkTSpace's sign on the raw UVs, as three.js does
//! for glTF). Vertices MikkTSpace leaves without a tangent space (every face degenerate) and
//! non-finite results get a zero tangent; [`perturb_normal`] then picks a fixed orthogonal one.

use glam::{Vec2, Vec3, Vec4};

use crate::mesh::{MeshData, TextureId};

/// The textures one draw binds in bind group 1. A draw has a texture set only when at least
/// one is present; absent ones are bound as 1×1 placeholders whose values make them no-ops
/// (white, and the normal map is disabled by a zero `normal_scale` in `GpuDraw`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct MaterialTextures {
    pub base_color: Option<TextureId>,
    pub metallic_roughness: Option<TextureId>,
    pub normal: Option<TextureId>,
    pub emissive: Option<TextureId>,
}

impl MaterialTextures {
    /// `Some` when any texture is present.
    pub fn non_empty(self) -> Option<Self> {
        (self != Self::default()).then_some(self)
    }

    pub fn ids(self) -> impl Iterator<Item = TextureId> {
        [
            self.base_color,
            self.metallic_roughness,
            self.normal,
            self.emissive,
        ]
        .into_iter()
        .flatten()
    }
}

/// One tangent per vertex: `xyz` along +u, `w` = ±1 the bitangent's sign (B = w·(N × T)).
/// Degenerate UVs give zero tangents; [`perturb_normal`] then picks a fixed orthogonal one.
pub fn mesh_tangents(mesh: &MeshData) -> Vec<[f32; 4]> {
    if mesh.tangents.len() == mesh.vertices.len() {
        return mesh.tangents.clone();
    }
    let n = mesh.vertices.len();
    let mut geometry = MikkGeometry {
        mesh,
        faces: mesh
            .indices
            .chunks_exact(3)
            .map(|t| [t[0], t[1], t[2]])
            .filter(|t| t.iter().all(|&i| (i as usize) < n))
            .collect(),
        tangents: vec![[0.0, 0.0, 0.0, 1.0]; n],
    };
    // The error type has no variants: generation cannot fail.
    let _ = bevy_mikktspace::generate_tangents(&mut geometry);
    geometry.tangents
}

/// [`MeshData`] as MikkTSpace sees it: the in-range triangles, UVs with v up.
struct MikkGeometry<'a> {
    mesh: &'a MeshData,
    faces: Vec<[u32; 3]>,
    tangents: Vec<[f32; 4]>,
}

impl MikkGeometry<'_> {
    fn vertex(&self, face: usize, vert: usize) -> &crate::mesh::Vertex {
        &self.mesh.vertices[self.faces[face][vert] as usize]
    }
}

impl bevy_mikktspace::Geometry for MikkGeometry<'_> {
    fn num_faces(&self) -> usize {
        self.faces.len()
    }

    fn num_vertices_of_face(&self, _face: usize) -> usize {
        3
    }

    fn position(&self, face: usize, vert: usize) -> [f32; 3] {
        self.vertex(face, vert).position
    }

    fn normal(&self, face: usize, vert: usize) -> [f32; 3] {
        self.vertex(face, vert).normal
    }

    fn tex_coord(&self, face: usize, vert: usize) -> [f32; 2] {
        let uv = self.vertex(face, vert).uv;
        [uv[0], 1.0 - uv[1]]
    }

    fn set_tangent(
        &mut self,
        tangent_space: Option<bevy_mikktspace::TangentSpace>,
        face: usize,
        vert: usize,
    ) {
        // Corners of one vertex index share its attributes, so MikkTSpace's welding gives
        // them one tangent space (unless faces of both UV orientations meet there: then the
        // last corner written wins, as in Bevy). A missing or non-finite one never
        // overwrites a good one.
        let Some(t) = tangent_space.map(|t| t.tangent_encoded()) else {
            return;
        };
        if t.iter().all(|c| c.is_finite()) && t[..3] != [0.0; 3] {
            self.tangents[self.faces[face][vert] as usize] = t;
        }
    }
}

/// The normal-mapped unit normal: `n` the interpolated normal (any length), `t` the
/// interpolated tangent (xyz any length, w the sign), `texel` the normal map's linear RGB.
/// `scale` 0 returns `normalize(n)` exactly (no normal map).
pub fn perturb_normal(n: Vec3, t: Vec4, texel: Vec3, scale: f32) -> Vec3 {
    let n = n.normalize_or(Vec3::Y);
    let ts = ((texel * 2.0 - 1.0) * Vec3::new(scale, scale, 1.0)).normalize_or(Vec3::Z);
    let t3 = t.truncate() - n * n.dot(t.truncate());
    let tangent = t3.try_normalize().unwrap_or_else(|| {
        // Orthogonal to n (Duff et al. 2017), the same formula as the WGSL.
        let sign = if n.z >= 0.0 { 1.0 } else { -1.0 };
        let a = -1.0 / (sign + n.z);
        Vec3::new(n.x * n.y * a, sign + n.y * n.y * a, -n.y)
    });
    let sign = if t.w < 0.0 { -1.0 } else { 1.0 };
    let bitangent = n.cross(tangent) * sign;
    (tangent * ts.x + bitangent * ts.y + n * ts.z).normalize_or(n)
}

/// A material point after its textures: what the BRDF and the emission see.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TexturedSurface {
    pub base_color: Vec4,
    pub metallic: f32,
    pub perceptual_roughness: f32,
    pub normal: Vec3,
    pub emissive: Vec3,
}

/// The factors of a draw (as in `GpuDraw`): `normal_scale` is 0 without a normal map.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SurfaceFactors {
    pub base_color: Vec4,
    pub metallic: f32,
    pub perceptual_roughness: f32,
    pub emissive: Vec3,
    pub normal_scale: f32,
}

/// Texel values at a point (linear RGBA, sRGB already decoded); `Vec4::ONE` for absent maps
/// (the placeholders' value), normal `Vec4::ONE` too (ignored at `normal_scale` 0).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Texels {
    pub base_color: Vec4,
    pub metallic_roughness: Vec4,
    pub normal: Vec4,
    pub emissive: Vec4,
}

impl Default for Texels {
    fn default() -> Self {
        Self {
            base_color: Vec4::ONE,
            metallic_roughness: Vec4::ONE,
            normal: Vec4::ONE,
            emissive: Vec4::ONE,
        }
    }
}

/// glTF's rules (module doc) applied to one point; mirrored by `surface_point` in WGSL.
pub fn apply_maps(f: &SurfaceFactors, texels: &Texels, n: Vec3, t: Vec4) -> TexturedSurface {
    TexturedSurface {
        base_color: f.base_color * texels.base_color,
        metallic: (f.metallic * texels.metallic_roughness.z).clamp(0.0, 1.0),
        perceptual_roughness: (f.perceptual_roughness * texels.metallic_roughness.y)
            .clamp(0.0, 1.0),
        normal: perturb_normal(n, t, texels.normal.truncate(), f.normal_scale),
        emissive: f.emissive * texels.emissive.truncate(),
    }
}

/// Interpolates three per-vertex tangents with barycentrics (w from the first: a triangle's
/// corners share the sign unless the mesh is mirrored across it).
pub fn interpolate_tangent(t: &[Vec4; 3], w0: f32, u: f32, v: f32) -> Vec4 {
    let xyz = t[0].truncate() * w0 + t[1].truncate() * u + t[2].truncate() * v;
    xyz.extend(t[0].w * w0 + t[1].w * u + t[2].w * v)
}

/// The uv of a barycentric point.
pub fn interpolate_uv(uv: &[Vec2; 3], w0: f32, u: f32, v: f32) -> Vec2 {
    uv[0] * w0 + uv[1] * u + uv[2] * v
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::primitives;

    #[test]
    fn plane_tangents_follow_u_and_bitangent_points_up_the_image() {
        // The plane's u runs along +X, v along +Z (down the image): T = +X, and the normal
        // map's +Y ("up" in the image) must be −Z, i.e. w·(N × T) = w·(−Z) with w = +1.
        let mesh = primitives::plane(2.0, 2.0);
        for t in mesh_tangents(&mesh) {
            let t = Vec4::from_array(t);
            assert!((t.truncate() - Vec3::X).length() < 1e-5, "{t}");
            assert_eq!(t.w, 1.0);
        }
        let up = perturb_normal(
            Vec3::Y,
            Vec4::new(1.0, 0.0, 0.0, 1.0),
            Vec3::new(0.5, 1.0, 0.5),
            1.0,
        );
        assert!((up - Vec3::NEG_Z).length() < 1e-5, "{up}");
    }

    #[test]
    fn zero_scale_leaves_the_normal_and_sphere_tangents_are_orthogonal() {
        let n = Vec3::new(0.3, 0.9, 0.1);
        let out = perturb_normal(
            n,
            Vec4::new(1.0, 0.0, 0.0, 1.0),
            Vec3::new(0.9, 0.1, 0.7),
            0.0,
        );
        assert!((out - n.normalize()).length() < 1e-6);
        let sphere = primitives::uv_sphere(1.0, 16, 8);
        let tangents = mesh_tangents(&sphere);
        let mut checked = 0;
        for (v, t) in sphere.vertices.iter().zip(&tangents) {
            let t = Vec4::from_array(*t);
            let n = Vec3::from_array(v.normal);
            if t.truncate().length() > 0.5 && n.y.abs() < 0.99 {
                assert!(t.truncate().dot(n).abs() < 1e-3);
                checked += 1;
            }
        }
        assert!(checked > 100, "{checked}");
    }
}
