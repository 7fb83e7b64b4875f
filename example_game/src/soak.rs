//! The soak: many frames of churn on one renderer, measuring what a leak would grow.
//!
//! Consumes a `Renderer`; produces a [`SoakReport`] (resident memory, wgpu's live buffer and
//! texture counts, atlas tiles held vs in use, frame times at start and end). Used by
//! `stress --soak N` and by tests/robust.rs (which includes this file by path, so it uses only
//! the plugin's public API).

use antumbra::prelude::*;
use antumbra::render::{RenderMode, Renderer};
use bevy_ecs::prelude::*;
use glam::{UVec2, Vec3};

/// Resident set size, KiB (`/proc/self/statm`; 0 where it does not exist).
pub fn rss_kib() -> u64 {
    std::fs::read_to_string("/proc/self/statm")
        .ok()
        .and_then(|s| s.split_whitespace().nth(1)?.parse::<u64>().ok())
        .map_or(0, |pages| pages * 4)
}

/// What a soak measured.
#[derive(Clone, Debug, Default)]
pub struct SoakReport {
    pub frames: u32,
    /// At the end of the first full mode cycle after the warm-up and of the last one.
    pub rss_start_kib: u64,
    pub rss_end_kib: u64,
    /// Median frame time of the first / last 20 measured frames.
    pub ms_start: f64,
    pub ms_end: f64,
    /// wgpu's internal counters (0 unless wgpu's `counters` feature is on).
    pub buffers_start: isize,
    pub buffers_end: isize,
    pub textures_start: isize,
    pub textures_end: isize,
    /// Shadow atlas tiles the allocator holds vs shadow views the last frame used.
    pub tiles_allocated: usize,
    pub tiles_in_use: u32,
    pub max_lights: usize,
    pub nonfinite_frames: u32,
}

/// Frames per render mode before switching to the next.
pub const SOAK_FRAMES_PER_MODE: u32 = 25;

/// `frames` frames at `size` that each add a light, move every light, remove the oldest beyond
/// 24, toggle shadows on one light every 7 frames and switch the render mode every
/// [`SOAK_FRAMES_PER_MODE`] frames. The start measurements are taken after one full cycle of
/// modes (every pipeline built) or at a fifth of the frames, whichever is later.
pub fn run(renderer: &mut Renderer, frames: u32, size: UVec2) -> SoakReport {
    let mut world = World::new();
    let mut schedule = Schedule::default();
    antumbra::add_plugin(&mut world, &mut schedule);
    world.insert_resource(ViewportSize(size));
    let mut desc = antumbra::scene::many_lights_scene(0);
    desc.objects.truncate(9);
    antumbra::scene::spawn_scene(&mut world, &desc, std::path::Path::new("."))
        .expect("valid scene");
    let target = renderer.device.create_texture(&wgpu::TextureDescriptor {
        label: Some("soak target"),
        size: wgpu::Extent3d {
            width: size.x,
            height: size.y,
            depth_or_array_layers: 1,
        },
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format: renderer.output_format(),
        usage: wgpu::TextureUsages::RENDER_ATTACHMENT,
        view_formats: &[],
    });
    let view = target.create_view(&Default::default());
    let mut lights: std::collections::VecDeque<Entity> = Default::default();
    let cycle = SOAK_FRAMES_PER_MODE * RenderMode::ALL.len() as u32;
    let warmup = cycle.max(frames / 5).min(frames.saturating_sub(40));
    let mut times = Vec::new();
    let mut report = SoakReport {
        frames,
        ..Default::default()
    };
    let counters = |r: &Renderer| {
        let c = r.device.get_internal_counters();
        (c.hal.buffers.read(), c.hal.textures.read())
    };
    for i in 0..frames {
        let t = i as f32 * 0.05;
        let p = Vec3::new(
            (t * 1.3).sin() * 3.0,
            1.0 + (t * 0.7).cos() * 0.5,
            (t * 0.9).cos() * 3.0,
        );
        let e = if i % 2 == 0 {
            world
                .spawn((
                    PointLight {
                        intensity: LuminousIntensity::Candela(30.0),
                        range_m: 5.0,
                        ..Default::default()
                    },
                    Transform::from_translation(p),
                ))
                .id()
        } else {
            world
                .spawn((
                    SpotLight {
                        intensity: LuminousIntensity::Candela(200.0),
                        range_m: 8.0,
                        ..Default::default()
                    },
                    Transform::looking_at(p + Vec3::Y * 2.0, Vec3::ZERO, Vec3::Y),
                    ShadowSettings {
                        resolution: 256,
                        ..Default::default()
                    },
                ))
                .id()
        };
        lights.push_back(e);
        if lights.len() > 24 {
            let old = lights.pop_front().expect("non-empty");
            world.despawn(old);
        }
        for (k, &e) in lights.iter().enumerate() {
            if let Some(mut tr) = world.get_mut::<Transform>(e) {
                tr.translation += Vec3::new((t + k as f32).sin(), 0.0, (t + k as f32).cos()) * 0.02;
            }
        }
        if i % 7 == 0 {
            let e = lights[i as usize % lights.len()];
            if world.get::<ShadowSettings>(e).is_some() {
                world.entity_mut(e).remove::<ShadowSettings>();
            } else {
                world.entity_mut(e).insert(ShadowSettings {
                    resolution: 512,
                    ..Default::default()
                });
            }
        }
        let mode = RenderMode::ALL[(i / SOAK_FRAMES_PER_MODE) as usize % RenderMode::ALL.len()];
        renderer.set_mode(mode);
        let start = std::time::Instant::now();
        schedule.run(&mut world);
        if renderer
            .render_world(&mut world, &view, size.x, size.y)
            .is_err()
        {
            report.nonfinite_frames += 1;
        }
        renderer.wait_idle();
        times.push(start.elapsed().as_secs_f64() * 1e3);
        report.max_lights = report.max_lights.max(lights.len());
        if i % 50 == 0 {
            let hdr = renderer.read_hdr();
            if hdr.is_ok_and(|h| h.rgb.iter().any(|p| !p.iter().all(|c| c.is_finite()))) {
                report.nonfinite_frames += 1;
            }
        }
        // Memory and counters are compared at the same point of the mode cycle (the end of a
        // full cycle), since each mode keeps different resources alive.
        if (i + 1) % cycle == 0 && i + 1 >= warmup {
            if report.rss_start_kib == 0 {
                report.rss_start_kib = rss_kib();
                (report.buffers_start, report.textures_start) = counters(renderer);
            }
            report.rss_end_kib = rss_kib();
            (report.buffers_end, report.textures_end) = counters(renderer);
        }
    }
    let median = |v: &[f64]| {
        let mut v = v.to_vec();
        v.sort_by(|a, b| a.total_cmp(b));
        v.get(v.len() / 2).copied().unwrap_or(f64::NAN)
    };
    let w = warmup as usize;
    report.ms_start = median(&times[w.min(times.len())..(w + 20).min(times.len())]);
    report.ms_end = median(&times[times.len().saturating_sub(20)..]);
    report.tiles_allocated = world
        .resource::<antumbra::shadow::ShadowCache>()
        .tiles_allocated();
    report.tiles_in_use = world
        .get_resource::<antumbra::shadow::FrameShadows>()
        .map_or(0, |s| s.counts.views_total - s.counts.views_dropped);
    report
}
