//! Lights: components, validation, bounds, culling and the per-frame light list.
//!
//! Consumes light components (+ `GlobalTransform`) and the `ExtractedViews`; produces
//! `LightBounds` on each punctual light and the `FrameLights` resource: CPU-typed
//! [`ExtractedLight`]s (world f64 positions, radians, an enum kind; no GPU layout) for exactly
//! the valid lights that can affect any view (`collect`). When no light, transform or view
//! changed, `FrameLights` is left untouched (its change tick does not move).

mod area;
mod bounds;
mod collect;
mod components;
mod cookie_ktx2;
pub mod environment_light;
mod extracted;
pub mod shaping;
mod shaping_frame;
mod shaping_tiled;

pub use area::{
    AreaIntensity, DiskLight, RectLight, area_bounding_sphere, area_frame, extract_area,
};
pub use bounds::spot_bounding_sphere;
pub use collect::{cull_and_collect_lights, extract_directional, extract_point, extract_spot};
pub use components::*;
pub use environment_light::{EnvironmentData, EnvironmentDiffuse, EnvironmentLight};
pub use extracted::{ExtractedLight, ExtractedLightKind, sanitize_frame_lights, sanitize_light};
pub use shaping::{
    Cookie, CookieClock, CookieImage, CookieKind, CookieTiling, LightProfile, LightShape,
    ProfileIntensity, ShapingError,
};
pub use shaping_frame::{FrameEnvironment, FrameShaping, ShapingBuilder, ShapingCache, SpotCone};

use bevy_ecs::prelude::*;
use glam::Vec3;

use crate::transform::GlobalTransform;

/// Which kinds of light a frame contains: the renderer builds shader permutations from it.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub struct LightKinds {
    pub ambient: bool,
    pub directional: bool,
    pub point: bool,
    pub spot: bool,
    /// Some rectangle or disk light (`RectLight`, `DiskLight`): the LTC code is compiled in.
    pub area: bool,
    /// Some light has an IES profile (`LightProfile`).
    pub ies: bool,
    /// Some spot light has a projected cookie.
    pub cookie_projected: bool,
    /// Some point light has a cube cookie.
    pub cookie_cube: bool,
    /// Some directional light has a tiling light-space cookie (cloud shadows).
    pub cookie_tiled: bool,
    /// The environment light's diffuse mode, if the frame has one.
    pub environment: Option<EnvironmentDiffuse>,
    /// The frame has baked irradiance volumes.
    pub irradiance_volume: bool,
}

impl LightKinds {
    /// Whether any light-shaping feature (IES, cookies) is on.
    pub fn shaped(&self) -> bool {
        self.ies || self.cookie_projected || self.cookie_cube || self.cookie_tiled
    }

    /// Whether a light pass binds the per-light resources (shaping records, IES, cookies and
    /// the area lights' LTC table): some shaping, or an area light.
    pub fn light_bindings(&self) -> bool {
        self.shaped() || self.area
    }

    /// The per-light parts only (kinds, IES, cookies): what a light pass evaluates; the
    /// environment and volumes are the unlit term, written by another pass.
    pub fn lights_only(self) -> LightKinds {
        LightKinds {
            ambient: false,
            environment: None,
            irradiance_volume: false,
            ..self
        }
    }

    /// The light-independent parts only (ambient, environment, volumes): what an unlit /
    /// G-buffer / material pass evaluates.
    pub fn unlit_only(self) -> LightKinds {
        LightKinds {
            ambient: self.ambient,
            environment: self.environment,
            irradiance_volume: self.irradiance_volume,
            ..Default::default()
        }
    }
}

/// The lights of this frame, ready to upload.
#[derive(Resource, Clone, Debug, Default, PartialEq)]
pub struct FrameLights {
    /// Visible lights, directional first, then point, then spot; each group in entity order.
    /// CPU-typed (the renderer packs them, `render::prepare`).
    pub lights: Vec<ExtractedLight>,
    /// Entity of each entry of `lights`.
    pub entities: Vec<Entity>,
    /// Sum of ambient lights, nits.
    pub ambient_nits: Vec3,
    pub kinds: LightKinds,
    /// Valid lights in the world (ambient excluded).
    pub total: u32,
    /// Valid lights outside the view.
    pub culled: u32,
    /// Lights refused by validation.
    pub invalid: u32,
    /// Cookies, IES profiles and the environment light (see `light::shaping`).
    pub shaping: FrameShaping,
}

