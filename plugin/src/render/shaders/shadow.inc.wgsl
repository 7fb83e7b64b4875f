#define_import_path antumbra::shadow
#import antumbra::types::{GpuLight, LIGHT_DIRECTIONAL, LIGHT_POINT}
#import antumbra::frame::{view}
#import antumbra::shadow_types::{GpuShadowGlobals, GpuShadowLight, GpuShadowView, SHADOW_DEBUG_CASCADES, SHADOW_TECHNIQUE_ESM, SHADOW_TECHNIQUE_EVSM, SHADOW_TECHNIQUE_HARD, SHADOW_TECHNIQUE_MASK, SHADOW_TECHNIQUE_MSM, SHADOW_TECHNIQUE_PCSS, SHADOW_TECHNIQUE_VSM, shadow_linear_depth}

// Shadow-map sampling (the SHADOWS permutation): the visibility V_L(x) of one light.
// Bind group 3 (never used by a mode's own bindings, which start at group 2). See
// plugin/src/render/shadow/mod.rs for the atlas, the depth and bias conventions.
// Needs types.inc.wgsl (LIGHT_* kinds) before it.


@group(3) @binding(0) var<uniform> shadow_globals: GpuShadowGlobals;
// Record tables (render/shadow/table.rs): GpuShadowLight records, one per FrameLights entry
// (view_count 0: not shadowed), and GpuShadowView records, each as SHADOW_*_TEXELS texels of
// a row of SHADOW_TABLE_RECORDS_PER_ROW records. Textures, not storage buffers: llvmpipe
// fetches a texel for all lanes at once but loads a storage buffer lane by lane.
@group(3) @binding(1) var shadow_light_table: texture_2d<u32>;
@group(3) @binding(2) var shadow_view_table: texture_2d<u32>;
// One word per draw: 1 = receives shadows (NotShadowReceiver → 0).
@group(3) @binding(3) var<storage, read> shadow_receivers: array<u32>;
@group(3) @binding(4) var shadow_atlas: texture_depth_2d;
// GreaterEqual comparison sampler (reverse-Z) with linear filtering: hardware 2×2 PCF.
@group(3) @binding(5) var shadow_sampler_linear: sampler_comparison;
// The moment atlas (same tile layout as the depth atlas; a 1×1 placeholder when the frame has
// no VSM/ESM/EVSM/MSM light) and its bilinear sampler.
@group(3) @binding(6) var shadow_moment_atlas: texture_2d<f32>;
@group(3) @binding(7) var shadow_sampler_moments: sampler;

// Screen-space shadow masks (render/shadow/mask.rs): one R8Unorm layer per screen-mask light
// at the render target's size, written before lighting (a 1×1×1 placeholder when no light is
// masked). Read at the pixel the entry point set with `shadow_at_pixel`.
@group(3) @binding(8) var shadow_mask: texture_2d_array<f32>;
var<private> shadow_mask_pixel: vec2<u32>;
// False until `shadow_at_pixel`: entry points that do not shade the depth buffer's surface
// (the transparent pass) leave it unset, and masked lights read lit there.
var<private> shadow_mask_on: bool;

// The pixel whose mask texels masked lights read (fragment position or compute pixel).
fn shadow_at_pixel(pixel: vec2<u32>) {
    shadow_mask_pixel = pixel;
    shadow_mask_on = true;
}

// V of a screen-mask light (`technique == SHADOW_TECHNIQUE_MASK`) from its layer.
fn shadow_mask_visibility(layer: u32) -> f32 {
    let px = min(shadow_mask_pixel, textureDimensions(shadow_mask) - vec2<u32>(1u));
    let v = textureLoad(shadow_mask, px, layer, 0).r;
    return select(1.0, v, shadow_mask_on);
}

// Whether the light has a visibility lookup: shadow-map views or a mask layer.
fn shadow_is_shadowed(light: GpuShadowLight) -> bool {
    return light.view_count != 0u || light.technique == SHADOW_TECHNIQUE_MASK;
}

const SHADOW_TABLE_RECORDS_PER_ROW: u32 = 512u;
// GpuShadowLightRecord: GpuShadowLight (texels 0–4), then a copy of the GpuLight (5–8).
const SHADOW_LIGHT_TEXELS: u32 = 9u;
const SHADOW_VIEW_TEXELS: u32 = 7u;

