//! The panel driven through egui_kittest (AccessKit queries and actions, no GPU): open it,
//! select a light, edit it through the widgets and check what reached the ECS.

use bevy_ecs::prelude::*;
use egui::accesskit::Role;
use egui_kittest::Harness;
use egui_kittest::kittest::Queryable;
use glam::Vec3;

use super::{InspectorState, LightKind, inspector_ui};
use crate::camera::Camera;
use crate::light::{LuminousIntensity, PointLight, SpotLight};
use crate::prelude::*;
use crate::render::RenderMode;

struct App {
    world: World,
    schedule: Schedule,
    state: InspectorState,
}

fn app() -> App {
    let mut world = World::new();
    let mut schedule = Schedule::default();
    crate::add_plugin(&mut world, &mut schedule);
    world.spawn((
        Camera::default(),
        Transform::looking_at(Vec3::new(0.0, 3.0, 8.0), Vec3::ZERO, Vec3::Y),
        Name::new("camera"),
    ));
    world.spawn((
        PointLight::default(),
        Transform::from_translation(Vec3::new(0.0, 1.0, 0.0)),
        Name::new("lamp"),
    ));
    world.spawn((
        SpotLight::default(),
        Transform::from_translation(Vec3::new(0.0, 50.0, 200.0)),
        Name::new("far spot"),
    ));
    schedule.run(&mut world);
    let mut state = InspectorState::new(RenderMode::Forward);
    state.open = true;
    App {
        world,
        schedule,
        state,
    }
}

fn harness<'a>() -> Harness<'a, App> {
    Harness::builder()
        .with_size(egui::vec2(520.0, 1000.0))
        .build_ui_state(
            |ui, app: &mut App| {
                inspector_ui(ui, &mut app.world, &mut app.state);
                app.schedule.run(&mut app.world);
            },
            app(),
        )
}

fn lamp(h: &mut Harness<'_, App>) -> (Entity, PointLight) {
    let world = &mut h.state_mut().world;
    let mut q = world.query::<(Entity, &PointLight, &Name)>();
    let (e, l, _) = q
        .iter(world)
        .find(|(_, _, n)| n.as_str() == "lamp")
        .unwrap();
    (e, *l)
}

#[test]
fn panel_lists_lights_with_kind_and_visibility() {
    let h = harness();
    h.get_by_label("lamp");
    h.get_by_label("far spot");
    // The spot 200 m behind the camera's view is culled, the lamp is in view.
    assert_eq!(h.query_all_by_label("visible").count(), 1);
    assert_eq!(h.query_all_by_label("culled").count(), 1);
    h.get_by_label("Select a light to edit it.");
}

#[test]
fn intensity_and_colour_edits_reach_the_ecs_and_invalid_ones_are_refused() {
    let mut h = harness();
    h.get_by_label("lamp").click();
    h.run();
    let e = lamp(&mut h).0;
    assert_eq!(h.state().state.selected, Some(e));

    h.get_by_label("Intensity").set_value_accesskit(1600.0);
    h.run();
    assert_eq!(lamp(&mut h).1.intensity, LuminousIntensity::Lumens(1600.0));

    // A negative intensity is refused: the component keeps 1600 lm, the field shows why.
    h.get_by_label("Intensity").set_value_accesskit(-5.0);
    h.run();
    assert_eq!(lamp(&mut h).1.intensity, LuminousIntensity::Lumens(1600.0));
    let msg = h
        .state()
        .state
        .field_error("intensity")
        .expect("an error")
        .to_owned();
    assert!(msg.contains("must be finite and ≥ 0"), "{msg}");
    h.get_by_label(&msg);
    assert!(!h.state().world.entity(e).contains::<InvalidLight>());

    // A good value clears the message.
    h.get_by_label("Intensity").set_value_accesskit(100.0);
    h.run();
    assert_eq!(lamp(&mut h).1.intensity, LuminousIntensity::Lumens(100.0));
    assert!(h.state().state.field_error("intensity").is_none());

    h.get_by_label("color g").set_value_accesskit(0.25);
    h.run();
    assert_eq!(lamp(&mut h).1.color, Vec3::new(1.0, 0.25, 1.0));
    h.get_by_label("color b").set_value_accesskit(f64::NAN);
    h.run();
    assert_eq!(
        lamp(&mut h).1.color,
        Vec3::new(1.0, 0.25, 1.0),
        "NaN refused"
    );
    assert!(h.state().state.field_error("color").is_some());

    h.get_by_label("Range (m)").set_value_accesskit(3.5);
    h.run();
    assert_eq!(lamp(&mut h).1.range_m, 3.5);
    // ∞ makes the range unbounded, and back to a finite window at
    // the distance where the unbounded light would have been culled.
    h.get_by_label("∞").click();
    h.run();
    assert_eq!(lamp(&mut h).1.range_m, f32::INFINITY);
    h.get_by_label("∞").click();
    h.run();
    let light = lamp(&mut h).1;
    let expected = crate::shading::unbounded_cull_radius_m(light.intensity.candela());
    assert!(light.range_m.is_finite(), "{}", light.range_m);
    assert!(
        (light.range_m - expected).abs() <= 1e-3 * expected,
        "{}",
        light.range_m
    );
    h.get_by_label("position y").set_value_accesskit(2.0);
    h.run();
    assert_eq!(
        h.state().world.get::<Transform>(e).unwrap().translation.y,
        2.0
    );
}

