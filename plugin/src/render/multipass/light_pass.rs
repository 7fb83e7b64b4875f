//! The multi-pass light draws: one additive draw per (draw, light) pair, and the natively
//! stencil-shadowed `Volume` and planar `Correct` lights' passes (`render::shadow::native`).
//!
//! Consumes the mode's pairs (accumulator-major, then draw, then light), the chosen light
//! pipelines per accumulator (plain and textured; with `light_stencil` the depth-stencil
//! variants for the stencil stages' targets), and the frame's `NativeStencil`; produces the
//! `lights` pass (every pair whose light is not native) and per native light its stencil pass
//! (`shadow volume stencil` or `planar stencil`) then a `lights stencil` pass drawing that
//! light's pairs where its stencil is 0. Invariant: every pair is drawn exactly once, so the
//! image equals the mask path's wherever the two visibilities agree (tests/shadows/native.rs,
//! tests/shadows/native_planar.rs).

use super::Pipelines;
use crate::render::frame::FrameCtx;
use crate::render::pass::{self, RenderPassSpec};

/// Which pipelines of a set a pass draws with.
#[derive(Clone, Copy, PartialEq, Eq)]
pub(super) enum Kind {
    Light,
    LightStencil,
}

fn set(p: &Pipelines, kind: Kind) -> &[wgpu::RenderPipeline] {
    match kind {
        Kind::Light => &p.light,
        Kind::LightStencil => &p.light_stencil,
    }
}

/// Draws the pairs whose light `keep` accepts with the `kind` pipelines (the bind groups are
/// set); returns the draw calls.
pub(super) fn draw_pairs(
    pass: &mut wgpu::RenderPass<'_>,
    ctx: &FrameCtx,
    pairs: &[[u32; 2]],
    (plain, textured): (&Pipelines, Option<&Pipelines>),
    kind: Kind,
    keep: &dyn Fn(u32) -> bool,
) -> u32 {
    let slots = plain.light.len().max(1);
    let mut calls = 0;
    // (accumulator, textured) of the bound pipeline; draw of the bound buffers.
    let (mut bound_pipeline, mut bound_draw) = (None, None);
    for (k, &[draw, light]) in pairs.iter().enumerate() {
        if !keep(light) {
            continue;
        }
        let Some(item) = ctx
            .input
            .draws
            .items
            .get(draw as usize)
            .filter(|i| !i.blend)
        else {
            continue;
        };
        let Some(mesh) = ctx.assets.uploaded_mesh(item.mesh) else {
            continue;
        };
        let texture = textured.and(ctx.assets.uploaded_material(item.mesh, item.textures));
        let slot = light as usize % slots;
        let wanted = (slot, texture.is_some());
        if bound_pipeline != Some(wanted) {
            let pipelines = match textured {
                Some(t) if wanted.1 => set(t, kind),
                _ => set(plain, kind),
            };
            let Some(p) = pipelines.get(slot) else {
                continue;
            };
            pass.set_pipeline(p);
            bound_pipeline = Some(wanted);
        }
        if bound_draw != Some(draw) {
            if let Some(group) = texture {
                pass.set_bind_group(1, group, &[]);
            }
            pass.set_vertex_buffer(0, mesh.vertices.slice(..));
            pass.set_index_buffer(mesh.indices.slice(..), wgpu::IndexFormat::Uint32);
            bound_draw = Some(draw);
        }
        pass.draw_indexed(0..mesh.index_count, 0, k as u32..k as u32 + 1);
        calls += 1;
    }
    calls
}

/// Per native light: its stencil pass, then its pairs into `attachments` (loaded) tested
/// against that stencil. `bind` sets the mode's bind groups.
pub(super) fn record_native(
    ctx: &mut FrameCtx,
    encoder: &mut wgpu::CommandEncoder,
    attachments: &[Option<wgpu::RenderPassColorAttachment<'_>>],
    pairs: &[[u32; 2]],
    sets: (&Pipelines, Option<&Pipelines>),
    bind: &dyn Fn(&mut wgpu::RenderPass<'_>, &FrameCtx),
) {
    let native = ctx.native;
    for frame_light in native.lights() {
        let Some(stencil) = native.record_stencil(ctx, encoder, frame_light) else {
            continue;
        };
        let spec = RenderPassSpec::new("lights stencil", attachments, Some(stencil));
        // Not scissored: outside the light's reach its stencil is 0 (cleared whole), lit as
        // in the mask path.
        pass::render(ctx, encoder, spec, |pass, ctx| {
            bind(pass, ctx);
            pass.set_stencil_reference(0);
            draw_pairs(pass, ctx, pairs, sets, Kind::LightStencil, &|l| {
                l == frame_light
            })
        });
    }
}
