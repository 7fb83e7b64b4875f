//! The pass helper: every render and compute pass of a frame begins here.
//!
//! Consumes a pass description — [`RenderPassSpec`] (name, colour and depth attachments with
//! their load/store ops, how it is timed) or a compute pass name — the frame's [`FrameCtx`]
//! (whether debug labels reach the driver, the pass timer, the report) and a closure that
//! records the pass's commands and returns its draw calls.
//!
//! Produces the pass inside a debug group of its name, labelled with it, with its timestamp
//! writes when the frame is timed (`timing::PassTimer`: names printed by the benchmarks are the
//! pass names), and the frame's counters: `RenderReport::passes`, `draw_calls` and
//! `pass_names` (the names in recording order; tests read them to check what a mode records).
//!
//! Invariants: debug groups and labels are decided in one place, [`Labels`] (off on adapters
//! whose driver crashes on them, `workarounds::debug_labels_crash`); every pass of a frame is
//! counted once, here; the few passes recorded outside a frame (the f16 blend probe, the egui
//! overlay, the tile-list readback) begin through [`begin_render`] / [`begin_compute`] with
//! the same labels and are not counted.
//!
//! Why: the modes' `record` functions were ~20 hand-written pass descriptors, each repeating
//! the debug group, timestamp and counter lines; now a mode's `record` is a list of named
//! passes.

use crate::render::RenderReport;
use crate::render::frame::FrameCtx;

/// Whether debug groups and pass labels may reach the adapter's driver.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Labels {
    on: bool,
}

impl Labels {
    /// On unless the device's driver crashes on debug labels (`workarounds::debug_labels_crash`)
    /// and `WGPU_DEBUG=1` does not ask for them anyway (as for the instance flags,
    /// `context::instance_flags_for`).
    pub fn for_device(device: &wgpu::Device) -> Self {
        let crash = crate::render::workarounds::debug_labels_crash(&device.adapter_info());
        let forced = std::env::var("WGPU_DEBUG").is_ok_and(|v| v == "1");
        Self {
            on: !crash || forced,
        }
    }

    pub const ON: Self = Self { on: true };
    pub const OFF: Self = Self { on: false };

    /// `name` when labels are on.
    pub fn label(self, name: &str) -> Option<&str> {
        self.on.then_some(name)
    }

    /// Pushes a debug group (when labels are on).
    pub fn push(self, encoder: &mut wgpu::CommandEncoder, name: &str) {
        if self.on {
            encoder.push_debug_group(name);
        }
    }

    /// Pops the group [`Labels::push`] pushed.
    pub fn pop(self, encoder: &mut wgpu::CommandEncoder) {
        if self.on {
            encoder.pop_debug_group();
        }
    }
}

/// How a render pass is timed (when the frame is timed at all).
#[derive(Clone, Debug)]
pub enum Timing<'t> {
    /// A timestamp pair under the pass's name.
    Pass,
    /// A timestamp pair under another name (the shadow stage's profiling parts).
    As(&'t str),
    /// No timestamps.
    Off,
    /// One part of a span timed as a whole ([`span`]): the first part writes the beginning,
    /// the last the end.
    Part {
        span: Option<wgpu::RenderPassTimestampWrites<'t>>,
        first: bool,
        last: bool,
    },
}

/// A render pass: its name (label, debug group, timestamp and counter name), attachments and
/// timing.
pub struct RenderPassSpec<'p> {
    pub name: &'static str,
    pub color: &'p [Option<wgpu::RenderPassColorAttachment<'p>>],
    pub depth: Option<wgpu::RenderPassDepthStencilAttachment<'p>>,
    pub timing: Timing<'p>,
}

impl<'p> RenderPassSpec<'p> {
    /// A pass timed under its name.
    pub fn new(
        name: &'static str,
        color: &'p [Option<wgpu::RenderPassColorAttachment<'p>>],
        depth: Option<wgpu::RenderPassDepthStencilAttachment<'p>>,
    ) -> Self {
        Self {
            name,
            color,
            depth,
            timing: Timing::Pass,
        }
    }

    pub fn timing(self, timing: Timing<'p>) -> Self {
        Self { timing, ..self }
    }
}

