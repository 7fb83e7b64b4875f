//! Radiance `.hdr` loading: real-world-sized maps (RLE as `image`'s encoder writes them, and
//! flat scanlines written here), the header's EXPOSURE/COLORCORR, and broken files.

use super::*;
use crate::environment::maps;
use image::Rgb;
use image::codecs::hdr::HdrEncoder;

struct Scratch(PathBuf);

impl Scratch {
    fn new(name: &str) -> Self {
        let file = format!("antumbra-hdr-{}-{name}", std::process::id());
        Scratch(std::env::temp_dir().join(file))
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        let _ = std::fs::remove_file(&self.0);
    }
}

fn rle_bytes(env: &EnvironmentMap) -> Vec<u8> {
    let rgb: Vec<Rgb<f32>> = env.texels.iter().map(|t| Rgb(t.to_array())).collect();
    let mut bytes = Vec::new();
    HdrEncoder::new(&mut bytes)
        .encode(&rgb, env.width as usize, env.height as usize)
        .unwrap();
    bytes
}

/// RGBE of one texel (truncating, like Radiance's `setcolr`).
fn rgbe(t: Vec3) -> [u8; 4] {
    let max = t.max_element();
    if max < 1e-32 {
        return [0; 4];
    }
    let x = max.log2().floor() as i32 + 1; // max = m · 2^x with m in [0.5, 1)
    let f = 256.0 / 2f32.powi(x);
    let c = |v: f32| (v * f).floor().clamp(0.0, 255.0) as u8;
    [c(t.x), c(t.y), c(t.z), (x + 128) as u8]
}

/// A flat (uncompressed) file with `header` lines between the signature and the dimensions.
fn flat_bytes(env: &EnvironmentMap, header: &str) -> Vec<u8> {
    let mut bytes = format!(
        "#?RADIANCE\n{header}FORMAT=32-bit_rle_rgbe\n\n-Y {} +X {}\n",
        env.height, env.width
    )
    .into_bytes();
    for t in &env.texels {
        bytes.extend(rgbe(*t));
    }
    bytes
}

/// RGBE keeps an 8-bit mantissa per channel on a shared exponent: each channel is within
/// 1/128 of the texel's largest channel (truncation: at most one mantissa step of ≥ 128).
fn assert_rgbe_close(loaded: &EnvironmentMap, original: &EnvironmentMap) {
    assert_eq!(
        (loaded.width, loaded.height),
        (original.width, original.height)
    );
    let mut worst = 0.0f32;
    for (a, b) in loaded.texels.iter().zip(&original.texels) {
        let err = (*a - *b).abs().max_element() / b.max_element().max(1e-30);
        worst = worst.max(err);
    }
    assert!(worst <= 1.0 / 128.0, "worst relative error {worst}");
}

#[test]
fn rle_map_of_2048_by_1024_loads_within_rgbe_precision() {
    let env = maps::sky_gradient_sun(2048, 1024);
    let scratch = Scratch::new("sky.hdr");
    let bytes = rle_bytes(&env);
    // The encoder run-length-encodes scanlines 8..32768 wide: far below 4 bytes per texel.
    assert!(bytes.len() < 2048 * 1024 * 4 / 2, "{} bytes", bytes.len());
    std::fs::write(&scratch.0, &bytes).unwrap();
    let loaded = EnvironmentMap::load(&scratch.0).unwrap();
    assert_rgbe_close(&loaded, &env);
    // The 100 000 nit sun survives RGBE (it needs the shared exponent's range).
    assert!(loaded.texels.iter().any(|t| t.x > 50_000.0));
}

#[test]
fn flat_scanlines_and_exposure_colorcorr_are_divided_out() {
    let env = maps::sky_gradient(2048, 1024);
    let flat = Scratch::new("flat.hdr");
    std::fs::write(&flat.0, flat_bytes(&env, "")).unwrap();
    assert_rgbe_close(&EnvironmentMap::load(&flat.0).unwrap(), &env);

    // Stored = original · EXPOSURE (all lines multiply) · COLORCORR: here 2 · 4 · (1, 2, 0.5).
    // RGBE's error is relative to the stored texel, so compare in stored units.
    let small = maps::sky_gradient(64, 32);
    let factor = Vec3::new(8.0, 16.0, 4.0);
    let stored = EnvironmentMap::from_fn(64, 32, |d| maps::sky(d) * factor);
    let scaled = Scratch::new("exposure.hdr");
    let header = "EXPOSURE=2\nEXPOSURE=4\nCOLORCORR=1 2 0.5\n";
    std::fs::write(&scaled.0, flat_bytes(&stored, header)).unwrap();
    let loaded = EnvironmentMap::load(&scaled.0).unwrap();
    let restored = loaded.texels.iter().map(|t| *t * factor).collect();
    let restored = EnvironmentMap::new(64, 32, restored).unwrap();
    assert_rgbe_close(&restored, &stored);
    // And the divided values are the originals to RGBE precision (per channel, ×4 at most).
    for (a, b) in loaded.texels.iter().zip(&small.texels) {
        assert!((*a - *b).abs().max_element() <= b.max_element() * 4.0 / 128.0);
    }

    // The older `#?RGBE` programme line is accepted too.
    let old = Scratch::new("old.hdr");
    let mut bytes = flat_bytes(&small, "");
    bytes.splice(..b"#?RADIANCE".len(), b"#?RGBE".iter().copied());
    std::fs::write(&old.0, &bytes).unwrap();
    assert_rgbe_close(&EnvironmentMap::load(&old.0).unwrap(), &small);
}

