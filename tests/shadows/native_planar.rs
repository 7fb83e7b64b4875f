//! Native planar shadows in forward multi-pass and deferred (`render::shadow::planar::native`):
//! each `PlanarMode::Correct` light's additive draws (multi-pass) or its light volume
//! (deferred) stencil-tested against the receivers' shadow bit, instead of the writer putting
//! V into the screen-space mask the light shader reads. The planar tests' stage (floor and
//! platform receivers, overlapping sphere and cube shadows, a box half under the floor, a
//! `NotShadowCaster` slab), same renderer, native against mask path: the images agree (HDR
//! and ꟻLIP, bounds from the measured values) and `metrics::visibility_mismatch` against the
//! reference is unchanged, for point, spot, directional and a light 0.25 m over the floor;
//! and one frame with a native planar and a native volume light.

use antumbra::metrics::{SceneMismatch, visibility_mismatch};
use antumbra::render::RenderMode;

use super::native::{frame_in, spawn_unshadowed_neighbours};
use super::planar::stage;
use super::*;

const PLANAR_SIZE: UVec2 = UVec2::new(160, 120);

fn correct() -> ShadowSettings {
    ShadowSettings {
        technique: ShadowTechnique::Planar {
            mode: PlanarMode::Correct,
        },
        ..Default::default()
    }
}

/// One side of the comparison: the frame, how many lights each stage shadowed natively
/// (planar, volume), and the mismatch against the reference.
struct Side {
    ldr: image::RgbaImage,
    hdr: HdrImage,
    native: (u32, u32),
    mismatch: SceneMismatch,
}

fn side(
    r: &mut Renderer,
    world: &mut World,
    schedule: &mut Schedule,
    mode: RenderMode,
    native: bool,
) -> Side {
    r.set_native_stencil(native);
    let (ldr, hdr) = frame_in(r, world, schedule, mode);
    let counts = (r.native_planar_lights(), r.shadow_volume_counts().native);
    let mut run = |w: &mut World| schedule.run(w);
    let mismatch = visibility_mismatch(r, world, &mut run, PLANAR_SIZE, 1).expect("measured");
    Side {
        ldr,
        hdr,
        native: counts,
        mismatch,
    }
}

/// Native against mask path for `cases` (label, world, schedule, the native counts wanted).
fn compare(mode: RenderMode, cases: Vec<(String, World, Schedule, (u32, u32))>) {
    let mut failures = Vec::new();
    for (label, mut world, mut schedule, want) in cases {
        let mut r = renderer();
        let n = side(&mut r, &mut world, &mut schedule, mode, true);
        let m = side(&mut r, &mut world, &mut schedule, mode, false);
        r.set_native_stencil(true);
        r.set_mode(RenderMode::Forward);
        drop(r);
        let (mut largest, mut differing) = (0.0f32, 0usize);
        for (a, b) in n.hdr.rgb.iter().zip(&m.hdr.rgb) {
            let (la, lb) = (metrics::luminance(*a), metrics::luminance(*b));
            let d = (la - lb).abs() / lb.abs().max(1e-3);
            largest = largest.max(d);
            differing += usize::from(d > 1e-3);
        }
        let flip = flip_mean(&m.ldr, &n.ldr);
        let (nm, mm) = (&n.mismatch, &m.mismatch);
        println!(
            "native planar {mode:?} {label}: native (planar, volume) {:?} / mask {:?}, hdr largest rel diff {largest:.5}, pixels > 1e-3 {differing}, flip mean {flip:.5}, visibility_mismatch native {:.5} ({} of {}) mask {:.5} ({} of {})",
            n.native,
            m.native,
            nm.fraction,
            nm.mismatched,
            nm.pixels,
            mm.fraction,
            mm.mismatched,
            mm.pixels
        );
        if n.native != want || m.native != (0, 0) {
            failures.push(format!("{label}: native {:?} / {:?}", n.native, m.native));
        }
        if differing > 0 || flip > 1e-4 {
            failures.push(format!(
                "{label}: images differ: {differing} px, largest {largest}, flip {flip}"
            ));
        }
        if nm.mismatched != mm.mismatched || nm.pixels != mm.pixels || nm.fraction > 0.002 {
            failures.push(format!(
                "{label}: visibility mismatch native {} / mask {}",
                nm.line(),
                mm.line()
            ));
        }
        let shadowed = |l: &metrics::LightMismatch| {
            let n = (0..l.compared.len()).filter(|&i| l.compared[i] && l.reference_v[i] < 0.5);
            n.count() > 200
        };
        if !mm.lights.iter().all(shadowed) {
            failures.push(format!("{label}: a light with no shadow to get right"));
        }
    }
    assert!(failures.is_empty(), "{failures:#?}");
}

