//! `ReferenceScene`: a plain-data, world-space snapshot of everything the tracer reads.
//!
//! Consumes the ECS `World` after the plugin's schedule ran: `ExtractedView` (camera),
//! `FrameDraws` + `MeshStore` + `TextureStore` (geometry and materials), and every valid light
//! component queried directly. Produces a [`ReferenceScene`] that owns its data (textures are
//! shared `Arc`s), so tracing is a pure function of it and tests can also build one by hand.
//!
//! Lights are read from the components, not from `FrameLights`, because that list is culled
//! against the view frustum: a light outside the view can still light and shadow it, and the
//! ground truth must not inherit a culling bug. Their order is FrameLights' order without the
//! culling: directional, then point, then spot, each group in entity order.

use std::sync::Arc;

use bevy_ecs::prelude::*;
use glam::{Mat3, Mat4, UVec2, Vec2, Vec3, Vec4};

use crate::camera::ExtractedView;
use crate::draws::FrameDraws;
use crate::light::{
    AmbientLight, Cookie, DirectionalLight, DiskLight, EnvironmentLight, FrameEnvironment,
    FrameShaping, InvalidLight, LightProfile, PointLight, RectLight, ShapingBuilder, ShapingCache,
    SpotCone, SpotLight, SpotMode,
};
use crate::mesh::{MeshData, MeshId, MeshStore, TextureData, TextureId, TextureStore};
use crate::shading::srgb_decode;
use crate::shadow::{NotShadowCaster, NotShadowReceiver};
use crate::transform::GlobalTransform;

/// Why a world could not be turned into a [`ReferenceScene`].
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum ReferenceError {
    #[error("no valid active camera (ExtractedView::valid is false): did the schedule run?")]
    NoCamera,
    #[error("draw of {0} refers to mesh {1:?}, which is not in the MeshStore")]
    MissingMesh(Entity, MeshId),
    #[error("draw of {0} refers to texture {1:?}, which is not in the TextureStore")]
    MissingTexture(Entity, TextureId),
}

/// The camera as the rasterizer sees it.
#[derive(Clone, Debug, PartialEq)]
pub struct ReferenceCamera {
    /// Reverse-Z infinite perspective × view, exactly `ExtractedView::clip_from_world`.
    pub clip_from_world: Mat4,
    /// Camera position, metres (the view vector is `normalize(position − x)`).
    pub position: Vec3,
    /// Radiance (nits) → exposed value scale; the tracer does not apply it.
    pub exposure: f32,
    /// The GPU's target size: the projection's aspect ratio comes from it.
    pub viewport: UVec2,
}

/// One world-space triangle. Vertex order is the mesh's (CCW front faces).
#[derive(Clone, Debug, PartialEq)]
pub struct ReferenceTriangle {
    pub positions: [Vec3; 3],
    /// `normal_from_local × local normal`, not normalised: the tracer interpolates these and
    /// normalises per hit, as the fragment shader does with the interpolated varying.
    pub normals: [Vec3; 3],
    pub uvs: [Vec2; 3],
    /// World tangents (xyz `world_from_local × t`, w the sign, flipped by mirroring), as the
    /// vertex shader makes them; zero unless the draw has a normal map.
    pub tangents: [Vec4; 3],
    /// Index into [`ReferenceScene::draws`].
    pub draw: u32,
    /// Smooth-surface id, unique in the scene: triangles of one draw that share vertex indices
    /// (transitively) share it; split vertices (cube edges, creases) start a new surface.
    /// Used as the per-pixel hit id for silhouette/crease edge masks.
    pub surface: u32,
    /// False: the triangle is ignored by shadow rays (it is still seen and shaded).
    pub casts_shadow: bool,
}

/// Material and flags of one draw (mesh instance).
#[derive(Clone, Debug, PartialEq)]
pub struct ReferenceDraw {
    pub entity: Option<Entity>,
    /// Linear RGBA; alpha is ignored (opaque).
    pub base_color: Vec4,
    pub base_color_texture: Option<Arc<TextureData>>,
    /// The material maps (see `crate::surface`): sampled with [`sample_bilinear`] like the
    /// base colour and combined by `surface::apply_maps`, the WGSL's mirror.
    pub metallic_roughness_texture: Option<Arc<TextureData>>,
    pub normal_texture: Option<Arc<TextureData>>,
    pub emissive_texture: Option<Arc<TextureData>>,
    /// `GpuDraw::normal_scale` (0 without a normal map).
    pub normal_scale: f32,
    pub metallic: f32,
    pub perceptual_roughness: f32,
    pub reflectance: f32,
    /// Emitted luminance, nits.
    pub emissive: Vec3,
    /// False: visibility is taken as 1 for every light on this draw's surfaces.
    pub receives_shadow: bool,
    /// False: this draw's triangles never block shadow rays (`NotShadowCaster`).
    pub casts_shadow: bool,
}

