//! Shader validation without a GPU (every permutation through naga), the volume meshes, and
//! `#[ignore]`d GPU checks that render the showcase in a deferred mode (PNG in /tmp) and print
//! its error against Forward and the CPU reference. Helpers are shared with deferred_lighting.

use bevy_ecs::prelude::*;
use glam::UVec2;

use super::volumes::{LightVolumes, VolumeDraw};
use super::*;
use crate::metrics::{self, CompareOptions};
use crate::render::{RenderMode, Renderer};

pub(crate) fn validate(label: &str, source: &str) {
    let module = naga::front::wgsl::parse_str(source)
        .unwrap_or_else(|e| panic!("{label}: WGSL parse error:\n{}", e.emit_to_string(source)));
    naga::valid::Validator::new(
        naga::valid::ValidationFlags::all(),
        naga::valid::Capabilities::all(),
    )
    .validate(&module)
    .unwrap_or_else(|e| panic!("{label}: validation error:\n{}", e.emit_to_string(source)));
}

#[test]
fn every_gbuffer_permutation_validates() {
    for key in GBufferKey::all() {
        validate(
            &format!("deferred gbuffer {:?}", key.features()),
            &key.source(),
        );
    }
}

#[test]
fn every_light_volume_permutation_validates() {
    // Shaped permutations: each draw with every shaping feature its kind can have.
    for kinds in crate::render::shaping::validation_kinds() {
        for draw in VolumeDraw::ALL {
            let source = LightVolumes::source_of(light_source, draw, false, kinds);
            validate(&format!("deferred light {draw:?} {kinds:?}"), &source);
            let shaped = draw.shaping_of(kinds).shaped();
            assert_eq!(source.contains("light_shaping_factor(light, p)"), shaped);
        }
    }
    for draw in VolumeDraw::ALL {
        let shadowed = LightVolumes::source_of(light_source, draw, true, Default::default());
        validate(&format!("deferred light {draw:?}+shadows"), &shadowed);
        assert!(shadowed.contains("shadow_factor(in.light"));
        let source = LightVolumes::source_of(light_source, draw, false, Default::default());
        validate(&format!("deferred light {draw:?}"), &source);
        assert!(!source.contains("shadow_atlas"));
        // One kind per module: the other kinds' code is absent.
        for other in [
            "shade_directional(light",
            "shade_point(light",
            "shade_spot(light",
        ] {
            let here = match draw {
                VolumeDraw::Directional => "shade_directional(light",
                VolumeDraw::Point => "shade_point(light",
                _ => "shade_spot(light",
            };
            assert_eq!(
                source.contains(&format!("c = {other}")),
                other == here,
                "{draw:?}"
            );
        }
    }
}

fn assets_dir() -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../assets")
}

pub(crate) fn showcase(size: UVec2) -> (World, Schedule) {
    let mut world = World::new();
    let mut schedule = Schedule::default();
    crate::add_plugin(&mut world, &mut schedule);
    world.insert_resource(crate::camera::ViewportSize(size));
    let desc =
        crate::scene::load_scene_file(assets_dir().join("scenes/showcase.ron")).expect("showcase");
    crate::scene::spawn_scene(&mut world, &desc, &assets_dir().join("scenes")).expect("spawn");
    schedule.run(&mut world);
    (world, schedule)
}

fn render(
    r: &mut Renderer,
    world: &mut World,
    mode: RenderMode,
    size: UVec2,
) -> crate::render::HdrImage {
    r.set_mode(mode);
    // Twice: the first frame after a switch must already be right, the second checks reuse.
    r.render_world_to_image(world, size.x, size.y)
        .expect("render");
    r.render_world_to_image(world, size.x, size.y)
        .expect("render");
    r.read_hdr().expect("hdr")
}

