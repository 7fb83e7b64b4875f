//! Screen-space shadow masks (`ShadowTechnique::ScreenMask`, `render::shadow::mask`) in every
//! render mode, with a synthetic writer (`ImageMaskWriter`).
//!
//! Scene: a floor with a cube, lit by a sun whose visibility comes from a mask and by a spot
//! with ordinary PCF shadows. The mask is a pattern of 8-pixel cells holding 0, 1 or 0.5
//! (255 / 128 of 255); at every pixel the image must equal the same scene with the sun
//! unshadowed (`U`) and without the sun (`A`) mixed by the mask: `A + v·(U − A)` — v = 0
//! receives nothing from the sun, v = 1 all of it, the spot (no mask) unaffected. The cells
//! are asymmetric in x and y, so a flipped or offset pixel address fails.

use antumbra::render::RenderMode;
use antumbra::render::shadow::mask::{ImageMaskWriter, MASK_FORMAT};

use super::*;

const MASK_SIZE: UVec2 = UVec2::new(96, 64);

/// The mask value (of 255) at a pixel: cells of 8 px, (cx + 2·cy) mod 3 → 0, 255, 128.
fn pattern(x: u32, y: u32) -> u8 {
    [0, 255, 128][((x / 8 + 2 * (y / 8)) % 3) as usize]
}

/// The camera both scenes are seen from.
fn spawn_camera(world: &mut World) {
    world.spawn((
        Camera {
            exposure: Exposure::Ev100(6.0),
            ..Default::default()
        },
        Transform::looking_at(Vec3::new(0.0, 6.0, 5.0), Vec3::ZERO, Vec3::Y),
    ));
}

/// The sun: None (absent), Some(None) unshadowed, Some(Some(s)) with `s`.
fn spawn_sun(world: &mut World, sun: Option<Option<ShadowSettings>>) -> Option<Entity> {
    sun.map(|settings| {
        let light = DirectionalLight {
            illuminance_lux: 200.0,
            ..Default::default()
        };
        let at = Transform::looking_at(Vec3::new(2.0, 4.0, 1.5), Vec3::ZERO, Vec3::Y);
        match settings {
            Some(s) => world.spawn((light, at, s)).id(),
            None => world.spawn((light, at)).id(),
        }
    })
}

/// The floor-and-cube scene; `sun`: None (absent), Some(None) unshadowed, Some(Some(s)).
fn scene(sun: Option<Option<ShadowSettings>>) -> (World, Schedule, Option<Entity>) {
    let (mut world, schedule) = world(MASK_SIZE);
    spawn_mesh(
        &mut world,
        primitives::plane(30.0, 30.0),
        lambert(0.6),
        Transform::default(),
    );
    spawn_mesh(
        &mut world,
        primitives::cuboid(Vec3::splat(1.0)),
        lambert(0.4),
        Transform::from_translation(Vec3::new(0.5, 0.5, 0.0)),
    );
    spawn_camera(&mut world);
    world.spawn((
        SpotLight {
            intensity: LuminousIntensity::Candela(1500.0),
            range_m: 20.0,
            inner_angle_rad: 35f32.to_radians(),
            outer_angle_rad: 50f32.to_radians(),
            ..Default::default()
        },
        Transform::looking_at(Vec3::new(-2.0, 5.0, 1.0), Vec3::ZERO, Vec3::Y),
        pcf(),
    ));
    let sun = spawn_sun(&mut world, sun);
    (world, schedule, sun)
}

fn render(
    r: &mut Renderer,
    mode: RenderMode,
    world: &mut World,
    schedule: &mut Schedule,
) -> HdrImage {
    schedule.run(world);
    r.set_mode(mode);
    r.render_world_to_image(world, MASK_SIZE.x, MASK_SIZE.y)
        .expect("render");
    r.read_hdr().expect("hdr readback")
}

/// Largest and mean |L − expected| / mean expected L over the image.
fn mixed_error(masked: &HdrImage, unshadowed: &HdrImage, absent: &HdrImage) -> (f32, f32) {
    let lum = |c: [f32; 3]| 0.2126 * c[0] + 0.7152 * c[1] + 0.0722 * c[2];
    let n = masked.rgb.len();
    let (mut expected, mut got) = (Vec::with_capacity(n), Vec::with_capacity(n));
    for y in 0..masked.height {
        for x in 0..masked.width {
            let v = f32::from(pattern(x, y)) / 255.0;
            let (u, a) = (lum(unshadowed.at(x, y)), lum(absent.at(x, y)));
            expected.push(a + v * (u - a));
            got.push(lum(masked.at(x, y)));
        }
    }
    let mean = expected.iter().sum::<f32>() / n as f32;
    let errors: Vec<f32> = got
        .iter()
        .zip(&expected)
        .map(|(g, e)| (g - e).abs() / mean.max(1e-12))
        .collect();
    let max = errors.iter().copied().fold(0.0, f32::max);
    (max, errors.iter().sum::<f32>() / n as f32)
}

