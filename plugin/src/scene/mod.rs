//! Scenes: a RON scene format, its loader, glTF import and the benchmark scene generator.
//! Feature `scene` (on by default); the file watcher `watch` needs `hot-reload`.
//!
//! Consumes RON text (or a file) plus an assets root; produces a validated [`SceneDesc`], and
//! from it entities and store entries in a `World` ([`spawn_scene`] → [`SpawnedScene`]).
//!
//! ```text
//! showcase.ron ──load_scene_str──▶ SceneDesc (parsed, validated, assets exist)
//!              ──spawn_scene────▶ glTF/images loaded ──▶ MeshStore, TextureStore, entities
//! ```
//!
//! # Format
//!
//! A scene is one `SceneDesc` struct (the outer name is optional). Units are in the field
//! names: metres (`_m`), degrees (`_deg`), lux, lumens/candela, nits. Colours are linear RGB,
//! not sRGB. Vectors are tuples `(x, y, z)`; +Y is up, cameras and lights face −Z. Numbers may
//! be written without a decimal point. Every field has a default (listed on the types in
//! [`mod@format`]) except `camera` and an object's `mesh`; unknown fields are errors.
//!
//! The loader enables two RON extensions, so no `#![enable(...)]` line is needed:
//! `unwrap_variant_newtypes` (write `Point(name: "a", ...)`, not `Point((name: "a", ...))`)
//! and `implicit_some` (write `ambient: (...)` or `node: "Shaft"`, not `Some(...)`).
//!
//! - `camera`: `position`, `look_at` (≠ `position`), `fov_y_deg`, `near_m`, `exposure:
//!   Ev100(f)` (scale = 1/(1.2·2^EV100)) or `Multiplier(f)`.
//! - `ambient`: `color`, `intensity_nits`.
//! - `lights`: `Directional(...)` (`illuminance_lux`, `angular_diameter_deg`), `Point(...)`
//!   and `Spot(...)` (`intensity: Lumens(f)` with cd = lm/4π, or `Candela(f)`; `range_m`
//!   (`inf`: unbounded, pure inverse-square), `radius_m`; spots also `inner_angle_deg` ≤
//!   `outer_angle_deg` < 90 and `mode: Hard|Smooth`), `Rect(...)` (`width_m`, `height_m`) and
//!   `Disk(...)` (`radius_m`): one-sided area lights emitting along their orientation, with
//!   `intensity: Lumens(f)` (L = Φ / (π·A)) or `Nits(f)` and `range_m` (from the emitter).
//!   All have `name`, `color`, `position`; all but point lights an `orientation`.
//! - `orientation` (lights and objects): `LookAt(x, y, z)` (a target point), `Direction(x, y,
//!   z)` or `YawPitchRollDeg(yaw, pitch, roll)`; see [`Orientation`]. Default: facing −Z.
//! - `objects`: `name`, `mesh`, `material`, `position`, `orientation`, `scale`. `mesh` is
//!   `Plane(size_x_m, size_z_m)`, `Cube(x_m, y_m, z_m)`, `Sphere(radius_m)` or
//!   `Gltf(path: "models/x.glb", node: "Name", import_lights: false)`. `material` has
//!   `base_color`, `metallic`, `roughness`, `reflectance` (all in [0, 1]), `emissive_nits` and
//!   `base_color_texture: "textures/x.png"`; a `Gltf` object without one keeps the file's.
//!
//! ```ron
//! (
//!     camera: (position: (0, 4, 11), look_at: (0, 1, 0), fov_y_deg: 60, exposure: Ev100(12)),
//!     ambient: (color: (0.6, 0.7, 1.0), intensity_nits: 300),
//!     lights: [
//!         Directional(name: "sun", orientation: Direction(-0.6, -0.35, -0.7), illuminance_lux: 20000),
//!         Point(name: "lamp", position: (2, 1.5, 0), color: (1, 0.6, 0.3),
//!               intensity: Lumens(3000), range_m: 6, radius_m: 0.05),
//!         Spot(name: "spot", position: (0, 4, 2), orientation: LookAt(0, 0, 0),
//!              intensity: Candela(4000), range_m: 8, inner_angle_deg: 15, outer_angle_deg: 25,
//!              mode: Hard),
//!     ],
//!     objects: [
//!         (name: "floor", mesh: Plane(12, 12), material: (base_color: (0.5, 0.5, 0.5), roughness: 0.9)),
//!         (name: "ball", mesh: Sphere(0.5), position: (0, 0.5, 0),
//!          material: (base_color: (0.9, 0.6, 0.2), metallic: 1, roughness: 0.3)),
//!         (name: "pillar", mesh: Gltf(path: "models/pillar.glb"), position: (-3, 0, -2),
//!          orientation: YawPitchRollDeg(45, 0, 0)),
//!     ],
//! )
//! ```
//!
//! # Asset paths
//!
//! Every file path in a scene (glTF `path`, `base_color_texture`, cookie and profile `path`,
//! the environment's `path`, a volume's `file`) is relative to one folder, the *assets root*:
//! - [`load_scene_file`] and the example game (which passes the same folder to
//!   [`spawn_scene`] and `HotReload`): the scene file's own folder ([`scene_assets_root`]);
//!   so `assets/scenes/showcase.ron` names `../models/pillar.glb`.
//! - [`load_scene_file_in`] and [`load_scene_str`]: the root the caller passes.
//!
//! [`spawn_scene`] must get the same root the scene was loaded with. Absolute paths are used
//! as they are. glTF files resolve their own buffers and images relative to themselves (glTF
//! 2.0 §3.8.3). See also `docs/scenes.md`.
//!
//! # Errors
//!
//! Every refusal names `file:line:column`, the field's path, the value and the rule:
//! `scene.ron:12:29: lights[1].cookie.path (light "lamp"): "textures/x.png": file not found`.
//! Syntax errors carry `ron`'s position; bad values and files are located by their field's
//! path in the text, structurally ([`locate`]), so duplicate or missing names cannot mislead.