/// Saves the showcase at 640×360 in `mode` to /tmp/<mode>.png, then prints FLIP / HDR p99
/// against Forward and against the unshadowed CPU reference (192×128, edges masked).
pub(crate) fn showcase_report(mode: RenderMode) {
    let mut r = Renderer::headless().expect("adapter");
    let big = UVec2::new(640, 360);
    let (mut world, _) = showcase(big);
    r.set_mode(mode);
    let img = r
        .render_world_to_image(&mut world, big.x, big.y)
        .expect("render");
    img.save(format!("/tmp/{mode}.png")).expect("save png");
    let size = UVec2::new(192, 128);
    let (mut world, _) = showcase(size);
    let exposure = world.resource::<crate::camera::ExtractedView>().exposure;
    let forward = render(&mut r, &mut world, RenderMode::Forward, size);
    let test = render(&mut r, &mut world, mode, size);
    let vs_forward = metrics::compare(
        size.x,
        size.y,
        &forward.rgb,
        &test.rgb,
        &CompareOptions::new(exposure),
    );
    let options = crate::reference::ReferenceOptions {
        width: size.x,
        height: size.y,
        samples_per_light: 1,
        shadows: false,
    };
    let reference = crate::reference::render_world(&mut world, &options).expect("reference");
    let mask = metrics::edge_mask(size.x, size.y, &reference.hit_id);
    let mut opts = CompareOptions::new(reference.exposure);
    opts.exclude = Some(&mask);
    let fwd_ref = metrics::compare(size.x, size.y, &reference.radiance, &forward.rgb, &opts);
    let test_ref = metrics::compare(size.x, size.y, &reference.radiance, &test.rgb, &opts);
    for (name, c) in [
        ("vs forward", vs_forward),
        ("forward vs reference", fwd_ref),
        ("vs reference", test_ref),
    ] {
        println!(
            "{mode} {name}: flip_mean {:.5} hdr_rel_p99 {:.5} hdr_rel_max {:.4}",
            c.flip_mean, c.hdr_rel_p99, c.hdr_rel_max
        );
    }
    let errors = r.validation_errors();
    assert!(
        errors.lock().unwrap().is_empty(),
        "{:?}",
        errors.lock().unwrap()
    );
}

#[test]
#[ignore = "needs a GPU adapter; writes /tmp/deferred.png"]
fn deferred_showcase_png_and_error() {
    showcase_report(RenderMode::Deferred);
}

pub(crate) fn many_lights(n: usize, size: UVec2) -> (World, Schedule) {
    let mut world = World::new();
    let mut schedule = Schedule::default();
    crate::add_plugin(&mut world, &mut schedule);
    world.insert_resource(crate::camera::ViewportSize(size));
    let desc = crate::scene::many_lights_scene(n);
    crate::scene::spawn_scene(&mut world, &desc, &assets_dir().join("scenes")).expect("spawn");
    schedule.run(&mut world);
    (world, schedule)
}

/// Debug aid: `mode` against Forward on both test scenes: FLIP and HDR-rel maps (×10) in /tmp,
/// the share of pixels whose 8-bit display value differs, the mean signed luminance error.
pub(crate) fn diagnose(mode: RenderMode) {
    let mut r = Renderer::headless().expect("adapter");
    for (name, size) in [
        ("showcase", UVec2::new(256, 192)),
        ("many256", UVec2::new(256, 144)),
    ] {
        let (mut world, _) = if name == "showcase" {
            showcase(size)
        } else {
            many_lights(256, size)
        };
        let exposure = world.resource::<crate::camera::ExtractedView>().exposure;
        let forward = render(&mut r, &mut world, RenderMode::Forward, size);
        let test = render(&mut r, &mut world, mode, size);
        let c = metrics::compare_full(
            size.x,
            size.y,
            &forward.rgb,
            &test.rgb,
            &CompareOptions::new(exposure),
        );
        let a = metrics::to_rgb8(&metrics::tonemap_display(&forward.rgb, exposure));
        let b = metrics::to_rgb8(&metrics::tonemap_display(&test.rgb, exposure));
        let differing = a.chunks(3).zip(b.chunks(3)).filter(|(x, y)| x != y).count();
        let lum_bias: f32 = forward
            .rgb
            .iter()
            .zip(&test.rgb)
            .map(|(f, t)| {
                (metrics::luminance(*t) - metrics::luminance(*f))
                    / metrics::luminance(*f).max(1e-3 / exposure)
            })
            .sum::<f32>()
            / forward.rgb.len() as f32;
        println!(
            "{mode} {name}: flip {:.5} p99 {:.5} differing-8bit {:.3} mean signed rel {:+.5}",
            c.report.flip_mean,
            c.report.hdr_rel_p99,
            differing as f32 / (size.x * size.y) as f32,
            lum_bias
        );
        let img = image::GrayImage::from_fn(size.x, size.y, |x, y| {
            image::Luma([(c.flip_map[(y * size.x + x) as usize] * 2550.0).min(255.0) as u8])
        });
        img.save(format!("/tmp/{mode}-{name}-flip.png")).unwrap();
        let rel = image::GrayImage::from_fn(size.x, size.y, |x, y| {
            image::Luma([(c.hdr_rel_map[(y * size.x + x) as usize] * 2550.0).min(255.0) as u8])
        });
        rel.save(format!("/tmp/{mode}-{name}-rel.png")).unwrap();
    }
}