fn shadow_table_coord(record: u32, texels: u32, texel: u32) -> vec2<u32> {
    return vec2<u32>((record % SHADOW_TABLE_RECORDS_PER_ROW) * texels + texel, record / SHADOW_TABLE_RECORDS_PER_ROW);
}

fn shadow_light_texel(i: u32, texel: u32) -> vec4<u32> {
    return textureLoad(shadow_light_table, shadow_table_coord(i, SHADOW_LIGHT_TEXELS, texel), 0);
}

fn shadow_view_texel(vi: u32, texel: u32) -> vec4<u32> {
    return textureLoad(shadow_view_table, shadow_table_coord(vi, SHADOW_VIEW_TEXELS, texel), 0);
}

// Fields a caller does not use are never fetched (the shader compiler drops unused loads).
fn shadow_light(i: u32) -> GpuShadowLight {
    let t0 = shadow_light_texel(i, 0u);
    let t1 = shadow_light_texel(i, 1u);
    let t2 = bitcast<vec4<f32>>(shadow_light_texel(i, 2u));
    return GpuShadowLight(
        bitcast<vec3<f32>>(t0.xyz), t0.w,
        t1.x, t1.y, t1.z, t1.w,
        t2.x, t2.y, t2.z, t2.w,
        bitcast<vec4<f32>>(shadow_light_texel(i, 3u)),
        bitcast<vec4<f32>>(shadow_light_texel(i, 4u)),
    );
}

// The light's GpuLight, as `lights[i]` holds it (the deferred shadowed loop re-reads it).
fn shadow_light_source(i: u32) -> GpuLight {
    let t0 = shadow_light_texel(i, 5u);
    let t1 = shadow_light_texel(i, 6u);
    let t2 = bitcast<vec4<f32>>(shadow_light_texel(i, 7u));
    let t3 = shadow_light_texel(i, 8u);
    return GpuLight(
        bitcast<vec3<f32>>(t0.xyz), bitcast<f32>(t0.w),
        bitcast<vec3<f32>>(t1.xyz), t1.w,
        t2.xyz, t2.w,
        bitcast<f32>(t3.x), bitcast<f32>(t3.y), t3.z, t3.w,
    );
}

fn shadow_view(vi: u32) -> GpuShadowView {
    let m = mat4x4<f32>(
        bitcast<vec4<f32>>(shadow_view_texel(vi, 0u)),
        bitcast<vec4<f32>>(shadow_view_texel(vi, 1u)),
        bitcast<vec4<f32>>(shadow_view_texel(vi, 2u)),
        bitcast<vec4<f32>>(shadow_view_texel(vi, 3u)),
    );
    let t5 = bitcast<vec4<f32>>(shadow_view_texel(vi, 5u));
    let t6 = shadow_view_texel(vi, 6u);
    return GpuShadowView(
        m, bitcast<vec4<f32>>(shadow_view_texel(vi, 4u)),
        t5.x, t5.y, t5.z, t5.w,
        bitcast<f32>(t6.x), bitcast<f32>(t6.y), t6.z, t6.w,
    );
}

fn shadow_receives(draw: u32) -> bool {
    return shadow_receivers[draw] != 0u;
}

// Written for SIMD CPUs as well as GPUs. llvmpipe executes every branch of an `if` and at
// least one iteration of every loop with the inactive lanes masked, even when no lane takes it
// (measured: 16 comparison taps inside a never-taken `if` or zero-trip loop cost the forward
// pass as much as 16 taken taps, ~6 ms per tap per light at 960×540). So what is cheap there
// is little straight-line code: the view is chosen arithmetically (no cascade loop, no
// per-kind branches), each pixel does one coordinate and one filter, and what a frame does not
// use is compiled out (SHADOW_PCF_ONLY).

// Two builds of the same visibility: SHADOW_PCF_ONLY (every shadowed light Hard or Pcf, no
// debug view) gets the lean path below; otherwise the general path that has every technique.

