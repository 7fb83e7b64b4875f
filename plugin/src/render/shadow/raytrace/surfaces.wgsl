// The ray tracer's surface pre-pass (render/shadow/raytrace/mod.rs): every opaque draw with
// the frame's mesh vertex stage into the writer's own depth and an Rgba16Float target:
// xyz = the triangle's geometric normal (from the derivatives of the camera-relative
// position, so exactly the triangle's plane) turned toward the eye, w = 1 where the draw
// receives shadows (NotShadowReceiver: 0).

#import antumbra::mesh::{VertexIn, VertexOut, mesh_vertex}
#import antumbra::frame::view

@group(1) @binding(0) var<storage, read> receives: array<u32>;

@vertex
fn vs_main(in: VertexIn) -> VertexOut {
    return mesh_vertex(in);
}

@fragment
fn fs_surface(in: VertexOut) -> @location(0) vec4<f32> {
    let to_eye = view.camera_position - in.world_position;
    let c = cross(dpdx(in.world_position), dpdy(in.world_position));
    let len = length(c);
    var n = select(normalize(to_eye), c / len, len > 0.0);
    if dot(n, to_eye) < 0.0 {
        n = -n;
    }
    let r = select(0.0, 1.0, receives[in.draw] != 0u);
    return vec4<f32>(n, r);
}
