//! Pure edit logic and the ECS helpers, without egui.

use std::path::Path;

use bevy_ecs::prelude::*;
use glam::{Quat, Vec3};

use super::History;
use super::edit::*;
use super::world::*;
use crate::camera::{Camera, Exposure};
use crate::light::{LuminousIntensity, PointLight, SpotLight, SpotMode};
use crate::scene::{LightDesc, Orientation, SceneDesc, load_scene_str, scene_to_ron, spawn_scene};
use crate::transform::Transform;

#[test]
fn intensity_edit_validates_like_loading() {
    let lamp = PointLight::default();
    let ok = apply_intensity_edit(&lamp, 1600.0, IntensityUnit::Lumens).unwrap();
    assert_eq!(ok.intensity, LuminousIntensity::Lumens(1600.0));
    let cd = apply_intensity_edit(&lamp, 50.0, IntensityUnit::Candela).unwrap();
    assert_eq!(cd.intensity, LuminousIntensity::Candela(50.0));
    for bad in [-1.0, f32::NAN, f32::INFINITY, -0.0001] {
        let err = apply_intensity_edit(&lamp, bad, IntensityUnit::Lumens).unwrap_err();
        assert_eq!(err.field, "intensity", "{bad}");
        // The same refusal the component's own validate() gives.
        let copy = PointLight {
            intensity: LuminousIntensity::Lumens(bad),
            ..lamp
        };
        assert_eq!(copy.validate().unwrap_err(), err);
    }
    assert!(apply_intensity_edit(&lamp, 10.0, IntensityUnit::Lux).is_err());
    assert_eq!(
        apply_intensity_edit(&lamp, 0.0, IntensityUnit::Lumens)
            .unwrap()
            .intensity
            .value(),
        0.0
    );
}

#[test]
fn unit_switch_keeps_the_physical_intensity() {
    for lm in [0.0f32, 1.0, 800.0, 12_566.37, 3.0e6] {
        let cd = convert_intensity(LuminousIntensity::Lumens(lm), IntensityUnit::Candela).unwrap();
        assert!((cd.value() - lm / (4.0 * std::f32::consts::PI)).abs() <= lm * 1e-6);
        assert_eq!(cd.candela(), LuminousIntensity::Lumens(lm).candela());
        let back = convert_intensity(cd, IntensityUnit::Lumens).unwrap();
        assert!(
            (back.value() - lm).abs() <= lm * 2e-7,
            "{lm} -> {cd:?} -> {back:?}"
        );
    }
    let same = convert_intensity(LuminousIntensity::Candela(5.0), IntensityUnit::Candela);
    assert_eq!(same, Some(LuminousIntensity::Candela(5.0)));
    assert_eq!(
        convert_intensity(LuminousIntensity::Candela(5.0), IntensityUnit::Lux),
        None
    );
    // Through the edit: a spot in lm becomes cd with the same candela.
    let spot = LightValue::Spot(SpotLight::default());
    let LightValue::Spot(s) =
        apply_edit(&spot, LightEdit::SwitchUnit(IntensityUnit::Candela)).unwrap()
    else {
        panic!("kind changed")
    };
    assert!((s.intensity.candela() - SpotLight::default().intensity.candela()).abs() < 1e-4);
    assert!(matches!(s.intensity, LuminousIntensity::Candela(_)));
}

#[test]
fn spot_angles_keep_inner_below_outer() {
    let spot = LightValue::Spot(SpotLight::default()); // inner 20°, outer 30°
    let err = apply_edit(&spot, LightEdit::InnerDeg(35.0)).unwrap_err();
    assert_eq!(err.field, "inner_angle");
    // A smaller outer angle pulls inner down with it.
    let LightValue::Spot(s) = apply_edit(&spot, LightEdit::OuterDeg(10.0)).unwrap() else {
        panic!()
    };
    assert!((s.outer_angle_rad - 10f32.to_radians()).abs() < 1e-7);
    assert_eq!(s.inner_angle_rad, s.outer_angle_rad);
    assert!(apply_edit(&spot, LightEdit::OuterDeg(90.0)).is_err());
    assert!(apply_edit(&spot, LightEdit::OuterDeg(0.0)).is_err());
    let LightValue::Spot(s) = apply_edit(&spot, LightEdit::SpotMode(SpotMode::Hard)).unwrap()
    else {
        panic!()
    };
    assert_eq!(s.mode, SpotMode::Hard);
}

