//! Tonemapping: exposed HDR radiance → Khronos PBR Neutral → the game's display target.
//!
//! Consumes the HDR target; produces display colour in the target format. For `*Srgb` targets
//! the hardware encodes; for others the `SRGB_ENCODE` permutation applies the sRGB OETF.
//! Pipelines are cached per output format. A view draws into its viewport rectangle of the
//! target (`set_viewport`); the shader reads the view-sized HDR target at the fragment's
//! position minus the viewport's origin (binding 1).

use std::collections::HashMap;

use crate::render::pass::{self, RenderPassSpec};
use crate::render::shaders;
use crate::render::shaders::{ShaderDefs, ShaderSpec};

pub struct TonemapPass {
    layout: wgpu::BindGroupLayout,
    pipelines: HashMap<wgpu::TextureFormat, wgpu::RenderPipeline>,
}

/// The shader source for a target format.
pub fn source(srgb_encode: bool) -> ShaderSpec {
    shaders::compose(
        shaders::TONEMAP,
        ShaderDefs::empty().with_if(ShaderDefs::SRGB_ENCODE, srgb_encode),
    )
}

impl TonemapPass {
    pub fn new(device: &wgpu::Device) -> Self {
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("antumbra tonemap layout"),
            entries: &[
                wgpu::BindGroupLayoutEntry {
                    binding: 0,
                    visibility: wgpu::ShaderStages::FRAGMENT,
                    ty: wgpu::BindingType::Texture {
                        sample_type: wgpu::TextureSampleType::Float { filterable: false },
                        view_dimension: wgpu::TextureViewDimension::D2,
                        multisampled: false,
                    },
                    count: None,
                },
                wgpu::BindGroupLayoutEntry {
                    binding: 1,
                    visibility: wgpu::ShaderStages::FRAGMENT,
                    ty: wgpu::BindingType::Buffer {
                        ty: wgpu::BufferBindingType::Uniform,
                        has_dynamic_offset: false,
                        min_binding_size: wgpu::BufferSize::new(16),
                    },
                    count: None,
                },
            ],
        });
        Self {
            layout,
            pipelines: HashMap::new(),
        }
    }

    /// The bind group reading `hdr` for a viewport whose top-left corner is `origin`.
    pub fn bind_group(
        &self,
        device: &wgpu::Device,
        hdr: &wgpu::TextureView,
        origin: [u32; 2],
    ) -> wgpu::BindGroup {
        use wgpu::util::DeviceExt;
        let origin = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("antumbra tonemap viewport origin"),
            contents: bytemuck::cast_slice(&[origin[0], origin[1], 0, 0]),
            usage: wgpu::BufferUsages::UNIFORM,
        });
        device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("antumbra tonemap bind group"),
            layout: &self.layout,
            entries: &[
                wgpu::BindGroupEntry {
                    binding: 0,
                    resource: wgpu::BindingResource::TextureView(hdr),
                },
                wgpu::BindGroupEntry {
                    binding: 1,
                    resource: origin.as_entire_binding(),
                },
            ],
        })
    }

    pub fn pipeline(
        &mut self,
        device: &wgpu::Device,
        format: wgpu::TextureFormat,
    ) -> &wgpu::RenderPipeline {
        let layout = &self.layout;
        self.pipelines.entry(format).or_insert_with(|| {
            let label = format!("tonemap[{format:?}]");
            let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
                label: Some(&label),
                source: source(!format.is_srgb()).wgpu_source(),
            });
            let pl = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
                label: Some(&label),
                bind_group_layouts: &[Some(layout)],
                immediate_size: 0,
            });
            device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                label: Some(&label),
                layout: Some(&pl),
                vertex: wgpu::VertexState {
                    module: &module,
                    entry_point: Some("vs_main"),
                    compilation_options: Default::default(),
                    buffers: &[],
                },
                primitive: Default::default(),
                depth_stencil: None,
                multisample: Default::default(),
                fragment: Some(wgpu::FragmentState {
                    module: &module,
                    entry_point: Some("fs_main"),
                    compilation_options: Default::default(),
                    targets: &[Some(wgpu::ColorTargetState {
                        format,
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

impl TonemapPass {
    /// `tonemap`: the HDR target → `target` (a full-screen triangle).
    pub fn record(
        &mut self,
        ctx: &mut crate::render::frame::FrameCtx,
        encoder: &mut wgpu::CommandEncoder,
        target: &wgpu::TextureView,
        format: wgpu::TextureFormat,
        viewport: (crate::camera::ViewportRect, bool),
    ) {
        let (rect, clear) = viewport;
        let group = self.bind_group(ctx.device, &ctx.targets.hdr_view, [rect.x, rect.y]);
        let pipeline = self.pipeline(ctx.device, format).clone();
        // A later view on a shared target keeps what the earlier ones drew.
        let color = [Some(pass::color(
            target,
            clear.then_some(wgpu::Color::BLACK),
        ))];
        pass::render(
            ctx,
            encoder,
            RenderPassSpec::new("tonemap", &color, None),
            |pass, _| {
                let (x, y) = (rect.x as f32, rect.y as f32);
                let (w, h) = (rect.width as f32, rect.height as f32);
                pass.set_viewport(x, y, w, h, 0.0, 1.0);
                pass.set_scissor_rect(rect.x, rect.y, rect.width, rect.height);
                pass.set_pipeline(&pipeline);
                pass.set_bind_group(0, &group, &[]);
                pass.draw(0..3, 0..1);
                1
            },
        );
    }
}
