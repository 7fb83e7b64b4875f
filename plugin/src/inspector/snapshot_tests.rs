//! A snapshot of the inspector panel rendered through egui-wgpu on the test adapter (lavapipe
//! here), compared by FLIP with `snapshots/inspector_panel.png`.
//!
//! Consumes a small world (camera, two lights, one selected) and fixed `FrameStats`, so the
//! panel's text is the same every run; produces the 256 × 256 image (egui's own CPU font
//! rasteriser and tessellator, wgpu for the triangles) and, on failure,
//! `inspector_panel-actual.png` / `inspector_panel-difference.png` beside the reference.
//! `ANTUMBRA_BLESS=1` rewrites the reference from the current run.

use std::path::PathBuf;

use bevy_ecs::prelude::*;
use egui::{Pos2, RawInput, Rect, vec2};
use glam::Vec3;

use super::{InspectorState, draw_inspector};
use crate::camera::Camera;
use crate::light::{LuminousIntensity, PointLight, SpotLight};
use crate::prelude::*;
use crate::render::{GpuContext, RenderMode};
use crate::stats::FrameStats;

const SIZE: u32 = 256;
/// Mean FLIP allowed against the reference. Measured on lavapipe (2 cores): 0.0 between runs
/// (egui rasterises on the CPU, lavapipe is deterministic); 0.0095 when the selected lamp's
/// intensity reads 1600 instead of 800 lm (four glyphs of one field, the smallest visible
/// edit). A third of that catches such an edit with a 3× margin and still tolerates other
/// drivers' blending and rounding.
const MAX_FLIP_MEAN: f32 = 0.003;

fn world(lumens: f32) -> (World, InspectorState) {
    let mut world = World::new();
    let mut schedule = Schedule::default();
    crate::add_plugin(&mut world, &mut schedule);
    world.spawn((
        Camera::default(),
        Transform::looking_at(Vec3::new(0.0, 3.0, 8.0), Vec3::ZERO, Vec3::Y),
        Name::new("camera"),
    ));
    let lamp = world
        .spawn((
            PointLight {
                intensity: LuminousIntensity::Lumens(lumens),
                ..Default::default()
            },
            Transform::from_translation(Vec3::new(0.0, 1.0, 0.0)),
            Name::new("lamp"),
        ))
        .id();
    world.spawn((
        SpotLight::default(),
        Transform::from_translation(Vec3::new(0.0, 50.0, 200.0)),
        Name::new("far spot"),
    ));
    schedule.run(&mut world);
    // Timings differ from run to run; the panel shows these fixed ones instead.
    let mut stats = world.resource_mut::<FrameStats>();
    stats.cpu_ms = vec![("lights", 0.25)];
    stats.gpu_ms = vec![("main".into(), 1.5)];
    let mut state = InspectorState::new(RenderMode::Forward);
    state.open = true;
    state.selected = Some(lamp);
    (world, state)
}