#[test]
fn other_fields_are_validated_and_kind_checked() {
    let point = LightValue::Point(PointLight::default());
    assert!(apply_edit(&point, LightEdit::RangeM(0.0)).is_err());
    assert!(apply_edit(&point, LightEdit::RangeM(f32::NAN)).is_err());
    assert!(apply_edit(&point, LightEdit::RadiusM(-0.1)).is_err());
    assert!(apply_edit(&point, LightEdit::Color(Vec3::new(1.0, -0.1, 0.0))).is_err());
    assert!(apply_edit(&point, LightEdit::Color(Vec3::new(3.0, 0.5, 0.0))).is_ok());
    assert!(
        apply_edit(&point, LightEdit::InnerDeg(5.0)).is_err(),
        "not a point-light field"
    );
    let sun = LightValue::default_of(LightKind::Directional);
    let edit = LightEdit::Intensity {
        value: -5.0,
        unit: IntensityUnit::Lux,
    };
    assert_eq!(apply_edit(&sun, edit).unwrap_err().field, "illuminance_lux");
    let edit = LightEdit::Intensity {
        value: 5.0,
        unit: IntensityUnit::Lumens,
    };
    assert!(apply_edit(&sun, edit).is_err());
    assert!(apply_edit(&sun, LightEdit::AngularDiameterDeg(-1.0)).is_err());
}

#[test]
fn transform_and_exposure_edits() {
    let t = Transform::IDENTITY;
    assert!(apply_transform_edit(&t, TransformEdit::Position(Vec3::NAN)).is_err());
    assert!(apply_transform_edit(&t, TransformEdit::Scale(Vec3::new(1.0, 0.0, 1.0))).is_err());
    let ypr = Vec3::new(30.0, -20.0, 10.0);
    let r = apply_transform_edit(&t, TransformEdit::YawPitchRollDeg(ypr)).unwrap();
    let expected = Orientation::YawPitchRollDeg(30.0, -20.0, 10.0).rotation(Vec3::ZERO);
    assert!(r.rotation.dot(expected).abs() > 1.0 - 1e-6);
    assert!((yaw_pitch_roll_deg(r.rotation) - ypr).length() < 1e-3);
    let cam = Camera::default();
    assert!(apply_exposure_edit(&cam, Exposure::Multiplier(-1.0)).is_err());
    assert!(apply_exposure_edit(&cam, Exposure::Multiplier(f32::NAN)).is_err());
    assert_eq!(
        apply_exposure_edit(&cam, Exposure::Ev100(12.0))
            .unwrap()
            .exposure,
        Exposure::Ev100(12.0)
    );
}

#[test]
fn history_is_a_ring_buffer() {
    let mut h = History::new(3);
    assert!(h.is_empty());
    for v in 1..=5 {
        h.push(v as f32);
    }
    assert_eq!(h.iter().collect::<Vec<_>>(), vec![3.0, 4.0, 5.0]);
    assert_eq!((h.len(), h.last(), h.max()), (3, Some(5.0), 5.0));
    assert_eq!(
        (h.percentile(0.0), h.percentile(0.5), h.percentile(1.0)),
        (3.0, 4.0, 5.0)
    );
}

const SCENE: &str = r#"(
    camera: (position: (0, 4, 11), look_at: (0, 1, 0), exposure: Ev100(12)),
    ambient: (color: (0.6, 0.7, 1.0), intensity_nits: 30),
    lights: [
        Directional(name: "sun", orientation: Direction(-0.6, -0.35, -0.7), illuminance_lux: 20000),
        Point(name: "lamp", position: (2, 1.5, 0), intensity: Lumens(3000), range_m: 6),
        Spot(position: (0, 4, 2), orientation: LookAt(0, 0, 0), intensity: Candela(4000),
             inner_angle_deg: 15, outer_angle_deg: 25),
    ],
    objects: [(name: "floor", mesh: Plane(12, 12))],
)"#;

fn world_with(scene: &SceneDesc) -> World {
    let mut world = World::new();
    let mut schedule = Schedule::default();
    crate::add_plugin(&mut world, &mut schedule);
    spawn_scene(&mut world, scene, Path::new(".")).unwrap();
    schedule.run(&mut world);
    world
}

fn find(world: &mut World, name: &str) -> Entity {
    let mut q = world.query::<(Entity, &Name)>();
    q.iter(world).find(|(_, n)| n.as_str() == name).unwrap().0
}

#[test]
fn unedited_world_saves_the_scene_it_was_loaded_from() {
    let base = load_scene_str(SCENE, "t.ron", Path::new(".")).unwrap();
    let mut world = world_with(&base);
    let saved = scene_from_world(&mut world, &base, None);
    assert_eq!(saved, base, "field by field, floats exact");
    let text = scene_to_ron(&saved).unwrap();
    assert_eq!(
        load_scene_str(&text, "saved.ron", Path::new(".")).unwrap(),
        base
    );
}

