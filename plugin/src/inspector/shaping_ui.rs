//! The panel's light-shaping and environment editors: a light's `Cookie` (projected for spot,
//! cube for point, tiled with tile size and scroll for directional lights) and `LightProfile`
//! (IES, point and spot), and the world's `EnvironmentLight` and `IrradianceVolume`s.
//!
//! Consumes those components and file paths typed into the panel; produces component inserts,
//! removals and field writes. Files go through the loaders scene loading uses
//! (`Cookie::load`, `LightProfile::load`, `EnvironmentLight::load`, `irradiance::file::load`),
//! so a bad file is refused with the loader's message (shown in red) and the component keeps
//! its last good value. Numbers are checked before they are written (intensity scale finite
//! and ≥ 0, window strength in [0, 1], probes per axis 2–32). The bake runs the CPU
//! reference's `bake_volume` on a thread with a progress bar and stores the probes in the
//! component (and the file, when one is named).

use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::{AtomicU32, Ordering};

use bevy_ecs::prelude::*;
use egui::{ComboBox, DragValue, RichText, Ui};
use glam::UVec3;

use super::edit::LightKind;
use super::lights_ui::ERROR_RED;
use crate::environment::Window;
use crate::irradiance::{IrradianceVolume, VolumeProbes};
use crate::light::{
    Cookie, CookieKind, CookieTiling, EnvironmentDiffuse, EnvironmentLight, LightProfile,
    ProfileIntensity,
};

/// Paths typed into the panel, refusals, and a bake in flight.
#[derive(Debug, Default)]
pub struct ShapingUi {
    /// Where files are resolved (the scene's asset root); relative paths join it.
    pub assets_root: PathBuf,
    pub cookie_path: String,
    pub ies_path: String,
    pub ies_intensity: ProfileIntensity,
    pub environment_path: String,
    pub environment_window: f32,
    pub volume_path: String,
    /// Refusals by field (`"cookie"`, `"ies"`, `"environment"`, `"volume"`).
    pub errors: std::collections::HashMap<&'static str, String>,
    bake: Option<Bake>,
}

#[derive(Debug)]
struct Bake {
    entity: Entity,
    done: Arc<AtomicU32>,
    total: u32,
    result: std::sync::mpsc::Receiver<VolumeProbes>,
}

impl ShapingUi {
    fn resolve(&self, path: &str) -> PathBuf {
        let p = PathBuf::from(path.trim());
        if p.is_absolute() {
            p
        } else {
            self.assets_root.join(p)
        }
    }

    fn result<T>(&mut self, field: &'static str, r: Result<T, String>) -> Option<T> {
        match r {
            Ok(v) => {
                self.errors.remove(field);
                Some(v)
            }
            Err(e) => {
                self.errors.insert(field, e);
                None
            }
        }
    }

    fn error(&self, ui: &mut Ui, field: &str) {
        if let Some(e) = self.errors.get(field) {
            ui.label(RichText::new(e).color(ERROR_RED));
        }
    }
}

/// A path field with a Load button; true when Load was pressed.
fn path_row(ui: &mut Ui, label: &str, path: &mut String) -> bool {
    ui.horizontal(|ui| {
        let l = ui.label(label);
        ui.add(egui::TextEdit::singleline(path).desired_width(180.0))
            .labelled_by(l.id);
        ui.button(format!("Load {label}")).clicked()
    })
    .inner
}

