//! The panel's "Lights" section: the list, add / duplicate / delete, and the editor of the
//! selected light (every field, its transform, enabled).
//!
//! Consumes the `World` and the [`InspectorState`]; produces at most one edit per frame, which
//! goes through [`apply_edit`] / [`apply_transform_edit`] and is written to the world only when
//! valid. A refused edit leaves the component as it was and shows the reason in red next to
//! the field until the field is next edited successfully.

use bevy_ecs::prelude::*;
use egui::{Color32, ComboBox, DragValue, Grid, Response, RichText, ScrollArea, Ui};
use glam::Vec3;

use super::InspectorState;
use super::edit::{
    IntensityUnit, LightEdit, LightKind, LightValue, TransformEdit, apply_edit,
    apply_transform_edit, yaw_pitch_roll_deg,
};
use super::world::{
    LightStatus, add_light, delete_light, duplicate_light, list_lights, read_light, set_enabled,
    write_light,
};
use crate::light::SpotMode;
use crate::transform::Transform;

pub(super) const ERROR_RED: Color32 = Color32::from_rgb(255, 90, 90);

fn status_color(s: &LightStatus) -> Color32 {
    match s {
        LightStatus::Visible => Color32::from_rgb(120, 220, 120),
        LightStatus::Culled => Color32::GRAY,
        LightStatus::Invalid(_) => ERROR_RED,
        LightStatus::Disabled => Color32::DARK_GRAY,
        LightStatus::Ambient => Color32::LIGHT_BLUE,
    }
}

/// The list, the add buttons and, when a light is selected, its editor.
pub(super) fn lights_section(ui: &mut Ui, world: &mut World, state: &mut InspectorState) {
    let entries = list_lights(world);
    if state
        .selected
        .is_some_and(|e| !entries.iter().any(|l| l.entity == e))
    {
        state.selected = None;
    }
    ScrollArea::vertical()
        .id_salt("antumbra_lights_list")
        .max_height(180.0)
        .show(ui, |ui| {
            Grid::new("antumbra_lights_grid")
                .num_columns(3)
                .striped(true)
                .show(ui, |ui| {
                    for entry in &entries {
                        let selected = state.selected == Some(entry.entity);
                        if ui.selectable_label(selected, &entry.name).clicked() {
                            state.selected = Some(entry.entity);
                        }
                        ui.label(entry.kind.name());
                        let status =
                            ui.colored_label(status_color(&entry.status), entry.status.label());
                        if let LightStatus::Invalid(reason) = &entry.status {
                            status.on_hover_text(reason);
                        }
                        ui.end_row();
                    }
                });
        });
    ui.horizontal_wrapped(|ui| {
        ui.label("Add at focus:");
        for kind in LightKind::PLACEABLE {
            if ui.button(format!("+ {}", kind.name())).clicked() {
                state.selected = Some(add_light(world, kind));
            }
        }
    });
    let Some(e) = state.selected else {
        ui.weak("Select a light to edit it.");
        return;
    };
    if state.errors_for != Some(e) {
        state.errors.clear();
        state.shadow_error = None;
        state.errors_for = Some(e);
    }
    ui.separator();
    ui.horizontal(|ui| {
        if ui.button("Duplicate").clicked()
            && let Some(copy) = duplicate_light(world, e)
        {
            state.selected = Some(copy);
        }
        if ui.button("Delete").clicked() {
            delete_light(world, e);
            state.selected = None;
        }
    });
    if state.selected == Some(e) {
        light_editor(ui, world, state, e);
        shadows_block(ui, world, state, e);
    }
}

/// A label in the grid's first column, the widget(s), and below them the field's error in red.
fn row(
    ui: &mut Ui,
    state: &InspectorState,
    label: &str,
    field: &str,
    add: impl FnOnce(&mut Ui, egui::Id),
) {
    let l = ui.label(label);
    ui.horizontal(|ui| add(ui, l.id));
    ui.end_row();
    // The refusal goes on its own row under the field, wrapped, so the panel keeps its width.
    if let Some(err) = state.errors.get(field) {
        ui.label("");
        ui.scope(|ui| {
            ui.set_max_width(220.0);
            ui.add(egui::Label::new(RichText::new(err).color(ERROR_RED)).wrap());
        });
        ui.end_row();
    }
}

