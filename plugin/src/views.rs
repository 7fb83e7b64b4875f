//! Views as entities: every active `Camera` is one view of the frame.
//!
//! Consumes `Camera` + `GlobalTransform` components and the `ViewportSize` (the size of the
//! game's target); produces `ExtractedViews` (one `ExtractedView` per active, valid camera, in
//! draw order) and keeps the `ExtractedView` resource equal to its first view (or an invalid
//! default view when there is none), so single-camera code keeps working.
//!
//! Invariants: the views are sorted by (`Camera::order`, entity); each view's `viewport` /
//! `viewport_origin` lie inside its target (a rectangle reaching past the target is clamped
//! with a warning, one starting outside it or empty leaves the camera out with an error —
//! never a panic); a view's aspect ratio is its viewport's. Light culling keeps a light when
//! any view sees it ([`ExtractedViews::sphere_visible`]); shadow cascades are made per view.

use bevy_ecs::prelude::*;
use glam::{UVec2, Vec3};

use crate::camera::{Camera, CameraTarget, ExtractedView, ViewportRect, ViewportSize};
use crate::transform::GlobalTransform;

/// The frame's views, in draw order (empty: no active, valid camera).
#[derive(Resource, Clone, Debug, Default, PartialEq)]
pub struct ExtractedViews {
    pub views: Vec<ExtractedView>,
}

impl ExtractedViews {
    /// The first view in draw order (the `ExtractedView` resource).
    pub fn first(&self) -> Option<&ExtractedView> {
        self.views.first()
    }

    /// Is a sphere at least partly inside any view's frustum? With no view, the default
    /// (invalid) view decides, as the single-camera code did.
    pub fn sphere_visible(&self, center: Vec3, radius: f32) -> bool {
        if self.views.is_empty() {
            return ExtractedView::default().sphere_visible(center, radius);
        }
        self.views.iter().any(|v| v.sphere_visible(center, radius))
    }

    /// The view of camera `entity`.
    pub fn get(&self, entity: Entity) -> Option<&ExtractedView> {
        self.views.iter().find(|v| v.entity == entity)
    }
}

/// Why a camera's viewport was refused.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum ViewportError {
    #[error("viewport {rect:?} is empty")]
    Empty { rect: ViewportRect },
    #[error("viewport {rect:?} starts outside its {}×{} target", target.x, target.y)]
    Outside { rect: ViewportRect, target: UVec2 },
}

/// A camera's viewport inside a `target`-sized target: None is the whole target; a rectangle
/// reaching past the target is clamped (`Ok((rect, true))`); an empty one or one starting
/// outside is an error.
pub fn resolve_viewport(
    viewport: Option<ViewportRect>,
    target: UVec2,
) -> Result<(ViewportRect, bool), ViewportError> {
    let target = target.max(UVec2::ONE);
    let Some(rect) = viewport else {
        return Ok((ViewportRect::full(target), false));
    };
    if rect.width == 0 || rect.height == 0 {
        return Err(ViewportError::Empty { rect });
    }
    if rect.x >= target.x || rect.y >= target.y {
        return Err(ViewportError::Outside { rect, target });
    }
    let clamped = ViewportRect {
        width: rect.width.min(target.x - rect.x),
        height: rect.height.min(target.y - rect.y),
        ..rect
    };
    Ok((clamped, clamped != rect))
}

/// The size of a camera's target.
pub fn target_size(target: CameraTarget, main: UVec2) -> UVec2 {
    match target {
        CameraTarget::Main => main,
        CameraTarget::Offscreen { width, height } => UVec2::new(width, height),
    }
}