/// Every mode (and Forward, Clustered with 4× MSAA): masked = absent + v·(unshadowed −
/// absent) per pixel. The sun's share of the luminance is checked to be large (> 25 %; 0.92
/// measured), so the comparison cannot pass by the sun not mattering; the spot's share (~8 %)
/// is far above the limits, so a mask that dropped it fails too.
#[test]
fn masked_light_follows_its_mask_in_every_mode() {
    let (mut masked, mut s_masked, sun) = scene(Some(Some(ShadowSettings {
        technique: ShadowTechnique::ScreenMask,
        ..Default::default()
    })));
    let sun = sun.expect("sun spawned");
    let (mut lit, mut s_lit, _) = scene(Some(None));
    let (mut dark, mut s_dark, _) = scene(None);
    let mut r = renderer();
    r.add_shadow_mask_writer(Box::new(ImageMaskWriter::new(sun, |x, y, _, _| {
        pattern(x, y)
    })));
    let cases = RenderMode::ALL
        .iter()
        .map(|&m| (m, 1))
        .chain([(RenderMode::Forward, 4), (RenderMode::Clustered, 4)]);
    let mut failures = Vec::new();
    for (mode, msaa) in cases {
        r.set_mode(mode);
        r.set_msaa(msaa).expect("msaa");
        let m = render(&mut r, mode, &mut masked, &mut s_masked);
        let mask = r.shadow_mask().expect("a masked light has a mask texture");
        let size = mask.size();
        assert_eq!(
            (
                size.width,
                size.height,
                size.depth_or_array_layers,
                mask.format()
            ),
            (MASK_SIZE.x, MASK_SIZE.y, 1, MASK_FORMAT)
        );
        let u = render(&mut r, mode, &mut lit, &mut s_lit);
        assert!(
            r.shadow_mask().is_none(),
            "no masked light: placeholder only"
        );
        let a = render(&mut r, mode, &mut dark, &mut s_dark);
        let lum = |img: &HdrImage| img.rgb.iter().map(|c| c[1]).sum::<f32>();
        let share = 1.0 - lum(&a) / lum(&u);
        let (max, mean) = mixed_error(&m, &u, &a);
        println!("mask {mode:?} msaa {msaa}: sun share {share:.3}, max {max:.5} mean {mean:.6}");
        if share < 0.25 || max > MASK_LIMITS.0 || mean > MASK_LIMITS.1 {
            failures.push(format!(
                "{mode:?} msaa {msaa}: share {share} max {max} mean {mean}"
            ));
        }
        r.set_msaa(1).expect("msaa off");
    }
    r.clear_shadow_mask_writers();
    r.set_mode(RenderMode::Forward);
    assert!(failures.is_empty(), "{failures:#?}");
}

/// Upper bounds of (largest, mean) |ΔL| relative to the mean luminance in
/// [`masked_light_follows_its_mask_in_every_mode`]. Measured on lavapipe (2026-12), 96×64:
/// deferred lighting 0.0018 / 0.00017, tiled deferred 0.0011 / 0.00007, the other modes (and
/// MSAA) ≤ 0.00085 / 0.00007 (f16 rounding of the three HDR images; a layer read at the wrong
/// pixel or ignored errs by the sun's share, ~0.9).
const MASK_LIMITS: (f32, f32) = (0.005, 0.0005);

/// Without a writer a masked light's layer reads 1: the frame equals the unshadowed one.
#[test]
fn unwritten_mask_reads_lit() {
    let (mut masked, mut s_masked, _) = scene(Some(Some(ShadowSettings {
        technique: ShadowTechnique::ScreenMask,
        ..Default::default()
    })));
    let (mut lit, mut s_lit, _) = scene(Some(None));
    let mut r = renderer();
    r.clear_shadow_mask_writers();
    let m = render(&mut r, RenderMode::Forward, &mut masked, &mut s_masked);
    let u = render(&mut r, RenderMode::Forward, &mut lit, &mut s_lit);
    let (max, mean) = mixed_error(&m, &u, &u);
    println!("unwritten mask vs unshadowed: max {max:.5} mean {mean:.6}");
    assert!(
        max <= MASK_LIMITS.0 && mean <= MASK_LIMITS.1,
        "{max} {mean}"
    );
    // And it differs from the sun-less frame (the check above could not pass by accident).
    let (mut dark, mut s_dark, _) = scene(None);
    let a = render(&mut r, RenderMode::Forward, &mut dark, &mut s_dark);
    assert!(mixed_error(&m, &a, &a).1 > 0.1);
}

