// Shadow-map sampling (the SHADOWS permutation): the visibility V_L(x) of one light.
// Bind group 3 (never used by a mode's own bindings, which start at group 2). See
// plugin/src/render/shadow/mod.rs for the atlas, the depth and bias conventions.
// Needs types.inc.wgsl (LIGHT_* kinds) before it.

#include "shadow_types.inc.wgsl"

@group(3) @binding(0) var<uniform> shadow_globals: GpuShadowGlobals;
// One record per FrameLights entry (view_count 0: not shadowed).
@group(3) @binding(1) var<storage, read> shadow_lights: array<GpuShadowLight>;
@group(3) @binding(2) var<storage, read> shadow_views: array<GpuShadowView>;
// One word per draw: 1 = receives shadows (NotShadowReceiver → 0).
@group(3) @binding(3) var<storage, read> shadow_receivers: array<u32>;
@group(3) @binding(4) var shadow_atlas: texture_depth_2d;
// LessEqual comparison sampler with linear filtering: hardware 2×2 PCF.
@group(3) @binding(5) var shadow_sampler_linear: sampler_comparison;

fn shadow_receives(draw: u32) -> bool {
    return shadow_receivers[draw] != 0u;
}

// Written for SIMD CPUs as well as GPUs: llvmpipe runs both sides of a divergent `if` with
// lanes masked, but leaves a loop once every lane is done. So each pixel takes exactly one
// path to the taps (no per-technique or per-kind sampling branches), and the optional second
// cascade of the blend band is a second loop iteration, not an `if`.

// Where p falls in view vi (after the normal offset): atlas uv, compare depth, and whether the
// view's volume holds it.
struct ShadowCoord {
    uv: vec2<f32>,
    depth: f32,
    covered: bool,
}

fn shadow_coord(light: GpuShadowLight, vi: u32, p: vec3<f32>, n: vec3<f32>) -> ShadowCoord {
    // Field loads, not the whole struct (each load is a per-lane gather on SIMD CPUs).
    let m = shadow_views[vi].clip_from_world;
    // Normal offset: `normal_offset_texels` texels of this view at p (clip.w is the distance
    // along the view axis for perspective views, 1 for cascades).
    let w0 = dot(vec4<f32>(m[0].w, m[1].w, m[2].w, m[3].w), vec4<f32>(p, 1.0));
    let q = p + n * (light.normal_offset_texels * shadow_views[vi].texel_size_m * max(w0, 0.0));
    let clip = m * vec4<f32>(q, 1.0);
    let ndc = clip.xyz / clip.w;
    let covered = clip.w > 0.0 && abs(ndc.x) <= 1.0 && abs(ndc.y) <= 1.0 && ndc.z >= 0.0 && ndc.z <= 1.0;
    let rect = shadow_views[vi].uv_rect;
    let uv = rect.xy + (ndc.xy * vec2<f32>(0.5, -0.5) + 0.5) * rect.zw;
    return ShadowCoord(uv, ndc.z, covered);
}

// Filtered visibility of one view (1 where the view does not hold p).
fn shadow_view_visibility(light: GpuShadowLight, vi: u32, c: ShadowCoord) -> f32 {
    let rect = shadow_views[vi].uv_rect;
    // Taps stay half a texel inside the tile, so a 2×2 footprint never reads a neighbour.
    let texel = shadow_globals.atlas_texel;
    let lo = rect.xy + vec2<f32>(0.5 * texel);
    let hi = rect.xy + rect.zw - vec2<f32>(0.5 * texel);
    // Hard = one tap at the centre of the texel holding uv (a bilinear tap there reads only
    // that texel): PCF with kernel 1 on the snapped coordinate.
    let hard = light.technique == SHADOW_TECHNIQUE_HARD;
    let snapped = (floor(c.uv * shadow_globals.atlas_size) + 0.5) * texel;
    let uv = select(c.uv, snapped, hard);
    let vis = shadow_pcf(uv, c.depth, lo, hi, select(light.kernel, 1u, hard));
    return select(1.0, vis, c.covered);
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
    let light = shadow_lights[light_index];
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
            let far = shadow_views[light.first_view + c].cascade_far_m;
            if depth <= far && shadow_coord(light, light.first_view + c, p, n).covered {
                let blend = shadow_views[light.first_view + c].cascade_blend_start_m;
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
