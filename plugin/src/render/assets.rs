//! GPU copies of the `MeshStore` and `TextureStore`, uploaded lazily on first use.
//!
//! Consumes CPU meshes/textures by id; produces vertex/index buffers and material bind groups
//! (per mesh × texture set, as the group holds the mesh's tangents).
//! Stores are append-only, so an uploaded id never goes stale.

use std::collections::HashMap;
use std::collections::hash_map::Entry;

use wgpu::util::DeviceExt;

use super::gpu_types::GpuVertex;
use super::material;
use crate::mesh::{MeshId, MeshStore, TextureId, TextureStore};
use crate::surface::MaterialTextures;

pub struct GpuMesh {
    pub vertices: wgpu::Buffer,
    pub indices: wgpu::Buffer,
    pub index_count: u32,
}

#[derive(Default)]
pub struct GpuAssets {
    /// `store_id` of the stores the caches hold (a renderer may draw several worlds).
    mesh_store: u64,
    texture_store: u64,
    meshes: HashMap<MeshId, GpuMesh>,
    textures: HashMap<TextureId, wgpu::TextureView>,
    /// Per mesh, built on its first textured draw (untextured meshes never get one).
    tangents: HashMap<MeshId, wgpu::Buffer>,
    materials: HashMap<(MeshId, MaterialTextures), wgpu::BindGroup>,
    /// 1×1 white, sRGB and linear, for a textured material's absent maps.
    white: Option<[wgpu::TextureView; 2]>,
    /// A group in the material layout that no shader reads, for keeping slot 1 bound.
    placeholder: Option<wgpu::BindGroup>,
}

impl GpuAssets {
    /// Drops cached uploads that belong to other stores than these.
    pub fn bind_stores(&mut self, meshes: &MeshStore, textures: &TextureStore) {
        if self.mesh_store != meshes.store_id() {
            self.meshes.clear();
            self.tangents.clear();
            self.materials.clear();
            self.mesh_store = meshes.store_id();
        }
        if self.texture_store != textures.store_id() {
            self.textures.clear();
            self.materials.clear();
            self.texture_store = textures.store_id();
        }
    }

    /// The GPU mesh for `id`, uploading it if needed; `None` for unknown or empty meshes.
    pub fn mesh(
        &mut self,
        device: &wgpu::Device,
        store: &MeshStore,
        id: MeshId,
    ) -> Option<&GpuMesh> {
        if let Entry::Vacant(slot) = self.meshes.entry(id) {
            let data = store.get(id)?;
            if data.indices.is_empty() || data.vertices.is_empty() {
                return None;
            }
            let packed: Vec<GpuVertex> = data.vertices.iter().map(GpuVertex::from).collect();
            let vertices = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some(&format!("mesh {} vertices", data.name)),
                contents: bytemuck::cast_slice(&packed),
                usage: wgpu::BufferUsages::VERTEX,
            });
            let indices = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some(&format!("mesh {} indices", data.name)),
                contents: bytemuck::cast_slice(&data.indices),
                usage: wgpu::BufferUsages::INDEX,
            });
            slot.insert(GpuMesh {
                vertices,
                indices,
                index_count: data.indices.len() as u32,
            });
        }
        self.meshes.get(&id)
    }

    /// An already uploaded mesh.
    pub fn uploaded_mesh(&self, id: MeshId) -> Option<&GpuMesh> {
        self.meshes.get(&id)
    }

    /// Creates the placeholder material group once (see [`GpuAssets::placeholder_material`]).
    pub fn ensure_placeholder(&mut self, device: &wgpu::Device, layout: &wgpu::BindGroupLayout) {
        self.placeholder
            .get_or_insert_with(|| material::placeholder_group(device, layout));
    }

    /// A group for slot 1 in passes mixing plain and textured pipelines: with slot 1 empty,
    /// wgpu 30 does not apply group 2 to a plain pipeline's draws (forward-multi-pass lost
    /// the lights of the draws before the first textured one).
    pub fn placeholder_material(&self) -> Option<&wgpu::BindGroup> {
        self.placeholder.as_ref()
    }

    /// An already uploaded material group of (mesh, textures).
    pub fn uploaded_material(
        &self,
        mesh: MeshId,
        textures: Option<MaterialTextures>,
    ) -> Option<&wgpu::BindGroup> {
        self.materials.get(&(mesh, textures?))
    }

    /// The material group (textures, sampler, tangents) for a textured draw of `mesh`,
    /// uploading what it needs; `None` when a texture is missing or invalid.
    #[allow(clippy::too_many_arguments)]
    pub fn material(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        meshes: &MeshStore,
        store: &TextureStore,
        layout: &wgpu::BindGroupLayout,
        sampler: &wgpu::Sampler,
        mesh: MeshId,
        set: MaterialTextures,
    ) -> Option<&wgpu::BindGroup> {
        if !self.materials.contains_key(&(mesh, set)) {
            for id in set.ids() {
                if let std::collections::hash_map::Entry::Vacant(e) = self.textures.entry(id) {
                    e.insert(material::upload(device, queue, store.get(id)?)?);
                }
            }
            if let std::collections::hash_map::Entry::Vacant(e) = self.tangents.entry(mesh) {
                e.insert(material::tangent_buffer(device, meshes.get(mesh)?));
            }
            let white = self.white.get_or_insert_with(|| {
                [
                    material::white(device, queue, true),
                    material::white(device, queue, false),
                ]
            });
            let view = |id: Option<TextureId>, srgb: bool| match id {
                Some(id) => &self.textures[&id],
                None => &white[usize::from(!srgb)],
            };
            let group = material::group(
                device,
                layout,
                [
                    view(set.base_color, true),
                    view(set.metallic_roughness, false),
                    view(set.normal, false),
                    view(set.emissive, true),
                ],
                sampler,
                &self.tangents[&mesh],
            );
            self.materials.insert((mesh, set), group);
        }
        self.materials.get(&(mesh, set))
    }
}
