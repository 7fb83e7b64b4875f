// Clustered forward shading with z-binned light lists (zbin.rs): each fragment finds its
// 16×16-pixel screen tile and its exponential depth bin, and loops over the directional lights
// plus the lights whose bit is set in the tile's words between the bin's first and last
// (depth-sorted) light.
// Permutations: the forward ones (LIGHT_* / AMBIENT / BASE_COLOR_TEXTURE) plus PUNCTUAL (point or
// spot lights present; without it no list is read), SHADOWS (bind group 3: each light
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
    // Screen tiles x, y, depth bins; w: number of directional lights (they lead the light list).
    grid: vec4<u32>,
    // bins / ln(far / start), and ln(near / start) · bin_scale (start: where bin 0 begins).
    slice_scale: f32,
    slice_bias: f32,
    // 1 / (tile width, height) in pixels.
    inv_tile_px: vec2<f32>,
}

@group(2) @binding(0) var<uniform> cluster_params: ClusterParams;
// Per depth bin: first and last sorted position of the lights touching it (x > y: none).
@group(2) @binding(1) var<storage, read> zbin_ranges: array<vec2<u32>>;
// Per (word w, tile t) at w · tiles + t: bit b set when sorted light 32w + b touches tile t.
@group(2) @binding(2) var<storage, read> tile_light_bits: array<u32>;
#ifdef COUNT_EVALS
// Benchmarks: (fragment, punctual light) evaluations (stages::EvalCounter).
@group(2) @binding(3) var<storage, read_write> eval_count: atomic<u32>;
#endif
// Sorted position → index into the frame's light list.
@group(2) @binding(4) var<storage, read> zbin_light_order: array<u32>;

// The screen tile of a fragment (`frag` = @builtin(position)); mirrors assign.rs.
fn cluster_tile(frag: vec4<f32>) -> u32 {
    let g = cluster_params.grid;
    let x = min(u32(frag.x * cluster_params.inv_tile_px.x), g.x - 1u);
    let y = min(u32(frag.y * cluster_params.inv_tile_px.y), g.y - 1u);
    return y * g.x + x;
}

// The depth bin's light range of a fragment; mirrors zbin.rs (`slice_of`).
fn cluster_range(frag: vec4<f32>) -> vec2<u32> {
    let g = cluster_params.grid;
    // Infinite reverse Z: depth = near / view depth, so ln(view depth / start)
    // = −ln(depth) + ln(near / start).
    let s = floor(-log(max(frag.z, 1e-30)) * cluster_params.slice_scale + cluster_params.slice_bias);
    return zbin_ranges[u32(clamp(s, 0.0, f32(g.z - 1u)))];
}

// Word `w` of `tile`, its bits outside the sorted range `range` cleared.
fn tile_word(tile: u32, range: vec2<u32>, w: u32) -> u32 {
    let lo = select(0u, range.x & 31u, w == range.x >> 5u);
    let hi = select(31u, range.y & 31u, w == range.y >> 5u);
    let g = cluster_params.grid;
    let mask = (0xffffffffu << lo) & (0xffffffffu >> (31u - hi));
    return tile_light_bits[w * g.x * g.y + tile] & mask;
}

#ifdef PUNCTUAL
// The number of lights a fragment of `tile` with bin range `range` shades (counting, heat map).
fn cluster_count(tile: u32, range: vec2<u32>) -> u32 {
    var n = 0u;
    if range.x <= range.y {
        for (var w = range.x >> 5u; w <= range.y >> 5u; w++) {
            n += countOneBits(tile_word(tile, range, w));
        }
    }
    return n;
}
#endif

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
    let tile = cluster_tile(in.clip);
    let range = cluster_range(in.clip);
#ifdef COUNT_EVALS
    atomicAdd(&eval_count, cluster_count(tile, range));
#endif
#ifdef DEBUG_HEATMAP
    // DebugView::ClusterLightCount: the fragment's light count instead of the shading.
    return vec4<f32>(heat(cluster_count(tile, range)), 1.0);
#endif
    if range.x <= range.y {
        for (var w = range.x >> 5u; w <= range.y >> 5u; w++) {
            var bits = tile_word(tile, range, w);
            while bits != 0u {
                let b = firstTrailingBit(bits);
                bits &= bits - 1u;
#ifdef SHADOW_DEFER
                color += shade_light_or_defer(zbin_light_order[w * 32u + b], sp, receives, &deferred);
#else
                color += shade_light_index(zbin_light_order[w * 32u + b], sp, receives);
#endif
            }
        }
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