#[test]
#[ignore = "needs a GPU adapter; debug aid"]
fn deferred_diagnose() {
    diagnose(RenderMode::Deferred);
}

#[test]
#[ignore = "needs a GPU adapter; probes the adapter's f16 blend rounding"]
fn probe_f16_blend_rounding() {
    let ctx = crate::render::GpuContext::new_headless().expect("adapter");
    let (device, queue) = (&ctx.device, &ctx.queue);
    let texture = device.create_texture(&wgpu::TextureDescriptor {
        label: None,
        size: wgpu::Extent3d {
            width: 1,
            height: 1,
            depth_or_array_layers: 1,
        },
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format: wgpu::TextureFormat::Rgba16Float,
        usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC,
        view_formats: &[],
    });
    let view = texture.create_view(&Default::default());
    let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: None,
        source: wgpu::ShaderSource::Wgsl(
            "@vertex fn vs(@builtin(vertex_index) v: u32) -> @builtin(position) vec4<f32> {
                let uv = vec2<f32>(f32((v << 1u) & 2u), f32(v & 2u));
                return vec4<f32>(uv * 2.0 - 1.0, 0.0, 1.0);
            }
            @fragment fn fs() -> @location(0) vec4<f32> { return vec4<f32>(0.000732421875, 0.000244140625, 0.000488281, 1.000732421875); }"
                .into(),
        ),
    });
    let pipeline = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
        label: None,
        layout: None,
        vertex: wgpu::VertexState {
            module: &module,
            entry_point: Some("vs"),
            compilation_options: Default::default(),
            buffers: &[],
        },
        primitive: Default::default(),
        depth_stencil: None,
        multisample: Default::default(),
        fragment: Some(wgpu::FragmentState {
            module: &module,
            entry_point: Some("fs"),
            compilation_options: Default::default(),
            targets: &[Some(wgpu::ColorTargetState {
                format: wgpu::TextureFormat::Rgba16Float,
                blend: Some(wgpu::BlendState {
                    alpha: wgpu::BlendComponent::REPLACE,
                    ..stages::ADDITIVE
                }),
                write_mask: wgpu::ColorWrites::ALL,
            })],
        }),
        multiview_mask: None,
        cache: None,
    });
    let mut encoder = device.create_command_encoder(&Default::default());
    let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
        label: None,
        color_attachments: &[Some(wgpu::RenderPassColorAttachment {
            view: &view,
            depth_slice: None,
            resolve_target: None,
            ops: wgpu::Operations {
                load: wgpu::LoadOp::Clear(wgpu::Color {
                    r: 1.0,
                    g: 1.0,
                    b: 1.0,
                    a: 1.0,
                }),
                store: wgpu::StoreOp::Store,
            },
        })],
        ..Default::default()
    });
    pass.set_pipeline(&pipeline);
    pass.draw(0..3, 0..1);
    drop(pass);
    queue.submit([encoder.finish()]);
    let bytes = crate::render::readback::read_texture(device, queue, &texture, 8).unwrap();
    let h: &[half::f16] = bytemuck::cast_slice(&bytes[..8]);
    // rgb: 1 blended with + 0.75, 0.25, 0.5 ulp (ulp = 2^-10 at 1); alpha: 1 + 0.75 ulp stored
    // without blending. Round-to-nearest gives 1 + 2^-10 in red and alpha; lavapipe gives 1.0
    // in all four: blends and stores truncate (why split_sum.inc.wgsl and f16_nearest exist).
    let got: Vec<f32> = h.iter().map(|v| v.to_f32()).collect();
    let truncates = got[0] == 1.0 && got[3] == 1.0;
    println!(
        "f16 blend/store: {got:?} ({})",
        if truncates { "truncates" } else { "rounds" }
    );
}

