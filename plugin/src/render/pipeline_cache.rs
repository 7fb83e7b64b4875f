//! Pipeline compilation off the frame: one compiler (a worker thread) shared by every mode,
//! and the typed per-mode cache the modes look their pipelines up in.
//!
//! Consumes build closures (shader composition + module + pipeline creation, all run on the
//! worker, since `wgpu::Device` is `Send + Sync`); produces pipelines (`RenderPipeline` or
//! `ComputePipeline`, anything `Clone + Send`). A lookup never compiles on the caller's thread
//! in [`Compilation::Background`] unless nothing usable is ready: then it runs the job itself
//! (a queued job is taken over, a running one waited for) — the first frame of a mode, which
//! may block. Otherwise it returns the cheapest ready pipeline the caller's `covers` accepts (a
//! *fallback*, e.g. a superset variant warmed when the mode was created) and the exact one
//! compiles meanwhile; see docs/pipeline-compilation.md for what each mode shows.
//!
//! Invariants: a key is compiled at most once per cache; a build that fails wgpu validation
//! (caught with an error scope on the compiling thread — wgpu 30's scopes are per thread) or
//! panics (a shader that does not compose) is recorded as failed, reported to the renderer's
//! error list and never retried, and its lookups return `None` rather than panic.
//! [`Compilation::Synchronous`] (headless renderers, the tests) compiles on the caller's thread
//! at the lookup and ignores warm requests, so every frame is drawn with its exact pipelines.

use std::collections::{HashMap, VecDeque};
use std::hash::Hash;
use std::panic::AssertUnwindSafe;
use std::sync::{Arc, Condvar, Mutex};

/// Where pipelines are compiled.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Compilation {
    /// On the compiler's worker thread; frames draw with what is ready (a game).
    #[default]
    Background,
    /// At the lookup, on the recording thread; warm requests are ignored (tests, tools).
    Synchronous,
}

type Job = Box<dyn FnOnce() + Send>;

enum JobState {
    Queued(Job),
    Running,
    Done,
}

/// One compile: its state, and a condvar for waiters.
struct Task {
    state: Mutex<JobState>,
    done: Condvar,
}

impl Task {
    /// Takes the job if it is still queued (then the caller runs it).
    fn take(&self) -> Option<Job> {
        let mut state = self.state.lock().expect("task lock");
        if !matches!(*state, JobState::Queued(_)) {
            return None;
        }
        match std::mem::replace(&mut *state, JobState::Running) {
            JobState::Queued(job) => Some(job),
            _ => None,
        }
    }

    fn run(&self, job: Job) {
        job();
        *self.state.lock().expect("task lock") = JobState::Done;
        self.done.notify_all();
    }

    /// Runs the job here if it is still queued; else waits until the worker finished it.
    fn run_or_wait(&self) {
        if let Some(job) = self.take() {
            return self.run(job);
        }
        let mut state = self.state.lock().expect("task lock");
        while matches!(*state, JobState::Running) {
            state = self.done.wait(state).expect("task lock");
        }
    }

    /// The worker's side: runs the job unless a waiter took it over.
    fn run_queued(&self) {
        if let Some(job) = self.take() {
            self.run(job);
        }
    }
}

#[derive(Default)]
struct Queue {
    /// Requested by a frame (its exact pipeline): compiled first.
    urgent: VecDeque<Arc<Task>>,
    /// Warm requests (fallback variants).
    warm: VecDeque<Arc<Task>>,
    worker: bool,
}

#[derive(Default)]
struct Shared {
    queue: Mutex<Queue>,
    work: Condvar,
    /// Jobs queued or running; `finish` waits for 0.
    pending: Mutex<usize>,
    idle: Condvar,
    /// Compile errors, appended to the renderer's validation errors where it has a list.
    errors: Mutex<Option<Arc<Mutex<Vec<String>>>>>,
    compiled: Mutex<u64>,
    /// Background lookups that found nothing usable and waited for (or ran) their compile.
    waits: Mutex<u64>,
}

