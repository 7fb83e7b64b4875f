// Shadow-volume extrusion (compute; WGSL has no geometry shaders). Self-contained: no
// #include, no #if. One dispatch per frame: `jobs` holds one `VolumeJob` per (caster, light,
// part) — workgroup row `workgroup_id.y` runs job y, its threads striding over the job's
// items (edges or triangles), so one dispatch serves meshes of any size.
//
// Consumes every used caster mesh's welded data concatenated (positions, triangles, edges
// with both faces, all mesh-local indices; built at first use by `volume/edges.rs`; the job's
// `base` says where its mesh starts), its rebased world matrix, the camera-relative light and
// the frame's rebased clip_from_world. Produces clip-space triangles (vec4, w = 0 for points at
// infinity) appended to `out_vertices` at `info.z + atomicAdd(args[4·info.y])`, the vertex
// count of the region's `draw_indirect` arguments.
//
// Volumes are built from the triangles facing AWAY from the light (dot(n, to_light) <= 0):
// near cap = those triangles reversed (outward toward the light), dark cap = the same
// triangles pushed to infinity, sides = the silhouette edges (one face each way) swept to
// infinity. Every face is oriented outward (CCW seen from outside), so a front face enters
// the volume. Using the back-facing set makes a light inside a closed caster correct (all
// faces face away: the volume is everything outside the caster). The facing test is the one
// function `faces_light` on a triangle's stored vertex order, in both entry points, so caps
// and sides always agree and the volume is closed.

struct VolumeJob {
    clip_from_world: mat4x4<f32>,
    world_from_local: mat4x4<f32>,
    // xyz: position (w = 1: point, spot) or direction of travel (w = 0: directional),
    // camera-relative.
    light: vec4<f32>,
    // x: items (edges or triangles), y: region (args slot), z: region's first vertex,
    // w: flags (1: caps, 2: open mesh, every triangle its own volume, 4: edge job).
    info: vec4<u32>,
    // x: the mesh's first position, y: first triangle, z: first edge (in the shared lists).
    base: vec4<u32>,
}

@group(0) @binding(0) var<storage, read> jobs: array<VolumeJob>;
@group(0) @binding(1) var<storage, read> positions: array<vec4<f32>>;
@group(0) @binding(2) var<storage, read> triangles: array<vec4<u32>>;
@group(0) @binding(3) var<storage, read> edges: array<vec4<u32>>;
@group(0) @binding(4) var<storage, read_write> out_vertices: array<vec4<f32>>;
@group(0) @binding(5) var<storage, read_write> args: array<atomic<u32>>;

const FLAG_CAPS: u32 = 1u;
const FLAG_OPEN: u32 = 2u;
const FLAG_EDGES: u32 = 4u;
const WORKGROUP: u32 = 64u;

// This invocation's job (every helper reads it).
var<private> job: VolumeJob;

fn world(i: u32) -> vec3<f32> {
    return (job.world_from_local * vec4<f32>(positions[job.base.x + i].xyz, 1.0)).xyz;
}

fn to_light(p: vec3<f32>) -> vec3<f32> {
    if job.light.w == 0.0 {
        return -job.light.xyz;
    }
    return job.light.xyz - p;
}

fn faces_light(a: vec3<f32>, b: vec3<f32>, c: vec3<f32>) -> bool {
    return dot(cross(b - a, c - a), to_light(a)) > 0.0;
}

fn clip(p: vec3<f32>) -> vec4<f32> {
    return job.clip_from_world * vec4<f32>(p, 1.0);
}

// The point at infinity on the ray from the light through p.
fn clip_inf(p: vec3<f32>) -> vec4<f32> {
    return job.clip_from_world * vec4<f32>(-to_light(p), 0.0);
}

fn reserve(n: u32) -> u32 {
    return job.info.z + atomicAdd(&args[job.info.y * 4u], n);
}

// The side of edge a → b of a back-facing triangle: (a, b, b∞), (a, b∞, a∞).
fn side(base: u32, a: vec3<f32>, b: vec3<f32>) {
    let ai = clip_inf(a);
    let bi = clip_inf(b);
    out_vertices[base] = clip(a);
    out_vertices[base + 1u] = clip(b);
    out_vertices[base + 2u] = bi;
    out_vertices[base + 3u] = clip(a);
    out_vertices[base + 4u] = bi;
    out_vertices[base + 5u] = ai;
}

fn back_facing(f: u32) -> bool {
    let t = triangles[job.base.y + f];
    return !faces_light(world(t.x), world(t.y), world(t.z));
}

// Closed meshes: per edge, a side where exactly one face faces the light.
fn edge(i: u32) {
    let e = edges[job.base.z + i];
    let back0 = back_facing(e.z);
    let back1 = back_facing(e.w);
    if back0 == back1 {
        return;
    }
    // The back-facing face traverses a → b (face 0 traverses e.x → e.y).
    var a = world(e.x);
    var b = world(e.y);
    if back1 {
        a = world(e.y);
        b = world(e.x);
    }
    side(reserve(6u), a, b);
}

// Per triangle: the caps of a closed mesh's back-facing triangles (z-fail), or an open
// mesh's per-triangle volume (oriented back-facing; sides always, caps for z-fail).
fn tri(i: u32) {
    let t = triangles[job.base.y + i];
    let a = world(t.x);
    var b = world(t.y);
    var c = world(t.z);
    let open = (job.info.w & FLAG_OPEN) != 0u;
    let caps = (job.info.w & FLAG_CAPS) != 0u;
    if faces_light(a, b, c) {
        if !open {
            return;
        }
        let s = b;
        b = c;
        c = s;
    }
    // A directional light's dark cap is a point (every vertex goes to the same infinity).
    let dark = caps && job.light.w != 0.0;
    let n = select(0u, 3u, caps) + select(0u, 3u, dark) + select(0u, 18u, open);
    if n == 0u {
        return;
    }
    var k = reserve(n);
    if caps {
        out_vertices[k] = clip(a);
        out_vertices[k + 1u] = clip(c);
        out_vertices[k + 2u] = clip(b);
        k += 3u;
    }
    if dark {
        out_vertices[k] = clip_inf(a);
        out_vertices[k + 1u] = clip_inf(b);
        out_vertices[k + 2u] = clip_inf(c);
        k += 3u;
    }
    if open {
        side(k, a, b);
        side(k + 6u, b, c);
        side(k + 12u, c, a);
    }
}

// Workgroup (x, y) runs job y; its threads take items x·64 + lane, then every
// num_workgroups.x·64 after. Uniform per workgroup: a job's kind never diverges.
@compute @workgroup_size(64)
fn extrude_main(
    @builtin(workgroup_id) wid: vec3<u32>,
    @builtin(local_invocation_index) lane: u32,
    @builtin(num_workgroups) groups: vec3<u32>,
) {
    if wid.y >= arrayLength(&jobs) {
        return;
    }
    job = jobs[wid.y];
    let stride = groups.x * WORKGROUP;
    let edges_job = (job.info.w & FLAG_EDGES) != 0u;
    for (var i = wid.x * WORKGROUP + lane; i < job.info.x; i += stride) {
        if edges_job {
            edge(i);
        } else {
            tri(i);
        }
    }
}
