//! The pipeline cache on lavapipe: request → pending → ready, the fallback, blocking only
//! when nothing is usable, compile errors reported instead of panicking.

use std::sync::mpsc;

use super::*;
use crate::render::GpuContext;

/// A compute pipeline from `source` (entry `main`), built on whatever thread calls it.
fn compute(device: &wgpu::Device, source: &'static str) -> wgpu::ComputePipeline {
    let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some("cache test"),
        source: wgpu::ShaderSource::Wgsl(source.into()),
    });
    device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
        label: Some("cache test"),
        layout: None,
        module: &module,
        entry_point: Some("main"),
        compilation_options: Default::default(),
        cache: None,
    })
}

const OK: &str = "@compute @workgroup_size(1) fn main() {}";
const BROKEN: &str = "@compute @workgroup_size(1) fn main() { let x: u32 = 1.5; }";

/// A build that waits for `gate` before compiling, so the test sees it pending.
fn gated(
    device: &wgpu::Device,
    gate: mpsc::Receiver<()>,
) -> impl FnOnce() -> wgpu::ComputePipeline + Send + 'static {
    let device = device.clone();
    move || {
        gate.recv().ok();
        compute(&device, OK)
    }
}

fn context() -> GpuContext {
    GpuContext::new_headless().expect("lavapipe adapter")
}

#[test]
fn a_request_is_pending_then_ready_and_a_covering_pipeline_stands_in_meanwhile() {
    let gpu = context();
    let device = &gpu.device;
    let compiler = PipelineCompiler::new(Compilation::Background);
    let cache: PipelineCache<u32, wgpu::ComputePipeline> = PipelineCache::new("test");
    // Key 7 is the superset, warmed and ready.
    let d = device.clone();
    cache.warm(&compiler, device, 7, move || compute(&d, OK));
    compiler.finish();
    assert_eq!(cache.state(&7), SlotState::Ready);

    let (open, gate) = mpsc::channel();
    let covers = |k: &u32| (*k == 7).then_some(1);
    let first = cache.get(&compiler, device, 3, gated(device, gate), covers);
    assert!(
        matches!(first, Lookup::Fallback(_)),
        "the superset stands in"
    );
    assert_eq!(cache.state(&3), SlotState::Pending);
    // Not covered by anything: `ready` requests without blocking.
    let d = device.clone();
    assert!(
        cache
            .ready(&compiler, device, 5, move || compute(&d, OK))
            .is_none()
    );
    open.send(()).unwrap();
    compiler.finish();
    assert_eq!(cache.state(&3), SlotState::Ready);
    let d = device.clone();
    let again = cache.get(&compiler, device, 3, move || compute(&d, OK), covers);
    assert!(
        matches!(again, Lookup::Exact(_)),
        "ready: the exact pipeline"
    );
    assert_eq!(compiler.compiled(), 3, "7, 3 and 5 compiled once each");
}

#[test]
fn without_a_fallback_the_lookup_waits_for_the_exact_pipeline() {
    let gpu = context();
    let device = &gpu.device;
    let compiler = PipelineCompiler::new(Compilation::Background);
    let cache: PipelineCache<u32, wgpu::ComputePipeline> = PipelineCache::new("test");
    let (open, gate) = mpsc::channel();
    let opener = std::thread::spawn(move || {
        std::thread::sleep(std::time::Duration::from_millis(50));
        open.send(()).unwrap();
    });
    let found = cache.get(&compiler, device, 1, gated(device, gate), |_| None);
    assert!(matches!(found, Lookup::Exact(_)));
    opener.join().unwrap();
    assert_eq!(cache.state(&1), SlotState::Ready);
}

#[test]
fn a_compile_error_is_reported_not_a_panic_in_both_compilations() {
    for compilation in [Compilation::Background, Compilation::Synchronous] {
        let gpu = context();
        let device = &gpu.device;
        let errors: Arc<Mutex<Vec<String>>> = Default::default();
        let compiler = PipelineCompiler::new(compilation);
        compiler.report_errors_to(errors.clone());
        let cache: PipelineCache<u32, wgpu::ComputePipeline> = PipelineCache::new("test");
        let d = device.clone();
        let found = cache.get(&compiler, device, 1, move || compute(&d, BROKEN), |_| None);
        assert!(matches!(found, Lookup::Missing), "{compilation:?}");
        assert_eq!(cache.state(&1), SlotState::Failed);
        // A build that panics (a shader that does not compose) is a failure too.
        let found = cache.get(
            &compiler,
            device,
            2,
            || -> wgpu::ComputePipeline { panic!("shader compose: line 1") },
            |_| None,
        );
        assert!(matches!(found, Lookup::Missing));
        let errors = errors.lock().unwrap();
        assert_eq!(errors.len(), 2, "{compilation:?}: {errors:?}");
        assert!(errors[1].contains("shader compose"), "{errors:?}");
        assert!(
            gpu.errors.lock().unwrap().is_empty(),
            "the scope caught the validation error: {:?}",
            gpu.errors.lock().unwrap()
        );
    }
}

#[test]
fn synchronous_compilation_ignores_warm_requests_and_never_falls_back() {
    let gpu = context();
    let device = &gpu.device;
    let compiler = PipelineCompiler::new(Compilation::Synchronous);
    let cache: PipelineCache<u32, wgpu::ComputePipeline> = PipelineCache::new("test");
    let d = device.clone();
    cache.warm(&compiler, device, 7, move || compute(&d, OK));
    assert_eq!(cache.state(&7), SlotState::Absent);
    let d = device.clone();
    let found = cache.get(&compiler, device, 3, move || compute(&d, OK), |_| Some(0));
    assert!(matches!(found, Lookup::Exact(_)));
    assert_eq!(compiler.compiled(), 1);
}