/// Records one render pass of the frame: debug group, label, timestamps, then `body` (which
/// returns its draw calls), then the counters.
pub fn render<'a>(
    ctx: &mut FrameCtx<'a>,
    encoder: &mut wgpu::CommandEncoder,
    spec: RenderPassSpec<'_>,
    body: impl FnOnce(&mut wgpu::RenderPass<'_>, &FrameCtx<'a>) -> u32,
) {
    let timestamp_writes = match &spec.timing {
        Timing::Pass => ctx.timer.render(spec.name),
        Timing::As(name) => ctx.timer.render(name),
        Timing::Off => None,
        Timing::Part { span, first, last } => span.as_ref().and_then(|t| {
            let begin = t.beginning_of_pass_write_index.filter(|_| *first);
            let end = t.end_of_pass_write_index.filter(|_| *last);
            (begin.is_some() || end.is_some()).then_some(wgpu::RenderPassTimestampWrites {
                query_set: t.query_set,
                beginning_of_pass_write_index: begin,
                end_of_pass_write_index: end,
            })
        }),
    };
    let labels = ctx.labels;
    labels.push(encoder, spec.name);
    let mut pass = begin_render_timed(encoder, labels, &spec, timestamp_writes);
    let calls = body(&mut pass, ctx);
    drop(pass);
    labels.pop(encoder);
    count(ctx.report, spec.name, calls);
}

/// Records one compute pass of the frame (debug group, label, timestamps, counter).
pub fn compute<'a>(
    ctx: &mut FrameCtx<'a>,
    encoder: &mut wgpu::CommandEncoder,
    name: &'static str,
    body: impl FnOnce(&mut wgpu::ComputePass<'_>, &FrameCtx<'a>),
) {
    let timestamp_writes = ctx.timer.compute(name);
    let labels = ctx.labels;
    labels.push(encoder, name);
    let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
        label: labels.label(name),
        timestamp_writes,
    });
    body(&mut pass, ctx);
    drop(pass);
    labels.pop(encoder);
    count(ctx.report, name, 0);
}

/// Runs `body` inside a debug group `name` (several passes or copies that belong together).
pub fn group<'a, R>(
    ctx: &mut FrameCtx<'a>,
    encoder: &mut wgpu::CommandEncoder,
    name: &str,
    body: impl FnOnce(&mut FrameCtx<'a>, &mut wgpu::CommandEncoder) -> R,
) -> R {
    let labels = ctx.labels;
    labels.push(encoder, name);
    let r = body(ctx, encoder);
    labels.pop(encoder);
    r
}

/// The timestamp pair of a span of passes ([`Timing::Part`]), named `name`.
pub fn span<'a>(ctx: &mut FrameCtx<'a>, name: &str) -> Option<wgpu::RenderPassTimestampWrites<'a>> {
    ctx.timer.render(name)
}

/// A render pass outside a frame (probes, overlays): labelled like the frame's, untimed and
/// not counted.
pub fn begin_render<'e>(
    encoder: &'e mut wgpu::CommandEncoder,
    labels: Labels,
    spec: &RenderPassSpec<'_>,
) -> wgpu::RenderPass<'e> {
    begin_render_timed(encoder, labels, spec, None)
}

/// A compute pass outside a frame (readbacks): labelled like the frame's, untimed.
pub fn begin_compute<'e>(
    encoder: &'e mut wgpu::CommandEncoder,
    labels: Labels,
    name: &str,
) -> wgpu::ComputePass<'e> {
    encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
        label: labels.label(name),
        timestamp_writes: None,
    })
}

fn begin_render_timed<'e>(
    encoder: &'e mut wgpu::CommandEncoder,
    labels: Labels,
    spec: &RenderPassSpec<'_>,
    timestamp_writes: Option<wgpu::RenderPassTimestampWrites<'_>>,
) -> wgpu::RenderPass<'e> {
    encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
        label: labels.label(spec.name),
        color_attachments: spec.color,
        depth_stencil_attachment: spec.depth.clone(),
        timestamp_writes,
        occlusion_query_set: None,
        multiview_mask: None,
    })
}

/// Counts one pass named `name` with `calls` draw calls.
fn count(report: &mut RenderReport, name: &'static str, calls: u32) {
    report.passes += 1;
    report.draw_calls += calls;
    report.pass_names.push(name);
}

/// A colour attachment on `view`, cleared to `clear` or loaded (`None`), stored.
pub fn color<'v>(
    view: &'v wgpu::TextureView,
    clear: Option<wgpu::Color>,
) -> wgpu::RenderPassColorAttachment<'v> {
    wgpu::RenderPassColorAttachment {
        view,
        depth_slice: None,
        resolve_target: None,
        ops: wgpu::Operations {
            load: clear.map_or(wgpu::LoadOp::Load, wgpu::LoadOp::Clear),
            store: wgpu::StoreOp::Store,
        },
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn labels_off_give_no_label() {
        assert_eq!(Labels::OFF.label("forward"), None);
        assert_eq!(Labels::ON.label("forward"), Some("forward"));
    }

    #[test]
    fn counting_adds_the_pass_and_its_draws() {
        let mut report = RenderReport::default();
        count(&mut report, "forward", 3);
        count(&mut report, "tonemap", 1);
        assert_eq!(report.passes, 2);
        assert_eq!(report.draw_calls, 4);
        assert_eq!(report.pass_names, ["forward", "tonemap"]);
    }
}
