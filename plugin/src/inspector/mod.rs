//! The editor inspector (cargo feature `inspector`): an egui side panel that edits the game's
//! lights, camera exposure and render mode live, shows `FrameStats`, and saves the scene to RON.
//!
//! Consumes the game's `egui::Context` (or a `Ui`), its `World` and an [`InspectorState`] the
//! game keeps; produces ECS changes (component writes, spawned / despawned / disabled lights),
//! `InspectorState::render_mode` for the game's `Renderer` and, on "Save", a RON file.
//!
//! ```text
//! egui input ─▶ draw_inspector(ctx, world, state) ─▶ edit ─▶ validate() ─ok─▶ component write
//!                                                              └─err─▶ red message, value kept
//! ```
//!
//! Every light edit is applied to a copy and validated with the component's own `validate()`
//! (the one scene loading and `validate_lights` use) before anything is written, so the
//! inspector cannot put a NaN or a negative intensity into the world ([`edit`] has the pure
//! functions). Switching a light off parks its component in [`DisabledLight`] ([`world`]).
//!
//! A game with neither egui-winit nor egui-wgpu uses [`EguiIntegration`]:
//! ```text
//! let mut egui = EguiIntegration::new(&window, &device, surface_view_format);
//! let mut inspector = InspectorState::new(renderer.mode());
//! // in window_event: if egui.on_window_event(&window, &event) { return } // consumed
//! // each frame, after renderer.render_world(&mut world, &view, w, h):
//! egui.paint(&window, &device, &queue, &view, [w, h], |ctx| {
//!     draw_inspector(ctx, &mut world, &mut inspector)
//! });
//! renderer.set_mode(inspector.render_mode);
//! ```

pub mod edit;
mod integration;
mod lights_ui;
mod renderer_ui;
mod shadows_ui;
pub mod shaping_ui;
pub mod world;

// The snapshot is compared with FLIP.
#[cfg(all(test, feature = "metrics"))]
mod snapshot_tests;
#[cfg(test)]
mod tests;
#[cfg(test)]
mod ui_tests;

use std::collections::HashMap;
use std::path::PathBuf;

use bevy_ecs::prelude::*;
use egui::{CollapsingHeader, Panel, RichText, ScrollArea, Ui};
use glam::{Quat, Vec3};

pub use edit::{
    IntensityUnit, LightEdit, LightKind, LightValue, TransformEdit, apply_edit,
    apply_exposure_edit, apply_intensity_edit, apply_transform_edit, convert_intensity,
};
pub use integration::EguiIntegration;
pub use renderer_ui::{HISTORY_LEN, History};
pub use shadows_ui::{TECHNIQUES, apply_shadow_edit, set_shadow_flags};
pub use world::{DisabledLight, LightEntry, LightStatus, save_scene, scene_from_world};

use crate::render::RenderMode;
use crate::scene::SceneDesc;
use crate::stats::FrameStats;

/// Where "Save" writes: the scene file and the `SceneDesc` it was loaded from (its objects are
/// kept, since meshes cannot be turned back into descriptions).
#[derive(Clone, Debug)]
pub struct SaveTarget {
    pub path: PathBuf,
    pub base: SceneDesc,
}

/// What the inspector keeps between frames. The game owns it.
#[derive(Debug)]
pub struct InspectorState {
    /// Whether the panel is shown (F1 in the example game). Frame times are recorded either way.
    pub open: bool,
    /// The light being edited.
    pub selected: Option<Entity>,
    /// The render mode picked in the panel; the game passes it to `Renderer::set_mode`.
    pub render_mode: RenderMode,
    /// Where "Save" writes; without it the button is hidden.
    pub save: Option<SaveTarget>,
    /// Frame-to-frame time, ms.
    pub frame_ms: History,
    /// Summed GPU pass time, ms.
    pub gpu_ms: History,
    /// Summed CPU stage time of the plugin (`FrameStats::cpu_ms`), ms.
    pub cpu_ms: History,
    /// The outcome of the last save: the message and whether it failed.
    pub status: Option<(String, bool)>,
    /// Why the scene file's current text is not running (hot reload, `file:line:column: …`);
    /// shown in red at the top of the panel. The game sets it from `HotReload::error`.
    pub scene_error: Option<String>,
    /// Refused edits of the selected light, by field: the message shown in red.
    errors: HashMap<&'static str, String>,
    errors_for: Option<Entity>,
    exposure_error: Option<String>,
    /// The refused shadow-settings edit of the selected light.
    shadow_error: Option<String>,
    /// The yaw/pitch/roll last typed for an entity and the rotation they produced.
    euler: Option<(Entity, Quat, Vec3)>,
    /// Cookie / IES / environment / irradiance-volume editors: typed paths, refusals, a bake.
    pub shaping: shaping_ui::ShapingUi,
}

impl Default for InspectorState {
    fn default() -> Self {
        Self::new(RenderMode::default())
    }
}

impl InspectorState {
    pub fn new(render_mode: RenderMode) -> Self {
        Self {
            open: false,
            selected: None,
            render_mode,
            save: None,
            frame_ms: History::new(HISTORY_LEN),
            gpu_ms: History::new(HISTORY_LEN),
            cpu_ms: History::new(HISTORY_LEN),
            status: None,
            scene_error: None,
            errors: HashMap::new(),
            errors_for: None,
            exposure_error: None,
            shadow_error: None,
            euler: None,
            shaping: shaping_ui::ShapingUi::default(),
        }
    }

    /// The refusal shown next to `field` of the selected light, if any.
    pub fn field_error(&self, field: &str) -> Option<&str> {
        self.errors.get(field).map(String::as_str)
    }

