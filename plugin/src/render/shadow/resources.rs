//! The shadow stage's GPU objects: the sampling layout, buffers, the placeholder material
//! group and the pipelines (the caster pipeline per depth bias, the tile clear).

use super::{ATLAS_FORMAT, ShadowStage, pass_source};
use crate::render::frame::FrameCtx;
use crate::shadow::ShadowBias;

/// Layout of bind group 3 (see `shadow.inc.wgsl`).
pub fn layout(device: &wgpu::Device) -> wgpu::BindGroupLayout {
    let fragment = wgpu::ShaderStages::FRAGMENT | wgpu::ShaderStages::COMPUTE;
    let buffer = |binding, ty| wgpu::BindGroupLayoutEntry {
        binding,
        visibility: fragment,
        ty: wgpu::BindingType::Buffer {
            ty,
            has_dynamic_offset: false,
            min_binding_size: None,
        },
        count: None,
    };
    let storage = wgpu::BufferBindingType::Storage { read_only: true };
    let sampler = |binding| wgpu::BindGroupLayoutEntry {
        binding,
        visibility: fragment,
        ty: wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Comparison),
        count: None,
    };
    device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
        label: Some("antumbra shadow sampling layout"),
        entries: &[
            buffer(0, wgpu::BufferBindingType::Uniform),
            super::table::layout_entry(1, fragment),
            super::table::layout_entry(2, fragment),
            buffer(3, storage),
            wgpu::BindGroupLayoutEntry {
                binding: 4,
                visibility: fragment,
                ty: wgpu::BindingType::Texture {
                    sample_type: wgpu::TextureSampleType::Depth,
                    view_dimension: wgpu::TextureViewDimension::D2,
                    multisampled: false,
                },
                count: None,
            },
            sampler(5),
            wgpu::BindGroupLayoutEntry {
                binding: 6,
                visibility: fragment,
                ty: wgpu::BindingType::Texture {
                    sample_type: wgpu::TextureSampleType::Float { filterable: true },
                    view_dimension: wgpu::TextureViewDimension::D2,
                    multisampled: false,
                },
                count: None,
            },
            wgpu::BindGroupLayoutEntry {
                binding: 7,
                visibility: fragment,
                ty: wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Filtering),
                count: None,
            },
            // The screen-space shadow mask (`mask`), read with textureLoad.
            wgpu::BindGroupLayoutEntry {
                binding: 8,
                visibility: fragment,
                ty: wgpu::BindingType::Texture {
                    sample_type: wgpu::TextureSampleType::Float { filterable: false },
                    view_dimension: wgpu::TextureViewDimension::D2Array,
                    multisampled: false,
                },
                count: None,
            },
        ],
    })
}

pub(super) fn placeholder_material(
    device: &wgpu::Device,
    layout: &wgpu::BindGroupLayout,
) -> wgpu::BindGroup {
    crate::render::material::placeholder_group(device, layout)
}

pub(super) fn buffer(
    device: &wgpu::Device,
    label: &str,
    size: u64,
    usage: wgpu::BufferUsages,
) -> wgpu::Buffer {
    device.create_buffer(&wgpu::BufferDescriptor {
        label: Some(label),
        size: size.max(16).next_power_of_two(),
        usage: usage | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    })
}

/// Writes `bytes` into `*buf`, reallocating it (and flagging `regroup`) when too small.
pub(super) fn write_grow(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    buf: &mut wgpu::Buffer,
    bytes: &[u8],
    regroup: &mut bool,
) {
    if bytes.len() as u64 > buf.size() {
        *buf = buffer(
            device,
            "antumbra shadow data",
            bytes.len() as u64,
            buf.usage(),
        );
        *regroup = true;
    }
    if !bytes.is_empty() {
        queue.write_buffer(buf, 0, bytes);
    }
}

