//! Shared helpers for the integration tests: one headless renderer per test binary, small
//! worlds, pixel ↔ world mapping that matches the rasterizer's pixel centres.

use std::sync::{Mutex, MutexGuard, OnceLock};

use antumbra::prelude::*;
use antumbra::render::{HdrImage, Renderer};
use bevy_ecs::prelude::*;
use glam::{UVec2, Vec3, Vec4};

/// The test binary's renderer. Panics (fails the test, never skips) without an adapter.
pub fn renderer() -> MutexGuard<'static, Renderer> {
    static RENDERER: OnceLock<Mutex<Renderer>> = OnceLock::new();
    RENDERER
        .get_or_init(|| {
            let r = Renderer::headless().unwrap_or_else(|e| panic!("GPU test cannot run: {e}"));
            Mutex::new(r)
        })
        .lock()
        .unwrap_or_else(|p| p.into_inner())
}

/// A world with the plugin added and a viewport of `size`.
pub fn world(size: UVec2) -> (World, Schedule) {
    let mut world = World::new();
    let mut schedule = Schedule::default();
    add_plugin(&mut world, &mut schedule);
    world.insert_resource(ViewportSize(size));
    (world, schedule)
}

/// Spawns a mesh with a material.
pub fn spawn_mesh(world: &mut World, mesh: MeshData, material: Material, transform: Transform) -> Entity {
    let id = world.resource_mut::<MeshStore>().add(mesh);
    world.spawn((antumbra::mesh::Mesh3d(id), material, transform)).id()
}

/// A Lambertian (reflectance 0) grey material.
pub fn lambert(albedo: f32) -> Material {
    Material {
        base_color: Vec4::new(albedo, albedo, albedo, 1.0),
        metallic: 0.0,
        roughness: 1.0,
        reflectance: 0.0,
        ..Default::default()
    }
}

/// Runs the schedule, renders and returns the linear radiance image.
pub fn render_hdr(world: &mut World, schedule: &mut Schedule) -> HdrImage {
    schedule.run(world);
    let size = world.resource::<ViewportSize>().0;
    let mut r = renderer();
    r.render_world_to_image(world, size.x, size.y).expect("render");
    r.read_hdr().expect("hdr readback")
}

/// Where the ray through pixel (x, y)'s centre hits the plane y = `plane_y`.
pub fn pixel_on_plane(view: &ExtractedView, x: u32, y: u32, plane_y: f32) -> Option<Vec3> {
    let (w, h) = (view.viewport.x as f32, view.viewport.y as f32);
    let ndc_x = (x as f32 + 0.5) / w * 2.0 - 1.0;
    let ndc_y = 1.0 - (y as f32 + 0.5) / h * 2.0;
    let inv = view.clip_from_world.inverse();
    let a = inv.project_point3(Vec3::new(ndc_x, ndc_y, 1.0));
    let b = inv.project_point3(Vec3::new(ndc_x, ndc_y, 0.5));
    let d = (b - a).normalize();
    if d.y.abs() < 1e-8 {
        return None;
    }
    let t = (plane_y - a.y) / d.y;
    (t > 0.0).then(|| a + d * t)
}

/// Luminance-free check helper: relative difference.
pub fn rel(a: f32, b: f32) -> f32 {
    (a - b).abs() / b.abs().max(1e-12)
}
