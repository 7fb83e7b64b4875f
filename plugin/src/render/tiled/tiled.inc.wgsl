#define_import_path antumbra::tiled

// Types and helpers shared by the tiled modes (no bindings: safe to include anywhere).
// Must match plugin/src/render/tiled/cull.rs (TILE_SIZE, TILE_CAPACITY, GpuTileParams).

const TILE_SIZE: u32 = 16u;
// Edge of a light-list tile, pixels: each 16×16 cull tile holds 2×2 of them.
const LIST_TILE_SIZE: u32 = 8u;
const SUBTILES: u32 = 4u;
// Light indices one tile's list holds; further lights are dropped and counted as overflow.
const TILE_CAPACITY: u32 = 256u;
// Threads per tile workgroup (16 × 16, one per pixel).
const TILE_THREADS: u32 = 256u;

struct TileParams {
    view_from_world: mat4x4<f32>,
    view_from_clip: mat4x4<f32>,
    // Target size in pixels.
    size: vec2<u32>,
    // Tile grid size (ceil(size / 16)).
    tiles: vec2<u32>,
    // Lights [0, first_punctual) are directional: every pixel loops over them, no list.
    first_punctual: u32,
    light_count: u32,
    // Light-list tile grid (2 × tiles: 8×8-pixel lists).
    list_tiles: vec2<u32>,
    // Slots per list (TILE_CAPACITY, fewer on very large targets: cull.rs list_capacity).
    list_capacity: u32,
}

// Octahedral unit-vector encoding into [-1, 1]² (G-buffer normals).
fn oct_wrap(v: vec2<f32>) -> vec2<f32> {
    return (1.0 - abs(v.yx)) * select(vec2<f32>(-1.0), vec2<f32>(1.0), v >= vec2<f32>(0.0));
}

fn oct_encode(n: vec3<f32>) -> vec2<f32> {
    let p = n.xy / (abs(n.x) + abs(n.y) + abs(n.z));
    return select(oct_wrap(p), p, n.z >= 0.0);
}

fn oct_decode(e: vec2<f32>) -> vec3<f32> {
    var n = vec3<f32>(e, 1.0 - abs(e.x) - abs(e.y));
    let t = max(-n.z, 0.0);
    n.x += select(t, -t, n.x >= 0.0);
    n.y += select(t, -t, n.y >= 0.0);
    return normalize(n);
}
