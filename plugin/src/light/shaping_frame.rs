//! Packs the frame's shaped lights: one [`LightShape`] per light with a `LightProfile` or a
//! `Cookie`, the IES tables into one [`IesAtlas`] and the cookies into one [`CookieArray`].
//!
//! Consumes the light's transform and cone and its shaping components; produces
//! [`FrameShaping`] (in `FrameLights`). Used by `cull_and_collect_lights` and by the CPU
//! reference, so both number and sample the tables identically. Atlases are rebuilt only when
//! the set of tables changed (they are compared by identity), so a moving light re-packs
//! nothing and the renderer re-uploads nothing.

use std::sync::Arc;

use glam::{Mat4, Vec3};

use super::environment_light::EnvironmentLight;
use super::shaping::*;
use crate::transform::GlobalTransform;

/// The environment light of the frame.
#[derive(Clone, Debug, PartialEq)]
pub struct FrameEnvironment {
    pub light: EnvironmentLight,
}

/// The shaping data of one frame (part of `FrameLights`).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct FrameShaping {
    /// Indexed by `GpuLight::shaping`.
    pub shapes: Vec<LightShape>,
    pub ies: Option<Shared<IesAtlas>>,
    pub cookies: Option<Shared<CookieArray>>,
    pub environment: Option<FrameEnvironment>,
    /// Baked irradiance volumes in lookup order (see `irradiance`).
    pub volumes: crate::irradiance::FrameVolumes,
}

impl FrameShaping {
    pub fn has_cookie(&self, kind: CookieKind) -> bool {
        self.shapes
            .iter()
            .any(|s| matches!(s.cookie, Some((k, _)) if k == kind))
    }
    pub fn has_ies(&self) -> bool {
        self.shapes.iter().any(|s| s.ies.is_some())
    }
}

/// Last packed atlases, reused while the set of tables is the same.
#[derive(Default)]
pub struct ShapingCache {
    ies: Option<(Vec<Shared<IesTable>>, Shared<IesAtlas>)>,
    cookies: Option<(Vec<Shared<CookieImage>>, Shared<CookieArray>)>,
}

/// The cone of a spot light (for the projector), None for point lights.
#[derive(Clone, Copy, Debug)]
pub struct SpotCone {
    pub outer_angle_rad: f32,
    pub range_m: f32,
}

/// Collects shaped lights of one frame in order.
#[derive(Default)]
pub struct ShapingBuilder {
    shapes: Vec<LightShape>,
    tables: Vec<Shared<IesTable>>,
    images: Vec<Shared<CookieImage>>,
}

impl ShapingBuilder {
    /// Registers a light's shaping; returns (intensity to use, Some(record index)) or the
    /// unchanged intensity and None when the light is not shaped. `color_cd`: colour × the
    /// light's own candela; `color`: its colour.
    pub fn add(
        &mut self,
        transform: &GlobalTransform,
        spot: Option<SpotCone>,
        color: Vec3,
        color_cd: Vec3,
        profile: Option<&LightProfile>,
        cookie: Option<&Cookie>,
    ) -> (Vec3, Option<u32>) {
        let cookie = cookie.filter(|c| {
            let fits = match c.image.kind {
                CookieKind::Projected => spot.is_some(),
                CookieKind::Cube => spot.is_none(),
                CookieKind::Tiled => false,
            };
            if !fits {
                log::warn!("cookie ignored: a projected cookie needs a spot light, a cube cookie a point light, a tiled cookie a directional light");
            }
            fits
        });
        if profile.is_none() && cookie.is_none() {
            return (color_cd, None);
        }
        let light_from_world = light_from_world(transform);
        let clip_from_world = spot
            .map(|s| projector_clip_from_world(light_from_world, s.outer_angle_rad, s.range_m))
            .unwrap_or(Mat4::IDENTITY);
        let mut intensity = color_cd;
        let ies = profile.map(|p| {
            if p.intensity == ProfileIntensity::FromFile {
                intensity = color * p.table.peak_cd;
            }
            let slot = match self.tables.iter().position(|t| *t == p.table) {
                Some(i) => i,
                None => {
                    self.tables.push(p.table.clone());
                    self.tables.len() - 1
                }
            };
            let first: u32 = self.tables[..slot].iter().map(|t| t.rows).sum();
            (first, p.table.rows)
        });
        let cookie = cookie.map(|c| (c.image.kind, self.cookie_layer(c)));
        let cookie_texel_at_1m = match spot {
            Some(s) => 2.0 * s.outer_angle_rad.tan() / COOKIE_SIZE as f32,
            None => 2.0 / COOKIE_SIZE as f32,
        };
        self.shapes.push(LightShape {
            light_from_world,
            clip_from_world,
            cookie,
            cookie_texel_at_1m,
            ies,
        });
        (intensity, Some(self.shapes.len() as u32 - 1))
    }

    /// First layer of `c`'s image in the frame's cookie array (added on first use).
    fn cookie_layer(&mut self, c: &Cookie) -> u32 {
        let slot = match self.images.iter().position(|t| *t == c.image) {
            Some(i) => i,
            None => {
                self.images.push(c.image.clone());
                self.images.len() - 1
            }
        };
        self.images[..slot].iter().map(|t| t.layer_count()).sum()
    }

    /// Registers a directional light's tiled cookie (cloud shadows) at time `elapsed_s`;
    /// returns its record index, None without a (fitting) cookie.
    pub fn add_directional(
        &mut self,
        transform: &GlobalTransform,
        cookie: Option<&Cookie>,
        elapsed_s: f64,
    ) -> Option<u32> {
        let cookie = cookie.filter(|c| {
            let fits = c.image.kind == CookieKind::Tiled;
            if !fits {
                log::warn!("cookie ignored: a directional light takes a tiled cookie");
            }
            fits
        })?;
        let light_from_world = light_from_world(transform);
        let layer = self.cookie_layer(cookie);
        self.shapes.push(LightShape {
            light_from_world,
            clip_from_world: tiled_uv_from_world(light_from_world, cookie.tiling, elapsed_s),
            cookie: Some((CookieKind::Tiled, layer)),
            cookie_texel_at_1m: cookie.tiling.scale_m / COOKIE_SIZE as f32,
            ies: None,
        });
        Some(self.shapes.len() as u32 - 1)
    }

    /// The packed frame data (atlases from `cache` when the tables are the same).
    pub fn finish(
        self,
        cache: &mut ShapingCache,
        environment: Option<FrameEnvironment>,
    ) -> FrameShaping {
        let ies = (!self.tables.is_empty()).then(|| {
            if let Some((tables, atlas)) = &cache.ies
                && *tables == self.tables
            {
                return atlas.clone();
            }
            let atlas = Shared(Arc::new(IesAtlas {
                values: self
                    .tables
                    .iter()
                    .flat_map(|t| t.values.iter().copied())
                    .collect(),
                rows: self.tables.iter().map(|t| t.rows).sum(),
            }));
            cache.ies = Some((self.tables.clone(), atlas.clone()));
            atlas
        });
        let cookies = (!self.images.is_empty()).then(|| {
            if let Some((images, array)) = &cache.cookies
                && *images == self.images
            {
                return array.clone();
            }
            let array = Shared(Arc::new(CookieArray {
                layers: self
                    .images
                    .iter()
                    .flat_map(|i| i.levels.iter().cloned())
                    .collect(),
            }));
            cache.cookies = Some((self.images.clone(), array.clone()));
            array
        });
        FrameShaping {
            shapes: self.shapes,
            ies,
            cookies,
            environment,
            volumes: Default::default(),
        }
    }
}