/// A half-transparent pane over an (optional) floor under one sun; `sun` as in [`scene`].
fn glass_scene(
    floor: bool,
    sun: Option<Option<ShadowSettings>>,
) -> (World, Schedule, Option<Entity>) {
    let (mut world, schedule) = world(MASK_SIZE);
    if floor {
        spawn_mesh(
            &mut world,
            primitives::plane(30.0, 30.0),
            lambert(0.6),
            Transform::default(),
        );
    }
    let mut glass = lambert(0.8);
    glass.base_color.w = 0.5;
    glass.blend = true;
    spawn_mesh(
        &mut world,
        primitives::plane(3.0, 3.0),
        glass,
        Transform::from_translation(Vec3::new(0.0, 1.5, 0.0)),
    );
    spawn_camera(&mut world);
    let sun = spawn_sun(&mut world, sun);
    (world, schedule, sun)
}

/// The transparent pass leaves masked lights unshadowed (the mask is the opaque surface's):
/// under a mask of 0 everywhere, the floor gets nothing from the sun but the pane all of it,
/// so (masked − sun-less) = (pane alone, sun − pane alone, no sun) = α × the pane's sun
/// light, in every mode. Measured on lavapipe (2026-12), 96×64 (the pane 7 % of it): largest
/// |Δ| relative to the pane's mean sun light 0.00000 in every mode (the same sums).
#[test]
fn transparent_surfaces_ignore_the_mask() {
    let masked_settings = ShadowSettings {
        technique: ShadowTechnique::ScreenMask,
        ..Default::default()
    };
    let (mut masked, mut s_masked, sun) = glass_scene(true, Some(Some(masked_settings)));
    let (mut dark, mut s_dark, _) = glass_scene(true, None);
    let (mut pane_lit, mut s_pane_lit, _) = glass_scene(false, Some(None));
    let (mut pane_dark, mut s_pane_dark, _) = glass_scene(false, None);
    let mut r = renderer();
    r.add_shadow_mask_writer(Box::new(ImageMaskWriter::new(
        sun.expect("sun"),
        |_, _, _, _| 0,
    )));
    let mut failures = Vec::new();
    for mode in RenderMode::ALL {
        let m = render(&mut r, mode, &mut masked, &mut s_masked);
        let a = render(&mut r, mode, &mut dark, &mut s_dark);
        let p1 = render(&mut r, mode, &mut pane_lit, &mut s_pane_lit);
        let p0 = render(&mut r, mode, &mut pane_dark, &mut s_pane_dark);
        let lum = |c: [f32; 3]| 0.2126 * c[0] + 0.7152 * c[1] + 0.0722 * c[2];
        let (mut want, mut got) = (Vec::new(), Vec::new());
        for i in 0..m.rgb.len() {
            want.push(lum(p1.rgb[i]) - lum(p0.rgb[i]));
            got.push(lum(m.rgb[i]) - lum(a.rgb[i]));
        }
        let pane: Vec<f32> = want.iter().copied().filter(|&w| w > 0.0).collect();
        let scale = pane.iter().sum::<f32>() / pane.len().max(1) as f32;
        let max = got
            .iter()
            .zip(&want)
            .map(|(g, w)| (g - w).abs() / scale.max(1e-12))
            .fold(0.0, f32::max);
        let coverage = pane.len() as f32 / want.len() as f32;
        println!("transparent {mode:?}: pane {coverage:.3} of the image, max {max:.5}");
        if coverage < 0.05 || max > TRANSPARENT_LIMIT {
            failures.push(format!("{mode:?}: pane {coverage} max {max}"));
        }
    }
    r.clear_shadow_mask_writers();
    r.set_mode(RenderMode::Forward);
    assert!(failures.is_empty(), "{failures:#?}");
}

/// Largest |Δ| relative to the pane's mean sun light in [`transparent_surfaces_ignore_the_mask`].
const TRANSPARENT_LIMIT: f32 = 0.005;
