//! The frame's views: [`Renderer::render_world`] renders every `ExtractedView` in draw order.
//!
//! Consumes `ExtractedViews` (or, with no active camera, the `ExtractedView` resource as the
//! single-camera code did), `FrameLights`, `FrameDraws`, `FrameShadows` and the stores;
//! produces each view's image in its viewport rectangle of its target (the game's target, or
//! an offscreen texture the renderer owns for the camera, [`Renderer::camera_texture`]), and
//! the frame's `FrameStats`.
//!
//! Per view: the view uniform, lights and draws buffers (group 0), the HDR and depth targets,
//! the mode's size-dependent resources and pipelines ([`ViewState`], kept by camera entity and
//! released when the camera stops being rendered), the screen-space shadow masks, and the
//! cascades of directional lights. Shared: the shadow atlas — spot and point views rendered
//! once per frame by the first view ([`FrameShadows::for_camera`]) — light shaping, meshes,
//! textures, tonemap and sky pipelines. Each view is recorded and submitted on its own, so
//! buffers written with `queue.write_buffer` between views (view constants, shadow table) hold
//! each view's data when its commands run.
//!
//! Invariants: a view never draws outside its target (its rectangle is clamped to the target
//! actually passed; one starting outside is skipped with a warning); the first view on a
//! target clears it, later ones load it.

use bevy_ecs::prelude::*;
use glam::UVec2;

use super::*;
use crate::camera::{CameraTarget, ViewportSize};
use crate::stats::FrameStats;
use crate::views::ExtractedViews;

/// Where a view stands in the frame's order.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ViewOrder {
    /// The frame's first view: uploads the shared data, renders the shared shadow views, is
    /// timed, clears its target.
    First,
    /// A later view, the first on its target (clears it).
    NewTarget,
    /// A later view on a target an earlier view drew into (loads it).
    SharedTarget,
}

/// The size-dependent state of one view (the renderer's own fields hold the first view's).
pub struct ViewState {
    targets: Option<targets::Targets>,
    frame: upload::FrameBuffers,
    modes: modes::Modes,
    /// The view's packed lights, draws and shaping (relative to its own render origin).
    prepared: prepare::Prepared,
    last_exposure: f32,
}

/// Which target a view draws into.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
enum TargetId {
    Main,
    Camera(Entity),
}

impl Renderer {
    fn new_view_state(&self) -> ViewState {
        ViewState {
            targets: None,
            frame: upload::FrameBuffers::new(&self.device, &self.layouts.frame, &self.shaping),
            modes: modes::Modes::new(self.workarounds),
            prepared: Default::default(),
            last_exposure: 1.0,
        }
    }

    fn swap_view_state(&mut self, state: &mut ViewState) {
        std::mem::swap(&mut self.targets, &mut state.targets);
        std::mem::swap(&mut self.frame, &mut state.frame);
        std::mem::swap(&mut self.modes, &mut state.modes);
        std::mem::swap(&mut self.prepared, &mut state.prepared);
        std::mem::swap(&mut self.last_exposure, &mut state.last_exposure);
    }

    /// The texture an offscreen camera (`CameraTarget::Offscreen`) was last rendered into
    /// (`output_format`, `TEXTURE_BINDING | COPY_SRC`), while the camera is rendered.
    pub fn camera_texture(&self, camera: Entity) -> Option<&wgpu::Texture> {
        self.camera_targets.get(&camera)
    }

    /// Views whose size-dependent state the renderer holds besides the first's (memory
    /// reports and tests).
    pub fn extra_view_states(&self) -> usize {
        self.view_states.len()
    }

    fn camera_target(&mut self, camera: Entity, width: u32, height: u32) -> wgpu::Texture {
        let fits = |t: &wgpu::Texture| (t.width(), t.height()) == (width, height);
        if let Some(t) = self.camera_targets.get(&camera).filter(|t| fits(t)) {
            return t.clone();
        }
        let texture = self.device.create_texture(&wgpu::TextureDescriptor {
            label: Some("antumbra camera target"),
            size: wgpu::Extent3d {
                width,
                height,
                depth_or_array_layers: 1,
            },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: self.output_format,
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT
                | wgpu::TextureUsages::TEXTURE_BINDING
                | wgpu::TextureUsages::COPY_SRC,
            view_formats: &[],
        });
        self.camera_targets.insert(camera, texture.clone());
        texture
    }

