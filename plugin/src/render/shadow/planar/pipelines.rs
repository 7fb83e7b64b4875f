//! The planar writer's pipelines (`render::shadow::planar`): the depth pre-pass, the receiver
//! marking, the projected casters (mask path: stencil `Equal id`, op `Zero`, V = 0; native:
//! stencil `Equal id`, op `Invert` under write mask 0x80, no colour), the native path's
//! receiver unmarking (stencil `Zero` under write mask 0x7f: the ids go, the shadow bit
//! stays), and the cheap variant's casters and darkening.
//!
//! Consumes the device, the frame layout (group 0) and the depth-stencil format shared with
//! the shadow-volume stage (`volume::gpu::depth_stencil_format`), so the modes' native
//! light pipelines test either stage's target; produces one [`Pipelines`] set (cheap clones).
//! Invariant: every stencil-marking pipeline tests depth with the one vertex function
//! `vs_scene`, so `Equal` meets the pre-pass bit for bit.

use super::{GpuPlanarProjection, source};

/// The writer's pipelines and its projection layout (cheap clones: the pipeline cache
/// hands out copies).
#[derive(Clone)]
pub(super) struct Pipelines {
    pub(super) layout: wgpu::BindGroupLayout,
    pub(super) prepass: wgpu::RenderPipeline,
    pub(super) mark: wgpu::RenderPipeline,
    pub(super) caster: wgpu::RenderPipeline,
    pub(super) cheap_caster: wgpu::RenderPipeline,
    pub(super) darken: wgpu::RenderPipeline,
    /// Native: casters set the shadow bit ([`SHADOW_BIT`]) on their receiver's unmarked pixels.
    pub(super) native_caster: wgpu::RenderPipeline,
    /// Native: the receiver ids cleared (bits 0x7f), the shadow bit kept.
    pub(super) unmark: wgpu::RenderPipeline,
}

/// The native path's shadow bit; receiver ids use the other seven bits (1..=127).
pub(super) const SHADOW_BIT: u32 = 0x80;

/// `stencil` with its own write mask.
fn masked(
    compare: wgpu::CompareFunction,
    pass_op: wgpu::StencilOperation,
    write_mask: u32,
) -> wgpu::StencilState {
    wgpu::StencilState {
        write_mask,
        ..stencil(compare, pass_op)
    }
}

fn stencil(compare: wgpu::CompareFunction, pass_op: wgpu::StencilOperation) -> wgpu::StencilState {
    let face = wgpu::StencilFaceState {
        compare,
        fail_op: wgpu::StencilOperation::Keep,
        depth_fail_op: wgpu::StencilOperation::Keep,
        pass_op,
    };
    wgpu::StencilState {
        front: face,
        back: face,
        read_mask: 0xff,
        write_mask: 0xff,
    }
}

struct PipelineDesc<'a> {
    label: &'a str,
    vertex: &'a str,
    fragment: Option<&'a str>,
    depth_write: bool,
    depth: wgpu::CompareFunction,
    stencil: wgpu::StencilState,
    cull: Option<wgpu::Face>,
    color: Option<wgpu::ColorTargetState>,
    mesh: bool,
}

