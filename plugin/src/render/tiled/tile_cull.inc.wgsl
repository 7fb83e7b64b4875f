#define_import_path antumbra::tile_cull
#import antumbra::tiled::{LIST_TILE_SIZE, SUBTILES, TILE_CAPACITY, TILE_SIZE, TILE_THREADS, TileParams}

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


@group(1) @binding(0) var<uniform> tile_params: TileParams;
// View-space (centre, radius) of punctual light `first_punctual + j` at index j.
@group(1) @binding(1) var<storage, read> cull_spheres: array<vec4<f32>>;
#ifdef MSAA_DEPTH
@group(1) @binding(2) var depth_texture: texture_depth_multisampled_2d;
#else
@group(1) @binding(2) var depth_texture: texture_depth_2d;
#endif

// Per thread the nearest (max) and farthest (min, > 0; 2 = none) depth of its pixel.
var<workgroup> wg_near: array<f32, TILE_THREADS>;
var<workgroup> wg_far: array<f32, TILE_THREADS>;
// Index SUBTILES: the whole tile; 0–3: the list tiles (x fastest).
var<workgroup> wg_has_geometry: array<u32, 5>;
var<workgroup> wg_frustum: array<TileFrustum, 5>;
var<workgroup> wg_count: atomic<u32>;
var<workgroup> wg_list: array<u32, TILE_CAPACITY>;
var<workgroup> wg_sub_count: array<atomic<u32>, SUBTILES>;
var<workgroup> wg_sub_list: array<array<u32, TILE_CAPACITY>, SUBTILES>;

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

// The frustum over pixels [lo, hi); `near_depth` ≥ `far_depth` > 0 (reverse Z).
fn tile_frustum(lo_px: vec2<u32>, hi_px: vec2<u32>, near_depth: f32, far_depth: f32) -> TileFrustum {
    let lo = vec2<f32>(lo_px);
    let hi = vec2<f32>(min(hi_px, tile_params.size));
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

// Builds frustum `slot` over pixels [lo, hi) from its depth bounds (far = 2: no geometry).
fn build_frustum(slot: u32, lo: vec2<u32>, hi: vec2<u32>, near: f32, far: f32) {
#ifdef TRANSPARENT_BOUNDS
    // Lists for the transparent pass: its surfaces lie anywhere in front of the opaque
    // depth, so the range runs from the camera's near plane (depth 1) to the farthest
    // opaque pixel, or 10⁷ near-plane distances away where the tile has none.
    wg_has_geometry[slot] = 1u;
    wg_frustum[slot] = tile_frustum(lo, hi, 1.0, select(1e-7, far, near > 0.0));
#else
    wg_has_geometry[slot] = select(0u, 1u, near > 0.0);
    if near > 0.0 {
        wg_frustum[slot] = tile_frustum(lo, hi, near, far);
    }
#endif
}

// Culls the punctual lights against this workgroup's tile and its four list tiles.
// Afterwards `wg_sub_list[s]` holds `sub_light_count(s)` light indices, and
// `atomicLoad(&wg_count)` is the uncapped level-1 count (overflow beyond TILE_CAPACITY).
// Returns this thread's depth (0 outside the target or without geometry; with MSAA_DEPTH the
// nearest sample). Call from uniform control flow with all 256 threads (4 barriers, as the
// one-level cull had).
fn cull_tile(tile: vec2<u32>, pixel: vec2<u32>, local_index: u32) -> f32 {
    var near = 0.0;
    var far = 2.0;
    if all(pixel < tile_params.size) {
#ifdef MSAA_DEPTH
        for (var s = 0u; s < textureNumSamples(depth_texture); s++) {
            let d = textureLoad(depth_texture, vec2<i32>(pixel), i32(s));
            near = max(near, d);
            far = select(far, min(far, d), d > 0.0);
        }
#else
        near = textureLoad(depth_texture, vec2<i32>(pixel), 0);
        far = select(2.0, near, near > 0.0);
#endif
    }
    wg_near[local_index] = near;
    wg_far[local_index] = far;
    if local_index < SUBTILES {
        atomicStore(&wg_sub_count[local_index], 0u);
    }
    if local_index == 0u {
        atomicStore(&wg_count, 0u);
    }
    workgroupBarrier();
    let origin = tile * TILE_SIZE;
    if local_index < SUBTILES {
        // List tile (sx, sy): its 8×8 pixels, read directly (one barrier fewer than a
        // two-step reduction: barriers dominate a small cull's cost on lavapipe).
        let sub = vec2<u32>(local_index % 2u, local_index / 2u);
        var n = 0.0;
        var f = 2.0;
        for (var y = sub.y * LIST_TILE_SIZE; y < (sub.y + 1u) * LIST_TILE_SIZE; y++) {
            for (var x = sub.x * LIST_TILE_SIZE; x < (sub.x + 1u) * LIST_TILE_SIZE; x++) {
                n = max(n, wg_near[y * TILE_SIZE + x]);
                f = min(f, wg_far[y * TILE_SIZE + x]);
            }
        }
        let lo = origin + sub * LIST_TILE_SIZE;
        build_frustum(local_index, lo, lo + LIST_TILE_SIZE, n, f);
    } else if local_index == SUBTILES {
        var n = 0.0;
        var f = 2.0;
        for (var i = 0u; i < TILE_THREADS; i++) {
            n = max(n, wg_near[i]);
            f = min(f, wg_far[i]);
        }
        build_frustum(SUBTILES, origin, origin + TILE_SIZE, n, f);
    }
    workgroupBarrier();
    let n = tile_params.light_count - tile_params.first_punctual;
    if wg_has_geometry[SUBTILES] != 0u && local_index < n {
        let f = wg_frustum[SUBTILES];
        for (var j = local_index; j < n; j += TILE_THREADS) {
            let s = cull_spheres[j];
            if sphere_in_frustum(f, s.xyz, s.w) {
                let slot = atomicAdd(&wg_count, 1u);
                if slot < TILE_CAPACITY {
                    wg_list[slot] = j;
                }
            }
        }
    }
    workgroupBarrier();
    // Level 2: 64 threads per list tile over level 1's survivors.
    let sub = local_index / 64u;
    let m = min(atomicLoad(&wg_count), TILE_CAPACITY);
    if wg_has_geometry[sub] != 0u {
        let f = wg_frustum[sub];
        for (var k = local_index % 64u; k < m; k += 64u) {
            let j = wg_list[k];
            let s = cull_spheres[j];
            if sphere_in_frustum(f, s.xyz, s.w) {
                let slot = atomicAdd(&wg_sub_count[sub], 1u);
                wg_sub_list[sub][slot] = tile_params.first_punctual + j;
            }
        }
    }
    workgroupBarrier();
    return near;
}

// Lights in list tile `sub`'s list (≤ TILE_CAPACITY: level 1 kept at most that many).
fn sub_light_count(sub: u32) -> u32 {
    return atomicLoad(&wg_sub_count[sub]);
}

// The list tile (0–3) of a pixel at `local` within its 16×16 tile.
fn sub_of(local: vec2<u32>) -> u32 {
    return (local.y / LIST_TILE_SIZE) * 2u + local.x / LIST_TILE_SIZE;
}
