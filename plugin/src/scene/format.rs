//! The serde types of the RON scene format (documented with an example in [`crate::scene`]).
//!
//! Consumes nothing but RON text (through serde); produces plain descriptions that
//! `validate` checks and `spawn` turns into components. Every struct denies unknown fields so
//! a typo (`colour`) is an error with a position instead of a silently ignored value, and
//! every field but `SceneDesc::camera` and `ObjectDesc::mesh` has a default, listed on it.

use glam::{EulerRot, Quat, Vec3, Vec4};
use serde::{Deserialize, Serialize};

pub use super::format_area::*;
pub use super::format_shaping::*;
use crate::camera::{Camera, Exposure};
use crate::light::{
    AmbientLight, DirectionalLight, LuminousIntensity, PointLight, SpotLight, SpotMode,
};
use crate::mesh::Material;
use crate::transform::Transform;

/// A whole scene: one camera, at most one ambient term, lights and drawable objects.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SceneDesc {
    pub camera: CameraDesc,
    /// Default: none.
    #[serde(default)]
    pub ambient: Option<AmbientDesc>,
    /// Default: empty.
    #[serde(default)]
    pub lights: Vec<LightDesc>,
    /// Default: empty.
    #[serde(default)]
    pub objects: Vec<ObjectDesc>,
    /// The lighting pipeline the scene asks for (`Forward`, `TiledDeferred`, `Auto`, …);
    /// games and the example apply it to their renderer. Default: the renderer's choice.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub render_mode: Option<crate::render::RenderMode>,
    /// The environment light (`format_shaping::EnvironmentDesc`). Default: none.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub environment: Option<EnvironmentDesc>,
    /// Irradiance volumes. Default: empty.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub irradiance_volumes: Vec<IrradianceVolumeDesc>,
}

/// The perspective camera (becomes `Camera` + `Transform`, active).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct CameraDesc {
    /// Eye position, metres. Default (0, 2, 10).
    pub position: Vec3,
    /// Point looked at, metres; must differ from `position`. Up is +Y. Default (0, 0, 0).
    pub look_at: Vec3,
    /// Vertical field of view, degrees, in (0, 180). Default 60.
    pub fov_y_deg: f32,
    /// Near plane, metres (> 0). Default 0.1.
    pub near_m: f32,
    /// `Ev100(f)` or `Multiplier(f)`. Default `Ev100(9.0)`.
    pub exposure: Exposure,
}

impl Default for CameraDesc {
    fn default() -> Self {
        Self {
            position: Vec3::new(0.0, 2.0, 10.0),
            look_at: Vec3::ZERO,
            fov_y_deg: 60.0,
            near_m: 0.1,
            exposure: Exposure::default(),
        }
    }
}

impl CameraDesc {
    pub fn to_camera(&self) -> Camera {
        Camera {
            fov_y_rad: self.fov_y_deg.to_radians(),
            near_m: self.near_m,
            exposure: self.exposure,
            active: true,
            ..Default::default()
        }
    }
    pub fn to_transform(&self) -> Transform {
        Transform::looking_at(self.position, self.look_at, Vec3::Y)
    }
}

/// The uniform ambient term (becomes `AmbientLight`).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct AmbientDesc {
    /// Linear RGB. Default (1, 1, 1).
    pub color: Vec3,
    /// Luminance of the ambient environment, nits. Default 0.
    pub intensity_nits: f32,
}

impl Default for AmbientDesc {
    fn default() -> Self {
        Self {
            color: Vec3::ONE,
            intensity_nits: 0.0,
        }
    }
}

impl AmbientDesc {
    pub fn to_component(&self) -> AmbientLight {
        AmbientLight {
            color: self.color,
            intensity_nits: self.intensity_nits,
        }
    }
}

/// Which way a light or object faces. The identity looks along −Z with +Y up, as lights and
/// cameras do.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum Orientation {
    /// Face the point (x, y, z), metres, from the entity's `position`; up is +Y.
    LookAt(f32, f32, f32),
    /// Face along the world-space vector (x, y, z) (any non-zero length); up is +Y.
    Direction(f32, f32, f32),
    /// (yaw, pitch, roll), degrees: yaw about +Y, then pitch about the local +X, then roll
    /// about the local Z, i.e. `Quat::from_euler(EulerRot::YXZ, yaw, pitch, roll)`. Positive
    /// yaw turns the forward −Z towards −X (left, seen from above), positive pitch tilts it
    /// upwards, positive roll turns +Y towards −X.
    YawPitchRollDeg(f32, f32, f32),
}