#[test]
fn broken_hdr_files_are_errors_that_name_the_file() {
    let env = maps::sky_gradient(64, 32);
    let good = rle_bytes(&env);
    let header_end = good.windows(2).position(|w| w == b"\n\n").unwrap() + 2;
    let with_dims = |dims: &str| {
        let mut b = b"#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n".to_vec();
        b.extend(dims.as_bytes());
        b.extend(&good[good.len() / 2..]);
        b
    };
    let cases: Vec<(&str, Vec<u8>, &str)> = vec![
        ("half.hdr", good[..good.len() / 2].to_vec(), "truncated"),
        (
            "no_pixels.hdr",
            good[..header_end + 12].to_vec(),
            "truncated",
        ),
        (
            "no_dims.hdr",
            good[..header_end].to_vec(),
            "bad Radiance .hdr header",
        ),
        (
            "no_blank_line.hdr",
            b"#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n".to_vec(),
            "bad Radiance .hdr header",
        ),
        (
            "xyze.hdr",
            b"#?RADIANCE\nFORMAT=32-bit_rle_xyze\n\n-Y 2 +X 4\n".to_vec(),
            "bad Radiance .hdr header",
        ),
        (
            "bad_exposure.hdr",
            b"#?RADIANCE\nEXPOSURE=bright\n\n-Y 2 +X 4\n".to_vec(),
            "bad Radiance .hdr header",
        ),
        (
            "zero_exposure.hdr",
            [&b"#?RADIANCE\nEXPOSURE=0\n"[..], &good[header_end - 1..]].concat(),
            "EXPOSURE 0",
        ),
        (
            "square.hdr",
            with_dims("-Y 64 +X 64\n"),
            "not an equirectangular",
        ),
        (
            "huge.hdr",
            with_dims("-Y 100000 +X 200000\n"),
            "larger than",
        ),
        ("zero.hdr", with_dims("-Y 0 +X 0\n"), "empty image"),
        (
            "rotated.hdr",
            with_dims("+X 64 -Y 32\n"),
            "bad Radiance .hdr header",
        ),
        (
            "garbled_dims.hdr",
            with_dims("-Y 3x2 +X 64\n"),
            "bad Radiance .hdr header",
        ),
        // Claims one row more than its data holds (33 rows of 64 still pass the 2:1 check).
        (
            "short.hdr",
            [
                &good[..header_end],
                b"-Y 33 +X 64\n",
                &good[header_end + 12..],
            ]
            .concat(),
            "truncated",
        ),
    ];
    for (name, bytes, want) in cases {
        let scratch = Scratch::new(name);
        std::fs::write(&scratch.0, &bytes).unwrap();
        let err = EnvironmentMap::load(&scratch.0).unwrap_err().to_string();
        assert!(err.contains(name) && err.contains(want), "{name}: {err}");
    }
}

#[test]
fn hdr_maps_light_an_environment_light_like_their_exr_twin() {
    let env = maps::sky_gradient_sun(256, 128);
    let (hdr, exr) = (Scratch::new("env.hdr"), Scratch::new("env.exr"));
    std::fs::write(&hdr.0, rle_bytes(&env)).unwrap();
    env.save_exr(&exr.0).unwrap();
    use crate::light::{EnvironmentDiffuse, EnvironmentLight};
    let a = EnvironmentLight::load(&hdr.0, EnvironmentDiffuse::Sh9).unwrap();
    let b = EnvironmentLight::load(&exr.0, EnvironmentDiffuse::Sh9).unwrap();
    for n in [
        Vec3::Y,
        Vec3::NEG_Y,
        Vec3::X,
        Vec3::new(0.3, 0.5, -0.8).normalize(),
    ] {
        let (ea, eb) = (a.irradiance(n), b.irradiance(n));
        assert!(
            (ea - eb).abs().max_element() <= eb.max_element() / 128.0,
            "{n}: {ea} vs {eb}"
        );
    }
}

#[test]
fn hdr_cookies_load_linear_and_refuse_broken_files() {
    use crate::light::{CookieImage, CookieKind};
    let pattern =
        EnvironmentMap::from_fn(64, 32, |d| Vec3::splat(if d.x > 0.0 { 4.0 } else { 0.25 }));
    let scratch = Scratch::new("cookie.hdr");
    std::fs::write(&scratch.0, flat_bytes(&pattern, "EXPOSURE=2\n")).unwrap();
    let cookie = CookieImage::load(&scratch.0, CookieKind::Projected).unwrap();
    // Linear values (no sRGB decode), EXPOSURE divided out: 4/2 and 0.25/2 are both present.
    let top = &cookie.levels[0][0];
    let (lo, hi) = top
        .iter()
        .fold((f32::MAX, 0.0f32), |(lo, hi), t| (lo.min(t.x), hi.max(t.x)));
    assert!(
        (hi - 2.0).abs() < 0.02 && (lo - 0.125).abs() < 0.002,
        "{lo}..{hi}"
    );
    assert!(top.iter().all(|t| t.w == 1.0));

    let broken = Scratch::new("broken_cookie.hdr");
    let bytes = rle_bytes(&pattern);
    std::fs::write(&broken.0, &bytes[..bytes.len() / 2]).unwrap();
    let err = CookieImage::load(&broken.0, CookieKind::Projected)
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("broken_cookie.hdr") && err.contains("truncated"),
        "{err}"
    );
}