/// The camera within every light's range and inside the cones of a narrow (pyramid) and a wide
/// (sphere-bounded) spot, plus a hard spot edge across the floor: volumes seen from inside.
const INSIDE_VOLUMES_RON: &str = r#"(
    camera: (position: (0, 1.5, 4), look_at: (0, 0.5, 0), fov_y_deg: 70, near_m: 0.1, exposure: Ev100(6)),
    ambient: (color: (0.5, 0.6, 1.0), intensity_nits: 2),
    lights: [
        Directional(orientation: Direction(-0.5, -1, -0.3), illuminance_lux: 200),
        Point(position: (0.5, 2, 3.5), intensity: Lumens(6000), range_m: 8),
        Spot(position: (0, 2.5, 5), orientation: LookAt(0, 0, 0), intensity: Candela(3000),
            range_m: 12, inner_angle_deg: 10, outer_angle_deg: 40),
        Spot(position: (-1, 3, 4.5), orientation: LookAt(0, 0, 0), intensity: Candela(1500),
            range_m: 10, inner_angle_deg: 60, outer_angle_deg: 70),
        Spot(position: (2, 3, 1), orientation: LookAt(1, 0, -1), color: (1, 0.5, 0.2),
            intensity: Candela(4000), range_m: 6, outer_angle_deg: 25, mode: Hard),
    ],
    objects: [
        (mesh: Plane(12, 12), material: (base_color: (0.6, 0.6, 0.6), roughness: 0.5)),
        (mesh: Cube(1, 1, 1), position: (0.3, 0.5, 0), material: (base_color: (0.8, 0.3, 0.2), roughness: 0.3)),
        (mesh: Sphere(0.5), position: (-1.2, 0.5, 1), material: (base_color: (0.9, 0.8, 0.5), metallic: 1, roughness: 0.3)),
    ],
)"#;

/// `mode` against Forward with the camera inside light volumes, within FLIP mean / HDR p99.
pub(crate) fn inside_volumes_match_forward(mode: RenderMode, max_flip: f32, max_p99: f32) {
    let size = UVec2::new(160, 120);
    let mut world = World::new();
    let mut schedule = Schedule::default();
    crate::add_plugin(&mut world, &mut schedule);
    world.insert_resource(crate::camera::ViewportSize(size));
    let desc = crate::scene::load_scene_str(INSIDE_VOLUMES_RON, "inside_volumes", &assets_dir())
        .expect("scene");
    crate::scene::spawn_scene(&mut world, &desc, &assets_dir()).expect("spawn");
    schedule.run(&mut world);
    let view = world.resource::<crate::camera::ExtractedView>().clone();
    let lights = world.resource::<crate::light::FrameLights>().lights.clone();
    assert_eq!(lights.len(), 5, "no light is culled");
    for l in lights
        .iter()
        .filter(|l| l.kind != crate::gpu_types::LIGHT_DIRECTIONAL)
    {
        assert!(
            glam::Vec3::from(l.position).distance(view.position) < l.range,
            "camera inside each range"
        );
    }
    let mut r = Renderer::headless().expect("adapter");
    let forward = render(&mut r, &mut world, RenderMode::Forward, size);
    let test = render(&mut r, &mut world, mode, size);
    let c = metrics::compare(
        size.x,
        size.y,
        &forward.rgb,
        &test.rgb,
        &CompareOptions::new(view.exposure),
    );
    println!(
        "{mode} inside volumes: flip_mean {:.5} hdr_rel_p99 {:.5}",
        c.flip_mean, c.hdr_rel_p99
    );
    assert!(
        c.flip_mean <= max_flip && c.hdr_rel_p99 <= max_p99,
        "{mode}: {c:?}"
    );
}

#[test]
#[ignore = "needs a GPU adapter"]
fn deferred_camera_inside_volumes_matches_forward() {
    // Measured 0.0020 / 0.0008; the bounds are tests/modes.rs's for every mode but DL.
    inside_volumes_match_forward(RenderMode::Deferred, 0.005, 0.01);
}