#ifdef SHADOW_PCF_ONLY
// PCF over `kernel` (odd) texels: the compare results of the (kernel + 1)² texels around uv,
// weighted by the tent [1 − f, 1, …, 1, f] per axis (f: uv's fraction between texel centres),
// i.e. the average of kernel² bilinear compare taps one texel apart (a 5×5 kernel: 25 taps),
// from ((kernel + 1)/2)² gathers of 2×2 compare results (4 for 3×3, 9 for 5×5), weighted here.
// Gathers, not bilinear taps placed by their weights: on llvmpipe a gather costs less than a
// filtered tap and needs no weight-placement arithmetic (measured in README "Shadows"); the
// test `cheap_pcf_matches_the_tap_by_tap_kernel` checks it against the kernel² taps.
#ifdef SHADOW_PCF3
// Every light Hard or PCF 3×3 (`SHADOW_PCF3`): the same sum over a constant 2×2 gathers (Hard:
// r = 0, the second row and column weighted 0). Constant loop bounds let LLVM unroll them:
// measured on lavapipe, `bench shadows --scene shadowed` (0, 0), forward pass 22.7 → 20.7 ms
// (the one sun's lookup 12 → 10 ms at 960×540).
fn shadow_pcf(uv: vec2<f32>, depth: f32, lo: vec2<f32>, hi: vec2<f32>, kernel: u32) -> f32 {
    let texel = shadow_globals.atlas_texel;
    let s = uv * shadow_globals.atlas_size - 0.5;
    let base = floor(s);
    let f = s - base;
    let r = i32(min(kernel / 2u, 1u));
    var sum = 0.0;
    for (var py = 0; py <= 1; py++) {
        let y0 = select(1.0, 1.0 - f.y, py == 0);
        let y1 = select(1.0, f.y, py == r);
        for (var px = 0; px <= 1; px++) {
            let x0 = select(1.0, 1.0 - f.x, px == 0);
            let x1 = select(1.0, f.x, px == r);
            let corner = base + vec2<f32>(f32(2 * px - r + 1), f32(2 * py - r + 1));
            let t = clamp(corner * texel, lo + 0.5 * texel, hi - 0.5 * texel);
            let g = textureGatherCompare(shadow_atlas, shadow_sampler_linear, t, depth);
            let used = f32(px <= r && py <= r);
            sum += used * dot(g, vec4<f32>(x0 * y1, x1 * y1, x1 * y0, x0 * y0));
        }
    }
    let k = f32(2 * r + 1);
    return sum / (k * k);
}
#else
fn shadow_pcf(uv: vec2<f32>, depth: f32, lo: vec2<f32>, hi: vec2<f32>, kernel: u32) -> f32 {
    let texel = shadow_globals.atlas_texel;
    let s = uv * shadow_globals.atlas_size - 0.5;
    let base = floor(s);
    let f = s - base;
    let r = i32(kernel / 2u);
    var sum = 0.0;
    for (var py = 0; py <= r; py++) {
        let y0 = select(1.0, 1.0 - f.y, py == 0);
        let y1 = select(1.0, f.y, py == r);
        for (var px = 0; px <= r; px++) {
            let x0 = select(1.0, 1.0 - f.x, px == 0);
            let x1 = select(1.0, f.x, px == r);
            // The corner between texels (b, b + 1) per axis, b = base − r + 2p, gathers them.
            let corner = base + vec2<f32>(f32(2 * px - r + 1), f32(2 * py - r + 1));
            // lo/hi hold tap centres half a texel inside the tile; gather corners go a whole
            // texel inside, so a 2×2 footprint never reads the neighbour tile.
            let t = clamp(corner * texel, lo + 0.5 * texel, hi - 0.5 * texel);
            // Gather order: x = (i0, j1), y = (i1, j1), z = (i1, j0), w = (i0, j0).
            let g = textureGatherCompare(shadow_atlas, shadow_sampler_linear, t, depth);
            sum += dot(g, vec4<f32>(x0 * y1, x1 * y1, x1 * y0, x0 * y0));
        }
    }
    let k = f32(2 * r + 1);
    return sum / (k * k);
}
#endif