#[test]
fn edits_additions_and_disabling_reach_the_saved_scene() {
    let base = load_scene_str(SCENE, "t.ron", Path::new(".")).unwrap();
    let mut world = world_with(&base);
    let lamp = find(&mut world, "lamp");
    let (value, _) = read_light(&world, lamp).unwrap();
    let edit = LightEdit::Intensity {
        value: 1234.0,
        unit: IntensityUnit::Lumens,
    };
    write_light(&mut world, lamp, apply_edit(&value, edit).unwrap());
    world.get_mut::<Transform>(lamp).unwrap().translation = Vec3::new(1.0, 2.0, 3.0);
    let spot = find(&mut world, "lights[2]");
    set_enabled(&mut world, spot, false);
    assert!(world.get::<SpotLight>(spot).is_none());
    assert!(matches!(
        read_light(&world, spot),
        Some((LightValue::Spot(_), false))
    ));
    let added = add_light(&mut world, LightKind::Point);
    let copy = duplicate_light(&mut world, lamp).unwrap();
    let list = list_lights(&mut world);
    assert_eq!(
        list.iter().find(|l| l.entity == spot).unwrap().status,
        LightStatus::Disabled
    );
    assert_eq!(list.len(), 6, "{list:?}");

    let saved = scene_from_world(&mut world, &base, None);
    let LightDesc::Point(p) = &saved.lights[1] else {
        panic!()
    };
    assert_eq!(
        (p.name.as_str(), p.position),
        ("lamp", Vec3::new(1.0, 2.0, 3.0))
    );
    assert_eq!(p.intensity, LuminousIntensity::Lumens(1234.0));
    // The disabled spot is kept (switched on), unnamed, with its LookAt.
    let LightDesc::Spot(s) = &saved.lights[2] else {
        panic!()
    };
    assert_eq!(
        (s.name.as_str(), s.orientation),
        ("", Orientation::LookAt(0.0, 0.0, 0.0))
    );
    assert_eq!(saved.lights.len(), 5);
    // New lights follow the scene's, by name.
    assert_eq!(saved.lights[3].name(), "lamp copy");
    assert_eq!(saved.lights[4].name(), "point");
    assert_eq!(saved.objects, base.objects);
    let text = scene_to_ron(&saved).unwrap();
    assert_eq!(
        load_scene_str(&text, "saved.ron", Path::new(".")).unwrap(),
        saved
    );

    // The added point light sits 1 m above where the camera looks at the ground.
    let at = world.get::<Transform>(added).unwrap().translation;
    let cam = Transform::looking_at(Vec3::new(0.0, 4.0, 11.0), Vec3::Y, Vec3::Y);
    let ground = focus_point(cam.translation, cam.forward());
    assert!(ground.y.abs() < 1e-4);
    assert!(
        (at - (ground + Vec3::Y)).length() < 1e-3,
        "{at} vs {ground}"
    );
    assert!(delete_light(&mut world, copy));
    let camera = find(&mut world, "camera");
    assert!(!delete_light(&mut world, camera), "only lights are deleted");
    set_enabled(&mut world, spot, true);
    assert!(world.get::<SpotLight>(spot).is_some());
    assert!(world.get::<DisabledLight>(spot).is_none());
}

#[test]
fn rotations_round_trip_through_yaw_pitch_roll() {
    let q = Quat::from_rotation_arc(Vec3::NEG_Z, Vec3::new(0.3, -0.8, 0.2).normalize());
    let back = rotation_from_yaw_pitch_roll_deg(yaw_pitch_roll_deg(q));
    assert!(q.dot(back).abs() > 1.0 - 1e-6);
}

#[test]
fn save_now_writes_a_file_that_loads_back() {
    let base = load_scene_str(SCENE, "t.ron", Path::new(".")).unwrap();
    let mut world = world_with(&base);
    let lamp = find(&mut world, "lamp");
    world.get_mut::<PointLight>(lamp).unwrap().range_m = 4.25;
    let path = std::env::temp_dir().join(format!("antumbra_inspector_{}.ron", std::process::id()));
    let mut state = super::InspectorState::new(crate::render::RenderMode::default());
    state.save = Some(super::SaveTarget {
        path: path.clone(),
        base: base.clone(),
    });
    state.save_now(&mut world).unwrap();
    assert!(matches!(&state.status, Some((m, false)) if m.starts_with("saved")));
    let loaded = crate::scene::load_scene_file_in(&path, Path::new(".")).unwrap();
    let _ = std::fs::remove_file(&path);
    let LightDesc::Point(p) = &loaded.lights[1] else {
        panic!()
    };
    assert_eq!(p.range_m, 4.25);
    assert_eq!(loaded.render_mode, None, "the default mode is not written");
    assert_eq!(
        state.save.as_ref().unwrap().base,
        loaded,
        "the saved scene becomes the new base"
    );
    state.render_mode = crate::render::RenderMode::Clustered;
    state.save_now(&mut world).unwrap();
    let loaded = crate::scene::load_scene_file_in(&path, Path::new(".")).unwrap();
    let _ = std::fs::remove_file(&path);
    assert_eq!(
        loaded.render_mode,
        Some(crate::render::RenderMode::Clustered)
    );
    // Nowhere to save: an error, not a panic.
    let mut none = super::InspectorState::default();
    assert!(none.save_now(&mut world).is_err());
}

