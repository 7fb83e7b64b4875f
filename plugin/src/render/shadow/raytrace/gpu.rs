//! GPU side of the ray-traced shadows: the per-frame records ([`GpuRtParams`],
//! [`GpuRtLight`], checked against `trace.wgsl` with naga), the pipelines (surface pre-pass,
//! `trace_main`, `resolve_main`, `denoise_main`) and their one bind group layout.
//!
//! Consumes the device and the frame layout (group 0 of the pre-pass); produces
//! [`Pipelines`]. Invariants: both compute entry points share one layout (binding 6 `raw`
//! and 7 `packed` read-write in both); every buffer bound is at least 16 bytes (placeholders
//! where a frame has no casters).

use bytemuck::{Pod, Zeroable};

use crate::render::shaders::{self, ShaderDefs, ShaderSpec};

/// `trace.wgsl`.
pub const TRACE_SOURCE: &str = include_str!("trace.wgsl");
/// `surfaces.wgsl`.
pub const SURFACES_SOURCE: &str = include_str!("surfaces.wgsl");

/// The compute shader (no defs).
pub fn trace_source() -> ShaderSpec {
    shaders::compose(TRACE_SOURCE, ShaderDefs::empty())
}

/// The surface pre-pass shader (no defs; imports the mesh vertex stage).
pub fn surfaces_source() -> ShaderSpec {
    shaders::compose(SURFACES_SOURCE, ShaderDefs::empty())
}

/// The pre-pass' normal + receiver target.
pub const SURFACE_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba16Float;
/// The pre-pass' depth (reverse-Z, as the scene's).
pub const DEPTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;
/// `trace_main`'s workgroup (x, y).
pub const TRACE_GROUP: (u32, u32) = (8, 8);
/// `resolve_main`'s workgroup (x in 4-pixel words, y rows).
pub const RESOLVE_GROUP: (u32, u32) = (16, 4);

/// `GpuRtLight::kind` (as `GpuLight::kind`).
pub const KIND_DIRECTIONAL: u32 = 0;
/// `GpuRtLight::flags`: the light has a range window (out of it: V = 1, no ray).
pub const FLAG_BOUNDED: u32 = 1;
/// `GpuRtLight::flags`: denoise this light's V (when it has more than one ray).
pub const FLAG_DENOISE: u32 = 2;

/// The frame's constants (group 0, binding 0).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct GpuRtParams {
    /// Inverse of the rebased `clip_from_world` (f64 inverse, rounded once).
    pub world_from_clip: [[f32; 4]; 4],
    /// The camera, relative to the render origin.
    pub eye: [f32; 3],
    pub light_count: u32,
    /// Width, height, pixels.
    pub size: [u32; 2],
    /// u32 words per row of `packed` (256-byte aligned rows).
    pub row_words: u32,
    /// 0: no casters, nothing occludes.
    pub node_count: u32,
    pub seed: u32,
    /// width × height.
    pub layer_pixels: u32,
    /// row_words × height.
    pub layer_words: u32,
    /// The denoiser's radius, pixels.
    pub denoise_radius: u32,
}

/// One traced light (group 0, binding 1).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct GpuRtLight {
    /// Camera-relative (point, spot; an area light's centre).
    pub position: [f32; 3],
    /// `KIND_DIRECTIONAL`, `LIGHT_POINT`, `LIGHT_SPOT`, `LIGHT_RECT` or `LIGHT_DISK`.
    pub kind: u32,
    /// Unit direction the light travels (spot axis; the sun's rays; an area light's emission
    /// direction, its normal).
    pub direction: [f32; 3],
    /// Range (an area light's: its range plus its extent, measured from the centre).
    pub range: f32,
    /// Sphere radius, metres (point, spot); an area light's half width (a disk's radius).
    pub radius: f32,
    /// Sine of the sun's angular radius (directional).
    pub sin_max: f32,
    /// Spot: outside `cos_outer` the light contributes nothing (no ray).
    pub cos_outer: f32,
    pub rays: u32,
    /// The light's slot in `raw` and `packed`.
    pub slot: u32,
    pub flags: u32,
    pub pad_a: u32,
    pub pad_b: u32,
    /// An area light's unit local X (the width's axis).
    pub tangent: [f32; 3],
    /// An area light's half height (a disk: its radius).
    pub half_height: f32,
}