    /// Appends this frame's frame time (egui's `unstable_dt`), GPU and CPU times to the history.
    pub fn record_frame(&mut self, ctx: &egui::Context, world: &World) {
        self.frame_ms.push(ctx.input(|i| i.unstable_dt) * 1e3);
        let stats = world.get_resource::<FrameStats>();
        let gpu: f64 = stats.map_or(0.0, |s| s.gpu_ms.iter().map(|(_, ms)| ms).sum());
        let cpu: f64 = stats.map_or(0.0, |s| s.cpu_ms.iter().map(|(_, ms)| ms).sum());
        self.gpu_ms.push(gpu as f32);
        self.cpu_ms.push(cpu as f32);
    }

    /// Writes the scene to the save target (see [`save_scene`]) with the panel's render mode
    /// (left out while it is the default and the scene named none); the outcome is in
    /// `status`.
    pub fn save_now(&mut self, world: &mut World) -> Result<(), String> {
        let Some(target) = &mut self.save else {
            return Err("no scene file to save to".into());
        };
        // The mode is written when the scene named one or the panel picked a non-default one.
        let mode = (target.base.render_mode.is_some() || self.render_mode != RenderMode::default())
            .then_some(self.render_mode);
        let result = save_scene(world, &target.base, mode, &target.path);
        let path = target.path.display().to_string();
        match result {
            Ok(scene) => {
                target.base = scene;
                log::info!("inspector: saved {path}");
                self.status = Some((format!("saved {path}"), false));
                Ok(())
            }
            Err(e) => {
                log::error!("inspector: save failed: {e}");
                self.status = Some((format!("save failed: {e}"), true));
                Err(e)
            }
        }
    }
}

/// Draws the inspector as a right side panel of `ctx`'s root `Ui` (call inside the game's egui
/// pass, e.g. [`EguiIntegration::paint`]'s closure). Records the frame time even while closed.
pub fn draw_inspector(ctx: &egui::Context, world: &mut World, state: &mut InspectorState) {
    ctx.root_ui(|ui| inspector_ui(ui, world, state));
}

/// [`draw_inspector`] into a given `Ui` (the panel takes its right side).
pub fn inspector_ui(ui: &mut Ui, world: &mut World, state: &mut InspectorState) {
    state.record_frame(ui.ctx(), world);
    if !state.open {
        return;
    }
    Panel::right("antumbra_inspector")
        .resizable(true)
        .default_size(340.0)
        .show(ui, |ui| {
            ScrollArea::vertical()
                .id_salt("antumbra_inspector_scroll")
                .show(ui, |ui| panel_contents(ui, world, state));
        });
}

/// A red banner at the bottom left of the window (clear of the panel's heading) with a scene file error (hot reload), shown
/// whether or not the inspector is open, so a bad edit is never silent.
pub fn draw_scene_error(ctx: &egui::Context, message: &str) {
    egui::Area::new(egui::Id::unique("antumbra_scene_error"))
        .anchor(egui::Align2::LEFT_BOTTOM, egui::vec2(8.0, -8.0))
        .interactable(false)
        .show(ctx, |ui| {
            egui::Frame::popup(ui.style())
                .fill(egui::Color32::from_rgba_unmultiplied(40, 0, 0, 230))
                .show(ui, |ui| {
                    ui.set_max_width(420.0);
                    ui.label(
                        RichText::new(
                            "Scene file not reloaded (the last good scene keeps running):",
                        )
                        .color(egui::Color32::WHITE),
                    );
                    ui.add(
                        egui::Label::new(
                            RichText::new(message)
                                .monospace()
                                .color(lights_ui::ERROR_RED),
                        )
                        .wrap(),
                    );
                });
        });
}

fn panel_contents(ui: &mut Ui, world: &mut World, state: &mut InspectorState) {
    ui.horizontal(|ui| {
        ui.heading("Antumbra inspector");
        if let Some(target) = &state.save {
            let tip = format!(
                "Write the scene to {} (disabled lights are saved switched on: the format \
                 has no such flag)",
                target.path.display()
            );
            if ui.button("Save").on_hover_text(tip).clicked() {
                let _ = state.save_now(world);
            }
        }
    });
    if let Some(err) = &state.scene_error {
        ui.label(
            RichText::new(format!("Scene file not reloaded: {err}")).color(lights_ui::ERROR_RED),
        )
        .on_hover_text("The last good scene keeps running; fix the file and save it again.");
    }
    if let Some((msg, failed)) = &state.status {
        let color = if *failed {
            lights_ui::ERROR_RED
        } else {
            egui::Color32::LIGHT_GREEN
        };
        ui.label(RichText::new(msg).color(color));
    }
    CollapsingHeader::new("Lights")
        .default_open(true)
        .show(ui, |ui| lights_ui::lights_section(ui, world, state));
    CollapsingHeader::new("Objects (shadows)")
        .default_open(false)
        .show(ui, |ui| shadows_ui::objects_section(ui, world));
    CollapsingHeader::new("Environment and irradiance volumes")
        .default_open(false)
        .show(ui, |ui| {
            shaping_ui::environment_section(ui, world, &mut state.shaping);
            ui.separator();
            shaping_ui::volumes_section(ui, world, &mut state.shaping);
        });
    CollapsingHeader::new("Renderer")
        .default_open(true)
        .show(ui, |ui| renderer_ui::renderer_section(ui, world, state));
    CollapsingHeader::new("Frame stats")
        .default_open(true)
        .show(ui, |ui| renderer_ui::stats_section(ui, world, state));
}
