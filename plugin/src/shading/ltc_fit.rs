//! The fit behind the LTC table (`ltc_table.bin`): for each perceptual roughness and view
//! angle, the linearly transformed cosine closest to this plugin's GGX lobe (`d_ggx` ×
//! `v_smith_ggx_correlated` × N·L, Fresnel = 1), and the lobe's magnitudes.
//!
//! Consumes nothing but [`super`]'s BRDF; produces table entries in the layout
//! `shading::area` reads. Run by `cargo run -p example_game -- fit-ltc` (which writes the
//! file); `docs/area-lights.md` documents it. Method (our own implementation of the paper's
//! description, Heitz et al. 2016 §4): the view is `(sin θ, 0, cos θ)`; the LTC is
//! `M = [X Y Z] · [m11 0 m13; 0 m22 0; 0 0 1]` with `Z` the lobe's mean direction projected
//! on the view plane and `Y = +y`; `(ln m11, ln m22, m13)` minimise the L³ distance
//! ∫|p − d|³ between the normalised lobe p and the LTC's density d, estimated with a fixed
//! stratified sample set drawn half from GGX's D·cos sampling and half from the LTC (the
//! mixture density), by Nelder–Mead, each view angle warm-started from the previous one.
//! Deterministic: the same code gives the same bytes.

use glam::{Mat3, Vec3};
use rayon::prelude::*;

use super::area::LTC_SIZE;
use super::{MIN_PERCEPTUAL_ROUGHNESS, d_ggx, v_smith_ggx_correlated};

/// Stratified samples per side for the error estimate (per distribution).
const FIT_SAMPLES: u32 = 24;
/// Stratified samples per side for the magnitudes and the mean direction.
const NORM_SAMPLES: u32 = 128;
/// Smallest N·V fitted (the last row).
const MIN_FIT_COS: f32 = 0.02;

/// The table row/column values: perceptual roughness of column `i`, N·V of row `j`.
pub fn entry_params(i: usize, j: usize) -> (f32, f32) {
    let m = (LTC_SIZE - 1) as f32;
    let r = (i as f32 / m).max(MIN_PERCEPTUAL_ROUGHNESS);
    let t = j as f32 / m;
    (r, (1.0 - t * t).max(MIN_FIT_COS))
}

struct Lobe {
    v: Vec3,
    alpha: f32,
    /// ∫ f·cos over the sphere (F = 1).
    norm: f32,
}

impl Lobe {
    /// f·cos (F = 1) toward unit `l`.
    fn eval(&self, l: Vec3) -> f32 {
        if l.z <= 0.0 {
            return 0.0;
        }
        let h = (self.v + l).normalize_or(Vec3::Z);
        d_ggx(h.z.max(0.0), self.alpha) * v_smith_ggx_correlated(self.v.z, l.z, self.alpha) * l.z
    }
    /// Direction and density of GGX's D(h)·(n·h) sampling at (u1, u2).
    fn sample(&self, u1: f32, u2: f32) -> Vec3 {
        let a = self
            .alpha
            .max(MIN_PERCEPTUAL_ROUGHNESS * MIN_PERCEPTUAL_ROUGHNESS);
        let cos_h = ((1.0 - u1) / (1.0 + (a * a - 1.0) * u1)).max(0.0).sqrt();
        let sin_h = (1.0 - cos_h * cos_h).max(0.0).sqrt();
        let phi = std::f32::consts::TAU * u2;
        let h = Vec3::new(sin_h * phi.cos(), sin_h * phi.sin(), cos_h);
        2.0 * self.v.dot(h) * h - self.v
    }
    fn pdf(&self, l: Vec3) -> f32 {
        let h = (self.v + l).normalize_or(Vec3::Z);
        let vh = self.v.dot(h).abs().max(1e-6);
        d_ggx(h.z.max(0.0), self.alpha) * h.z.max(0.0) / (4.0 * vh)
    }
}

struct Ltc {
    m: Mat3,
    inv: Mat3,
    det_inv: f32,
}