/// The stage under each light kind (in deferred with two unshadowed neighbours of its kind,
/// so the kind's instanced draw is split around the native light).
fn cases(mode: RenderMode) -> Vec<(String, World, Schedule, (u32, u32))> {
    ["point", "spot", "directional", "low"]
        .into_iter()
        .map(|kind| {
            let (mut world, schedule, _) = stage(kind, correct());
            if mode == RenderMode::Deferred && kind != "low" {
                spawn_unshadowed_neighbours(&mut world, kind);
            }
            (kind.to_string(), world, schedule, (1, 0))
        })
        .collect()
}

/// The stage under the planar point light and a `Volume` spot: both native in one frame
/// (each stage's stencil, one light pipeline set).
fn mixed() -> (String, World, Schedule, (u32, u32)) {
    let (mut world, schedule, _) = stage("point", correct());
    world.spawn((
        SpotLight {
            intensity: LuminousIntensity::Candela(1500.0),
            range_m: 30.0,
            radius_m: 0.0,
            inner_angle_rad: 35f32.to_radians(),
            outer_angle_rad: 50f32.to_radians(),
            ..Default::default()
        },
        Transform::looking_at(Vec3::new(-2.0, 4.5, 1.5), Vec3::ZERO, Vec3::Y),
        ShadowSettings {
            technique: ShadowTechnique::Volume,
            ..Default::default()
        },
    ));
    (
        "planar point + volume spot".to_string(),
        world,
        schedule,
        (1, 1),
    )
}

#[test]
fn native_planar_in_multipass_equals_the_mask_path() {
    let mut cases = cases(RenderMode::ForwardMultiPass);
    cases.push(mixed());
    compare(RenderMode::ForwardMultiPass, cases);
}

#[test]
fn native_planar_in_deferred_equals_the_mask_path() {
    let mut cases = cases(RenderMode::Deferred);
    cases.push(mixed());
    compare(RenderMode::Deferred, cases);
}

/// The shipped showcase with its floor a `PlanarShadowReceiver` and every shadowed light
/// switched to planar `Correct` (zero-size lights: hard shadows in the reference too): each
/// light's V on the floor against the reference, through the mask (Forward) and natively
/// (forward multi-pass, deferred), ≤ 0.2 % each (issue 17: "the shadowed showcase").
#[test]
fn showcase_with_planar_shadows_matches_the_reference() {
    let scenes = assets_dir().join("scenes");
    let mut desc =
        antumbra::scene::load_scene_file(scenes.join("showcase.ron")).expect("showcase loads");
    let floor = desc.objects.iter_mut().find(|o| o.name == "floor");
    floor.expect("the showcase has a floor").planar_receiver = Some(Default::default());
    let (mut world, mut schedule) = world(SIZE);
    antumbra::scene::spawn_scene(&mut world, &desc, &scenes).expect("showcase spawns");
    let lights: Vec<Entity> = world
        .query::<(Entity, &ShadowSettings)>()
        .iter(&world)
        .filter(|(_, s)| s.enabled)
        .map(|(e, _)| e)
        .collect();
    assert!(lights.len() >= 4, "the showcase shadows several lights");
    for &l in &lights {
        world.get_mut::<ShadowSettings>(l).unwrap().technique = correct().technique;
        if let Some(mut d) = world.get_mut::<DirectionalLight>(l) {
            d.angular_diameter_rad = 0.0;
        }
        if let Some(mut p) = world.get_mut::<PointLight>(l) {
            p.radius_m = 0.0;
        }
        if let Some(mut s) = world.get_mut::<SpotLight>(l) {
            s.radius_m = 0.0;
        }
    }
    let mut r = renderer();
    let mut failures = Vec::new();
    let modes = [
        RenderMode::Forward,
        RenderMode::ForwardMultiPass,
        RenderMode::Deferred,
    ];
    for mode in modes {
        frame_in(&mut r, &mut world, &mut schedule, mode);
        let native = r.native_planar_lights();
        let mut run = |w: &mut World| schedule.run(w);
        let m = visibility_mismatch(&mut r, &mut world, &mut run, SIZE, 1).expect("measured");
        let shadowed: usize = m
            .lights
            .iter()
            .map(|l| (0..l.compared.len()).filter(|&i| l.compared[i] && l.reference_v[i] < 0.5))
            .map(Iterator::count)
            .sum();
        println!(
            "planar showcase {mode:?}: native lights {native}, visibility_mismatch {:.5} ({} of {} px, {shadowed} shadowed in the reference)",
            m.fraction, m.mismatched, m.pixels
        );
        let want_native = if mode == RenderMode::Forward {
            0
        } else {
            lights.len() as u32
        };
        if native != want_native || m.fraction > 0.002 || m.pixels < 3000 || shadowed < 300 {
            failures.push(format!("{mode:?}: native {native}, {}", m.line()));
        }
    }
    r.set_mode(RenderMode::Forward);
    assert!(failures.is_empty(), "{failures:#?}");
}
