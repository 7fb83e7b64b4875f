//! The inspector's edit logic as pure functions: no ECS, no egui.
//!
//! Consumes a light's current value (or a `Transform`, a `Camera`) and one edit; produces the
//! edited copy when it passes the same `validate()` the scene loader and `validate_lights` use,
//! or the [`LightError`] that refused it. The caller writes the component only on `Ok`, so a
//! refused edit (NaN, a negative intensity, inner > outer) never reaches the world and the last
//! good value stays.

use glam::{EulerRot, Quat, Vec3};

use crate::camera::{Camera, Exposure};
use crate::light::{
    AmbientLight, AreaIntensity, DirectionalLight, DiskLight, LightError, LuminousIntensity,
    PointLight, RectLight, SpotLight, SpotMode,
};
use crate::transform::Transform;

/// 4π: lumens per candela under the convention of [`LuminousIntensity::Lumens`].
const LM_PER_CD: f32 = 4.0 * std::f32::consts::PI;

/// The kinds of light the inspector lists.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum LightKind {
    Ambient,
    Directional,
    Point,
    Spot,
    Rect,
    Disk,
}

impl LightKind {
    /// The kinds "Add light" offers (ambient is a scene-wide term, not placed).
    pub const PLACEABLE: [LightKind; 3] =
        [LightKind::Point, LightKind::Spot, LightKind::Directional];

    pub fn name(&self) -> &'static str {
        match self {
            LightKind::Ambient => "ambient",
            LightKind::Directional => "directional",
            LightKind::Point => "point",
            LightKind::Spot => "spot",
            LightKind::Rect => "rect",
            LightKind::Disk => "disk",
        }
    }
}

/// The unit an intensity is shown and edited in.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum IntensityUnit {
    /// Point and spot: total luminous power (cd = lm / 4π).
    Lumens,
    /// Point and spot: luminous intensity.
    Candela,
    /// Directional: illuminance.
    Lux,
    /// Ambient and area lights: luminance.
    Nits,
}

impl IntensityUnit {
    pub fn symbol(&self) -> &'static str {
        match self {
            IntensityUnit::Lumens => "lm",
            IntensityUnit::Candela => "cd",
            IntensityUnit::Lux => "lux",
            IntensityUnit::Nits => "nits",
        }
    }
}

/// One light component, whichever kind it is.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum LightValue {
    Ambient(AmbientLight),
    Directional(DirectionalLight),
    Point(PointLight),
    Spot(SpotLight),
    Rect(RectLight),
    Disk(DiskLight),
}

impl LightValue {
    /// The component's defaults for `kind`.
    pub fn default_of(kind: LightKind) -> Self {
        match kind {
            LightKind::Ambient => LightValue::Ambient(AmbientLight::default()),
            LightKind::Directional => LightValue::Directional(DirectionalLight::default()),
            LightKind::Point => LightValue::Point(PointLight::default()),
            LightKind::Spot => LightValue::Spot(SpotLight::default()),
            LightKind::Rect => LightValue::Rect(RectLight::default()),
            LightKind::Disk => LightValue::Disk(DiskLight::default()),
        }
    }

    pub fn kind(&self) -> LightKind {
        match self {
            LightValue::Ambient(_) => LightKind::Ambient,
            LightValue::Directional(_) => LightKind::Directional,
            LightValue::Point(_) => LightKind::Point,
            LightValue::Spot(_) => LightKind::Spot,
            LightValue::Rect(_) => LightKind::Rect,
            LightValue::Disk(_) => LightKind::Disk,
        }
    }

    /// The component's own `validate()`.
    pub fn validate(&self) -> Result<(), LightError> {
        match self {
            LightValue::Ambient(l) => l.validate(),
            LightValue::Directional(l) => l.validate(),
            LightValue::Point(l) => l.validate(),
            LightValue::Spot(l) => l.validate(),
            LightValue::Rect(l) => l.validate(),
            LightValue::Disk(l) => l.validate(),
        }
    }

    /// Linear RGB.
    pub fn color(&self) -> Vec3 {
        match self {
            LightValue::Ambient(l) => l.color,
            LightValue::Directional(l) => l.color,
            LightValue::Point(l) => l.color,
            LightValue::Spot(l) => l.color,
            LightValue::Rect(l) => l.color,
            LightValue::Disk(l) => l.color,
        }
    }

    /// The intensity as stored, in the unit it is stored in.
    pub fn intensity(&self) -> (f32, IntensityUnit) {
        match self {
            LightValue::Ambient(l) => (l.intensity_nits, IntensityUnit::Nits),
            LightValue::Directional(l) => (l.illuminance_lux, IntensityUnit::Lux),
            LightValue::Point(PointLight { intensity, .. })
            | LightValue::Spot(SpotLight { intensity, .. }) => split_intensity(*intensity),
            LightValue::Rect(RectLight { intensity, .. })
            | LightValue::Disk(DiskLight { intensity, .. }) => split_area(*intensity),
        }
    }

