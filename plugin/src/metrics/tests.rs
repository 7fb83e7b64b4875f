//! Metric tests on synthetic images with known answers.

use super::*;

fn constant(n: usize, c: [f32; 3]) -> Vec<[f32; 3]> {
    vec![c; n]
}

/// A smooth gradient with some structure, in nits around the exposure's mid-grey.
fn gradient(w: u32, h: u32) -> Vec<[f32; 3]> {
    (0..w * h)
        .map(|i| {
            let (x, y) = ((i % w) as f32 / w as f32, (i / w) as f32 / h as f32);
            [100.0 * x, 80.0 * y, 50.0 * (x * y + 0.1)]
        })
        .collect()
}

#[test]
fn metrics_identical_images_have_zero_error() {
    let (w, h) = (32, 24);
    let img = gradient(w, h);
    let r = compare(w, h, &img, &img, &CompareOptions::new(0.01));
    assert_eq!(r.pixels, (w * h) as usize);
    assert_eq!((r.flip_mean, r.flip_p95), (0.0, 0.0));
    assert_eq!(
        (r.hdr_rel_mean, r.hdr_rel_p99, r.hdr_rel_max, r.rmse),
        (0.0, 0.0, 0.0, 0.0)
    );
    assert_eq!(r.psnr_db, PSNR_CAP_DB);
    let lines = r.lines();
    assert_eq!(lines.len(), 7);
    assert_eq!(lines[0], "flip_mean 0.0000");
    assert_eq!(lines[6], "psnr_db 100.0000");
    let names: Vec<_> = lines.iter().map(|l| l.split(' ').next().unwrap()).collect();
    assert_eq!(
        names,
        [
            "flip_mean",
            "flip_p95",
            "hdr_rel_mean",
            "hdr_rel_p99",
            "hdr_rel_max",
            "rmse",
            "psnr_db"
        ]
    );
}

#[test]
fn metrics_known_perturbations_give_expected_errors() {
    // Raw RMSE: one of four pixels off by 0.1 in every channel → sqrt(3·0.01 / 12) = 0.05.
    let a = constant(4, [0.0; 3]);
    let mut b = a.clone();
    b[2] = [0.1; 3];
    assert!((rmse(&a, &b, None) - 0.05).abs() < 1e-6);
    assert!((psnr_db(0.05, 1.0) - 26.0206).abs() < 1e-3);
    // Excluding the differing pixel removes the error.
    assert_eq!(rmse(&a, &b, Some(&[false, false, true, false])), 0.0);

    // Report: black reference vs a uniform grey whose display value is known exactly.
    let (w, h, exposure) = (16, 16, 0.5);
    let n = (w * h) as usize;
    let grey = 0.3f32;
    let display = srgb_encode(tonemap_pbr_neutral(Vec3::splat(grey * exposure)).x);
    let r = compare(
        w,
        h,
        &constant(n, [0.0; 3]),
        &constant(n, [grey; 3]),
        &CompareOptions::new(exposure),
    );
    assert!((r.rmse - display).abs() < 1e-6, "{} vs {display}", r.rmse);
    assert!((r.psnr_db - 20.0 * (1.0 / display).log10()).abs() < 1e-4);

    // Relative HDR error: +10 % everywhere → 0.1 mean, p99 and max.
    let reference = gradient(w, h)
        .iter()
        .map(|c| c.map(|v| v + 1.0))
        .collect::<Vec<_>>();
    let test: Vec<_> = reference.iter().map(|c| c.map(|v| v * 1.1)).collect();
    let r = compare(w, h, &reference, &test, &CompareOptions::new(0.01));
    for v in [r.hdr_rel_mean, r.hdr_rel_p99, r.hdr_rel_max] {
        assert!((v - 0.1).abs() < 1e-5, "{v}");
    }
    // Below ε the error is absolute over ε: ref 0, test 1e-5 nits, ε = 1e-3 → 0.01.
    let e = hdr_relative_error(&[[0.0; 3]], &[[1e-5; 3]], 1e-3);
    assert!((e[0] - 0.01).abs() < 1e-6);
    // One bad pixel in 100: it sets the max, the p99 is the 99th smallest.
    let mut values: Vec<f32> = (0..100).map(|i| i as f32).collect();
    assert_eq!(percentile(&mut values, 0.99), 98.0);
    assert_eq!(percentile(&mut values, 1.0), 99.0);
}

