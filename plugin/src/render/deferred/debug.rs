//! The G-buffer debug views of the deferred modes (`DebugView::Depth`, `Normal`, `BaseColor`,
//! `MetallicRoughness`): one full-screen pass after the mode's passes overwrites the HDR target
//! with the channel (`gbuffer_debug.wgsl`).
//!
//! Consumes the mode's G-buffer bind group (Deferred's layout: base, normal, depth; or, with
//! `thin`, DeferredLighting's: thin G-buffer, depth); produces the channel in HDR. The
//! pipelines compile through the renderer's compiler: in `Compilation::Background` the frames
//! while a view's pipeline compiles show the lit image (the pass is skipped, one stand-in
//! counted), never a stalled frame.

use crate::render::frame::FrameCtx;
use crate::render::mode::DebugView;
use crate::render::pipeline_cache::Compilation;
use crate::render::pipeline_variants::Variants;
use crate::render::shaders::{ShaderDefs, ShaderSpec};
use crate::render::stages;
use crate::render::targets::HDR_FORMAT;

pub const SOURCE: &str = include_str!("gbuffer_debug.wgsl");

/// The WGSL of `view` (`thin`: DeferredLighting's thin G-buffer); `None` for views without a
/// G-buffer channel.
pub fn source(view: DebugView, thin: bool) -> Option<ShaderSpec> {
    let feature = feature(view, thin)?;
    Some(super::volumes::compose(
        SOURCE,
        feature.with_if(ShaderDefs::THIN, thin),
    ))
}

/// The def of `view`'s channel, `None` for views without one.
fn feature(view: DebugView, thin: bool) -> Option<ShaderDefs> {
    Some(match view {
        DebugView::Depth => ShaderDefs::DEBUG_DEPTH,
        DebugView::Normal => ShaderDefs::DEBUG_NORMAL,
        DebugView::BaseColor if !thin => ShaderDefs::DEBUG_BASE_COLOR,
        DebugView::MetallicRoughness => ShaderDefs::DEBUG_METALLIC_ROUGHNESS,
        _ => return None,
    })
}

/// Pipelines by view, compiled on first use (off the frame in `Background`).
pub struct GBufferDebug {
    pipelines: Variants<DebugView, wgpu::RenderPipeline>,
    /// This frame's pipeline ([`GBufferDebug::select`]; `None`: no G-buffer debug view, or
    /// its pipeline is compiling or failed to compile).
    chosen: Option<wgpu::RenderPipeline>,
}

impl Default for GBufferDebug {
    fn default() -> Self {
        Self {
            pipelines: Variants::exact("gbuffer debug"),
            chosen: None,
        }
    }
}

impl GBufferDebug {
    /// The mode's `select`: the pipeline of the frame's debug view when it is a G-buffer
    /// channel and ready (requested otherwise: the frame shows the lit image, one stand-in
    /// counted in `Background`). `layout`: the mode's G-buffer bind group layout.
    pub fn select(&mut self, ctx: &mut FrameCtx, layout: &wgpu::BindGroupLayout, thin: bool) {
        self.chosen = None;
        let view = ctx.debug_view;
        if feature(view, thin).is_none() {
            return;
        }
        let (device, layout) = (ctx.device.clone(), layout.clone());
        let build = move || {
            stages::fullscreen_pipeline(
                &device,
                &format!("gbuffer debug {view}"),
                source(view, thin).expect("a view with a channel"),
                &[Some(&layout)],
                &[Some(HDR_FORMAT.into())],
            )
        };
        self.chosen = self.pipelines.if_ready(ctx, view, build);
        if self.chosen.is_none() {
            // Compiling (the lit image stays this frame) or failed to compile (reported).
            ctx.report.fallback_pipelines +=
                u32::from(ctx.pipelines.compilation() == Compilation::Background);
        }
    }

    /// Records `gbuffer debug` with what [`GBufferDebug::select`] chose (nothing without it).
    /// `group`: the mode's G-buffer bind group.
    pub fn record(
        &mut self,
        ctx: &mut FrameCtx,
        encoder: &mut wgpu::CommandEncoder,
        group: &wgpu::BindGroup,
    ) {
        if let Some(pipeline) = self.chosen.take() {
            stages::record_fullscreen_to_hdr(ctx, encoder, "gbuffer debug", &pipeline, group, true);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_gbuffer_debug_permutation_validates() {
        for view in DebugView::ALL {
            for thin in [false, true] {
                let Some(src) = source(view, thin) else {
                    assert!(matches!(
                        (view, thin),
                        (DebugView::None, _)
                            | (DebugView::TileLightCount, _)
                            | (DebugView::ClusterLightCount, _)
                            | (DebugView::BaseColor, true)
                    ));
                    continue;
                };
                crate::render::deferred::tests::validate(&format!("{view} thin={thin}"), &src);
            }
        }
    }
}
