// Tile light culling: one 16×16 workgroup per tile, one thread per pixel (256 threads).
// 1. each thread loads its pixel's depth; a shared-memory reduction gives the tile's min/max
//    depth (reverse Z: depth 0 = infinitely far = no geometry; such pixels are ignored, and a
//    tile with no geometry culls nothing);
// 2. thread 0 builds the tile frustum in view space: 4 side planes through the eye and the
//    tile's NDC corners, plus near/far distances from the depth bounds, and the frustum's
//    view-space AABB;
// 3. the punctual lights are tested in parallel (thread i tests lights i, i + 256, …): a view-
//    space bounding sphere passes when it is inside all 6 planes (by ≥ −radius) AND touches the
//    AABB. Both tests are conservative, so a light reaching any pixel of the tile is never
//    missed. Survivors are appended to `wg_list` with an atomic counter; beyond TILE_CAPACITY
//    they are dropped (counted, never written).
// Tiled forward includes this with TILE_LISTS (entry point `cs_cull` writes the lists to
// storage); tiled deferred calls `cull_tile` and shades from `wg_list` directly. With
// TRANSPARENT_BOUNDS (lists for the transparent pass) the near bound is the camera's.
// Bindings: group 1 = tile params, view-space light spheres, depth buffer.

#include "tiled.inc.wgsl"

@group(1) @binding(0) var<uniform> tile_params: TileParams;
// View-space (centre, radius) of punctual light `first_punctual + j` at index j.
@group(1) @binding(1) var<storage, read> cull_spheres: array<vec4<f32>>;
@group(1) @binding(2) var depth_texture: texture_depth_2d;

// This thread's depth, then per row of 16 the nearest (max) and farthest (min, > 0) depth.
var<workgroup> wg_depth: array<f32, TILE_THREADS>;
var<workgroup> wg_row_near: array<f32, TILE_SIZE>;
var<workgroup> wg_row_far: array<f32, TILE_SIZE>;
var<workgroup> wg_has_geometry: u32;
var<workgroup> wg_frustum: TileFrustum;
var<workgroup> wg_count: atomic<u32>;
var<workgroup> wg_list: array<u32, TILE_CAPACITY>;

struct TileFrustum {
    // Inward unit normals of the side planes (all pass through the eye).
    sides: array<vec3<f32>, 4>,
    // Distances along the view direction (−z) of the nearest and farthest pixel.
    near: f32,
    far: f32,
    aabb_min: vec3<f32>,
    aabb_max: vec3<f32>,
}

fn unproject(ndc: vec2<f32>, depth: f32) -> vec3<f32> {
    let p = tile_params.view_from_clip * vec4<f32>(ndc, depth, 1.0);
    return p.xyz / p.w;
}

fn pixel_to_ndc(p: vec2<f32>) -> vec2<f32> {
    let size = vec2<f32>(tile_params.size);
    return vec2<f32>(p.x / size.x * 2.0 - 1.0, 1.0 - p.y / size.y * 2.0);
}

// `near_depth` ≥ `far_depth` > 0 (reverse Z).
fn tile_frustum(tile: vec2<u32>, near_depth: f32, far_depth: f32) -> TileFrustum {
    let lo = vec2<f32>(tile * TILE_SIZE);
    let hi = vec2<f32>(min((tile + 1u) * TILE_SIZE, tile_params.size));
    // Corner directions (points on the near plane), counter-clockwise on screen.
    var c: array<vec3<f32>, 4>;
    c[0] = unproject(pixel_to_ndc(vec2<f32>(lo.x, lo.y)), 1.0);
    c[1] = unproject(pixel_to_ndc(vec2<f32>(lo.x, hi.y)), 1.0);
    c[2] = unproject(pixel_to_ndc(vec2<f32>(hi.x, hi.y)), 1.0);
    c[3] = unproject(pixel_to_ndc(vec2<f32>(hi.x, lo.y)), 1.0);
    let centre = c[0] + c[1] + c[2] + c[3];
    var f: TileFrustum;
    f.near = -unproject(vec2<f32>(0.0), near_depth).z;
    f.far = -unproject(vec2<f32>(0.0), far_depth).z;
    f.aabb_min = vec3<f32>(3.0e38);
    f.aabb_max = vec3<f32>(-3.0e38);
    for (var i = 0u; i < 4u; i++) {
        let n = normalize(cross(c[i], c[(i + 1u) % 4u]));
        f.sides[i] = select(-n, n, dot(n, centre) >= 0.0);
        let dir = c[i] / -c[i].z;
        f.aabb_min = min(f.aabb_min, min(dir * f.near, dir * f.far));
        f.aabb_max = max(f.aabb_max, max(dir * f.near, dir * f.far));
    }
    return f;
}

