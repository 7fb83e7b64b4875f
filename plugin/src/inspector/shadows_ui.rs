//! The panel's shadow editors: a light's `ShadowSettings` (on/off, technique and its
//! parameters, resolution, bias, cascades for directional lights, priority) and, in the
//! "Objects" section, each drawable's casts / receives flags.
//!
//! Consumes the selected light's `ShadowSettings` (absent = no shadows) and the drawables'
//! `NotShadowCaster` / `NotShadowReceiver` markers; produces component writes. A settings edit
//! is applied to a copy and checked with `ShadowSettings::validate` (the check scene loading
//! uses) first; a refusal is shown in red next to the field and the last good value stays.

use bevy_ecs::prelude::*;
use egui::{ComboBox, DragValue, Grid, RichText, ScrollArea, Ui};

use super::InspectorState;
use super::edit::LightKind;
use super::lights_ui::ERROR_RED;
use crate::mesh::Mesh3d;
use crate::shadow::{
    MomentFormat, NotShadowCaster, NotShadowReceiver, PlanarMode, ShadowSettings, ShadowTechnique,
};

/// Each technique with the parameters it starts with when picked in the panel.
pub const TECHNIQUES: [ShadowTechnique; 12] = [
    ShadowTechnique::Hard,
    ShadowTechnique::Pcf { kernel: 3 },
    ShadowTechnique::Vsm {
        blur_radius: 2,
        bleed_reduction: 0.2,
    },
    ShadowTechnique::Esm { exponent: 40.0 },
    ShadowTechnique::Evsm {
        exponents: [40.0, 5.0],
        format: MomentFormat::F32,
    },
    ShadowTechnique::Msm { moment_bias: 3e-5 },
    ShadowTechnique::Pcss {
        light_size: 0.0,
        blocker_samples: 16,
        filter_samples: 16,
        max_penumbra_texels: 16,
    },
    ShadowTechnique::ScreenMask,
    ShadowTechnique::Planar {
        mode: PlanarMode::Correct,
    },
    ShadowTechnique::Planar {
        mode: PlanarMode::Cheap { opacity: 0.75 },
    },
    ShadowTechnique::Volume,
    ShadowTechnique::Raytraced {
        rays: 1,
        denoise: false,
    },
];

/// Applies `edit` to a copy of `current` (the defaults when the light has none) and validates
/// it; `Ok` holds the settings to write.
pub fn apply_shadow_edit(
    current: Option<ShadowSettings>,
    edit: impl FnOnce(&mut ShadowSettings),
) -> Result<ShadowSettings, String> {
    let mut next = current.unwrap_or_default();
    edit(&mut next);
    next.validate().map_err(|e| e.to_string())?;
    Ok(next)
}

/// One labelled row with a DragValue; the new value when it changed.
fn drag_row<T: egui::emath::Numeric>(ui: &mut Ui, label: &str, v: T, speed: f64) -> Option<T> {
    let l = ui.label(label);
    let mut x = v;
    let changed = ui
        .add(DragValue::new(&mut x).speed(speed).max_decimals(5))
        .labelled_by(l.id)
        .changed();
    ui.end_row();
    changed.then_some(x)
}

