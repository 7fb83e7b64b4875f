//! Meshes, materials and textures: CPU-side assets the renderer uploads lazily.
//!
//! A game (or the scene loader) adds `MeshData` to the `MeshStore` and images to the
//! `TextureStore`, then spawns entities with `Mesh3d` + `Material` + `Transform`. Stores are
//! append-only: an id stays valid for the life of the world.

use std::sync::Arc;

use bevy_ecs::prelude::*;
use glam::{Vec2, Vec3, Vec4};
use serde::{Deserialize, Serialize};

use crate::transform::Transform;

/// One vertex of a mesh (CPU data; the renderer packs it into `render::GpuVertex` when it
/// uploads the mesh).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Vertex {
    /// Local-space position, metres.
    pub position: [f32; 3],
    /// Local-space unit normal.
    pub normal: [f32; 3],
    pub uv: [f32; 2],
}

/// An indexed triangle list.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct MeshData {
    pub name: String,
    pub vertices: Vec<Vertex>,
    pub indices: Vec<u32>,
    /// Per-vertex tangents (xyz along +u, w = bitangent sign), e.g. glTF `TANGENT`; empty (or
    /// not one per vertex) = generated with MikkTSpace when a normal map needs them
    /// (`surface::mesh_tangents`).
    pub tangents: Vec<[f32; 4]>,
}

impl MeshData {
    /// Local-space axis-aligned bounds (min, max).
    pub fn aabb(&self) -> (Vec3, Vec3) {
        let mut lo = Vec3::splat(f32::INFINITY);
        let mut hi = Vec3::splat(f32::NEG_INFINITY);
        for v in &self.vertices {
            let p = Vec3::from_array(v.position);
            lo = lo.min(p);
            hi = hi.max(p);
        }
        if self.vertices.is_empty() {
            (Vec3::ZERO, Vec3::ZERO)
        } else {
            (lo, hi)
        }
    }

    /// Replaces normals by area-weighted face normals (for meshes that come without them).
    pub fn compute_normals(&mut self) {
        let mut acc = vec![Vec3::ZERO; self.vertices.len()];
        for tri in self.indices.chunks_exact(3) {
            let [a, b, c] = [tri[0], tri[1], tri[2]]
                .map(|i| Vec3::from_array(self.vertices[i as usize].position));
            let n = (b - a).cross(c - a);
            for &i in tri {
                acc[i as usize] += n;
            }
        }
        for (v, n) in self.vertices.iter_mut().zip(acc) {
            v.normal = n.normalize_or(Vec3::Y).to_array();
        }
    }
}

/// Handle to a mesh in the `MeshStore`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct MeshId(pub u32);

/// Handle to an image in the `TextureStore`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub struct TextureId(pub u32);

/// A process-unique id for each store, so GPU caches keyed by `MeshId`/`TextureId` can tell
/// two worlds' stores apart.
fn next_store_id() -> u64 {
    static NEXT: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(1);
    NEXT.fetch_add(1, std::sync::atomic::Ordering::Relaxed)
}

/// All meshes of the world.
#[derive(Resource, Debug)]
pub struct MeshStore {
    id: u64,
    meshes: Vec<Arc<MeshData>>,
}

impl Default for MeshStore {
    fn default() -> Self {
        Self {
            id: next_store_id(),
            meshes: Vec::new(),
        }
    }
}

impl MeshStore {
    /// Process-unique identity of this store.
    pub fn store_id(&self) -> u64 {
        self.id
    }
    pub fn add(&mut self, mesh: MeshData) -> MeshId {
        self.meshes.push(Arc::new(mesh));
        MeshId(self.meshes.len() as u32 - 1)
    }
    pub fn get(&self, id: MeshId) -> Option<&Arc<MeshData>> {
        self.meshes.get(id.0 as usize)
    }
    pub fn len(&self) -> usize {
        self.meshes.len()
    }
    pub fn is_empty(&self) -> bool {
        self.meshes.is_empty()
    }
}

/// An 8-bit RGBA image; `srgb` says whether its colour channels are sRGB-encoded.
#[derive(Clone, Debug, PartialEq)]
pub struct TextureData {
    pub name: String,
    pub width: u32,
    pub height: u32,
    pub rgba8: Vec<u8>,
    pub srgb: bool,
}

/// All textures of the world.
#[derive(Resource, Debug)]
pub struct TextureStore {
    id: u64,
    textures: Vec<Arc<TextureData>>,
}

impl Default for TextureStore {
    fn default() -> Self {
        Self {
            id: next_store_id(),
            textures: Vec::new(),
        }
    }
}

