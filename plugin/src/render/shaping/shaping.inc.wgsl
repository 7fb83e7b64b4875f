#define_import_path antumbra::shaping
#import antumbra::types::{GpuLight}
#import antumbra::frame::{view}
#import antumbra::brdf::{SurfaceParams}
#ifdef ENVIRONMENT
#import antumbra::ibl::{env_specular, reflect_view, specular_dominant_direction, specular_lod}
#endif

// Light shaping (IES profiles, cookies) and the environment light's diffuse term, mirrored
// from plugin/src/light/shaping.rs and environment_light.rs (same names, same steps; a GPU
// test compares both sides). Included by lighting.inc.wgsl. Bindings in group 0 after the
// frame's own (view 0, lights 1, draws 2), each declared only under its feature:
//   3 light_shaping (LIGHT_SHAPING), 4 ies_atlas (IES), 5 cookies (COOKIES),
//   6 environment (ENVIRONMENT), 7 irradiance_map (ENV_MAP), 8 irradiance_volumes and
//   9 probe_texels (IRRADIANCE_VOLUME), 10–12 env_radiance, env_dfg, env_sampler
//   (ENVIRONMENT: the specular term and the sky, hardware-filtered).
// Everything is read with textureLoad and filtered by hand, so it is exact against the CPU
// and works in compute shaders and divergent loops (no derivatives, no uniformity rules).

const LIGHT_FLAG_SHAPED: u32 = 2u;
const COOKIE_NONE: u32 = 0u;
const COOKIE_PROJECTED: u32 = 1u;
const COOKIE_CUBE: u32 = 2u;
const COOKIE_TILED: u32 = 3u;
const ENV_MODE_SH9: u32 = 0u;
const ENV_MODE_MAP: u32 = 1u;
const ENV_MODE_AMBIENT: u32 = 2u;
const IES_THETA_SAMPLES: u32 = 256u;
const COOKIE_SIZE: u32 = 128u;
const COOKIE_LEVELS: u32 = 8u;
const SHAPING_PI: f32 = 3.14159265358979;
const SHAPING_TAU: f32 = 6.28318530717959;

struct GpuLightShaping {
    light_from_world: mat4x4<f32>,
    clip_from_world: mat4x4<f32>,
    cookie_kind: u32,
    cookie_layer: u32,
    cookie_texel_at_1m: f32,
    ies_first_row: u32,
    ies_rows: u32,
    _pad0_m: u32,
    _pad1_m: u32,
    _pad2_m: u32,
}

struct GpuEnvironment {
    sh: array<vec4<f32>, 9>,
    ambient_irradiance: vec4<f32>,
    mode: u32,
    map_width: u32,
    map_height: u32,
    map_scale: f32,
}

#ifdef LIGHT_SHAPING
@group(0) @binding(3) var<storage, read> light_shaping: array<GpuLightShaping>;
#endif

#ifdef IES
@group(0) @binding(4) var ies_atlas: texture_2d<f32>;

// Bilinear lookup of a light-local direction in rows first_row.. (θ clamped, φ wrapped).
fn ies_sample(first_row: u32, rows: u32, local_dir: vec3<f32>) -> f32 {
    let len = length(local_dir);
    let d = select(vec3<f32>(0.0, 0.0, -1.0), local_dir / len, len > 0.0);
    let n = IES_THETA_SAMPLES;
    let theta = acos(clamp(-d.z, -1.0, 1.0));
    let x = theta / SHAPING_PI * f32(n - 1u);
    let x0 = min(u32(floor(x)), n - 1u);
    let x1 = min(x0 + 1u, n - 1u);
    let tx = x - f32(x0);
    var phi = select(atan2(d.y, d.x), 0.0, d.x == 0.0 && d.y == 0.0);
    if phi < 0.0 {
        phi += SHAPING_TAU;
    }
    let y = phi / SHAPING_TAU * f32(rows);
    let y0 = min(u32(floor(y)), rows - 1u);
    let y1 = (y0 + 1u) % rows;
    let ty = y - floor(y);
    let r0 = i32(first_row + y0);
    let r1 = i32(first_row + y1);
    let a00 = textureLoad(ies_atlas, vec2<i32>(i32(x0), r0), 0).x;
    let a01 = textureLoad(ies_atlas, vec2<i32>(i32(x1), r0), 0).x;
    let a10 = textureLoad(ies_atlas, vec2<i32>(i32(x0), r1), 0).x;
    let a11 = textureLoad(ies_atlas, vec2<i32>(i32(x1), r1), 0).x;
    let a = a00 + (a01 - a00) * tx;
    let b = a10 + (a11 - a10) * tx;
    return a + (b - a) * ty;
}
#endif