/// A DragValue named by `label_id` for screen readers and tests.
fn drag(ui: &mut Ui, label_id: egui::Id, v: &mut f32, speed: f32) -> Response {
    ui.add(DragValue::new(v).speed(speed).max_decimals(4))
        .labelled_by(label_id)
}

fn drag_named(ui: &mut Ui, name: &str, v: &mut f32, speed: f32) -> Response {
    ui.add(DragValue::new(v).speed(speed).max_decimals(4))
        .accessible_name(name)
}

/// Three DragValues (`name x`, `name y`, `name z`); the new vector when one changed.
fn vec3(ui: &mut Ui, name: &str, v: Vec3, speed: f32) -> Option<Vec3> {
    let mut a = v.to_array();
    let mut changed = false;
    for (i, axis) in ["x", "y", "z"].iter().enumerate() {
        changed |= drag_named(ui, &format!("{name} {axis}"), &mut a[i], speed).changed();
    }
    changed.then(|| Vec3::from_array(a))
}

fn light_editor(ui: &mut Ui, world: &mut World, state: &mut InspectorState, e: Entity) {
    let Some((value, enabled)) = read_light(world, e) else {
        return;
    };
    let mut on = enabled;
    if ui.checkbox(&mut on, "Enabled").changed() {
        set_enabled(world, e, on);
    }
    if let Some(bad) = world.get::<crate::light::InvalidLight>(e) {
        ui.label(RichText::new(format!("refused: {}", bad.0)).color(ERROR_RED));
    }
    let mut edit: Option<LightEdit> = None;
    Grid::new("antumbra_light_fields")
        .num_columns(2)
        .show(ui, |ui| light_fields(ui, state, &value, &mut edit));
    if let Some(edit) = edit {
        match apply_edit(&value, edit) {
            Ok(next) => {
                state.errors.remove(edit.field());
                write_light(world, e, next);
            }
            Err(err) => {
                state.errors.insert(edit.field(), err.to_string());
            }
        }
    }
    if let Some(t) = world.get::<Transform>(e).copied() {
        ui.separator();
        let mut tedit = None;
        Grid::new("antumbra_light_transform")
            .num_columns(2)
            .show(ui, |ui| transform_fields(ui, state, e, &t, &mut tedit));
        if let Some(tedit) = tedit {
            match apply_transform_edit(&t, tedit) {
                Ok(next) => {
                    state.errors.remove(tedit.field());
                    if let TransformEdit::YawPitchRollDeg(ypr) = tedit {
                        state.euler = Some((e, next.rotation, ypr));
                    }
                    if let Some(mut c) = world.get_mut::<Transform>(e)
                        && *c != next
                    {
                        *c = next;
                    }
                }
                Err(err) => {
                    state.errors.insert(tedit.field(), err.to_string());
                }
            }
        }
    }
}

/// The selected light's shadow settings, below its transform.
fn shadows_block(ui: &mut Ui, world: &mut World, state: &mut InspectorState, e: Entity) {
    let Some((value, _)) = read_light(world, e) else {
        return;
    };
    ui.separator();
    super::shadows_ui::shadow_editor(ui, world, state, e, value.kind());
    super::shaping_ui::shaping_editor(ui, world, &mut state.shaping, e, value.kind());
}