/// The "Cookie" block (point, spot, directional) and "IES profile" block (point, spot) of
/// the light editor.
pub(super) fn shaping_editor(
    ui: &mut Ui,
    world: &mut World,
    s: &mut ShapingUi,
    e: Entity,
    kind: LightKind,
) {
    let cookie_kind = match kind {
        LightKind::Spot => CookieKind::Projected,
        LightKind::Point => CookieKind::Cube,
        LightKind::Directional => CookieKind::Tiled,
        _ => return,
    };
    ui.separator();
    ui.label(RichText::new("Cookie").strong());
    let has_cookie = world.get::<Cookie>(e).is_some();
    ui.label(if has_cookie {
        format!("{cookie_kind:?} cookie on")
    } else {
        "no cookie".to_owned()
    });
    if path_row(ui, "cookie", &mut s.cookie_path) {
        let path = s.resolve(&s.cookie_path);
        let loaded = Cookie::load(&path, cookie_kind).map_err(|e| e.to_string());
        if let Some(c) = s.result("cookie", loaded) {
            world.entity_mut(e).insert(c);
        }
    }
    if has_cookie && ui.button("Remove cookie").clicked() {
        world.entity_mut(e).remove::<Cookie>();
    }
    if cookie_kind == CookieKind::Tiled
        && let Some(tiling) = world.get::<Cookie>(e).map(|c| c.tiling)
    {
        let mut t = tiling;
        ui.horizontal(|ui| {
            let l = ui.label("Tile size (m)");
            ui.add(DragValue::new(&mut t.scale_m).speed(0.1))
                .labelled_by(l.id);
            let l = ui.label("Scroll (m/s)");
            ui.add(DragValue::new(&mut t.scroll_m_per_s.x).speed(0.05))
                .labelled_by(l.id);
            ui.add(DragValue::new(&mut t.scroll_m_per_s.y).speed(0.05))
                .labelled_by(l.id);
        });
        if t != tiling
            && let Some(t) = s.result("cookie", check_tiling(t))
            && let Some(mut c) = world.get_mut::<Cookie>(e)
        {
            c.tiling = t;
        }
    }
    s.error(ui, "cookie");
    if cookie_kind == CookieKind::Tiled {
        return; // IES profiles shape point and spot lights only
    }

    ui.label(RichText::new("IES profile").strong());
    if let Some(p) = world.get::<LightProfile>(e) {
        ui.label(format!(
            "max {:.1} cd, {:.1} lm",
            p.profile.max_candela(),
            p.profile.lumens()
        ));
    } else {
        ui.label("no profile");
    }
    let current = world.get::<LightProfile>(e).map(|p| p.intensity);
    let mut intensity = current.unwrap_or(s.ies_intensity);
    ComboBox::from_label("Normalisation")
        .selected_text(intensity_name(intensity))
        .show_ui(ui, |ui| {
            for i in [
                ProfileIntensity::FromFile,
                ProfileIntensity::PeakIsLightIntensity,
            ] {
                ui.selectable_value(&mut intensity, i, intensity_name(i));
            }
        });
    s.ies_intensity = intensity;
    if current.is_some_and(|c| c != intensity)
        && let Some(mut p) = world.get_mut::<LightProfile>(e)
    {
        p.intensity = intensity;
    }
    if path_row(ui, "IES", &mut s.ies_path) {
        let path = s.resolve(&s.ies_path);
        let loaded = LightProfile::load(&path, intensity).map_err(|e| e.to_string());
        if let Some(p) = s.result("ies", loaded) {
            world.entity_mut(e).insert(p);
        }
    }
    if current.is_some() && ui.button("Remove profile").clicked() {
        world.entity_mut(e).remove::<LightProfile>();
    }
    s.error(ui, "ies");
}

fn intensity_name(i: ProfileIntensity) -> &'static str {
    match i {
        ProfileIntensity::FromFile => "absolute (file's cd)",
        ProfileIntensity::PeakIsLightIntensity => "peak = light intensity",
    }
}

fn diffuse_name(d: EnvironmentDiffuse) -> &'static str {
    match d {
        EnvironmentDiffuse::Sh9 => "SH9",
        EnvironmentDiffuse::IrradianceMap => "exact irradiance map",
        EnvironmentDiffuse::Ambient => "ambient constant",
    }
}

