//! Semantic validation of a parsed [`SceneDesc`], before anything is spawned.
//!
//! Consumes a `SceneDesc`; produces `Ok(())` or the first problem as a `SceneError::Invalid`
//! naming the entry (`lights[2]`, its name), the scene-format field, the rule and the value
//! found (`load_scene_str` then adds the field's line and column). Physical checks
//! reuse the components' own `validate()` so the loader and the runtime refuse the same
//! values; only what those cannot see (degrees, directions, mesh sizes, scale) is checked here.

use glam::Vec3;

use super::SceneError;
use super::format::*;
use crate::camera::Exposure;
use crate::light::LightError;

/// `lights[3] "name"`, or `lights[3]` for an unnamed entry (names of spawned entities).
pub(crate) fn label(list: &str, index: usize, name: &str) -> String {
    if name.is_empty() {
        format!("{list}[{index}]")
    } else {
        format!("{list}[{index}] \"{name}\"")
    }
}

/// The entry whose fields are being checked: its path in the document and its name.
pub(crate) struct Ctx<'a> {
    pub(crate) origin: &'a str,
    pub(crate) entity: String,
    pub(crate) name: String,
}

impl<'a> Ctx<'a> {
    /// An entry that is a field of the scene (`camera`, `ambient`, `environment`).
    pub(crate) fn top(origin: &'a str, entity: &str) -> Self {
        Self {
            origin,
            entity: entity.to_owned(),
            name: String::new(),
        }
    }

    /// Entry `index` of the list `list` (`lights[2]`), named `name`.
    pub(crate) fn item(origin: &'a str, list: &str, index: usize, name: &str) -> Self {
        Self {
            origin,
            entity: format!("{list}[{index}]"),
            name: name.to_owned(),
        }
    }

    pub(crate) fn err(&self, field: &str, reason: impl Into<String>) -> SceneError {
        SceneError::Invalid {
            origin: self.origin.to_owned(),
            at: None,
            entity: self.entity.clone(),
            name: self.name.clone(),
            field: field.to_owned(),
            reason: reason.into(),
        }
    }

    /// A problem with the file `path` named by `field`.
    pub(crate) fn asset(&self, field: &str, path: &str, problem: impl Into<String>) -> SceneError {
        SceneError::Asset {
            origin: self.origin.to_owned(),
            at: None,
            entity: self.entity.clone(),
            name: self.name.clone(),
            field: field.to_owned(),
            path: path.to_owned(),
            problem: problem.into(),
        }
    }

    pub(crate) fn finite3(&self, field: &str, v: Vec3) -> Result<(), SceneError> {
        if v.is_finite() {
            Ok(())
        } else {
            Err(self.err(field, format!("must be finite, got {v}")))
        }
    }

    pub(crate) fn orientation(&self, position: Vec3, o: &Orientation) -> Result<(), SceneError> {
        let (v, what) = match *o {
            Orientation::LookAt(x, y, z) => (Vec3::new(x, y, z), "look-at target"),
            Orientation::Direction(x, y, z) => (Vec3::new(x, y, z), "direction"),
            Orientation::YawPitchRollDeg(y, p, r) => (Vec3::new(y, p, r), "yaw/pitch/roll"),
        };
        if !v.is_finite() {
            return Err(self.err("orientation", format!("{what} must be finite, got {v}")));
        }
        match *o {
            // A zero-length forward has no direction at all: the light would point nowhere.
            Orientation::LookAt(..) if (v - position).length() < 1e-6 => Err(self.err(
                "orientation",
                format!("LookAt target {v} equals the position: the direction has zero length"),
            )),
            Orientation::Direction(..) if v.length() < 1e-9 => Err(self.err(
                "orientation",
                format!("Direction must have a non-zero length, got {v}"),
            )),
            _ => Ok(()),
        }
    }