// A per-point number in [0, 1) (cascade dithering): a hash of p's position on a 1 mm grid,
// so every mode (forward, or deferred from its reconstructed p) agrees almost everywhere.
fn shadow_dither(p: vec3<f32>) -> f32 {
    var h = bitcast<vec3<u32>>(vec3<i32>(floor(p * 1000.0)));
    var x = h.x * 73856093u ^ h.y * 19349663u ^ h.z * 83492791u;
    x ^= x >> 13u;
    x *= 0x5bd1e995u;
    x ^= x >> 15u;
    return f32(x >> 8u) * (1.0 / 16777216.0);
}

// Which view of light `light_index` holds p, without branches or loops: spot = its one view;
// point = first + the cube face of p's major axis; directional = first + the number of
// cascade far bounds before p's view depth (`cascade_far_m`, f32::MAX-padded, so spot and
// point lights get 0 and p beyond the last cascade gets `view_count`: unshadowed). Over a
// cascade's blend band p moves to the next cascade with probability rising from 0 to 1 (a
// dithered blend: one lookup per pixel instead of two). Returns view_count when p is beyond
// every view.
fn shadow_view_index(light: GpuShadowLight, p: vec3<f32>) -> u32 {
    let depth = dot(p - shadow_globals.camera_position, shadow_globals.camera_forward);
    let fars = light.cascade_far_m;
    let past = vec4<u32>(vec4<f32>(depth) > fars);
    let c = min(past.x + past.y + past.z + past.w, 3u);
    let blend = light.cascade_blend_start_m[c];
    let t = clamp((depth - blend) / max(fars[c] - blend, 1e-6), 0.0, 1.0);
    let cascade = past.x + past.y + past.z + past.w + u32(shadow_dither(p) < t);
    let d = p - light.position;
    let a = abs(d);
    let x_major = a.x >= a.y && a.x >= a.z;
    let y_major = !x_major && a.y >= a.z;
    let face = select(select(select(5u, 4u, d.z > 0.0), select(3u, 2u, d.y > 0.0), y_major), select(1u, 0u, d.x > 0.0), x_major);
    return cascade + select(0u, face, light.kind == LIGHT_POINT);
}

// V_L in [0, 1] of FrameLights entry `light_index` (Hard or Pcf) at world point p with unit
// normal n, straight-line: one view, one coordinate, one filter. Unshadowed lights
// (view_count 0) and points beyond every view read 1; screen-mask lights read their layer.
fn light_visibility(light_index: u32, p: vec3<f32>, n: vec3<f32>) -> f32 {
    let light = shadow_light(light_index);
    // Screen-mask lights (no views): their layer (`first_view`) at this pixel. A uniform
    // branch: GPUs skip the map lookup below; llvmpipe runs both sides (see `Cost`).
    if light.technique == SHADOW_TECHNIQUE_MASK {
        return shadow_mask_visibility(light.first_view);
    }
    let count = light.view_count;
    let index = shadow_view_index(light, p);
    let vi = light.first_view + min(index, max(count, 1u) - 1u);
    let view = shadow_view(vi);
    let m = view.clip_from_world;
    let w0 = dot(vec4<f32>(m[0].w, m[1].w, m[2].w, m[3].w), vec4<f32>(p, 1.0));
    let offset = light.normal_offset_texels * view.texel_size_m;
    let clip = m * vec4<f32>(p + n * (offset * max(w0, 0.0)), 1.0);
    let ndc = clip.xyz / clip.w;
    let covered = clip.w > 0.0 && abs(ndc.x) <= 1.0 && abs(ndc.y) <= 1.0 && ndc.z >= 0.0 && ndc.z <= 1.0;
    let rect = view.uv_rect;
    let uv = rect.xy + (ndc.xy * vec2<f32>(0.5, -0.5) + 0.5) * rect.zw;
    let texel = shadow_globals.atlas_texel;
    let lo = rect.xy + vec2<f32>(0.5 * texel);
    let hi = rect.xy + rect.zw - vec2<f32>(0.5 * texel);
    // Hard = kernel 1 at the centre of the texel holding uv (weights 1, 0: that texel alone).
    let hard = light.technique == SHADOW_TECHNIQUE_HARD;
    let snapped = (floor(uv * shadow_globals.atlas_size) + 0.5) * texel;
    let kernel = select(light.kernel, 1u, hard);
    let vis = shadow_pcf(select(uv, snapped, hard), ndc.z, lo, hi, kernel);
    return select(1.0, vis, covered && index < count);
}

