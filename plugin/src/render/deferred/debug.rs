//! The G-buffer debug views of the deferred modes (`DebugView::Depth`, `Normal`, `BaseColor`,
//! `MetallicRoughness`): one full-screen pass after the mode's passes overwrites the HDR target
//! with the channel (`gbuffer_debug.wgsl`).
//!
//! Consumes the mode's G-buffer bind group (Deferred's layout: base, normal, depth; or, with
//! `thin`, DeferredLighting's: thin G-buffer, depth); produces the channel in HDR.

use std::collections::HashMap;

use crate::render::frame::FrameCtx;
use crate::render::mode::DebugView;
use crate::render::shaders::{ShaderDefs, ShaderSpec};
use crate::render::stages;
use crate::render::targets::HDR_FORMAT;

pub const SOURCE: &str = include_str!("gbuffer_debug.wgsl");

/// The WGSL of `view` (`thin`: DeferredLighting's thin G-buffer); `None` for views without a
/// G-buffer channel.
pub fn source(view: DebugView, thin: bool) -> Option<ShaderSpec> {
    let feature = match view {
        DebugView::Depth => ShaderDefs::DEBUG_DEPTH,
        DebugView::Normal => ShaderDefs::DEBUG_NORMAL,
        DebugView::BaseColor if !thin => ShaderDefs::DEBUG_BASE_COLOR,
        DebugView::MetallicRoughness => ShaderDefs::DEBUG_METALLIC_ROUGHNESS,
        _ => return None,
    };
    Some(super::volumes::compose(
        SOURCE,
        feature.with_if(ShaderDefs::THIN, thin),
    ))
}

/// Pipelines by view, built on first use.
#[derive(Default)]
pub struct GBufferDebug {
    pipelines: HashMap<DebugView, wgpu::RenderPipeline>,
}

impl GBufferDebug {
    /// Records `gbuffer debug` when the frame's debug view is a G-buffer channel.
    pub fn record(
        &mut self,
        ctx: &mut FrameCtx,
        encoder: &mut wgpu::CommandEncoder,
        layout: &wgpu::BindGroupLayout,
        group: &wgpu::BindGroup,
        thin: bool,
    ) {
        let view = ctx.debug_view;
        let Some(source) = source(view, thin) else {
            return;
        };
        let device = ctx.device;
        let pipeline = self.pipelines.entry(view).or_insert_with(|| {
            stages::fullscreen_pipeline(
                device,
                &format!("gbuffer debug {view}"),
                source,
                &[Some(layout)],
                &[Some(HDR_FORMAT.into())],
            )
        });
        stages::record_fullscreen_to_hdr(ctx, encoder, "gbuffer debug", pipeline, group, true);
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
