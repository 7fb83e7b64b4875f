//! The per-mode state the renderer keeps, created on first use and released when the game
//! switches to another mode (so a scene pays only for the mode it uses).

use crate::render::frame::FrameCtx;
use crate::render::mode::RenderMode;
use crate::render::workarounds::Workarounds;
use crate::render::{clustered, deferred, deferred_lighting, forward, multipass, tiled};

#[derive(Default)]
pub struct Modes {
    /// What the modes are built with (`Renderer::set_workarounds` makes a new `Modes`).
    workarounds: Workarounds,
    forward_multi_pass: Option<multipass::ForwardMultiPassMode>,
    forward: Option<forward::ForwardMode>,
    deferred: Option<deferred::DeferredMode>,
    deferred_lighting: Option<deferred_lighting::DeferredLightingMode>,
    tiled_forward: Option<tiled::TiledForwardMode>,
    tiled_deferred: Option<tiled::TiledDeferredMode>,
    clustered: Option<clustered::ClusteredMode>,
}

impl Modes {
    pub fn new(workarounds: Workarounds) -> Self {
        Self {
            workarounds,
            ..Default::default()
        }
    }

    /// The screen-sized textures `mode` allocated itself (after it drew a frame; not the
    /// shared HDR and depth targets), for `Renderer::screen_bytes_per_px`.
    pub fn screen_textures(&self, mode: RenderMode) -> Vec<wgpu::Texture> {
        match mode {
            RenderMode::ForwardMultiPass => self
                .forward_multi_pass
                .as_ref()
                .map(|m| m.screen_textures())
                .unwrap_or_default(),
            RenderMode::Deferred => self
                .deferred
                .as_ref()
                .map(|m| m.screen_textures())
                .unwrap_or_default(),
            RenderMode::DeferredLighting => self
                .deferred_lighting
                .as_ref()
                .map(|m| m.screen_textures())
                .unwrap_or_default(),
            RenderMode::TiledDeferred => self
                .tiled_deferred
                .as_ref()
                .map(|m| m.screen_textures())
                .unwrap_or_default(),
            // Forward, tiled forward and clustered draw into the shared targets only.
            _ => Vec::new(),
        }
    }

    /// Drops the state of every mode but `mode` (pipelines, G-buffers, light-list buffers).
    pub fn retain_only(&mut self, mode: RenderMode) {
        let keep = |m: RenderMode| m == mode;
        if !keep(RenderMode::ForwardMultiPass) {
            self.forward_multi_pass = None;
        }
        if !keep(RenderMode::Forward) {
            self.forward = None;
        }
        if !keep(RenderMode::Deferred) {
            self.deferred = None;
        }
        if !keep(RenderMode::DeferredLighting) {
            self.deferred_lighting = None;
        }
        if !keep(RenderMode::TiledForward) {
            self.tiled_forward = None;
        }
        if !keep(RenderMode::TiledDeferred) {
            self.tiled_deferred = None;
        }
        if !keep(RenderMode::Clustered) {
            self.clustered = None;
        }
    }

    /// The light-evaluation counter of `mode` (the culled modes, once they drew a frame).
    pub fn eval_counter(&self, mode: RenderMode) -> Option<&crate::render::stages::EvalCounter> {
        match mode {
            RenderMode::TiledForward => self.tiled_forward.as_ref().map(|m| m.eval_counter()),
            RenderMode::TiledDeferred => self.tiled_deferred.as_ref().map(|m| m.eval_counter()),
            RenderMode::Clustered => self.clustered.as_ref().map(|m| m.eval_counter()),
            _ => None,
        }
    }

    /// `mode`'s prepare step (creates its state on first use): the CPU work its passes read,
    /// done before any pass of the frame is recorded — the clustered light lists
    /// (`clustered::assign`) and the multi-pass (draw, light) pairs (`multipass::pairs`), each
    /// rebuilt only when its inputs changed. The other modes cull on the GPU.
    pub fn prepare(&mut self, mode: RenderMode, ctx: &FrameCtx) {
        let d = ctx.device;
        let w = self.workarounds;
        match mode {
            RenderMode::ForwardMultiPass => self
                .forward_multi_pass
                .get_or_insert_with(|| multipass::ForwardMultiPassMode::new(d, ctx.layouts, w))
                .prepare(ctx),
            RenderMode::Clustered => self
                .clustered
                .get_or_insert_with(|| clustered::ClusteredMode::new(d, ctx.layouts))
                .prepare(ctx),
            _ => {}
        }
    }