#ifdef COOKIES
@group(0) @binding(5) var cookies: texture_2d_array<f32>;

fn cookie_bilinear(layer: u32, level: u32, uv: vec2<f32>) -> vec3<f32> {
    let size = COOKIE_SIZE >> level;
    let m = f32(size - 1u);
    let fx = clamp(uv.x * f32(size) - 0.5, 0.0, m);
    let fy = clamp(uv.y * f32(size) - 0.5, 0.0, m);
    let x0 = u32(floor(fx));
    let y0 = u32(floor(fy));
    let x1 = min(x0 + 1u, size - 1u);
    let y1 = min(y0 + 1u, size - 1u);
    let tx = fx - f32(x0);
    let ty = fy - f32(y0);
    let l = i32(layer);
    let lv = i32(level);
    let c00 = textureLoad(cookies, vec2<i32>(i32(x0), i32(y0)), l, lv).rgb;
    let c10 = textureLoad(cookies, vec2<i32>(i32(x1), i32(y0)), l, lv).rgb;
    let c01 = textureLoad(cookies, vec2<i32>(i32(x0), i32(y1)), l, lv).rgb;
    let c11 = textureLoad(cookies, vec2<i32>(i32(x1), i32(y1)), l, lv).rgb;
    let top = c00 + (c10 - c00) * tx;
    let bottom = c01 + (c11 - c01) * tx;
    return top + (bottom - top) * ty;
}

fn cookie_sample(layer: u32, uv: vec2<f32>, lod: f32) -> vec3<f32> {
    let l0 = u32(max(floor(lod), 0.0));
    let l1 = min(l0 + 1u, COOKIE_LEVELS - 1u);
    let t = lod - f32(l0);
    let a = cookie_bilinear(layer, l0, uv);
    let b = cookie_bilinear(layer, l1, uv);
    return a + (b - a) * t;
}

fn cookie_lod(pixel_m: f32, texel_m: f32) -> f32 {
    return min(log2(max(pixel_m / max(texel_m, 1e-12), 1.0)), f32(COOKIE_LEVELS - 1u));
}

fn pixel_footprint_m(distance_m: f32) -> f32 {
    let m = view.clip_from_world;
    let r = length(vec3<f32>(m[0].y, m[1].y, m[2].y));
    return 2.0 * distance_m / (max(view.viewport.y, 1.0) * max(r, 1e-12));
}
#endif

#ifdef COOKIE_PROJECTED
// (uv, 1) inside the projector's frustum, (0, 0, 0) outside.
fn cookie_uv_projected(clip_from_world: mat4x4<f32>, p: vec3<f32>) -> vec3<f32> {
    let clip = clip_from_world * vec4<f32>(p, 1.0);
    if clip.w <= 0.0 {
        return vec3<f32>(0.0);
    }
    let ndc = clip.xyz / clip.w;
    if abs(ndc.x) > 1.0 || abs(ndc.y) > 1.0 {
        return vec3<f32>(0.0);
    }
    return vec3<f32>(ndc.x * 0.5 + 0.5, 0.5 - ndc.y * 0.5, 1.0);
}
#endif

#ifdef COOKIE_TILED
// cookie_sample_wrapped: repeat addressing for tiled (directional) cookies.
fn cookie_bilinear_wrapped(layer: u32, level: u32, uv: vec2<f32>) -> vec3<f32> {
    let size = COOKIE_SIZE >> level;
    let fx = uv.x * f32(size) - 0.5;
    let fy = uv.y * f32(size) - 0.5;
    let bx = floor(fx);
    let by = floor(fy);
    let tx = fx - bx;
    let ty = fy - by;
    let n = i32(size);
    let x0 = ((i32(bx) % n) + n) % n;
    let y0 = ((i32(by) % n) + n) % n;
    let x1 = (x0 + 1) % n;
    let y1 = (y0 + 1) % n;
    let l = i32(layer);
    let lv = i32(level);
    let c00 = textureLoad(cookies, vec2<i32>(x0, y0), l, lv).rgb;
    let c10 = textureLoad(cookies, vec2<i32>(x1, y0), l, lv).rgb;
    let c01 = textureLoad(cookies, vec2<i32>(x0, y1), l, lv).rgb;
    let c11 = textureLoad(cookies, vec2<i32>(x1, y1), l, lv).rgb;
    let top = c00 + (c10 - c00) * tx;
    let bottom = c01 + (c11 - c01) * tx;
    return top + (bottom - top) * ty;
}