impl Default for Orientation {
    fn default() -> Self {
        Orientation::YawPitchRollDeg(0.0, 0.0, 0.0)
    }
}

impl Orientation {
    /// The world rotation for an entity at `position` (validated: never degenerate here).
    pub fn rotation(&self, position: Vec3) -> Quat {
        match *self {
            Orientation::LookAt(x, y, z) => {
                Transform::looking_at(position, Vec3::new(x, y, z), Vec3::Y).rotation
            }
            Orientation::Direction(x, y, z) => {
                Transform::looking_at(position, position + Vec3::new(x, y, z), Vec3::Y).rotation
            }
            Orientation::YawPitchRollDeg(y, p, r) => Quat::from_euler(
                EulerRot::YXZ,
                y.to_radians(),
                p.to_radians(),
                r.to_radians(),
            ),
        }
    }
}

/// One light. Written `Point(name: "lamp", position: (0, 2, 0), ...)`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum LightDesc {
    Directional(DirectionalDesc),
    Point(PointDesc),
    Spot(SpotDesc),
    /// A one-sided rectangle (becomes `RectLight`).
    Rect(RectDesc),
    /// A one-sided disk (becomes `DiskLight`).
    Disk(DiskDesc),
}

impl LightDesc {
    /// The light's shadow settings, if it casts shadows.
    pub fn shadows(&self) -> Option<&crate::shadow::ShadowSettings> {
        match self {
            LightDesc::Directional(d) => d.shadows.as_ref(),
            LightDesc::Point(p) => p.shadows.as_ref(),
            LightDesc::Spot(s) => s.shadows.as_ref(),
            LightDesc::Rect(r) => r.shadows.as_ref(),
            LightDesc::Disk(d) => d.shadows.as_ref(),
        }
    }

    /// The light's cookie, if any.
    pub fn cookie(&self) -> Option<&CookieDesc> {
        match self {
            LightDesc::Directional(d) => d.cookie.as_ref(),
            LightDesc::Point(p) => p.cookie.as_ref(),
            LightDesc::Spot(s) => s.cookie.as_ref(),
            LightDesc::Rect(_) | LightDesc::Disk(_) => None,
        }
    }

    /// The light's IES profile, if any (directional lights have none).
    pub fn profile(&self) -> Option<&ProfileDesc> {
        match self {
            LightDesc::Directional(_) | LightDesc::Rect(_) | LightDesc::Disk(_) => None,
            LightDesc::Point(p) => p.profile.as_ref(),
            LightDesc::Spot(s) => s.profile.as_ref(),
        }
    }

    pub fn name(&self) -> &str {
        match self {
            LightDesc::Directional(l) => &l.name,
            LightDesc::Point(l) => &l.name,
            LightDesc::Spot(l) => &l.name,
            LightDesc::Rect(l) => &l.name,
            LightDesc::Disk(l) => &l.name,
        }
    }
}

/// A sun-like light (becomes `DirectionalLight`); only its orientation matters for shading.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct DirectionalDesc {
    /// Entity `Name` and the label in error messages. Default "".
    pub name: String,
    /// Metres; only used as the origin of `LookAt`. Default (0, 0, 0).
    pub position: Vec3,
    /// The direction light travels. Default: straight along −Z.
    pub orientation: Orientation,
    /// Linear RGB. Default (1, 1, 1).
    pub color: Vec3,
    /// Illuminance on a surface facing the light, lux. Default 10 000.
    pub illuminance_lux: f32,
    /// Angular diameter of the source, degrees (≥ 0). Default 0.53 (the sun).
    pub angular_diameter_deg: f32,
    /// Shadow casting for this light (technique, resolution, bias, cascades). Default: none.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub shadows: Option<crate::shadow::ShadowSettings>,
    /// A cookie (tiled in light space on a directional light, cloud shadows). Default: none.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub cookie: Option<CookieDesc>,
}

impl Default for DirectionalDesc {
    fn default() -> Self {
        Self {
            name: String::new(),
            position: Vec3::ZERO,
            orientation: Orientation::default(),
            color: Vec3::ONE,
            illuminance_lux: 10_000.0,
            angular_diameter_deg: 0.53,
            shadows: None,
            cookie: None,
        }
    }
}

