// Ray-traced shadows into the screen-space mask (render/shadow/raytrace/mod.rs).
// No imports, no defs (one variant). The structs mirror render/shadow/raytrace/{gpu,bvh_gpu}.rs
// (a test checks them with naga).
//
// trace_main: one thread per pixel and traced light (z). The pixel's surface comes from the
// writer's own pre-pass: its depth (reverse-Z, unprojected with the rebased world_from_clip:
// camera-relative) and its geometric normal turned toward the eye (xyz) with the draw's
// receiver flag (w). Shadow rays leave from p + n·eps, eps = 1e-5·(1 + max|p| + distance to
// the eye) as the reference's (reference/trace.rs SHADOW_OFFSET_REL), and stop at the first
// hit (any-hit) in the casters' BVH2. V goes to `raw` (f32 per pixel and light).
// resolve_main / denoise_main: one thread per 4 pixels of a row: V (denoise_main: filtered,
// for the lights that ask for it) quantised to 8 bits and packed into `packed`, rows padded to 256 bytes, for
// copy_buffer_to_texture into the light's R8Unorm mask layer.

struct GpuBvhNode {
    min: vec3<f32>,
    first: u32,
    max: vec3<f32>,
    count: u32,
}

struct GpuRtTriangle {
    v0: vec4<f32>,
    e1: vec4<f32>,
    e2: vec4<f32>,
}

struct GpuRtParams {
    world_from_clip: mat4x4<f32>,
    eye: vec3<f32>,
    light_count: u32,
    size: vec2<u32>,
    row_words: u32,
    node_count: u32,
    seed: u32,
    layer_pixels: u32,
    layer_words: u32,
    denoise_radius: u32,
}

struct GpuRtLight {
    position: vec3<f32>,
    kind: u32,
    direction: vec3<f32>,
    range: f32,
    radius: f32,
    sin_max: f32,
    cos_outer: f32,
    rays: u32,
    slot: u32,
    flags: u32,
    pad_a: u32,
    pad_b: u32,
    tangent: vec3<f32>,
    half_height: f32,
}

const KIND_DIRECTIONAL: u32 = 0u;
const KIND_SPOT: u32 = 2u;
const KIND_RECT: u32 = 3u;
const KIND_DISK: u32 = 4u;
const GOLDEN_FRACTION: f32 = 0.618033989;
const FLAG_BOUNDED: u32 = 1u;
const FLAG_DENOISE: u32 = 2u;
const STACK_SIZE: u32 = 64u;
const BARY_EPS: f32 = 1e-6;
const SHADOW_OFFSET_REL: f32 = 1e-5;
const GOLDEN_ANGLE: f32 = 2.39996323;
const TWO_PI: f32 = 6.28318531;
const FAR: f32 = 3.0e38;

@group(0) @binding(0) var<uniform> params: GpuRtParams;
@group(0) @binding(1) var<storage, read> lights: array<GpuRtLight>;
@group(0) @binding(2) var<storage, read> nodes: array<GpuBvhNode>;
@group(0) @binding(3) var<storage, read> triangles: array<GpuRtTriangle>;
@group(0) @binding(4) var depth_texture: texture_depth_2d;
@group(0) @binding(5) var surface_texture: texture_2d<f32>;
@group(0) @binding(6) var<storage, read_write> raw: array<f32>;
@group(0) @binding(7) var<storage, read_write> packed: array<u32>;

// Two-sided Möller–Trumbore, 0 < t < tmax (bvh_gpu.rs `intersect`).
fn hit_triangle(tri: GpuRtTriangle, o: vec3<f32>, d: vec3<f32>, tmax: f32) -> bool {
    let e1 = tri.e1.xyz;
    let e2 = tri.e2.xyz;
    let p = cross(d, e2);
    let det = dot(e1, p);
    if det == 0.0 {
        return false;
    }
    let inv = 1.0 / det;
    let s = o - tri.v0.xyz;
    let u = dot(s, p) * inv;
    if u < -BARY_EPS || u > 1.0 + BARY_EPS {
        return false;
    }
    let q = cross(s, e1);
    let v = dot(d, q) * inv;
    if v < -BARY_EPS || u + v > 1.0 + BARY_EPS {
        return false;
    }
    let t = dot(e2, q) * inv;
    return t > 0.0 && t < tmax;
}