/// Runs the panel for a few passes (egui sizes grids from the previous pass) and paints the
/// last one into an `Rgba8Unorm` texture cleared to black.
fn render_panel(lumens: f32) -> image::RgbaImage {
    let (mut world, mut state) = world(lumens);
    let ctx = egui::Context::default();
    ctx.set_visuals(egui::Visuals::dark());
    let input = || RawInput {
        screen_rect: Some(Rect::from_min_size(
            Pos2::ZERO,
            vec2(SIZE as f32, SIZE as f32),
        )),
        ..Default::default()
    };
    let mut textures = Vec::new();
    let mut output = None;
    for _ in 0..3 {
        let mut out = ctx.run_pass(input(), |ctx| draw_inspector(ctx, &mut world, &mut state));
        textures.extend(std::mem::take(&mut out.textures_delta.set));
        output = Some(out);
    }
    let output = output.expect("three passes");
    let jobs = ctx.tessellate(output.shapes, output.pixels_per_point);

    let gpu = GpuContext::new_headless().expect("a wgpu adapter (lavapipe on CI)");
    let (device, queue) = (&gpu.device, &gpu.queue);
    let format = wgpu::TextureFormat::Rgba8Unorm;
    let texture = device.create_texture(&wgpu::TextureDescriptor {
        label: None,
        size: wgpu::Extent3d {
            width: SIZE,
            height: SIZE,
            depth_or_array_layers: 1,
        },
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format,
        usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC,
        view_formats: &[],
    });
    let view = texture.create_view(&Default::default());
    let mut renderer = egui_wgpu::Renderer::new(device, format, Default::default());
    for (id, deltas) in &textures {
        for delta in deltas {
            renderer.update_texture(device, queue, *id, delta);
        }
    }
    let screen = egui_wgpu::ScreenDescriptor {
        size_in_pixels: [SIZE, SIZE],
        pixels_per_point: output.pixels_per_point,
    };
    let mut encoder = device.create_command_encoder(&Default::default());
    let mut commands = renderer.update_buffers(device, queue, &mut encoder, &jobs, &screen);
    {
        use crate::render::pass;
        let color = [Some(pass::color(&view, Some(wgpu::Color::BLACK)))];
        let spec = pass::RenderPassSpec::new("egui snapshot", &color, None);
        let pass = pass::begin_render(&mut encoder, pass::Labels::for_device(device), &spec);
        renderer.render(&mut pass.forget_lifetime(), &jobs, &screen);
    }
    commands.push(encoder.finish());
    queue.submit(commands);
    let bytes = crate::render::readback::read_texture(device, queue, &texture, 4).unwrap();
    assert!(
        gpu.errors.lock().unwrap().is_empty(),
        "{:?}",
        gpu.errors.lock().unwrap()
    );
    let mut img = image::RgbaImage::from_raw(SIZE, SIZE, bytes).unwrap();
    for p in img.pixels_mut() {
        p.0[3] = 255;
    }
    img
}

fn flip_mean(reference: &image::RgbaImage, test: &image::RgbaImage) -> (f32, Vec<f32>) {
    let rgb = |img: &image::RgbaImage| {
        img.pixels()
            .flat_map(|p| [p[0], p[1], p[2]])
            .collect::<Vec<u8>>()
    };
    let (w, h) = reference.dimensions();
    // 67 pixels per degree: a 0.7 m wide 4K monitor seen from 0.7 m (FLIP's default).
    let map = crate::metrics::flip_error_map(w, h, &rgb(reference), &rgb(test), 67.0);
    let mean = map.iter().sum::<f32>() / map.len() as f32;
    (mean, map)
}

fn reference_path(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("src/inspector/snapshots")
        .join(format!("{name}.png"))
}

#[test]
fn panel_snapshot_matches_the_reference() {
    let actual = render_panel(800.0);
    let path = reference_path("inspector_panel");
    if std::env::var("ANTUMBRA_BLESS").is_ok_and(|v| v == "1") {
        std::fs::create_dir_all(path.parent().unwrap()).unwrap();
        actual.save(&path).unwrap();
    }
    let reference = image::open(&path)
        .unwrap_or_else(|e| panic!("{}: {e} (ANTUMBRA_BLESS=1 creates it)", path.display()))
        .to_rgba8();
    assert_eq!(reference.dimensions(), actual.dimensions());
    let (mean, map) = flip_mean(&reference, &actual);
    println!("inspector panel FLIP mean {mean:.5} (max {MAX_FLIP_MEAN})");
    if mean > MAX_FLIP_MEAN {
        let dir = path.parent().unwrap();
        actual.save(dir.join("inspector_panel-actual.png")).ok();
        let diff = image::GrayImage::from_fn(SIZE, SIZE, |x, y| {
            image::Luma([(map[(y * SIZE + x) as usize] * 255.0) as u8])
        });
        diff.save(dir.join("inspector_panel-difference.png")).ok();
        panic!(
            "inspector panel: FLIP mean {mean:.5} > {MAX_FLIP_MEAN} (wrote \
             inspector_panel-actual.png and -difference.png in {})",
            dir.display()
        );
    }
    // The panel really is in the picture: the heading's and the list's text is light.
    let bright = actual.pixels().filter(|p| p.0[0] > 150).count();
    assert!(bright > 500, "{bright} bright pixels");
}

/// The threshold is not vacuous: one changed field (800 → 1600 lm) exceeds it.
#[test]
fn panel_snapshot_detects_a_one_field_change() {
    let (mean, _) = flip_mean(&render_panel(800.0), &render_panel(1600.0));
    println!("FLIP mean for 800 → 1600 lm: {mean:.5}");
    assert!(mean > MAX_FLIP_MEAN, "{mean} ≤ {MAX_FLIP_MEAN}");
}