impl TextureStore {
    /// Process-unique identity of this store.
    pub fn store_id(&self) -> u64 {
        self.id
    }
    pub fn add(&mut self, texture: TextureData) -> TextureId {
        self.textures.push(Arc::new(texture));
        TextureId(self.textures.len() as u32 - 1)
    }
    pub fn get(&self, id: TextureId) -> Option<&Arc<TextureData>> {
        self.textures.get(id.0 as usize)
    }
    pub fn len(&self) -> usize {
        self.textures.len()
    }
    pub fn is_empty(&self) -> bool {
        self.textures.is_empty()
    }
}

/// Draws the mesh at the entity's `GlobalTransform` with its `Material`.
#[derive(Component, Clone, Copy, Debug, PartialEq)]
#[require(Transform, Material)]
pub struct Mesh3d(pub MeshId);

/// Metallic-roughness PBR material (Filament's standard model).
#[derive(Component, Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Material {
    /// Linear RGBA; alpha is opacity in [0, 1], used when `blend` is set.
    pub base_color: Vec4,
    /// Multiplies `base_color` (sRGB-decoded on sampling).
    #[serde(skip)]
    pub base_color_texture: Option<TextureId>,
    /// glTF metallic-roughness map (linear): B × `metallic`, G × `roughness`.
    #[serde(skip)]
    pub metallic_roughness_texture: Option<TextureId>,
    /// Tangent-space normal map (linear, glTF convention: +Y up the image).
    #[serde(skip)]
    pub normal_texture: Option<TextureId>,
    /// glTF `normalTexture.scale`: multiplies the map's X and Y. 1 by default.
    #[serde(skip)]
    pub normal_scale: f32,
    /// Multiplies `emissive_nits` (sRGB-decoded on sampling).
    #[serde(skip)]
    pub emissive_texture: Option<TextureId>,
    /// 0 = dielectric, 1 = metal.
    pub metallic: f32,
    /// Perceptual roughness in [0, 1] (α = roughness²).
    pub roughness: f32,
    /// Dielectric specular: F0 = 0.16·reflectance². 0.5 (F0 = 4 %) is the common default;
    /// 0 gives a pure Lambertian surface.
    pub reflectance: f32,
    /// Emitted luminance, nits (linear RGB × nits).
    pub emissive_nits: Vec3,
    /// Alpha-blended: drawn after the opaque meshes, back to front, with depth test and no
    /// depth write, its radiance mixed over what is behind it by `base_color.w`.
    #[serde(default)]
    pub blend: bool,
}

impl Default for Material {
    fn default() -> Self {
        Self {
            base_color: Vec4::new(0.8, 0.8, 0.8, 1.0),
            base_color_texture: None,
            metallic_roughness_texture: None,
            normal_texture: None,
            normal_scale: 1.0,
            emissive_texture: None,
            metallic: 0.0,
            roughness: 0.5,
            reflectance: 0.5,
            emissive_nits: Vec3::ZERO,
            blend: false,
        }
    }
}

impl Material {
    /// The textures this material binds (`None` when it has none: the untextured permutation).
    pub fn textures(&self) -> Option<crate::surface::MaterialTextures> {
        crate::surface::MaterialTextures {
            base_color: self.base_color_texture,
            metallic_roughness: self.metallic_roughness_texture,
            normal: self.normal_texture,
            emissive: self.emissive_texture,
        }
        .non_empty()
    }

    pub fn validate(&self) -> Result<(), String> {
        if !self.base_color.is_finite()
            || self.base_color.min_element() < 0.0
            || self.base_color.w > 1.0
        {
            return Err(format!(
                "base_color must be finite, ≥ 0, alpha ≤ 1; got {}",
                self.base_color
            ));
        }
        for (name, v) in [
            ("metallic", self.metallic),
            ("roughness", self.roughness),
            ("reflectance", self.reflectance),
        ] {
            if !(v.is_finite() && (0.0..=1.0).contains(&v)) {
                return Err(format!("{name} must be in [0, 1], got {v}"));
            }
        }
        if !self.normal_scale.is_finite() {
            return Err(format!(
                "normal_scale must be finite, got {}",
                self.normal_scale
            ));
        }
        if !self.emissive_nits.is_finite() || self.emissive_nits.min_element() < 0.0 {
            return Err(format!(
                "emissive_nits must be finite and ≥ 0, got {}",
                self.emissive_nits
            ));
        }
        Ok(())
    }
}

/// Generated primitives (all centred on the origin, Y up, outward normals, CCW front faces).
pub mod primitives {
    use super::*;

    fn v(p: Vec3, n: Vec3, uv: Vec2) -> Vertex {
        Vertex {
            position: p.to_array(),
            normal: n.to_array(),
            uv: uv.to_array(),
        }
    }

