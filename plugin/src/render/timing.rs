//! GPU pass timings from timestamp queries (where the adapter has TIMESTAMP_QUERY).
//!
//! Consumes pass begin/end timestamps written by render passes; produces milliseconds per pass
//! name. Results are read back asynchronously, so they describe an earlier frame; `collect`
//! with `wait = true` (used by benchmarks) blocks until the latest frame's values are in.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

const MAX_PASSES: u32 = 96;

pub struct GpuTimer {
    queries: wgpu::QuerySet,
    resolve: wgpu::Buffer,
    staging: wgpu::Buffer,
    period_ns: f32,
    /// Names of the passes whose values are in `staging` (in flight).
    pending: Option<Vec<String>>,
    ready: Arc<AtomicBool>,
    pub last: Vec<(String, f64)>,
}

impl GpuTimer {
    pub fn new(device: &wgpu::Device, queue: &wgpu::Queue) -> Option<Self> {
        if !device.features().contains(wgpu::Features::TIMESTAMP_QUERY) {
            return None;
        }
        let size = (MAX_PASSES * 2 * 8) as u64;
        Some(Self {
            queries: device.create_query_set(&wgpu::QuerySetDescriptor {
                label: Some("antumbra pass timestamps"),
                ty: wgpu::QueryType::Timestamp,
                count: MAX_PASSES * 2,
            }),
            resolve: device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("antumbra timestamp resolve"),
                size,
                usage: wgpu::BufferUsages::QUERY_RESOLVE | wgpu::BufferUsages::COPY_SRC,
                mapped_at_creation: false,
            }),
            staging: device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("antumbra timestamp staging"),
                size,
                usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
                mapped_at_creation: false,
            }),
            period_ns: queue.get_timestamp_period(),
            pending: None,
            ready: Arc::new(AtomicBool::new(false)),
            last: Vec::new(),
        })
    }

    /// This frame's slot allocator: hands out timestamp writes per pass (none while the
    /// previous frame's values are still in flight).
    pub fn frame(&self) -> PassTimer<'_> {
        PassTimer {
            set: self.pending.is_none().then_some(&self.queries),
            names: Vec::new(),
        }
    }

    /// Records the resolve and copy at the end of the frame's encoder.
    pub fn resolve(&mut self, encoder: &mut wgpu::CommandEncoder, names: Vec<String>) {
        if self.pending.is_some() || names.is_empty() {
            return;
        }
        let n = names.len() as u32 * 2;
        encoder.resolve_query_set(&self.queries, 0..n, &self.resolve, 0);
        encoder.copy_buffer_to_buffer(&self.resolve, 0, &self.staging, 0, (n * 8) as u64);
        self.pending = Some(names);
    }

    /// Call after submit: starts mapping the staging buffer.
    pub fn after_submit(&mut self) {
        if self.pending.is_some() && !self.ready.load(Ordering::Acquire) {
            let ready = self.ready.clone();
            // The callback only flags completion; `collect` reads the values.
            self.staging
                .slice(..)
                .map_async(wgpu::MapMode::Read, move |r| {
                    if r.is_ok() {
                        ready.store(true, Ordering::Release);
                    }
                });
        }
    }

    /// Reads finished timings into `last`.
    pub fn collect(&mut self, device: &wgpu::Device, wait: bool) {
        let Some(names) = &self.pending else { return };
        let poll = if wait {
            wgpu::PollType::Wait {
                submission_index: None,
                timeout: None,
            }
        } else {
            wgpu::PollType::Poll
        };
        let _ = device.poll(poll);
        if !self.ready.load(Ordering::Acquire) {
            return;
        }
        if let Ok(view) = self.staging.slice(..).get_mapped_range() {
            let stamps: &[u64] = bytemuck::cast_slice(&view[..names.len() * 16]);
            self.last = names
                .iter()
                .enumerate()
                .map(|(i, name)| {
                    let dt = stamps[2 * i + 1].saturating_sub(stamps[2 * i]);
                    (name.clone(), dt as f64 * self.period_ns as f64 * 1e-6)
                })
                .collect();
        }
        self.staging.unmap();
        self.ready.store(false, Ordering::Release);
        self.pending = None;
    }
}

/// Timestamp slots of one frame. Pass names come back to [`GpuTimer::resolve`].
pub struct PassTimer<'a> {
    set: Option<&'a wgpu::QuerySet>,
    pub names: Vec<String>,
}

impl<'a> PassTimer<'a> {
    /// A timer that records nothing (adapters without TIMESTAMP_QUERY).
    pub fn none() -> Self {
        Self {
            set: None,
            names: Vec::new(),
        }
    }

    fn slot(&mut self, name: &str) -> Option<(&'a wgpu::QuerySet, u32)> {
        let set = self.set?;
        if self.names.len() as u32 >= MAX_PASSES {
            return None;
        }
        self.names.push(name.to_string());
        Some((set, self.names.len() as u32 - 1))
    }

    pub fn render(&mut self, name: &str) -> Option<wgpu::RenderPassTimestampWrites<'a>> {
        self.slot(name)
            .map(|(query_set, i)| wgpu::RenderPassTimestampWrites {
                query_set,
                beginning_of_pass_write_index: Some(2 * i),
                end_of_pass_write_index: Some(2 * i + 1),
            })
    }

    pub fn compute(&mut self, name: &str) -> Option<wgpu::ComputePassTimestampWrites<'a>> {
        self.slot(name)
            .map(|(query_set, i)| wgpu::ComputePassTimestampWrites {
                query_set,
                beginning_of_pass_write_index: Some(2 * i),
                end_of_pass_write_index: Some(2 * i + 1),
            })
    }
}
