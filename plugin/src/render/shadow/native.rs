//! The frame's natively stencil-shadowed lights, both stencil families together: `Volume`
//! lights (`volume::native`) and `PlanarMode::Correct` lights (`planar::native`), for the
//! modes that shadow them by the stencil test of their own light draws (forward multi-pass
//! at 1×, deferred's light volumes).
//!
//! Consumes the two stages' native lists after the shadow stage recorded; produces, per
//! native frame light, its stencil pass on request ([`NativeStencil::record_stencil`]) and
//! the depth-stencil attachment its light pass then loads. Invariant: both stages encode
//! "lit" as stencil 0 in a target of one format (`volume::gpu::depth_stencil_format`), so
//! one stencil-testing light pipeline per draw serves both; a light is in at most one list
//! (one technique per light).

use super::planar::NativePlanar;
use super::volume::native::NativeVolumes;
use crate::render::frame::FrameCtx;

/// The frame's native lights (cheap: two optional references).
#[derive(Clone, Copy, Default)]
pub struct NativeStencil<'a> {
    pub volumes: Option<&'a NativeVolumes>,
    pub planar: Option<&'a NativePlanar>,
}

impl<'a> NativeStencil<'a> {
    /// The native frame lights: volumes first, then planar, each in its stage's order.
    pub fn lights(&self) -> impl Iterator<Item = u32> + 'a {
        let volumes = self.volumes.into_iter().flat_map(|n| &n.lights);
        let planar = self.planar.into_iter().flat_map(|n| &n.lights);
        volumes
            .map(|l| l.frame_light)
            .chain(planar.map(|l| l.frame_light))
    }

    /// Whether the frame has a native light.
    pub fn any(&self) -> bool {
        self.lights().next().is_some()
    }

    /// Whether the frame light `light` is shadowed natively this frame.
    pub fn has(&self, light: u32) -> bool {
        self.volumes.is_some_and(|n| n.has(light)) || self.planar.is_some_and(|n| n.has(light))
    }

    /// Records native frame light `light`'s stencil pass; returns the depth-stencil attachment
    /// its light pass loads (`None`: not a native light, nothing recorded).
    pub fn record_stencil(
        &self,
        ctx: &mut FrameCtx,
        encoder: &mut wgpu::CommandEncoder,
        light: u32,
    ) -> Option<wgpu::RenderPassDepthStencilAttachment<'a>> {
        if let Some(v) = self.volumes
            && let Some(i) = v.lights.iter().position(|l| l.frame_light == light)
        {
            v.record_stencil(ctx, encoder, i);
            return Some(v.attachment());
        }
        let p = self.planar?;
        let i = p.lights.iter().position(|l| l.frame_light == light)?;
        p.record_stencil(ctx, encoder, i);
        Some(p.attachment())
    }
}

impl super::ShadowStage {
    /// This frame's native lights (both stages; empty in a mask-path frame).
    pub fn native(&self) -> NativeStencil<'_> {
        NativeStencil {
            volumes: self.masks.volumes.native(),
            planar: self.masks.planar.native(),
        }
    }
}
