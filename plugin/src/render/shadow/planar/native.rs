//! Native planar shadows: the `PlanarMode::Correct` lights of a forward multi-pass or deferred
//! frame are shadowed by the stencil test of their own light draws instead of through the
//! screen-space mask (issue 17: "natively (stencil) in forward-multi-pass and in deferred's
//! light volumes").
//!
//! Consumes what [`super::PlanarMaskWriter::write`] prepared for the frame: its depth-stencil
//! target holding the scene's opaque depth from the `planar depth` pre-pass, the pipelines,
//! the projections' uniforms, and per light its (receiver draw, projection) pairs; produces,
//! on the mode's request ([`NativePlanar::record_stencil`], pass `planar stencil`), that
//! light's shadow in the stencil, **encoded like the volumes' counts: 0 lit, not 0 shadowed**:
//!
//! 1. stencil cleared to 0; each receiver drawn depth-`Equal` writing its id `r + 1` (1..=127);
//! 2. per receiver, every caster but itself projected by `S` with stencil `Equal id`, op
//!    `Invert` under write mask 0x80: the pixel becomes `id | 0x80`, which no longer equals
//!    the id, so **each receiver pixel is marked once** however many projected triangles
//!    overlap (no double darkening), and only the receiver's own visible pixels are marked;
//! 3. each receiver drawn again depth-`Equal`, op `Zero` under write mask 0x7f: the ids go,
//!    leaving 0 (lit, or not a receiver) or 0x80 (in a receiver's shadow).
//!
//! The mode then draws the light with the same stencil-testing pipelines as a native volume
//! light (`volume::native::NativeVolumes::light_depth_stencil` / `stencil_tested`: stencil
//! `Equal 0`), attaching [`NativePlanar::attachment`]: both stages' targets have one format
//! (`volume::gpu::depth_stencil_format`).
//!
//! Invariants: the lights' mask layers are not written (they stay 1); the `Cheap` lights keep
//! the mask path (their darkening is a blend, not a test). More than 127 receivers take
//! several marking rounds in the one pass, the stencil cleared only before the first: a
//! pixel has one visible receiver, so a later round's receivers find their pixels at 0.

use super::draw_one;
use super::pipelines::{Pipelines, SHADOW_BIT};
use crate::render::frame::FrameCtx;
use crate::render::pass::{self, RenderPassSpec};

/// Receiver ids per marking round: the seven bits below [`SHADOW_BIT`].
const IDS: usize = (SHADOW_BIT - 1) as usize;

/// One natively shadowed planar light.
pub struct NativePlanarLight {
    /// Index into the frame's packed lights (the multi-pass pairs' light index).
    pub frame_light: u32,
    /// The light's mask layer (left at 1): the marking pipelines' colour target.
    pub(super) layer: wgpu::TextureView,
    /// (receiver draw, projection entry) per receiver.
    pub(super) pairs: Vec<(u32, usize)>,
}

/// The frame's native planar lights and what their stencil passes draw (cheap clones).
pub struct NativePlanar {
    pub(super) pipelines: Pipelines,
    /// The writer's depth-stencil target (the scene's depth, the stencil per light).
    pub(super) depth: wgpu::TextureView,
    /// The projections' bind group (group 1, dynamic offset `entry × stride`).
    pub(super) group: wgpu::BindGroup,
    pub(super) stride: u64,
    pub lights: Vec<NativePlanarLight>,
}

impl NativePlanar {
    /// Whether the frame light `light` is shadowed natively this frame.
    pub fn has(&self, light: u32) -> bool {
        self.lights.iter().any(|l| l.frame_light == light)
    }

    /// The depth-stencil attachment of a light pass after [`Self::record_stencil`]: depth and
    /// stencil loaded, nothing written.
    pub fn attachment(&self) -> wgpu::RenderPassDepthStencilAttachment<'_> {
        wgpu::RenderPassDepthStencilAttachment {
            view: &self.depth,
            depth_ops: Some(wgpu::Operations {
                load: wgpu::LoadOp::Load,
                store: wgpu::StoreOp::Store,
            }),
            stencil_ops: Some(wgpu::Operations {
                load: wgpu::LoadOp::Load,
                store: wgpu::StoreOp::Store,
            }),
        }
    }

    /// `planar stencil` for native light `i` (steps 1–3 of the module docs), the stencil kept
    /// for the light's pass.
    pub fn record_stencil(&self, ctx: &mut FrameCtx, encoder: &mut wgpu::CommandEncoder, i: usize) {
        let (Some(light), Some(shadows)) = (self.lights.get(i), ctx.input.shadows) else {
            return;
        };
        let casters = &shadows.planar.casters;
        let color = [Some(pass::color(&light.layer, None))];
        let depth = wgpu::RenderPassDepthStencilAttachment {
            view: &self.depth,
            depth_ops: Some(wgpu::Operations {
                load: wgpu::LoadOp::Load,
                store: wgpu::StoreOp::Store,
            }),
            stencil_ops: Some(wgpu::Operations {
                load: wgpu::LoadOp::Clear(0),
                store: wgpu::StoreOp::Store,
            }),
        };
        let spec = RenderPassSpec::new("planar stencil", &color, Some(depth));
        let (p, group, stride) = (&self.pipelines, &self.group, self.stride);
        pass::render(ctx, encoder, spec, |pass, ctx| {
            pass.set_bind_group(0, ctx.frame_group, &[]);
            let offset = |e: usize| [(e as u64 * stride) as u32];
            let mut calls = 0;
            for round in light.pairs.chunks(IDS) {
                let ids = || {
                    round
                        .iter()
                        .enumerate()
                        .map(|(id, &pair)| (id as u32 + 1, pair))
                };
                pass.set_pipeline(&p.mark);
                for (id, (receiver, e)) in ids() {
                    pass.set_bind_group(1, group, &offset(e));
                    pass.set_stencil_reference(id);
                    calls += draw_one(pass, ctx, receiver);
                }
                pass.set_pipeline(&p.native_caster);
                for (id, (receiver, e)) in ids() {
                    pass.set_bind_group(1, group, &offset(e));
                    pass.set_stencil_reference(id);
                    for &c in casters.iter().filter(|&&c| c != receiver) {
                        calls += draw_one(pass, ctx, c);
                    }
                }
                pass.set_pipeline(&p.unmark);
                for (_, (receiver, e)) in ids() {
                    pass.set_bind_group(1, group, &offset(e));
                    calls += draw_one(pass, ctx, receiver);
                }
            }
            calls
        });
    }
}

impl crate::render::Renderer {
    /// How many `PlanarMode::Correct` lights the last frame shadowed natively (0 in a
    /// mask-path frame; `Renderer::set_native_stencil`).
    pub fn native_planar_lights(&self) -> u32 {
        let planar = self.shadow.masks.planar.native();
        planar.map_or(0, |n| n.lights.len() as u32)
    }
}