// `SceneError` carries the whole position and field path of a refusal (several strings); it is
// returned on the loading path only, never per frame, so its size is not worth boxing.
#![allow(clippy::result_large_err)]

pub mod format;
mod format_area;
mod format_shaping;
pub mod gltf;
pub mod locate;
mod many_lights;
mod shaping;
mod spawn;
mod validate;
#[cfg(feature = "hot-reload")]
pub mod watch;

#[cfg(test)]
mod glb_writer;
#[cfg(test)]
mod lights_demo;
#[cfg(test)]
mod paths_tests;
#[cfg(test)]
mod pillar;
#[cfg(test)]
mod planar_tests;
#[cfg(test)]
mod position_tests;
#[cfg(test)]
mod raytraced_tests;
#[cfg(test)]
mod shaping_tests;
#[cfg(test)]
mod tests;

use std::fmt;
use std::path::{Path, PathBuf};

use ron::extensions::Extensions;

pub use format::*;
pub use many_lights::{MANY_LIGHTS_EV100, many_lights_scene};
pub use spawn::{SpawnedScene, despawn_scene, spawn_scene};
pub use validate::validate_scene;
#[cfg(feature = "hot-reload")]
pub use watch::{HotReload, ReloadEvent, SceneWatcher};

/// Why a scene could not be loaded or spawned. `origin` (the scene file name) is empty for
/// errors from [`spawn_scene`], which sees only the `SceneDesc`; so is `at` (see
/// [`SceneError::located`]).
#[derive(Clone, Debug, PartialEq)]
pub enum SceneError {
    /// The scene file could not be read.
    Io { path: String, message: String },
    /// Bad RON: syntax, a wrong type, an unknown or missing field (1-based line and column).
    Syntax {
        origin: String,
        line: usize,
        column: usize,
        field: Option<String>,
        message: String,
    },
    /// A value that parses but cannot be spawned. `entity` is the entry's path (`camera`,
    /// `ambient`, `environment`, `lights[2]`, `objects[0]`, `irradiance_volumes[1]`), `name`
    /// its `name` (empty if none), `field` the scene-format field inside it (`cookie.scale_m`),
    /// `reason` the rule and the value found; `at` the 1-based line and column of the field.
    Invalid {
        origin: String,
        at: Option<(usize, usize)>,
        entity: String,
        name: String,
        field: String,
        reason: String,
    },
    /// A file the scene names (`field`, e.g. `cookie.path`, holding `path`) is missing, not a
    /// file, or malformed (`problem`); the other fields as for `Invalid`.
    Asset {
        origin: String,
        at: Option<(usize, usize)>,
        entity: String,
        name: String,
        field: String,
        path: String,
        problem: String,
    },
}

