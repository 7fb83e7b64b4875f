//! Bind group 1, the material: layout, placeholders and per-draw groups.
//!
//! Consumes a draw's `MaterialTextures` and its mesh; produces the group the textured
//! permutations (`BASE_COLOR_TEXTURE`, i.e. "the material has any texture") read:
//! 0 base colour (sRGB), 1 sampler, 2 metallic-roughness, 3 normal (linear), 4 emissive (sRGB),
//! 5 the mesh's tangents (storage, read by the vertex stage at `vertex_index`).
//!
//! Why placeholders rather than one permutation per map combination: a material without any
//! texture uses the untextured permutation and pays nothing (no group-1 reads, no tangents);
//! a textured one binds 1×1 white placeholders for its absent maps (white is the identity of
//! every multiply; the normal map is switched off by `GpuDraw::normal_scale` = 0), costing
//! three cached 1×1 samples instead of 2⁴ pipeline variants per mode. Tangents live in a
//! storage buffer of the group, not a vertex attribute, so untextured draws keep the 32-byte
//! vertex and every mode keeps its one vertex layout.

use wgpu::util::DeviceExt;

use crate::mesh::{MeshData, TextureData};

/// Layout of bind group 1 (textured permutations; a placeholder group elsewhere).
pub fn layout(device: &wgpu::Device) -> wgpu::BindGroupLayout {
    let texture = |binding| wgpu::BindGroupLayoutEntry {
        binding,
        visibility: wgpu::ShaderStages::FRAGMENT,
        ty: wgpu::BindingType::Texture {
            sample_type: wgpu::TextureSampleType::Float { filterable: true },
            view_dimension: wgpu::TextureViewDimension::D2,
            multisampled: false,
        },
        count: None,
    };
    device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
        label: Some("antumbra material layout"),
        entries: &[
            texture(0),
            wgpu::BindGroupLayoutEntry {
                binding: 1,
                visibility: wgpu::ShaderStages::FRAGMENT,
                ty: wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Filtering),
                count: None,
            },
            texture(2),
            texture(3),
            texture(4),
            crate::render::stages::storage_entry(5, wgpu::ShaderStages::VERTEX),
        ],
    })
}

/// A 1×1 white texture (`srgb` picks the format, so it decodes to exactly 1 either way).
pub fn white(device: &wgpu::Device, queue: &wgpu::Queue, srgb: bool) -> wgpu::TextureView {
    upload(
        device,
        queue,
        &TextureData {
            name: "white placeholder".into(),
            width: 1,
            height: 1,
            rgba8: vec![255; 4],
            srgb,
        },
    )
    .expect("1×1 texture is valid")
}

/// Uploads an RGBA8 texture; `None` for inconsistent data (the draw then falls back to the
/// untextured pipeline).
pub fn upload(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    data: &TextureData,
) -> Option<wgpu::TextureView> {
    if data.width == 0
        || data.height == 0
        || data.rgba8.len() != (data.width as usize * data.height as usize * 4)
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
    Some(texture.create_view(&Default::default()))
}

/// The mesh's tangents (`surface::mesh_tangents`) as a storage buffer (≥ 1 element).
pub fn tangent_buffer(device: &wgpu::Device, mesh: &MeshData) -> wgpu::Buffer {
    let mut tangents = crate::surface::mesh_tangents(mesh);
    if tangents.is_empty() {
        tangents.push([1.0, 0.0, 0.0, 1.0]);
    }
    device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
        label: Some(&format!("mesh {} tangents", mesh.name)),
        contents: bytemuck::cast_slice(&tangents),
        usage: wgpu::BufferUsages::STORAGE,
    })
}

/// The four texture views (base, metallic-roughness, normal, emissive) + sampler + tangents.
pub fn group(
    device: &wgpu::Device,
    layout: &wgpu::BindGroupLayout,
    views: [&wgpu::TextureView; 4],
    sampler: &wgpu::Sampler,
    tangents: &wgpu::Buffer,
) -> wgpu::BindGroup {
    let tex = |binding, view| wgpu::BindGroupEntry {
        binding,
        resource: wgpu::BindingResource::TextureView(view),
    };
    device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some("antumbra material"),
        layout,
        entries: &[
            tex(0, views[0]),
            wgpu::BindGroupEntry {
                binding: 1,
                resource: wgpu::BindingResource::Sampler(sampler),
            },
            tex(2, views[1]),
            tex(3, views[2]),
            tex(4, views[3]),
            wgpu::BindGroupEntry {
                binding: 5,
                resource: tangents.as_entire_binding(),
            },
        ],
    })
}

/// A group in the material layout for passes whose shaders read nothing there (keeps group 1
/// populated: see `render/shadow/mod.rs`, "Adopting shadows in a mode").
pub fn placeholder_group(device: &wgpu::Device, layout: &wgpu::BindGroupLayout) -> wgpu::BindGroup {
    // Never sampled, so its (zeroed) contents need no upload.
    let view = device
        .create_texture(&wgpu::TextureDescriptor {
            label: Some("antumbra placeholder material texture"),
            size: wgpu::Extent3d {
                width: 1,
                height: 1,
                depth_or_array_layers: 1,
            },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: wgpu::TextureFormat::Rgba8UnormSrgb,
            usage: wgpu::TextureUsages::TEXTURE_BINDING,
            view_formats: &[],
        })
        .create_view(&Default::default());
    let sampler = device.create_sampler(&Default::default());
    let tangents = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("antumbra placeholder tangents"),
        size: 16,
        usage: wgpu::BufferUsages::STORAGE,
        mapped_at_creation: false,
    });
    group(device, layout, [&view; 4], &sampler, &tangents)
}
