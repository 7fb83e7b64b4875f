//! Shared helpers for the integration tests: one headless renderer per test binary, small
//! worlds, pixel ↔ world mapping that matches the rasterizer's pixel centres.

use std::sync::{Mutex, MutexGuard, OnceLock};

use antumbra::mesh::primitives;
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
pub fn spawn_mesh(
    world: &mut World,
    mesh: MeshData,
    material: Material,
    transform: Transform,
) -> Entity {
    let id = world.resource_mut::<MeshStore>().add(mesh);
    world
        .spawn((antumbra::mesh::Mesh3d(id), material, transform))
        .id()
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

/// The shadow tests' stage: a 20 m grey plane, a red sphere of radius 1 m floating at
/// y = 1.5 m (`segments` = (longitude, latitude) of its UV mesh) and a 0.8 m cube beside it.
/// Returns the sphere.
pub fn spawn_sphere_and_cube_over_plane(world: &mut World, segments: (u32, u32)) -> Entity {
    spawn_mesh(
        world,
        primitives::plane(20.0, 20.0),
        lambert(0.7),
        Transform::default(),
    );
    let ball = Material {
        base_color: Vec4::new(0.9, 0.3, 0.2, 1.0),
        roughness: 0.6,
        ..Default::default()
    };
    let sphere = spawn_mesh(
        world,
        primitives::uv_sphere(1.0, segments.0, segments.1),
        ball,
        Transform::from_translation(Vec3::new(0.0, 1.5, 0.0)),
    );
    spawn_mesh(
        world,
        primitives::cuboid(Vec3::splat(0.8)),
        lambert(0.5),
        Transform::from_translation(Vec3::new(-2.2, 0.4, 0.8)),
    );
    sphere
}

/// The shadow stage's spot light: 2000 cd, 15 m range, cone 30°/45°, above the stage at
/// (1.5, 5, 1) looking at the origin (add `ShadowSettings` for its shadows).
pub fn stage_spot() -> (SpotLight, Transform) {
    (
        SpotLight {
            intensity: LuminousIntensity::Candela(2000.0),
            range_m: 15.0,
            inner_angle_rad: 30f32.to_radians(),
            outer_angle_rad: 45f32.to_radians(),
            ..Default::default()
        },
        Transform::looking_at(Vec3::new(1.5, 5.0, 1.0), Vec3::ZERO, Vec3::Y),
    )
}

/// Runs the schedule, renders and returns the linear radiance image.
pub fn render_hdr(world: &mut World, schedule: &mut Schedule) -> HdrImage {
    schedule.run(world);
    let size = world.resource::<ViewportSize>().0;
    let mut r = renderer();
    r.render_world_to_image(world, size.x, size.y)
        .expect("render");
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

/// The project's assets folder.
pub fn assets_dir() -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../assets")
}

/// Loads a RON scene from `assets/scenes/` into a fresh world with the plugin.
pub fn load_scene(name: &str, size: UVec2) -> (World, Schedule) {
    let (mut world, schedule) = world(size);
    let path = assets_dir().join("scenes").join(name);
    let desc = antumbra::scene::load_scene_file(&path).unwrap_or_else(|e| panic!("{e}"));
    antumbra::scene::spawn_scene(&mut world, &desc, &assets_dir().join("scenes"))
        .unwrap_or_else(|e| panic!("{e}"));
    (world, schedule)
}

/// FLIP mean of `actual` against `tests/golden/<name>.png`. On failure (or with
/// `ANTUMBRA_BLESS=1`, which rewrites the golden) writes `<name>-actual.png` and
/// `<name>-difference.png` (the FLIP map, magma) next to the golden.
pub fn check_golden(name: &str, actual: &image::RgbaImage, max_flip_mean: f32) -> f32 {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("golden");
    let golden_path = dir.join(format!("{name}.png"));
    if std::env::var("ANTUMBRA_BLESS").is_ok_and(|v| v == "1") {
        actual.save(&golden_path).expect("write golden");
    }
    let golden = image::open(&golden_path)
        .unwrap_or_else(|e| {
            panic!(
                "{}: {e} (run with ANTUMBRA_BLESS=1 to create it from this run)",
                golden_path.display()
            )
        })
        .to_rgba8();
    assert_eq!(
        golden.dimensions(),
        actual.dimensions(),
        "{name}: golden size differs"
    );
    let (w, h) = actual.dimensions();
    let error = flip_map(&golden, actual);
    let mean = nv_flip::FlipPool::from_image(&error).mean();
    if mean > max_flip_mean {
        actual.save(dir.join(format!("{name}-actual.png"))).ok();
        let diff = error.apply_color_lut(&nv_flip::magma_lut());
        image::RgbImage::from_raw(w, h, diff.to_vec())
            .map(|d| d.save(dir.join(format!("{name}-difference.png"))));
        panic!(
            "{name}: FLIP mean {mean:.5} > {max_flip_mean} (wrote {name}-actual.png and {name}-difference.png in tests/golden)"
        );
    }
    mean
}

/// FLIP error map of `test` against `reference` (same size, sRGB 8-bit).
pub fn flip_map(reference: &image::RgbaImage, test: &image::RgbaImage) -> nv_flip::FlipImageFloat {
    let rgb = |img: &image::RgbaImage| {
        img.pixels()
            .flat_map(|p| [p[0], p[1], p[2]])
            .collect::<Vec<u8>>()
    };
    let (w, h) = reference.dimensions();
    nv_flip::flip(
        nv_flip::FlipImageRgb8::with_data(w, h, &rgb(reference)),
        nv_flip::FlipImageRgb8::with_data(w, h, &rgb(test)),
        nv_flip::DEFAULT_PIXELS_PER_DEGREE,
    )
}

/// Mean FLIP of `test` against `reference`.
pub fn flip_mean(reference: &image::RgbaImage, test: &image::RgbaImage) -> f32 {
    nv_flip::FlipPool::from_image(&flip_map(reference, test)).mean()
}

/// Runs the schedule, renders in `mode` and returns the linear radiance image.
pub fn render_hdr_mode(
    world: &mut World,
    schedule: &mut Schedule,
    mode: antumbra::render::RenderMode,
) -> HdrImage {
    schedule.run(world);
    let size = world.resource::<ViewportSize>().0;
    let mut r = renderer();
    r.set_mode(mode);
    r.render_world_to_image(world, size.x, size.y)
        .expect("render");
    let img = r.read_hdr().expect("hdr readback");
    r.set_mode(antumbra::render::RenderMode::Forward);
    img
}

/// The mirror tests' random inputs: xorshift32, 24-bit uniform floats in [0, 1). Seeded per
/// test, so the inputs (and the tolerances measured on them) are the same every run.
pub struct MirrorRng(pub u32);

impl MirrorRng {
    pub fn uniform(&mut self) -> f32 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 17;
        self.0 ^= self.0 << 5;
        (self.0 >> 8) as f32 / 16_777_216.0
    }

    pub fn range(&mut self, lo: f32, hi: f32) -> f32 {
        lo + (hi - lo) * self.uniform()
    }

    /// A uniformly distributed unit vector (rejection from the cube).
    pub fn unit(&mut self) -> glam::Vec3 {
        loop {
            let v = glam::Vec3::new(self.uniform(), self.uniform(), self.uniform()) * 2.0 - 1.0;
            if v.length_squared() > 1e-4 && v.length_squared() <= 1.0 {
                return v.normalize();
            }
        }
    }
}

