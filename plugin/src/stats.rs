//! `FrameStats`: what the plugin and renderer did this frame, for HUDs, tests and benchmarks.

use std::time::Duration;

use bevy_ecs::prelude::*;

/// Counters and timings of the most recent frame (cumulative counters say so in their doc).
#[derive(Resource, Clone, Debug, Default, PartialEq)]
pub struct FrameStats {
    pub frame: u64,
    pub lights_total: u32,
    pub lights_visible: u32,
    pub lights_culled: u32,
    pub lights_invalid: u32,
    /// Views (cameras) rendered this frame. With several, `draw_calls`, `passes`,
    /// `light_list_overflow`, `shadow_views_rendered` and `shadow_views_deferred` are sums over the views; `mode`,
    /// `pipeline_key`, `msaa_samples` and `gpu_ms` are the first view's.
    pub views: u32,
    pub draw_calls: u32,
    pub passes: u32,
    /// The names of this frame's passes in recording order (every view's; `render::pass`).
    pub pass_names: Vec<&'static str>,
    /// Human-readable key of the main pipeline permutation used.
    pub pipeline_key: String,
    /// The render mode that drew the frame (`auto` resolved), e.g. `tiled-deferred`.
    pub mode: &'static str,
    /// MSAA samples the frame was drawn with (1 when off or the mode cannot; see
    /// `Renderer::set_msaa`).
    pub msaa_samples: u32,
    /// Pipelines drawn this frame as a stand-in while the exact one compiles off the frame
    /// (`RenderReport::fallback_pipelines`).
    pub fallback_pipelines: u32,
    /// Cumulative: frames drawn with at least one stand-in pipeline.
    pub fallback_frames: u64,
    /// Lights that did not fit a tile or cluster list this frame (dropped from that tile).
    pub light_list_overflow: u32,
    /// Cumulative: how often the light list was rebuilt on the CPU.
    pub light_list_rebuilds: u64,
    /// Cumulative: how often the light buffer was uploaded to the GPU.
    pub light_uploads: u64,
    /// Cumulative: how often the draw list was rebuilt.
    pub draw_list_rebuilds: u64,
    /// Shadow views (atlas tiles) this frame, from `FrameShadows::counts`.
    pub shadow_views_total: u32,
    /// Shadow views the GPU rendered this frame (0 for a static scene after frame 1).
    pub shadow_views_rendered: u32,
    /// Stale shadow views the renderer's update budget left for a later frame.
    pub shadow_views_deferred: u32,
    /// Shadow views given less than their desired resolution by atlas overflow.
    pub shadow_views_lowered: u32,
    /// Shadow views dropped by atlas overflow (their lights draw unshadowed).
    pub shadow_views_dropped: u32,
    /// CPU time per stage this frame, milliseconds.
    pub cpu_ms: Vec<(&'static str, f64)>,
    /// GPU time per pass, milliseconds (from timestamp queries; empty where unsupported).
    /// These lag the frame by one when read back asynchronously.
    pub gpu_ms: Vec<(String, f64)>,
}

impl FrameStats {
    pub fn record_cpu(&mut self, stage: &'static str, elapsed: Duration) {
        let ms = elapsed.as_secs_f64() * 1e3;
        match self.cpu_ms.iter_mut().find(|(s, _)| *s == stage) {
            Some(entry) => entry.1 = ms,
            None => self.cpu_ms.push((stage, ms)),
        }
    }

    /// One line for logs: `frame=… lights=v/t (culled c) draws=… passes=… key=…`.
    pub fn summary(&self) -> String {
        let gpu: f64 = self.gpu_ms.iter().map(|(_, ms)| ms).sum();
        format!(
            "frame={} mode={} lights={}/{} culled={} invalid={} draws={} passes={} key={} gpu_ms={:.3} overflow={} rebuilds={} uploads={}",
            self.frame,
            self.mode,
            self.lights_visible,
            self.lights_total,
            self.lights_culled,
            self.lights_invalid,
            self.draw_calls,
            self.passes,
            self.pipeline_key,
            gpu,
            self.light_list_overflow,
            self.light_list_rebuilds,
            self.light_uploads
        )
    }
}
