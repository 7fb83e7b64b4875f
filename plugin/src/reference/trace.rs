//! The tracer: one primary ray per pixel, direct lighting with `shading`'s functions, and
//! shadow rays for V_L(x).
//!
//! Consumes a [`ReferenceScene`] and [`ReferenceOptions`]; produces a [`ReferenceImage`].
//! Rows are traced in parallel with rayon; every pixel's random numbers come from its own
//! seed, so the result does not depend on scheduling.

use std::time::Instant;

use glam::{DVec3, Vec2, Vec3};
use rayon::prelude::*;

use super::area_light::{AREA_SAMPLES, area_light_reference, area_point};
use super::bvh::{Hit, SceneBvh};
use super::sampling::{Pcg32, pixel_seed, sample_cone, stratified_2d};
use super::scene::{
    ReferenceCamera, ReferenceLight, ReferenceLightKind, ReferenceScene, sample_bilinear,
};
use super::{MISS, ReferenceImage, ReferenceOptions, ReferenceStats};
use crate::shading::{self, SurfaceParams};

/// Shadow-ray origin offset along the geometric normal, relative to the magnitude of the hit
/// point and its distance from the camera (where f32 rounding of the hit lives): ~170 ulps,
/// enough to clear the surface, small enough (1 mm at 50 m) not to shift shadow edges.
const SHADOW_OFFSET_REL: f32 = 1e-5;
/// GGX samples per pixel of the environment's specular term (rotated per pixel).
pub const ENV_SPECULAR_SAMPLES: u32 = 256;

/// The ray through the centre of pixel (x, y) of a `width × height` image, as the rasterizer
/// samples it: NDC x = (x+0.5)/w·2−1, y = 1−(y+0.5)/h·2. Unprojects NDC z = 1 (the near plane,
/// reverse-Z) and z = 0.5 (twice as far) in f64; returns (origin on the near plane, unit
/// direction), so geometry in front of the near plane is clipped as on the GPU.
pub fn primary_ray(
    camera: &ReferenceCamera,
    x: u32,
    y: u32,
    width: u32,
    height: u32,
) -> (Vec3, Vec3) {
    let world_from_clip = camera.clip_from_world.as_dmat4().inverse();
    primary_ray_with(&world_from_clip, x, y, width, height)
}

fn primary_ray_with(
    world_from_clip: &glam::DMat4,
    x: u32,
    y: u32,
    width: u32,
    height: u32,
) -> (Vec3, Vec3) {
    let ndc_x = (x as f64 + 0.5) / width as f64 * 2.0 - 1.0;
    let ndc_y = 1.0 - (y as f64 + 0.5) / height as f64 * 2.0;
    let near = world_from_clip.project_point3(DVec3::new(ndc_x, ndc_y, 1.0));
    let far = world_from_clip.project_point3(DVec3::new(ndc_x, ndc_y, 0.5));
    (near.as_vec3(), (far - near).normalize().as_vec3())
}

/// Everything one pixel produces.
struct Pixel {
    radiance: Vec3,
    unshadowed: Vec3,
    surface: u32,
    draw: u32,
    position: Vec3,
    shadow_rays: u64,
}

struct Ctx<'a> {
    scene: &'a ReferenceScene,
    bvh: &'a SceneBvh,
    options: &'a ReferenceOptions,
    world_from_clip: glam::DMat4,
    bounce: bool,
}