pub struct Pipelines {
    pub layout: wgpu::BindGroupLayout,
    /// Group 1 of the pre-pass: the receiver flags.
    pub receivers_layout: wgpu::BindGroupLayout,
    pub surfaces: wgpu::RenderPipeline,
    pub trace: wgpu::ComputePipeline,
    pub resolve: wgpu::ComputePipeline,
    pub denoise: wgpu::ComputePipeline,
}

fn buffer_entry(binding: u32, read_only: bool, uniform: bool) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility: wgpu::ShaderStages::COMPUTE,
        ty: wgpu::BindingType::Buffer {
            ty: if uniform {
                wgpu::BufferBindingType::Uniform
            } else {
                wgpu::BufferBindingType::Storage { read_only }
            },
            has_dynamic_offset: false,
            min_binding_size: None,
        },
        count: None,
    }
}

fn texture_entry(binding: u32, sample_type: wgpu::TextureSampleType) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility: wgpu::ShaderStages::COMPUTE,
        ty: wgpu::BindingType::Texture {
            sample_type,
            view_dimension: wgpu::TextureViewDimension::D2,
            multisampled: false,
        },
        count: None,
    }
}

impl Pipelines {
    pub fn new(device: &wgpu::Device, frame_layout: &wgpu::BindGroupLayout) -> Self {
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("antumbra raytrace"),
            entries: &[
                buffer_entry(0, true, true),
                buffer_entry(1, true, false),
                buffer_entry(2, true, false),
                buffer_entry(3, true, false),
                texture_entry(4, wgpu::TextureSampleType::Depth),
                texture_entry(5, wgpu::TextureSampleType::Float { filterable: false }),
                buffer_entry(6, false, false),
                buffer_entry(7, false, false),
            ],
        });
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("antumbra raytrace"),
            source: trace_source().wgpu_source(),
        });
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("antumbra raytrace"),
            bind_group_layouts: &[Some(&layout)],
            immediate_size: 0,
        });
        let compute = |label: &str, entry: &str| {
            device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
                label: Some(label),
                layout: Some(&pipeline_layout),
                module: &module,
                entry_point: Some(entry),
                compilation_options: Default::default(),
                cache: None,
            })
        };
        let trace = compute("antumbra raytrace trace", "trace_main");
        let resolve = compute("antumbra raytrace resolve", "resolve_main");
        let denoise = compute("antumbra raytrace denoise", "denoise_main");
        let receivers_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("antumbra raytrace receivers"),
            entries: &[wgpu::BindGroupLayoutEntry {
                binding: 0,
                visibility: wgpu::ShaderStages::FRAGMENT,
                ty: wgpu::BindingType::Buffer {
                    ty: wgpu::BufferBindingType::Storage { read_only: true },
                    has_dynamic_offset: false,
                    min_binding_size: None,
                },
                count: None,
            }],
        });
        let surfaces = crate::render::stages::mesh_pipeline(
            device,
            crate::render::stages::MeshPipelineDesc {
                label: "antumbra raytrace surfaces",
                source: surfaces_source(),
                layouts: &[Some(frame_layout), Some(&receivers_layout)],
                fragment: Some("fs_surface"),
                targets: &[Some(wgpu::ColorTargetState {
                    format: SURFACE_FORMAT,
                    blend: None,
                    write_mask: wgpu::ColorWrites::ALL,
                })],
                depth: Some(wgpu::DepthStencilState {
                    format: DEPTH_FORMAT,
                    depth_write_enabled: Some(true),
                    depth_compare: Some(wgpu::CompareFunction::Greater),
                    stencil: Default::default(),
                    bias: Default::default(),
                }),
                cull: Some(wgpu::Face::Back),
            },
        );
        Self {
            layout,
            receivers_layout,
            surfaces,
            trace,
            resolve,
            denoise,
        }
    }
}