/// The "Shadows" block of the light editor for entity `e` of `kind`.
pub(super) fn shadow_editor(
    ui: &mut Ui,
    world: &mut World,
    state: &mut InspectorState,
    e: Entity,
    kind: LightKind,
) {
    if kind == LightKind::Ambient {
        return;
    }
    if matches!(kind, LightKind::Rect | LightKind::Disk) {
        ui.weak(
            "Area lights: raytraced or a shadow-map technique (maps: PCSS-sized by the emitter).",
        );
    }
    let current = world.get::<ShadowSettings>(e).copied();
    let mut on = current.is_some_and(|s| s.enabled);
    let mut edit: Option<Box<dyn FnOnce(&mut ShadowSettings)>> = None;
    if ui.checkbox(&mut on, "Casts shadows").changed() {
        edit = Some(Box::new(move |s: &mut ShadowSettings| s.enabled = on));
    }
    if let Some(s) = current.filter(|s| s.enabled) {
        Grid::new("antumbra_shadow_fields")
            .num_columns(2)
            .show(ui, |ui| {
                let l = ui.label("Technique");
                let mut t = s.technique;
                ComboBox::from_id_salt("antumbra_shadow_technique")
                    .selected_text(t.name())
                    .show_ui(ui, |ui| {
                        for option in TECHNIQUES {
                            let picked = option.name() == t.name();
                            if ui.selectable_label(picked, option.name()).clicked() && !picked {
                                t = option;
                            }
                        }
                    })
                    .response
                    .labelled_by(l.id);
                ui.end_row();
                if let Some(t) = technique_rows(ui, t).or((t != s.technique).then_some(t)) {
                    edit = Some(Box::new(move |s: &mut ShadowSettings| s.technique = t));
                }
                if let Some(r) = drag_row(ui, "Resolution (texels)", s.resolution, 16.0) {
                    edit = Some(Box::new(move |s: &mut ShadowSettings| s.resolution = r));
                }
                let b = s.bias;
                if let Some(v) = drag_row(ui, "Bias constant", b.constant, 0.1) {
                    edit = Some(Box::new(move |s: &mut ShadowSettings| s.bias.constant = v));
                }
                if let Some(v) = drag_row(ui, "Bias slope-scaled", b.slope_scaled, 0.05) {
                    edit = Some(Box::new(move |s: &mut ShadowSettings| {
                        s.bias.slope_scaled = v
                    }));
                }
                if let Some(v) =
                    drag_row(ui, "Normal offset (texels)", b.normal_offset_texels, 0.05)
                {
                    edit = Some(Box::new(move |s: &mut ShadowSettings| {
                        s.bias.normal_offset_texels = v
                    }));
                }
                if kind == LightKind::Directional {
                    let c = s.cascades;
                    if let Some(v) = drag_row(ui, "Cascades", c.count, 0.05) {
                        edit = Some(Box::new(move |s: &mut ShadowSettings| s.cascades.count = v));
                    }
                    if let Some(v) = drag_row(ui, "Split lambda", c.lambda, 0.01) {
                        edit = Some(Box::new(move |s: &mut ShadowSettings| {
                            s.cascades.lambda = v
                        }));
                    }
                    if let Some(v) = drag_row(ui, "Shadow distance (m)", c.max_distance_m, 0.5) {
                        edit = Some(Box::new(move |s: &mut ShadowSettings| {
                            s.cascades.max_distance_m = v
                        }));
                    }
                    if let Some(v) = drag_row(ui, "Cascade blend", c.blend_band, 0.005) {
                        edit = Some(Box::new(move |s: &mut ShadowSettings| {
                            s.cascades.blend_band = v
                        }));
                    }
                    let mut fit = c.fit_to_receivers;
                    if ui.checkbox(&mut fit, "Fit to visible receivers").changed() {
                        edit = Some(Box::new(move |s: &mut ShadowSettings| {
                            s.cascades.fit_to_receivers = fit
                        }));
                    }
                }
                if let Some(v) = drag_row(ui, "Shadow priority", s.priority, 0.05) {
                    edit = Some(Box::new(move |s: &mut ShadowSettings| s.priority = v));
                }
            });
    }
    if let Some(edit) = edit {
        match apply_shadow_edit(current, edit) {
            Ok(next) => {
                state.shadow_error = None;
                if current != Some(next) {
                    world.entity_mut(e).insert(next);
                }
            }
            Err(err) => state.shadow_error = Some(err),
        }
    }
    if let Some(err) = &state.shadow_error {
        ui.add(egui::Label::new(RichText::new(err).color(ERROR_RED)).wrap());
    }
}

