// Clustered forward shading: each fragment finds its froxel (16×16-pixel screen tiles × 96
// exponential depth slices) and loops over the directional lights plus that cluster's point/spot lights.
// Permutations: the forward ones (LIGHT_* / AMBIENT / BASE_COLOR_TEXTURE) plus PUNCTUAL (point or
// spot lights present; without it no cluster list is read), SHADOWS (bind group 3: each light
// times its shadow visibility on draws that receive shadows), TRANSPARENT (the transparent
// pass: alpha out, blended over the opaque frame), SHADOW_DEFER (with SHADOWS, opaque pass: the
// shadowed lights' lookups run in a second loop over only the lights that light the pixel, as
// Forward's; light_loop.inc.wgsl), COUNT_EVALS (benchmarks: counts the punctual-light
// evaluations).

#import antumbra::mesh::{VertexIn, VertexOut, exposed, mesh_vertex, surface_point}
#ifdef SHADOWS
#import antumbra::shadow::{shadow_at_pixel, shadow_receives}
#endif
#import antumbra::light_loop::{shade_deferred_lights, shade_light_index, shade_light_or_defer, unlit_radiance}
#import antumbra::opacity::{opacity}
#import antumbra::heat::{heat}

// Mirrors `GpuClusterParams` in clustered/mod.rs.
struct ClusterParams {
    // Grid size x, y, slices; w: number of directional lights (they lead the light list).
    grid: vec4<u32>,
    // slices / ln(far / start), and ln(near / start) · slice_scale (start: where slice 0 begins).
    slice_scale: f32,
    slice_bias: f32,
    // 1 / (tile width, height) in pixels.
    inv_tile_px: vec2<f32>,
}

@group(2) @binding(0) var<uniform> cluster_params: ClusterParams;
// Per cluster: offset into cluster_light_indices, count.
@group(2) @binding(1) var<storage, read> cluster_lists: array<vec2<u32>>;
@group(2) @binding(2) var<storage, read> cluster_light_indices: array<u32>;
#ifdef COUNT_EVALS
// Benchmarks: (fragment, punctual light) evaluations (stages::EvalCounter).
@group(2) @binding(3) var<storage, read_write> eval_count: atomic<u32>;
#endif

// The cluster of a fragment (`frag` = @builtin(position)); mirrors assign.rs.
fn cluster_index(frag: vec4<f32>) -> u32 {
    let g = cluster_params.grid;
    let x = min(u32(frag.x * cluster_params.inv_tile_px.x), g.x - 1u);
    let y = min(u32(frag.y * cluster_params.inv_tile_px.y), g.y - 1u);
    // Infinite reverse Z: depth = near / view depth, so ln(view depth / start)
    // = −ln(depth) + ln(near / start).
    let s = floor(-log(max(frag.z, 1e-30)) * cluster_params.slice_scale + cluster_params.slice_bias);
    let z = u32(clamp(s, 0.0, f32(g.z - 1u)));
    return (z * g.y + y) * g.x + x;
}

#ifdef FORCE_EARLY_DEPTH
@early_depth_test(force)
#endif
@fragment
fn fs_main(in: VertexOut) -> @location(0) vec4<f32> {
#ifdef TRANSPARENT
    let alpha = opacity(in);
#endif
    let sp = surface_point(in);
    var color = unlit_radiance(sp);
#ifdef SHADOWS
    let receives = shadow_receives(in.draw);
#ifndef TRANSPARENT
    // Screen-mask lights read this pixel (the transparent pass leaves them lit).
    shadow_at_pixel(vec2<u32>(in.clip.xy));
#endif
#else
    let receives = false;
#endif
#ifdef SHADOW_DEFER
    // Bit i: FrameLights entry i is shadowed and lights this pixel (every shadowed light is
    // an entry below 32 when the renderer picks SHADOW_DEFER). Without it llvmpipe runs every
    // listed shadowed light's whole lookup at every pixel of the cluster, in its cone or not.
    var deferred = 0u;
#endif
#ifdef LIGHT_DIRECTIONAL
    for (var i = 0u; i < cluster_params.grid.w; i++) {
#ifdef SHADOW_DEFER
        color += shade_light_or_defer(i, sp, receives, &deferred);
#else
        color += shade_light_index(i, sp, receives);
#endif
    }
#endif
#ifdef DEBUG_HEATMAP
#ifndef PUNCTUAL
    return vec4<f32>(heat(0u), 1.0);
#endif
#endif
#ifdef PUNCTUAL
    let list = cluster_lists[cluster_index(in.clip)];
#ifdef COUNT_EVALS
    atomicAdd(&eval_count, list.y);
#endif
#ifdef DEBUG_HEATMAP
    // DebugView::ClusterLightCount: the cluster's list length instead of the shading.
    return vec4<f32>(heat(list.y), 1.0);
#endif
    for (var k = 0u; k < list.y; k++) {
#ifdef SHADOW_DEFER
        color += shade_light_or_defer(cluster_light_indices[list.x + k], sp, receives, &deferred);
#else
        color += shade_light_index(cluster_light_indices[list.x + k], sp, receives);
#endif
    }
#endif
#ifdef SHADOW_DEFER
    color += shade_deferred_lights(sp, deferred);
#endif
#ifdef TRANSPARENT
    return vec4<f32>(exposed(color).rgb, alpha);
#else
    return exposed(color);
#endif
}

@vertex
fn vs_main(in: VertexIn) -> VertexOut {
    return mesh_vertex(in);
}
