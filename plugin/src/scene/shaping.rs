//! Light shaping and environment in scenes: validating, loading and spawning the `cookie` /
//! `profile` fields of lights and the scene's `environment` and `irradiance_volumes`
//! (`format_shaping`).
//!
//! Consumes a `SceneDesc` and the assets root; produces `SceneError::Invalid` (entry + field,
//! located in the text by `SceneError::located`) for bad values, `SceneError::Asset` naming
//! the field and the file for missing or unreadable ones, and otherwise a [`ShapingPlan`] of loaded components that
//! `spawn` inserts only once everything else loaded too (a bad scene changes nothing).

use std::path::Path;

use bevy_ecs::prelude::*;
use glam::UVec3;

use super::SceneError;
use super::format::*;
use super::validate::{Ctx, label};
use crate::irradiance::IrradianceVolume;
use crate::light::{Cookie, CookieKind, EnvironmentLight, LightProfile};
use std::path::PathBuf;

/// Probes per axis a scene may ask for (32³ = 32 768 probes, 9 SH texels each).
pub const MAX_VOLUME_RESOLUTION: u32 = 32;

/// Checks the shaping fields (called by `validate_scene`).
pub(crate) fn validate_shaping(scene: &SceneDesc, origin: &str) -> Result<(), SceneError> {
    for (i, light) in scene.lights.iter().enumerate() {
        let cx = Ctx::item(origin, "lights", i, light.name());
        if let Some(c) = light.cookie() {
            path(&cx, "cookie.path", &c.path)?;
            if !(c.scale_m.is_finite() && c.scale_m > 0.0) {
                return Err(cx.err(
                    "cookie.scale_m",
                    format!("must be finite and > 0 m, got {}", c.scale_m),
                ));
            }
            let (x, y) = c.scroll_m_per_s;
            if !(x.is_finite() && y.is_finite()) {
                return Err(cx.err(
                    "cookie.scroll_m_per_s",
                    format!("must be finite, got ({x}, {y})"),
                ));
            }
        }
        if let Some(p) = light.profile() {
            path(&cx, "profile.path", &p.path)?;
        }
    }
    if let Some(e) = &scene.environment {
        let cx = Ctx::top(origin, "environment");
        path(&cx, "path", &e.path)?;
        if !(e.intensity_scale.is_finite() && e.intensity_scale >= 0.0) {
            return Err(cx.err(
                "intensity_scale",
                format!("must be finite and ≥ 0, got {}", e.intensity_scale),
            ));
        }
        if let WindowDesc::Hanning(s) | WindowDesc::Lanczos(s) = e.window
            && !(s.is_finite() && s > 0.0)
        {
            return Err(cx.err(
                "window",
                format!("strength must be finite and > 0, got {s}"),
            ));
        }
    }
    for (i, v) in scene.irradiance_volumes.iter().enumerate() {
        let cx = Ctx::item(origin, "irradiance_volumes", i, &v.name);
        cx.finite3("position", v.position)?;
        cx.orientation(v.position, &v.orientation)?;
        if !(v.size_m.is_finite() && v.size_m.min_element() > 0.0) {
            return Err(cx.err(
                "size_m",
                format!("every extent must be finite and > 0 m, got {}", v.size_m),
            ));
        }
        let (x, y, z) = v.resolution;
        if [x, y, z]
            .iter()
            .any(|r| !(2..=MAX_VOLUME_RESOLUTION).contains(r))
        {
            return Err(cx.err(
                "resolution",
                format!(
                    "probes per axis must be in 2..={MAX_VOLUME_RESOLUTION}, got ({x}, {y}, {z})"
                ),
            ));
        }
        if !(v.normal_offset_m.is_finite() && v.normal_offset_m >= 0.0) {
            return Err(cx.err(
                "normal_offset_m",
                format!("must be finite and ≥ 0 m, got {}", v.normal_offset_m),
            ));
        }
        if let Some(f) = &v.file {
            path(&cx, "file", f)?;
        }
    }
    Ok(())
}

fn path(cx: &Ctx, field: &str, p: &str) -> Result<(), SceneError> {
    if p.trim().is_empty() {
        Err(cx.err(field, format!("path is empty, got {p:?}")))
    } else {
        Ok(())
    }
}

/// Every shaping file the scene references: the entry naming it, the field and the path.
fn files<'a>(scene: &'a SceneDesc, origin: &'a str) -> Vec<(Ctx<'a>, &'static str, &'a str)> {
    let mut out = Vec::new();
    for (i, light) in scene.lights.iter().enumerate() {
        if let Some(c) = light.cookie() {
            let cx = Ctx::item(origin, "lights", i, light.name());
            out.push((cx, "cookie.path", c.path.as_str()));
        }
        if let Some(p) = light.profile() {
            let cx = Ctx::item(origin, "lights", i, light.name());
            out.push((cx, "profile.path", p.path.as_str()));
        }
    }
    if let Some(e) = &scene.environment {
        out.push((Ctx::top(origin, "environment"), "path", e.path.as_str()));
    }
    for (i, v) in scene.irradiance_volumes.iter().enumerate() {
        if let Some(f) = &v.file {
            let cx = Ctx::item(origin, "irradiance_volumes", i, &v.name);
            out.push((cx, "file", f.as_str()));
        }
    }
    out
}