/// The renderer's pipeline compiler: a worker thread (started on the first background
/// request) and the [`Compilation`] setting. Cloning shares it.
#[derive(Clone)]
pub struct PipelineCompiler {
    shared: Arc<Shared>,
    compilation: Compilation,
    /// Whether superset variants stand in (`pipeline_fallback::supersets_pay`).
    supersets: bool,
    /// Whether the driver compiles a pipeline's code on its first draw
    /// (`pipeline_fallback::first_draw_compiles`).
    first_draw_compiles: bool,
}

impl Default for PipelineCompiler {
    fn default() -> Self {
        Self::new(Compilation::default())
    }
}

impl PipelineCompiler {
    pub fn new(compilation: Compilation) -> Self {
        Self {
            shared: Default::default(),
            compilation,
            supersets: true,
            first_draw_compiles: false,
        }
    }

    /// A compiler for `device`: background compilation, supersets where they pay.
    pub fn for_device(device: &wgpu::Device) -> Self {
        Self {
            supersets: super::pipeline_fallback::supersets_pay(&device.adapter_info()),
            first_draw_compiles: super::pipeline_fallback::first_draw_compiles(
                &device.adapter_info(),
            ),
            ..Self::new(Compilation::Background)
        }
    }

    /// Whether a superset variant may stand in for a compiling one on this adapter (else only
    /// an equivalent build does, and the warm set is the next likely exact variants).
    pub fn supersets(&self) -> bool {
        self.supersets
    }

    /// Whether a ready pipeline still compiles code on its first draw on this adapter: then
    /// passes a frame may first need soon are drawn once into a scratch target when their
    /// pipeline becomes ready (`sky::SkyPass::warm_draw`).
    pub fn first_draw_compiles(&self) -> bool {
        self.first_draw_compiles
    }

    /// Overrides the probe (tests: the warm draws on any adapter).
    pub fn set_first_draw_compiles(&mut self, compiles: bool) {
        self.first_draw_compiles = compiles;
    }

    /// Overrides the probe (tests: superset stand-ins on lavapipe, to check every mode's).
    pub fn set_supersets(&mut self, supersets: bool) {
        self.supersets = supersets;
    }

    /// Background lookups so far that blocked their frame on a compile (the first frame of a
    /// mode, or a key with no ready stand-in); 0 in `Synchronous`.
    pub fn waits(&self) -> u64 {
        *self.shared.waits.lock().expect("waits lock")
    }

    pub fn compilation(&self) -> Compilation {
        self.compilation
    }

    pub fn set_compilation(&mut self, compilation: Compilation) {
        self.compilation = compilation;
    }

    /// Compile errors go to `errors` too (the renderer's `validation_errors` list).
    pub fn report_errors_to(&self, errors: Arc<Mutex<Vec<String>>>) {
        *self.shared.errors.lock().expect("errors lock") = Some(errors);
    }

    /// Pipelines compiled so far (every thread).
    pub fn compiled(&self) -> u64 {
        *self.shared.compiled.lock().expect("compiled lock")
    }

    /// Blocks until every queued and running compile is done (tests, `Renderer::finish_pipelines`).
    pub fn finish(&self) {
        let mut pending = self.shared.pending.lock().expect("pending lock");
        while *pending > 0 {
            pending = self.shared.idle.wait(pending).expect("pending lock");
        }
    }

    /// Queues `job` (wrapped so the pending count and waiters see it finish).
    fn submit(&self, job: Job, urgent: bool) -> Arc<Task> {
        *self.shared.pending.lock().expect("pending lock") += 1;
        let shared = self.shared.clone();
        let task = Arc::new(Task {
            state: Mutex::new(JobState::Queued(Box::new(move || {
                job();
                *shared.compiled.lock().expect("compiled lock") += 1;
                let mut pending = shared.pending.lock().expect("pending lock");
                *pending -= 1;
                if *pending == 0 {
                    shared.idle.notify_all();
                }
            }))),
            done: Condvar::new(),
        });
        let mut queue = self.shared.queue.lock().expect("queue lock");
        if urgent {
            queue.urgent.push_back(task.clone());
        } else {
            queue.warm.push_back(task.clone());
        }
        if !queue.worker {
            queue.worker = true;
            let shared = Arc::downgrade(&self.shared);
            std::thread::Builder::new()
                .name("antumbra pipelines".into())
                .spawn(move || worker(shared))
                .expect("spawn the pipeline compiler thread");
        }
        drop(queue);
        self.shared.work.notify_one();
        task
    }

