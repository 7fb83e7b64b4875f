//! KTX2 cookie decoding: files written here with the `ktx2` crate's own header, level-index and
//! data-format-descriptor serialisers, read back through `CookieImage::load`.

use super::*;
use crate::light::shaping::CookieImage;
use ktx2::{Format, Header, Index, LevelIndex, SupercompressionScheme};

/// A one-level KTX2 file holding `data` (all faces of level 0).
fn ktx2_file(
    format: Format,
    (w, h): (u32, u32),
    faces: u32,
    data: &[u8],
    scheme: Option<SupercompressionScheme>,
) -> Vec<u8> {
    let (basic, type_size) = ktx2::dfd::Basic::from_format(format).expect("dfd");
    let block = ktx2::dfd::Block::Basic(basic).to_vec();
    let dfd_offset = (Header::LENGTH + LevelIndex::LENGTH) as u32;
    let dfd_length = 4 + block.len() as u32;
    let data_offset = (dfd_offset + dfd_length).next_multiple_of(16) as u64;
    let header = Header {
        format: Some(format),
        type_size,
        pixel_width: w,
        pixel_height: h,
        pixel_depth: 0,
        layer_count: 0,
        face_count: faces,
        level_count: 1,
        supercompression_scheme: scheme,
        index: Index {
            dfd_byte_offset: dfd_offset,
            dfd_byte_length: dfd_length,
            kvd_byte_offset: 0,
            kvd_byte_length: 0,
            sgd_byte_offset: 0,
            sgd_byte_length: 0,
        },
    };
    let mut out = header.as_bytes().to_vec();
    out.extend_from_slice(
        &LevelIndex {
            byte_offset: data_offset,
            byte_length: data.len() as u64,
            uncompressed_byte_length: data.len() as u64,
        }
        .as_bytes(),
    );
    out.extend_from_slice(&dfd_length.to_le_bytes());
    out.extend_from_slice(&block);
    out.resize(data_offset as usize, 0);
    out.extend_from_slice(data);
    out
}

fn write(name: &str, bytes: &[u8]) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("antumbra-ktx2-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join(name);
    std::fs::write(&path, bytes).unwrap();
    path
}

/// 4×2 texels with distinct channels, as RGBA8.
fn rgba8() -> Vec<u8> {
    (0..8u8)
        .flat_map(|i| [i * 30, 255 - i * 30, 128, 255])
        .collect()
}

#[test]
fn srgb8_ktx2_equals_the_same_png() {
    let path = write(
        "srgb.ktx2",
        &ktx2_file(Format::R8G8B8A8_SRGB, (4, 2), 1, &rgba8(), None),
    );
    let png = std::env::temp_dir().join(format!("antumbra-ktx2-{}/same.png", std::process::id()));
    image::RgbaImage::from_raw(4, 2, rgba8())
        .unwrap()
        .save(&png)
        .unwrap();
    let a = CookieImage::load(&path, CookieKind::Projected).expect("ktx2 loads");
    let b = CookieImage::load(&png, CookieKind::Projected).expect("png loads");
    assert_eq!(
        a, b,
        "sRGB KTX2 and PNG of the same bytes give the same cookie"
    );
}

#[test]
fn float_formats_decode_exactly_and_cube_faces_keep_their_order() {
    // Six 2×2 faces, face f filled with f + 0.5 in red: RGBA16F and RGBA32F.
    let texel = |f: usize| [f as f32 + 0.5, 0.25, 1.0, 1.0];
    let f32_data: Vec<u8> = (0..6)
        .flat_map(|f| (0..4).flat_map(move |_| texel(f)))
        .flat_map(f32::to_le_bytes)
        .collect();
    let f16_data: Vec<u8> = (0..6)
        .flat_map(|f| (0..4).flat_map(move |_| texel(f)))
        .flat_map(|v| half::f16::from_f32(v).to_le_bytes())
        .collect();
    for (format, data) in [
        (Format::R32G32B32A32_SFLOAT, f32_data),
        (Format::R16G16B16A16_SFLOAT, f16_data),
    ] {
        let layers = decode(&ktx2_file(format, (2, 2), 6, &data, None), CookieKind::Cube)
            .unwrap_or_else(|e| panic!("{format:?}: {e}"));
        assert_eq!(layers.len(), 6);
        for (f, (w, h, texels)) in layers.iter().enumerate() {
            assert_eq!((*w, *h), (2, 2));
            assert!(
                texels.iter().all(|t| *t == Vec4::from(texel(f))),
                "{format:?} face {f}"
            );
        }
    }
    // UNORM is read as linear.
    let layers = decode(
        &ktx2_file(Format::R8G8B8A8_UNORM, (4, 2), 1, &rgba8(), None),
        CookieKind::Projected,
    )
    .unwrap();
    assert_eq!(layers[0].2[1], Vec4::new(30.0, 225.0, 128.0, 255.0) / 255.0);
}

#[test]
fn bad_ktx2_files_name_the_file_and_the_problem() {
    let good = ktx2_file(Format::R8G8B8A8_SRGB, (4, 2), 1, &rgba8(), None);
    let cases: Vec<(&str, Vec<u8>, CookieKind, &str)> = vec![
        (
            "truncated.ktx2",
            good[..good.len() - 5].to_vec(),
            CookieKind::Projected,
            "KTX2",
        ),
        (
            "zstd.ktx2",
            ktx2_file(
                Format::R8G8B8A8_SRGB,
                (4, 2),
                1,
                &rgba8(),
                Some(SupercompressionScheme::Zstandard),
            ),
            CookieKind::Projected,
            "supercompressed",
        ),
        (
            "r8.ktx2",
            ktx2_file(Format::R8_UNORM, (4, 2), 1, &[0; 8], None),
            CookieKind::Projected,
            "unsupported KTX2 format",
        ),
        ("flat-cube.ktx2", good.clone(), CookieKind::Cube, "6 faces"),
        (
            "nan.ktx2",
            ktx2_file(
                Format::R32G32B32A32_SFLOAT,
                (1, 1),
                1,
                &[f32::NAN, 0.0, 0.0, 1.0].map(f32::to_le_bytes).concat(),
                None,
            ),
            CookieKind::Projected,
            "finite",
        ),
    ];
    for (name, bytes, kind, needle) in cases {
        let path = write(name, &bytes);
        let err = CookieImage::load(&path, kind).expect_err(name).to_string();
        assert!(err.contains(name) && err.contains(needle), "{name}: {err}");
    }
}

/// Every single-byte corruption of a valid file's header and index, and every truncation:
/// an error or a cookie, never a panic.
#[test]
fn corrupt_ktx2_headers_never_panic() {
    let good = ktx2_file(Format::R8G8B8A8_SRGB, (4, 2), 1, &rgba8(), None);
    let header_end = Header::LENGTH + LevelIndex::LENGTH + 8;
    for at in 0..header_end {
        for value in [0u8, 1, 3, 0x7f, 0xff] {
            let mut bytes = good.clone();
            bytes[at] = value;
            let _ = decode(&bytes, CookieKind::Projected);
        }
    }
    for len in 0..good.len() {
        let _ = decode(&good[..len], CookieKind::Projected);
    }
}