    /// Renders the world's current frame resources — every view, in draw order — and updates
    /// its `FrameStats`. `target` (`width × height`, `output_format`) receives the views whose
    /// `Camera::target` is `Main`. Run the plugin's schedule first.
    pub fn render_world(
        &mut self,
        world: &mut World,
        target: &wgpu::TextureView,
        width: u32,
        height: u32,
    ) -> Result<RenderReport, RenderError> {
        if let Some(reason) = self.device_lost() {
            return Err(RenderError::DeviceLost(reason));
        }
        let start = std::time::Instant::now();
        let lights = world
            .get_resource_ref::<FrameLights>()
            .ok_or(RenderError::MissingResource("FrameLights"))?;
        let draws = world
            .get_resource_ref::<FrameDraws>()
            .ok_or(RenderError::MissingResource("FrameDraws"))?;
        let lights_tick = (world.id(), lights.last_changed());
        let draws_tick = (world.id(), draws.last_changed());
        let fallback = world
            .get_resource::<ExtractedView>()
            .ok_or(RenderError::MissingResource("ExtractedView"))?;
        let views: Vec<&ExtractedView> = match world.get_resource::<ExtractedViews>() {
            Some(v) if !v.views.is_empty() => v.views.iter().collect(),
            _ => vec![fallback],
        };
        let main_size = world
            .get_resource::<ViewportSize>()
            .map_or(UVec2::new(width, height), |v| v.0);
        let meshes = world
            .get_resource::<MeshStore>()
            .ok_or(RenderError::MissingResource("MeshStore"))?;
        let textures = world
            .get_resource::<TextureStore>()
            .ok_or(RenderError::MissingResource("TextureStore"))?;
        let shadows = world.get_resource::<FrameShadows>();
        if self.shadow_world != Some(world.id()) {
            self.shadow.invalidate();
            self.shadow_world = Some(world.id());
        }
        let shadow_counts = shadows.map(|s| s.counts).unwrap_or_default();
        let mut report = RenderReport::default();
        let mut drawn: Vec<TargetId> = Vec::new();
        let mut kept: Vec<Entity> = Vec::new();
        let renderer_mode = self.mode;
        for view in &views {
            let (id, texture, size) = match view.target {
                CameraTarget::Main => (TargetId::Main, None, UVec2::new(width, height)),
                CameraTarget::Offscreen { width, height } => {
                    let t = self.camera_target(view.entity, width, height);
                    (
                        TargetId::Camera(view.entity),
                        Some(t),
                        UVec2::new(width, height),
                    )
                }
            };
            let Some(rect) = view_rect(view, size, main_size, id == TargetId::Main) else {
                log::warn!(
                    "camera {}: viewport at {} is outside its {}×{} target; not rendered",
                    view.entity,
                    view.viewport_origin,
                    size.x,
                    size.y
                );
                continue;
            };
            let order = if report.views == 0 {
                ViewOrder::First
            } else if drawn.contains(&id) {
                ViewOrder::SharedTarget
            } else {
                ViewOrder::NewTarget
            };
            drawn.push(id);
            let own_shadows = (views.len() > 1)
                .then(|| shadows.map(|s| s.for_camera(view.entity)))
                .flatten();
            let input = FrameInput {
                view,
                lights: &lights,
                draws: &draws,
                meshes,
                textures,
                lights_changed: self.lights_tick != Some(lights_tick),
                draws_changed: self.draws_tick != Some(draws_tick),
                shadows: own_shadows.as_ref().or(shadows),
            };
            let offscreen_view = texture.map(|t| t.create_view(&Default::default()));
            let out = offscreen_view.as_ref().unwrap_or(target);
            self.mode = view.mode.unwrap_or(renderer_mode);
            let one = if order == ViewOrder::First {
                self.render_view(&input, out, rect, order)
            } else {
                kept.push(view.entity);
                let mut state = match self.view_states.remove(&view.entity) {
                    Some(s) => s,
                    None => self.new_view_state(),
                };
                self.swap_view_state(&mut state);
                let one = self.render_view(&input, out, rect, order);
                self.swap_view_state(&mut state);
                self.view_states.insert(view.entity, state);
                one
            };
            self.mode = renderer_mode;
            merge(&mut report, one);
        }
        // Cameras no longer rendered give their state back.
        self.view_states.retain(|e, _| kept.contains(e));
        let offscreen: Vec<Entity> = views
            .iter()
            .filter(|v| matches!(v.target, CameraTarget::Offscreen { .. }))
            .map(|v| v.entity)
            .collect();
        self.camera_targets.retain(|e, _| offscreen.contains(e));
        self.lights_tick = Some(lights_tick);
        self.draws_tick = Some(draws_tick);
        let summary = (
            lights.total,
            lights.lights.len() as u32,
            lights.culled,
            lights.invalid,
        );
        let gpu = self
            .timer
            .as_ref()
            .map(|t| t.last.clone())
            .unwrap_or_default();
        let mut stats = world
            .get_resource_mut::<FrameStats>()
            .ok_or(RenderError::MissingResource("FrameStats"))?;
        stats.frame += 1;
        (
            stats.lights_total,
            stats.lights_visible,
            stats.lights_culled,
            stats.lights_invalid,
        ) = summary;
        stats.views = report.views;
        stats.draw_calls = report.draw_calls;
        stats.passes = report.passes;
        stats.pass_names = report.pass_names.clone();
        stats.pipeline_key = report.pipeline_key.clone();
        stats.mode = report.mode.name();
        stats.light_list_overflow = report.light_list_overflow;
        stats.shadow_views_total = shadow_counts.views_total;
        stats.shadow_views_rendered = report.shadow_views_rendered;
        stats.shadow_views_deferred = report.shadow_views_deferred;
        stats.msaa_samples = report.msaa_samples;
        stats.fallback_pipelines = report.fallback_pipelines;
        stats.fallback_frames += u64::from(report.fallback_pipelines > 0);
        stats.shadow_views_lowered = shadow_counts.views_lowered;
        stats.shadow_views_dropped = shadow_counts.views_dropped;
        stats.light_uploads += report.lights_uploaded as u64;
        stats.gpu_ms = gpu;
        stats.record_cpu("render", start.elapsed());
        Ok(report)
    }
}

