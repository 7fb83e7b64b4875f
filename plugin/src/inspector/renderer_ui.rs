//! The panel's "Renderer" and "Frame stats" sections, and the frame-time history.
//!
//! Consumes the active `Camera` (exposure), the [`InspectorState`]'s render mode and
//! `FrameStats`; produces exposure writes (validated with `Camera::validate`), a new
//! `InspectorState::render_mode` for the game to hand to `Renderer::set_mode`, and a small
//! plot of the last [`HISTORY_LEN`] frames drawn with egui's painter.

use bevy_ecs::prelude::*;
use egui::{Color32, ComboBox, DragValue, Grid, RichText, Sense, Shape, Slider, Stroke, Ui, pos2};

use super::InspectorState;
use super::edit::apply_exposure_edit;
use super::lights_ui::ERROR_RED;
use super::world::active_camera;
use crate::camera::{Camera, Exposure};
use crate::render::RenderMode;
use crate::stats::FrameStats;

/// Frames kept by the history plot.
pub const HISTORY_LEN: usize = 240;

/// A fixed-size ring buffer of samples (oldest overwritten first).
#[derive(Clone, Debug)]
pub struct History {
    values: Vec<f32>,
    next: usize,
    cap: usize,
}

impl History {
    pub fn new(cap: usize) -> Self {
        Self {
            values: Vec::with_capacity(cap),
            next: 0,
            cap: cap.max(1),
        }
    }

    pub fn push(&mut self, v: f32) {
        if self.values.len() < self.cap {
            self.values.push(v);
        } else {
            self.values[self.next] = v;
        }
        self.next = (self.next + 1) % self.cap;
    }

    pub fn len(&self) -> usize {
        self.values.len()
    }

    pub fn is_empty(&self) -> bool {
        self.values.is_empty()
    }

    /// Oldest first.
    pub fn iter(&self) -> impl Iterator<Item = f32> + '_ {
        let (newer, older) = self.values.split_at(if self.values.len() < self.cap {
            0
        } else {
            self.next
        });
        older.iter().chain(newer).copied()
    }

    pub fn last(&self) -> Option<f32> {
        self.iter().last()
    }

    pub fn max(&self) -> f32 {
        self.iter().fold(0.0, f32::max)
    }

    /// The `q`-quantile (0..=1) of the samples (nearest rank); 0 when empty.
    pub fn percentile(&self, q: f32) -> f32 {
        let mut v: Vec<f32> = self.iter().filter(|x| x.is_finite()).collect();
        if v.is_empty() {
            return 0.0;
        }
        v.sort_by(f32::total_cmp);
        v[((v.len() - 1) as f32 * q.clamp(0.0, 1.0)).round() as usize]
    }
}

pub(super) fn renderer_section(ui: &mut Ui, world: &mut World, state: &mut InspectorState) {
    Grid::new("antumbra_renderer")
        .num_columns(2)
        .show(ui, |ui| {
            let l = ui.label("Render mode");
            ComboBox::from_id_salt("antumbra_render_mode")
                .selected_text(state.render_mode.name())
                .show_ui(ui, |ui| {
                    for m in RenderMode::ALL.iter().chain([RenderMode::Auto].iter()) {
                        ui.selectable_value(&mut state.render_mode, *m, m.name());
                    }
                })
                .response
                .labelled_by(l.id);
            ui.end_row();
            ui.label("Tonemapper");
            ui.label("Khronos PBR Neutral");
            ui.end_row();
            exposure_rows(ui, world, state);
        });
}