fn light_fields(ui: &mut Ui, state: &InspectorState, v: &LightValue, edit: &mut Option<LightEdit>) {
    let mut set = |e: LightEdit| *edit = Some(e);
    let color = v.color();
    row(ui, state, "Color", "color", |ui, id| {
        // The picker edits the hue at a maximum of 1; the channels below go above 1.
        let scale = color.max_element().max(1.0);
        let mut rgb = (color / scale).to_array();
        let picker = egui::widgets::color_picker::color_edit_button_rgb(ui, &mut rgb)
            .labelled_by(id)
            .on_hover_text("linear RGB");
        if picker.changed() {
            set(LightEdit::Color(Vec3::from_array(rgb) * scale));
        }
        if let Some(c) = vec3_rgb(ui, color) {
            set(LightEdit::Color(c));
        }
    });
    let (value, unit) = v.intensity();
    row(ui, state, "Intensity", "intensity", |ui, id| {
        let mut x = value;
        if drag(ui, id, &mut x, (value.abs() * 0.01).max(0.01)).changed() {
            set(LightEdit::Intensity { value: x, unit });
        }
        let units = v.units();
        if units.len() > 1 {
            let mut u = unit;
            ComboBox::from_id_salt("antumbra_intensity_unit")
                .selected_text(unit.symbol())
                .width(48.0)
                .show_ui(ui, |ui| {
                    for option in units {
                        ui.selectable_value(&mut u, *option, option.symbol());
                    }
                })
                .response
                .accessible_name("intensity unit");
            if u != unit {
                set(LightEdit::SwitchUnit(u));
            }
        } else {
            ui.label(unit.symbol());
        }
    });
    let punctual = matches!(v, LightValue::Point(_) | LightValue::Spot(_));
    if punctual && (unit == IntensityUnit::Lumens || unit == IntensityUnit::Candela) {
        let (lm, cd) = match unit {
            IntensityUnit::Lumens => (value, value / (4.0 * std::f32::consts::PI)),
            _ => (value * 4.0 * std::f32::consts::PI, value),
        };
        ui.label("");
        ui.weak(format!("= {lm:.1} lm = {cd:.2} cd"));
        ui.end_row();
    }
    match v {
        LightValue::Point(_) | LightValue::Spot(_) => {
            let (range, radius, peak_cd) = match v {
                LightValue::Point(l) => (l.range_m, l.radius_m, l.intensity.candela()),
                LightValue::Spot(l) => (l.range_m, l.radius_m, l.intensity.candela()),
                _ => unreachable!(),
            };
            row(ui, state, "Range (m)", "range_m", |ui, id| {
                let mut unbounded = range.is_infinite();
                if !unbounded {
                    let mut x = range;
                    if drag(ui, id, &mut x, 0.05).changed() {
                        set(LightEdit::RangeM(x));
                    }
                }
                // ∞ is glTF's undefined range (pure inverse square); turning it off starts
                // the window where the unbounded light was culled anyway.
                let toggle = ui
                    .checkbox(&mut unbounded, "∞")
                    .on_hover_text("Unbounded range: pure inverse-square falloff");
                if toggle.changed() {
                    set(LightEdit::RangeM(if unbounded {
                        f32::INFINITY
                    } else {
                        crate::shading::unbounded_cull_radius_m(peak_cd)
                    }));
                }
            });
            row(ui, state, "Source radius (m)", "radius_m", |ui, id| {
                let mut x = radius;
                if drag(ui, id, &mut x, 0.005).changed() {
                    set(LightEdit::RadiusM(x));
                }
            });
        }
        LightValue::Directional(d) => {
            row(
                ui,
                state,
                "Angular diameter (°)",
                "angular_diameter_rad",
                |ui, id| {
                    let mut x = d.angular_diameter_rad.to_degrees();
                    if drag(ui, id, &mut x, 0.01).changed() {
                        set(LightEdit::AngularDiameterDeg(x));
                    }
                },
            );
        }
        LightValue::Rect(_) | LightValue::Disk(_) => area_rows(ui, state, v, &mut set),
        LightValue::Ambient(_) => {}
    }
    if let LightValue::Spot(s) = v {
        let outer = s.outer_angle_rad.to_degrees();
        row(ui, state, "Inner angle (°)", "inner_angle", |ui, id| {
            let mut x = s.inner_angle_rad.to_degrees();
            // The range keeps inner ≤ outer; outer edits pull inner down (see `LightEdit`).
            let r = ui
                .add(
                    DragValue::new(&mut x)
                        .speed(0.1)
                        .range(0.0..=outer)
                        .max_decimals(3),
                )
                .labelled_by(id);
            if r.changed() {
                set(LightEdit::InnerDeg(x));
            }
        });
        row(ui, state, "Outer angle (°)", "outer_angle", |ui, id| {
            let mut x = outer;
            if drag(ui, id, &mut x, 0.1).changed() {
                set(LightEdit::OuterDeg(x));
            }
        });
        row(ui, state, "Cone edge", "mode", |ui, _| {
            let mut m = s.mode;
            ui.selectable_value(&mut m, SpotMode::Hard, "Hard");
            ui.selectable_value(&mut m, SpotMode::Smooth, "Smooth");
            if m != s.mode {
                set(LightEdit::SpotMode(m));
            }
        });
    }
}