/// Fails on the first referenced shaping file that is not a file (no decoding).
pub(crate) fn check_files_exist(
    scene: &SceneDesc,
    origin: &str,
    root: &Path,
) -> Result<(), SceneError> {
    for (cx, field, p) in files(scene, origin) {
        if let Some(problem) = not_a_file(&root.join(p)) {
            return Err(cx.asset(field, p, problem));
        }
    }
    Ok(())
}

/// Why `full` cannot be read as a file (missing, a folder), if it cannot.
pub(crate) fn not_a_file(full: &Path) -> Option<String> {
    if full.is_file() {
        None
    } else if full.is_dir() {
        Some(format!("is a folder, not a file ({})", full.display()))
    } else {
        let full: PathBuf = std::path::absolute(full).unwrap_or_else(|_| full.to_path_buf());
        Some(format!("file not found ({})", full.display()))
    }
}

/// The loaded shaping components, waiting to be spawned.
#[derive(Default)]
pub(crate) struct ShapingPlan {
    /// Per scene light (file order): its cookie and profile.
    pub lights: Vec<(Option<Cookie>, Option<LightProfile>)>,
    pub environment: Option<EnvironmentLight>,
    pub volumes: Vec<(String, IrradianceVolume, crate::transform::Transform)>,
}

/// Reads and decodes every shaping file (cookies, IES, the environment map, `.irrvol`).
pub(crate) fn prepare(scene: &SceneDesc, root: &Path) -> Result<ShapingPlan, SceneError> {
    let mut plan = ShapingPlan::default();
    // The files' reasons already start with the full path: keep only the problem.
    let problem = |e: crate::light::ShapingError| e.reason;
    for (i, light) in scene.lights.iter().enumerate() {
        let cx = Ctx::item("", "lights", i, light.name());
        let cookie = match light.cookie() {
            Some(c) => {
                let kind = match light {
                    LightDesc::Directional(_) => CookieKind::Tiled,
                    LightDesc::Point(_) => CookieKind::Cube,
                    // Area lights have no cookie (`LightDesc::cookie` is None for them).
                    LightDesc::Spot(_) | LightDesc::Rect(_) | LightDesc::Disk(_) => {
                        CookieKind::Projected
                    }
                };
                let cookie = Cookie::load(&root.join(&c.path), kind)
                    .map_err(|e| cx.asset("cookie.path", &c.path, problem(e)))?;
                Some(cookie.with_tiling(c.tiling()))
            }
            None => None,
        };
        let profile = match light.profile() {
            Some(p) => Some(
                LightProfile::load(&root.join(&p.path), p.intensity.to_component())
                    .map_err(|e| cx.asset("profile.path", &p.path, problem(e)))?,
            ),
            None => None,
        };
        plan.lights.push((cookie, profile));
    }
    if let Some(e) = &scene.environment {
        let map = crate::environment::EnvironmentMap::load(&root.join(&e.path))
            .map_err(|err| Ctx::top("", "environment").asset("path", &e.path, err.to_string()))?;
        let mut light = EnvironmentLight::new(&map, e.window.to_window(), e.diffuse);
        light.intensity_scale = e.intensity_scale;
        plan.environment = Some(light);
    }
    for (i, v) in scene.irradiance_volumes.iter().enumerate() {
        let entity = label("irradiance_volumes", i, &v.name);
        let cx = Ctx::item("", "irradiance_volumes", i, &v.name);
        let resolution = UVec3::new(v.resolution.0, v.resolution.1, v.resolution.2);
        let mut volume = IrradianceVolume {
            resolution,
            priority: v.priority,
            normal_offset_m: v.normal_offset_m,
            probes: None,
        };
        if let Some(f) = &v.file {
            let probes = crate::irradiance::file::load(&root.join(f))
                .map_err(|e| cx.asset("file", f, e.to_string()))?;
            if probes.resolution != resolution {
                return Err(cx.asset(
                    "file",
                    f,
                    format!(
                        "holds {} probes per axis, the scene's resolution is {resolution}",
                        probes.resolution
                    ),
                ));
            }
            volume = volume.with_probes(probes);
        }
        let name = if v.name.is_empty() {
            entity
        } else {
            v.name.clone()
        };
        plan.volumes.push((name, volume, v.to_transform()));
    }
    Ok(plan)
}

/// Inserts the plan: components on the spawned `lights` (file order), new entities for the
/// environment and the volumes (returned, for `SpawnedScene::shaping`).
pub(crate) fn commit(world: &mut World, plan: ShapingPlan, lights: &[Entity]) -> Vec<Entity> {
    for ((cookie, profile), &e) in plan.lights.into_iter().zip(lights) {
        let mut entity = world.entity_mut(e);
        if let Some(c) = cookie {
            entity.insert(c);
        }
        if let Some(p) = profile {
            entity.insert(p);
        }
    }
    let mut spawned = Vec::new();
    if let Some(env) = plan.environment {
        spawned.push(world.spawn((env, Name::new("environment"))).id());
    }
    for (name, volume, transform) in plan.volumes {
        spawned.push(world.spawn((volume, transform, Name::new(name))).id());
    }
    spawned
}