fn exposure_rows(ui: &mut Ui, world: &mut World, state: &mut InspectorState) {
    let Some((e, ..)) = active_camera(world) else {
        ui.label("Exposure");
        ui.weak("no active camera");
        ui.end_row();
        return;
    };
    let Some(camera) = world.get::<Camera>(e).copied() else {
        return;
    };
    let mut next = camera.exposure;
    let l = ui.label("Exposure");
    ui.horizontal(|ui| {
        let ev = matches!(next, Exposure::Ev100(_));
        if ui.selectable_label(ev, "EV100").clicked() && !ev {
            // Same brightness: scale = 1/(1.2·2^EV) ⇔ EV = log2(1/(1.2·scale)).
            next = Exposure::Ev100((1.0 / (1.2 * next.scale())).log2());
        }
        if ui.selectable_label(!ev, "×").clicked() && ev {
            next = Exposure::Multiplier(next.scale());
        }
        match &mut next {
            Exposure::Ev100(v) => {
                ui.add(Slider::new(v, -6.0..=20.0).step_by(0.1))
                    .labelled_by(l.id);
            }
            Exposure::Multiplier(m) => {
                let speed = m.abs() * 0.01 + 1e-6;
                ui.add(DragValue::new(m).speed(speed)).labelled_by(l.id);
            }
        }
    });
    ui.end_row();
    if next != camera.exposure {
        match apply_exposure_edit(&camera, next) {
            Ok(c) => {
                state.exposure_error = None;
                if let Some(mut cam) = world.get_mut::<Camera>(e) {
                    *cam = c;
                }
            }
            Err(err) => state.exposure_error = Some(err),
        }
    }
    if let Some(err) = &state.exposure_error {
        ui.label("");
        ui.label(RichText::new(err).color(ERROR_RED));
        ui.end_row();
    }
}

pub(super) fn stats_section(ui: &mut Ui, world: &World, state: &InspectorState) {
    let Some(s) = world.get_resource::<FrameStats>() else {
        ui.weak("no FrameStats (call antumbra::add_plugin)");
        return;
    };
    Grid::new("antumbra_stats")
        .num_columns(2)
        .striped(true)
        .show(ui, |ui| {
            let mut kv = |k: &str, v: String| {
                ui.label(k);
                ui.monospace(v);
                ui.end_row();
            };
            kv("frame", s.frame.to_string());
            kv("mode", s.mode.to_string());
            kv(
                "lights total / visible",
                format!("{} / {}", s.lights_total, s.lights_visible),
            );
            kv(
                "lights culled / invalid",
                format!("{} / {}", s.lights_culled, s.lights_invalid),
            );
            kv("passes", s.passes.to_string());
            kv("draw calls", s.draw_calls.to_string());
            for (stage, ms) in &s.cpu_ms {
                kv(&format!("cpu {stage}"), format!("{ms:.3} ms"));
            }
            for (pass, ms) in &s.gpu_ms {
                kv(&format!("gpu {pass}"), format!("{ms:.3} ms"));
            }
        });
    history_plot(ui, state);
}

/// Frame time (white), summed GPU time (orange) and summed CPU stage time (cyan) of the last
/// frames, 0 at the bottom. The
/// scale follows the 95th percentile, so one long frame (the first, a resize) does not flatten
/// the rest; longer frames touch the top.
fn history_plot(ui: &mut Ui, state: &InspectorState) {
    let frame = &state.frame_ms;
    let gpu = &state.gpu_ms;
    let cpu = &state.cpu_ms;
    let top = (frame.percentile(0.95).max(gpu.percentile(0.95)) * 1.2).max(1.0);
    // Round the scale up to 1, 2 or 5 × 10ⁿ so the label stays readable.
    let mag = 10f32.powf(top.log10().floor());
    let top = [1.0, 2.0, 5.0, 10.0]
        .iter()
        .map(|m| m * mag)
        .find(|v| *v >= top)
        .unwrap_or(top);
    ui.label(format!(
        "frame {:.2} ms, gpu {:.2} ms, cpu {:.3} ms (scale 0–{top} ms, {} frames)",
        frame.last().unwrap_or(0.0),
        gpu.last().unwrap_or(0.0),
        cpu.last().unwrap_or(0.0),
        HISTORY_LEN
    ));
    let width = ui.available_width().max(100.0);
    let (rect, _) = ui.allocate_exact_size(egui::vec2(width, 60.0), Sense::hover());
    let painter = ui.painter_at(rect);
    painter.rect_filled(rect, 2.0, Color32::from_gray(20));
    let dx = rect.width() / (HISTORY_LEN.max(2) - 1) as f32;
    let line = |h: &History, color: Color32| {
        let n = h.len();
        let points: Vec<_> = h
            .iter()
            .enumerate()
            .map(|(i, v)| {
                let x = rect.right() - (n - 1 - i) as f32 * dx;
                let y = rect.bottom() - (v / top).clamp(0.0, 1.0) * rect.height();
                pos2(x, y)
            })
            .collect();
        if points.len() >= 2 {
            painter.add(Shape::line(points, Stroke::new(1.0, color)));
        }
    };
    line(frame, Color32::from_gray(230));
    line(gpu, Color32::from_rgb(255, 160, 40));
    line(cpu, Color32::from_rgb(80, 200, 255));
}
