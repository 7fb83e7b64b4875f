#define_import_path antumbra::heat
#import antumbra::frame::{lights}

// The light-count heatmap of the debug views (DebugView::TileLightCount / ClusterLightCount):
// dark blue for 0 lights to yellow for 64 or more, luminance growing linearly with the count.

fn heat(lights: u32) -> vec3<f32> {
    let t = clamp(f32(lights) / 64.0, 0.0, 1.0);
    return mix(vec3<f32>(0.02, 0.02, 0.2), vec3<f32>(1.0, 0.85, 0.1), t);
}