impl SceneError {
    /// The field's path in the document, `lights[2].cookie.path` (values and files only).
    pub fn field_path(&self) -> Option<String> {
        match self {
            SceneError::Invalid { entity, field, .. } | SceneError::Asset { entity, field, .. } => {
                Some(if field.is_empty() {
                    entity.clone()
                } else {
                    format!("{entity}.{field}")
                })
            }
            _ => None,
        }
    }

    /// Fills in the position of the field (from the scene's `text`, by its structure: see
    /// [`locate::locate_path`]) where it is not known yet.
    pub fn located(mut self, text: &str) -> Self {
        let path = self.field_path();
        if let (SceneError::Invalid { at, .. } | SceneError::Asset { at, .. }, Some(path)) =
            (&mut self, path)
            && at.is_none()
        {
            *at = locate::locate_path(text, &path);
        }
        self
    }

    /// Sets the origin (the file name) where it is empty (errors from [`spawn_scene`]).
    pub fn with_origin(mut self, name: &str) -> Self {
        if let SceneError::Invalid { origin, .. } | SceneError::Asset { origin, .. } = &mut self
            && origin.is_empty()
        {
            *origin = name.to_owned();
        }
        self
    }
}

/// `origin:line:column: ` (the parts that are known), then `lights[2].cookie.path (light
/// "lamp")`.
fn write_subject(
    f: &mut fmt::Formatter<'_>,
    origin: &str,
    at: Option<(usize, usize)>,
    path: &str,
    name: &str,
) -> fmt::Result {
    match (origin.is_empty(), at) {
        (false, Some((line, col))) => write!(f, "{origin}:{line}:{col}: ")?,
        (false, None) => write!(f, "{origin}: ")?,
        (true, Some((line, col))) => write!(f, "{line}:{col}: ")?,
        (true, None) => {}
    }
    write!(f, "{path}")?;
    if !name.is_empty() {
        let kind = match path.split('[').next() {
            Some("lights") => "light",
            Some("objects") => "object",
            Some("irradiance_volumes") => "volume",
            _ => "entry",
        };
        write!(f, " ({kind} \"{name}\")")?;
    }
    Ok(())
}

impl fmt::Display for SceneError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let path = self.field_path().unwrap_or_default();
        match self {
            SceneError::Io { path, message } => write!(f, "{path}: cannot read scene: {message}"),
            SceneError::Syntax {
                origin,
                line,
                column,
                message,
                ..
            } => write!(f, "{origin}:{line}:{column}: {message}"),
            SceneError::Invalid {
                origin,
                at,
                name,
                reason,
                ..
            } => {
                write_subject(f, origin, *at, &path, name)?;
                write!(f, ": {reason}")
            }
            SceneError::Asset {
                origin,
                at,
                name,
                path: file,
                problem,
                ..
            } => {
                write_subject(f, origin, *at, &path, name)?;
                write!(f, ": {file:?}: {problem}")
            }
        }
    }
}

impl std::error::Error for SceneError {}

/// The error as `file:line:column: …`: syntax errors carry their position; a bad value or file
/// is located by its field's path in `text` ([`SceneError::located`], structural); `file: …`
/// only where nothing of the path is written.
pub fn with_position(text: &str, origin: &str, e: &SceneError) -> String {
    e.clone().with_origin(origin).located(text).to_string()
}