impl Ltc {
    fn new(frame: Mat3, p: [f32; 3]) -> Option<Ltc> {
        let s = Mat3::from_cols(
            Vec3::new(p[0].exp(), 0.0, 0.0),
            Vec3::new(0.0, p[1].exp(), 0.0),
            Vec3::new(p[2], 0.0, 1.0),
        );
        let m = frame * s;
        let inv = m.inverse();
        let det_inv = inv.determinant().abs();
        (det_inv.is_finite() && inv.is_finite()).then_some(Ltc { m, inv, det_inv })
    }
    fn density(&self, l: Vec3) -> f32 {
        let w = self.inv * l;
        let len = w.length();
        if len <= 0.0 {
            return 0.0;
        }
        let z = (w.z / len).max(0.0);
        z * std::f32::consts::FRAC_1_PI * self.det_inv / (len * len * len)
    }
    fn sample(&self, u1: f32, u2: f32) -> Vec3 {
        let r = u1.sqrt();
        let phi = std::f32::consts::TAU * u2;
        let o = Vec3::new(r * phi.cos(), r * phi.sin(), (1.0 - u1).max(0.0).sqrt());
        (self.m * o).normalize_or(Vec3::Z)
    }
}

fn stratum(k: u32, n: u32) -> (f32, f32) {
    (
        (((k % n) as f32) + 0.5) / n as f32,
        (((k / n) as f32) + 0.5) / n as f32,
    )
}

/// L³ error of the LTC `p` against the normalised lobe.
fn error(lobe: &Lobe, frame: Mat3, p: [f32; 3]) -> f32 {
    let Some(ltc) = Ltc::new(frame, p) else {
        return f32::INFINITY;
    };
    let n = FIT_SAMPLES * FIT_SAMPLES;
    let mut sum = 0.0f64;
    for k in 0..n {
        let (u1, u2) = stratum(k, FIT_SAMPLES);
        for l in [lobe.sample(u1, u2), ltc.sample(u1, u2)] {
            let target = lobe.eval(l) / lobe.norm;
            let d = ltc.density(l);
            let q = 0.5 * (lobe.pdf(l) + d);
            if q > 0.0 {
                sum += ((target - d).abs().powi(3) / q) as f64;
            }
        }
    }
    let e = (sum / (2 * n) as f64) as f32;
    if e.is_finite() { e } else { f32::INFINITY }
}

/// Nelder–Mead minimisation of `f` from `x0` with initial steps `step`.
fn nelder_mead(f: impl Fn([f32; 3]) -> f32, x0: [f32; 3], step: [f32; 3], iters: u32) -> [f32; 3] {
    let mut pts = [x0; 4];
    for (i, p) in pts.iter_mut().skip(1).enumerate() {
        p[i] += step[i];
    }
    let mut vals = pts.map(&f);
    let comb = |a: [f32; 3], b: [f32; 3], t: f32| {
        [
            a[0] + (b[0] - a[0]) * t,
            a[1] + (b[1] - a[1]) * t,
            a[2] + (b[2] - a[2]) * t,
        ]
    };
    for _ in 0..iters {
        let mut order = [0usize, 1, 2, 3];
        order.sort_by(|&a, &b| vals[a].total_cmp(&vals[b]));
        pts = order.map(|i| pts[i]);
        vals = order.map(|i| vals[i]);
        if (vals[3] - vals[0]).abs() <= 1e-7 * vals[0].abs().max(1e-12) {
            break;
        }
        let c = [0, 1, 2].map(|k| (pts[0][k] + pts[1][k] + pts[2][k]) / 3.0);
        let r = comb(c, pts[3], -1.0);
        let fr = f(r);
        if fr < vals[0] {
            let e = comb(c, pts[3], -2.0);
            let fe = f(e);
            (pts[3], vals[3]) = if fe < fr { (e, fe) } else { (r, fr) };
        } else if fr < vals[2] {
            (pts[3], vals[3]) = (r, fr);
        } else {
            let ct = comb(c, pts[3], 0.5);
            let fc = f(ct);
            if fc < vals[3] {
                (pts[3], vals[3]) = (ct, fc);
            } else {
                for i in 1..4 {
                    pts[i] = comb(pts[0], pts[i], 0.5);
                    vals[i] = f(pts[i]);
                }
            }
        }
    }
    let best = (0..4).min_by(|&a, &b| vals[a].total_cmp(&vals[b])).unwrap();
    pts[best]
}

