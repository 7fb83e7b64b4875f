//! Transparent objects in every mode: back-to-front blending against an over-mix of opaque
//! renders, and RON `alpha` validation.

use super::*;

/// A lit floor and up to two horizontal quads above it (`quads[i]`: Some(alpha) adds quad i,
/// alpha < 1 blended, 1 opaque). Quad 0 (red, y = 1.5) is nearer the camera than quad 1
/// (blue, y = 1.0) and spawned first, so drawing in entity order would blend them wrongly.
/// A small point light reaches quad 0 but neither quad 1 nor the floor: opaque tile lists
/// (bounded by the floor's depth) would miss it.
fn transparent_scene(size: UVec2, quads: [Option<f32>; 2]) -> (World, Schedule) {
    let (mut world, schedule) = world(size);
    spawn_mesh(
        &mut world,
        primitives::plane(12.0, 12.0),
        lambert(0.7),
        Transform::default(),
    );
    let colours = [Vec4::new(0.9, 0.2, 0.1, 1.0), Vec4::new(0.1, 0.3, 0.9, 1.0)];
    let places = [Vec3::new(-0.4, 1.5, 0.0), Vec3::new(0.4, 1.0, 0.2)];
    for i in 0..2 {
        let Some(alpha) = quads[i] else { continue };
        let mut c = colours[i];
        c.w = alpha;
        spawn_mesh(
            &mut world,
            primitives::plane(2.0, 2.0),
            Material {
                base_color: c,
                roughness: 0.6,
                blend: alpha < 1.0,
                ..Default::default()
            },
            Transform::from_translation(places[i]),
        );
    }
    world.spawn((
        Camera {
            exposure: Exposure::Ev100(6.0),
            ..Default::default()
        },
        Transform::looking_at(Vec3::new(0.0, 6.0, 3.0), Vec3::ZERO, Vec3::Y),
    ));
    for (position, lumens, range_m) in [
        (Vec3::new(0.0, 4.0, 0.0), 8000.0, 12.0),
        (Vec3::new(-0.4, 2.3, 0.0), 3000.0, 1.0),
        (Vec3::new(2.5, 0.5, 1.0), 2000.0, 3.0),
    ] {
        world.spawn((
            PointLight {
                intensity: LuminousIntensity::Lumens(lumens),
                range_m,
                ..Default::default()
            },
            Transform::from_translation(position),
        ));
    }
    (world, schedule)
}

/// Transparency in every mode: two half-transparent quads over a lit floor equal the "over"
/// mix, back to front, of the renders of the floor alone and of each quad opaque, and each mode
/// matches Forward. Measured (lavapipe, 128×96): see the printout; worst |Δ| / expected p99
/// and FLIP mean vs Forward recorded in the README's render-mode section.
#[test]
fn transparent_quads_blend_back_to_front_in_every_mode() {
    let size = UVec2::new(128, 96);
    let (a0, a1) = (0.5, 0.6);
    let mut failures = Vec::new();
    for mode in RenderMode::ALL {
        let render = |quads| {
            let (mut w, mut s) = transparent_scene(size, quads);
            render_hdr_mode(&mut w, &mut s, mode)
        };
        let floor = render([None, None]);
        let q0 = render([Some(1.0), None]);
        let q1 = render([None, Some(1.0)]);
        let both = render([Some(a0), Some(a1)]);
        let (mut errors, mut covered, mut overlap) = (Vec::new(), 0, 0);
        for i in 0..floor.rgb.len() {
            let (f, b0, b1) = (floor.rgb[i], q0.rgb[i], q1.rgb[i]);
            let differs = |q: [f32; 3]| (0..3).any(|c| (q[c] - f[c]).abs() > 0.01 * f[c].max(0.01));
            let (in0, in1) = (differs(b0), differs(b1));
            covered += (in0 || in1) as u32;
            overlap += (in0 && in1) as u32;
            for c in 0..3 {
                let mut e = f[c];
                if in1 {
                    e = a1 * b1[c] + (1.0 - a1) * e;
                }
                if in0 {
                    e = a0 * b0[c] + (1.0 - a0) * e;
                }
                errors.push((both.rgb[i][c] - e).abs() / e.max(0.01));
            }
        }
        errors.sort_by(f32::total_cmp);
        let p99 = errors[errors.len() * 99 / 100];
        println!(
            "{mode}: covered {covered} overlap {overlap} px; |blend - over mix| / mix p99 {p99:.5} max {:.5}",
            errors.last().unwrap()
        );
        assert!(
            covered > 1000 && overlap > 100,
            "{mode}: quads cover {covered}, overlap {overlap}"
        );
        if p99 > 0.01 {
            failures.push(format!(
                "{mode}: blend differs from the over mix, p99 {p99}"
            ));
        }
        if mode != RenderMode::Forward {
            let (mut w, mut s) = transparent_scene(size, [Some(a0), Some(a1)]);
            failures.extend(check(
                "transparent",
                mode,
                &compare_to_forward(&mut w, &mut s, mode),
            ));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// RON `alpha`: below 1 the object is blended; outside [0, 1] the scene is refused with the
/// field named.
#[test]
fn ron_alpha_is_validated_and_makes_objects_blended() {
    let text = std::fs::read_to_string(assets_dir().join("scenes/showcase.ron")).unwrap();
    let crate_material = "material: (base_color: (0.6, 0.4, 0.25), roughness: 0.7)";
    assert!(text.contains(crate_material));
    let with = |alpha: &str| {
        text.replace(
            crate_material,
            &format!("material: (base_color: (0.6, 0.4, 0.25), roughness: 0.7, alpha: {alpha})"),
        )
    };
    let root = assets_dir().join("scenes");
    let err = antumbra::scene::load_scene_str(&with("1.5"), "t.ron", &root).unwrap_err();
    assert!(err.to_string().contains("material.alpha"), "{err}");
    let desc = antumbra::scene::load_scene_str(&with("0.4"), "t.ron", &root).unwrap();
    let m = desc
        .objects
        .iter()
        .find(|o| o.name == "crate")
        .and_then(|o| o.material.as_ref())
        .unwrap()
        .to_component();
    assert!(m.blend && m.base_color.w == 0.4);
    assert!(
        !antumbra::scene::MaterialDesc::default()
            .to_component()
            .blend
    );
}
