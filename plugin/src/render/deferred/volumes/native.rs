//! Deferred light volumes of natively stencil-shadowed `Volume` lights
//! (`render::shadow::volume::native`): such a light leaves its kind's instanced draw and is
//! drawn alone, after its own `shadow volume stencil` pass, with a stencil-testing variant of
//! its kind's pipeline.
//!
//! Consumes the frame's sorted lights, its shadowed lights' techniques and the volume stage's
//! `NativeVolumes`; produces the `VolumeKey`s with the `native` flag (built only for native
//! frames, through the background compiler) and the light pass as [`Step`]s ([`plan`]).
//! Invariants: a frame is native only when every pipeline its native lights need is ready —
//! otherwise `select_native` turns `FrameCtx::native_stencil` off before the shadow stage
//! records, so the volumes write the mask and the plain pipelines read it (the mask path
//! stands in; nothing is unshadowed meanwhile). Each light is drawn exactly once, and in the
//! order the mask path's instanced draws blend in (each kind's range split around the native
//! lights, a native light at its place in the draw that shades it), so the f16 sums round as
//! in the mask path: the images are identical (tests/shadows/native.rs).

use std::ops::Range;

use super::{LightVolumes, VolumeDraw};
use crate::light::LightKinds;
use crate::render::frame::FrameCtx;
use crate::render::gpu_types::{GpuLight, LIGHT_DIRECTIONAL, LIGHT_POINT};
use crate::render::shaders::ShaderDefs;

/// The draws a light of `kind` is drawn with (spots: the cone and the wide-spot sphere, each
/// vertex stage skipping the other's lights).
fn draws_of(kind: u32) -> &'static [VolumeDraw] {
    match kind {
        LIGHT_DIRECTIONAL => &[VolumeDraw::Directional],
        LIGHT_POINT => &[VolumeDraw::Point],
        _ => &[VolumeDraw::SpotCone, VolumeDraw::SpotSphere],
    }
}

impl LightVolumes {
    /// In a native frame (`FrameCtx::native_stencil`), the stencil-testing pipelines of the
    /// draws its `Volume` lights use, with the frame's `shadow` and `kinds`: requested (off
    /// the frame in `Compilation::Background`), and when one is not ready yet the frame is
    /// made a mask-path one (`ctx.native_stencil = false`). Call after `select`, before the
    /// shadow stage records.
    pub(crate) fn select_native(
        &mut self,
        ctx: &mut FrameCtx,
        shadow: ShaderDefs,
        kinds: LightKinds,
    ) {
        self.selected_native = Default::default();
        if !ctx.native_stencil {
            return;
        }
        let lights = &ctx.prepared.lights;
        let mut needed = [false; 5];
        for light in ctx.input.shadows.iter().flat_map(|s| &s.lights) {
            let Some(gpu) = lights.get(light.frame_light as usize) else {
                continue;
            };
            if light.technique.native_stencil() {
                for draw in draws_of(gpu.kind) {
                    needed[*draw as usize] = true;
                }
            }
        }
        let mut ready = true;
        for draw in VolumeDraw::ALL {
            if !needed[draw as usize] {
                continue;
            }
            let key = (draw, shadow, draw.shaping_of(kinds), true);
            let build = self.build(ctx.device, key);
            self.selected_native[draw as usize] = self.pipelines.if_ready(ctx, key, build);
            ready &= self.selected_native[draw as usize].is_some();
        }
        if !ready {
            self.selected_native = Default::default();
            ctx.native_stencil = false;
        }
    }

    /// Whether this frame draws native lights (`select_native` found every pipeline ready).
    pub(crate) fn has_native(&self) -> bool {
        self.selected_native.iter().any(Option::is_some)
    }

    /// Records `steps` (all [`Step::Batch`]) with the plain pipelines into the begun pass.
    pub(crate) fn draw_batches(&self, pass: &mut wgpu::RenderPass<'_>, steps: &[Step]) -> u32 {
        let mut calls = 0;
        for step in steps {
            if let Step::Batch(draw, instances) = step {
                // A pipeline that failed to compile (reported): that kind is not drawn.
                if let Some(pipeline) = self.selected[*draw as usize].as_ref() {
                    calls += self.draw_instances(pass, *draw, pipeline, instances.clone());
                }
            }
        }
        calls
    }