#[test]
fn enable_toggle_add_and_delete_through_the_panel() {
    let mut h = harness();
    h.get_by_label("lamp").click();
    h.run();
    let e = lamp(&mut h).0;
    h.get_by_label("Enabled").click();
    h.run();
    assert!(h.state().world.get::<PointLight>(e).is_none());
    assert!(h.state().world.get::<super::DisabledLight>(e).is_some());
    h.get_by_label("off");
    h.get_by_label("Enabled").click();
    h.run();
    assert!(h.state().world.get::<PointLight>(e).is_some());

    h.get_by_label(&format!("+ {}", LightKind::Spot.name()))
        .click();
    h.run();
    let selected = h.state().state.selected.unwrap();
    assert!(h.state().world.get::<SpotLight>(selected).is_some());
    h.get_by_label("Delete").click();
    h.run();
    assert!(h.state().world.get_entity(selected).is_err());
    assert_eq!(h.state().state.selected, None);
}

#[test]
fn render_mode_and_exposure_through_the_panel() {
    let mut h = harness();
    h.get_by_label("Render mode").click();
    h.run();
    h.get_by_label("tiled-deferred").click();
    h.run();
    assert_eq!(h.state().state.render_mode, RenderMode::TiledDeferred);
    h.get_by_role_and_label(Role::Slider, "Exposure")
        .set_value_accesskit(12.0);
    h.run();
    let world = &mut h.state_mut().world;
    let mut q = world.query::<&Camera>();
    let cam = q.single(world).unwrap();
    assert_eq!(cam.exposure, crate::camera::Exposure::Ev100(12.0));
}

#[test]
fn typing_a_negative_intensity_is_refused() {
    let mut h = harness();
    h.get_by_label("lamp").click();
    h.run();
    // Click the field to type into it, replace the text, press Enter.
    h.get_by_label("Intensity").click();
    h.run();
    h.key_press_modifiers(egui::Modifiers::COMMAND, egui::Key::A);
    h.get_by_label("Intensity").type_text("-250");
    h.key_press(egui::Key::Enter);
    h.run();
    assert_eq!(lamp(&mut h).1.intensity, PointLight::default().intensity);
    assert!(h.state().state.field_error("intensity").is_some());
    h.get_by_label("Intensity").click();
    h.run();
    h.key_press_modifiers(egui::Modifiers::COMMAND, egui::Key::A);
    h.get_by_label("Intensity").type_text("250");
    h.key_press(egui::Key::Enter);
    h.run();
    assert_eq!(lamp(&mut h).1.intensity, LuminousIntensity::Lumens(250.0));
    assert!(h.state().state.field_error("intensity").is_none());
}

#[test]
fn a_scene_file_error_is_shown_in_the_panel() {
    let mut h = harness();
    let msg = "scene.ron:4:71: Expected comma";
    h.state_mut().state.scene_error = Some(msg.into());
    h.run();
    h.get_by_label(&format!("Scene file not reloaded: {msg}"));
    h.state_mut().state.scene_error = None;
    h.run();
    assert!(
        h.query_by_label(&format!("Scene file not reloaded: {msg}"))
            .is_none()
    );
}