    fn report(&self, message: &str) {
        log::error!("{message}");
        if let Some(errors) = &*self.shared.errors.lock().expect("errors lock") {
            errors
                .lock()
                .expect("errors lock")
                .push(message.to_string());
        }
    }
}

/// The compiler thread: urgent jobs first. It holds the shared state only while it works or
/// waits (up to a second), so it ends soon after the renderer that owns the compiler is gone.
fn worker(shared: std::sync::Weak<Shared>) {
    loop {
        let Some(strong) = shared.upgrade() else {
            return;
        };
        let task = {
            let mut queue = strong.queue.lock().expect("queue lock");
            match queue.urgent.pop_front().or_else(|| queue.warm.pop_front()) {
                Some(t) => Some(t),
                None => {
                    let (mut queue, _) = strong
                        .work
                        .wait_timeout(queue, std::time::Duration::from_secs(1))
                        .expect("queue lock");
                    queue.urgent.pop_front().or_else(|| queue.warm.pop_front())
                }
            }
        };
        drop(strong);
        if let Some(task) = task {
            task.run_queued();
        }
    }
}

/// Runs `build` inside a validation error scope; a wgpu error or a panic becomes `Err`.
pub fn compile_scoped<P>(device: &wgpu::Device, build: impl FnOnce() -> P) -> Result<P, String> {
    let scope = device.push_error_scope(wgpu::ErrorFilter::Validation);
    let built = std::panic::catch_unwind(AssertUnwindSafe(build));
    let error = pollster::block_on(scope.pop());
    match (built, error) {
        (Ok(p), None) => Ok(p),
        (Ok(_), Some(e)) => Err(e.to_string()),
        (Err(panic), _) => Err(panic
            .downcast_ref::<String>()
            .cloned()
            .or_else(|| panic.downcast_ref::<&str>().map(|s| s.to_string()))
            .unwrap_or_else(|| "the pipeline build panicked".into())),
    }
}

/// Runs a compile; with `ANTUMBRA_TRACE_PIPELINES` set, prints what, where and how long.
fn traced<R>(what: &str, compile: impl FnOnce() -> R) -> R {
    static TRACE: std::sync::OnceLock<bool> = std::sync::OnceLock::new();
    let trace = *TRACE.get_or_init(|| std::env::var_os("ANTUMBRA_TRACE_PIPELINES").is_some());
    let (start, result) = (std::time::Instant::now(), compile());
    if trace {
        let ms = start.elapsed().as_secs_f64() * 1e3;
        let thread = std::thread::current().name().unwrap_or("?").to_owned();
        eprintln!("pipeline compiled: {what} on {thread} in {ms:.1} ms");
    }
    result
}

type Outcome<P> = Arc<Mutex<Option<Result<P, String>>>>;

enum Slot<P> {
    Pending(Arc<Task>, Outcome<P>),
    Ready(P),
    Failed,
}

/// Where a key stands in a cache (tests, `Renderer` diagnostics).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SlotState {
    Absent,
    Pending,
    Ready,
    Failed,
}

/// What a lookup found.
pub enum Lookup<P> {
    /// The pipeline asked for.
    Exact(P),
    /// A ready pipeline `covers` accepted; the exact one is compiling.
    Fallback(P),
    /// Nothing (the exact pipeline failed to compile and no fallback is ready).
    Missing,
}

impl<P> Lookup<P> {
    /// The pipeline, and whether it is a fallback.
    pub fn pipeline(self) -> Option<(P, bool)> {
        match self {
            Lookup::Exact(p) => Some((p, false)),
            Lookup::Fallback(p) => Some((p, true)),
            Lookup::Missing => None,
        }
    }
}

/// A mode's pipelines by key, compiled by the shared [`PipelineCompiler`].
pub struct PipelineCache<K, P> {
    label: &'static str,
    slots: Mutex<HashMap<K, Slot<P>>>,
}