impl Default for ReferenceDraw {
    fn default() -> Self {
        Self {
            entity: None,
            base_color: Vec4::new(0.8, 0.8, 0.8, 1.0),
            base_color_texture: None,
            metallic_roughness_texture: None,
            normal_texture: None,
            emissive_texture: None,
            normal_scale: 0.0,
            metallic: 0.0,
            perceptual_roughness: 0.5,
            reflectance: 0.5,
            emissive: Vec3::ZERO,
            receives_shadow: true,
            casts_shadow: true,
        }
    }
}

/// What kind of source a light is, with its geometry.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ReferenceLightKind {
    /// Light travelling along unit `direction` (l = −direction); `angular_diameter_rad` > 0
    /// makes it a disc in the sky for soft shadows.
    Directional {
        direction: Vec3,
        angular_diameter_rad: f32,
    },
    /// A sphere of `radius` at `position` (radius 0: a point, hard shadows).
    Point {
        position: Vec3,
        range: f32,
        radius: f32,
    },
    /// A point light limited to the cone around unit `direction`.
    Spot {
        position: Vec3,
        range: f32,
        radius: f32,
        direction: Vec3,
        cos_outer: f32,
        cos_inner: f32,
        hard: bool,
    },
    /// A one-sided rectangle or disk (`RectLight`, `DiskLight`) of uniform luminance
    /// (`ReferenceLight::intensity` is colour × nits), integrated by sampling its area
    /// ([`super::area_light::area_light_reference`]); `range` windows it on the distance to the
    /// emitter, as on the GPU.
    Area {
        geometry: crate::shading::area::AreaGeometry,
        range: f32,
    },
}

/// One light (ambient lights are summed into [`ReferenceScene::ambient_nits`] instead).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ReferenceLight {
    pub entity: Option<Entity>,
    /// Linear colour × intensity: lux for directional, candela for point/spot, nits for
    /// area lights.
    pub intensity: Vec3,
    pub kind: ReferenceLightKind,
    /// Index into `ReferenceScene::shaping.shapes` (IES profile / cookie), as on the GPU.
    pub shape: Option<u32>,
}

/// Everything the tracer needs, in world space.
#[derive(Clone, Debug, PartialEq)]
pub struct ReferenceScene {
    pub camera: ReferenceCamera,
    pub triangles: Vec<ReferenceTriangle>,
    pub draws: Vec<ReferenceDraw>,
    pub lights: Vec<ReferenceLight>,
    /// Σ ambient colour × intensity, nits (unshadowed, as the seed's K_a·I_a).
    pub ambient_nits: Vec3,
    /// Shaped lights' tables and the environment light, packed exactly as for the GPU.
    pub shaping: FrameShaping,
    next_surface: u32,
}

impl ReferenceScene {
    /// An empty scene seen by `camera`.
    pub fn new(camera: ReferenceCamera) -> Self {
        Self {
            camera,
            triangles: Vec::new(),
            draws: Vec::new(),
            lights: Vec::new(),
            ambient_nits: Vec3::ZERO,
            shaping: FrameShaping::default(),
            next_surface: 0,
        }
    }

    /// Adds `mesh` placed by `world_from_local` (normals by `normal_from_local`) with `draw`'s
    /// material; every triangle casts shadows. Returns the draw index.
    pub fn add_mesh(
        &mut self,
        mesh: &MeshData,
        world_from_local: Mat4,
        normal_from_local: Mat3,
        draw: ReferenceDraw,
    ) -> u32 {
        let draw_index = self.draws.len() as u32;
        let casts_shadow = draw.casts_shadow;
        let tangents = if draw.normal_texture.is_some() {
            crate::surface::mesh_tangents(mesh)
        } else {
            Vec::new()
        };
        self.draws.push(draw);
        let linear = Mat3::from_mat4(world_from_local);
        let flip = if linear.determinant() < 0.0 {
            -1.0
        } else {
            1.0
        };
        let tangent = |i: u32| {
            tangents.get(i as usize).map_or(Vec4::ZERO, |t| {
                (linear * Vec3::new(t[0], t[1], t[2])).extend(t[3] * flip)
            })
        };
        let surfaces = connected_surfaces(mesh);
        let base = self.next_surface;
        self.next_surface += surfaces.iter().copied().max().map_or(0, |m| m + 1);
        for (k, tri) in mesh.indices.chunks_exact(3).enumerate() {
            let vs = [tri[0], tri[1], tri[2]].map(|i| mesh.vertices[i as usize]);
            self.triangles.push(ReferenceTriangle {
                positions: vs
                    .map(|v| world_from_local.transform_point3(Vec3::from_array(v.position))),
                normals: vs.map(|v| normal_from_local * Vec3::from_array(v.normal)),
                uvs: vs.map(|v| Vec2::from_array(v.uv)),
                tangents: [tri[0], tri[1], tri[2]].map(tangent),
                draw: draw_index,
                surface: base + surfaces[k],
                casts_shadow,
            });
        }
        draw_index
    }