// What a light's radiance is multiplied by (no debug view in this build).
fn shadow_factor(light_index: u32, p: vec3<f32>, n: vec3<f32>) -> vec3<f32> {
    return vec3<f32>(light_visibility(light_index, p, n));
}
#else
// Where p falls in view vi (after the normal offset): atlas uv, compare depth, and whether the
// view's volume holds it.
struct ShadowCoord {
    uv: vec2<f32>,
    depth: f32,
    // Linear depth in [0, 1] over the view's [near, far] (moments, PCSS).
    linear: f32,
    covered: bool,
}

fn shadow_coord(light: GpuShadowLight, vi: u32, p: vec3<f32>, n: vec3<f32>) -> ShadowCoord {
    let view = shadow_view(vi);
    let m = view.clip_from_world;
    // Normal offset: `normal_offset_texels` texels of this view at p (clip.w is the distance
    // along the view axis for perspective views, 1 for cascades).
    let w0 = dot(vec4<f32>(m[0].w, m[1].w, m[2].w, m[3].w), vec4<f32>(p, 1.0));
    let q = p + n * (light.normal_offset_texels * view.texel_size_m * max(w0, 0.0));
    let clip = m * vec4<f32>(q, 1.0);
    let ndc = clip.xyz / clip.w;
    let covered = clip.w > 0.0 && abs(ndc.x) <= 1.0 && abs(ndc.y) <= 1.0 && ndc.z >= 0.0 && ndc.z <= 1.0;
    let rect = view.uv_rect;
    let uv = rect.xy + (ndc.xy * vec2<f32>(0.5, -0.5) + 0.5) * rect.zw;
    let near = view.depth_near_m;
    let far = view.depth_far_m;
    // Orthographic depth is linear but reversed (1 at the near plane).
    let linear = select((clip.w - near) / (far - near), 1.0 - ndc.z, view.orthographic != 0u);
    return ShadowCoord(uv, ndc.z, linear, covered);
}

// Filtered visibility of one view (1 where the view does not hold p). The technique is the
// same for every pixel of a light, so these branches never diverge.
fn shadow_view_visibility(light: GpuShadowLight, vi: u32, c: ShadowCoord) -> f32 {
    let rect = shadow_view(vi).uv_rect;
    // Taps stay half a texel inside the tile, so a 2×2 footprint never reads a neighbour.
    let texel = shadow_globals.atlas_texel;
    let lo = rect.xy + vec2<f32>(0.5 * texel);
    let hi = rect.xy + rect.zw - vec2<f32>(0.5 * texel);
    var vis = 1.0;
    let moment = light.technique >= SHADOW_TECHNIQUE_VSM && light.technique <= SHADOW_TECHNIQUE_MSM;
    let pcss = light.technique == SHADOW_TECHNIQUE_PCSS;
    for (var k = u32(moment); k > 0u; k--) {
        vis = shadow_moment_visibility(light, clamp(c.uv, lo, hi), c.linear);
    }
    for (var k = u32(pcss); k > 0u; k--) {
        vis = shadow_pcss(light, vi, c, lo, hi);
    }
    if !moment && !pcss {
        // Hard = one tap at the centre of the texel holding uv (a bilinear tap there reads
        // only that texel): PCF with kernel 1 on the snapped coordinate.
        let hard = light.technique == SHADOW_TECHNIQUE_HARD;
        let snapped = (floor(c.uv * shadow_globals.atlas_size) + 0.5) * texel;
        let uv = select(c.uv, snapped, hard);
        vis = shadow_pcf(uv, c.depth, lo, hi, select(light.kernel, 1u, hard));
    }
    return select(1.0, vis, c.covered);
}

// Chebyshev's upper bound P(d ≥ z) from the moments (E[d], E[d²]), with light-bleeding
// reduction: bounds below `bleed` become 0 and the rest is rescaled to [0, 1].
fn shadow_chebyshev(m: vec2<f32>, z: f32, min_variance: f32, bleed: f32) -> f32 {
    let variance = max(m.y - m.x * m.x, min_variance);
    let d = z - m.x;
    let p = variance / (variance + d * d);
    let reduced = clamp((p - bleed) / (1.0 - bleed), 0.0, 1.0);
    return select(reduced, 1.0, z <= m.x);
}