impl<K, P> PipelineCache<K, P> {
    pub fn new(label: &'static str) -> Self {
        Self {
            label,
            slots: Mutex::new(HashMap::new()),
        }
    }
}

impl<K, P> Default for PipelineCache<K, P> {
    fn default() -> Self {
        Self::new("pipelines")
    }
}

impl<K: Hash + Eq + Clone + std::fmt::Debug, P: Clone + Send + 'static> PipelineCache<K, P> {
    /// Requests `key` (compiled on the worker; a no-op when known or when compiling
    /// synchronously). `build` runs on the compiling thread.
    pub fn warm(
        &self,
        compiler: &PipelineCompiler,
        device: &wgpu::Device,
        key: K,
        build: impl FnOnce() -> P + Send + 'static,
    ) {
        if compiler.compilation == Compilation::Synchronous {
            return;
        }
        let mut slots = self.slots.lock().expect("cache lock");
        if let std::collections::hash_map::Entry::Vacant(entry) = slots.entry(key) {
            let slot = self.spawn(compiler, device, entry.key(), build, false);
            entry.insert(slot);
        }
    }

    /// Stores `pipeline` as `key`'s, ready (one built at creation, on the caller's thread).
    pub fn insert(&self, key: K, pipeline: P) {
        let mut slots = self.slots.lock().expect("cache lock");
        slots.insert(key, Slot::Ready(pipeline));
    }

    /// `key`'s pipeline if it is ready now (requests nothing).
    pub fn ready_now(&self, key: &K) -> Option<P> {
        let mut slots = self.slots.lock().expect("cache lock");
        match Self::collect(&mut slots, key) {
            Some(Slot::Ready(p)) => Some(p.clone()),
            _ => None,
        }
    }

    /// `key`'s state, after collecting a finished compile.
    pub fn state(&self, key: &K) -> SlotState {
        let mut slots = self.slots.lock().expect("cache lock");
        match Self::collect(&mut slots, key) {
            None => SlotState::Absent,
            Some(Slot::Pending(..)) => SlotState::Pending,
            Some(Slot::Ready(_)) => SlotState::Ready,
            Some(Slot::Failed) => SlotState::Failed,
        }
    }

    /// The exact pipeline when ready, else the ready pipeline with the lowest cost `covers`
    /// gives (None: does not cover), else — compiling it here if needed — the exact one.
    pub fn get(
        &self,
        compiler: &PipelineCompiler,
        device: &wgpu::Device,
        key: K,
        build: impl FnOnce() -> P + Send + 'static,
        covers: impl Fn(&K) -> Option<u32>,
    ) -> Lookup<P> {
        let mut slots = self.slots.lock().expect("cache lock");
        match Self::collect(&mut slots, &key) {
            Some(Slot::Ready(p)) => return Lookup::Exact(p.clone()),
            Some(Slot::Failed) => {}
            Some(Slot::Pending(..)) => {}
            None => {
                let slot = self.spawn(compiler, device, &key, build, true);
                slots.insert(key.clone(), slot);
                if let Some(Slot::Ready(p)) = slots.get(&key) {
                    return Lookup::Exact(p.clone());
                }
            }
        }
        if let Some(Slot::Failed) = slots.get(&key) {
            return Self::cheapest(&slots, &covers).map_or(Lookup::Missing, Lookup::Fallback);
        }
        if let Some(p) = Self::cheapest(&slots, &covers) {
            return Lookup::Fallback(p);
        }
        // Nothing usable: this frame waits for the exact pipeline.
        let Some(Slot::Pending(task, _)) = slots.get(&key) else {
            return Lookup::Missing;
        };
        let task = task.clone();
        drop(slots);
        *compiler.shared.waits.lock().expect("waits lock") += 1;
        task.run_or_wait();
        let mut slots = self.slots.lock().expect("cache lock");
        match Self::collect(&mut slots, &key) {
            Some(Slot::Ready(p)) => Lookup::Exact(p.clone()),
            _ => Lookup::Missing,
        }
    }

    /// [`PipelineCache::get`] without a fallback: the exact pipeline (waiting for it).
    pub fn get_exact(
        &self,
        compiler: &PipelineCompiler,
        device: &wgpu::Device,
        key: K,
        build: impl FnOnce() -> P + Send + 'static,
    ) -> Option<P> {
        self.get(compiler, device, key, build, |_| None)
            .pipeline()
            .map(|(p, _)| p)
    }

    /// The exact pipeline if it is ready now; requests it otherwise (never blocks in
    /// [`Compilation::Background`]).
    pub fn ready(
        &self,
        compiler: &PipelineCompiler,
        device: &wgpu::Device,
        key: K,
        build: impl FnOnce() -> P + Send + 'static,
    ) -> Option<P> {
        let mut slots = self.slots.lock().expect("cache lock");
        match Self::collect(&mut slots, &key) {
            Some(Slot::Ready(p)) => Some(p.clone()),
            Some(_) => None,
            None => {
                let slot = self.spawn(compiler, device, &key, build, true);
                let ready = match &slot {
                    Slot::Ready(p) => Some(p.clone()),
                    _ => None,
                };
                slots.insert(key, slot);
                ready
            }
        }
    }

    fn cheapest(slots: &HashMap<K, Slot<P>>, covers: &impl Fn(&K) -> Option<u32>) -> Option<P> {
        slots
            .iter()
            .filter_map(|(k, s)| match s {
                Slot::Ready(p) => covers(k).map(|cost| (cost, p)),
                _ => None,
            })
            .min_by_key(|(cost, _)| *cost)
            .map(|(_, p)| p.clone())
    }

    /// Turns a finished `Pending` slot of `key` into `Ready`/`Failed`; returns the slot.
    fn collect<'s>(slots: &'s mut HashMap<K, Slot<P>>, key: &K) -> Option<&'s Slot<P>> {
        if let Some(Slot::Pending(_, outcome)) = slots.get(key) {
            let done = outcome.lock().expect("outcome lock").take();
            match done {
                Some(Ok(p)) => {
                    slots.insert(key.clone(), Slot::Ready(p));
                }
                Some(Err(_)) => {
                    slots.insert(key.clone(), Slot::Failed);
                }
                None => {}
            }
        }
        // Collect the other finished compiles too, so fallbacks see them.
        let finished: Vec<K> = slots
            .iter()
            .filter_map(|(k, s)| match s {
                Slot::Pending(_, o) if o.lock().expect("outcome lock").is_some() => Some(k.clone()),
                _ => None,
            })
            .collect();
        for k in finished {
            if let Some(Slot::Pending(_, o)) = slots.get(&k) {
                let slot = match o.lock().expect("outcome lock").take() {
                    Some(Ok(p)) => Slot::Ready(p),
                    _ => Slot::Failed,
                };
                slots.insert(k, slot);
            }
        }
        slots.get(key)
    }

    /// A slot for `key`: compiled now (synchronous) or queued.
    fn spawn(
        &self,
        compiler: &PipelineCompiler,
        device: &wgpu::Device,
        key: &K,
        build: impl FnOnce() -> P + Send + 'static,
        urgent: bool,
    ) -> Slot<P> {
        let what = format!("{} {key:?}", self.label);
        if compiler.compilation == Compilation::Synchronous {
            let result = traced(&what, || compile_scoped(device, build));
            *compiler.shared.compiled.lock().expect("compiled lock") += 1;
            return match result {
                Ok(p) => Slot::Ready(p),
                Err(e) => {
                    compiler.report(&format!("pipeline {what} failed to compile: {e}"));
                    Slot::Failed
                }
            };
        }
        let outcome: Outcome<P> = Default::default();
        let out = outcome.clone();
        let device = device.clone();
        let reporter = compiler.clone();
        let task = compiler.submit(
            Box::new(move || {
                let result = traced(&what, || compile_scoped(&device, build));
                if let Err(e) = &result {
                    reporter.report(&format!("pipeline {what} failed to compile: {e}"));
                }
                *out.lock().expect("outcome lock") = Some(result);
            }),
            urgent,
        );
        Slot::Pending(task, outcome)
    }
}

#[cfg(test)]
#[path = "pipeline_cache_tests.rs"]
mod tests;