    /// Snapshots `world` (after `schedule.run`). Takes `&mut World` only to create queries.
    pub fn from_world(world: &mut World) -> Result<Self, ReferenceError> {
        let view = world.resource::<ExtractedView>();
        if !view.valid {
            return Err(ReferenceError::NoCamera);
        }
        let camera = ReferenceCamera {
            clip_from_world: view.clip_from_world,
            position: view.position_f32(),
            exposure: view.exposure,
            viewport: view.viewport,
        };
        let mut scene = Self::new(camera);
        let meshes = world.resource::<MeshStore>();
        let textures = world.resource::<TextureStore>();
        for item in &world.resource::<FrameDraws>().items {
            let mesh = meshes
                .get(item.mesh)
                .ok_or(ReferenceError::MissingMesh(item.entity, item.mesh))?;
            let set = item.textures.unwrap_or_default();
            let get = |id: Option<TextureId>| match id {
                Some(id) => textures
                    .get(id)
                    .cloned()
                    .map(Some)
                    .ok_or(ReferenceError::MissingTexture(item.entity, id)),
                None => Ok(None),
            };
            let texture = get(set.base_color)?;
            let g = &item.factors;
            // The GPU's own matrices, so positions and normals are transformed identically.
            let world_from_local = item.world_from_local;
            let normal_from_local = crate::draws::normal_from_local(world_from_local);
            let draw = ReferenceDraw {
                entity: Some(item.entity),
                base_color: g.base_color,
                base_color_texture: texture,
                metallic_roughness_texture: get(set.metallic_roughness)?,
                normal_texture: get(set.normal)?,
                emissive_texture: get(set.emissive)?,
                normal_scale: g.normal_scale,
                metallic: g.metallic,
                perceptual_roughness: g.perceptual_roughness,
                reflectance: g.reflectance,
                emissive: g.emissive_nits,
                // The same markers the GPU shadow passes honour.
                receives_shadow: world.get::<NotShadowReceiver>(item.entity).is_none(),
                casts_shadow: world.get::<NotShadowCaster>(item.entity).is_none(),
            };
            scene.add_mesh(mesh, world_from_local, normal_from_local, draw);
        }
        scene.collect_lights(world);
        Ok(scene)
    }

