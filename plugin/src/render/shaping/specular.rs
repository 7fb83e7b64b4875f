//! GPU resources of the environment's specular term and sky (frame bindings 10–12).
//!
//! Consumes `EnvironmentData::specular` (the prefiltered cube chain) and the shared
//! `DfgTable`; produces an Rgba16Float cube texture with one mip per prefiltered level
//! (binding 10, `env_radiance`), an Rgba16Float DFG table (binding 11, `env_dfg`) and a
//! clamped trilinear sampler (binding 12, `env_sampler`). Unlike bindings 3–9 these are read
//! with `textureSampleLevel` (explicit LOD: valid in compute shaders and divergent code) —
//! stored as f16 with texels clamped to [`F16_MAX`] (a sun disc brighter than that is dimmed
//! in the sky and in reflections; its diffuse light comes from SH9, unclamped) —
//! hardware filtering of a cube is seamless across faces, which hand filtering is not. Frames
//! without an environment bind 1×1 placeholders.

use crate::environment::specular::{DfgTable, PrefilteredCube};

/// Bindings of group 0 used here.
pub const RADIANCE_BINDING: u32 = 10;
pub const DFG_BINDING: u32 = 11;
pub const SAMPLER_BINDING: u32 = 12;
/// Largest finite f16: radiance texels are clamped to it on upload.
pub const F16_MAX: f32 = 65504.0;

pub fn layout_entries(visibility: wgpu::ShaderStages) -> Vec<wgpu::BindGroupLayoutEntry> {
    let texture = |binding, view_dimension| wgpu::BindGroupLayoutEntry {
        binding,
        visibility,
        ty: wgpu::BindingType::Texture {
            sample_type: wgpu::TextureSampleType::Float { filterable: true },
            view_dimension,
            multisampled: false,
        },
        count: None,
    };
    vec![
        texture(RADIANCE_BINDING, wgpu::TextureViewDimension::Cube),
        texture(DFG_BINDING, wgpu::TextureViewDimension::D2),
        wgpu::BindGroupLayoutEntry {
            binding: SAMPLER_BINDING,
            visibility,
            ty: wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Filtering),
            count: None,
        },
    ]
}

pub struct SpecularGpu {
    pub radiance: wgpu::TextureView,
    pub dfg: wgpu::TextureView,
    pub sampler: wgpu::Sampler,
}

fn halfs(texels: impl Iterator<Item = [f32; 4]>) -> Vec<half::f16> {
    texels.flatten().map(half::f16::from_f32).collect()
}

fn create(
    device: &wgpu::Device,
    label: &str,
    size: u32,
    layers: u32,
    levels: u32,
) -> wgpu::Texture {
    device.create_texture(&wgpu::TextureDescriptor {
        label: Some(label),
        size: wgpu::Extent3d {
            width: size,
            height: size,
            depth_or_array_layers: layers,
        },
        mip_level_count: levels,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format: wgpu::TextureFormat::Rgba16Float,
        usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
        view_formats: &[],
    })
}

fn cube_view(t: &wgpu::Texture) -> wgpu::TextureView {
    t.create_view(&wgpu::TextureViewDescriptor {
        label: Some("antumbra environment radiance view"),
        dimension: Some(wgpu::TextureViewDimension::Cube),
        ..Default::default()
    })
}

fn write_level(
    queue: &wgpu::Queue,
    t: &wgpu::Texture,
    level: u32,
    size: u32,
    layers: u32,
    data: &[half::f16],
) {
    queue.write_texture(
        wgpu::TexelCopyTextureInfo {
            texture: t,
            mip_level: level,
            origin: wgpu::Origin3d::ZERO,
            aspect: wgpu::TextureAspect::All,
        },
        bytemuck::cast_slice(data),
        wgpu::TexelCopyBufferLayout {
            offset: 0,
            bytes_per_row: Some(size * 8),
            rows_per_image: Some(size),
        },
        wgpu::Extent3d {
            width: size,
            height: size,
            depth_or_array_layers: layers,
        },
    );
}

impl SpecularGpu {
    /// Placeholders (a black 1×1 cube and DFG table).
    pub fn new(device: &wgpu::Device) -> Self {
        let cube = create(device, "antumbra environment radiance placeholder", 1, 6, 1);
        let dfg = create(device, "antumbra dfg placeholder", 1, 1, 1);
        SpecularGpu {
            radiance: cube_view(&cube),
            dfg: dfg.create_view(&Default::default()),
            sampler: device.create_sampler(&wgpu::SamplerDescriptor {
                label: Some("antumbra environment sampler"),
                address_mode_u: wgpu::AddressMode::ClampToEdge,
                address_mode_v: wgpu::AddressMode::ClampToEdge,
                address_mode_w: wgpu::AddressMode::ClampToEdge,
                mag_filter: wgpu::FilterMode::Linear,
                min_filter: wgpu::FilterMode::Linear,
                mipmap_filter: wgpu::MipmapFilterMode::Linear,
                ..Default::default()
            }),
        }
    }

    /// Uploads `cube` (every level) and, the first time, the DFG table.
    pub fn upload(&mut self, device: &wgpu::Device, queue: &wgpu::Queue, cube: &PrefilteredCube) {
        let size = cube.size();
        let levels = cube.levels.len() as u32;
        let t = create(device, "antumbra environment radiance", size, 6, levels);
        for level in 0..levels {
            // f16 storage: brighter texels (a sun disc) would become +Inf, and Inf × F0 = 0 × Inf
            // is NaN; clamped to the f16 maximum, the HDR target's own range.
            let data = halfs(
                cube.level_texels(level as usize)
                    .map(|c| c.min(glam::Vec3::splat(F16_MAX)).to_array())
                    .map(|[r, g, b]| [r, g, b, 1.0]),
            );
            write_level(queue, &t, level, (size >> level).max(1), 6, &data);
        }
        self.radiance = cube_view(&t);
        let table = DfgTable::shared();
        let d = create(device, "antumbra dfg table", table.size, 1, 1);
        let data = halfs(table.texels.iter().map(|v| [v.x, v.y, 0.0, 1.0]));
        write_level(queue, &d, 0, table.size, 1, &data);
        self.dfg = d.create_view(&Default::default());
    }

    pub fn entries(&self) -> Vec<wgpu::BindGroupEntry<'_>> {
        vec![
            wgpu::BindGroupEntry {
                binding: RADIANCE_BINDING,
                resource: wgpu::BindingResource::TextureView(&self.radiance),
            },
            wgpu::BindGroupEntry {
                binding: DFG_BINDING,
                resource: wgpu::BindingResource::TextureView(&self.dfg),
            },
            wgpu::BindGroupEntry {
                binding: SAMPLER_BINDING,
                resource: wgpu::BindingResource::Sampler(&self.sampler),
            },
        ]
    }
}