/// Validates every inserted or changed light, marking refused ones with `InvalidLight`.
pub fn validate_lights(
    mut commands: Commands,
    ambient: Query<(Entity, &AmbientLight, Has<InvalidLight>), Changed<AmbientLight>>,
    directional: Query<(Entity, &DirectionalLight, Has<InvalidLight>), Changed<DirectionalLight>>,
    point: Query<(Entity, &PointLight, Has<InvalidLight>), Changed<PointLight>>,
    spot: Query<(Entity, &SpotLight, Has<InvalidLight>), Changed<SpotLight>>,
    area: (
        Query<(Entity, &RectLight, Has<InvalidLight>), Changed<RectLight>>,
        Query<(Entity, &DiskLight, Has<InvalidLight>), Changed<DiskLight>>,
    ),
) {
    let mut apply = |e: Entity, result: Result<(), LightError>, was_invalid: bool| match result {
        Ok(()) if was_invalid => {
            commands.entity(e).remove::<InvalidLight>();
        }
        Ok(()) => {}
        Err(error) => {
            log::error!("light {e}: refused, {error}");
            commands.entity(e).insert(InvalidLight(error));
        }
    };
    for (e, l, bad) in &ambient {
        apply(e, l.validate(), bad);
    }
    for (e, l, bad) in &directional {
        apply(e, l.validate(), bad);
    }
    for (e, l, bad) in &point {
        apply(e, l.validate(), bad);
    }
    for (e, l, bad) in &spot {
        apply(e, l.validate(), bad);
    }
    for (e, l, bad) in &area.0 {
        apply(e, l.validate(), bad);
    }
    for (e, l, bad) in &area.1 {
        apply(e, l.validate(), bad);
    }
}

/// Keeps each punctual light's world-space bounding sphere current.
pub fn compute_light_bounds(
    mut point: Query<
        (&PointLight, &GlobalTransform, &mut LightBounds),
        Or<(Changed<PointLight>, Changed<GlobalTransform>)>,
    >,
    mut spot: Query<
        (&SpotLight, &GlobalTransform, &mut LightBounds),
        (
            Or<(Changed<SpotLight>, Changed<GlobalTransform>)>,
            Without<PointLight>,
        ),
    >,
    mut rect: Query<
        (&RectLight, &GlobalTransform, &mut LightBounds),
        (
            Or<(Changed<RectLight>, Changed<GlobalTransform>)>,
            Without<PointLight>,
            Without<SpotLight>,
        ),
    >,
    mut disk: Query<
        (&DiskLight, &GlobalTransform, &mut LightBounds),
        (
            Or<(Changed<DiskLight>, Changed<GlobalTransform>)>,
            Without<PointLight>,
            Without<SpotLight>,
            Without<RectLight>,
        ),
    >,
) {
    // An unbounded light's sphere is infinite here (a spot's sector sphere would be NaN); its
    // finite culling radius needs the shaped intensity and is applied in the packing below.
    for (light, transform, mut bounds) in &mut point {
        bounds.set_if_neq(LightBounds {
            center: transform.translation(),
            radius: light.range_m,
        });
    }
    for (light, transform, mut bounds) in &mut spot {
        let (center, radius) = if light.range_m == f32::INFINITY {
            (transform.translation(), f32::INFINITY)
        } else {
            spot_bounding_sphere(
                transform.translation(),
                transform.forward(),
                light.range_m,
                light.outer_angle_rad,
            )
        };
        bounds.set_if_neq(LightBounds { center, radius });
    }
    // Area lights: every lit point is within range of the emitter (infinite: unbounded).
    for (light, transform, mut bounds) in &mut rect {
        let (center, radius) =
            area_bounding_sphere(transform.translation(), light.extent_m(), light.range_m);
        bounds.set_if_neq(LightBounds { center, radius });
    }
    for (light, transform, mut bounds) in &mut disk {
        let (center, radius) =
            area_bounding_sphere(transform.translation(), light.extent_m(), light.range_m);
        bounds.set_if_neq(LightBounds { center, radius });
    }
}

/// The world's environment light: the lowest entity (others are ignored, with a warning).
pub fn first_environment(q: &Query<(Entity, &EnvironmentLight)>) -> Option<EnvironmentLight> {
    let mut all: Vec<_> = q.iter().collect();
    all.sort_by_key(|(e, _)| *e);
    if all.len() > 1 {
        log::warn!(
            "{} EnvironmentLights: only the first ({}) is used",
            all.len(),
            all[0].0
        );
    }
    all.first().map(|(_, l)| (*l).clone())
}
