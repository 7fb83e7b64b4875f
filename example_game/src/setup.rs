//! Loading a scene into a fresh world with the plugin, and advancing it one frame at a time.
//!
//! Consumes a RON scene path (or the many-lights generator); produces a `Game`: the world,
//! its schedule (the plugin's systems plus the example's light animation) and a clock.

use std::path::{Path, PathBuf};

use antumbra::prelude::*;
use bevy_ecs::prelude::*;
use glam::{UVec2, Vec3};

/// The default scene, shipped in the repository.
pub const DEFAULT_SCENE: &str =
    concat!(env!("CARGO_MANIFEST_DIR"), "/../assets/scenes/showcase.ron");

/// Seconds since start; advanced by [`Game::advance`].
#[derive(Resource, Default, Clone, Copy, Debug)]
pub struct Time {
    pub elapsed_s: f32,
    pub delta_s: f32,
}

/// Marks the light the example animates (the first point light of the scene), with its
/// orbit centre and radius.
#[derive(Component, Clone, Copy, Debug)]
pub struct Orbiting {
    pub center: Vec3,
    pub radius: f32,
}

pub struct Game {
    pub world: World,
    pub schedule: Schedule,
    pub scene_path: Option<PathBuf>,
    /// The render mode the scene asked for (`render_mode:` in RON), if any.
    pub scene_mode: Option<antumbra::render::RenderMode>,
    /// The loaded scene and what it spawned (for hot reload), when loaded from a file.
    pub scene: Option<(antumbra::scene::SceneDesc, antumbra::scene::SpawnedScene)>,
}

/// The folder a scene file's asset paths are relative to: the library's rule
/// (`antumbra::scene::scene_assets_root`, the file's own folder), so a scene that loads here
/// loads in any program that uses `load_scene_file`.
pub fn assets_root(scene: &Path) -> PathBuf {
    antumbra::scene::scene_assets_root(scene)
}

impl Game {
    pub fn empty(size: UVec2) -> Self {
        let mut world = World::new();
        let mut schedule = Schedule::default();
        antumbra::add_plugin(&mut world, &mut schedule);
        world.insert_resource(ViewportSize(size));
        world.init_resource::<Time>();
        schedule.add_systems(animate_orbiting_lights.before(AntumbraSystems::LightsValidated));
        Self {
            world,
            schedule,
            scene_path: None,
            scene_mode: None,
            scene: None,
        }
    }

    /// Loads a RON scene file. Errors carry file:line:column and the field.
    pub fn load(scene: &Path, size: UVec2, animate: bool) -> Result<Self, String> {
        use antumbra::scene::with_position;
        let text = std::fs::read_to_string(scene)
            .map_err(|e| format!("{}: cannot read scene: {e}", scene.display()))?;
        let (origin, root) = (scene.display().to_string(), assets_root(scene));
        let desc = antumbra::scene::load_scene_str(&text, &origin, &root)
            .map_err(|e| with_position(&text, &origin, &e))?;
        let mut game = Self::empty(size);
        let spawned = antumbra::scene::spawn_scene(&mut game.world, &desc, &root)
            .map_err(|e| with_position(&text, &origin, &e))?;
        if animate {
            game.animate_first_point_light();
        }
        game.scene_path = Some(scene.to_path_buf());
        game.scene_mode = desc.render_mode;
        game.scene = Some((desc, spawned));
        Ok(game)
    }

    /// The many-lights benchmark scene with `n` point lights.
    pub fn many_lights(n: usize, size: UVec2) -> Result<Self, String> {
        let desc = antumbra::scene::many_lights_scene(n);
        let mut game = Self::empty(size);
        antumbra::scene::spawn_scene(&mut game.world, &desc, Path::new("."))
            .map_err(|e| e.to_string())?;
        Ok(game)
    }

    /// Marks the first point light (by entity order) as `Orbiting` around the scene's axis.
    pub fn animate_first_point_light(&mut self) {
        let mut q = self.world.query::<(Entity, &PointLight, &Transform)>();
        let first = q
            .iter(&self.world)
            .min_by_key(|(e, _, _)| *e)
            .map(|(e, _, t)| (e, t.translation));
        if let Some((e, p)) = first {
            let radius = Vec3::new(p.x, 0.0, p.z).length().max(1.5);
            self.world.entity_mut(e).insert(Orbiting {
                center: Vec3::new(0.0, p.y, 0.0),
                radius,
            });
        }
    }

    /// Advances the clock by `dt_s` and runs the schedule (animation, then the plugin).
    pub fn advance(&mut self, dt_s: f32) {
        let mut t = self.world.resource_mut::<Time>();
        t.delta_s = dt_s;
        t.elapsed_s += dt_s;
        // Scrolls tiled cookies (cloud shadows); ignored by frames without one.
        self.world
            .resource_mut::<antumbra::light::CookieClock>()
            .elapsed_s += f64::from(dt_s);
        self.schedule.run(&mut self.world);
    }

    pub fn set_viewport(&mut self, size: UVec2) {
        self.world.insert_resource(ViewportSize(size));
    }
}

/// Moves each `Orbiting` light around its centre, one turn per 8 s.
pub fn animate_orbiting_lights(time: Res<Time>, mut lights: Query<(&Orbiting, &mut Transform)>) {
    let angle = time.elapsed_s * std::f32::consts::TAU / 8.0;
    for (orbit, mut t) in &mut lights {
        t.translation = orbit.center + Vec3::new(angle.cos(), 0.0, angle.sin()) * orbit.radius;
    }
}
