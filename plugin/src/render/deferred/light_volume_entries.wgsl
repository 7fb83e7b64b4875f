// The vertex entry points of the deferred light passes (deferred_light.wgsl and
// dl_accumulate.wgsl), appended to each of those top files by its Rust constant
// (`concat!(include_str!(…), include_str!("light_volume_entries.wgsl"))`): naga_oil keeps the
// entry points of the top file only, so they cannot be imported; their bodies are in
// light_volume.inc.wgsl. The top file imports `VertexIn`, `VertexOut`, `mesh_vertex`
// (antumbra::mesh) and `VolumeOut`, `volume_*` (antumbra::light_volume).

@vertex
fn vs_main(in: VertexIn) -> VertexOut {
    return mesh_vertex(in);
}

#ifdef LIGHT_DIRECTIONAL
@vertex
fn vs_fullscreen(@builtin(vertex_index) vertex: u32, @builtin(instance_index) light: u32) -> VolumeOut {
    return volume_fullscreen(vertex, light);
}
#endif

#ifdef LIGHT_POINT
@vertex
fn vs_point(@location(0) unit: vec3<f32>, @builtin(instance_index) i: u32) -> VolumeOut {
    return volume_point(unit, i);
}
#endif

#ifdef LIGHT_SPOT
@vertex
fn vs_spot_cone(@location(0) unit: vec3<f32>, @builtin(instance_index) i: u32) -> VolumeOut {
    return volume_spot_cone(unit, i);
}

@vertex
fn vs_spot_sphere(@location(0) unit: vec3<f32>, @builtin(instance_index) i: u32) -> VolumeOut {
    return volume_spot_sphere(unit, i);
}
#endif

#ifdef AREA_LIGHTS
@vertex
fn vs_area(@location(0) unit: vec3<f32>, @builtin(instance_index) i: u32) -> VolumeOut {
    return volume_area(unit, i);
}
#endif