    fn collect_lights(&mut self, world: &mut World) {
        // `validate()` again as well as skipping `InvalidLight`: a light edited after the
        // schedule ran has not been re-validated yet, and the reference must not trace NaNs.
        let mut ambient = world.query_filtered::<&AmbientLight, Without<InvalidLight>>();
        self.ambient_nits += ambient
            .iter(world)
            .filter(|a| a.validate().is_ok())
            .map(|a| a.color * a.intensity_nits)
            .sum::<Vec3>();

        let elapsed_s = world
            .get_resource::<crate::light::CookieClock>()
            .map_or(0.0, |c| c.elapsed_s);
        let mut shaping = ShapingBuilder::default();
        let mut q = world.query_filtered::<(
            Entity,
            &DirectionalLight,
            &GlobalTransform,
            Option<&Cookie>,
        ), Without<InvalidLight>>();
        let mut dirs: Vec<_> = q
            .iter(world)
            .filter(|(_, l, ..)| l.validate().is_ok())
            .collect();
        dirs.sort_by_key(|(e, ..)| *e);
        for (e, l, t, cookie) in dirs {
            self.lights.push(ReferenceLight {
                entity: Some(e),
                intensity: l.color * l.illuminance_lux,
                kind: ReferenceLightKind::Directional {
                    direction: t.forward(),
                    angular_diameter_rad: l.angular_diameter_rad,
                },
                shape: shaping.add_directional(t, cookie, elapsed_s),
            });
        }

        let mut q = world.query_filtered::<(
            Entity,
            &PointLight,
            &GlobalTransform,
            Option<&LightProfile>,
            Option<&Cookie>,
        ), Without<InvalidLight>>();
        let mut points: Vec<_> = q
            .iter(world)
            .filter(|(_, l, ..)| l.validate().is_ok())
            .collect();
        points.sort_by_key(|(e, ..)| *e);
        for (e, l, t, profile, cookie) in points {
            let (intensity, shape) = shaping.add(
                t,
                None,
                l.color,
                l.color * l.intensity.candela(),
                profile,
                cookie,
            );
            self.lights.push(ReferenceLight {
                entity: Some(e),
                intensity,
                shape,
                kind: ReferenceLightKind::Point {
                    position: t.translation(),
                    range: l.range_m,
                    radius: l.radius_m,
                },
            });
        }

        // `Without<PointLight>` as in the plugin's bounds system: an entity with both is a point light.
        let mut q = world.query_filtered::<(
            Entity,
            &SpotLight,
            &GlobalTransform,
            Option<&LightProfile>,
            Option<&Cookie>,
        ), (Without<InvalidLight>, Without<PointLight>)>();
        let mut spots: Vec<_> = q
            .iter(world)
            .filter(|(_, l, ..)| l.validate().is_ok())
            .collect();
        spots.sort_by_key(|(e, ..)| *e);
        for (e, l, t, profile, cookie) in spots {
            let hard = l.mode == SpotMode::Hard;
            let cos_outer = l.outer_angle_rad.cos();
            let cone = SpotCone {
                outer_angle_rad: l.outer_angle_rad,
                range_m: l.range_m,
            };
            let (intensity, shape) = shaping.add(
                t,
                Some(cone),
                l.color,
                l.color * l.intensity.candela(),
                profile,
                cookie,
            );
            self.lights.push(ReferenceLight {
                entity: Some(e),
                intensity,
                shape,
                kind: ReferenceLightKind::Spot {
                    position: t.translation(),
                    range: l.range_m,
                    radius: l.radius_m,
                    direction: t.forward(),
                    cos_outer,
                    cos_inner: if hard {
                        cos_outer
                    } else {
                        l.inner_angle_rad.cos()
                    },
                    hard,
                },
            });
        }
        // Rectangles, then disks (the GPU's kind order), each in entity order.
        let mut area: Vec<(Entity, crate::light::ExtractedLight)> = Vec::new();
        let mut q = world.query_filtered::<(Entity, &RectLight, &GlobalTransform), (
            Without<InvalidLight>,
            Without<PointLight>,
            Without<SpotLight>,
        )>();
        let mut rects: Vec<_> = q
            .iter(world)
            .filter(|(_, l, _)| l.validate().is_ok())
            .filter_map(|(e, l, t)| Some((e, l.extract(t)?)))
            .collect();
        rects.sort_by_key(|(e, _)| *e);
        area.extend(rects);
        let mut q = world.query_filtered::<(Entity, &DiskLight, &GlobalTransform), (
            Without<InvalidLight>,
            Without<PointLight>,
            Without<SpotLight>,
            Without<RectLight>,
        )>();
        let mut disks: Vec<_> = q
            .iter(world)
            .filter(|(_, l, _)| l.validate().is_ok())
            .filter_map(|(e, l, t)| Some((e, l.extract(t)?)))
            .collect();
        disks.sort_by_key(|(e, _)| *e);
        area.extend(disks);
        for (e, l) in area {
            let Some(geometry) = l.area_geometry() else {
                continue;
            };
            self.lights.push(ReferenceLight {
                entity: Some(e),
                intensity: l.intensity,
                shape: None,
                kind: ReferenceLightKind::Area {
                    geometry,
                    range: l.range_m,
                },
            });
        }
        let mut q = world.query::<(Entity, &EnvironmentLight)>();
        let mut envs: Vec<_> = q.iter(world).collect();
        envs.sort_by_key(|(e, _)| *e);
        let environment = envs.first().map(|(_, l)| FrameEnvironment {
            light: (*l).clone(),
        });
        self.shaping = shaping.finish(&mut ShapingCache::default(), environment);
        let mut q = world.query::<(
            Entity,
            &crate::irradiance::IrradianceVolume,
            &GlobalTransform,
        )>();
        self.shaping.volumes = crate::irradiance::FrameVolumes::collect(
            q.iter(world).map(|(e, v, t)| (e, v.clone(), *t)).collect(),
        );
    }