fn cookie_sample_wrapped(layer: u32, uv_in: vec2<f32>, lod: f32) -> vec3<f32> {
    let l0 = u32(max(floor(lod), 0.0));
    let l1 = min(l0 + 1u, COOKIE_LEVELS - 1u);
    let t = lod - f32(l0);
    let uv = uv_in - floor(uv_in);
    let a = cookie_bilinear_wrapped(layer, l0, uv);
    let b = cookie_bilinear_wrapped(layer, l1, uv);
    return a + (b - a) * t;
}
#endif

#ifdef COOKIE_CUBE
// (uv, face) of a light-local direction: environment::cube::CubeFace::from_direction.
fn cookie_uv_cube(d: vec3<f32>) -> vec3<f32> {
    let a = abs(d);
    var face = 0u;
    var sc = 0.0;
    var tc = 0.0;
    var ma = 0.0;
    if a.x >= a.y && a.x >= a.z {
        if d.x >= 0.0 {
            face = 0u; sc = -d.z; tc = -d.y;
        } else {
            face = 1u; sc = d.z; tc = -d.y;
        }
        ma = a.x;
    } else if a.y >= a.z {
        if d.y >= 0.0 {
            face = 2u; sc = d.x; tc = d.z;
        } else {
            face = 3u; sc = d.x; tc = -d.z;
        }
        ma = a.y;
    } else {
        if d.z >= 0.0 {
            face = 4u; sc = d.x; tc = -d.y;
        } else {
            face = 5u; sc = -d.x; tc = -d.y;
        }
        ma = a.z;
    }
    ma = max(ma, 1e-30);
    return vec3<f32>(sc / ma * 0.5 + 0.5, tc / ma * 0.5 + 0.5, f32(face));
}
#endif

#ifdef LIGHT_SHAPING
// The RGB factor on a light's intensity at world point p (light::shaping::LightShape::factor).
fn light_shaping_factor(light: GpuLight, p: vec3<f32>) -> vec3<f32> {
    if (light.flags & LIGHT_FLAG_SHAPED) == 0u {
        return vec3<f32>(1.0);
    }
    let s = light_shaping[light.shaping];
    let local = (s.light_from_world * vec4<f32>(p, 1.0)).xyz;
    var f = vec3<f32>(1.0);
#ifdef IES
    if s.ies_rows > 0u {
        f *= ies_sample(s.ies_first_row, s.ies_rows, local);
    }
#endif
#ifdef COOKIES
    if s.cookie_kind != COOKIE_NONE {
        // Tiled: parallel light, the texel footprint does not grow with distance.
        let texel = select(s.cookie_texel_at_1m * length(local), s.cookie_texel_at_1m,
            s.cookie_kind == COOKIE_TILED);
        let lod = cookie_lod(pixel_footprint_m(distance(view.camera_position, p)), texel);
        var c = vec3<f32>(0.0);
#ifdef COOKIE_PROJECTED
        if s.cookie_kind == COOKIE_PROJECTED {
            let uv = cookie_uv_projected(s.clip_from_world, p);
            if uv.z > 0.0 {
                c = cookie_sample(s.cookie_layer, uv.xy, lod);
            }
        }
#endif
#ifdef COOKIE_CUBE
        if s.cookie_kind == COOKIE_CUBE {
            let fu = cookie_uv_cube(local);
            c = cookie_sample(s.cookie_layer + u32(fu.z), fu.xy, lod);
        }
#endif
#ifdef COOKIE_TILED
        if s.cookie_kind == COOKIE_TILED {
            let uv = (s.clip_from_world * vec4<f32>(p, 1.0)).xy;
            c = cookie_sample_wrapped(s.cookie_layer, uv, lod);
        }
#endif
        f *= c;
    }
#endif
    return f;
}
#endif

#ifdef DIFFUSE_GI
// Sh9::irradiance: Ramamoorthi & Hanrahan eq. 13 (c1..c5) in the SH frame (x, −z, y), for
// radiance coefficients L in SH_LM order.
fn sh9_irradiance_of(L: array<vec3<f32>, 9>, n_world: vec3<f32>) -> vec3<f32> {
    let n = normalize(n_world);
    let x = n.x;
    let y = -n.z;
    let z = n.y;
    let c1 = 0.429043;
    let c2 = 0.511664;
    let c3 = 0.743125;
    let c4 = 0.886227;
    let c5 = 0.247708;
    return L[8] * (c1 * (x * x - y * y)) + L[6] * (c3 * z * z) + L[0] * c4 - L[6] * c5
        + (L[4] * (x * y) + L[7] * (x * z) + L[5] * (y * z)) * (2.0 * c1)
        + (L[3] * x + L[1] * y + L[2] * z) * (2.0 * c2);
}
#endif