// Any hit on the segment o + t·d, 0 < t < tmax. Each node's box is tested when popped.
// Tiny direction components are replaced by +1e-20 (no division by zero; the slab's min/max
// make the sign irrelevant).
fn occluded(o: vec3<f32>, d: vec3<f32>, tmax: f32) -> bool {
    if params.node_count == 0u {
        return false;
    }
    let safe = select(vec3<f32>(1e-20), d, abs(d) > vec3<f32>(1e-20));
    let inv = 1.0 / safe;
    var stack: array<u32, STACK_SIZE>;
    stack[0] = 0u;
    var sp = 1u;
    loop {
        if sp == 0u {
            break;
        }
        sp -= 1u;
        let n = nodes[stack[sp]];
        let t0 = (n.min - o) * inv;
        let t1 = (n.max - o) * inv;
        let lo = min(t0, t1);
        let hi = max(t0, t1);
        let near = max(max(lo.x, lo.y), lo.z);
        let far = min(min(hi.x, hi.y), hi.z);
        if near > far || far < 0.0 || near > tmax {
            continue;
        }
        if n.count == 0u {
            if sp + 2u <= STACK_SIZE {
                stack[sp] = n.first;
                stack[sp + 1u] = n.first + 1u;
                sp += 2u;
            }
            continue;
        }
        for (var i = n.first; i < n.first + n.count; i++) {
            if hit_triangle(triangles[i], o, d, tmax) {
                return true;
            }
        }
    }
    return false;
}

fn pcg(v: u32) -> u32 {
    let state = v * 747796405u + 2891336453u;
    let word = ((state >> ((state >> 28u) + 4u)) ^ state) * 277803737u;
    return (word >> 22u) ^ word;
}

fn random01(x: u32) -> f32 {
    return f32(pcg(x) >> 8u) / 16777216.0;
}

// An orthonormal basis around unit n (Duff et al. 2017).
fn basis(n: vec3<f32>) -> mat3x3<f32> {
    let s = select(-1.0, 1.0, n.z >= 0.0);
    let a = -1.0 / (s + n.z);
    let b = n.x * n.y * a;
    let t = vec3<f32>(1.0 + s * n.x * n.x * a, s * b, -s * n.x);
    let bt = vec3<f32>(b, s + n.y * n.y * a, -n.y);
    return mat3x3<f32>(t, bt, n);
}

// Fraction of the light's disc seen from `origin` (reference/trace.rs `light_visibility`):
// one ray to the centre for rays ≤ 1 or a light of no size; else `rays` directions on a
// Vogel spiral over the light's cone (uniform in solid angle: cos θ = 1 − u·(1 − cos θmax),
// u stratified with a per-pixel jitter), rotated per pixel, each ending where it meets the light's sphere (or at infinity for
// the sun).
fn light_visibility(l: GpuRtLight, origin: vec3<f32>, pixel: vec2<u32>) -> f32 {
    var axis: vec3<f32>;
    var dist = FAR;
    var sin_max = l.sin_max;
    if l.kind == KIND_DIRECTIONAL {
        axis = -l.direction;
    } else {
        let to = l.position - origin;
        let d = length(to);
        if d <= l.radius || d == 0.0 {
            return 1.0;
        }
        axis = to / d;
        dist = d;
        sin_max = l.radius / d;
    }
    if l.rays <= 1u || sin_max <= 0.0 {
        return select(1.0, 0.0, occluded(origin, axis, dist));
    }
    let cos_max = sqrt(max(1.0 - sin_max * sin_max, 0.0));
    // 1 − cos θmax without cancellation (the sun's is ~1e-5).
    let one_minus_cos = sin_max * sin_max / (1.0 + cos_max);
    let frame = basis(axis);
    let seed = pcg(pixel.x + pcg(pixel.y + pcg(l.slot + pcg(params.seed))));
    let rotation = random01(seed) * TWO_PI;
    // The rings' offset, random per pixel: each ray's radius is uniform in its stratum, so
    // the estimate is unbiased (fixed radii would sample N rings of the disc only).
    let jitter = random01(pcg(seed));
    var lit = 0u;
    for (var i = 0u; i < l.rays; i++) {
        let u = (f32(i) + jitter) / f32(l.rays);
        let phi = f32(i) * GOLDEN_ANGLE + rotation;
        let w = u * one_minus_cos;
        let cos_t = 1.0 - w;
        let sin_t = sqrt(max(w * (2.0 - w), 0.0));
        let dir = normalize(frame * vec3<f32>(cos(phi) * sin_t, sin(phi) * sin_t, cos_t));
        var tmax = FAR;
        if l.kind != KIND_DIRECTIONAL {
            // Near intersection with the light's sphere: occluders behind its surface don't count.
            let b = dist * dot(dir, axis);
            let disc = l.radius * l.radius - (dist * dist - b * b);
            tmax = b - sqrt(max(disc, 0.0));
        }
        if !occluded(origin, dir, tmax) {
            lit += 1u;
        }
    }
    return f32(lit) / f32(l.rays);
}

