//! The one lookup every mode's pipelines go through: a [`PipelineCache`] of shader variants
//! with the stand-in rule of `pipeline_fallback`, a once-per-cache warm step and the MSAA
//! switch-over, so each mode only says how to build a key and what its key compiles in.
//!
//! Consumes a mode's keys, their build closures (run on the compiling thread) and the frame's
//! [`FrameCtx`] (the renderer's compiler, whether supersets pay on this adapter); produces the
//! pipeline to draw with and whether it is a stand-in. A [`Variants`] made with
//! [`Variants::new`] accepts, while its exact pipeline compiles, the cheapest ready key whose
//! defs `pipeline_fallback::stand_in_cost` accepts and that agrees on everything else (`same`:
//! targets, samples, material, instrumentation); one made with [`Variants::exact`] never takes
//! a stand-in (keyed by targets or samples only, or by defs that must match), so its lookups
//! wait in `Compilation::Background` unless the key was warmed ahead. Invariants: a stand-in
//! draws the same image (a superset) or the frame without features it lacks (a subset: a
//! light unshaped or unshadowed, no environment term — `pipeline_fallback::subset_cost`;
//! chosen only when no same-image one is ready), or 1× while MSAA compiles
//! ([`msaa_until_ready`]); in `Compilation::Synchronous` every lookup is exact and warm
//! requests are ignored. What each mode shows meanwhile: docs/pipeline-compilation.md.

use std::fmt::Debug;
use std::hash::Hash;
use std::sync::atomic::{AtomicBool, Ordering};

use crate::render::forward::ForwardKey;
use crate::render::frame::FrameCtx;
use crate::render::pipeline_cache::{Compilation, PipelineCache, SlotState};
use crate::render::pipeline_fallback;
use crate::render::shaders::ShaderDefs;

/// A mode's pipelines by key, looked up with a stand-in where one covers.
pub struct Variants<K, P> {
    cache: PipelineCache<K, P>,
    /// The defs a key compiles in (a stand-in may compile in more, `stand_in_cost`); `None`:
    /// no stand-in ever.
    defs: Option<fn(&K) -> ShaderDefs>,
    /// Whether a candidate agrees with the needed key on everything but the defs.
    same: fn(&K, &K) -> bool,
    warmed: AtomicBool,
    /// Whether the warm set is requested on a CPU adapter too ([`Variants::warm_on_cpu`]).
    cpu_warm: bool,
}