/// The selected technique's own parameters; the edited technique when one changed.
fn technique_rows(ui: &mut Ui, t: ShadowTechnique) -> Option<ShadowTechnique> {
    let mut next = t;
    match &mut next {
        ShadowTechnique::Hard
        | ShadowTechnique::ScreenMask
        | ShadowTechnique::Volume
        | ShadowTechnique::Planar {
            mode: PlanarMode::Correct,
        } => return None,
        ShadowTechnique::Planar {
            mode: PlanarMode::Cheap { opacity },
        } => *opacity = drag_row(ui, "Shadow opacity", *opacity, 0.01)?,
        ShadowTechnique::Pcf { kernel } => *kernel = drag_row(ui, "PCF kernel", *kernel, 0.05)?,
        ShadowTechnique::Vsm {
            blur_radius,
            bleed_reduction,
        } => {
            let r = drag_row(ui, "Blur radius (texels)", *blur_radius, 0.05);
            let b = drag_row(ui, "Bleed reduction", *bleed_reduction, 0.01);
            if r.is_none() && b.is_none() {
                return None;
            }
            *blur_radius = r.unwrap_or(*blur_radius);
            *bleed_reduction = b.unwrap_or(*bleed_reduction);
        }
        ShadowTechnique::Esm { exponent } => {
            *exponent = drag_row(ui, "ESM exponent", *exponent, 0.5)?
        }
        ShadowTechnique::Evsm { exponents, .. } => {
            let p = drag_row(ui, "EVSM exponent +", exponents[0], 0.5);
            let n = drag_row(ui, "EVSM exponent −", exponents[1], 0.1);
            if p.is_none() && n.is_none() {
                return None;
            }
            *exponents = [p.unwrap_or(exponents[0]), n.unwrap_or(exponents[1])];
        }
        ShadowTechnique::Msm { moment_bias } => {
            *moment_bias = drag_row(ui, "Moment bias", *moment_bias, 1e-6)?
        }
        ShadowTechnique::Pcss {
            light_size,
            blocker_samples,
            filter_samples,
            max_penumbra_texels,
        } => {
            let a = drag_row(ui, "Light size (0 = the light's)", *light_size, 0.005);
            let b = drag_row(ui, "Blocker samples", *blocker_samples, 0.1);
            let c = drag_row(ui, "Filter samples", *filter_samples, 0.1);
            let d = drag_row(ui, "Max penumbra (texels)", *max_penumbra_texels, 0.1);
            if a.is_none() && b.is_none() && c.is_none() && d.is_none() {
                return None;
            }
            *light_size = a.unwrap_or(*light_size);
            *blocker_samples = b.unwrap_or(*blocker_samples);
            *filter_samples = c.unwrap_or(*filter_samples);
            *max_penumbra_texels = d.unwrap_or(*max_penumbra_texels);
        }
        ShadowTechnique::Raytraced { rays, denoise } => {
            let r = drag_row(ui, "Rays per pixel", *rays, 0.1);
            ui.label("Denoise");
            let mut d = *denoise;
            let toggled = ui.checkbox(&mut d, "").changed();
            ui.end_row();
            if r.is_none() && !toggled {
                return None;
            }
            *rays = r.unwrap_or(*rays);
            *denoise = d;
        }
    }
    Some(next)
}

/// Sets whether drawable `e` casts and receives shadows (the marker components).
pub fn set_shadow_flags(world: &mut World, e: Entity, casts: bool, receives: bool) {
    let mut entity = world.entity_mut(e);
    match (casts, entity.contains::<NotShadowCaster>()) {
        (true, true) => {
            entity.remove::<NotShadowCaster>();
        }
        (false, false) => {
            entity.insert(NotShadowCaster);
        }
        _ => {}
    }
    match (receives, entity.contains::<NotShadowReceiver>()) {
        (true, true) => {
            entity.remove::<NotShadowReceiver>();
        }
        (false, false) => {
            entity.insert(NotShadowReceiver);
        }
        _ => {}
    }
}

/// The "Objects" section: every drawable with its casts / receives checkboxes.
pub(super) fn objects_section(ui: &mut Ui, world: &mut World) {
    let mut q = world.query_filtered::<(
        Entity,
        Option<&Name>,
        Has<NotShadowCaster>,
        Has<NotShadowReceiver>,
    ), With<Mesh3d>>();
    let mut rows: Vec<(Entity, String, bool, bool)> = q
        .iter(world)
        .map(|(e, n, no_cast, no_receive)| {
            let name = n.map_or_else(|| format!("{e}"), |n| n.as_str().to_owned());
            (e, name, !no_cast, !no_receive)
        })
        .collect();
    rows.sort_by(|a, b| a.1.cmp(&b.1).then(a.0.cmp(&b.0)));
    ScrollArea::vertical()
        .id_salt("antumbra_objects_list")
        .max_height(160.0)
        .show(ui, |ui| {
            Grid::new("antumbra_objects_grid")
                .num_columns(3)
                .striped(true)
                .show(ui, |ui| {
                    for (e, name, casts, receives) in rows {
                        ui.label(&name);
                        let (mut c, mut r) = (casts, receives);
                        let cb = ui.checkbox(&mut c, "casts");
                        let rb = ui.checkbox(&mut r, "receives");
                        cb.on_hover_text(format!("{name} blocks light of shadowed lights"));
                        rb.on_hover_text(format!("shadows fall on {name}"));
                        if (c, r) != (casts, receives) {
                            set_shadow_flags(world, e, c, r);
                        }
                        ui.end_row();
                    }
                });
        });
}
