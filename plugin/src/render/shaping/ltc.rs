//! The area lights' LTC table on the GPU: its group-0 binding, texel layout and layout entry.
//!
//! Consumes `shading::area::ltc_table` (the committed fit); produces the Rgba32Float texels
//! `ShapingGpu` uploads once and the layout entry the frame layouts (and tiled deferred's own
//! group 0) append. Why here: the table is bound next to the shaping resources, in every frame.

/// Group-0 binding of the area lights' LTC table (`shading::area`; read under `AREA_LIGHTS`):
/// Rgba32Float, `2·LTC_SIZE` × `LTC_SIZE`, texel (i, j) the inverse matrix `a b c d` of entry
/// (i, j) and texel (`LTC_SIZE` + i, j) its magnitudes. Uploaded once (64 KiB) and bound in
/// every frame, like the placeholders: a frame without area lights reads nothing.
pub const LTC_BINDING: u32 = 13;

/// The LTC table as texture bytes (see [`LTC_BINDING`]).
pub fn ltc_texels() -> Vec<f32> {
    use crate::shading::area::{LTC_SIZE, ltc_table};
    let t = ltc_table();
    let mut out = Vec::with_capacity(8 * LTC_SIZE * LTC_SIZE);
    for j in 0..LTC_SIZE {
        for half in [0usize, 1] {
            for i in 0..LTC_SIZE {
                out.extend_from_slice(&t[j * LTC_SIZE + i][half].to_array());
            }
        }
    }
    out
}

pub(super) fn ltc_layout_entry(visibility: wgpu::ShaderStages) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding: LTC_BINDING,
        visibility,
        ty: wgpu::BindingType::Texture {
            sample_type: wgpu::TextureSampleType::Float { filterable: false },
            view_dimension: wgpu::TextureViewDimension::D2,
            multisampled: false,
        },
        count: None,
    }
}

/// The (unwritten) table texture.
pub(super) fn table_texture(device: &wgpu::Device) -> wgpu::Texture {
    let n = crate::shading::area::LTC_SIZE as u32;
    super::texture(
        device,
        "antumbra ltc table",
        (2 * n, n, 1),
        1,
        wgpu::TextureFormat::Rgba32Float,
    )
}

/// Writes the table into [`table_texture`]'s texture.
pub(super) fn write_table(queue: &wgpu::Queue, t: &wgpu::Texture) {
    let n = crate::shading::area::LTC_SIZE as u32;
    super::write(
        queue,
        t,
        0,
        0,
        2 * n,
        n,
        16,
        bytemuck::cast_slice(&ltc_texels()),
    );
}