#ifdef ENVIRONMENT
@group(0) @binding(6) var<uniform> environment: GpuEnvironment;
// The prefiltered radiance chain (mip 0 = the sky), the DFG table and their trilinear
// sampler (render/shaping/specular.rs): sampled with explicit LOD, so valid anywhere.
@group(0) @binding(10) var env_radiance: texture_cube<f32>;
@group(0) @binding(11) var env_dfg: texture_2d<f32>;
@group(0) @binding(12) var env_sampler: sampler;

// EnvironmentLight::sky_radiance: the radiance (nits, scaled) of the drawn sky toward dir.
fn environment_sky(dir: vec3<f32>) -> vec3<f32> {
    return textureSampleLevel(env_radiance, env_sampler, dir, 0.0).rgb * environment.map_scale;
}

// The environment's specular radiance toward v (split sum, shading::ibl::env_specular):
// the chain at the roughness's mip toward the lobe's dominant direction, times the DFG table
// at (N·V, r).
fn environment_specular(s: SurfaceParams, n: vec3<f32>, v: vec3<f32>) -> vec3<f32> {
    let n_dot_v = clamp(abs(dot(n, v)), 1e-4, 1.0);
    let lod = specular_lod(s.perceptual_roughness, textureNumLevels(env_radiance));
    let r = specular_dominant_direction(n, reflect_view(v, n), s.perceptual_roughness);
    let prefiltered = textureSampleLevel(env_radiance, env_sampler, r, lod).rgb * environment.map_scale;
    let size = f32(textureDimensions(env_dfg).x);
    let t = vec2<f32>(n_dot_v, clamp(s.perceptual_roughness, 0.0, 1.0));
    let ab = textureSampleLevel(env_dfg, env_sampler, (t * (size - 1.0) + 0.5) / size, 0.0).rg;
    return env_specular(s, ab, prefiltered);
}
#ifdef ENV_MAP
@group(0) @binding(7) var irradiance_map: texture_2d<f32>;

// EnvironmentMap::sample: equirect bilinear, wrapped in u, clamped in v.
fn irradiance_map_sample(dir: vec3<f32>) -> vec3<f32> {
    let len = length(dir);
    let d = select(vec3<f32>(0.0, 0.0, -1.0), dir / len, len > 0.0);
    // dir_to_uv maps the poles (x = z = 0) to φ = 0 via `+ 0.0`; shader compilers may fold
    // that away and give atan2(0, −0) = π, so the pole is explicit here.
    let phi = select(atan2(d.x, -d.z), 0.0, d.x == 0.0 && d.z == 0.0);
    let theta = acos(clamp(d.y, -1.0, 1.0));
    let u = 0.5 + phi / SHAPING_TAU;
    let v = theta / SHAPING_PI;
    let w = i32(environment.map_width);
    let h = i32(environment.map_height);
    let fx = u * f32(w) - 0.5;
    let fy = clamp(v * f32(h) - 0.5, 0.0, f32(h - 1));
    let x0 = floor(fx);
    let y0 = floor(fy);
    let tx = fx - x0;
    let ty = fy - y0;
    let xa = ((i32(x0) % w) + w) % w;
    let xb = ((i32(x0) + 1) % w + w) % w;
    let ya = i32(y0);
    let yb = min(ya + 1, h - 1);
    let c00 = textureLoad(irradiance_map, vec2<i32>(xa, ya), 0).rgb;
    let c10 = textureLoad(irradiance_map, vec2<i32>(xb, ya), 0).rgb;
    let c01 = textureLoad(irradiance_map, vec2<i32>(xa, yb), 0).rgb;
    let c11 = textureLoad(irradiance_map, vec2<i32>(xb, yb), 0).rgb;
    let top = c00 + (c10 - c00) * tx;
    let bottom = c01 + (c11 - c01) * tx;
    return top + (bottom - top) * ty;
}
#endif

#ifdef ENV_SH9
fn sh9_irradiance(n_world: vec3<f32>) -> vec3<f32> {
    var c: array<vec3<f32>, 9>;
    for (var i = 0u; i < 9u; i++) {
        c[i] = environment.sh[i].rgb;
    }
    return sh9_irradiance_of(c, n_world);
}
#endif