impl DirectionalDesc {
    pub fn to_component(&self) -> DirectionalLight {
        DirectionalLight {
            color: self.color,
            illuminance_lux: self.illuminance_lux,
            angular_diameter_rad: self.angular_diameter_deg.to_radians(),
        }
    }
}

/// An omnidirectional light (becomes `PointLight`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PointDesc {
    /// Default "".
    pub name: String,
    /// Metres. Default (0, 0, 0).
    pub position: Vec3,
    /// Linear RGB. Default (1, 1, 1).
    pub color: Vec3,
    /// `Lumens(f)` (cd = lm/4π) or `Candela(f)`. Default `Lumens(800)`.
    pub intensity: LuminousIntensity,
    /// Distance where the light fades to 0, metres (> 0). Default 10.
    pub range_m: f32,
    /// Emitter radius, metres (≥ 0). Default 0.
    pub radius_m: f32,
    /// Shadow casting for this light (technique, resolution, bias, cascades). Default: none.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub shadows: Option<crate::shadow::ShadowSettings>,
    /// A cookie (tiled in light space on a directional light, cloud shadows). Default: none.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub cookie: Option<CookieDesc>,
    /// An IES profile. Default: none.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub profile: Option<ProfileDesc>,
}

impl Default for PointDesc {
    fn default() -> Self {
        let d = PointLight::default();
        Self {
            name: String::new(),
            position: Vec3::ZERO,
            color: d.color,
            intensity: d.intensity,
            range_m: d.range_m,
            radius_m: d.radius_m,
            shadows: None,
            cookie: None,
            profile: None,
        }
    }
}

impl PointDesc {
    pub fn to_component(&self) -> PointLight {
        PointLight {
            color: self.color,
            intensity: self.intensity,
            range_m: self.range_m,
            radius_m: self.radius_m,
        }
    }
}

/// A cone light (becomes `SpotLight`), shining along its orientation's forward.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SpotDesc {
    /// Default "".
    pub name: String,
    /// Metres. Default (0, 0, 0).
    pub position: Vec3,
    /// Default: along −Z.
    pub orientation: Orientation,
    /// Linear RGB. Default (1, 1, 1).
    pub color: Vec3,
    /// `Lumens(f)` (spread over the whole sphere: cd = lm/4π) or `Candela(f)`. Default `Lumens(800)`.
    pub intensity: LuminousIntensity,
    /// Metres (> 0). Default 10.
    pub range_m: f32,
    /// Metres (≥ 0). Default 0.
    pub radius_m: f32,
    /// Half-angle where the smooth falloff starts, degrees, in [0, outer]. Default 20.
    pub inner_angle_deg: f32,
    /// Half-angle of the cone, degrees, in (0, 90). Default 30.
    pub outer_angle_deg: f32,
    /// `Hard` or `Smooth`. Default `Smooth`.
    pub mode: SpotMode,
    /// Shadow casting for this light (technique, resolution, bias, cascades). Default: none.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub shadows: Option<crate::shadow::ShadowSettings>,
    /// A cookie (tiled in light space on a directional light, cloud shadows). Default: none.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub cookie: Option<CookieDesc>,
    /// An IES profile. Default: none.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub profile: Option<ProfileDesc>,
}

impl Default for SpotDesc {
    fn default() -> Self {
        let d = SpotLight::default();
        Self {
            name: String::new(),
            position: Vec3::ZERO,
            orientation: Orientation::default(),
            color: d.color,
            intensity: d.intensity,
            range_m: d.range_m,
            radius_m: d.radius_m,
            inner_angle_deg: 20.0,
            outer_angle_deg: 30.0,
            mode: d.mode,
            shadows: None,
            cookie: None,
            profile: None,
        }
    }
}

impl SpotDesc {
    pub fn to_component(&self) -> SpotLight {
        SpotLight {
            color: self.color,
            intensity: self.intensity,
            range_m: self.range_m,
            radius_m: self.radius_m,
            inner_angle_rad: self.inner_angle_deg.to_radians(),
            outer_angle_rad: self.outer_angle_deg.to_radians(),
            mode: self.mode,
        }
    }
}

