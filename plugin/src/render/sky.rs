//! The sky pass: draws the environment light's radiance as the background, in every mode.
//!
//! Consumes the frame bind group (view, environment bindings 6 and 10–12), the HDR target and
//! the frame's depth (the multisampled ones with MSAA); produces the sky's exposed radiance in
//! the pixels (samples) where no opaque surface was drawn: the far plane, depth 0 in reverse Z.
//! Each mode records it after its opaque passes and before its transparent pass
//! ([`record_sky`]), so transparent surfaces blend over the sky as over any surface. Frames
//! without an environment, and debug views, draw no sky (the background stays black).

use crate::render::frame::FrameCtx;
use crate::render::pass::{self, RenderPassSpec, Timing};
use crate::render::pipeline_cache::Compilation;
use crate::render::pipeline_variants::Variants;
use crate::render::shaders::{ShaderDefs, ShaderSpec};
use crate::render::{shaders, stages, targets};

/// The sky's WGSL (features SHAPING_ANY + ENVIRONMENT).
pub fn source() -> ShaderSpec {
    shaders::compose(
        shaders::SKY,
        ShaderDefs::SHAPING_ANY | ShaderDefs::ENVIRONMENT,
    )
}

/// Sky pipelines by MSAA sample count, compiled by the renderer's compiler: warmed for the
/// frame's sample count from the renderer's first frame on, on every adapter (one small
/// pipeline; [`SkyPass::warm`]), so the frame an environment first appears on finds it ready.
/// In `Compilation::Background` a frame never waits for it: until it is ready the frame draws
/// no sky (the background stays black, one stand-in counted).
pub struct SkyPass {
    pipelines: Variants<u32, wgpu::RenderPipeline>,
    /// Sample counts whose pipeline has been drawn once (for real or by [`SkyPass::warm_draw`]).
    drawn: Vec<u32>,
}

impl Default for SkyPass {
    fn default() -> Self {
        Self {
            pipelines: Variants::exact("sky").warm_on_cpu(),
            drawn: Vec::new(),
        }
    }
}

impl SkyPass {
    fn build_of(
        ctx: &FrameCtx,
        samples: u32,
    ) -> impl FnOnce() -> wgpu::RenderPipeline + Send + 'static {
        let (device, frame) = (ctx.device.clone(), ctx.layouts.frame.clone());
        move || build(&device, &frame, samples)
    }

    /// The sky pipeline for `samples`, `None` while it compiles in the background (requested
    /// here; the frame draws no sky and counts one stand-in) or when it failed to compile.
    pub fn pipeline(&self, ctx: &mut FrameCtx, samples: u32) -> Option<wgpu::RenderPipeline> {
        let pipeline = self
            .pipelines
            .if_ready(ctx, samples, Self::build_of(ctx, samples));
        if pipeline.is_none() && ctx.pipelines.compilation() == Compilation::Background {
            ctx.report.fallback_pipelines += 1;
        }
        pipeline
    }

    /// Where the driver compiles on a pipeline's first draw (`PipelineCompiler::
    /// first_draw_compiles`, a CPU adapter) and the frame draws no sky: once the warmed
    /// pipeline is ready, draws it into a 1×1 scratch target (pass `sky warm draw`, untimed),
    /// so the frame an environment first appears on does not pay that compile. `drew_sky`:
    /// this frame draws the sky itself.
    pub fn warm_draw(
        &mut self,
        ctx: &mut FrameCtx,
        encoder: &mut wgpu::CommandEncoder,
        drew_sky: bool,
    ) {
        let samples = ctx.msaa_samples;
        if self.drawn.contains(&samples) {
            return;
        }
        if drew_sky && ctx.sky.is_some() {
            self.drawn.push(samples);
            return;
        }
        if drew_sky
            || !ctx.pipelines.first_draw_compiles()
            || ctx.pipelines.compilation() != Compilation::Background
        {
            return;
        }
        let Some(pipeline) = self
            .pipelines
            .if_ready(ctx, samples, Self::build_of(ctx, samples))
        else {
            return;
        };
        self.drawn.push(samples);
        let scratch = |label, format| targets::scratch_target(ctx.device, label, format, samples);
        let hdr = scratch("antumbra sky warm-draw colour", targets::HDR_FORMAT);
        let depth = scratch("antumbra sky warm-draw depth", targets::DEPTH_FORMAT);
        let color = [Some(wgpu::RenderPassColorAttachment {
            view: &hdr,
            depth_slice: None,
            resolve_target: None,
            ops: wgpu::Operations {
                load: wgpu::LoadOp::Clear(wgpu::Color::BLACK),
                store: wgpu::StoreOp::Discard,
            },
        })];
        let depth = targets::discarded_depth(&depth);
        let spec = RenderPassSpec::new("sky warm draw", &color, Some(depth)).timing(Timing::Off);
        pass::render(ctx, encoder, spec, |pass, ctx| {
            pass.set_pipeline(&pipeline);
            pass.set_bind_group(0, ctx.frame_group, &[]);
            pass.draw(0..3, 0..1);
            1
        });
    }

    /// Requests the frame's sample count in the background, once.
    pub fn warm(&self, ctx: &FrameCtx) {
        let samples = ctx.msaa_samples;
        self.pipelines
            .warm_once(ctx, [samples], |s| Self::build_of(ctx, s));
    }
}

fn build(
    device: &wgpu::Device,
    frame_layout: &wgpu::BindGroupLayout,
    samples: u32,
) -> wgpu::RenderPipeline {
    let label = "antumbra sky";
    let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some(label),
        source: source().wgpu_source(),
    });
    let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
        label: Some(label),
        bind_group_layouts: &[Some(frame_layout)],
        immediate_size: 0,
    });
    device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
        label: Some(label),
        layout: Some(&layout),
        vertex: wgpu::VertexState {
            module: &module,
            entry_point: Some("vs_fullscreen"),
            compilation_options: Default::default(),
            buffers: &[],
        },
        primitive: Default::default(),
        // Passes only where the stored depth is still the cleared far plane (0).
        depth_stencil: Some(stages::depth_state(
            false,
            wgpu::CompareFunction::GreaterEqual,
        )),
        multisample: wgpu::MultisampleState {
            count: samples,
            ..Default::default()
        },
        fragment: Some(wgpu::FragmentState {
            module: &module,
            entry_point: Some("fs_main"),
            compilation_options: Default::default(),
            targets: &[Some(wgpu::ColorTargetState {
                format: targets::HDR_FORMAT,
                blend: None,
                write_mask: wgpu::ColorWrites::ALL,
            })],
        }),
        multiview_mask: None,
        cache: None,
    })
}

/// Records the `sky` pass when the frame has one (`FrameCtx::sky`): HDR and depth loaded.
pub fn record_sky(ctx: &mut FrameCtx, encoder: &mut wgpu::CommandEncoder) {
    let Some(pipeline) = ctx.sky.clone() else {
        return;
    };
    let color = [Some(stages::hdr_attachment(ctx, false))];
    let spec = RenderPassSpec::new("sky", &color, Some(stages::depth_read_only(ctx)));
    pass::render(ctx, encoder, spec, |pass, ctx| {
        pass.set_pipeline(&pipeline);
        pass.set_bind_group(0, ctx.frame_group, &[]);
        pass.draw(0..3, 0..1);
        1
    });
}

#[cfg(test)]
mod tests {
    #[test]
    fn sky_shader_validates() {
        crate::render::tests::validate("sky", &super::source());
    }
}