/// Traces `scene` at `options`' resolution. Pure: same inputs, same image.
pub fn trace(scene: &ReferenceScene, options: &ReferenceOptions) -> ReferenceImage {
    let start = Instant::now();
    let bvh = SceneBvh::build(&scene.triangles);
    let (w, h) = (options.width, options.height);
    let n_lights = scene.lights.len();
    let ctx = Ctx {
        scene,
        bvh: &bvh,
        options,
        world_from_clip: scene.camera.clip_from_world.as_dmat4().inverse(),
        bounce: false,
    };
    let trace_start = Instant::now();
    // One task per row: rows are cheap to schedule and long enough to amortise it.
    let rows: Vec<(Vec<Pixel>, Vec<f32>)> = (0..h)
        .into_par_iter()
        .map(|y| {
            let mut vis = vec![1.0; w as usize * n_lights];
            let pixels = (0..w)
                .map(|x| {
                    trace_pixel(
                        &ctx,
                        x,
                        y,
                        &mut vis[x as usize * n_lights..(x as usize + 1) * n_lights],
                    )
                })
                .collect();
            (pixels, vis)
        })
        .collect();
    let trace_seconds = trace_start.elapsed().as_secs_f64();

    let n = (w * h) as usize;
    let mut image = ReferenceImage {
        width: w,
        height: h,
        radiance: Vec::with_capacity(n),
        visibility: vec![Vec::with_capacity(n); n_lights],
        unshadowed: Vec::with_capacity(n),
        hit_id: Vec::with_capacity(n),
        hit_draw: Vec::with_capacity(n),
        position: Vec::with_capacity(n),
        light_entities: scene.lights.iter().map(|l| l.entity).collect(),
        exposure: scene.camera.exposure,
        stats: ReferenceStats::default(),
    };
    let mut shadow_rays = 0;
    for (pixels, vis) in rows {
        for (x, p) in pixels.into_iter().enumerate() {
            image.radiance.push(p.radiance.to_array());
            image.unshadowed.push(p.unshadowed.to_array());
            image.hit_id.push(p.surface);
            image.hit_draw.push(p.draw);
            image.position.push(p.position.to_array());
            shadow_rays += p.shadow_rays;
            for (l, v) in image.visibility.iter_mut().enumerate() {
                v.push(vis[x * n_lights + l]);
            }
        }
    }
    image.stats = ReferenceStats {
        primary_rays: n as u64,
        shadow_rays,
        triangles: scene.triangles.len() as u64,
        bvh_build_seconds: bvh.build_seconds,
        trace_seconds,
        total_seconds: start.elapsed().as_secs_f64(),
    };
    image
}

fn trace_pixel(ctx: &Ctx, x: u32, y: u32, vis: &mut [f32]) -> Pixel {
    let (w, h) = (ctx.options.width, ctx.options.height);
    let (origin, dir) = primary_ray_with(&ctx.world_from_clip, x, y, w, h);
    let mut out = Pixel {
        radiance: Vec3::ZERO,
        unshadowed: Vec3::ZERO,
        surface: MISS,
        draw: MISS,
        position: Vec3::ZERO,
        shadow_rays: 0,
    };
    let Some(hit) = ctx.bvh.closest_hit(origin, dir, f32::INFINITY) else {
        // The sky the GPU draws behind the scene (`EnvironmentLight::sky_radiance`).
        if let Some(env) = &ctx.scene.shaping.environment {
            out.radiance = env.light.sky_radiance(dir);
            out.unshadowed = out.radiance;
        }
        return out;
    };
    shade(ctx, x, y, origin, dir, hit, vis, &mut out);
    out
}