// Hamburger 4MSM (Peters & Klein 2015, "Moment Shadow Mapping", algorithm 2): the sharpest
// lower bound on the fraction of the filtered depths in front of z, from (E[d], … E[d⁴])
// biased toward a safe distribution by `bias` (numerical robustness).
fn shadow_msm(moments: vec4<f32>, z: f32, bias: f32) -> f32 {
    let b = mix(moments, vec4<f32>(0.5), bias);
    // Cholesky factorisation of the Hankel matrix of b.
    let l32_d22 = -b.x * b.y + b.z;
    let d22 = max(-b.x * b.x + b.y, 1e-12);
    let sq_var = -b.y * b.y + b.w;
    let d33_d22 = sq_var * d22 - l32_d22 * l32_d22;
    let inv_d22 = 1.0 / d22;
    let l32 = l32_d22 * inv_d22;
    // Solve B c = (1, z, z²).
    var c = vec3<f32>(1.0, z, z * z);
    c.y -= b.x;
    c.z -= b.y + l32 * c.y;
    c.y *= inv_d22;
    c.z *= d22 / max(d33_d22, 1e-24);
    c.y -= l32 * c.z;
    c.x -= dot(c.yz, b.xy);
    // Roots z1 ≤ z2 of c.x + c.y t + c.z t².
    let p = c.y / c.z;
    let q = c.x / c.z;
    let r = sqrt(max(p * p * 0.25 - q, 0.0));
    let z1 = -p * 0.5 - r;
    let z2 = -p * 0.5 + r;
    var sw = vec4<f32>(0.0);
    if z2 < z {
        sw = vec4<f32>(z1, z, 1.0, 1.0);
    } else if z1 < z {
        sw = vec4<f32>(z, z1, 0.0, 1.0);
    }
    let quotient = (sw.x * z2 - b.x * (sw.x + z2) + b.y) / ((z2 - sw.y) * (z - z1));
    let shadow = sw.z + sw.w * quotient;
    return 1.0 - clamp(shadow, 0.0, 1.0);
}

// Moment techniques: one bilinear tap of the blurred moment atlas at uv (linear depth z).
// Moments come from `shadow_moments` (shadow_types.inc.wgsl) in the moment pass.
fn shadow_moment_visibility(light: GpuShadowLight, uv: vec2<f32>, z: f32) -> f32 {
    let m = textureSampleLevel(shadow_moment_atlas, shadow_sampler_moments, uv, 0.0);
    if light.technique == SHADOW_TECHNIQUE_VSM {
        return shadow_chebyshev(m.xy, z, light.param1_m, light.param0_m);
    }
    if light.technique == SHADOW_TECHNIQUE_ESM {
        // m = E[exp(c (d − 1))]: V = E[exp(c (d − z))], exact for a plane, clamped above.
        return clamp(m.x * exp(light.param0_m * (1.0 - z)), 0.0, 1.0);
    }
    if light.technique == SHADOW_TECHNIQUE_EVSM {
        let w = 2.0 * z - 1.0;
        let pos = exp(light.param0_m * w);
        let neg = -exp(-light.param1_m * w);
        // Minimum variance scaled by the warp's derivative at z (d pos / dz etc.).
        let dp = light.param0_m * pos;
        let dn = light.param1_m * neg;
        let vp = shadow_chebyshev(m.xy, pos, 1e-6 * dp * dp, light.param2_m);
        let vn = shadow_chebyshev(m.zw, neg, 1e-6 * dn * dn, light.param2_m);
        return min(vp, vn);
    }
    return shadow_msm(m, z, light.param0_m);
}

// Tap i of n of a Vogel (golden-angle) disc of radius 1: even coverage for any n.
fn shadow_disc(i: u32, n: u32) -> vec2<f32> {
    let r = sqrt((f32(i) + 0.5) / f32(n));
    let a = f32(i) * 2.39996323;
    return r * vec2<f32>(cos(a), sin(a));
}

