// Deferred lighting, pass 2 (`light accumulation`): one light volume per light (see
// light_volume.inc.wgsl) adds, exposed, into the light buffer (two targets):
//   0.rgb += E_L · (n·l)                 diffuse irradiance, in colour
//   0.a   += Y(S_L)                      specular luminance, with S_L = E_L · D · V · F_y · (n·l)
//   1.rg  += S_L.r, S_L.b                the rest of its colour (green follows from Y)
// with E_L the light's illuminance at normal incidence (intensity × attenuation × cone), D, V
// the same GGX / Smith terms as brdf_times_n_dot_l, and F_y Schlick's Fresnel at this light's
// v·h for the grey F0 = Y(F0) the thin G-buffer stores. One light-kind feature per module;
// SHADOWS (bind group 3): times the light's visibility where the receives bit is set;
// LIGHT_SHAPING: times the light's IES / cookie factor (light_shaping_factor), as shade_*.

#import antumbra::types::{GpuLight, LIGHT_FLAG_SPOT_HARD}
#import antumbra::frame::{lights, view}
#import antumbra::brdf::{PI, SurfaceParams, clamp_hdr, d_ggx, f_schlick, light_unbounded, punctual_attenuation, range_window, spot_factor, surface_alpha, v_smith_ggx_correlated}
#ifdef SHAPING_ANY
#import antumbra::shaping::{light_shaping_factor}
#endif
#import antumbra::mesh::{VertexIn, VertexOut, mesh_vertex}
#ifdef SHADOWS
#import antumbra::shadow::{shadow_at_pixel, shadow_factor}
#endif
#import antumbra::receives::{gbuffer_receives, gbuffer_unpack}
#import antumbra::octahedral::{oct_decode}
#import antumbra::light_volume::{VolumeOut, volume_area, volume_fullscreen, volume_point, volume_spot_cone, volume_spot_sphere, world_at_pixel}
#ifdef AREA_LIGHTS
#import antumbra::area::{area_distance_sq, area_form_factors, area_geometry}
#endif
#import antumbra::dl_common::{luminance}

@group(1) @binding(0) var thin_gbuffer: texture_2d<f32>;
@group(1) @binding(1) var gbuffer_depth: texture_depth_2d;

// Diffuse irradiance and specular (before the material's albedo and tint) of one light.
struct LightTerms {
    diffuse: vec3<f32>,
    specular: vec3<f32>,
}

fn light_terms(e: vec3<f32>, l: vec3<f32>, n: vec3<f32>, v: vec3<f32>, alpha: f32, f0_y: f32) -> LightTerms {
    let n_dot_l = dot(n, l);
    if n_dot_l <= 0.0 {
        return LightTerms(vec3<f32>(0.0), vec3<f32>(0.0));
    }
    // As in brdf_times_n_dot_l.
    let n_dot_v = max(abs(dot(n, v)), 1e-4);
    let hv = v + l;
    let hl = length(hv);
    let h = select(n, hv / hl, hl > 0.0);
    let n_dot_h = clamp(dot(n, h), 0.0, 1.0);
    let v_dot_h = clamp(dot(v, h), 0.0, 1.0);
    let dv = d_ggx(n_dot_h, alpha) * v_smith_ggx_correlated(n_dot_v, n_dot_l, alpha);
    let f = f_schlick(vec3<f32>(f0_y), v_dot_h).x;
    return LightTerms(e * n_dot_l, e * (dv * f * n_dot_l));
}

// The light's intensity times its IES / cookie factor at p (evaluated only where the light
// reaches p).
fn shaped_intensity(light: GpuLight, p: vec3<f32>) -> vec3<f32> {
#ifdef LIGHT_SHAPING
    return light.intensity * light_shaping_factor(light, p);
#else
    return light.intensity;
#endif
}

struct LightOut {
    @location(0) diffuse_spec_y: vec4<f32>,
    @location(1) spec_rb: vec2<f32>,
}

@fragment
fn fs_main(in: VolumeOut) -> LightOut {
    let px = vec2<i32>(in.clip.xy);
    let p = world_at_pixel(in.clip.xy, textureLoad(gbuffer_depth, px, 0));
    let g = textureLoad(thin_gbuffer, px, 0);
    let n = oct_decode(g.xy);
    let alpha = surface_alpha(SurfaceParams(vec3<f32>(0.0), 0.0, g.z, 0.0));
    let v = normalize(view.camera_position - p);
    let light = lights[in.light];
    let f0_y = gbuffer_unpack(g.w);
    var t = LightTerms(vec3<f32>(0.0), vec3<f32>(0.0));
#ifdef LIGHT_DIRECTIONAL
    t = light_terms(shaped_intensity(light, p), -light.direction, n, v, alpha, f0_y);
#endif
#ifdef LIGHT_POINT
    let to_light = light.position - p;
    let d2 = dot(to_light, to_light);
    let att = punctual_attenuation(d2, light.range, light.radius, light_unbounded(light));
    if att > 0.0 {
        t = light_terms(shaped_intensity(light, p) * att, to_light * inverseSqrt(max(d2, 1e-20)), n, v, alpha, f0_y);
    }
#endif
#ifdef LIGHT_SPOT
    let to_light = light.position - p;
    let d2 = dot(to_light, to_light);
    let l = to_light * inverseSqrt(max(d2, 1e-20));
    let cone = spot_factor(-dot(l, light.direction), light.spot_cos_outer, light.spot_cos_inner,
        (light.flags & LIGHT_FLAG_SPOT_HARD) != 0u);
    let att = punctual_attenuation(d2, light.range, light.radius, light_unbounded(light)) * cone;
    if att > 0.0 {
        t = light_terms(shaped_intensity(light, p) * att, l, n, v, alpha, f0_y);
    }
#endif
#ifdef AREA_LIGHTS
    // LTC (area.inc.wgsl): irradiance π·L·(form factor), specular L·(F0_y·n1 + f90·n2)·(the
    // LTC form factor), both times the range window; one-sided.
    let ag = area_geometry(light);
    if dot(p - ag.center, ag.normal) > 0.0 {
        let window = range_window(area_distance_sq(ag, p), light.range, light_unbounded(light));
        if window > 0.0 {
            let ff = area_form_factors(SurfaceParams(vec3<f32>(0.0), 0.0, g.z, 0.0), ag, p, n, v);
            let e = light.intensity * window;
            let f90 = clamp(f0_y * 50.0 * 0.33, 0.0, 1.0);
            t = LightTerms(e * (PI * ff.x), e * ((f0_y * ff.z + f90 * ff.w) * ff.y));
        }
    }
#endif
#ifdef SHADOWS
    if gbuffer_receives(g.w) && (any(t.diffuse > vec3<f32>(0.0)) || any(t.specular > vec3<f32>(0.0))) {
        shadow_at_pixel(vec2<u32>(px));
        let vis = shadow_factor(in.light, p, n);
        t = LightTerms(t.diffuse * vis, t.specular * vis);
    }
#endif
    // Exposed, so glossy highlights stay inside the f16 range.
    let d = clamp_hdr(t.diffuse * view.exposure);
    let sp = clamp_hdr(t.specular * view.exposure);
    return LightOut(vec4<f32>(d, luminance(sp)), sp.rb);
}

// The vertex entry points: light_volume_entries.wgsl, appended to this file (see there).
