//! Raw glTF data access for the importer: accessor bytes and decoded images.
//!
//! Consumes accessors (with the loaded buffers) and decoded `gltf::image::Data`; produces
//! plain `f32`/`u32` arrays and RGBA8 pixels. Accessors are read here rather than through
//! `gltf`'s reader because that reader `debug_assert!`s and `unreachable!`s on mismatched
//! types: every range and type is checked first, so a malformed file is an error, never a
//! panic.

use gltf::accessor::{DataType, Dimensions};

/// The accessor's elements as `f32`s (normalised integers mapped to [0, 1] / [−1, 1]).
pub(super) fn read_floats(
    acc: &gltf::Accessor,
    buffers: &[gltf::buffer::Data],
    what: &str,
    dims: Dimensions,
) -> Result<Vec<f32>, String> {
    if acc.dimensions() != dims {
        return Err(format!(
            "{what}: accessor {} is {:?}, expected {dims:?}",
            acc.index(),
            acc.dimensions()
        ));
    }
    let ty = acc.data_type();
    if ty != DataType::F32 && !acc.normalized() {
        return Err(format!(
            "{what}: accessor {} holds unnormalised {ty:?}, expected floats",
            acc.index()
        ));
    }
    let n = dims.multiplicity();
    let Some((bytes, stride)) = accessor_bytes(acc, buffers, what)? else {
        return Ok(vec![0.0; acc.count() * n]); // no buffer view: all zeros, per the spec
    };
    let size = ty.size();
    let mut out = Vec::with_capacity(acc.count() * n);
    for i in 0..acc.count() {
        for c in 0..n {
            let b = &bytes[i * stride + c * size..][..size];
            out.push(match ty {
                DataType::F32 => f32::from_le_bytes([b[0], b[1], b[2], b[3]]),
                DataType::U8 => b[0] as f32 / 255.0,
                DataType::I8 => (b[0] as i8 as f32 / 127.0).max(-1.0),
                DataType::U16 => u16::from_le_bytes([b[0], b[1]]) as f32 / 65535.0,
                DataType::I16 => (i16::from_le_bytes([b[0], b[1]]) as f32 / 32767.0).max(-1.0),
                DataType::U32 => {
                    u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as f32 / u32::MAX as f32
                }
            });
        }
    }
    Ok(out)
}

pub(super) fn read_indices(
    acc: &gltf::Accessor,
    buffers: &[gltf::buffer::Data],
) -> Result<Vec<u32>, String> {
    let ty = acc.data_type();
    if acc.dimensions() != Dimensions::Scalar
        || !matches!(ty, DataType::U8 | DataType::U16 | DataType::U32)
    {
        return Err(format!(
            "indices: accessor {} must be scalar u8/u16/u32",
            acc.index()
        ));
    }
    let Some((bytes, stride)) = accessor_bytes(acc, buffers, "indices")? else {
        return Ok(vec![0; acc.count()]);
    };
    Ok((0..acc.count())
        .map(|i| {
            let b = &bytes[i * stride..];
            match ty {
                DataType::U8 => b[0] as u32,
                DataType::U16 => u16::from_le_bytes([b[0], b[1]]) as u32,
                _ => u32::from_le_bytes([b[0], b[1], b[2], b[3]]),
            }
        })
        .collect())
}

/// The bytes from the first element to the end of the last, and the stride; `None` when the
/// accessor has no buffer view. Checks the whole range so later indexing cannot go out of it.
pub(super) fn accessor_bytes<'b>(
    acc: &gltf::Accessor,
    buffers: &'b [gltf::buffer::Data],
    what: &str,
) -> Result<Option<(&'b [u8], usize)>, String> {
    if acc.sparse().is_some() {
        return Err(format!(
            "{what}: sparse accessor {} is not supported",
            acc.index()
        ));
    }
    let Some(view) = acc.view() else {
        return Ok(None);
    };
    let elem = acc.size();
    let stride = view.stride().unwrap_or(elem);
    if stride < elem {
        return Err(format!(
            "{what}: accessor {} has stride {stride} < element size {elem}",
            acc.index()
        ));
    }
    let data = &buffers[view.buffer().index()];
    // Views were checked against their buffers in `import`.
    let view_bytes = &data[view.offset()..view.offset() + view.length()];
    let count = acc.count();
    let end = match count {
        0 => Some(acc.offset()),
        _ => stride
            .checked_mul(count - 1)
            .and_then(|v| v.checked_add(elem))
            .and_then(|v| v.checked_add(acc.offset())),
    };
    match end {
        Some(end) if end <= view_bytes.len() => Ok(Some((&view_bytes[acc.offset()..end], stride))),
        _ => Err(format!(
            "{what}: accessor {} ({count} elements) runs past its buffer view (file truncated?)",
            acc.index()
        )),
    }
}

pub(super) fn to_rgba8(d: &gltf::image::Data) -> Result<Vec<u8>, String> {
    use gltf::image::Format::*;
    let (channels, size) = match d.format {
        R8 => (1, 1),
        R8G8 => (2, 1),
        R8G8B8 => (3, 1),
        R8G8B8A8 => (4, 1),
        R16 => (1, 2),
        R16G16 => (2, 2),
        R16G16B16 => (3, 2),
        R16G16B16A16 => (4, 2),
        R32G32B32FLOAT => (3, 4),
        R32G32B32A32FLOAT => (4, 4),
    };
    let pixels = d.width as usize * d.height as usize;
    if d.pixels.len() != pixels * channels * size {
        return Err(format!(
            "{} bytes for {}×{} {:?}",
            d.pixels.len(),
            d.width,
            d.height,
            d.format
        ));
    }
    let channel = |b: &[u8]| -> u8 {
        match size {
            1 => b[0],
            // The decoder hands back native-endian samples.
            2 => (u16::from_ne_bytes([b[0], b[1]]) >> 8) as u8,
            _ => (f32::from_ne_bytes([b[0], b[1], b[2], b[3]]).clamp(0.0, 1.0) * 255.0 + 0.5) as u8,
        }
    };
    let mut out = Vec::with_capacity(pixels * 4);
    for px in d.pixels.chunks_exact(channels * size) {
        let c: Vec<u8> = px.chunks_exact(size).map(channel).collect();
        out.extend_from_slice(&match channels {
            1 => [c[0], c[0], c[0], 255],
            2 => [c[0], c[0], c[0], c[1]],
            3 => [c[0], c[1], c[2], 255],
            _ => [c[0], c[1], c[2], c[3]],
        });
    }
    Ok(out)
}