    /// The draw a surface id (a per-pixel hit id) belongs to.
    pub fn surface_draw(&self, surface: u32) -> Option<u32> {
        self.triangles
            .iter()
            .find(|t| t.surface == surface)
            .map(|t| t.draw)
    }
}

/// Per triangle, a dense id (0..k) of its connected component over shared vertex indices.
fn connected_surfaces(mesh: &MeshData) -> Vec<u32> {
    let mut parent: Vec<u32> = (0..mesh.vertices.len() as u32).collect();
    fn find(parent: &mut [u32], mut i: u32) -> u32 {
        while parent[i as usize] != i {
            parent[i as usize] = parent[parent[i as usize] as usize];
            i = parent[i as usize];
        }
        i
    }
    for tri in mesh.indices.chunks_exact(3) {
        let a = find(&mut parent, tri[0]);
        for &j in &tri[1..] {
            let b = find(&mut parent, j);
            parent[b as usize] = a;
        }
    }
    let mut dense = vec![u32::MAX; mesh.vertices.len()];
    let mut next = 0;
    mesh.indices
        .chunks_exact(3)
        .map(|tri| {
            let root = find(&mut parent, tri[0]) as usize;
            if dense[root] == u32::MAX {
                dense[root] = next;
                next += 1;
            }
            dense[root]
        })
        .collect()
}

fn srgb_lut() -> &'static [f32; 256] {
    static LUT: std::sync::OnceLock<[f32; 256]> = std::sync::OnceLock::new();
    LUT.get_or_init(|| std::array::from_fn(|i| srgb_decode(i as f32 / 255.0)))
}

/// Bilinear sample of level 0 with repeat addressing, texel centres at `(i + 0.5)/size`, uv
/// (0, 0) at the top-left texel (wgpu/glTF convention). sRGB textures are decoded per texel
/// before filtering, as the hardware does for `*Srgb` formats. Returns linear RGBA.
///
/// No mipmaps: where the GPU minifies with mip levels the two differ; compare at
/// magnification or on untextured scenes when exactness matters.
pub fn sample_bilinear(tex: &TextureData, uv: Vec2) -> Vec4 {
    let (w, h) = (tex.width.max(1) as i64, tex.height.max(1) as i64);
    if tex.rgba8.len() < (w * h * 4) as usize {
        return Vec4::ONE;
    }
    let x = uv.x * w as f32 - 0.5;
    let y = uv.y * h as f32 - 0.5;
    let (x0, y0) = (x.floor(), y.floor());
    let (fx, fy) = (x - x0, y - y0);
    let lut = srgb_lut();
    let texel = |ix: i64, iy: i64| {
        let i = (iy.rem_euclid(h) * w + ix.rem_euclid(w)) as usize * 4;
        let p = &tex.rgba8[i..i + 4];
        let c = |k: usize| {
            if tex.srgb {
                lut[p[k] as usize]
            } else {
                p[k] as f32 / 255.0
            }
        };
        Vec4::new(c(0), c(1), c(2), p[3] as f32 / 255.0)
    };
    let (ix, iy) = (x0 as i64, y0 as i64);
    let top = texel(ix, iy).lerp(texel(ix + 1, iy), fx);
    let bottom = texel(ix, iy + 1).lerp(texel(ix + 1, iy + 1), fx);
    top.lerp(bottom, fy)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reference_texture_sampling_is_bilinear_with_srgb_decode() {
        let tex = TextureData {
            name: "2x1".into(),
            width: 2,
            height: 1,
            rgba8: vec![255, 0, 128, 255, 0, 255, 128, 255],
            srgb: true,
        };
        let mid = srgb_decode(128.0 / 255.0);
        let left = sample_bilinear(&tex, Vec2::new(0.25, 0.5));
        assert!(
            (left - Vec4::new(1.0, 0.0, mid, 1.0)).abs().max_element() < 1e-6,
            "texel centre: {left}"
        );
        // Halfway between the texel centres, and across the repeat seam at u = 0: the average of
        // the decoded (linear) values, not of the encoded bytes.
        for u in [0.5, 0.0, 1.0] {
            let s = sample_bilinear(&tex, Vec2::new(u, 0.5));
            assert!(
                (s - Vec4::new(0.5, 0.5, mid, 1.0)).abs().max_element() < 1e-6,
                "u = {u}: {s}"
            );
        }
        assert!((srgb_decode(crate::shading::srgb_encode(0.2)) - 0.2).abs() < 1e-6);
    }
}