// Fraction of an area light's emitter seen from `origin` (reference/trace.rs
// `light_visibility`, `Area`): rays ending at points of the emitter (at 1 − 1e-4 of the way,
// as the reference's). One ray: its centre. More: `rays` points uniform in area, stratified —
// a rectangle's Fibonacci lattice ((i + ½)/N, i·φ⁻¹) shifted toroidally per pixel, a disk's
// Vogel spiral (r = R·√((i + jitter)/N), golden-angle turns) rotated per pixel — so the
// estimate is unbiased, seeded by the pixel and the light's slot only. Only points above the
// receiver's horizon (n = its geometric normal) count: the others light nothing, and the
// surface itself would block them (V is then the fraction of the emitter's lighting part
// that is seen; 1 where none is). The caller has checked that `origin` is in front of the
// emitter (one-sided: every point of a plane emitter faces it then).
fn area_visibility(l: GpuRtLight, origin: vec3<f32>, n_surface: vec3<f32>, pixel: vec2<u32>) -> f32 {
    if l.rays <= 1u {
        let to = l.position - origin;
        let d = length(to);
        return select(1.0, 0.0, d > 0.0 && occluded(origin, to / d, d * (1.0 - 1e-4)));
    }
    let bt = cross(l.tangent, l.direction);
    let seed = pcg(pixel.x + pcg(pixel.y + pcg(l.slot + pcg(params.seed))));
    let shift = vec2<f32>(random01(seed), random01(pcg(seed)));
    let n = f32(l.rays);
    var lit = 0u;
    var above = 0u;
    for (var i = 0u; i < l.rays; i++) {
        var a: f32;
        var b: f32;
        if l.kind == KIND_DISK {
            let r = l.radius * sqrt((f32(i) + shift.x) / n);
            let phi = f32(i) * GOLDEN_ANGLE + shift.y * TWO_PI;
            a = r * cos(phi);
            b = r * sin(phi);
        } else {
            let u = fract((f32(i) + 0.5) / n + shift.x);
            let v = fract(f32(i) * GOLDEN_FRACTION + shift.y);
            a = (2.0 * u - 1.0) * l.radius;
            b = (2.0 * v - 1.0) * l.half_height;
        }
        let to = l.position + l.tangent * a + bt * b - origin;
        if dot(to, n_surface) <= 0.0 {
            continue;
        }
        above += 1u;
        let d = length(to);
        if !occluded(origin, to / d, d * (1.0 - 1e-4)) {
            lit += 1u;
        }
    }
    return select(f32(lit) / f32(above), 1.0, above == 0u);
}

// The camera-relative surface point in pixel `px` at reverse-Z depth `depth`.
fn surface_position(px: vec2<u32>, depth: f32) -> vec3<f32> {
    let size = vec2<f32>(params.size);
    let ndc = vec2<f32>(
        (f32(px.x) + 0.5) / size.x * 2.0 - 1.0,
        1.0 - (f32(px.y) + 0.5) / size.y * 2.0,
    );
    let h = params.world_from_clip * vec4<f32>(ndc, depth, 1.0);
    return h.xyz / h.w;
}

@compute @workgroup_size(8, 8, 1)
fn trace_main(@builtin(global_invocation_id) id: vec3<u32>) {
    if id.x >= params.size.x || id.y >= params.size.y || id.z >= params.light_count {
        return;
    }
    let l = lights[id.z];
    let index = l.slot * params.layer_pixels + id.y * params.size.x + id.x;
    let texel = vec2<i32>(id.xy);
    let depth = textureLoad(depth_texture, texel, 0);
    let surface = textureLoad(surface_texture, texel, 0);
    // Sky, or a NotShadowReceiver draw: lit.
    if depth <= 0.0 || surface.w < 0.5 {
        raw[index] = 1.0;
        return;
    }
    let p = surface_position(id.xy, depth);
    if l.kind != KIND_DIRECTIONAL {
        let to = l.position - p;
        // Out of the light's reach: it contributes nothing, no ray can change the pixel.
        if (l.flags & FLAG_BOUNDED) != 0u && dot(to, to) >= l.range * l.range {
            raw[index] = 1.0;
            return;
        }
        if l.kind == KIND_SPOT && dot(-normalize(to), l.direction) < l.cos_outer {
            raw[index] = 1.0;
            return;
        }
        // On or behind a one-sided emitter's plane: it lights nothing there.
        if (l.kind == KIND_RECT || l.kind == KIND_DISK) && dot(-to, l.direction) <= 0.0 {
            raw[index] = 1.0;
            return;
        }
    }
    let n = normalize(surface.xyz);
    let a = abs(p);
    let eps = SHADOW_OFFSET_REL * (1.0 + max(max(a.x, a.y), a.z) + distance(p, params.eye));
    if l.kind == KIND_RECT || l.kind == KIND_DISK {
        raw[index] = area_visibility(l, p + n * eps, n, id.xy);
    } else {
        raw[index] = light_visibility(l, p + n * eps, id.xy);
    }
}

