#define_import_path antumbra::dl_common

// Shared by the light-accumulation and material passes of deferred lighting.

// Rec. 709 luminance (the weights metrics::luminance uses).
fn luminance(c: vec3<f32>) -> f32 {
    return dot(c, vec3<f32>(0.2126, 0.7152, 0.0722));
}