/// The views of `cameras` (entity, camera, transform) for a main target of `main` pixels, in
/// draw order, with the refusals and clamps found (entity, message, is an error).
pub fn extract_views<'a>(
    cameras: impl IntoIterator<Item = (Entity, &'a Camera, &'a GlobalTransform)>,
    main: UVec2,
) -> (Vec<ExtractedView>, Vec<(Entity, String, bool)>) {
    let mut problems = Vec::new();
    let mut active: Vec<_> = cameras
        .into_iter()
        // A camera with a non-finite transform (NaN/Inf, zero quaternion) is skipped: its
        // matrices would be NaN.
        .filter(|(_, c, t)| {
            c.active
                && c.validate().is_ok()
                && t.0.is_finite()
                && t.0.matrix3.determinant().abs() > 1e-30
        })
        .collect();
    active.sort_by_key(|(e, c, _)| (c.order, *e));
    let views = active
        .into_iter()
        .filter_map(|(entity, camera, transform)| {
            let target = target_size(camera.target, main);
            let rect = match resolve_viewport(camera.viewport, target) {
                Ok((rect, clamped)) => {
                    if clamped {
                        let msg = format!(
                            "camera {entity}: viewport {:?} reaches past its {}×{} target, \
                             clamped to {rect:?}",
                            camera.viewport, target.x, target.y
                        );
                        problems.push((entity, msg, false));
                    }
                    rect
                }
                Err(e) => {
                    problems.push((entity, format!("camera {entity}: {e}; not rendered"), true));
                    return None;
                }
            };
            let mut view = ExtractedView::new(camera, transform, rect.size());
            view.viewport_origin = rect.origin();
            view.entity = entity;
            Some(view)
        })
        .collect();
    (views, problems)
}