    /// Maps a component's `LightError` onto the scene-format field it came from.
    fn light(&self, e: LightError) -> SceneError {
        let field = match e.field {
            "inner_angle" => "inner_angle_deg",
            "outer_angle" => "outer_angle_deg",
            "angular_diameter_rad" => "angular_diameter_deg",
            f => f,
        };
        self.err(field, e.reason)
    }
}

/// Checks everything a scene's values must satisfy to spawn; `origin` prefixes messages.
pub fn validate_scene(scene: &SceneDesc, origin: &str) -> Result<(), SceneError> {
    validate_camera(&scene.camera, &Ctx::top(origin, "camera"))?;
    if let Some(ambient) = &scene.ambient {
        let cx = Ctx::top(origin, "ambient");
        ambient.to_component().validate().map_err(|e| cx.light(e))?;
    }
    for (i, light) in scene.lights.iter().enumerate() {
        validate_light(light, &Ctx::item(origin, "lights", i, light.name()))?;
    }
    for (i, object) in scene.objects.iter().enumerate() {
        validate_object(object, &Ctx::item(origin, "objects", i, &object.name))?;
    }
    super::shaping::validate_shaping(scene, origin)
}

fn validate_camera(c: &CameraDesc, cx: &Ctx) -> Result<(), SceneError> {
    cx.finite3("position", c.position)?;
    cx.finite3("look_at", c.look_at)?;
    if (c.look_at - c.position).length() < 1e-6 {
        return Err(cx.err(
            "look_at",
            format!(
                "equals position {}: the view direction has zero length",
                c.position
            ),
        ));
    }
    if !(c.fov_y_deg.is_finite() && c.fov_y_deg > 0.0 && c.fov_y_deg < 180.0) {
        return Err(cx.err(
            "fov_y_deg",
            format!("must be in (0, 180) degrees, got {}", c.fov_y_deg),
        ));
    }
    if !(c.near_m.is_finite() && c.near_m > 0.0) {
        return Err(cx.err(
            "near_m",
            format!("must be finite and > 0 m, got {}", c.near_m),
        ));
    }
    match c.exposure {
        Exposure::Ev100(ev) if !ev.is_finite() => {
            return Err(cx.err("exposure", format!("Ev100 must be finite, got {ev}")));
        }
        Exposure::Multiplier(m) if !(m.is_finite() && m > 0.0) => {
            return Err(cx.err(
                "exposure",
                format!("Multiplier must be finite and > 0, got {m}"),
            ));
        }
        _ => {}
    }
    // Catches whatever the component checks beyond the above (e.g. an EV100 so large that the
    // scale underflows to 0).
    c.to_camera().validate().map_err(|e| cx.err("exposure", e))
}

fn validate_light(light: &LightDesc, cx: &Ctx) -> Result<(), SceneError> {
    if let Some(Err(e)) = light.shadows().map(|s| s.validate()) {
        // `pcf.kernel` is written `technique: Pcf(kernel: ...)`.
        let field = match e.field.split_once('.') {
            Some((technique, rest)) if !matches!(technique, "bias" | "cascades") => {
                format!("shadows.technique.{rest}")
            }
            _ => format!("shadows.{}", e.field),
        };
        return Err(cx.err(&field, e.reason));
    }
    match light {
        LightDesc::Directional(d) => {
            cx.finite3("position", d.position)?;
            cx.orientation(d.position, &d.orientation)?;
            let a = d.angular_diameter_deg;
            if !(a.is_finite() && a >= 0.0) {
                return Err(cx.err(
                    "angular_diameter_deg",
                    format!("must be finite and ≥ 0°, got {a}"),
                ));
            }
            d.to_component().validate().map_err(|e| cx.light(e))
        }
        LightDesc::Point(p) => {
            cx.finite3("position", p.position)?;
            p.to_component().validate().map_err(|e| cx.light(e))
        }
        LightDesc::Spot(s) => {
            cx.finite3("position", s.position)?;
            cx.orientation(s.position, &s.orientation)?;
            s.to_component().validate().map_err(|e| cx.light(e))
        }
        LightDesc::Rect(r) => {
            cx.finite3("position", r.position)?;
            cx.orientation(r.position, &r.orientation)?;
            r.to_component().validate().map_err(|e| cx.light(e))
        }
        LightDesc::Disk(d) => {
            cx.finite3("position", d.position)?;
            cx.orientation(d.position, &d.orientation)?;
            d.to_component().validate().map_err(|e| cx.light(e))
        }
    }
}