// EnvironmentData::irradiance (lux, scale applied on upload), for the permutation's mode.
fn environment_irradiance(n: vec3<f32>) -> vec3<f32> {
    var e = vec3<f32>(0.0);
#ifdef ENV_SH9
    e = sh9_irradiance(n);
#endif
#ifdef ENV_MAP
    e = irradiance_map_sample(n) * environment.map_scale;
#endif
#ifdef ENV_AMBIENT
    e = environment.ambient_irradiance.rgb;
#endif
    return max(e, vec3<f32>(0.0));
}
#endif

#ifdef IRRADIANCE_VOLUME
const MAX_VOLUMES: u32 = 8u;
const PROBES_PER_ROW: u32 = 64u;

struct GpuIrradianceVolume {
    local_from_world: mat4x4<f32>,
    resolution: vec4<u32>,
    params: vec4<f32>,
}

struct GpuIrradianceVolumes {
    count: vec4<u32>,
    volumes: array<GpuIrradianceVolume, 8>,
}

@group(0) @binding(8) var<uniform> irradiance_volumes: GpuIrradianceVolumes;
@group(0) @binding(9) var probe_texels: texture_2d<f32>;

fn probe_irradiance(i: u32, n: vec3<f32>) -> vec3<f32> {
    var c: array<vec3<f32>, 9>;
    let row = i32(i / PROBES_PER_ROW);
    let x = (i % PROBES_PER_ROW) * 9u;
    for (var k = 0u; k < 9u; k++) {
        c[k] = textureLoad(probe_texels, vec2<i32>(i32(x + k), row), 0).rgb;
    }
    return sh9_irradiance_of(c, n);
}

// irradiance::volume_irradiance: (E, 1) from volume vi, or (0, 0) outside it.
fn volume_irradiance(vi: u32, p: vec3<f32>, n: vec3<f32>) -> vec4<f32> {
    let v = irradiance_volumes.volumes[vi];
    let q = (v.local_from_world * vec4<f32>(p + n * v.params.x, 1.0)).xyz;
    let aq = abs(q);
    if max(aq.x, max(aq.y, aq.z)) > 0.5 {
        return vec4<f32>(0.0);
    }
    let res = v.resolution.xyz;
    let r = vec3<f32>(res - vec3<u32>(1u));
    let g = (q + 0.5) * r;
    let base = max(min(floor(g), r - 1.0), vec3<f32>(0.0));
    let f = g - base;
    let b = vec3<u32>(base);
    let nl = (v.local_from_world * vec4<f32>(n, 0.0)).xyz;
    let nll = length(nl);
    let n_local = select(vec3<f32>(0.0, 1.0, 0.0), nl / nll, nll > 0.0);
    var sum = vec3<f32>(0.0);
    var weight = 0.0;
    for (var corner = 0u; corner < 8u; corner++) {
        let o = vec3<u32>(corner & 1u, (corner >> 1u) & 1u, (corner >> 2u) & 1u);
        let ov = vec3<f32>(o);
        let t = vec3<f32>(1.0) - ov + (ov * 2.0 - 1.0) * f;
        let tri = t.x * t.y * t.z;
        let probe_local = vec3<f32>(b + o) / r - 0.5;
        let dv = probe_local - q;
        let dl = length(dv);
        let d = select(n_local, dv / dl, dl > 0.0);
        let facing = (dot(d, n_local) + 1.0) * 0.5;
        let w = tri * (facing * facing + 0.05);
        let idx = ((b.z + o.z) * res.y + (b.y + o.y)) * res.x + (b.x + o.x);
        sum += probe_irradiance(v.resolution.w + idx, n) * w;
        weight += w;
    }
    return vec4<f32>(max(sum / max(weight, 1e-12), vec3<f32>(0.0)), 1.0);
}
#endif

#ifdef DIFFUSE_GI
// reference::diffuse_irradiance: the first volume holding p, else the environment.
fn diffuse_irradiance(p: vec3<f32>, n: vec3<f32>) -> vec3<f32> {
#ifdef IRRADIANCE_VOLUME
    for (var vi = 0u; vi < min(irradiance_volumes.count.x, MAX_VOLUMES); vi++) {
        let e = volume_irradiance(vi, p, n);
        if e.w > 0.0 {
            return e.rgb;
        }
    }
#endif
#ifdef ENVIRONMENT
    return environment_irradiance(n);
#else
    return vec3<f32>(0.0);
#endif
}
#endif
