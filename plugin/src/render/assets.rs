//! GPU copies of the `MeshStore` and `TextureStore`, uploaded lazily on first use.
//!
//! Consumes CPU meshes/textures by id; produces vertex/index buffers and texture bind groups.
//! Stores are append-only, so an uploaded id never goes stale.

use std::collections::HashMap;
use std::collections::hash_map::Entry;

use wgpu::util::DeviceExt;

use crate::mesh::{MeshId, MeshStore, TextureId, TextureStore};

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
    textures: HashMap<TextureId, wgpu::BindGroup>,
}

impl GpuAssets {
    /// Drops cached uploads that belong to other stores than these.
    pub fn bind_stores(&mut self, meshes: &MeshStore, textures: &TextureStore) {
        if self.mesh_store != meshes.store_id() {
            self.meshes.clear();
            self.mesh_store = meshes.store_id();
        }
        if self.texture_store != textures.store_id() {
            self.textures.clear();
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
            let vertices = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some(&format!("mesh {} vertices", data.name)),
                contents: bytemuck::cast_slice(&data.vertices),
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

    /// An already uploaded texture's bind group.
    pub fn uploaded_texture(&self, id: TextureId) -> Option<&wgpu::BindGroup> {
        self.textures.get(&id)
    }

    /// The bind group (texture + sampler) for a base-colour texture, uploading it if needed.
    pub fn texture(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        store: &TextureStore,
        layout: &wgpu::BindGroupLayout,
        sampler: &wgpu::Sampler,
        id: TextureId,
    ) -> Option<&wgpu::BindGroup> {
        if let Entry::Vacant(slot) = self.textures.entry(id) {
            let data = store.get(id)?;
            if data.width == 0
                || data.height == 0
                || data.rgba8.len() != (data.width * data.height * 4) as usize
            {
                return None;
            }
            let format = if data.srgb {
                wgpu::TextureFormat::Rgba8UnormSrgb
            } else {
                wgpu::TextureFormat::Rgba8Unorm
            };
            let texture = device.create_texture_with_data(
                queue,
                &wgpu::TextureDescriptor {
                    label: Some(&format!("texture {}", data.name)),
                    size: wgpu::Extent3d {
                        width: data.width,
                        height: data.height,
                        depth_or_array_layers: 1,
                    },
                    mip_level_count: 1,
                    sample_count: 1,
                    dimension: wgpu::TextureDimension::D2,
                    format,
                    usage: wgpu::TextureUsages::TEXTURE_BINDING,
                    view_formats: &[],
                },
                wgpu::util::TextureDataOrder::LayerMajor,
                &data.rgba8,
            );
            let view = texture.create_view(&Default::default());
            let group = device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some(&format!("texture {} bind group", data.name)),
                layout,
                entries: &[
                    wgpu::BindGroupEntry {
                        binding: 0,
                        resource: wgpu::BindingResource::TextureView(&view),
                    },
                    wgpu::BindGroupEntry {
                        binding: 1,
                        resource: wgpu::BindingResource::Sampler(sampler),
                    },
                ],
            });
            slot.insert(group);
        }
        self.textures.get(&id)
    }
}