/// Writes `ExtractedViews` from the active, valid cameras, and `ExtractedView` from the first.
/// Viewport problems are logged when a camera or the viewport size changes.
pub fn prepare_views(
    cameras: Query<(Entity, Ref<Camera>, &GlobalTransform)>,
    viewport: Res<ViewportSize>,
    mut views: ResMut<ExtractedViews>,
    mut view: ResMut<ExtractedView>,
) {
    let changed: Vec<Entity> = cameras
        .iter()
        .filter(|(_, c, _)| c.is_changed() || viewport.is_changed())
        .map(|(e, ..)| e)
        .collect();
    let (next, problems) = extract_views(
        cameras.iter().map(|(e, c, t)| (e, c.into_inner(), t)),
        viewport.0,
    );
    for (entity, msg, error) in problems {
        if changed.contains(&entity) {
            if error {
                log::error!("{msg}");
            } else {
                log::warn!("{msg}");
            }
        }
    }
    let first = match next.first() {
        Some(v) => v.clone(),
        None => ExtractedView {
            valid: false,
            ..ExtractedView::default()
        },
    };
    view.set_if_neq(first);
    views.set_if_neq(ExtractedViews { views: next });
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::transform::Transform;

    fn at(x: f32) -> GlobalTransform {
        GlobalTransform(
            Transform::looking_at(Vec3::new(x, 1.0, 5.0), Vec3::ZERO, Vec3::Y).to_affine(),
        )
    }

    #[test]
    fn camera_views_are_sorted_by_order_then_entity_and_skip_inactive() {
        let mut world = World::new();
        let (a, b, c, d) = (
            world.spawn_empty().id(),
            world.spawn_empty().id(),
            world.spawn_empty().id(),
            world.spawn_empty().id(),
        );
        let cam = |order, active| Camera {
            order,
            active,
            ..Default::default()
        };
        let cams = [cam(1, true), cam(0, true), cam(0, false), cam(0, true)];
        let t = [at(0.0), at(1.0), at(2.0), at(3.0)];
        let input = [a, b, c, d]
            .into_iter()
            .zip(&cams)
            .zip(&t)
            .map(|((e, c), t)| (e, c, t));
        let (views, problems) = extract_views(input, UVec2::new(64, 32));
        assert!(problems.is_empty());
        let order: Vec<Entity> = views.iter().map(|v| v.entity).collect();
        // Order 0 before order 1; ties by entity (`Entity`'s `Ord`); the inactive one left out.
        assert_eq!(order.len(), 3);
        assert_eq!(order[2], a);
        assert!(order[0] < order[1] && order[..2].contains(&b) && order[..2].contains(&d));
        assert!(views.iter().all(|v| v.viewport == UVec2::new(64, 32)));
        let bv = views.iter().find(|v| v.entity == b).unwrap();
        assert_eq!(bv.position, glam::Vec3::from(t[1].0.translation).as_dvec3());
    }

    #[test]
    fn camera_viewports_are_clamped_or_refused_never_panic() {
        let target = UVec2::new(128, 64);
        let half = ViewportRect::new(64, 0, 64, 64);
        assert_eq!(resolve_viewport(Some(half), target), Ok((half, false)));
        assert_eq!(
            resolve_viewport(None, target),
            Ok((ViewportRect::full(target), false))
        );
        assert_eq!(
            resolve_viewport(Some(ViewportRect::new(100, 10, 64, 64)), target),
            Ok((ViewportRect::new(100, 10, 28, 54), true))
        );
        assert!(matches!(
            resolve_viewport(Some(ViewportRect::new(128, 0, 8, 8)), target),
            Err(ViewportError::Outside { .. })
        ));
        assert!(matches!(
            resolve_viewport(Some(ViewportRect::new(0, 0, 0, 8)), target),
            Err(ViewportError::Empty { .. })
        ));
        assert!(
            resolve_viewport(
                Some(ViewportRect::new(u32::MAX, u32::MAX, u32::MAX, 1)),
                target
            )
            .is_err()
        );
        // Through extraction: the outside camera is left out with an error, the clamped one
        // kept with a warning, and the view's aspect is its viewport's.
        let mut world = World::new();
        let (a, b) = (world.spawn_empty().id(), world.spawn_empty().id());
        let cams = [
            Camera {
                viewport: Some(ViewportRect::new(200, 0, 8, 8)),
                ..Default::default()
            },
            Camera {
                viewport: Some(ViewportRect::new(96, 0, 64, 64)),
                ..Default::default()
            },
        ];
        let t = at(0.0);
        let (views, problems) = extract_views([(a, &cams[0], &t), (b, &cams[1], &t)], target);
        assert_eq!(views.len(), 1);
        assert_eq!(views[0].entity, b);
        assert_eq!(views[0].viewport, UVec2::new(32, 64));
        assert_eq!(views[0].viewport_origin, UVec2::new(96, 0));
        assert!(
            (views[0].clip_from_view.y_axis.y / views[0].clip_from_view.x_axis.x - 0.5).abs()
                < 1e-5
        );
        assert_eq!(problems.len(), 2);
        let problem = |e| problems.iter().find(|p| p.0 == e).unwrap();
        assert!(problem(a).2, "outside: an error");
        assert!(!problem(b).2, "clamped: a warning");
        // Offscreen targets are measured against their own size.
        let off = Camera {
            target: CameraTarget::Offscreen {
                width: 16,
                height: 16,
            },
            viewport: Some(ViewportRect::new(8, 8, 8, 8)),
            ..Default::default()
        };
        let (views, problems) = extract_views([(a, &off, &t)], target);
        assert!(problems.is_empty());
        assert_eq!(views[0].viewport, UVec2::new(8, 8));
    }

    #[test]
    fn camera_prepare_views_keeps_the_first_view_as_extracted_view() {
        let mut world = World::new();
        let mut schedule = Schedule::default();
        crate::add_plugin(&mut world, &mut schedule);
        world.insert_resource(ViewportSize(UVec2::new(128, 64)));
        schedule.run(&mut world);
        assert!(!world.resource::<ExtractedView>().valid);
        assert!(world.resource::<ExtractedViews>().views.is_empty());
        let left = world
            .spawn((
                Camera {
                    viewport: Some(ViewportRect::new(0, 0, 64, 64)),
                    order: 1,
                    ..Default::default()
                },
                Transform::from_translation(Vec3::new(0.0, 0.0, 5.0)),
            ))
            .id();
        let right = world
            .spawn((
                Camera {
                    viewport: Some(ViewportRect::new(64, 0, 64, 64)),
                    ..Default::default()
                },
                Transform::from_translation(Vec3::new(1.0, 0.0, 5.0)),
            ))
            .id();
        schedule.run(&mut world);
        let views = world.resource::<ExtractedViews>().clone();
        assert_eq!(
            views.views.iter().map(|v| v.entity).collect::<Vec<_>>(),
            vec![right, left]
        );
        assert_eq!(world.resource::<ExtractedView>(), &views.views[0]);
        assert!(views.sphere_visible(Vec3::new(-1.0, 0.0, 0.0), 0.1));
    }
}