/// Runs a mirror test's compute shader (`wgsl`, composed like the renderer's, entry `main`,
/// group 0: binding 0 the inputs, binding 1 one output per input, 64 per workgroup) on the
/// shared renderer's device and reads the outputs back.
pub fn run_mirror_kernel<I: bytemuck::Pod, O: bytemuck::Pod>(
    label: &str,
    wgsl: &'static str,
    samples: &[I],
) -> Vec<O> {
    run_mirror_kernel_with(label, wgsl, samples, false)
}

/// [`run_mirror_kernel`] with, when `ltc`, the area lights' LTC table at group 0 binding
/// `antumbra::render::shaping::LTC_BINDING` (as the renderer uploads it).
pub fn run_mirror_kernel_with<I: bytemuck::Pod, O: bytemuck::Pod>(
    label: &str,
    wgsl: &'static str,
    samples: &[I],
    ltc: bool,
) -> Vec<O> {
    use wgpu::util::DeviceExt;
    let r = renderer();
    let (device, queue) = (&r.device, &r.queue);
    let source =
        antumbra::render::shaders::compose(wgsl, antumbra::render::shaders::ShaderDefs::empty());
    let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some(label),
        source: source.wgpu_source(),
    });
    let pipeline = device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
        label: Some(label),
        layout: None,
        module: &module,
        entry_point: Some("main"),
        compilation_options: Default::default(),
        cache: None,
    });
    let input = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
        label: Some("mirror samples"),
        contents: bytemuck::cast_slice(samples),
        usage: wgpu::BufferUsages::STORAGE,
    });
    let size = (samples.len() * std::mem::size_of::<O>()) as u64;
    let buffer = |label, usage| {
        device.create_buffer(&wgpu::BufferDescriptor {
            label: Some(label),
            size,
            usage,
            mapped_at_creation: false,
        })
    };
    let output = buffer(
        "mirror results",
        wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
    );
    let staging = buffer(
        "mirror staging",
        wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
    );
    let n = antumbra::shading::area::LTC_SIZE as u32;
    let table = ltc.then(|| {
        device
            .create_texture_with_data(
                queue,
                &wgpu::TextureDescriptor {
                    label: Some("mirror ltc table"),
                    size: wgpu::Extent3d {
                        width: 2 * n,
                        height: n,
                        depth_or_array_layers: 1,
                    },
                    mip_level_count: 1,
                    sample_count: 1,
                    dimension: wgpu::TextureDimension::D2,
                    format: wgpu::TextureFormat::Rgba32Float,
                    usage: wgpu::TextureUsages::TEXTURE_BINDING,
                    view_formats: &[],
                },
                wgpu::util::TextureDataOrder::LayerMajor,
                bytemuck::cast_slice(&antumbra::render::shaping::ltc_texels()),
            )
            .create_view(&Default::default())
    });
    let mut entries = vec![
        wgpu::BindGroupEntry {
            binding: 0,
            resource: input.as_entire_binding(),
        },
        wgpu::BindGroupEntry {
            binding: 1,
            resource: output.as_entire_binding(),
        },
    ];
    if let Some(view) = &table {
        entries.push(wgpu::BindGroupEntry {
            binding: antumbra::render::shaping::LTC_BINDING,
            resource: wgpu::BindingResource::TextureView(view),
        });
    }
    let group = device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some("mirror group"),
        layout: &pipeline.get_bind_group_layout(0),
        entries: &entries,
    });
    let mut enc = device.create_command_encoder(&Default::default());
    {
        let mut pass = enc.begin_compute_pass(&wgpu::ComputePassDescriptor {
            label: Some(label),
            timestamp_writes: None,
        });
        pass.set_pipeline(&pipeline);
        pass.set_bind_group(0, &group, &[]);
        pass.dispatch_workgroups((samples.len() as u32).div_ceil(64), 1, 1);
    }
    enc.copy_buffer_to_buffer(&output, 0, &staging, 0, size);
    queue.submit([enc.finish()]);
    let slice = staging.slice(..);
    slice.map_async(wgpu::MapMode::Read, |_| {});
    device
        .poll(wgpu::PollType::Wait {
            submission_index: None,
            timeout: None,
        })
        .unwrap();
    let data = slice.get_mapped_range().unwrap();
    bytemuck::cast_slice(&data).to_vec()
}

/// The world rendered by the GPU (`render_hdr`) against the CPU reference, unshadowed, one
/// sample per light, with the reference's edge mask excluded (silhouettes, where a pixel's
/// footprint straddles surfaces): what tests/accuracy.rs and tests/area_lights.rs measure.
pub fn gpu_vs_reference(
    world: &mut World,
    schedule: &mut Schedule,
) -> antumbra::metrics::CompareReport {
    use antumbra::metrics::{self, CompareOptions};
    use antumbra::reference::{self, ReferenceOptions};
    let gpu = render_hdr(world, schedule);
    let size = world.resource::<ViewportSize>().0;
    let reference = reference::render_world(
        world,
        &ReferenceOptions {
            width: size.x,
            height: size.y,
            samples_per_light: 1,
            shadows: false,
        },
    )
    .expect("reference");
    let mask = metrics::edge_mask(size.x, size.y, &reference.hit_id);
    let mut options = CompareOptions::new(reference.exposure);
    options.exclude = Some(&mask);
    metrics::compare(size.x, size.y, &reference.radiance, &gpu.rgb, &options)
}