/// Checks a directional cookie's tiling as the scene loader does (`cookie.scale_m` > 0).
pub fn check_tiling(t: CookieTiling) -> Result<CookieTiling, String> {
    if !(t.scale_m.is_finite() && t.scale_m > 0.0) {
        return Err(format!(
            "tile size must be finite and > 0 m, got {}",
            t.scale_m
        ));
    }
    if !t.scroll_m_per_s.is_finite() {
        return Err(format!("scroll must be finite, got {}", t.scroll_m_per_s));
    }
    Ok(t)
}

/// Checks an intensity scale as loading does.
pub fn check_intensity_scale(v: f32) -> Result<f32, String> {
    if v.is_finite() && v >= 0.0 {
        Ok(v)
    } else {
        Err(format!("intensity scale must be finite and ≥ 0, got {v}"))
    }
}

/// The "Environment" section: the first `EnvironmentLight` (or a Load that adds one).
pub(super) fn environment_section(ui: &mut Ui, world: &mut World, s: &mut ShapingUi) {
    let mut q = world.query_filtered::<Entity, With<EnvironmentLight>>();
    let env = q.iter(world).next();
    if let Some(e) = env {
        let light = world.get::<EnvironmentLight>(e).expect("queried").clone();
        let mut scale = light.intensity_scale;
        ui.horizontal(|ui| {
            let l = ui.label("Intensity scale");
            if ui
                .add(DragValue::new(&mut scale).speed(0.01))
                .labelled_by(l.id)
                .changed()
                && let Some(v) = s.result("environment", check_intensity_scale(scale))
            {
                world
                    .get_mut::<EnvironmentLight>(e)
                    .expect("queried")
                    .intensity_scale = v;
            }
        });
        let mut diffuse = light.diffuse;
        ComboBox::from_label("Diffuse")
            .selected_text(diffuse_name(diffuse))
            .show_ui(ui, |ui| {
                for d in [
                    EnvironmentDiffuse::Sh9,
                    EnvironmentDiffuse::IrradianceMap,
                    EnvironmentDiffuse::Ambient,
                ] {
                    ui.selectable_value(&mut diffuse, d, diffuse_name(d));
                }
            });
        if diffuse != light.diffuse {
            world
                .get_mut::<EnvironmentLight>(e)
                .expect("queried")
                .diffuse = diffuse;
        }
    } else {
        ui.label("no environment light");
    }
    ui.horizontal(|ui| {
        let l = ui.label("Windowing (Hanning)");
        ui.add(
            DragValue::new(&mut s.environment_window)
                .speed(0.01)
                .range(0.0..=1.0),
        )
        .labelled_by(l.id);
    });
    if path_row(ui, "environment", &mut s.environment_path) {
        let path = s.resolve(&s.environment_path);
        let diffuse = env
            .and_then(|e| world.get::<EnvironmentLight>(e))
            .map_or(EnvironmentDiffuse::Sh9, |l| l.diffuse);
        let window = if s.environment_window > 0.0 {
            Window::Hanning {
                strength: s.environment_window,
            }
        } else {
            Window::None
        };
        let loaded = crate::environment::EnvironmentMap::load(&path)
            .map_err(|e| e.to_string())
            .map(|m| EnvironmentLight::new(&m, window, diffuse));
        if let Some(mut l) = s.result("environment", loaded) {
            match env {
                Some(e) => {
                    l.intensity_scale = world
                        .get::<EnvironmentLight>(e)
                        .expect("queried")
                        .intensity_scale;
                    world.entity_mut(e).insert(l);
                }
                None => {
                    world.spawn((l, crate::transform::Transform::default()));
                }
            }
        }
    }
    s.error(ui, "environment");
}