// Percentage-closer soft shadows (Fernando 2005). Distances along the view axis in metres:
// receiver z_r, average blocker z_b. Blocker search: `param2_m` depth reads over a disc of
// `param1_m` (max penumbra) texels; penumbra width on the receiver by similar triangles,
// w = L (z_r − z_b) / z_b for a light of diameter L (spot, point), w = θ (z_r − z_b) for a
// directional light of angular diameter θ; then `kernel` comparison taps over a disc of
// radius w / 2 (in texels at the receiver), at least one texel.
fn shadow_pcss(light: GpuShadowLight, vi: u32, c: ShadowCoord, lo: vec2<f32>, hi: vec2<f32>) -> f32 {
    let view = shadow_view(vi);
    let near = view.depth_near_m;
    let far = view.depth_far_m;
    let ortho = view.orthographic != 0u;
    let texel = shadow_globals.atlas_texel;
    let max_radius = light.param1_m;
    let blockers = u32(light.param2_m);
    var sum = 0.0;
    var found = 0.0;
    for (var i = 0u; i < blockers; i++) {
        let t = clamp(c.uv + shadow_disc(i, blockers) * max_radius * texel, lo, hi);
        let d = textureLoad(shadow_atlas, vec2<i32>(t * shadow_globals.atlas_size), 0);
        // Reverse-Z: a blocker is nearer the light, so its stored depth is greater.
        let blocks = d > c.depth;
        sum += select(0.0, shadow_linear_depth(d, near, far, ortho), blocks);
        found += select(0.0, 1.0, blocks);
    }
    if found == 0.0 {
        return 1.0;
    }
    let span = far - near;
    let z_r = near + c.linear * span;
    let z_b = near + sum / found * span;
    let penumbra_m = select(light.param0_m * (z_r - z_b) / max(z_b, 1e-6), light.param0_m * (z_r - z_b), ortho);
    let texel_m = view.texel_size_m * select(z_r, 1.0, ortho);
    let radius = clamp(0.5 * penumbra_m / texel_m, 1.0, max_radius);
    var vis = 0.0;
    for (var i = 0u; i < light.kernel; i++) {
        let t = clamp(c.uv + shadow_disc(i, light.kernel) * radius * texel, lo, hi);
        vis += textureSampleCompareLevel(shadow_atlas, shadow_sampler_linear, t, c.depth);
    }
    return vis / f32(light.kernel);
}

// PCF over `kernel` (odd) texels: the compare results of the (kernel + 1)² texels around uv,
// weighted by the tent [1 − f, 1, …, 1, f] per axis (f: uv's fraction between texel centres)
// — the same as averaging kernel² bilinear compare taps one texel apart, but with
// ((kernel + 1)/2)² hardware 2×2 taps: each tap covers a pair of texels per axis, placed
// between them in proportion to their weights (4 taps for 3×3, 9 for 5×5).
fn shadow_pcf(uv: vec2<f32>, depth: f32, lo: vec2<f32>, hi: vec2<f32>, kernel: u32) -> f32 {
    let texel = shadow_globals.atlas_texel;
    let s = uv * shadow_globals.atlas_size - 0.5;
    let base = floor(s);
    let f = s - base;
    let r = i32(kernel / 2u);
    var sum = 0.0;
    for (var py = 0; py <= r; py++) {
        let ay = select(1.0, 1.0 - f.y, py == 0);
        let by = select(1.0, f.y, py == r);
        let ty = base.y + f32(2 * py - r) + by / (ay + by);
        for (var px = 0; px <= r; px++) {
            let ax = select(1.0, 1.0 - f.x, px == 0);
            let bx = select(1.0, f.x, px == r);
            let tx = base.x + f32(2 * px - r) + bx / (ax + bx);
            let t = clamp((vec2<f32>(tx, ty) + 0.5) * texel, lo, hi);
            sum += (ax + bx) * (ay + by) * textureSampleCompareLevel(shadow_atlas, shadow_sampler_linear, t, depth);
        }
    }
    let k = f32(2 * r + 1);
    return sum / (k * k);
}