    /// `mode`'s variant choice (creates its state on first use), after the shadow stage's
    /// prepare (`FrameCtx::shadow_defs` is set) and before any pass is recorded: the MSAA
    /// switch-over (`pipeline_variants::msaa_until_ready`, which may lower
    /// `ctx.msaa_samples`), the pipelines its passes draw with, its warm set and the report's
    /// `pipeline_key` and stand-in count. Its `record` then only records.
    pub fn select(&mut self, mode: RenderMode, ctx: &mut FrameCtx) {
        let d = ctx.device;
        let w = self.workarounds;
        match mode {
            RenderMode::ForwardMultiPass => self
                .forward_multi_pass
                .get_or_insert_with(|| multipass::ForwardMultiPassMode::new(d, ctx.layouts, w))
                .select(ctx),
            RenderMode::Forward | RenderMode::Auto => self
                .forward
                .get_or_insert_with(Default::default)
                .select(ctx),
            RenderMode::Deferred => self
                .deferred
                .get_or_insert_with(|| deferred::DeferredMode::new(d, ctx.layouts, w))
                .select(ctx),
            RenderMode::DeferredLighting => self
                .deferred_lighting
                .get_or_insert_with(|| deferred_lighting::DeferredLightingMode::new(d, ctx.layouts))
                .select(ctx),
            RenderMode::TiledForward => self
                .tiled_forward
                .get_or_insert_with(|| tiled::TiledForwardMode::new(d, ctx.layouts))
                .select(ctx),
            RenderMode::TiledDeferred => self
                .tiled_deferred
                .get_or_insert_with(|| tiled::TiledDeferredMode::new(d, ctx.layouts))
                .select(ctx),
            RenderMode::Clustered => self
                .clustered
                .get_or_insert_with(|| clustered::ClusteredMode::new(d, ctx.layouts))
                .select(ctx),
        }
    }

    /// Records `mode`'s passes (`mode` is concrete: `Auto` was resolved by the caller), from
    /// what [`Modes::prepare`] and `render::prepare` made.
    pub fn record(
        &mut self,
        mode: RenderMode,
        ctx: &mut FrameCtx,
        encoder: &mut wgpu::CommandEncoder,
    ) {
        let d = ctx.device;
        let w = self.workarounds;
        match mode {
            RenderMode::ForwardMultiPass => self
                .forward_multi_pass
                .get_or_insert_with(|| multipass::ForwardMultiPassMode::new(d, ctx.layouts, w))
                .record(ctx, encoder),
            RenderMode::Forward | RenderMode::Auto => self
                .forward
                .get_or_insert_with(Default::default)
                .record(ctx, encoder),
            RenderMode::Deferred => self
                .deferred
                .get_or_insert_with(|| deferred::DeferredMode::new(d, ctx.layouts, w))
                .record(ctx, encoder),
            RenderMode::DeferredLighting => self
                .deferred_lighting
                .get_or_insert_with(|| deferred_lighting::DeferredLightingMode::new(d, ctx.layouts))
                .record(ctx, encoder),
            RenderMode::TiledForward => self
                .tiled_forward
                .get_or_insert_with(|| tiled::TiledForwardMode::new(d, ctx.layouts))
                .record(ctx, encoder),
            RenderMode::TiledDeferred => self
                .tiled_deferred
                .get_or_insert_with(|| tiled::TiledDeferredMode::new(d, ctx.layouts))
                .record(ctx, encoder),
            RenderMode::Clustered => self
                .clustered
                .get_or_insert_with(|| clustered::ClusteredMode::new(d, ctx.layouts))
                .record(ctx, encoder),
        }
    }
}
