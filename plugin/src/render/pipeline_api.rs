//! The renderer's pipeline-compilation controls: where pipelines compile
//! ([`Compilation`]), waiting for them, and the counters and probe overrides tests read.
//! The compiler itself is `pipeline_cache`.

use super::pipeline_cache::Compilation;

impl super::Renderer {
    /// Where the modes' pipelines compile from the next lookup on: `Background` (the default
    /// of [`Renderer::new`](super::Renderer::new): frames draw with a ready stand-in while a
    /// new variant compiles) or `Synchronous` (the default of headless renderers: every frame
    /// is drawn with its exact pipelines, compiled on the frame that needs them).
    pub fn set_pipeline_compilation(&mut self, compilation: Compilation) {
        self.pipelines.set_compilation(compilation);
    }

    pub fn pipeline_compilation(&self) -> Compilation {
        self.pipelines.compilation()
    }

    /// Blocks until every pipeline requested so far has compiled (the next frame then draws
    /// with exact pipelines where it needs no new variant).
    pub fn finish_pipelines(&self) {
        self.pipelines.finish();
    }

    /// Pipelines compiled since creation.
    pub fn pipelines_compiled(&self) -> u64 {
        self.pipelines.compiled()
    }

    /// Lookups that blocked a frame on a compile in `Background` so far
    /// (`PipelineCompiler::waits`): tests check a new feature adds none.
    pub fn pipeline_waits(&self) -> u64 {
        self.pipelines.waits()
    }

    /// Whether superset variants stand in (default: `pipeline_fallback::supersets_pay`, not on
    /// a CPU adapter); tests switch them on to check every mode's stand-ins on lavapipe.
    #[doc(hidden)]
    pub fn set_pipeline_supersets(&mut self, supersets: bool) {
        self.pipelines.set_supersets(supersets);
    }

    /// Whether ready pipelines are drawn once into a scratch target before a frame needs them
    /// (default: `pipeline_fallback::first_draw_compiles`, on a CPU adapter); tests force it.
    #[doc(hidden)]
    pub fn set_pipeline_first_draw_compiles(&mut self, compiles: bool) {
        self.pipelines.set_first_draw_compiles(compiles);
    }
}
