//! The shadow pass's warm draw: where the driver compiles a pipeline's rasterizer code on its
//! first draw (`pipeline_fallback::first_draw_compiles`, a CPU adapter: lavapipe), the caster
//! pipeline of a default `ShadowSettings`' bias and the tile clear, both warmed at load
//! (`ShadowStage::warm`), are drawn once into a 1×1 scratch depth target (pass `shadow warm
//! draw`, untimed) as soon as both are ready, so the frame that first renders a new light's
//! views does not pay that compile (measured: `docs/pipeline-compilation.md`, session 12).
//!
//! Consumes the frame bind group (group 0: the caster shader reads `draws[0]`) and the prepared
//! draws (the first one's matrix, to place the triangle over the scratch texel); produces
//! nothing anyone reads (the scratch target is discarded). The caster pipeline's group 1 is a
//! scratch pass-view group (one 256-byte slot), since the stage's own exists only once a light
//! is shadowed. Invariant: at most one warm draw per stage, and none once the `shadows` pass
//! drew its casters for real; a GPU adapter (compiles at pipeline creation) and
//! `Compilation::Synchronous` renderers never do it.

use super::resources::{bias_key, buffer};
use super::{ATLAS_FORMAT, PASS_SLOT, ShadowStage};
use crate::render::frame::FrameCtx;
use crate::render::gpu_types::GpuShadowPassView;
use crate::render::pass::{self, RenderPassSpec, Timing};
use crate::render::pipeline_cache::Compilation;
use crate::render::targets;
use glam::{Mat4, Vec4};

/// The scratch triangle's local positions (the standard vertex layout, only `position` read).
const LOCAL: [[f32; 3]; 3] = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];

/// The pass view matrix that puts `LOCAL`'s triangle, drawn with `world_from_local`, over the
/// whole 1×1 target at depth 0.5 (so the draw writes its texel: the full depth path runs).
/// Identity when `world_from_local` is singular (the draw then covers whatever it covers).
pub(super) fn covering_clip(world_from_local: Mat4) -> Mat4 {
    // Columns: LOCAL's three points and a fourth off their plane, in world space.
    let local = Mat4::from_cols(
        Vec4::new(0.0, 0.0, 0.0, 1.0),
        Vec4::new(1.0, 0.0, 0.0, 1.0),
        Vec4::new(0.0, 1.0, 0.0, 1.0),
        Vec4::new(0.0, 0.0, 1.0, 1.0),
    );
    let world = world_from_local * local;
    // Where they land: a triangle covering clip space, and any point for the fourth.
    let clip = Mat4::from_cols(
        Vec4::new(-1.0, -1.0, 0.5, 1.0),
        Vec4::new(3.0, -1.0, 0.5, 1.0),
        Vec4::new(-1.0, 3.0, 0.5, 1.0),
        Vec4::new(0.0, 0.0, 0.5, 1.0),
    );
    let det = world.determinant();
    if !det.is_finite() || det.abs() < 1e-12 {
        return Mat4::IDENTITY;
    }
    let m = clip * world.inverse();
    if m.is_finite() { m } else { Mat4::IDENTITY }
}