    /// The units this light's intensity can be written in (the first is the stored one
    /// for ambient and directional lights).
    pub fn units(&self) -> &'static [IntensityUnit] {
        match self {
            LightValue::Ambient(_) => &[IntensityUnit::Nits],
            LightValue::Directional(_) => &[IntensityUnit::Lux],
            LightValue::Point(_) | LightValue::Spot(_) => {
                &[IntensityUnit::Lumens, IntensityUnit::Candela]
            }
            LightValue::Rect(_) | LightValue::Disk(_) => {
                &[IntensityUnit::Lumens, IntensityUnit::Nits]
            }
        }
    }

    /// An area light's emitting area, m² (0 for other kinds).
    pub fn area_m2(&self) -> f32 {
        match self {
            LightValue::Rect(l) => l.area_m2(),
            LightValue::Disk(l) => l.area_m2(),
            _ => 0.0,
        }
    }
}

fn split_area(i: AreaIntensity) -> (f32, IntensityUnit) {
    match i {
        AreaIntensity::Lumens(v) => (v, IntensityUnit::Lumens),
        AreaIntensity::Nits(v) => (v, IntensityUnit::Nits),
    }
}

/// An area light's intensity in `unit` (lm or nits, Φ = π·L·A), or why not.
fn set_area_intensity(
    target: &mut AreaIntensity,
    value: f32,
    unit: IntensityUnit,
) -> Result<(), LightError> {
    *target = match unit {
        IntensityUnit::Lumens => AreaIntensity::Lumens(value),
        IntensityUnit::Nits => AreaIntensity::Nits(value),
        other => {
            return Err(LightError {
                field: "intensity",
                reason: format!("area lights take lm or nits, not {}", other.symbol()),
            });
        }
    };
    Ok(())
}

/// The same area light intensity written in `unit` (Φ = π·L·A for an emitter of `area_m2`).
pub fn convert_area_intensity(
    i: AreaIntensity,
    unit: IntensityUnit,
    area_m2: f32,
) -> Option<AreaIntensity> {
    let pi_a = std::f32::consts::PI * area_m2;
    match (i, unit) {
        (AreaIntensity::Lumens(_), IntensityUnit::Nits) => {
            Some(AreaIntensity::Nits(i.nits(area_m2)))
        }
        (AreaIntensity::Nits(l), IntensityUnit::Lumens) => Some(AreaIntensity::Lumens(l * pi_a)),
        (i @ AreaIntensity::Lumens(_), IntensityUnit::Lumens)
        | (i @ AreaIntensity::Nits(_), IntensityUnit::Nits) => Some(i),
        _ => None,
    }
}

fn split_intensity(i: LuminousIntensity) -> (f32, IntensityUnit) {
    match i {
        LuminousIntensity::Lumens(v) => (v, IntensityUnit::Lumens),
        LuminousIntensity::Candela(v) => (v, IntensityUnit::Candela),
    }
}

/// The same physical intensity written in `unit` (lm ↔ cd, cd = lm / 4π); `None` for a unit
/// that is not a luminous intensity (lux, nits).
pub fn convert_intensity(i: LuminousIntensity, unit: IntensityUnit) -> Option<LuminousIntensity> {
    match (i, unit) {
        (LuminousIntensity::Lumens(lm), IntensityUnit::Candela) => {
            Some(LuminousIntensity::Candela(lm / LM_PER_CD))
        }
        (LuminousIntensity::Candela(cd), IntensityUnit::Lumens) => {
            Some(LuminousIntensity::Lumens(cd * LM_PER_CD))
        }
        (i @ LuminousIntensity::Lumens(_), IntensityUnit::Lumens)
        | (i @ LuminousIntensity::Candela(_), IntensityUnit::Candela) => Some(i),
        _ => None,
    }
}

/// One field edit of a light. Angles are in degrees, as the panel shows them.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum LightEdit {
    /// Linear RGB, each channel in [0, ∞).
    Color(Vec3),
    /// A new intensity value in `unit` (which must be one of [`LightValue::units`]).
    Intensity {
        value: f32,
        unit: IntensityUnit,
    },
    /// Rewrite the intensity in another unit, keeping the physical quantity.
    SwitchUnit(IntensityUnit),
    RangeM(f32),
    RadiusM(f32),
    /// Spot: half-angle where the smooth falloff starts; refused when above the outer angle.
    InnerDeg(f32),
    /// Spot: half-angle of the cone; a smaller outer angle pulls the inner angle down with it,
    /// so inner ≤ outer always holds.
    OuterDeg(f32),
    SpotMode(SpotMode),
    /// Directional: angular diameter of the source.
    AngularDiameterDeg(f32),
    /// Rect: the emitter's size (a disk's size is `RadiusM`).
    WidthM(f32),
    HeightM(f32),
}