impl Pipelines {
    pub(super) fn new(device: &wgpu::Device, frame: &wgpu::BindGroupLayout) -> Self {
        let format = crate::render::shadow::volume::gpu::depth_stencil_format(device);
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("antumbra planar shadows"),
            source: source().wgpu_source(),
        });
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("antumbra planar projection layout"),
            entries: &[wgpu::BindGroupLayoutEntry {
                binding: 0,
                visibility: wgpu::ShaderStages::VERTEX_FRAGMENT,
                ty: wgpu::BindingType::Buffer {
                    ty: wgpu::BufferBindingType::Uniform,
                    has_dynamic_offset: true,
                    min_binding_size: wgpu::BufferSize::new(
                        std::mem::size_of::<GpuPlanarProjection>() as u64,
                    ),
                },
                count: None,
            }],
        });
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("antumbra planar shadows"),
            bind_group_layouts: &[Some(frame), Some(&layout)],
            immediate_size: 0,
        });
        let make = |d: PipelineDesc| {
            let vertex_layout = wgpu::VertexBufferLayout {
                array_stride: std::mem::size_of::<crate::mesh::Vertex>() as u64,
                step_mode: wgpu::VertexStepMode::Vertex,
                attributes: &[wgpu::VertexAttribute {
                    format: wgpu::VertexFormat::Float32x3,
                    offset: 0,
                    shader_location: 0,
                }],
            };
            let buffers = [Some(vertex_layout)];
            let targets = [d.color.clone()];
            device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                label: Some(d.label),
                layout: Some(&pipeline_layout),
                vertex: wgpu::VertexState {
                    module: &module,
                    entry_point: Some(d.vertex),
                    compilation_options: Default::default(),
                    buffers: if d.mesh { &buffers } else { &[] },
                },
                primitive: wgpu::PrimitiveState {
                    cull_mode: d.cull,
                    ..Default::default()
                },
                depth_stencil: Some(wgpu::DepthStencilState {
                    format,
                    depth_write_enabled: Some(d.depth_write),
                    depth_compare: Some(d.depth),
                    stencil: d.stencil,
                    bias: Default::default(),
                }),
                multisample: Default::default(),
                fragment: d.fragment.map(|entry| wgpu::FragmentState {
                    module: &module,
                    entry_point: Some(entry),
                    compilation_options: Default::default(),
                    targets: if d.color.is_some() { &targets } else { &[] },
                }),
                multiview_mask: None,
                cache: None,
            })
        };
        use wgpu::{CompareFunction as C, StencilOperation as S};
        let mask = |write, blend| {
            Some(wgpu::ColorTargetState {
                format: crate::render::shadow::mask::MASK_FORMAT,
                blend,
                write_mask: write,
            })
        };
        let keep = wgpu::StencilState::default();
        let prepass = make(PipelineDesc {
            label: "antumbra planar depth",
            vertex: "vs_scene",
            fragment: None,
            depth_write: true,
            depth: C::Greater,
            stencil: keep.clone(),
            cull: Some(wgpu::Face::Back),
            color: None,
            mesh: true,
        });
        // The receiver marking runs in the light's pass, which has the mask layer attached:
        // its colour target is there with no writes.
        let mark = make(PipelineDesc {
            label: "antumbra planar receivers",
            vertex: "vs_scene",
            fragment: Some("fs_mark"),
            depth_write: false,
            depth: C::Equal,
            stencil: stencil(C::Always, S::Replace),
            cull: Some(wgpu::Face::Back),
            color: mask(wgpu::ColorWrites::empty(), None),
            mesh: true,
        });
        let caster = make(PipelineDesc {
            label: "antumbra planar casters",
            vertex: "vs_caster",
            fragment: Some("fs_caster"),
            depth_write: false,
            depth: C::Always,
            stencil: stencil(C::Equal, S::Zero),
            cull: None,
            color: mask(wgpu::ColorWrites::RED, None),
            mesh: true,
        });
        let cheap_caster = make(PipelineDesc {
            label: "antumbra planar casters cheap",
            vertex: "vs_caster",
            fragment: Some("fs_caster"),
            depth_write: false,
            depth: C::Always,
            stencil: stencil(C::Always, S::Replace),
            cull: None,
            color: mask(wgpu::ColorWrites::empty(), None),
            mesh: true,
        });
        let darken = make(PipelineDesc {
            label: "antumbra planar darken",
            vertex: "vs_fullscreen",
            fragment: Some("fs_darken"),
            depth_write: false,
            depth: C::Always,
            stencil: stencil(C::Equal, S::Keep),
            cull: None,
            color: mask(
                wgpu::ColorWrites::RED,
                Some(wgpu::BlendState::ALPHA_BLENDING),
            ),
            mesh: false,
        });
        // Native (`native.rs`): a receiver pixel whose stencil is still its id gets the shadow
        // bit (`Invert` under 0x80: id → id | 0x80, which no longer equals the id, so a pixel
        // is marked once however many projected triangles cover it); then the receivers,
        // drawn again depth-`Equal`, clear their id bits, leaving 0 (lit) or 0x80 (shadowed)
        // — what the modes' light pipelines test (`Equal 0`, as for volumes).
        let native_caster = make(PipelineDesc {
            label: "antumbra planar casters native",
            vertex: "vs_caster",
            fragment: Some("fs_caster"),
            depth_write: false,
            depth: C::Always,
            stencil: masked(C::Equal, S::Invert, SHADOW_BIT),
            cull: None,
            color: mask(wgpu::ColorWrites::empty(), None),
            mesh: true,
        });
        let unmark = make(PipelineDesc {
            label: "antumbra planar receivers unmark",
            vertex: "vs_scene",
            fragment: Some("fs_mark"),
            depth_write: false,
            depth: C::Equal,
            stencil: masked(C::Always, S::Zero, !SHADOW_BIT & 0xff),
            cull: Some(wgpu::Face::Back),
            color: mask(wgpu::ColorWrites::empty(), None),
            mesh: true,
        });
        Self {
            layout,
            prepass,
            mark,
            caster,
            cheap_caster,
            darken,
            native_caster,
            unmark,
        }
    }
}