/// The geometry of an object. Generated shapes are centred on the origin, Y up.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum MeshDesc {
    /// `Plane(size_x_m, size_z_m)`: a plane at y = 0 facing +Y.
    Plane(f32, f32),
    /// `Cube(size_x_m, size_y_m, size_z_m)`: a box with these full extents.
    Cube(f32, f32, f32),
    /// `Sphere(radius_m)`.
    Sphere(f32),
    /// A glTF 2.0 file (.gltf or .glb), `path` relative to the assets root. `node`: take that
    /// node and its descendants only (default: every mesh node of the default scene), each at
    /// its glTF world transform. `import_lights`: also spawn the file's KHR_lights_punctual
    /// lights (default false).
    Gltf {
        path: String,
        #[serde(default)]
        node: Option<String>,
        #[serde(default)]
        import_lights: bool,
    },
}

/// A metallic-roughness material (becomes `Material`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct MaterialDesc {
    /// Linear RGB, each in [0, 1]. Default (0.8, 0.8, 0.8).
    pub base_color: Vec3,
    /// 0 = dielectric, 1 = metal. Default 0.
    pub metallic: f32,
    /// Perceptual roughness in [0, 1]. Default 0.5.
    pub roughness: f32,
    /// Dielectric specular (F0 = 0.16·r²), in [0, 1]; 0 = pure Lambertian. Default 0.5.
    pub reflectance: f32,
    /// Emitted luminance, linear RGB × nits. Default (0, 0, 0).
    pub emissive_nits: Vec3,
    /// An 8-bit image (PNG, JPEG, ...) relative to the assets root, sRGB-decoded and multiplied
    /// into `base_color`. Default none.
    pub base_color_texture: Option<String>,
    /// Opacity in [0, 1]; below 1 the object is alpha-blended (drawn after the opaque ones,
    /// back to front, `Material::blend`). Default 1.
    #[serde(skip_serializing_if = "is_one")]
    pub alpha: f32,
}

impl Default for MaterialDesc {
    fn default() -> Self {
        let d = Material::default();
        Self {
            base_color: d.base_color.truncate(),
            metallic: d.metallic,
            roughness: d.roughness,
            reflectance: d.reflectance,
            emissive_nits: d.emissive_nits,
            base_color_texture: None,
            alpha: 1.0,
        }
    }
}

impl MaterialDesc {
    /// The component, without its texture (the spawner fills in the `TextureId`).
    pub fn to_component(&self) -> Material {
        Material {
            base_color: Vec4::from((self.base_color, self.alpha)),
            base_color_texture: None,
            metallic: self.metallic,
            roughness: self.roughness,
            reflectance: self.reflectance,
            emissive_nits: self.emissive_nits,
            blend: self.alpha < 1.0,
            ..Material::default()
        }
    }
}

/// Something drawn: a mesh, a material and a transform.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObjectDesc {
    /// Entity `Name` (glTF primitives get `name/node/index`). Default "".
    #[serde(default)]
    pub name: String,
    pub mesh: MeshDesc,
    /// Whether the object blocks light for shadowed lights. Default true.
    #[serde(default = "yes", skip_serializing_if = "is_true")]
    pub casts_shadows: bool,
    /// Whether shadows fall on the object. Default true.
    #[serde(default = "yes", skip_serializing_if = "is_true")]
    pub receives_shadows: bool,
    /// Receive planar projected shadows (`ShadowTechnique::Planar` lights): `()` fits the
    /// plane to the mesh, which must be flat; `(plane: (normal: (0, 1, 0), offset_m: 0))`
    /// gives it in the object's local space. Default: none.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub planar_receiver: Option<crate::shadow::PlanarShadowReceiver>,
    /// Default: the glTF file's own materials for `Gltf`, `MaterialDesc::default()` otherwise.
    /// Given for a `Gltf` mesh, it replaces every material of the file.
    #[serde(default)]
    pub material: Option<MaterialDesc>,
    /// Metres. Default (0, 0, 0).
    #[serde(default)]
    pub position: Vec3,
    /// Default: identity.
    #[serde(default)]
    pub orientation: Orientation,
    /// Per-axis scale, each finite and non-zero. Default (1, 1, 1).
    #[serde(default = "unit_scale")]
    pub scale: Vec3,
}

fn yes() -> bool {
    true
}

fn is_one(a: &f32) -> bool {
    *a == 1.0
}

fn is_true(b: &bool) -> bool {
    *b
}

fn unit_scale() -> Vec3 {
    Vec3::ONE
}

impl ObjectDesc {
    pub fn to_transform(&self) -> Transform {
        Transform {
            translation: self.position,
            rotation: self.orientation.rotation(self.position),
            scale: self.scale,
        }
    }
}