impl ShadowStage {
    /// Draws the warmed caster and tile-clear pipelines once into a scratch target, where the
    /// first draw compiles and both are ready (see the module docs). Called every frame after
    /// the shadow stage recorded; a no-op once done.
    pub fn warm_draw(&mut self, ctx: &mut FrameCtx, encoder: &mut wgpu::CommandEncoder) {
        if self.warm_drawn
            || !ctx.pipelines.first_draw_compiles()
            || ctx.pipelines.compilation() != Compilation::Background
        {
            return;
        }
        let s = crate::shadow::ShadowSettings::default();
        let key = bias_key(s.bias.for_technique(&s.technique));
        let build = self.caster_build(ctx, key);
        let Some(casters) = self.caster_cache.if_ready(ctx, key, build) else {
            return;
        };
        let device = ctx.device.clone();
        let Some(clear) = self
            .clear_cache
            .if_ready(ctx, (), move || Self::clear_build(&device))
        else {
            return;
        };
        self.warm_drawn = true;
        let device = ctx.device;
        let world_from_local = ctx.prepared.draws.first().map_or(Mat4::IDENTITY, |d| {
            Mat4::from_cols_array_2d(&d.world_from_local)
        });
        let view = GpuShadowPassView {
            clip_from_world: covering_clip(world_from_local).to_cols_array_2d(),
        };
        let views = buffer(
            device,
            "antumbra shadow warm-draw view",
            PASS_SLOT,
            wgpu::BufferUsages::UNIFORM,
        );
        ctx.queue.write_buffer(&views, 0, bytemuck::bytes_of(&view));
        let group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("antumbra shadow warm-draw view"),
            layout: &self.pass_layout,
            entries: &[wgpu::BindGroupEntry {
                binding: 0,
                resource: wgpu::BindingResource::Buffer(wgpu::BufferBinding {
                    buffer: &views,
                    offset: 0,
                    size: wgpu::BufferSize::new(std::mem::size_of::<GpuShadowPassView>() as u64),
                }),
            }],
        });
        let vertices: Vec<crate::render::gpu_types::GpuVertex> = LOCAL
            .iter()
            .map(|&position| crate::render::gpu_types::GpuVertex {
                position,
                normal: [0.0, 0.0, 1.0],
                uv: [0.0; 2],
            })
            .collect();
        let vertex_bytes: &[u8] = bytemuck::cast_slice(&vertices);
        let vertex_buffer = buffer(
            device,
            "antumbra shadow warm-draw vertices",
            vertex_bytes.len() as u64,
            wgpu::BufferUsages::VERTEX,
        );
        ctx.queue.write_buffer(&vertex_buffer, 0, vertex_bytes);
        let depth =
            targets::scratch_target(device, "antumbra shadow warm-draw depth", ATLAS_FORMAT, 1);
        let depth = targets::discarded_depth(&depth);
        let spec = RenderPassSpec::new("shadow warm draw", &[], Some(depth)).timing(Timing::Off);
        pass::render(ctx, encoder, spec, |pass, ctx| {
            pass.set_viewport(0.0, 0.0, 1.0, 1.0, 0.0, 1.0);
            pass.set_scissor_rect(0, 0, 1, 1);
            pass.set_pipeline(&clear);
            pass.draw(0..3, 0..1);
            pass.set_pipeline(&casters);
            pass.set_bind_group(0, ctx.frame_group, &[]);
            pass.set_bind_group(1, &group, &[0]);
            pass.set_vertex_buffer(0, vertex_buffer.slice(..));
            pass.draw(0..3, 0..1);
            2
        });
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::{Quat, Vec3};

    /// The triangle lands on the covering clip positions for any invertible draw matrix.
    #[test]
    fn the_warm_triangle_covers_the_scratch_texel() {
        let w = Mat4::from_scale_rotation_translation(
            Vec3::new(2.0, 0.5, 3.0),
            Quat::from_rotation_y(0.7),
            Vec3::new(10.0, -4.0, 2.5),
        );
        let m = covering_clip(w);
        let expect = [[-1.0, -1.0], [3.0, -1.0], [-1.0, 3.0]];
        for (p, e) in LOCAL.iter().zip(expect) {
            let c = m * w * Vec3::from(*p).extend(1.0);
            assert!((c.x / c.w - e[0]).abs() < 1e-4, "{c}");
            assert!((c.y / c.w - e[1]).abs() < 1e-4, "{c}");
            assert!((c.z / c.w - 0.5).abs() < 1e-4, "{c}");
        }
        assert_eq!(covering_clip(Mat4::ZERO), Mat4::IDENTITY);
    }
}
