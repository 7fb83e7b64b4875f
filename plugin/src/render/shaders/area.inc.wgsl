#define_import_path antumbra::area
#import antumbra::types::{GpuLight, LIGHT_DISK}
#import antumbra::brdf::{PI, SurfaceParams, light_unbounded, normalize_or, range_window, surface_diffuse_color, surface_f0}

// Area lights (rectangles and disks) with linearly transformed cosines: the mirror of
// plugin/src/shading/area.rs (same names, same guards; a GPU test compares them on random
// inputs). Read only under AREA_LIGHTS. GpuLight of an area light (gpu_types.rs LIGHT_RECT):
// position = centre, direction = emission normal, (spot_cos_outer, spot_cos_inner, radius) =
// local X × half width, bitcast<f32>(shaping) = half height (a disk: its radius).

const LTC_SIZE: u32 = 64u;
const DISK_SIDES: u32 = 16u;
const MIN_N_DOT_V: f32 = 1e-4;
const AREA_MIN_PERCEPTUAL_ROUGHNESS: f32 = 0.045;

// Texel (i, j): inverse matrix a b c d of entry (i, j); texel (LTC_SIZE + i, j): magnitudes
// n1 n2 and the cosine weight w.
@group(0) @binding(13) var ltc_table: texture_2d<f32>;

struct AreaGeometry {
    center: vec3<f32>,
    normal: vec3<f32>,
    tangent: vec3<f32>,
    half_size: vec2<f32>,
    disk: bool,
}

struct Ltc {
    m: vec4<f32>,
    magnitude: vec2<f32>,
    // The fit's cosine weight: specular = (1 − w)·LTC + w·diffuse form factor.
    cosine_weight: f32,
}

fn area_geometry(light: GpuLight) -> AreaGeometry {
    let half_x = vec3<f32>(light.spot_cos_outer, light.spot_cos_inner, light.radius);
    let hx = length(half_x);
    var g: AreaGeometry;
    g.center = light.position;
    g.normal = light.direction;
    g.tangent = half_x / max(hx, 1e-30);
    g.half_size = vec2<f32>(hx, bitcast<f32>(light.shaping));
    g.disk = light.kind == LIGHT_DISK;
    return g;
}

fn ltc_coords(perceptual_roughness: f32, n_dot_v: f32) -> vec2<f32> {
    let r = min(max(perceptual_roughness, AREA_MIN_PERCEPTUAL_ROUGHNESS), 1.0);
    let c = min(max(n_dot_v, MIN_N_DOT_V), 1.0);
    let m = f32(LTC_SIZE - 1u);
    return vec2<f32>(r * m, sqrt(1.0 - c) * m);
}

fn ltc_texel(x: u32, y: u32, half: u32) -> vec4<f32> {
    return textureLoad(ltc_table, vec2<i32>(i32(x + half * LTC_SIZE), i32(y)), 0);
}

fn ltc_bilinear(x0: u32, y0: u32, x1: u32, y1: u32, t: vec2<f32>, half: u32) -> vec4<f32> {
    let a = ltc_texel(x0, y0, half) + (ltc_texel(x1, y0, half) - ltc_texel(x0, y0, half)) * t.x;
    let b = ltc_texel(x0, y1, half) + (ltc_texel(x1, y1, half) - ltc_texel(x0, y1, half)) * t.x;
    return a + (b - a) * t.y;
}

fn ltc_lookup(perceptual_roughness: f32, n_dot_v: f32) -> Ltc {
    let xy = ltc_coords(perceptual_roughness, n_dot_v);
    let m = LTC_SIZE - 1u;
    let x0 = min(u32(floor(xy.x)), m);
    let y0 = min(u32(floor(xy.y)), m);
    let x1 = min(x0 + 1u, m);
    let y1 = min(y0 + 1u, m);
    let t = vec2<f32>(xy.x - f32(x0), xy.y - f32(y0));
    var out: Ltc;
    out.m = ltc_bilinear(x0, y0, x1, y1, t, 0u);
    let magnitudes = ltc_bilinear(x0, y0, x1, y1, t, 1u);
    out.magnitude = magnitudes.xy;
    out.cosine_weight = magnitudes.z;
    return out;
}

fn ltc_apply(m: vec4<f32>, w: vec3<f32>) -> vec3<f32> {
    return vec3<f32>(m.x * w.x + m.y * w.z, m.z * w.y, m.w * w.x + w.z);
}

fn any_tangent(n: vec3<f32>) -> vec3<f32> {
    let s = select(-1.0, 1.0, n.z >= 0.0);
    let a = -1.0 / (s + n.z);
    return vec3<f32>(1.0 + s * n.x * n.x * a, s * n.x * n.y * a, -s * n.x);
}

fn area_bitangent(g: AreaGeometry) -> vec3<f32> {
    return cross(g.tangent, g.normal);
}

fn area_vertex_count(g: AreaGeometry) -> u32 {
    return select(4u, DISK_SIDES, g.disk);
}

fn area_vertex(g: AreaGeometry, k: u32) -> vec3<f32> {
    let y = area_bitangent(g);
    if g.disk {
        let step = 2.0 * PI / f32(DISK_SIDES);
        let scale = sqrt(2.0 * PI / (f32(DISK_SIDES) * sin(step)));
        let phi = step * f32(k);
        let r = g.half_size.x * scale;
        return g.center + g.tangent * (r * cos(phi)) + y * (r * sin(phi));
    }
    let sx = select(-1.0, 1.0, k == 0u || k == 3u);
    let sy = select(-1.0, 1.0, k < 2u);
    return g.center + g.tangent * (sx * g.half_size.x) + y * (sy * g.half_size.y);
}

