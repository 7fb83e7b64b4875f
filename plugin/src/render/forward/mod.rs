//! Single-pass forward shading: one render pass draws every opaque mesh, and each fragment
//! loops over the frame's visible lights (cost O(pixels × lights) for shading, O(meshes) draws).
//!
//! Consumes the frame bind group (view, lights, draws), GPU meshes and textures; produces
//! exposed HDR radiance in the HDR target and depth in the reverse-Z depth buffer.
//! Pipelines are built lazily per [`ForwardKey`] (the light kinds present and whether the
//! material is textured) and cached.

use std::collections::{BTreeSet, HashMap};

use crate::light::LightKinds;
use crate::mesh::Vertex;
use crate::render::shaders;
use crate::render::targets::{DEPTH_FORMAT, HDR_FORMAT};

/// Which permutation of `forward.wgsl` to build.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
pub struct ForwardKey {
    pub kinds: LightKinds,
    pub base_color_texture: bool,
}

impl ForwardKey {
    pub fn features(&self) -> BTreeSet<&'static str> {
        let mut f = BTreeSet::new();
        for (on, name) in [
            (self.kinds.ambient, "AMBIENT"),
            (self.kinds.directional, "LIGHT_DIRECTIONAL"),
            (self.kinds.point, "LIGHT_POINT"),
            (self.kinds.spot, "LIGHT_SPOT"),
            (self.base_color_texture, "BASE_COLOR_TEXTURE"),
        ] {
            if on {
                f.insert(name);
            }
        }
        f
    }

    /// Every permutation (for validation tests).
    pub fn all() -> Vec<ForwardKey> {
        (0..32u32)
            .map(|bits| ForwardKey {
                kinds: LightKinds {
                    ambient: bits & 1 != 0,
                    directional: bits & 2 != 0,
                    point: bits & 4 != 0,
                    spot: bits & 8 != 0,
                },
                base_color_texture: bits & 16 != 0,
            })
            .collect()
    }

    pub fn label(&self) -> String {
        let f: Vec<_> = self.features().into_iter().collect();
        if f.is_empty() {
            "forward[]".into()
        } else {
            format!("forward[{}]", f.join(","))
        }
    }

    pub fn source(&self) -> String {
        shaders::compose(shaders::FORWARD, &self.features())
    }
}

pub const VERTEX_ATTRIBUTES: [wgpu::VertexAttribute; 3] =
    wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32x3, 2 => Float32x2];

pub fn vertex_layout() -> wgpu::VertexBufferLayout<'static> {
    wgpu::VertexBufferLayout {
        array_stride: std::mem::size_of::<Vertex>() as u64,
        step_mode: wgpu::VertexStepMode::Vertex,
        attributes: &VERTEX_ATTRIBUTES,
    }
}

/// Layout of bind group 0 shared by the geometry passes: view uniform, lights, draws.
pub fn frame_layout(device: &wgpu::Device) -> wgpu::BindGroupLayout {
    let storage = |binding| wgpu::BindGroupLayoutEntry {
        binding,
        visibility: wgpu::ShaderStages::VERTEX_FRAGMENT,
        ty: wgpu::BindingType::Buffer {
            ty: wgpu::BufferBindingType::Storage { read_only: true },
            has_dynamic_offset: false,
            min_binding_size: None,
        },
        count: None,
    };
    device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
        label: Some("antumbra frame layout"),
        entries: &[
            wgpu::BindGroupLayoutEntry {
                binding: 0,
                visibility: wgpu::ShaderStages::VERTEX_FRAGMENT,
                ty: wgpu::BindingType::Buffer {
                    ty: wgpu::BufferBindingType::Uniform,
                    has_dynamic_offset: false,
                    min_binding_size: None,
                },
                count: None,
            },
            storage(1),
            storage(2),
        ],
    })
}

/// Layout of bind group 1 (textured permutations only): base-colour texture + sampler.
pub fn material_texture_layout(device: &wgpu::Device) -> wgpu::BindGroupLayout {
    device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
        label: Some("antumbra material texture layout"),
        entries: &[
            wgpu::BindGroupLayoutEntry {
                binding: 0,
                visibility: wgpu::ShaderStages::FRAGMENT,
                ty: wgpu::BindingType::Texture {
                    sample_type: wgpu::TextureSampleType::Float { filterable: true },
                    view_dimension: wgpu::TextureViewDimension::D2,
                    multisampled: false,
                },
                count: None,
            },
            wgpu::BindGroupLayoutEntry {
                binding: 1,
                visibility: wgpu::ShaderStages::FRAGMENT,
                ty: wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Filtering),
                count: None,
            },
        ],
    })
}

/// Lazily built forward pipelines.
pub struct ForwardPipelines {
    frame_layout: wgpu::BindGroupLayout,
    texture_layout: wgpu::BindGroupLayout,
    pipelines: HashMap<ForwardKey, wgpu::RenderPipeline>,
}

impl ForwardPipelines {
    pub fn new(device: &wgpu::Device) -> Self {
        Self {
            frame_layout: frame_layout(device),
            texture_layout: material_texture_layout(device),
            pipelines: HashMap::new(),
        }
    }

    pub fn frame_layout(&self) -> &wgpu::BindGroupLayout {
        &self.frame_layout
    }

    pub fn texture_layout(&self) -> &wgpu::BindGroupLayout {
        &self.texture_layout
    }

    pub fn get(&mut self, device: &wgpu::Device, key: ForwardKey) -> &wgpu::RenderPipeline {
        let (frame_layout, texture_layout) = (&self.frame_layout, &self.texture_layout);
        self.pipelines.entry(key).or_insert_with(|| {
            let label = key.label();
            let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
                label: Some(&label),
                source: wgpu::ShaderSource::Wgsl(key.source().into()),
            });
            let layouts: Vec<Option<&wgpu::BindGroupLayout>> = if key.base_color_texture {
                vec![Some(frame_layout), Some(texture_layout)]
            } else {
                vec![Some(frame_layout)]
            };
            let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
                label: Some(&label),
                bind_group_layouts: &layouts,
                immediate_size: 0,
            });
            device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                label: Some(&label),
                layout: Some(&layout),
                vertex: wgpu::VertexState {
                    module: &module,
                    entry_point: Some("vs_main"),
                    compilation_options: Default::default(),
                    buffers: &[Some(vertex_layout())],
                },
                primitive: wgpu::PrimitiveState {
                    cull_mode: Some(wgpu::Face::Back),
                    ..Default::default()
                },
                depth_stencil: Some(wgpu::DepthStencilState {
                    format: DEPTH_FORMAT,
                    depth_write_enabled: Some(true),
                    depth_compare: Some(wgpu::CompareFunction::Greater),
                    stencil: Default::default(),
                    bias: Default::default(),
                }),
                multisample: Default::default(),
                fragment: Some(wgpu::FragmentState {
                    module: &module,
                    entry_point: Some("fs_main"),
                    compilation_options: Default::default(),
                    targets: &[Some(wgpu::ColorTargetState {
                        format: HDR_FORMAT,
                        blend: None,
                        write_mask: wgpu::ColorWrites::ALL,
                    })],
                }),
                multiview_mask: None,
                cache: None,
            })
        })
    }
}
