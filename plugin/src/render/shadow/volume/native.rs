//! Native stencil shadow volumes: the `Volume` lights of a forward multi-pass frame are
//! shadowed by the stencil test of their own additive light draws instead of through the
//! screen-space mask (issue 17: "natively (stencil) in forward-multi-pass").
//!
//! Consumes what [`super::VolumeStage::write`] planned and extruded for the frame (the volume
//! vertices and draw arguments, its depth-stencil target holding the scene's opaque depth
//! from the standard depth pre-pass, the pipelines, per light its region slot and scissor);
//! produces, per light and on the mode's request ([`NativeVolumes::record_stencil`]), that
//! light's shadow-volume counts in the stage's stencil (cleared to 0 first, kept for the
//! mode's next pass). The mode then draws the light's pairs with a pipeline of its own whose
//! depth-stencil state is [`NativeVolumes::light_depth_stencil`]: depth `Equal` against the
//! same depth (the multi-pass vertex function and the pre-pass's compute the same `@invariant`
//! clip position), stencil `Equal 0` — lit exactly where the count is 0, where the mask path
//! writes V = 1.
//!
//! Deferred (`render::deferred`) does the same with its light volumes: per native light its
//! stencil, then that light's volume draw alone with a [`NativeVolumes::stencil_tested`]
//! variant of its kind's pipeline (the volumes' own depth test, stencil `Equal 0`).
//!
//! Invariants: chosen per frame (`FrameCtx::native_stencil`: forward multi-pass at 1× or
//! deferred, a `Volume` light, `Renderer::set_native_stencil` on; deferred turns it off in
//! `select` while its stencil-testing pipelines compile, so the mask path stands in); the
//! lights' mask layers are then not written (they stay 1, so the light shader multiplies
//! by one) and the scene pays for the stencil only while such a light exists (the stage's
//! depth-stencil exists only then, as for the mask path). MSAA frames and every other mode
//! take the mask path.

use super::choice::Scissor;
use super::gpu::Pipelines;
use crate::render::frame::FrameCtx;
use crate::render::pass::{self, RenderPassSpec};

/// One natively shadowed light.
pub struct NativeLight {
    /// Index into the frame's packed lights (the multi-pass pairs' light index).
    pub frame_light: u32,
    slot: u32,
    pub scissor: Scissor,
    /// The light's mask layer (left at 1): the volume pipelines' colour target.
    layer: wgpu::TextureView,
}

/// The frame's native volume lights and what their stencil passes draw (cheap clones).
pub struct NativeVolumes {
    pub(super) pipelines: Pipelines,
    pub(super) vertices: wgpu::Buffer,
    pub(super) args: wgpu::Buffer,
    /// The stage's depth-stencil target (the scene's depth, the stencil per light).
    pub(super) depth: wgpu::TextureView,
    pub(super) format: wgpu::TextureFormat,
    pub lights: Vec<NativeLight>,
}

impl NativeLight {
    pub(super) fn new(
        frame_light: u32,
        slot: u32,
        scissor: Scissor,
        layer: wgpu::TextureView,
    ) -> Self {
        Self {
            frame_light,
            slot,
            scissor,
            layer,
        }
    }
}

impl NativeVolumes {
    /// Whether the frame light `light` is shadowed natively this frame.
    pub fn has(&self, light: u32) -> bool {
        self.lights.iter().any(|l| l.frame_light == light)
    }

    /// The format of the depth-stencil the light passes attach ([`Self::attachment`]).
    pub fn format(&self) -> wgpu::TextureFormat {
        self.format
    }

    /// The light draws' depth-stencil state: depth `Equal` (no write) against the pre-pass
    /// depth, stencil `Equal` to the reference 0 (no write): lit where no volume counts.
    pub fn light_depth_stencil(format: wgpu::TextureFormat) -> wgpu::DepthStencilState {
        Self::stencil_tested(format, wgpu::CompareFunction::Equal)
    }

    /// A light draw's depth-stencil state with depth test `depth` (no write) against the
    /// stage's pre-pass depth and stencil `Equal` to the reference 0 (no write): deferred's
    /// light volumes keep their own depth test (`LessEqual` on back faces, `Less` for the
    /// full-screen triangle), which needs no bit-exact depth.
    pub fn stencil_tested(
        format: wgpu::TextureFormat,
        depth: wgpu::CompareFunction,
    ) -> wgpu::DepthStencilState {
        let face = wgpu::StencilFaceState {
            compare: wgpu::CompareFunction::Equal,
            fail_op: wgpu::StencilOperation::Keep,
            depth_fail_op: wgpu::StencilOperation::Keep,
            pass_op: wgpu::StencilOperation::Keep,
        };
        wgpu::DepthStencilState {
            format,
            depth_write_enabled: Some(false),
            depth_compare: Some(depth),
            stencil: wgpu::StencilState {
                front: face,
                back: face,
                read_mask: 0xff,
                write_mask: 0,
            },
            bias: Default::default(),
        }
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

    /// `shadow volume stencil` for native light `i`: the stencil cleared to 0, scissored to
    /// the light's reach, its z-pass then z-fail volumes counted two-sided (the mask path's
    /// pass without its final mask write), the stencil kept for the light's pass.
    pub fn record_stencil(&self, ctx: &mut FrameCtx, encoder: &mut wgpu::CommandEncoder, i: usize) {
        let Some(light) = self.lights.get(i) else {
            return;
        };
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
        let spec = RenderPassSpec::new("shadow volume stencil", &color, Some(depth));
        let (s, slot) = (light.scissor, light.slot as u64);
        pass::render(ctx, encoder, spec, |pass, _| {
            pass.set_scissor_rect(s.x, s.y, s.width, s.height);
            pass.set_vertex_buffer(0, self.vertices.slice(..));
            pass.set_pipeline(&self.pipelines.zpass);
            pass.draw_indirect(&self.args, (2 * slot) * 16);
            pass.set_pipeline(&self.pipelines.zfail);
            pass.draw_indirect(&self.args, (2 * slot + 1) * 16);
            2
        });
    }
}

impl super::VolumeStage {
    /// This frame's natively shadowed lights, if the frame is a native one.
    pub fn native(&self) -> Option<&NativeVolumes> {
        self.native.as_ref()
    }

    /// Whether a forward multi-pass or deferred frame may shadow its volume lights natively.
    pub fn native_allowed(&self) -> bool {
        self.native_allowed
    }

    pub(crate) fn set_native_allowed(&mut self, on: bool) {
        self.native_allowed = on;
    }
}

impl crate::render::Renderer {
    /// Whether forward multi-pass and deferred shadow `Volume` lights natively — each light's
    /// additive draws stencil-tested against its volumes' counts (default) — or through the
    /// screen-space mask like every other mode (`volume::native`; tests compare the two).
    pub fn set_native_stencil(&mut self, on: bool) {
        self.shadow.volume_stage_mut().set_native_allowed(on);
    }
}