// Cube face of direction d (shadow::views::CUBE_FACES order: +X −X +Y −Y +Z −Z).
fn shadow_cube_face(d: vec3<f32>) -> u32 {
    let a = abs(d);
    if a.x >= a.y && a.x >= a.z {
        return select(1u, 0u, d.x > 0.0);
    }
    if a.y >= a.z {
        return select(3u, 2u, d.y > 0.0);
    }
    return select(5u, 4u, d.z > 0.0);
}

// V_L in [0, 1] of FrameLights entry `light_index` at world point p with unit normal n.
fn light_visibility(light_index: u32, p: vec3<f32>, n: vec3<f32>) -> f32 {
    let light = shadow_light(light_index);
    if light.technique == SHADOW_TECHNIQUE_MASK {
        return shadow_mask_visibility(light.first_view);
    }
    if light.view_count == 0u {
        return 1.0;
    }
    // The view: spot = its one; point = the cube face of p's major axis; directional = the
    // first cascade whose depth range and volume hold p, then the next one over the blend
    // band (weight t); beyond the last cascade, unshadowed.
    var vi = light.first_view;
    var views = 1u;
    var t = 0.0;
    if light.kind == LIGHT_POINT {
        vi += shadow_cube_face(p - light.position);
    } else if light.kind == LIGHT_DIRECTIONAL {
        let depth = dot(p - shadow_globals.camera_position, shadow_globals.camera_forward);
        var c = 0u;
        loop {
            if c >= light.view_count {
                return 1.0;
            }
            let view = shadow_view(light.first_view + c);
            let far = view.cascade_far_m;
            if depth <= far && shadow_coord(light, light.first_view + c, p, n).covered {
                let blend = view.cascade_blend_start_m;
                if c + 1u < light.view_count && depth > blend {
                    views = 2u;
                    t = clamp((depth - blend) / max(far - blend, 1e-6), 0.0, 1.0);
                }
                break;
            }
            c++;
        }
        vi += c;
    }
    var vis = 1.0;
    for (var j = 0u; j < views; j++) {
        let c = shadow_coord(light, vi + j, p, n);
        let tap = shadow_view_visibility(light, vi + j, c);
        // A next cascade that does not hold p leaves the first one's value.
        vis = select(tap, mix(vis, tap, select(0.0, t, c.covered)), j == 1u);
    }
    return vis;
}

// Index of the cascade of directional light `light_index` that holds p (4 beyond the last;
// 0 for spot and point lights).
fn shadow_cascade(light_index: u32, p: vec3<f32>, n: vec3<f32>) -> u32 {
    let light = shadow_light(light_index);
    if light.kind != LIGHT_DIRECTIONAL {
        return 0u;
    }
    let depth = dot(p - shadow_globals.camera_position, shadow_globals.camera_forward);
    for (var c = 0u; c < light.view_count; c++) {
        let vi = light.first_view + c;
        let view = shadow_view(vi);
        if depth <= view.cascade_far_m && shadow_coord(light, vi, p, n).covered {
            return view.cascade_index;
        }
    }
    return 4u;
}

// What a light's radiance is multiplied by: V_L, times a tint of the cascade in the cascade
// debug view (red, green, blue, yellow; magenta beyond the last cascade).
fn shadow_factor(light_index: u32, p: vec3<f32>, n: vec3<f32>) -> vec3<f32> {
    var out = vec3<f32>(light_visibility(light_index, p, n));
    // (llvmpipe runs this loop's body once even when it is not taken: the lean build has no
    // debug view.)
    let debug = shadow_globals.debug == SHADOW_DEBUG_CASCADES && shadow_light(light_index).view_count != 0u;
    for (var k = u32(debug); k > 0u; k--) {
        out *= shadow_cascade_tint(light_index, p, n);
    }
    return out;
}

fn shadow_cascade_tint(light_index: u32, p: vec3<f32>, n: vec3<f32>) -> vec3<f32> {
    var tints = array<vec3<f32>, 5>(
        vec3<f32>(1.0, 0.3, 0.3),
        vec3<f32>(0.3, 1.0, 0.3),
        vec3<f32>(0.3, 0.3, 1.0),
        vec3<f32>(1.0, 1.0, 0.3),
        vec3<f32>(1.0, 0.3, 1.0),
    );
    return tints[min(shadow_cascade(light_index, p, n), 4u)];
}
#endif
