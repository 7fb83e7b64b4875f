// Tile light culling, two levels: one 16×16 workgroup per cull tile, one thread per pixel
// (256 threads), producing one light list per 8×8 list tile (2×2 per workgroup).
// 1. each thread loads its pixel's depth (with MSAA_DEPTH: the nearest and farthest of its
//    samples); threads 0–3 reduce the depth bounds of the four 8×8 list tiles and thread 4
//    those of the whole tile from shared memory (reverse Z: depth 0 = infinitely far = no geometry; such pixels are
//    ignored, and a tile without geometry culls nothing);
// 2. threads 0–4 build the view-space frusta of the four list tiles and of the whole tile:
//    4 side planes through the eye and the tile's NDC corners, near/far distances from the
//    depth bounds, and the frustum's view-space AABB;
// 3. level 1: the punctual lights are tested in parallel against the whole tile (thread i
//    tests lights i, i + 256, …): a view-space bounding sphere passes when it is inside all 6
//    planes (by ≥ −radius) AND touches the AABB; survivors go to `wg_list` (beyond
//    TILE_CAPACITY they are dropped, counted, never written);
// 4. level 2: the survivors are tested the same way against each list tile's own frustum
//    (64 threads per list tile) into `wg_sub_list`. Smaller tiles with their own depth
//    bounds shade fewer lights that reach no pixel (see mod.rs for the measured
//    evaluations per pair); the second level only sees level 1's survivors, so it costs a
//    small fraction of level 1 at large N. Both tests are conservative, so a light reaching
//    any pixel of a list tile is never missed.
// Tiled forward includes this with TILE_LISTS (entry point `cs_cull` writes the lists to
// storage); tiled deferred calls `cull_tile` and shades from `wg_sub_list` directly. With
// TRANSPARENT_BOUNDS (lists for the transparent pass) the near bound is the camera's.
// Bindings: group 1 = tile params, view-space light spheres, depth buffer (multisampled with
// MSAA_DEPTH).

#import antumbra::tiled::{TILE_CAPACITY, TILE_SIZE}
#import antumbra::tile_cull::{cull_tile, sub_light_count, tile_params, wg_count, wg_sub_list}

#ifdef TILE_LISTS
// Per list tile t: tile_counts[t] lights at tile_lists[t * tile_params.list_capacity ..].
@group(2) @binding(0) var<storage, read_write> tile_counts: array<u32>;
@group(2) @binding(1) var<storage, read_write> tile_lists: array<u32>;
// (tile, light) pairs dropped because a tile's level-1 list was full, summed over the frame.
@group(2) @binding(2) var<storage, read_write> tile_overflow: atomic<u32>;

@compute @workgroup_size(16, 16, 1)
fn cs_cull(
    @builtin(workgroup_id) group: vec3<u32>,
    @builtin(local_invocation_id) local: vec3<u32>,
    @builtin(local_invocation_index) local_index: u32,
) {
    let tile = group.xy;
    cull_tile(tile, tile * TILE_SIZE + local.xy, local_index);
    // 64 threads write each list tile's list.
    let sub = local_index / 64u;
    let at = tile * 2u + vec2<u32>(sub % 2u, sub / 2u);
    let t = at.y * tile_params.list_tiles.x + at.x;
    let cap = tile_params.list_capacity;
    let listed = sub_light_count(sub);
    let n = min(listed, cap);
    for (var j = local_index % 64u; j < n; j += 64u) {
        tile_lists[t * cap + j] = wg_sub_list[sub][j];
    }
    if local_index % 64u == 0u {
        tile_counts[t] = n;
        // A list shorter than TILE_CAPACITY (very large targets) drops the rest too.
        if listed > n {
            atomicAdd(&tile_overflow, listed - n);
        }
    }
    let raw = atomicLoad(&wg_count);
    if local_index == 0u && raw > TILE_CAPACITY {
        atomicAdd(&tile_overflow, raw - TILE_CAPACITY);
    }
}
#endif
