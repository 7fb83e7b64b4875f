#define_import_path antumbra::split_sum

// Exact sums under f16 additive blending. The adapter rounds blend results (and stores) to f16
// by truncation, so adding n lights into one Rgba16Float target loses ~n/2 ulp (measured:
// −0.12 % mean luminance on many_lights_256). Each exposed value is split into `hi`, a
// multiple of SPLIT_GRID, and `lo` = the rest (|lo| ≤ SPLIT_GRID / 2). Sums of multiples of
// 2^-8 below 8 are exact in f16, so the `hi` target accumulates without error; `lo` stays
// small, so its rounding is negligible. A resolve adds `lo` to `hi` once, like Forward's single
// store.

const SPLIT_GRID: f32 = 0.00390625;

fn split_hi(e: vec3<f32>) -> vec3<f32> {
    return round(e / SPLIT_GRID) * SPLIT_GRID;
}

// `v` rounded to the nearest f16 value (≥ 0 or < 0, normal or subnormal), so storing it is
// exact whatever rounding the target uses (this adapter truncates: −0.5 ulp on average).
fn f16_nearest(v: vec4<f32>) -> vec4<f32> {
    let ulp = exp2(max(floor(log2(abs(v))), vec4<f32>(-14.0)) - 10.0);
    return round(v / ulp) * ulp;
}
