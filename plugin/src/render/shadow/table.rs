//! Record tables: the shadowed lights' and the views' GPU records (`GpuShadowLight`,
//! `GpuShadowView`) as rows of an `Rgba32Uint` texture, read in `shadow.inc.wgsl` with
//! `textureLoad` (`shadow_light_texel`, `shadow_view_texel`).
//!
//! Consumes the packed records of [`super::pack`]; produces the two table textures bound at
//! group 3, bindings 1 and 2.
//!
//! Why a texture and not a storage buffer: every lookup reads its light's and its view's
//! record at an index that varies per pixel (cascade, cube face). llvmpipe loads a storage
//! buffer lane by lane with a branch per lane (≈ 38 scalar loads per lookup), but fetches a
//! texel for all 8 lanes at once (measured: `docs/performance.md`).
//!
//! Layout: record `i` is texels `(i % RECORDS_PER_ROW) · K + c`, row `i / RECORDS_PER_ROW`
//! (`K` texels per record, `c` the texel within it: its bytes 16c..16c + 16). Rows keep every
//! table at most `K · RECORDS_PER_ROW` = 4608 texels wide (the light table, K = 9; under the
//! 8192 of wgpu's default limits) however many lights a frame has. Integer texels keep every bit (float fields are
//! bitcast in the shader): a float texture might flush the small integers' denormal bits.

/// Records per table row (the WGSL side has the same constant, checked by a test).
pub const RECORDS_PER_ROW: u32 = 512;
/// Bytes per texel of `Rgba32Uint`.
const TEXEL_BYTES: u32 = 16;

/// One table texture; grows (never shrinks) by whole rows.
pub struct RecordTable {
    label: &'static str,
    texels_per_record: u32,
    texture: wgpu::Texture,
    view: wgpu::TextureView,
    rows: u32,
}

impl RecordTable {
    pub fn new(device: &wgpu::Device, label: &'static str, record_bytes: usize) -> Self {
        assert_eq!(
            record_bytes as u32 % TEXEL_BYTES,
            0,
            "{label}: whole texels"
        );
        let texels_per_record = record_bytes as u32 / TEXEL_BYTES;
        let (texture, view) = create(device, label, texels_per_record, 1);
        Self {
            label,
            texels_per_record,
            texture,
            view,
            rows: 1,
        }
    }

    pub fn view(&self) -> &wgpu::TextureView {
        &self.view
    }

    /// Uploads `bytes` (whole records). Returns whether the texture was recreated (the bind
    /// group must be made again).
    pub fn write(&mut self, device: &wgpu::Device, queue: &wgpu::Queue, bytes: &[u8]) -> bool {
        let record_bytes = (self.texels_per_record * TEXEL_BYTES) as usize;
        debug_assert_eq!(bytes.len() % record_bytes, 0);
        let records = (bytes.len() / record_bytes) as u32;
        let rows = records.div_ceil(RECORDS_PER_ROW).max(1);
        let grown = rows > self.rows;
        if grown {
            (self.texture, self.view) = create(device, self.label, self.texels_per_record, rows);
            self.rows = rows;
        }
        let row_bytes = record_bytes * RECORDS_PER_ROW as usize;
        for w in row_writes(records) {
            let data = &bytes[w.first_record as usize * record_bytes..]
                [..w.records() as usize * record_bytes];
            queue.write_texture(
                wgpu::TexelCopyTextureInfo {
                    texture: &self.texture,
                    mip_level: 0,
                    origin: wgpu::Origin3d { x: 0, y: w.y, z: 0 },
                    aspect: wgpu::TextureAspect::All,
                },
                data,
                wgpu::TexelCopyBufferLayout {
                    offset: 0,
                    bytes_per_row: Some(row_bytes as u32),
                    rows_per_image: None,
                },
                wgpu::Extent3d {
                    width: w.per_row * self.texels_per_record,
                    height: w.height,
                    depth_or_array_layers: 1,
                },
            );
        }
        grown
    }
}

/// One `write_texture` of a table: `height` rows from row `y`, `per_row` records each.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) struct RowWrite {
    pub y: u32,
    pub height: u32,
    pub per_row: u32,
    pub first_record: u32,
}

impl RowWrite {
    fn records(&self) -> u32 {
        self.height * self.per_row
    }
}

/// The writes that upload `records` records: the whole rows at once, then the partial last
/// row (none when empty).
pub(super) fn row_writes(records: u32) -> Vec<RowWrite> {
    let full = records / RECORDS_PER_ROW;
    let rest = records % RECORDS_PER_ROW;
    let mut out = Vec::new();
    if full > 0 {
        out.push(RowWrite {
            y: 0,
            height: full,
            per_row: RECORDS_PER_ROW,
            first_record: 0,
        });
    }
    if rest > 0 {
        out.push(RowWrite {
            y: full,
            height: 1,
            per_row: rest,
            first_record: full * RECORDS_PER_ROW,
        });
    }
    out
}

fn create(
    device: &wgpu::Device,
    label: &str,
    texels_per_record: u32,
    rows: u32,
) -> (wgpu::Texture, wgpu::TextureView) {
    let texture = device.create_texture(&wgpu::TextureDescriptor {
        label: Some(label),
        size: wgpu::Extent3d {
            width: texels_per_record * RECORDS_PER_ROW,
            height: rows,
            depth_or_array_layers: 1,
        },
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format: wgpu::TextureFormat::Rgba32Uint,
        usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
        view_formats: &[],
    });
    let view = texture.create_view(&Default::default());
    (texture, view)
}

/// Layout entry of a table binding.
pub fn layout_entry(binding: u32, visibility: wgpu::ShaderStages) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility,
        ty: wgpu::BindingType::Texture {
            sample_type: wgpu::TextureSampleType::Uint,
            view_dimension: wgpu::TextureViewDimension::D2,
            multisampled: false,
        },
        count: None,
    }
}