    /// A `size_x × size_z` plane at y = 0 facing +Y.
    pub fn plane(size_x: f32, size_z: f32) -> MeshData {
        let (hx, hz) = (size_x * 0.5, size_z * 0.5);
        let vertices = vec![
            v(Vec3::new(-hx, 0.0, -hz), Vec3::Y, Vec2::new(0.0, 0.0)),
            v(Vec3::new(-hx, 0.0, hz), Vec3::Y, Vec2::new(0.0, 1.0)),
            v(Vec3::new(hx, 0.0, hz), Vec3::Y, Vec2::new(1.0, 1.0)),
            v(Vec3::new(hx, 0.0, -hz), Vec3::Y, Vec2::new(1.0, 0.0)),
        ];
        MeshData {
            name: "plane".into(),
            vertices,
            indices: vec![0, 1, 2, 0, 2, 3],
            tangents: Vec::new(),
        }
    }

    /// An axis-aligned box with the given full extents.
    pub fn cuboid(size: Vec3) -> MeshData {
        let h = size * 0.5;
        let mut vertices = Vec::with_capacity(24);
        let mut indices = Vec::with_capacity(36);
        for (n, u, w) in [
            (Vec3::X, Vec3::NEG_Z, Vec3::Y),
            (Vec3::NEG_X, Vec3::Z, Vec3::Y),
            (Vec3::Y, Vec3::X, Vec3::NEG_Z),
            (Vec3::NEG_Y, Vec3::X, Vec3::Z),
            (Vec3::Z, Vec3::X, Vec3::Y),
            (Vec3::NEG_Z, Vec3::NEG_X, Vec3::Y),
        ] {
            let base = vertices.len() as u32;
            let c = n * h;
            let (du, dw) = (u * h, w * h);
            vertices.push(v(c - du - dw, n, Vec2::new(0.0, 1.0)));
            vertices.push(v(c + du - dw, n, Vec2::new(1.0, 1.0)));
            vertices.push(v(c + du + dw, n, Vec2::new(1.0, 0.0)));
            vertices.push(v(c - du + dw, n, Vec2::new(0.0, 0.0)));
            indices.extend_from_slice(&[base, base + 1, base + 2, base, base + 2, base + 3]);
        }
        MeshData {
            name: "cube".into(),
            vertices,
            indices,
            tangents: Vec::new(),
        }
    }

    /// A UV sphere of `radius` with `sectors` around and `stacks` from pole to pole.
    pub fn uv_sphere(radius: f32, sectors: u32, stacks: u32) -> MeshData {
        let (sectors, stacks) = (sectors.max(3), stacks.max(2));
        let mut vertices = Vec::new();
        for i in 0..=stacks {
            let phi = std::f32::consts::PI * i as f32 / stacks as f32;
            for j in 0..=sectors {
                let theta = std::f32::consts::TAU * j as f32 / sectors as f32;
                let n = Vec3::new(phi.sin() * theta.cos(), phi.cos(), -phi.sin() * theta.sin());
                vertices.push(v(
                    n * radius,
                    n,
                    Vec2::new(j as f32 / sectors as f32, i as f32 / stacks as f32),
                ));
            }
        }
        let mut indices = Vec::new();
        let row = sectors + 1;
        for i in 0..stacks {
            for j in 0..sectors {
                let a = i * row + j;
                let b = a + row;
                if i != 0 {
                    indices.extend_from_slice(&[a, b, a + 1]);
                }
                if i != stacks - 1 {
                    indices.extend_from_slice(&[a + 1, b, b + 1]);
                }
            }
        }
        MeshData {
            name: "sphere".into(),
            vertices,
            indices,
            tangents: Vec::new(),
        }
    }

    #[cfg(test)]
    mod tests {
        use super::*;

        fn assert_ccw_outward(m: &MeshData) {
            for tri in m.indices.chunks_exact(3) {
                let [a, b, c] = [tri[0], tri[1], tri[2]]
                    .map(|i| Vec3::from_array(m.vertices[i as usize].position));
                let face = (b - a).cross(c - a);
                let n = Vec3::from_array(m.vertices[tri[0] as usize].normal)
                    + Vec3::from_array(m.vertices[tri[1] as usize].normal)
                    + Vec3::from_array(m.vertices[tri[2] as usize].normal);
                assert!(
                    face.dot(n) > 0.0,
                    "{}: triangle {tri:?} winds inward",
                    m.name
                );
            }
        }

        #[test]
        fn primitives_wind_counter_clockwise_outward() {
            assert_ccw_outward(&plane(2.0, 3.0));
            assert_ccw_outward(&cuboid(Vec3::ONE));
            assert_ccw_outward(&uv_sphere(1.0, 16, 8));
        }

        #[test]
        fn computed_normals_match_primitive_normals() {
            let mut p = plane(1.0, 1.0);
            p.compute_normals();
            assert!(p.vertices.iter().all(|v| v.normal == [0.0, 1.0, 0.0]));
        }
    }
}