    /// Frame light `light`'s `draw` alone with its stencil-testing pipeline (the caller set
    /// the groups and began a pass whose depth-stencil is the volume stage's target after
    /// that light's stencil pass, reference 0). Returns the draw calls.
    pub(crate) fn draw_native(
        &self,
        pass: &mut wgpu::RenderPass<'_>,
        light: u32,
        draw: VolumeDraw,
    ) -> u32 {
        match self.selected_native[draw as usize].as_ref() {
            Some(pipeline) => self.draw_instances(pass, draw, pipeline, light..light + 1),
            None => 0,
        }
    }
}

/// One step of a native frame's light pass, in the mask path's blend order.
#[derive(Clone, Debug, PartialEq, Eq)]
pub(crate) enum Step {
    /// An instanced draw of plain lights.
    Batch(VolumeDraw, Range<u32>),
    /// A native light's stencil pass, then its draw alone.
    Native(u32, VolumeDraw),
}

/// Whether `draw` shades spot `light` (`spot_is_wide` in `light_volume.inc.wgsl`): each spot
/// is drawn by one of the two spot draws, the other's vertex stage skips it.
fn covers(draw: VolumeDraw, light: &GpuLight) -> bool {
    const SPOT_WIDE_COS2: f32 = 0.2;
    let wide = light.spot_cos_outer * light.spot_cos_outer < SPOT_WIDE_COS2;
    match draw {
        VolumeDraw::SpotCone => !wide,
        VolumeDraw::SpotSphere => wide,
        VolumeDraw::Directional | VolumeDraw::Point | VolumeDraw::Area => true,
    }
}

/// The light pass as steps: per kind draw (`VolumeDraw::ALL` order) its instance range split
/// around the `native` frame lights (sorted), each native light once, at the place of the
/// draw that shades it — the order the mask path blends in, so the sums round alike.
pub(crate) fn plan(lights: &[GpuLight], native: &[u32]) -> Vec<Step> {
    let [dir, point, spot, area, end] = super::kind_ranges(lights);
    let ranges = [dir..point, point..spot, spot..area, spot..area, area..end];
    let mut steps = Vec::new();
    for (draw, range) in VolumeDraw::ALL.into_iter().zip(ranges) {
        let mut start = range.start;
        for &i in native.iter().filter(|i| range.contains(i)) {
            if start < i {
                steps.push(Step::Batch(draw, start..i));
            }
            start = start.max(i + 1);
            if lights.get(i as usize).is_some_and(|l| covers(draw, l)) {
                steps.push(Step::Native(i, draw));
            }
        }
        if start < range.end {
            steps.push(Step::Batch(draw, start..range.end));
        }
    }
    steps
}

#[cfg(test)]
mod tests {
    use super::{Step, VolumeDraw, plan};
    use crate::render::gpu_types::{GpuLight, LIGHT_DIRECTIONAL, LIGHT_POINT, LIGHT_SPOT};

    #[test]
    fn plan_draws_each_light_once_in_the_mask_paths_order() {
        let l = |kind, spot_cos_outer| GpuLight {
            kind,
            spot_cos_outer,
            ..Default::default()
        };
        // dir 0, points 1..4, spots 4..7 (5 wide).
        let lights = [
            l(LIGHT_DIRECTIONAL, 0.0),
            l(LIGHT_POINT, 0.0),
            l(LIGHT_POINT, 0.0),
            l(LIGHT_POINT, 0.0),
            l(LIGHT_SPOT, 0.7),
            l(LIGHT_SPOT, 0.3),
            l(LIGHT_SPOT, 0.7),
        ];
        use Step::*;
        use VolumeDraw::*;
        assert_eq!(
            plan(&lights, &[]),
            vec![
                Batch(Directional, 0..1),
                Batch(Point, 1..4),
                Batch(SpotCone, 4..7),
                Batch(SpotSphere, 4..7)
            ]
        );
        assert_eq!(
            plan(&lights, &[0, 2, 4, 5]),
            vec![
                Native(0, Directional),
                Batch(Point, 1..2),
                Native(2, Point),
                Batch(Point, 3..4),
                Native(4, SpotCone),
                Batch(SpotCone, 6..7),
                Native(5, SpotSphere),
                Batch(SpotSphere, 6..7)
            ]
        );
        assert_eq!(plan(&lights[..1], &[0, 9]), vec![Native(0, Directional)]);
    }
}
