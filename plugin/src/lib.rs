//! # Antumbra: lighting and shadows for bevy_ecs + wgpu games
//!
//! Light components live in the game's `World`; the plugin's systems turn them each frame into
//! plain-data resources (`ExtractedView`, `FrameLights`, `FrameDraws`), and a [`render::Renderer`]
//! the game owns draws those into a texture view the game provides.
//!
//! ```text
//! components ──▶ AntumbraSystems (validate → propagate → bounds → view → cull/collect, draws)
//!            ──▶ FrameLights / FrameDraws / ExtractedView ──▶ Renderer::render ──▶ image
//! ```
//!
//! A game writes:
//! ```no_run
//! use bevy_ecs::prelude::*;
//! let mut world = World::new();
//! let mut schedule = Schedule::default();
//! antumbra::add_plugin(&mut world, &mut schedule);
//! // spawn lights, meshes and a camera, then each frame:
//! schedule.run(&mut world);
//! // renderer.render_world(&mut world, &target_view)?;
//! ```
//!
//! # Runtime and lab
//!
//! The runtime (components, systems, `render`, `environment`, `irradiance` volumes, `shading`)
//! is always built. The lab and the tools sit above it behind cargo features and depend on it,
//! never the other way round: `scene` (RON + glTF loaders, default), `hot-reload`
//! (`scene::watch`), `reference` (the CPU reference renderer and the irradiance bake),
//! `metrics` (FLIP, PSNR and HDR error of an image against the reference) and `inspector`. See `docs/cargo-features.md`.

// ECS queries with filters are naturally long types; naming each one would hide what it reads.
#![allow(clippy::type_complexity)]

pub mod camera;
pub mod draws;
pub mod environment;
#[cfg(feature = "inspector")]
pub mod inspector;
pub mod irradiance;
pub mod light;
pub mod mesh;
#[cfg(feature = "metrics")]
pub mod metrics;
pub mod photometry;
#[cfg(feature = "reference")]
pub mod reference;
pub mod render;
#[cfg(feature = "scene")]
pub mod scene;
pub mod shading;
pub mod shadow;
pub mod shared;
pub mod stats;
pub mod surface;
pub mod transform;
pub mod views;

use bevy_ecs::prelude::*;

pub mod prelude {
    pub use crate::camera::{
        Camera, CameraTarget, Exposure, ExtractedView, ViewportRect, ViewportSize,
    };
    pub use crate::draws::FrameDraws;
    pub use crate::light::{
        AmbientLight, AreaIntensity, DirectionalLight, DiskLight, FrameLights, InvalidLight,
        LuminousIntensity, PointLight, RectLight, SpotLight, SpotMode,
    };
    pub use crate::mesh::{Material, Mesh3d, MeshData, MeshStore, TextureStore};
    pub use crate::shadow::{
        NotShadowCaster, NotShadowReceiver, PlanarMode, PlanarShadowReceiver, ShadowSettings,
        ShadowTechnique,
    };
    pub use crate::stats::FrameStats;
    pub use crate::transform::{GlobalTransform, Transform};
    pub use crate::views::ExtractedViews;
    pub use crate::{AntumbraSystems, add_plugin};
}

/// The plugin's system sets, in order. Each is named by what holds after it has run.
#[derive(SystemSet, Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum AntumbraSystems {
    /// After this set, every inserted or changed light has been validated: refused lights carry
    /// `InvalidLight` (with the reason) and are left out of the frame.
    LightsValidated,
    /// After this set, every `GlobalTransform` matches its `Transform` and parent chain.
    TransformsPropagated,
    /// After this set, every punctual light has current world-space `LightBounds`, and
    /// `ExtractedViews` holds every active camera's view (`ExtractedView` the first).
    BoundsAndViewReady,
    /// After this set, `FrameLights` holds exactly the valid lights that can affect the view,
    /// `FrameDraws` every drawable and `FrameShadows` every shadow view with its atlas tile:
    /// the renderer can run.
    FramePrepared,
}

/// Registers the plugin's resources in `world` and its systems in `schedule` (the game's
/// per-frame update schedule). Game systems that move lights should run before
/// [`AntumbraSystems::LightsValidated`]; systems that read `FrameLights` after
/// [`AntumbraSystems::FramePrepared`].
pub fn add_plugin(world: &mut World, schedule: &mut Schedule) {
    world.init_resource::<camera::ViewportSize>();
    world.init_resource::<camera::ExtractedView>();
    world.init_resource::<views::ExtractedViews>();
    world.init_resource::<light::FrameLights>();
    world.init_resource::<light::CookieClock>();
    world.init_resource::<draws::FrameDraws>();
    world.init_resource::<mesh::MeshStore>();
    world.init_resource::<mesh::TextureStore>();
    world.init_resource::<stats::FrameStats>();
    shadow::init_shadow_resources(world);
    schedule.configure_sets(
        (
            AntumbraSystems::LightsValidated,
            AntumbraSystems::TransformsPropagated,
            AntumbraSystems::BoundsAndViewReady,
            AntumbraSystems::FramePrepared,
        )
            .chain(),
    );
    schedule.add_systems((
        light::validate_lights.in_set(AntumbraSystems::LightsValidated),
        transform::propagate_transforms.in_set(AntumbraSystems::TransformsPropagated),
        (light::compute_light_bounds, views::prepare_views)
            .in_set(AntumbraSystems::BoundsAndViewReady),
        (light::cull_and_collect_lights, draws::prepare_frame_draws)
            .in_set(AntumbraSystems::FramePrepared),
    ));
    shadow::add_shadow_systems(schedule);
}

#[cfg(test)]
mod tests;