#[allow(clippy::too_many_arguments)]
fn shade(
    ctx: &Ctx,
    px: u32,
    py: u32,
    origin: Vec3,
    dir: Vec3,
    hit: Hit,
    vis: &mut [f32],
    out: &mut Pixel,
) {
    let scene = ctx.scene;
    let tri = &scene.triangles[hit.triangle as usize];
    let draw = &scene.draws[tri.draw as usize];
    let w0 = 1.0 - hit.u - hit.v;
    let p = origin + dir * hit.t;
    let ng = (tri.positions[1] - tri.positions[0])
        .cross(tri.positions[2] - tri.positions[0])
        .normalize_or(Vec3::Y);
    // The interpolated vertex normal as is (no flip towards the viewer): the fragment shader
    // does the same, and back-facing views are handled by the BRDF's |N·V|.
    let mut n =
        (tri.normals[0] * w0 + tri.normals[1] * hit.u + tri.normals[2] * hit.v).normalize_or(ng);
    // Bounce rays (probe bakes) look back along the ray, not towards the camera.
    let v = if ctx.bounce {
        -dir
    } else {
        (scene.camera.position - p).normalize_or(-dir)
    };
    let (mut base, mut metallic, mut roughness) = (
        draw.base_color.truncate(),
        draw.metallic,
        draw.perceptual_roughness,
    );
    let mut emissive = draw.emissive;
    let maps = [
        &draw.base_color_texture,
        &draw.metallic_roughness_texture,
        &draw.normal_texture,
        &draw.emissive_texture,
    ];
    if maps.iter().any(|m| m.is_some()) {
        // The shader's textured permutation: every map sampled (absent = white), then glTF's
        // rules in `surface::apply_maps`.
        let uv: Vec2 = tri.uvs[0] * w0 + tri.uvs[1] * hit.u + tri.uvs[2] * hit.v;
        let sample = |m: &Option<std::sync::Arc<crate::mesh::TextureData>>| {
            m.as_ref()
                .map_or(glam::Vec4::ONE, |t| sample_bilinear(t, uv))
        };
        let texels = crate::surface::Texels {
            base_color: sample(maps[0]),
            metallic_roughness: sample(maps[1]),
            normal: sample(maps[2]),
            emissive: sample(maps[3]),
        };
        let factors = crate::surface::SurfaceFactors {
            base_color: draw.base_color,
            metallic,
            perceptual_roughness: roughness,
            emissive,
            normal_scale: draw.normal_scale,
        };
        let t = crate::surface::interpolate_tangent(&tri.tangents, w0, hit.u, hit.v);
        let s = crate::surface::apply_maps(&factors, &texels, n, t);
        (base, metallic, roughness, emissive, n) = (
            s.base_color.truncate(),
            s.metallic,
            s.perceptual_roughness,
            s.emissive,
            s.normal,
        );
    }
    let surface = SurfaceParams {
        base_color: base,
        metallic,
        perceptual_roughness: roughness,
        reflectance: draw.reflectance,
    };
    // Shadow rays leave from the side the camera sees: a light behind the geometric surface
    // is then correctly blocked by the surface itself.
    let ng_view = if ng.dot(dir) > 0.0 { -ng } else { ng };
    let eps = SHADOW_OFFSET_REL * (1.0 + p.abs().max_element() + hit.t);
    let shadow_origin = p + ng_view * eps;
    let trace_shadows = ctx.options.shadows && draw.receives_shadow;

    let mut ambient_and_emissive = surface.diffuse_color() * scene.ambient_nits + emissive;
    // Lambert: radiance = diffuse colour × E(n) / π (unshadowed, as on the GPU).
    ambient_and_emissive +=
        surface.diffuse_color() * (diffuse_irradiance(scene, p, n) * std::f32::consts::FRAC_1_PI);
    // The environment's specular term, integrated over the map itself (the GPU's split sum is
    // measured against it); not in bounce rays, so probe bakes stay diffuse-only.
    if let Some(env) = &scene.shaping.environment
        && !ctx.bounce
        && surface.f0().max_element() > 0.0
    {
        let mut rng = Pcg32::new(pixel_seed(px, py, u32::MAX));
        let rotation = Vec2::new(rng.next_f32(), rng.next_f32());
        ambient_and_emissive +=
            env.light
                .specular_reference(&surface, n, v, ENV_SPECULAR_SAMPLES, rotation);
    }
    let mut radiance = ambient_and_emissive;
    let mut unshadowed = ambient_and_emissive;
    for (i, light) in scene.lights.iter().enumerate() {
        let contribution = direct_light(&surface, light, p, n, v) * shape_factor(scene, light, p);
        // V = 1 where the light contributes nothing: no ray can change the pixel there.
        vis[i] = 1.0;
        if contribution == Vec3::ZERO {
            continue;
        }
        unshadowed += contribution;
        let mut weighted = Vec3::ONE;
        if trace_shadows {
            let mut rng = Pcg32::new(pixel_seed(px, py, i as u32));
            let (visibility, rays) = if let ReferenceLightKind::Area { geometry, .. } = &light.kind
            {
                // V·L integrated together over the emitter (`area_shadow`).
                let a = super::area_shadow::area_visibility(
                    ctx.bvh,
                    geometry,
                    &surface,
                    (p, n, v),
                    (shadow_origin, ng_view),
                    ctx.options.samples_per_light,
                    &mut rng,
                );
                weighted = a.weighted;
                (a.v, a.rays)
            } else {
                let (visibility, rays) = light_visibility(
                    ctx.bvh,
                    light,
                    shadow_origin,
                    ctx.options.samples_per_light,
                    &mut rng,
                );
                weighted = Vec3::splat(visibility);
                (visibility, rays)
            };
            vis[i] = visibility;
            out.shadow_rays += rays;
        }
        radiance += contribution * weighted;
    }
    out.radiance = radiance;
    out.unshadowed = unshadowed;
    out.surface = tri.surface;
    out.draw = tri.draw;
    out.position = p;
}