impl ShadowStage {
    pub(super) fn make_sample_group(
        &self,
        device: &wgpu::Device,
        layout: &wgpu::BindGroupLayout,
    ) -> wgpu::BindGroup {
        let atlas = self.atlas.as_ref().expect("atlas exists");
        fn buf(binding: u32, b: &wgpu::Buffer) -> wgpu::BindGroupEntry<'_> {
            wgpu::BindGroupEntry {
                binding,
                resource: b.as_entire_binding(),
            }
        }
        device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("antumbra shadow sampling group"),
            layout,
            entries: &[
                buf(0, &self.globals),
                wgpu::BindGroupEntry {
                    binding: 1,
                    resource: wgpu::BindingResource::TextureView(self.lights.view()),
                },
                wgpu::BindGroupEntry {
                    binding: 2,
                    resource: wgpu::BindingResource::TextureView(self.views.view()),
                },
                buf(3, &self.receivers),
                wgpu::BindGroupEntry {
                    binding: 4,
                    resource: wgpu::BindingResource::TextureView(&atlas.view),
                },
                wgpu::BindGroupEntry {
                    binding: 5,
                    resource: wgpu::BindingResource::Sampler(&self.linear),
                },
                wgpu::BindGroupEntry {
                    binding: 6,
                    resource: wgpu::BindingResource::TextureView(self.moments.view()),
                },
                wgpu::BindGroupEntry {
                    binding: 7,
                    resource: wgpu::BindingResource::Sampler(&self.moments.sampler),
                },
                wgpu::BindGroupEntry {
                    binding: 8,
                    resource: wgpu::BindingResource::TextureView(self.masks.view()),
                },
            ],
        })
    }

    /// The build of the caster pipeline of one bias key, on the compiling thread.
    pub(super) fn caster_build(
        &self,
        ctx: &FrameCtx,
        (constant, slope): (i32, u32),
    ) -> impl FnOnce() -> wgpu::RenderPipeline + Send + 'static {
        let (device, frame) = (ctx.device.clone(), ctx.layouts.frame.clone());
        let pass_layout = self.pass_layout.clone();
        move || {
            let slope = f32::from_bits(slope);
            crate::render::stages::mesh_pipeline(
                &device,
                crate::render::stages::MeshPipelineDesc {
                    label: &format!("shadow casters[bias {constant}, slope {slope}]"),
                    source: pass_source(),
                    layouts: &[Some(&frame), Some(&pass_layout)],
                    fragment: None,
                    targets: &[],
                    depth: Some(wgpu::DepthStencilState {
                        format: ATLAS_FORMAT,
                        depth_write_enabled: Some(true),
                        // Reverse-Z: nearer is greater, and the bias pushes depth away from
                        // the light, i.e. toward 0, so both terms are negated.
                        depth_compare: Some(wgpu::CompareFunction::Greater),
                        stencil: Default::default(),
                        bias: wgpu::DepthBiasState {
                            constant: -constant,
                            slope_scale: -slope,
                            clamp: 0.0,
                        },
                    }),
                    cull: None,
                },
            )
        }
    }

    /// Puts bias `b`'s caster pipeline into `casters` for this frame's pass (compiled by the
    /// renderer's compiler; no stand-in: the frame waits unless [`ShadowStage::warm`] had it
    /// compiled ahead). A pipeline that failed to compile is left out (its views not drawn).
    pub(super) fn caster_pipeline(&mut self, ctx: &FrameCtx, b: ShadowBias) {
        let key = bias_key(b);
        if self.casters.contains_key(&key) {
            return;
        }
        let build = self.caster_build(ctx, key);
        if let Some(p) = self.caster_cache.pipeline(ctx, key, build) {
            self.casters.insert(key, p);
        }
    }

    /// Background compilation, from the renderer's first frame on, of what a first shadowed
    /// light needs: the caster pipeline of a default `ShadowSettings`' bias, the tile clear and
    /// the moment passes (every adapter: small pipelines); and from the first frame whose
    /// scene has `Volume` or `Planar` lights, their mask writers' pipelines.
    pub fn warm(&self, ctx: &FrameCtx) {
        self.moments.warm(ctx);
        self.masks.warm(ctx);
        let s = crate::shadow::ShadowSettings::default();
        let key = bias_key(s.bias.for_technique(&s.technique));
        self.caster_cache
            .warm_once(ctx, [key], |key| self.caster_build(ctx, key));
        let device = ctx.device.clone();
        self.clear_cache.warm_once(ctx, [()], |()| {
            let device = device.clone();
            move || Self::clear_build(&device)
        });
    }

    /// The tile-clear pipeline (compiled by the renderer's compiler, warmed by
    /// [`ShadowStage::warm`]).
    pub(super) fn clear_pipeline(&self, ctx: &FrameCtx) -> Option<wgpu::RenderPipeline> {
        let device = ctx.device.clone();
        self.clear_cache
            .pipeline(ctx, (), move || Self::clear_build(&device))
    }

    pub(super) fn clear_build(device: &wgpu::Device) -> wgpu::RenderPipeline {
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("shadow tile clear"),
            source: pass_source().wgpu_source(),
        });
        let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("shadow tile clear"),
            bind_group_layouts: &[],
            immediate_size: 0,
        });
        device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some("shadow tile clear"),
            layout: Some(&layout),
            vertex: wgpu::VertexState {
                module: &module,
                entry_point: Some("vs_clear"),
                compilation_options: Default::default(),
                buffers: &[],
            },
            primitive: Default::default(),
            depth_stencil: Some(wgpu::DepthStencilState {
                format: ATLAS_FORMAT,
                depth_write_enabled: Some(true),
                depth_compare: Some(wgpu::CompareFunction::Always),
                stencil: Default::default(),
                bias: Default::default(),
            }),
            multisample: Default::default(),
            fragment: None,
            multiview_mask: None,
            cache: None,
        })
    }
}

/// Pipeline cache key of a bias: (integer constant, slope bits).
pub(super) fn bias_key(b: ShadowBias) -> (i32, u32) {
    (b.constant.round() as i32, b.slope_scaled.to_bits())
}