/// Shadow settings and casts/receives flags edited in the world are what "Save" writes, and
/// the file loads back with them.
#[test]
fn shadow_edits_reach_the_saved_scene() {
    use crate::shadow::{NotShadowCaster, NotShadowReceiver, ShadowTechnique};
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../assets/scenes");
    let base = crate::scene::load_scene_file(root.join("showcase.ron")).unwrap();
    let mut world = World::new();
    let mut schedule = Schedule::default();
    crate::add_plugin(&mut world, &mut schedule);
    spawn_scene(&mut world, &base, &root).unwrap();
    let sun = find(&mut world, "sun");
    let settings = super::apply_shadow_edit(None, |s| {
        s.resolution = 512;
        s.technique = ShadowTechnique::Hard;
        s.cascades.count = 2;
    })
    .unwrap();
    assert!(super::apply_shadow_edit(None, |s| s.cascades.count = 9).is_err());
    world.entity_mut(sun).insert(settings);
    let floor = find(&mut world, "floor");
    super::set_shadow_flags(&mut world, floor, false, false);
    assert!(world.get::<NotShadowCaster>(floor).is_some());
    assert!(world.get::<NotShadowReceiver>(floor).is_some());
    // A game-owned light (the example's torch) is not written.
    world.spawn((
        SpotLight::default(),
        Transform::IDENTITY,
        Name::new("torch"),
        Unsaved,
    ));
    let saved = scene_from_world(&mut world, &base, None);
    assert!(saved.lights.iter().all(|l| l.name() != "torch"));
    assert_eq!(saved.lights.len(), base.lights.len());
    let text = scene_to_ron(&saved).unwrap();
    let back = load_scene_str(&text, "saved.ron", &root).unwrap();
    let sun_desc = back.lights.iter().find(|l| l.name() == "sun").unwrap();
    assert_eq!(sun_desc.shadows(), Some(&settings));
    let floor_desc = back.objects.iter().find(|o| o.name == "floor").unwrap();
    assert!(!floor_desc.casts_shadows && !floor_desc.receives_shadows);
    // Untouched objects keep casting.
    assert!(
        back.objects
            .iter()
            .find(|o| o.name == "crate")
            .unwrap()
            .casts_shadows
    );
}

/// Area lights are edited like the others: lm ↔ nits keeps the power (Φ = π·L·A), sizes and
/// ranges are validated, and a field another kind has is refused.
#[test]
fn area_light_edits_keep_the_power_and_validate() {
    use crate::light::{AreaIntensity, DiskLight, RectLight};
    let rect = LightValue::Rect(RectLight {
        intensity: AreaIntensity::Lumens(1000.0),
        width_m: 2.0,
        height_m: 0.5,
        ..Default::default()
    });
    let LightValue::Rect(r) =
        apply_edit(&rect, LightEdit::SwitchUnit(IntensityUnit::Nits)).unwrap()
    else {
        panic!("kind changed")
    };
    let AreaIntensity::Nits(l) = r.intensity else {
        panic!("{:?}", r.intensity)
    };
    assert!(
        (l * std::f32::consts::PI * 1.0 - 1000.0).abs() < 1e-2,
        "{l}"
    );
    assert_eq!(
        apply_edit(&rect, LightEdit::WidthM(0.0)).unwrap_err().field,
        "width_m"
    );
    assert_eq!(
        apply_edit(&rect, LightEdit::InnerDeg(10.0))
            .unwrap_err()
            .field,
        "inner_angle"
    );
    let disk = LightValue::Disk(DiskLight::default());
    let LightValue::Disk(d) = apply_edit(&disk, LightEdit::RadiusM(0.5)).unwrap() else {
        panic!("kind changed")
    };
    assert_eq!(d.radius_m, 0.5);
    assert!(apply_edit(&disk, LightEdit::RadiusM(-1.0)).is_err());
    assert_eq!(disk.units(), &[IntensityUnit::Lumens, IntensityUnit::Nits]);
}
