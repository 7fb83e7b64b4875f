#define_import_path antumbra::frame
#import antumbra::types::{GpuDraw, GpuLight, GpuView}

// The frame bindings every geometry pass shares (group 0: view, lights, draws).

@group(0) @binding(0) var<uniform> view: GpuView;
@group(0) @binding(1) var<storage, read> lights: array<GpuLight>;
@group(0) @binding(2) var<storage, read> draws: array<GpuDraw>;