impl<K: Hash + Eq + Clone + Debug, P: Clone + Send + 'static> Variants<K, P> {
    /// Keys whose defs `defs` gives; a ready candidate stands in when `same(candidate, needed)`
    /// and the defs cover (`pipeline_fallback::stand_in_cost`).
    pub fn new(label: &'static str, defs: fn(&K) -> ShaderDefs, same: fn(&K, &K) -> bool) -> Self {
        Self {
            cache: PipelineCache::new(label),
            defs: Some(defs),
            same,
            warmed: AtomicBool::new(false),
            cpu_warm: false,
        }
    }

    /// Keys with no stand-in: the exact pipeline, warmed ahead or waited for.
    pub fn exact(label: &'static str) -> Self {
        Self {
            cache: PipelineCache::new(label),
            defs: None,
            same: |_, _| false,
            warmed: AtomicBool::new(false),
            cpu_warm: false,
        }
    }

    /// Requests the warm set on a CPU adapter too (Forward's and Clustered's lean shadow
    /// variant). Otherwise a CPU adapter warms nothing: there a background compile competes
    /// with the frames for the same cores (`bench hitch` on lavapipe drew first-use frames up
    /// to 10× slower while the other modes' warm sets compiled, docs/pipeline-compilation.md).
    pub fn warm_on_cpu(mut self) -> Self {
        self.cpu_warm = true;
        self
    }

    /// The pipeline of `key`, or a ready stand-in while it compiles (`.1`: a stand-in); `None`
    /// when it failed to compile and nothing covers. Waits when nothing usable is ready.
    pub fn get(
        &self,
        ctx: &FrameCtx,
        key: K,
        build: impl FnOnce() -> P + Send + 'static,
    ) -> Option<(P, bool)> {
        let supersets = ctx.pipelines.supersets();
        let (defs, same) = (self.defs, self.same);
        let needed = defs.map(|d| d(&key));
        let covers = |c: &K| {
            let (d, needed) = (defs?, needed?);
            same(c, &key)
                .then(|| pipeline_fallback::stand_in_cost(supersets, d(c), needed))
                .flatten()
        };
        self.cache
            .get(ctx.pipelines, ctx.device, key.clone(), build, covers)
            .pipeline()
    }

    /// [`Variants::get`] without the stand-in flag (its callers count nothing).
    pub fn pipeline(
        &self,
        ctx: &FrameCtx,
        key: K,
        build: impl FnOnce() -> P + Send + 'static,
    ) -> Option<P> {
        self.get(ctx, key, build).map(|(p, _)| p)
    }

    /// Whether `key` is ready now (requests it if not; never waits in `Background`).
    pub fn ready(
        &self,
        ctx: &FrameCtx,
        key: K,
        build: impl FnOnce() -> P + Send + 'static,
    ) -> bool {
        self.if_ready(ctx, key, build).is_some()
    }

    /// `key`'s pipeline if it is ready now, else `None` and it is requested (never waits in
    /// `Background`; compiled here in `Synchronous`): for passes a frame can skip meanwhile.
    pub fn if_ready(
        &self,
        ctx: &FrameCtx,
        key: K,
        build: impl FnOnce() -> P + Send + 'static,
    ) -> Option<P> {
        self.cache.ready(ctx.pipelines, ctx.device, key, build)
    }

    /// Requests `keys` in the background, the first time only (a no-op when compiling
    /// synchronously, on a frame layout without the shaping bindings, where the superset
    /// variants would not match, and on a CPU adapter unless [`Variants::warm_on_cpu`]).
    /// `build` makes a key's build closure.
    pub fn warm_once<B: FnOnce() -> P + Send + 'static>(
        &self,
        ctx: &FrameCtx,
        keys: impl IntoIterator<Item = K>,
        build: impl Fn(K) -> B,
    ) {
        if ctx.pipelines.compilation() == Compilation::Synchronous
            || ctx.shaping.is_unbound()
            || !(self.cpu_warm || ctx.pipelines.supersets())
            || self.warmed.swap(true, Ordering::Relaxed)
        {
            return;
        }
        for key in keys {
            let b = build(key.clone());
            self.cache.warm(ctx.pipelines, ctx.device, key, b);
        }
    }

    /// Builds `key` now, on this thread (a pipeline made when the mode is created).
    pub fn build_now(&self, key: K, build: impl FnOnce() -> P) {
        self.cache.insert(key, build());
    }

    /// `key`'s pipeline when ready, else built here and kept (for lookups outside a frame's
    /// compiler, whose keys the frame requested ahead: `ListCull`).
    pub fn ready_or_build_now(&self, key: K, build: impl FnOnce() -> P) -> P {
        if let Some(p) = self.cache.ready_now(&key) {
            return p;
        }
        let p = build();
        self.cache.insert(key, p.clone());
        p
    }

    /// `key`'s state (tests).
    pub fn state(&self, key: &K) -> SlotState {
        self.cache.state(key)
    }
}

/// A forward-family mode's pipelines for one frame, chosen in its `select` before any pass is
/// recorded (cheap clones; `.1`: a stand-in) and taken by its `record`: the untextured one and,
/// when a draw is textured, the textured one.
#[derive(Default)]
pub struct Chosen {
    pub plain: Option<(wgpu::RenderPipeline, bool)>,
    pub textured: Option<(wgpu::RenderPipeline, bool)>,
}

/// Adds the stand-ins among `lookups` to the frame's `fallback_pipelines`.
pub fn count<'a, P: 'a>(
    ctx: &mut FrameCtx,
    lookups: impl IntoIterator<Item = &'a Option<(P, bool)>>,
) {
    for (_, fallback) in lookups.into_iter().flatten() {
        ctx.report.fallback_pipelines += u32::from(*fallback);
    }
}

/// MSAA switched on while a mode's multisampled pipelines compile: unless `ready(ctx)` (which
/// requests them), this frame draws 1× (`msaa_samples` = 1, one stand-in counted) — the only
/// stand-in that is not the same image. Not when the frame draws a sky: its pipeline was chosen
/// for the multisampled target before the mode records, so that frame waits.
pub fn msaa_until_ready(ctx: &mut FrameCtx, ready: impl FnOnce(&FrameCtx) -> bool) {
    if ctx.msaa_samples > 1
        && ctx.sky.is_none()
        && ctx.pipelines.compilation() == Compilation::Background
        && !ready(ctx)
    {
        ctx.msaa_samples = 1;
        ctx.report.msaa_samples = 1;
        ctx.report.fallback_pipelines += 1;
    }
}

/// The forward-family key a frame needs: its light kinds, plain or textured.
pub fn forward_key(ctx: &FrameCtx, base_color_texture: bool) -> ForwardKey {
    ForwardKey {
        kinds: ctx.kinds(),
        base_color_texture,
    }
}
