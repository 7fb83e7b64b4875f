#define_import_path antumbra::lighting
#import antumbra::types::{GpuLight, LIGHT_FLAG_SPOT_HARD}
#import antumbra::brdf::{SurfaceParams, brdf_times_n_dot_l, light_unbounded, punctual_attenuation, spot_factor}
#ifdef SHAPING_ANY
#import antumbra::shaping::{light_shaping_factor}
#endif

// Radiance (nits) reflected toward v from one light; visibility is applied by the caller.
fn shade_directional(light: GpuLight, s: SurfaceParams, p: vec3<f32>, n: vec3<f32>, v: vec3<f32>) -> vec3<f32> {
    let l = -light.direction;
    var intensity = light.intensity;
#ifdef COOKIE_TILED
    intensity *= light_shaping_factor(light, p);
#endif
    return intensity * brdf_times_n_dot_l(s, n, v, l);
}

fn shade_point(light: GpuLight, s: SurfaceParams, p: vec3<f32>, n: vec3<f32>, v: vec3<f32>) -> vec3<f32> {
    let to_light = light.position - p;
    let d2 = dot(to_light, to_light);
    let att = punctual_attenuation(d2, light.range, light.radius, light_unbounded(light));
    if att <= 0.0 {
        return vec3<f32>(0.0);
    }
    let l = to_light * inverseSqrt(max(d2, 1e-20));
    var intensity = light.intensity;
#ifdef LIGHT_SHAPING
    intensity *= light_shaping_factor(light, p);
#endif
    return intensity * (att * brdf_times_n_dot_l(s, n, v, l));
}

fn shade_spot(light: GpuLight, s: SurfaceParams, p: vec3<f32>, n: vec3<f32>, v: vec3<f32>) -> vec3<f32> {
    let to_light = light.position - p;
    let d2 = dot(to_light, to_light);
    let l = to_light * inverseSqrt(max(d2, 1e-20));
    let cone = spot_factor(-dot(l, light.direction), light.spot_cos_outer, light.spot_cos_inner,
        (light.flags & LIGHT_FLAG_SPOT_HARD) != 0u);
    let att = punctual_attenuation(d2, light.range, light.radius, light_unbounded(light)) * cone;
    if att <= 0.0 {
        return vec3<f32>(0.0);
    }
    var intensity = light.intensity;
#ifdef LIGHT_SHAPING
    intensity *= light_shaping_factor(light, p);
#endif
    return intensity * (att * brdf_times_n_dot_l(s, n, v, l));
}
