// Tiled deferred lighting: ONE compute pass. Each 16×16 workgroup culls the punctual lights
// against its tile and its four 8×8 list tiles (tile_cull.wgsl), then every thread shades its
// pixel from the G-buffer (position reconstructed from depth) with the directional lights and
// its list tile's list from workgroup memory, adds the unlit radiance the G-buffer pass left in the HDR target, and
// writes the total to `lit_output` (copied to the HDR target afterwards).
// Permutations: light kinds present, SHADOWS. Bindings: group 0 = view + lights (this mode's
// compute-visible copies), group 1 = culling inputs, group 2 = G-buffer, output, overflow,
// group 3 = shadows (SHADOWS only: each light times its visibility where the G-buffer's
// receives bit is set).

#import antumbra::frame::{view}
#import antumbra::brdf::{SurfaceParams, clamp_hdr}
#import antumbra::mesh::{SurfacePoint}
#ifdef SHADOWS
#import antumbra::shadow::{shadow_at_pixel}
#endif
#import antumbra::light_loop::{shade_light_index}
#import antumbra::heat::{heat}
#import antumbra::receives::{gbuffer_receives, gbuffer_unpack}
#import antumbra::tiled::{TILE_CAPACITY, TILE_SIZE, oct_decode}
#import antumbra::tile_cull::{cull_tile, sub_light_count, sub_of, tile_params, wg_count, wg_sub_list}

@group(2) @binding(0) var gbuffer_base: texture_2d<f32>;
@group(2) @binding(1) var gbuffer_normal: texture_2d<f32>;
@group(2) @binding(2) var unlit_texture: texture_2d<f32>;
@group(2) @binding(3) var lit_output: texture_storage_2d<rgba16float, write>;
@group(2) @binding(4) var<storage, read_write> tile_overflow: atomic<u32>;
#ifdef COUNT_EVALS
// Benchmarks: (pixel, punctual light) evaluations (stages::EvalCounter).
@group(2) @binding(5) var<storage, read_write> eval_count: atomic<u32>;
#endif

fn gbuffer_surface(pixel: vec2<u32>, depth: f32) -> SurfacePoint {
    let uv = (vec2<f32>(pixel) + 0.5) * view.viewport.zw;
    let clip = vec4<f32>(uv.x * 2.0 - 1.0, 1.0 - uv.y * 2.0, depth, 1.0);
    let world = view.world_from_clip * clip;
    let p = world.xyz / world.w;
    let base = textureLoad(gbuffer_base, pixel, 0);
    let nrr = textureLoad(gbuffer_normal, pixel, 0);
    let s = SurfaceParams(base.rgb, base.a, nrr.z, gbuffer_unpack(nrr.w));
    let v = normalize(view.camera_position - p);
    return SurfacePoint(s, oct_decode(nrr.xy), v, p, vec3<f32>(0.0));
}

@compute @workgroup_size(16, 16, 1)
fn cs_shade(
    @builtin(workgroup_id) group: vec3<u32>,
    @builtin(local_invocation_id) local: vec3<u32>,
    @builtin(local_invocation_index) local_index: u32,
) {
    let tile = group.xy;
    let pixel = tile * TILE_SIZE + local.xy;
    let depth = cull_tile(tile, pixel, local_index);
    let raw = atomicLoad(&wg_count);
    if local_index == 0u && raw > TILE_CAPACITY {
        atomicAdd(&tile_overflow, raw - TILE_CAPACITY);
    }
    // This pixel's 8×8 list tile.
    let sub = sub_of(local.xy);
    let n = sub_light_count(sub);
    if any(pixel >= tile_params.size) {
        return;
    }
#ifdef DEBUG_HEATMAP
    // DebugView::TileLightCount: the tile's list length instead of the shading.
    textureStore(lit_output, pixel, vec4<f32>(heat(n), 1.0));
    return;
#endif
    var out = textureLoad(unlit_texture, pixel, 0);
    // List tiles no light reaches (uniform over 64 threads) skip the G-buffer reads.
    if depth > 0.0 && (n > 0u || tile_params.first_punctual > 0u) {
#ifdef COUNT_EVALS
        atomicAdd(&eval_count, n);
#endif
        let sp = gbuffer_surface(pixel, depth);
        let receives = gbuffer_receives(textureLoad(gbuffer_normal, pixel, 0).w);
#ifdef SHADOWS
        shadow_at_pixel(pixel);
#endif
        var c = vec3<f32>(0.0);
        for (var i = 0u; i < tile_params.first_punctual; i++) {
            c += shade_light_index(i, sp, receives);
        }
        for (var j = 0u; j < n; j++) {
            c += shade_light_index(wg_sub_list[sub][j], sp, receives);
        }
        out = vec4<f32>(clamp_hdr(out.rgb + c * view.exposure), 1.0);
    }
    textureStore(lit_output, pixel, out);
}
