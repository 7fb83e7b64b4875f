// Tiled forward shading: after the depth pre-pass and tile culling, each fragment loops over
// the directional lights and over its 8×8 list tile's light list only.
// Permutations as forward.wgsl (light kinds present, BASE_COLOR_TEXTURE, SHADOWS, TRANSPARENT:
// the transparent pass, reading lists culled from the camera's near plane).
// Bindings: group 0 frame, group 1 material texture, group 2 tile params + lists, group 3
// shadows (SHADOWS only).

#import antumbra::mesh::{VertexIn, VertexOut, exposed, mesh_vertex, surface_point}
#ifdef SHADOWS
#import antumbra::shadow::{shadow_at_pixel, shadow_receives}
#endif
#import antumbra::light_loop::{shade_light_index, unlit_radiance}
#import antumbra::opacity::{opacity}
#import antumbra::heat::{heat}
#import antumbra::tiled::{LIST_TILE_SIZE, TileParams}

@group(2) @binding(0) var<uniform> tile_params: TileParams;
@group(2) @binding(1) var<storage, read> tile_counts: array<u32>;
@group(2) @binding(2) var<storage, read> tile_lists: array<u32>;
#ifdef COUNT_EVALS
// Benchmarks: (fragment, punctual light) evaluations (stages::EvalCounter).
@group(2) @binding(3) var<storage, read_write> eval_count: atomic<u32>;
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
    for (var i = 0u; i < tile_params.first_punctual; i++) {
        color += shade_light_index(i, sp, receives);
    }
    let tile = vec2<u32>(in.clip.xy) / LIST_TILE_SIZE;
    let t = tile.y * tile_params.list_tiles.x + tile.x;
    let n = tile_counts[t];
#ifdef COUNT_EVALS
    atomicAdd(&eval_count, n);
#endif
#ifdef DEBUG_HEATMAP
    // DebugView::TileLightCount: the tile's list length instead of the shading.
    return vec4<f32>(heat(n), 1.0);
#else
    for (var j = 0u; j < n; j++) {
        color += shade_light_index(tile_lists[t * tile_params.list_capacity + j], sp, receives);
    }
#ifdef TRANSPARENT
    return vec4<f32>(exposed(color).rgb, alpha);
#else
    return exposed(color);
#endif
#endif
}

@vertex
fn vs_main(in: VertexIn) -> VertexOut {
    return mesh_vertex(in);
}