#[test]
fn metrics_flip_is_zero_for_identical_and_large_for_different() {
    let (w, h) = (48, 48);
    let img = gradient(w, h);
    let disp = to_rgb8(&tonemap_display(&img, 0.01));
    let same = flip_error_map(w, h, &disp, &disp, nv_flip::DEFAULT_PIXELS_PER_DEGREE);
    assert!(same.iter().all(|&v| v == 0.0));
    let black = vec![0u8; disp.len()];
    let white = vec![255u8; disp.len()];
    let far = flip_error_map(w, h, &black, &white, nv_flip::DEFAULT_PIXELS_PER_DEGREE);
    let mean = far.iter().sum::<f32>() / far.len() as f32;
    assert!(mean > 0.7, "black vs white FLIP mean {mean}");
    // Through the report: a dimmed image has clearly non-zero FLIP.
    let dim: Vec<_> = img.iter().map(|c| c.map(|v| v * 0.25)).collect();
    let r = compare(w, h, &img, &dim, &CompareOptions::new(0.01));
    println!(
        "flip: black/white mean {mean:.4}; dimmed x0.25: {}",
        r.lines().join(", ")
    );
    assert!(r.flip_mean > 0.05 && r.flip_p95 >= r.flip_mean, "{r:?}");
}

#[test]
fn metrics_masks_exclude_edges_and_misses() {
    // 6×4: left half surface 1, right half surface 2, bottom-right pixel a miss.
    let (w, h) = (6u32, 4u32);
    let mut ids: Vec<u32> = (0..w * h).map(|i| if i % w < 3 { 1 } else { 2 }).collect();
    ids[(w * h - 1) as usize] = MISS_ID;
    let mask = edge_mask(w, h, &ids);
    let at = |x: u32, y: u32| mask[(y * w + x) as usize];
    for y in 0..h {
        assert!(
            at(2, y) && at(3, y),
            "columns either side of the boundary are masked"
        );
        assert!(
            !at(0, y) && !at(1, y),
            "interior of the left surface is kept"
        );
    }
    assert!(
        at(5, 3) && at(4, 3) && at(4, 2) && at(5, 2),
        "the miss and its neighbours are masked"
    );
    assert!(
        !at(5, 0) && !at(4, 0),
        "right surface away from the miss is kept"
    );
    assert!(
        edge_mask(3, 3, &[7; 9]).iter().all(|&m| !m),
        "a uniform surface has no edges"
    );

    // A mask removes exactly the pixels it marks from every metric.
    let n = (w * h) as usize;
    let reference = constant(n, [5.0; 3]);
    let mut test = reference.clone();
    test[(w + 2) as usize] = [50.0; 3]; // on the boundary: masked
    let options = CompareOptions {
        exclude: Some(&mask),
        ..CompareOptions::new(0.1)
    };
    let r = compare(w, h, &reference, &test, &options);
    assert_eq!(r.pixels, mask.iter().filter(|&&m| !m).count());
    assert_eq!((r.hdr_rel_max, r.rmse), (0.0, 0.0));
    let unmasked = compare(w, h, &reference, &test, &CompareOptions::new(0.1));
    assert!((unmasked.hdr_rel_max - 9.0).abs() < 1e-5);
}

#[test]
fn metrics_visibility_error() {
    let reference = [1.0, 1.0, 0.0, 0.0, 0.5];
    let test = [1.0, 0.8, 1.0, 0.0, 0.5];
    let r = visibility_error(&reference, &test, None);
    assert_eq!(r.pixels, 5);
    assert!((r.mean_abs - 1.2 / 5.0).abs() < 1e-6);
    assert!((r.frac_over_half - 0.2).abs() < 1e-6);
    let masked = visibility_error(&reference, &test, Some(&[false, false, true, false, false]));
    assert_eq!(masked.frac_over_half, 0.0);
    assert_eq!(
        masked.lines(),
        ["vis_mean_abs 0.0500", "vis_frac_over_half 0.0000"]
    );
}

#[test]
fn metrics_output_files_round_trip() {
    let dir = std::env::temp_dir().join(format!("antumbra-metrics-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let (w, h) = (8, 5);
    let img = gradient(w, h);
    output::write_exr(dir.join("ref.exr"), w, h, &img).unwrap();
    let back = image::open(dir.join("ref.exr")).unwrap().into_rgb32f();
    assert_eq!(back.dimensions(), (w, h));
    assert_eq!(
        back.as_raw().as_slice(),
        img.iter().flatten().copied().collect::<Vec<_>>().as_slice()
    );
    output::write_tonemapped_png(dir.join("ref.png"), w, h, &img, 0.01).unwrap();
    let png = image::open(dir.join("ref.png")).unwrap().into_rgb8();
    assert_eq!(png.as_raw(), &to_rgb8(&tonemap_display(&img, 0.01)));
    let c = compare_full(
        w,
        h,
        &img,
        &constant((w * h) as usize, [1.0; 3]),
        &CompareOptions::new(0.01),
    );
    output::write_heatmap_png(dir.join("rel.png"), w, h, &c.hdr_rel_map, 1.0, None).unwrap();
    output::write_flip_png(dir.join("flip.png"), w, h, &c.flip_map).unwrap();
    output::write_gray_png(dir.join("vis.png"), w, h, &c.flip_map).unwrap();
    assert!(output::write_exr(dir.join("bad.exr"), w + 1, h, &img).is_err());
    let _ = std::fs::remove_dir_all(&dir);
}