/// One fitted entry and the parameters to warm-start the next view angle from.
pub fn fit_entry(i: usize, j: usize, start: Option<[f32; 3]>) -> ([f32; 8], [f32; 3]) {
    let (r, cos_v) = entry_params(i, j);
    let alpha = r * r;
    let v = Vec3::new((1.0 - cos_v * cos_v).max(0.0).sqrt(), 0.0, cos_v);
    let mut lobe = Lobe {
        v,
        alpha,
        norm: 1.0,
    };
    // Magnitudes and the mean direction, by GGX importance sampling.
    let (mut n1, mut n2, mut mean) = (0.0f64, 0.0f64, Vec3::ZERO);
    let count = NORM_SAMPLES * NORM_SAMPLES;
    for k in 0..count {
        let (u1, u2) = stratum(k, NORM_SAMPLES);
        let l = lobe.sample(u1, u2);
        let pdf = lobe.pdf(l);
        let f = lobe.eval(l);
        if pdf <= 0.0 || f <= 0.0 {
            continue;
        }
        let w = f / pdf;
        let h = (v + l).normalize_or(Vec3::Z);
        let fc = (1.0 - v.dot(h)).clamp(0.0, 1.0).powi(5);
        n1 += (w * (1.0 - fc)) as f64;
        n2 += (w * fc) as f64;
        mean += l * w;
    }
    let (n1, n2) = ((n1 / count as f64) as f32, (n2 / count as f64) as f32);
    lobe.norm = (n1 + n2).max(1e-12);
    let z = Vec3::new(mean.x, 0.0, mean.z).normalize_or(Vec3::Z);
    let frame = Mat3::from_cols(Vec3::new(z.z, 0.0, -z.x), Vec3::Y, z);
    let x0 = start.unwrap_or([alpha.max(1e-4).ln(), alpha.max(1e-4).ln(), 0.0]);
    let scale = x0[0].exp();
    let p = nelder_mead(
        |p| error(&lobe, frame, p),
        x0,
        [0.2, 0.2, 0.1 * scale.max(0.01)],
        400,
    );
    let ltc = Ltc::new(frame, p).expect("the fit keeps the matrix invertible");
    let inv = ltc.inv * (1.0 / ltc.inv.z_axis.z);
    let entry = [
        inv.x_axis.x,
        inv.z_axis.x,
        inv.y_axis.y,
        inv.x_axis.z,
        n1,
        n2,
        0.0,
        0.0,
    ];
    (entry, p)
}

/// Column `i` of the table (every view angle, warm-started in order).
pub fn fit_column(i: usize) -> Vec<[f32; 8]> {
    let mut start = None;
    (0..LTC_SIZE)
        .map(|j| {
            let (e, p) = fit_entry(i, j, start);
            start = Some(p);
            e
        })
        .collect()
}

/// The whole table in file order (row j major), columns fitted in parallel.
pub fn fit_table() -> Vec<[f32; 8]> {
    let columns: Vec<Vec<[f32; 8]>> = (0..LTC_SIZE).into_par_iter().map(fit_column).collect();
    let mut out = Vec::with_capacity(LTC_SIZE * LTC_SIZE);
    for j in 0..LTC_SIZE {
        for column in &columns {
            out.push(column[j]);
        }
    }
    out
}

/// The table file's bytes (little-endian f32).
pub fn table_bytes(table: &[[f32; 8]]) -> Vec<u8> {
    table
        .iter()
        .flat_map(|e| e.iter().flat_map(|x| x.to_le_bytes()))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The committed table is this fit's output: the first view angles of two columns are
    /// refitted and compared bit for bit.
    #[test]
    fn the_committed_table_is_the_documented_fit() {
        let table = super::super::area::ltc_table();
        for i in [20usize, 50] {
            let mut start = None;
            for j in 0..3 {
                let (e, p) = fit_entry(i, j, start);
                start = Some(p);
                let t = table[j * LTC_SIZE + i];
                let got = [t[0].to_array(), t[1].to_array()].concat();
                assert_eq!(got.as_slice(), e.as_slice(), "entry ({i}, {j})");
            }
        }
    }
}