/// The rectangle `view` draws into on a `size` target: its viewport, clamped to the target
/// (a view covering the whole `main_size` main target covers the whole target passed, as the
/// single-camera renderer did); None when it starts outside.
fn view_rect(
    view: &ExtractedView,
    size: UVec2,
    main_size: UVec2,
    main: bool,
) -> Option<ViewportRect> {
    let size = size.max(UVec2::ONE);
    if main && view.viewport_origin == UVec2::ZERO && (view.viewport == main_size || !view.valid) {
        return Some(ViewportRect::full(size));
    }
    let o = view.viewport_origin;
    if o.x >= size.x || o.y >= size.y {
        return None;
    }
    let s = view.viewport.max(UVec2::ONE).min(size - o);
    Some(ViewportRect::new(o.x, o.y, s.x, s.y))
}

/// Adds one view's report to the frame's: counts add up, the rest is the first view's.
fn merge(total: &mut RenderReport, one: RenderReport) {
    if total.views == 0 {
        *total = one;
        return;
    }
    total.views += one.views;
    total.draw_calls += one.draw_calls;
    total.passes += one.passes;
    total.pass_names.extend(one.pass_names);
    total.light_list_overflow += one.light_list_overflow;
    total.shadow_views_rendered += one.shadow_views_rendered;
    total.shadow_views_deferred += one.shadow_views_deferred;
    total.fallback_pipelines += one.fallback_pipelines;
    total.lights_uploaded |= one.lights_uploaded;
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn camera_view_rects_stay_inside_the_target() {
        let mut v = ExtractedView {
            viewport: UVec2::new(64, 64),
            viewport_origin: UVec2::new(64, 0),
            ..Default::default()
        };
        let r = view_rect(&v, UVec2::new(128, 64), UVec2::new(128, 64), true);
        assert_eq!(r, Some(ViewportRect::new(64, 0, 64, 64)));
        // A smaller target than the extraction assumed: clamped, or skipped.
        let r = view_rect(&v, UVec2::new(100, 32), UVec2::new(128, 64), true);
        assert_eq!(r, Some(ViewportRect::new(64, 0, 36, 32)));
        assert_eq!(
            view_rect(&v, UVec2::new(64, 64), UVec2::new(128, 64), true),
            None
        );
        // The whole main target follows the size passed to `render_world`.
        v.viewport_origin = UVec2::ZERO;
        v.viewport = UVec2::new(128, 64);
        let r = view_rect(&v, UVec2::new(32, 16), UVec2::new(128, 64), true);
        assert_eq!(r, Some(ViewportRect::new(0, 0, 32, 16)));
    }
}