#[test]
fn shadow_settings_and_object_flags_through_the_panel() {
    use crate::shadow::{NotShadowCaster, ShadowSettings};
    let mut h = harness();
    let floor = {
        let world = &mut h.state_mut().world;
        world.init_resource::<crate::mesh::MeshStore>();
        let mesh = world
            .resource_mut::<crate::mesh::MeshStore>()
            .add(crate::mesh::primitives::plane(4.0, 4.0));
        world
            .spawn((
                crate::mesh::Mesh3d(mesh),
                crate::mesh::Material::default(),
                Transform::IDENTITY,
                Name::new("floor"),
            ))
            .id()
    };
    h.get_by_label("lamp").click();
    h.run();
    let e = lamp(&mut h).0;
    assert!(h.state().world.get::<ShadowSettings>(e).is_none());
    h.get_by_label("Casts shadows").click();
    h.run();
    let s = *h.state().world.get::<ShadowSettings>(e).expect("inserted");
    assert!(s.enabled && s == ShadowSettings::default());

    h.get_by_label("Resolution (texels)")
        .set_value_accesskit(2048.0);
    h.run();
    assert_eq!(
        h.state().world.get::<ShadowSettings>(e).unwrap().resolution,
        2048
    );
    // Below 16 texels is refused: the component keeps 2048, the reason is shown.
    h.get_by_label("Resolution (texels)")
        .set_value_accesskit(8.0);
    h.run();
    assert_eq!(
        h.state().world.get::<ShadowSettings>(e).unwrap().resolution,
        2048
    );
    h.get_by_label("resolution: must be in 16..=16384 texels, got 8");
    h.get_by_label("Normal offset (texels)")
        .set_value_accesskit(2.5);
    h.run();
    let s = *h.state().world.get::<ShadowSettings>(e).unwrap();
    assert_eq!(s.bias.normal_offset_texels, 2.5);

    h.get_by_label("Technique").click();
    h.run();
    h.get_by_label("hard").click();
    h.run();
    assert_eq!(
        h.state().world.get::<ShadowSettings>(e).unwrap().technique,
        crate::shadow::ShadowTechnique::Hard
    );
    h.run();
    h.get_by_label("Casts shadows").click();
    h.run();
    assert!(!h.state().world.get::<ShadowSettings>(e).unwrap().enabled);

    h.get_by_label("Objects (shadows)").click();
    h.run();
    h.get_by_label("casts").click();
    h.run();
    assert!(h.state().world.get::<NotShadowCaster>(floor).is_some());
    h.get_by_label("casts").click();
    h.run();
    assert!(h.state().world.get::<NotShadowCaster>(floor).is_none());
}

#[test]
fn frame_stats_history_records_cpu_and_gpu_time() {
    let mut h = harness();
    for _ in 0..3 {
        h.run();
    }
    let state = &h.state().state;
    assert!(state.cpu_ms.len() >= 3 && state.frame_ms.len() == state.cpu_ms.len());
    // The plugin's stages ran each frame (the harness runs the schedule), so CPU time is > 0.
    assert!(state.cpu_ms.max() > 0.0, "{:?}", state.cpu_ms);
    let cpu = state.cpu_ms.last().unwrap();
    assert!(
        h.query_by_label_contains(&format!("cpu {cpu:.3} ms"))
            .is_some()
    );
}

fn assets() -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../assets")
}