fn validate_object(o: &ObjectDesc, cx: &Ctx) -> Result<(), SceneError> {
    let positive = |field: &str, v: f32| {
        if v.is_finite() && v > 0.0 {
            Ok(())
        } else {
            Err(cx.err(field, format!("sizes must be finite and > 0 m, got {v}")))
        }
    };
    match &o.mesh {
        MeshDesc::Plane(x, z) => [*x, *z].into_iter().try_for_each(|v| positive("mesh", v))?,
        MeshDesc::Cube(x, y, z) => [*x, *y, *z]
            .into_iter()
            .try_for_each(|v| positive("mesh", v))?,
        MeshDesc::Sphere(r) => positive("mesh", *r)?,
        MeshDesc::Gltf { path, node, .. } => {
            if path.trim().is_empty() {
                return Err(cx.err("mesh.path", format!("path is empty, got {path:?}")));
            }
            if node.as_deref().is_some_and(|n| n.is_empty()) {
                return Err(cx.err(
                    "mesh.node",
                    "node name is empty, got \"\" (leave it out to take every node)",
                ));
            }
        }
    }
    if let Some(receiver) = &o.planar_receiver {
        match (&receiver.plane, &o.mesh) {
            (Some(plane), _) => plane
                .validate()
                .map_err(|e| cx.err("planar_receiver.plane.normal", e))?,
            (None, MeshDesc::Cube(..) | MeshDesc::Sphere(_)) => {
                return Err(cx.err(
                    "planar_receiver",
                    format!(
                        "a planar shadow receiver must be flat: its plane is fitted to the mesh, \
                         and {:?} is not flat (use a Plane mesh or give `plane`)",
                        o.mesh
                    ),
                ));
            }
            // Planes are flat; glTF meshes are checked when spawned (a warning names them).
            (None, _) => {}
        }
    }
    if let Some(m) = &o.material {
        let c = m.base_color;
        if !(c.is_finite() && c.min_element() >= 0.0 && c.max_element() <= 1.0) {
            return Err(cx.err(
                "material.base_color",
                format!("each channel must be in [0, 1], got {c}"),
            ));
        }
        if !(m.alpha.is_finite() && (0.0..=1.0).contains(&m.alpha)) {
            return Err(cx.err(
                "material.alpha",
                format!("must be in [0, 1], got {}", m.alpha),
            ));
        }
        if m.base_color_texture
            .as_deref()
            .is_some_and(|p| p.trim().is_empty())
        {
            return Err(cx.err(
                "material.base_color_texture",
                format!(
                    "path is empty, got {:?}",
                    m.base_color_texture.as_deref().unwrap_or("")
                ),
            ));
        }
        m.to_component().validate().map_err(|e| {
            // `Material::validate` starts its message with the offending field's name.
            let field = e.split_whitespace().next().unwrap_or("");
            let known = [
                "base_color",
                "metallic",
                "roughness",
                "reflectance",
                "emissive_nits",
            ];
            if known.contains(&field) {
                let rule = e[field.len()..].trim_start();
                cx.err(&format!("material.{field}"), rule)
            } else {
                cx.err("material", e)
            }
        })?;
    }
    cx.finite3("position", o.position)?;
    cx.orientation(o.position, &o.orientation)?;
    cx.finite3("scale", o.scale)?;
    // A zero scale collapses the mesh and makes its normal matrix singular.
    if o.scale.abs().min_element() < 1e-6 {
        return Err(cx.err(
            "scale",
            format!("every axis must be non-zero, got {}", o.scale),
        ));
    }
    Ok(())
}