fn sphere_in_frustum(f: TileFrustum, c: vec3<f32>, r: f32) -> bool {
    var inside = -c.z + r >= f.near && -c.z - r <= f.far;
    for (var i = 0u; i < 4u; i++) {
        inside = inside && dot(f.sides[i], c) >= -r;
    }
    let d = max(max(f.aabb_min - c, c - f.aabb_max), vec3<f32>(0.0));
    return inside && dot(d, d) <= r * r;
}

// Culls the punctual lights against this workgroup's tile. Afterwards `wg_list` holds
// `tile_light_count()` light indices and `atomicLoad(&wg_count)` the uncapped count.
// Returns this thread's depth (0 outside the target or without geometry). Call from uniform
// control flow with all 256 threads. The depth bounds are reduced per row (16 threads), then
// by thread 0, which also builds the frustum once for the workgroup (4 barriers).
fn cull_tile(tile: vec2<u32>, pixel: vec2<u32>, local_index: u32) -> f32 {
    var depth = 0.0;
    if all(pixel < tile_params.size) {
        depth = textureLoad(depth_texture, vec2<i32>(pixel), 0);
    }
    wg_depth[local_index] = depth;
    if local_index == 0u {
        atomicStore(&wg_count, 0u);
    }
    workgroupBarrier();
    if local_index < TILE_SIZE {
        var near = 0.0;
        var far = 2.0;
        for (var x = 0u; x < TILE_SIZE; x++) {
            let d = wg_depth[local_index * TILE_SIZE + x];
            near = max(near, d);
            far = select(far, min(far, d), d > 0.0);
        }
        wg_row_near[local_index] = near;
        wg_row_far[local_index] = far;
    }
    workgroupBarrier();
    if local_index == 0u {
        var near = 0.0;
        var far = 2.0;
        for (var y = 0u; y < TILE_SIZE; y++) {
            near = max(near, wg_row_near[y]);
            far = min(far, wg_row_far[y]);
        }
#if TRANSPARENT_BOUNDS
        // Lists for the transparent pass: its surfaces lie anywhere in front of the opaque
        // depth, so the tile's range runs from the camera's near plane (depth 1) to the
        // farthest opaque pixel, or 10⁷ near-plane distances away where the tile has none.
        wg_has_geometry = 1u;
        wg_frustum = tile_frustum(tile, 1.0, select(1e-7, far, near > 0.0));
#else
        wg_has_geometry = select(0u, 1u, near > 0.0);
        if near > 0.0 {
            wg_frustum = tile_frustum(tile, near, far);
        }
#endif
    }
    workgroupBarrier();
    let n = tile_params.light_count - tile_params.first_punctual;
    if wg_has_geometry != 0u && local_index < n {
        let f = wg_frustum;
        for (var j = local_index; j < n; j += TILE_THREADS) {
            let s = cull_spheres[j];
            if sphere_in_frustum(f, s.xyz, s.w) {
                let slot = atomicAdd(&wg_count, 1u);
                if slot < TILE_CAPACITY {
                    wg_list[slot] = tile_params.first_punctual + j;
                }
            }
        }
    }
    workgroupBarrier();
    return depth;
}

fn tile_light_count() -> u32 {
    return min(atomicLoad(&wg_count), TILE_CAPACITY);
}

#if TILE_LISTS
// Per tile t: tile_counts[t] lights at tile_lists[t * TILE_CAPACITY ..].
@group(2) @binding(0) var<storage, read_write> tile_counts: array<u32>;
@group(2) @binding(1) var<storage, read_write> tile_lists: array<u32>;
// (tile, light) pairs dropped because a list was full, summed over the frame.
@group(2) @binding(2) var<storage, read_write> tile_overflow: atomic<u32>;

@compute @workgroup_size(16, 16, 1)
fn cs_cull(
    @builtin(workgroup_id) group: vec3<u32>,
    @builtin(local_invocation_id) local: vec3<u32>,
    @builtin(local_invocation_index) local_index: u32,
) {
    let tile = group.xy;
    cull_tile(tile, tile * TILE_SIZE + local.xy, local_index);
    let raw = atomicLoad(&wg_count);
    let n = min(raw, TILE_CAPACITY);
    let t = tile.y * tile_params.tiles.x + tile.x;
    for (var j = local_index; j < n; j += TILE_THREADS) {
        tile_lists[t * TILE_CAPACITY + j] = wg_list[j];
    }
    if local_index == 0u {
        tile_counts[t] = n;
        if raw > n {
            atomicAdd(&tile_overflow, raw - n);
        }
    }
}
#endif