#[test]
fn cookie_and_ies_load_through_the_light_panel_and_bad_files_are_refused() {
    let mut h = harness();
    h.get_by_label("lamp").click();
    h.run();
    let e = lamp(&mut h).0;
    // A missing cookie file: refused with the loader's message, nothing inserted.
    h.state_mut().state.shaping.cookie_path = "/nonexistent/cookie.png".into();
    h.get_by_label("Load cookie").click();
    h.run();
    assert!(h.state().world.get::<crate::light::Cookie>(e).is_none());
    let msg = h.state().state.shaping.errors["cookie"].clone();
    assert!(msg.contains("cookie.png"), "{msg}");
    h.get_by_label(&msg);
    // A real image (a strip of six 4×4 faces written here) becomes the point light's cube
    // cookie.
    let dir = std::env::temp_dir().join(format!("antumbra_cookie_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let png = dir.join("cookie.png");
    image::RgbaImage::from_pixel(24, 4, image::Rgba([200, 100, 50, 255]))
        .save(&png)
        .unwrap();
    h.state_mut().state.shaping.cookie_path = png.display().to_string();
    h.get_by_label("Load cookie").click();
    h.run();
    assert!(
        h.state().world.get::<crate::light::Cookie>(e).is_some(),
        "{:?}",
        h.state().state.shaping.errors
    );
    h.get_by_label("Remove cookie").click();
    h.run();
    assert!(h.state().world.get::<crate::light::Cookie>(e).is_none());

    // IES: the LM-63-2002 example loads and the panel shows its max cd and lumens.
    h.state_mut().state.shaping.ies_path = assets()
        .join("profiles/lm63_2002_spec_example_typec.ies")
        .display()
        .to_string();
    h.get_by_label("Load IES").click();
    h.run();
    let profile = h
        .state()
        .world
        .get::<crate::light::LightProfile>(e)
        .cloned();
    let profile = profile.expect("profile inserted");
    h.get_by_label(&format!(
        "max {:.1} cd, {:.1} lm",
        profile.profile.max_candela(),
        profile.profile.lumens()
    ));
    h.state_mut().state.shaping.ies_path = "/nonexistent.ies".into();
    h.get_by_label("Load IES").click();
    h.run();
    assert!(h.state().state.shaping.errors["ies"].contains("nonexistent.ies"));
    assert!(
        h.state()
            .world
            .get::<crate::light::LightProfile>(e)
            .is_some(),
        "last good profile kept"
    );
    std::fs::remove_dir_all(dir).ok();
}

#[test]
fn environment_scale_and_volume_grid_are_validated_and_a_bake_fills_the_probes() {
    use crate::irradiance::IrradianceVolume;
    use crate::light::EnvironmentLight;
    let mut h = harness();
    h.state_mut().state.shaping.environment_path = assets()
        .join("textures/sky_gradient_sun.exr")
        .display()
        .to_string();
    h.get_by_label("Environment and irradiance volumes").click();
    h.run();
    h.get_by_label("Load environment").click();
    h.run();
    let env = {
        let world = &mut h.state_mut().world;
        let mut q = world.query_filtered::<Entity, With<EnvironmentLight>>();
        q.iter(world).next().expect("environment light added")
    };
    h.get_by_label("Intensity scale").set_value_accesskit(-1.0);
    h.run();
    assert_eq!(
        h.state()
            .world
            .get::<EnvironmentLight>(env)
            .unwrap()
            .intensity_scale,
        1.0
    );
    assert!(h.state().state.shaping.errors["environment"].contains("≥ 0"));
    h.get_by_label("Intensity scale").set_value_accesskit(2.5);
    h.run();
    assert_eq!(
        h.state()
            .world
            .get::<EnvironmentLight>(env)
            .unwrap()
            .intensity_scale,
        2.5
    );

    let volume = h
        .state_mut()
        .world
        .spawn((
            IrradianceVolume {
                resolution: glam::UVec3::splat(2),
                ..Default::default()
            },
            Transform::from_translation(Vec3::new(0.0, 1.0, 0.0)),
        ))
        .id();
    h.run();
    h.query_all_by_label("Grid")
        .next()
        .unwrap()
        .set_value_accesskit(1.0);
    h.run();
    assert_eq!(
        h.state()
            .world
            .get::<IrradianceVolume>(volume)
            .unwrap()
            .resolution
            .x,
        2
    );
    assert!(h.state().state.shaping.errors["volume"].contains("2–32"));
    h.get_by_label("Bake").click();
    for _ in 0..600 {
        h.run();
        if h.state()
            .world
            .get::<IrradianceVolume>(volume)
            .unwrap()
            .probes
            .is_some()
        {
            break;
        }
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    let v = h
        .state()
        .world
        .get::<IrradianceVolume>(volume)
        .unwrap()
        .clone();
    assert_eq!(v.probes.expect("baked").probes.len(), 8);
}

#[test]
fn directional_cookie_tiling_is_checked_like_the_scene_loader() {
    use super::shaping_ui::check_tiling;
    use crate::light::CookieTiling;
    let good = CookieTiling {
        scale_m: 12.0,
        scroll_m_per_s: glam::Vec2::new(0.5, 0.0),
    };
    assert_eq!(check_tiling(good), Ok(good));
    let zero = CookieTiling {
        scale_m: 0.0,
        ..good
    };
    assert!(check_tiling(zero).unwrap_err().contains("> 0 m"));
    let nan = CookieTiling {
        scroll_m_per_s: glam::Vec2::new(f32::NAN, 0.0),
        ..good
    };
    assert!(check_tiling(nan).unwrap_err().contains("finite"));
}
