#define_import_path antumbra::light_volume
#import antumbra::types::{GpuLight, LIGHT_DISK}
#import antumbra::frame::{lights, view}

// Light volumes: vertex stages that place a unit mesh around one light of `lights` (instance
// index = light index), and the world-position reconstruction of the light passes.
// Needs types, lighting and mesh includes (group 0). One light-kind feature per module.

// Volumes are drawn 1 % larger than the bound they circumscribe, so pixels whose surface point
// lies exactly on the bound are not lost to rasterization rounding.
const VOLUME_MARGIN: f32 = 1.01;
// Spots with cos²θ_outer below this (θ > 63.4°) use a sphere: beyond it the pyramid of
// height `range` has more volume than the sphere of radius `range`.
const SPOT_WIDE_COS2: f32 = 0.2;

struct VolumeOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) @interpolate(flat) light: u32,
}

fn volume_vertex(world: vec3<f32>, light: u32) -> VolumeOut {
    var out: VolumeOut;
    out.clip = view.clip_from_world * vec4<f32>(world, 1.0);
    out.light = light;
    return out;
}

// Every vertex of a skipped instance lands on the same point outside the clip volume, so its
// triangles have no area and rasterize nothing.
fn volume_skip(light: u32) -> VolumeOut {
    var out: VolumeOut;
    out.clip = vec4<f32>(2.0, 2.0, 2.0, 1.0);
    out.light = light;
    return out;
}

// World position of the surface seen at fragment `frag_xy` (pixel centre) with stored depth.
fn world_at_pixel(frag_xy: vec2<f32>, depth: f32) -> vec3<f32> {
    let ndc = vec2<f32>(frag_xy.x * view.viewport.z * 2.0 - 1.0, 1.0 - frag_xy.y * view.viewport.w * 2.0);
    let w = view.world_from_clip * vec4<f32>(ndc, depth, 1.0);
    return w.xyz / w.w;
}

#ifdef LIGHT_DIRECTIONAL
// A triangle covering the screen at depth 0 (the far plane); the pipeline tests `Less`, so the
// sky (stored depth 0) is skipped.
fn volume_fullscreen(vertex: u32, light: u32) -> VolumeOut {
    let uv = vec2<f32>(f32((vertex << 1u) & 2u), f32(vertex & 2u));
    var out: VolumeOut;
    out.clip = vec4<f32>(uv * 2.0 - 1.0, 0.0, 1.0);
    out.light = light;
    return out;
}
#endif

#ifdef LIGHT_POINT
// The unit icosphere already circumscribes the unit sphere: scale it to the range.
fn volume_point(unit: vec3<f32>, i: u32) -> VolumeOut {
    let l = lights[i];
    return volume_vertex(l.position + unit * (l.range * VOLUME_MARGIN), i);
}
#endif

#ifdef AREA_LIGHTS
// The unit icosphere scaled to an area light's culling sphere: range + half-diagonal (a disk:
// its radius) around the centre (gpu_types.rs `GpuLight::area_sphere`).
fn volume_area(unit: vec3<f32>, i: u32) -> VolumeOut {
    let l = lights[i];
    let hx = length(vec3<f32>(l.spot_cos_outer, l.spot_cos_inner, l.radius));
    let hy = bitcast<f32>(l.shaping);
    let extent = select(sqrt(hx * hx + hy * hy), hx, l.kind == LIGHT_DISK);
    return volume_vertex(l.position + unit * ((l.range + extent) * VOLUME_MARGIN), i);
}
#endif

#ifdef LIGHT_SPOT
fn spot_is_wide(l: GpuLight) -> bool {
    return l.spot_cos_outer * l.spot_cos_outer < SPOT_WIDE_COS2;
}

// Right-handed orthonormal basis (t, b, d) around unit d (Duff et al. 2017), so the mesh
// keeps its winding.
fn tangent_of(d: vec3<f32>) -> vec3<f32> {
    let s = select(-1.0, 1.0, d.z >= 0.0);
    let a = -1.0 / (s + d.z);
    return vec3<f32>(1.0 + s * d.x * d.x * a, s * d.x * d.y * a, -s * d.x);
}

// The unit pyramid (apex at 0, axis +z, tangent to the 45° cone, base at z = 1): lateral axes
// scaled by tan θ_outer, all by the range.
fn volume_spot_cone(unit: vec3<f32>, i: u32) -> VolumeOut {
    let l = lights[i];
    if spot_is_wide(l) {
        return volume_skip(i);
    }
    let c = l.spot_cos_outer;
    let tan_outer = sqrt(max(1.0 - c * c, 0.0)) / c;
    let t = tangent_of(l.direction);
    let b = cross(l.direction, t);
    let lateral = (unit.x * t + unit.y * b) * (tan_outer * VOLUME_MARGIN);
    return volume_vertex(l.position + (unit.z * l.direction + lateral) * (l.range * VOLUME_MARGIN), i);
}

// Wide spots: the icosphere around the spot's bounding sphere (light::spot_bounding_sphere).
fn volume_spot_sphere(unit: vec3<f32>, i: u32) -> VolumeOut {
    let l = lights[i];
    if !spot_is_wide(l) {
        return volume_skip(i);
    }
    let c = l.spot_cos_outer;
    var centre = l.position;
    var radius = l.range;
    if c > 0.70710678 {
        radius = l.range / (2.0 * c);
        centre = l.position + l.direction * radius;
    } else if c > 0.0 {
        radius = l.range * sqrt(1.0 - c * c);
        centre = l.position + l.direction * (l.range * c);
    }
    return volume_vertex(centre + unit * (radius * VOLUME_MARGIN), i);
}
#endif