/// Irradiance (lux) on a diffuse surface at p with normal n from the baked volumes, or the
/// environment light outside them (the GPU's `diffuse_irradiance`); 0 with neither.
pub fn diffuse_irradiance(scene: &ReferenceScene, p: Vec3, n: Vec3) -> Vec3 {
    if let Some(e) = scene.shaping.volumes.irradiance(p, n) {
        return e;
    }
    match &scene.shaping.environment {
        Some(env) => env.light.irradiance(n),
        None => Vec3::ZERO,
    }
}

/// Radiance arriving at `origin` from direction `dir`: the first hit's emitted + directly
/// lit (shadowed) + ambient/environment radiance toward `origin`, or the environment's
/// radiance on a miss. `bvh` must be built from `scene.triangles`; `seed` picks the shadow
/// rays' random numbers. Used by the irradiance-volume bake (one bounce).
pub fn trace_radiance(
    scene: &ReferenceScene,
    bvh: &SceneBvh,
    options: &ReferenceOptions,
    origin: Vec3,
    dir: Vec3,
    seed: (u32, u32),
) -> Vec3 {
    let Some(hit) = bvh.closest_hit(origin, dir, f32::INFINITY) else {
        return match &scene.shaping.environment {
            Some(env) => env.light.radiance(dir),
            None => Vec3::ZERO,
        };
    };
    let ctx = Ctx {
        scene,
        bvh,
        options,
        world_from_clip: glam::DMat4::IDENTITY,
        bounce: true,
    };
    let mut vis = vec![1.0; scene.lights.len()];
    let mut out = Pixel {
        radiance: Vec3::ZERO,
        unshadowed: Vec3::ZERO,
        surface: MISS,
        draw: MISS,
        position: Vec3::ZERO,
        shadow_rays: 0,
    };
    shade(&ctx, seed.0, seed.1, origin, dir, hit, &mut vis, &mut out);
    out.radiance
}

/// The RGB factor a light's IES profile and cookie put on its intensity at `p` (1 when
/// unshaped): `LightShape::factor`, the function the GPU mirrors, with the pixel footprint
/// of the scene's camera.
pub fn shape_factor(scene: &ReferenceScene, light: &ReferenceLight, p: Vec3) -> Vec3 {
    let Some(i) = light.shape else {
        return Vec3::ONE;
    };
    let s = &scene.shaping;
    let empty_ies = Default::default();
    let empty_cookies = Default::default();
    let camera = &scene.camera;
    let pixel_m = crate::light::shaping::pixel_footprint_m(
        camera.clip_from_world,
        camera.viewport.y as f32,
        camera.position.distance(p),
    );
    s.shapes[i as usize].factor(
        s.ies.as_deref().unwrap_or(&empty_ies),
        s.cookies.as_deref().unwrap_or(&empty_cookies),
        p,
        pixel_m,
    )
}