fn ron_options() -> ron::Options {
    ron::Options::default()
        .with_default_extension(Extensions::UNWRAP_VARIANT_NEWTYPES | Extensions::IMPLICIT_SOME)
}

/// Parses and validates a scene. `origin` names the text in messages (`showcase.ron:12:5: ...`);
/// asset paths are checked to be files under `assets_root` (they are decoded by
/// [`spawn_scene`]). Every error carries the line and column of the field at fault.
pub fn load_scene_str(
    text: &str,
    origin: &str,
    assets_root: &Path,
) -> Result<SceneDesc, SceneError> {
    let scene: SceneDesc = ron_options()
        .from_str(text)
        .map_err(|e| syntax_error(origin, e))?;
    validate_scene(&scene, origin)
        .and_then(|()| spawn::check_assets_exist(&scene, origin, assets_root))
        .map_err(|e| e.located(text))?;
    Ok(scene)
}

/// [`load_scene_str`] on a file, its asset paths relative to the file's own folder
/// ([`scene_assets_root`]); spawn the result with that same root.
pub fn load_scene_file(path: impl AsRef<Path>) -> Result<SceneDesc, SceneError> {
    let path = path.as_ref();
    load_scene_file_in(path, &scene_assets_root(path))
}

/// The folder a scene file's asset paths are relative to when the caller names no assets
/// root: the file's own folder (`.` for a bare file name). [`load_scene_file`], the example
/// game and hot reload all use it, so a scene that loads in one loads in the others.
pub fn scene_assets_root(scene_file: &Path) -> PathBuf {
    match scene_file.parent() {
        Some(dir) if !dir.as_os_str().is_empty() => dir.to_path_buf(),
        _ => PathBuf::from("."),
    }
}

/// [`load_scene_str`] on a file with an explicit assets root.
pub fn load_scene_file_in(
    path: impl AsRef<Path>,
    assets_root: &Path,
) -> Result<SceneDesc, SceneError> {
    let path = path.as_ref();
    let text = std::fs::read_to_string(path).map_err(|e| SceneError::Io {
        path: path.display().to_string(),
        message: e.to_string(),
    })?;
    load_scene_str(&text, &path.display().to_string(), assets_root)
}

/// Writes `scene` in the format [`load_scene_str`] reads (same extensions, no header).
pub fn scene_to_ron(scene: &SceneDesc) -> Result<String, ron::Error> {
    let pretty = ron::ser::PrettyConfig::new()
        .indentor("    ")
        .separate_tuple_members(false);
    ron_options().to_string_pretty(scene, pretty)
}

/// Rewords ron's errors for people editing scene files, keeping the position.
fn syntax_error(origin: &str, e: ron::error::SpannedError) -> SceneError {
    use ron::Error as E;
    let list = |alts: &[&str]| {
        alts.iter()
            .map(|a| format!("`{a}`"))
            .collect::<Vec<_>>()
            .join(", ")
    };
    let inside = |outer: &Option<String>| {
        outer
            .as_ref()
            .map(|o| format!(" in `{o}`"))
            .unwrap_or_default()
    };
    let (field, message) = match &e.code {
        E::NoSuchStructField {
            expected,
            found,
            outer,
        } => (
            Some(found.clone()),
            format!(
                "unknown field `{found}`{}, expected one of {}",
                inside(outer),
                list(expected)
            ),
        ),
        E::MissingStructField { field, outer } => (
            Some(field.to_string()),
            format!("missing field `{field}`{}", inside(outer)),
        ),
        E::DuplicateStructField { field, outer } => (
            Some(field.to_string()),
            format!("duplicate field `{field}`{}", inside(outer)),
        ),
        E::NoSuchEnumVariant {
            expected,
            found,
            outer,
        } => (
            None,
            format!(
                "unknown variant `{found}`{}, expected one of {}",
                inside(outer),
                list(expected)
            ),
        ),
        other => (None, other.to_string()),
    };
    SceneError::Syntax {
        origin: origin.to_owned(),
        line: e.span.start.line,
        column: e.span.start.col,
        field,
        message,
    }
}