/// The "Irradiance volumes" section: each volume's box (its transform), grid, bake, file.
pub(super) fn volumes_section(ui: &mut Ui, world: &mut World, s: &mut ShapingUi) {
    poll_bake(world, s);
    let mut q = world.query::<(Entity, &IrradianceVolume, &crate::transform::Transform)>();
    let volumes: Vec<_> = q.iter(world).map(|(e, v, t)| (e, v.clone(), *t)).collect();
    if volumes.is_empty() {
        ui.label("no irradiance volumes");
    }
    for (e, v, t) in volumes {
        ui.label(format!(
            "volume {e}: box centre {:.2} size {:.2}, {} probes ({})",
            t.translation,
            t.scale,
            v.resolution,
            if v.probes.is_some() {
                "baked"
            } else {
                "not baked"
            }
        ));
        let mut res = v.resolution.to_array();
        let mut changed = false;
        ui.horizontal(|ui| {
            let l = ui.label("Grid");
            for r in &mut res {
                changed |= ui.add(DragValue::new(r)).labelled_by(l.id).changed();
            }
        });
        if changed {
            let grid = UVec3::from_array(res);
            let checked = if grid.min_element() >= 2 && grid.max_element() <= 32 {
                Ok(grid)
            } else {
                Err(format!("probes per axis must be 2–32, got {grid}"))
            };
            if let Some(g) = s.result("volume", checked)
                && let Some(mut c) = world.get_mut::<IrradianceVolume>(e)
            {
                c.resolution = g;
                c.probes = None; // the old probes no longer match the grid
            }
        }
        if let Some(b) = &s.bake {
            let done = b.done.load(Ordering::Relaxed);
            ui.add(
                egui::ProgressBar::new(done as f32 / b.total.max(1) as f32)
                    .text(format!("{done}/{} probes", b.total)),
            );
        } else if ui.button("Bake").clicked() {
            start_bake(world, s, e);
        }
        if path_row(ui, "probes", &mut s.volume_path) {
            let path = s.resolve(&s.volume_path);
            let loaded = crate::irradiance::file::load(&path).map_err(|e| e.to_string());
            if let Some(p) = s.result("volume", loaded)
                && let Some(mut c) = world.get_mut::<IrradianceVolume>(e)
            {
                *c = c.clone().with_probes(p);
            }
        }
    }
    s.error(ui, "volume");
}

fn start_bake(world: &mut World, s: &mut ShapingUi, e: Entity) {
    let Some(volume) = world.get::<IrradianceVolume>(e).cloned() else {
        return;
    };
    let Some(g) = world.get::<crate::transform::GlobalTransform>(e).copied() else {
        return;
    };
    let scene = crate::reference::ReferenceScene::from_world(world).map_err(|e| e.to_string());
    let Some(scene) = s.result("volume", scene) else {
        return;
    };
    let total = volume.resolution.max(UVec3::splat(2)).element_product();
    let done = Arc::new(AtomicU32::new(0));
    let (tx, rx) = std::sync::mpsc::channel();
    let counter = done.clone();
    std::thread::spawn(move || {
        let progress = move |n: u32, _total: u32| {
            counter.fetch_max(n, Ordering::Relaxed);
        };
        let (probes, _) = crate::reference::bake::bake_volume(
            &scene,
            glam::Mat4::from(g.0),
            volume.resolution,
            Default::default(),
            &progress,
        );
        let _ = tx.send(probes);
    });
    s.bake = Some(Bake {
        entity: e,
        done,
        total,
        result: rx,
    });
}

/// Stores a finished bake in its volume (and its file, when one is named).
fn poll_bake(world: &mut World, s: &mut ShapingUi) {
    let Some(b) = &s.bake else { return };
    let Ok(probes) = b.result.try_recv() else {
        return;
    };
    let e = b.entity;
    s.bake = None;
    if !s.volume_path.trim().is_empty() {
        let path = s.resolve(&s.volume_path);
        let saved = crate::irradiance::file::save(&path, &probes).map_err(|e| e.to_string());
        s.result("volume", saved);
    }
    if let Some(mut c) = world.get_mut::<IrradianceVolume>(e) {
        *c = c.clone().with_probes(probes);
    }
}