fn area_distance_sq(g: AreaGeometry, p: vec3<f32>) -> f32 {
    let q = p - g.center;
    let lx = dot(q, g.tangent);
    let ly = dot(q, area_bitangent(g));
    let lz = dot(q, g.normal);
    if g.disk {
        let rho = sqrt(lx * lx + ly * ly);
        let dr = max(rho - g.half_size.x, 0.0);
        return dr * dr + lz * lz;
    }
    let dx = max(abs(lx) - g.half_size.x, 0.0);
    let dy = max(abs(ly) - g.half_size.y, 0.0);
    return dx * dx + dy * dy + lz * lz;
}

fn edge_integral(a_in: vec3<f32>, b_in: vec3<f32>) -> f32 {
    let a = normalize_or(a_in, vec3<f32>(0.0, 0.0, 1.0));
    let b = normalize_or(b_in, vec3<f32>(0.0, 0.0, 1.0));
    let c = cross(a, b);
    let s = length(c);
    let theta = atan2(s, dot(a, b));
    let k = select(1.0, theta / s, s > 1e-7);
    return c.z * k;
}

fn horizon_point(a: vec3<f32>, b: vec3<f32>) -> vec3<f32> {
    let t = a.z / (a.z - b.z);
    let p = a + (b - a) * t;
    return vec3<f32>(p.x, p.y, 0.0);
}

struct ClipSum {
    sum: f32,
    exit: vec3<f32>,
    entry: vec3<f32>,
    has_exit: bool,
    has_entry: bool,
}

fn clip_edge(s: ptr<function, ClipSum>, a: vec3<f32>, b: vec3<f32>) {
    let up_a = a.z > 0.0;
    let up_b = b.z > 0.0;
    if up_a && up_b {
        (*s).sum += edge_integral(a, b);
    } else if up_a {
        let x = horizon_point(a, b);
        (*s).sum += edge_integral(a, x);
        (*s).exit = x;
        (*s).has_exit = true;
    } else if up_b {
        let x = horizon_point(a, b);
        (*s).sum += edge_integral(x, b);
        (*s).entry = x;
        (*s).has_entry = true;
    }
}

fn clip_finish(s: ClipSum) -> f32 {
    var sum = s.sum;
    if s.has_exit && s.has_entry {
        sum += edge_integral(s.exit, s.entry);
    }
    return max(sum, 0.0) * (0.5 / PI);
}

fn clip_new() -> ClipSum {
    return ClipSum(0.0, vec3<f32>(0.0), vec3<f32>(0.0), false, false);
}

// (diffuse form factor, the lobe's fraction ((1 − w)·LTC + w·diffuse), magnitudes n1, n2).
fn area_form_factors(s: SurfaceParams, g: AreaGeometry, p: vec3<f32>, n: vec3<f32>, v: vec3<f32>) -> vec4<f32> {
    let n_dot_v = clamp(dot(n, v), MIN_N_DOT_V, 1.0);
    let ltc = ltc_lookup(s.perceptual_roughness, n_dot_v);
    let t1 = normalize_or(v - n * dot(n, v), any_tangent(n));
    let t2 = cross(n, t1);
    let count = area_vertex_count(g);
    let w0 = area_vertex(g, 0u) - p;
    let first = vec3<f32>(dot(w0, t1), dot(w0, t2), dot(w0, n));
    var diffuse = clip_new();
    var specular = clip_new();
    var prev = first;
    for (var k = 1u; k <= count; k++) {
        var cur = first;
        if k < count {
            let w = area_vertex(g, k) - p;
            cur = vec3<f32>(dot(w, t1), dot(w, t2), dot(w, n));
        }
        clip_edge(&diffuse, prev, cur);
        clip_edge(&specular, ltc_apply(ltc.m, prev), ltc_apply(ltc.m, cur));
        prev = cur;
    }
    let diffuse_ff = clip_finish(diffuse);
    let w = ltc.cosine_weight;
    return vec4<f32>(diffuse_ff, clip_finish(specular) * (1.0 - w) + diffuse_ff * w, ltc.magnitude);
}

// Radiance (nits) from an emitter of `luminance` (colour × nits), unshadowed; `unbounded`
// stands for Rust's range = +inf.
fn area_light_radiance(s: SurfaceParams, g: AreaGeometry, luminance: vec3<f32>, range: f32, unbounded: bool, p: vec3<f32>, n: vec3<f32>, v: vec3<f32>) -> vec3<f32> {
    if dot(p - g.center, g.normal) <= 0.0 {
        return vec3<f32>(0.0);
    }
    let window = range_window(area_distance_sq(g, p), range, unbounded);
    if window <= 0.0 {
        return vec3<f32>(0.0);
    }
    let ff = area_form_factors(s, g, p, n, v);
    let f0 = surface_f0(s);
    let f90 = clamp(max(f0.x, max(f0.y, f0.z)) * 50.0 * 0.33, 0.0, 1.0);
    let specular = (f0 * ff.z + vec3<f32>(f90 * ff.w)) * ff.y;
    return luminance * window * (surface_diffuse_color(s) * ff.x + specular);
}

fn shade_area(light: GpuLight, s: SurfaceParams, p: vec3<f32>, n: vec3<f32>, v: vec3<f32>) -> vec3<f32> {
    return area_light_radiance(s, area_geometry(light), light.intensity, light.range, light_unbounded(light), p, n, v);
}