impl LightEdit {
    /// The name of the field the edit changes (the key for showing its error).
    pub fn field(&self) -> &'static str {
        match self {
            LightEdit::Color(_) => "color",
            LightEdit::Intensity { .. } | LightEdit::SwitchUnit(_) => "intensity",
            LightEdit::RangeM(_) => "range_m",
            LightEdit::RadiusM(_) => "radius_m",
            LightEdit::InnerDeg(_) => "inner_angle",
            LightEdit::OuterDeg(_) => "outer_angle",
            LightEdit::SpotMode(_) => "mode",
            LightEdit::AngularDiameterDeg(_) => "angular_diameter_rad",
            LightEdit::WidthM(_) => "width_m",
            LightEdit::HeightM(_) => "height_m",
        }
    }
}

fn not_a_field(edit: &LightEdit, kind: LightKind) -> LightError {
    LightError {
        field: edit.field(),
        reason: format!("{kind} lights have no such field", kind = kind.name()),
    }
}

fn set_intensity(
    target: &mut LuminousIntensity,
    value: f32,
    unit: IntensityUnit,
) -> Result<(), LightError> {
    *target = match unit {
        IntensityUnit::Lumens => LuminousIntensity::Lumens(value),
        IntensityUnit::Candela => LuminousIntensity::Candela(value),
        other => {
            return Err(LightError {
                field: "intensity",
                reason: format!(
                    "point and spot lights take lm or cd, not {}",
                    other.symbol()
                ),
            });
        }
    };
    Ok(())
}

/// Applies `edit` to a copy of `light` and validates the copy; `Ok` holds the value to write.
pub fn apply_edit(light: &LightValue, edit: LightEdit) -> Result<LightValue, LightError> {
    let mut next = *light;
    let kind = light.kind();
    let refuse = || Err(not_a_field(&edit, kind));
    match (&mut next, edit) {
        (LightValue::Ambient(l), LightEdit::Color(c)) => l.color = c,
        (LightValue::Directional(l), LightEdit::Color(c)) => l.color = c,
        (LightValue::Point(l), LightEdit::Color(c)) => l.color = c,
        (LightValue::Spot(l), LightEdit::Color(c)) => l.color = c,
        (LightValue::Rect(l), LightEdit::Color(c)) => l.color = c,
        (LightValue::Disk(l), LightEdit::Color(c)) => l.color = c,
        (LightValue::Rect(RectLight { intensity, .. }), LightEdit::Intensity { value, unit })
        | (LightValue::Disk(DiskLight { intensity, .. }), LightEdit::Intensity { value, unit }) => {
            set_area_intensity(intensity, value, unit)?
        }
        (LightValue::Rect(_) | LightValue::Disk(_), LightEdit::SwitchUnit(unit)) => {
            let area = light.area_m2();
            let (LightValue::Rect(RectLight { intensity, .. })
            | LightValue::Disk(DiskLight { intensity, .. })) = &mut next
            else {
                return refuse();
            };
            *intensity =
                convert_area_intensity(*intensity, unit, area).ok_or_else(|| LightError {
                    field: "intensity",
                    reason: format!("cannot convert to {}", unit.symbol()),
                })?
        }
        (LightValue::Rect(RectLight { range_m, .. }), LightEdit::RangeM(v))
        | (LightValue::Disk(DiskLight { range_m, .. }), LightEdit::RangeM(v)) => *range_m = v,
        (LightValue::Rect(l), LightEdit::WidthM(v)) => l.width_m = v,
        (LightValue::Rect(l), LightEdit::HeightM(v)) => l.height_m = v,
        (LightValue::Disk(l), LightEdit::RadiusM(v)) => l.radius_m = v,
        (LightValue::Ambient(l), LightEdit::Intensity { value, unit }) => {
            if unit != IntensityUnit::Nits {
                return refuse();
            }
            l.intensity_nits = value;
        }
        (LightValue::Directional(l), LightEdit::Intensity { value, unit }) => {
            if unit != IntensityUnit::Lux {
                return refuse();
            }
            l.illuminance_lux = value;
        }
        (LightValue::Point(PointLight { intensity, .. }), LightEdit::Intensity { value, unit })
        | (LightValue::Spot(SpotLight { intensity, .. }), LightEdit::Intensity { value, unit }) => {
            set_intensity(intensity, value, unit)?
        }
        (LightValue::Point(PointLight { intensity, .. }), LightEdit::SwitchUnit(unit))
        | (LightValue::Spot(SpotLight { intensity, .. }), LightEdit::SwitchUnit(unit)) => {
            *intensity = convert_intensity(*intensity, unit).ok_or_else(|| LightError {
                field: "intensity",
                reason: format!("cannot convert to {}", unit.symbol()),
            })?
        }
        (LightValue::Point(PointLight { range_m, .. }), LightEdit::RangeM(v))
        | (LightValue::Spot(SpotLight { range_m, .. }), LightEdit::RangeM(v)) => *range_m = v,
        (LightValue::Point(PointLight { radius_m, .. }), LightEdit::RadiusM(v))
        | (LightValue::Spot(SpotLight { radius_m, .. }), LightEdit::RadiusM(v)) => *radius_m = v,
        (LightValue::Spot(l), LightEdit::InnerDeg(deg)) => l.inner_angle_rad = deg.to_radians(),
        (LightValue::Spot(l), LightEdit::OuterDeg(deg)) => {
            l.outer_angle_rad = deg.to_radians();
            if l.inner_angle_rad > l.outer_angle_rad {
                l.inner_angle_rad = l.outer_angle_rad;
            }
        }
        (LightValue::Spot(l), LightEdit::SpotMode(m)) => l.mode = m,
        (LightValue::Directional(l), LightEdit::AngularDiameterDeg(deg)) => {
            l.angular_diameter_rad = deg.to_radians()
        }
        _ => return refuse(),
    }
    next.validate()?;
    Ok(next)
}