fn vec3_rgb(ui: &mut Ui, c: Vec3) -> Option<Vec3> {
    let mut a = c.to_array();
    let mut changed = false;
    for (i, ch) in ["r", "g", "b"].iter().enumerate() {
        changed |= drag_named(ui, &format!("color {ch}"), &mut a[i], 0.005).changed();
    }
    changed.then(|| Vec3::from_array(a))
}

fn transform_fields(
    ui: &mut Ui,
    state: &mut InspectorState,
    e: Entity,
    t: &Transform,
    edit: &mut Option<TransformEdit>,
) {
    // Keep the angles the user typed while the rotation is the one they produced, so the
    // fields do not jump between equivalent Euler triples.
    let ypr = match state.euler {
        Some((who, q, ypr)) if who == e && q == t.rotation => ypr,
        _ => {
            let ypr = yaw_pitch_roll_deg(t.rotation);
            state.euler = Some((e, t.rotation, ypr));
            ypr
        }
    };
    row(ui, state, "Position (m)", "position", |ui, _| {
        if let Some(p) = vec3(ui, "position", t.translation, 0.02) {
            *edit = Some(TransformEdit::Position(p));
        }
    });
    row(ui, state, "Yaw/pitch/roll (°)", "rotation", |ui, _| {
        let mut a = ypr.to_array();
        let mut changed = false;
        for (i, n) in ["yaw", "pitch", "roll"].iter().enumerate() {
            changed |= drag_named(ui, n, &mut a[i], 0.5).changed();
        }
        if changed {
            *edit = Some(TransformEdit::YawPitchRollDeg(Vec3::from_array(a)));
        }
    });
    row(ui, state, "Scale", "scale", |ui, _| {
        if let Some(s) = vec3(ui, "scale", t.scale, 0.01) {
            *edit = Some(TransformEdit::Scale(s));
        }
    });
}

/// An area light's luminance ↔ power line, range and size rows (Φ = π·L·A).
fn area_rows(ui: &mut Ui, state: &InspectorState, v: &LightValue, set: &mut impl FnMut(LightEdit)) {
    let (intensity, range, area) = match v {
        LightValue::Rect(l) => (l.intensity, l.range_m, l.area_m2()),
        LightValue::Disk(l) => (l.intensity, l.range_m, l.area_m2()),
        _ => return,
    };
    let nits = intensity.nits(area);
    ui.label("");
    ui.weak(format!(
        "= {:.1} lm = {nits:.1} nits (one-sided, π·L·A)",
        std::f32::consts::PI * nits * area
    ));
    ui.end_row();
    row(ui, state, "Range (m)", "range_m", |ui, id| {
        let mut x = range;
        if range.is_finite() && drag(ui, id, &mut x, 0.05).changed() {
            set(LightEdit::RangeM(x));
        }
    });
    match v {
        LightValue::Rect(l) => {
            row(ui, state, "Width (m)", "width_m", |ui, id| {
                let mut x = l.width_m;
                if drag(ui, id, &mut x, 0.01).changed() {
                    set(LightEdit::WidthM(x));
                }
            });
            row(ui, state, "Height (m)", "height_m", |ui, id| {
                let mut x = l.height_m;
                if drag(ui, id, &mut x, 0.01).changed() {
                    set(LightEdit::HeightM(x));
                }
            });
        }
        LightValue::Disk(l) => {
            row(ui, state, "Radius (m)", "radius_m", |ui, id| {
                let mut x = l.radius_m;
                if drag(ui, id, &mut x, 0.005).changed() {
                    set(LightEdit::RadiusM(x));
                }
            });
        }
        _ => {}
    }
}