// V at (x, y) of slot `slot`, averaged over the (2r+1)² neighbours on the same surface:
// weights fall to 0 at a plane distance of 1 % of the eye distance and with the normals'
// angle (cos¹²⁸), and with a Gaussian of the pixel offset (σ = r / 2). Where the centre and
// every neighbour that counts are exactly 0 or 1 (every ray agreed: an umbra, a lit area, or
// the hard edge between them) the centre is kept: only penumbrae are filtered.
fn denoised(x: i32, y: i32, slot: u32) -> f32 {
    let base = slot * params.layer_pixels;
    let w = i32(params.size.x);
    let h = i32(params.size.y);
    let centre = raw[base + u32(y * w + x)];
    let depth = textureLoad(depth_texture, vec2<i32>(x, y), 0);
    let surface = textureLoad(surface_texture, vec2<i32>(x, y), 0);
    if depth <= 0.0 || surface.w < 0.5 {
        return centre;
    }
    let pc = surface_position(vec2<u32>(u32(x), u32(y)), depth);
    let nc = normalize(surface.xyz);
    let tolerance = 0.01 * distance(pc, params.eye) + 1e-4;
    let r = i32(params.denoise_radius);
    let sigma = max(f32(r) * 0.5, 0.5);
    var sum = centre;
    var weight = 1.0;
    var fractional = centre > 0.0 && centre < 1.0;
    for (var dy = -r; dy <= r; dy++) {
        for (var dx = -r; dx <= r; dx++) {
            let qx = x + dx;
            let qy = y + dy;
            if (dx == 0 && dy == 0) || qx < 0 || qy < 0 || qx >= w || qy >= h {
                continue;
            }
            let dq = textureLoad(depth_texture, vec2<i32>(qx, qy), 0);
            let sq = textureLoad(surface_texture, vec2<i32>(qx, qy), 0);
            if dq <= 0.0 || sq.w < 0.5 {
                continue;
            }
            let pq = surface_position(vec2<u32>(u32(qx), u32(qy)), dq);
            let plane = abs(dot(nc, pq - pc)) / tolerance;
            let wd = max(1.0 - plane, 0.0);
            let wn = pow(max(dot(nc, normalize(sq.xyz)), 0.0), 128.0);
            let ws = exp(-f32(dx * dx + dy * dy) / (2.0 * sigma * sigma));
            let wq = wd * wn * ws;
            let vq = raw[base + u32(qy * w + qx)];
            if wq > 1e-3 && vq > 0.0 && vq < 1.0 {
                fractional = true;
            }
            sum += wq * vq;
            weight += wq;
        }
    }
    if !fractional {
        return centre;
    }
    return sum / weight;
}

// One thread per 4 pixels of a row, for the lights whose denoising is `denoise` (the others
// are the other entry point's: CPU drivers run both sides of a branch, so the filter is not
// behind one).
fn resolve(id: vec3<u32>, denoise: bool) {
    if id.x * 4u >= params.size.x || id.y >= params.size.y || id.z >= params.light_count {
        return;
    }
    let l = lights[id.z];
    let wants = (l.flags & FLAG_DENOISE) != 0u && l.rays > 1u && params.denoise_radius > 0u;
    if wants != denoise {
        return;
    }
    var word = 0u;
    for (var k = 0u; k < 4u; k++) {
        let x = id.x * 4u + k;
        if x >= params.size.x {
            break;
        }
        var v: f32;
        if denoise {
            v = denoised(i32(x), i32(id.y), l.slot);
        } else {
            v = raw[l.slot * params.layer_pixels + id.y * params.size.x + x];
        }
        let q = u32(round(clamp(v, 0.0, 1.0) * 255.0));
        word |= q << (8u * k);
    }
    packed[l.slot * params.layer_words + id.y * params.row_words + id.x] = word;
}

@compute @workgroup_size(16, 4, 1)
fn resolve_main(@builtin(global_invocation_id) id: vec3<u32>) {
    resolve(id, false);
}

@compute @workgroup_size(16, 4, 1)
fn denoise_main(@builtin(global_invocation_id) id: vec3<u32>) {
    resolve(id, true);
}