/// Sets a point light's intensity to `value` in `unit` (lm or cd); the validated copy, or why
/// it was refused (negative, NaN, infinite, or a unit a point light cannot take).
pub fn apply_intensity_edit(
    light: &PointLight,
    value: f32,
    unit: IntensityUnit,
) -> Result<PointLight, LightError> {
    match apply_edit(
        &LightValue::Point(*light),
        LightEdit::Intensity { value, unit },
    )? {
        LightValue::Point(l) => Ok(l),
        _ => unreachable!("apply_edit keeps the kind"),
    }
}

/// One field edit of a light's `Transform`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum TransformEdit {
    /// Metres.
    Position(Vec3),
    /// (yaw, pitch, roll) in degrees, the convention of the scene format's
    /// `Orientation::YawPitchRollDeg`.
    YawPitchRollDeg(Vec3),
    /// Each component finite and non-zero.
    Scale(Vec3),
}

impl TransformEdit {
    pub fn field(&self) -> &'static str {
        match self {
            TransformEdit::Position(_) => "position",
            TransformEdit::YawPitchRollDeg(_) => "rotation",
            TransformEdit::Scale(_) => "scale",
        }
    }
}

/// `Quat::from_euler(YXZ, yaw, pitch, roll)` from degrees (the scene format's convention).
pub fn rotation_from_yaw_pitch_roll_deg(ypr: Vec3) -> Quat {
    Quat::from_euler(
        EulerRot::YXZ,
        ypr.x.to_radians(),
        ypr.y.to_radians(),
        ypr.z.to_radians(),
    )
}

/// The inverse of [`rotation_from_yaw_pitch_roll_deg`], degrees.
pub fn yaw_pitch_roll_deg(rotation: Quat) -> Vec3 {
    let (y, p, r) = rotation.normalize().to_euler(EulerRot::YXZ);
    // `+ 0.0` turns −0 into +0, so the fields never show "-0.0".
    Vec3::new(y.to_degrees(), p.to_degrees(), r.to_degrees()) + Vec3::ZERO
}

/// Applies `edit` to a copy of `t`; refuses non-finite values and zero scale (which the scene
/// format refuses too).
pub fn apply_transform_edit(t: &Transform, edit: TransformEdit) -> Result<Transform, LightError> {
    let bad = |reason: String| LightError {
        field: edit.field(),
        reason,
    };
    let mut next = *t;
    match edit {
        TransformEdit::Position(p) => {
            if !p.is_finite() {
                return Err(bad(format!("must be finite, got {p}")));
            }
            next.translation = p;
        }
        TransformEdit::YawPitchRollDeg(ypr) => {
            if !ypr.is_finite() {
                return Err(bad(format!("angles must be finite, got {ypr}")));
            }
            next.rotation = rotation_from_yaw_pitch_roll_deg(ypr);
        }
        TransformEdit::Scale(s) => {
            if !s.is_finite() || s.x == 0.0 || s.y == 0.0 || s.z == 0.0 {
                return Err(bad(format!("must be finite and non-zero, got {s}")));
            }
            next.scale = s;
        }
    }
    Ok(next)
}

/// Sets a camera's exposure; refused when the camera would not validate (a non-finite or
/// non-positive scale).
pub fn apply_exposure_edit(camera: &Camera, exposure: Exposure) -> Result<Camera, String> {
    let next = Camera {
        exposure,
        ..*camera
    };
    next.validate()?;
    Ok(next)
}