/// Unshadowed radiance (nits) from one light at `p`, with exactly `shading`'s functions
/// (without its IES/cookie factor: see [`shape_factor`]).
pub fn direct_light(
    surface: &SurfaceParams,
    light: &ReferenceLight,
    p: Vec3,
    n: Vec3,
    v: Vec3,
) -> Vec3 {
    match light.kind {
        ReferenceLightKind::Directional { direction, .. } => {
            shading::brdf_times_n_dot_l(surface, n, v, -direction) * light.intensity
        }
        ReferenceLightKind::Point {
            position,
            range,
            radius,
        } => {
            let to = position - p;
            let r2 = to.length_squared();
            let e = light.intensity * shading::punctual_attenuation(r2, range, radius);
            shading::brdf_times_n_dot_l(surface, n, v, to.normalize_or(n)) * e
        }
        ReferenceLightKind::Spot {
            position,
            range,
            radius,
            direction,
            cos_outer,
            cos_inner,
            hard,
        } => {
            let to = position - p;
            let r2 = to.length_squared();
            let l = to.normalize_or(n);
            let spot = shading::spot_factor(-l.dot(direction), cos_outer, cos_inner, hard);
            let e = light.intensity * (shading::punctual_attenuation(r2, range, radius) * spot);
            shading::brdf_times_n_dot_l(surface, n, v, l) * e
        }
        ReferenceLightKind::Area { geometry, range } => area_light_reference(
            surface,
            &geometry,
            light.intensity,
            range,
            p,
            n,
            v,
            AREA_SAMPLES,
        ),
    }
}

/// Fraction of the light's source that `origin` sees (and the number of rays it took).
///
/// Point/spot of radius R at distance d: directions uniform in solid angle inside the sphere's
/// tangent cone (sin θ_max = R/d), each ray ending where it meets the sphere. Directional with
/// angular diameter α: the cone of half-angle α/2 around −direction, rays to infinity. Zero
/// size: one ray to the centre. Inside the light's sphere (d ≤ R) nothing can occlude: V = 1.
pub fn light_visibility(
    bvh: &SceneBvh,
    light: &ReferenceLight,
    origin: Vec3,
    samples: u32,
    rng: &mut Pcg32,
) -> (f32, u64) {
    let (axis, distance, radius, sin_max, cos_max) = match light.kind {
        ReferenceLightKind::Directional {
            direction,
            angular_diameter_rad,
        } => {
            let (s, c) = (0.5 * angular_diameter_rad.min(std::f32::consts::PI)).sin_cos();
            (-direction, f32::INFINITY, 0.0, s, c)
        }
        ReferenceLightKind::Area { geometry, .. } => {
            // Rays toward stratified points of the emitter, each ending there (every point;
            // the tracer's shading uses `area_shadow::area_visibility`, which keeps those
            // above the receiver's horizon and weights V by radiance).
            let n = samples.max(1);
            let rot = rng.next_f32();
            let mut unoccluded = 0u32;
            for i in 0..n {
                let (u, v) = stratified_2d(i, n, rng.next_f32(), rot);
                let to = area_point(&geometry, u, v) - origin;
                let d = to.length();
                if d <= 0.0 || !bvh.occluded(origin, to / d, d * (1.0 - 1e-4)) {
                    unoccluded += 1;
                }
            }
            return (unoccluded as f32 / n as f32, n as u64);
        }
        ReferenceLightKind::Point {
            position, radius, ..
        }
        | ReferenceLightKind::Spot {
            position, radius, ..
        } => {
            let to = position - origin;
            let d = to.length();
            if d <= radius || d == 0.0 {
                return (1.0, 0);
            }
            let s = radius / d;
            (to / d, d, radius, s, (1.0 - s * s).max(0.0).sqrt())
        }
    };
    if sin_max <= 0.0 {
        return (
            if bvh.occluded(origin, axis, distance) {
                0.0
            } else {
                1.0
            },
            1,
        );
    }
    let n = samples.max(1);
    let rot = rng.next_f32();
    let mut unoccluded = 0u32;
    for i in 0..n {
        let (u, v) = stratified_2d(i, n, rng.next_f32(), rot);
        let d = sample_cone(axis, sin_max, cos_max, u, v);
        let tmax = if distance.is_finite() {
            // Near intersection of the ray with the light sphere: occluders behind the
            // emitting surface (or inside the sphere) must not count.
            let b = distance * d.dot(axis);
            let disc = radius * radius - (distance * distance - b * b);
            b - disc.max(0.0).sqrt()
        } else {
            f32::INFINITY
        };
        if !bvh.occluded(origin, d, tmax) {
            unoccluded += 1;
        }
    }
    (unoccluded as f32 / n as f32, n as u64)
}
