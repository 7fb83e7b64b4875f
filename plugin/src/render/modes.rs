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

    /// The state of `mode`, created on first use (`Auto` is the forward state: the caller
    /// resolves `Auto` before recording, so only reports ask for it).
    fn state<'a>(&'a mut self, mode: RenderMode, ctx: &FrameCtx) -> &'a mut dyn ModeState {
        let (d, layouts, w) = (ctx.device, ctx.layouts, self.workarounds);
        match mode {
            RenderMode::ForwardMultiPass => self
                .forward_multi_pass
                .get_or_insert_with(|| multipass::ForwardMultiPassMode::new(d, layouts, w)),
            RenderMode::Forward | RenderMode::Auto => {
                self.forward.get_or_insert_with(Default::default)
            }
            RenderMode::Deferred => self
                .deferred
                .get_or_insert_with(|| deferred::DeferredMode::new(d, layouts, w)),
            RenderMode::DeferredLighting => self
                .deferred_lighting
                .get_or_insert_with(|| deferred_lighting::DeferredLightingMode::new(d, layouts)),
            RenderMode::TiledForward => self
                .tiled_forward
                .get_or_insert_with(|| tiled::TiledForwardMode::new(d, layouts)),
            RenderMode::TiledDeferred => self
                .tiled_deferred
                .get_or_insert_with(|| tiled::TiledDeferredMode::new(d, layouts)),
            RenderMode::Clustered => self
                .clustered
                .get_or_insert_with(|| clustered::ClusteredMode::new(d, layouts)),
        }
    }

    /// `mode`'s prepare step (creates its state on first use): the CPU work its passes read,
    /// done before any pass of the frame is recorded — the clustered light lists
    /// (`clustered::assign`) and the multi-pass (draw, light) pairs (`multipass::pairs`), each
    /// rebuilt only when its inputs changed. The other modes cull on the GPU.
    pub fn prepare(&mut self, mode: RenderMode, ctx: &FrameCtx) {
        self.state(mode, ctx).prepare(ctx);
    }

    /// `mode`'s variant choice (creates its state on first use), after the shadow stage's
    /// prepare (`FrameCtx::shadow_defs` is set) and before any pass is recorded: the MSAA
    /// switch-over (`pipeline_variants::msaa_until_ready`, which may lower
    /// `ctx.msaa_samples`), the pipelines its passes draw with, its warm set and the report's
    /// `pipeline_key` and stand-in count. Its `record` then only records.
    pub fn select(&mut self, mode: RenderMode, ctx: &mut FrameCtx) {
        self.state(mode, ctx).select(ctx);
    }

    /// Records `mode`'s passes (`mode` is concrete: `Auto` was resolved by the caller), from
    /// what [`Modes::prepare`] and `render::prepare` made.
    pub fn record(
        &mut self,
        mode: RenderMode,
        ctx: &mut FrameCtx,
        encoder: &mut wgpu::CommandEncoder,
    ) {
        self.state(mode, ctx).record(ctx, encoder);
    }
}

/// What [`Modes`] calls on a mode's state, in frame order: `prepare` (CPU work, only the
/// modes that cull or pair on the CPU), `select` (pipeline variants), `record` (passes).
trait ModeState {
    fn prepare(&mut self, _ctx: &FrameCtx) {}
    fn select(&mut self, ctx: &mut FrameCtx);
    fn record(&mut self, ctx: &mut FrameCtx, encoder: &mut wgpu::CommandEncoder);
}

/// Implements [`ModeState`] by the mode's own inherent methods (`prepare` where it has one).
macro_rules! mode_state {
    ($($mode:ty $(, prepare: $prep:tt)?;)*) => {$(
        impl ModeState for $mode {
            $(fn prepare(&mut self, ctx: &FrameCtx) {
                mode_state!(@$prep self, ctx)
            })?
            fn select(&mut self, ctx: &mut FrameCtx) {
                <$mode>::select(self, ctx)
            }
            fn record(&mut self, ctx: &mut FrameCtx, encoder: &mut wgpu::CommandEncoder) {
                <$mode>::record(self, ctx, encoder)
            }
        }
    )*};
    (@yes $self:ident, $ctx:ident) => { Self::prepare($self, $ctx) };
}

mode_state! {
    multipass::ForwardMultiPassMode, prepare: yes;
    forward::ForwardMode;
    deferred::DeferredMode;
    deferred_lighting::DeferredLightingMode;
    tiled::TiledForwardMode;
    tiled::TiledDeferredMode;
    clustered::ClusteredMode, prepare: yes;
}
