//! The fit behind the LTC table (`ltc_table.bin`): for each perceptual roughness and view
//! angle, the linearly transformed cosine closest to this plugin's GGX lobe (`d_ggx` ×
//! `v_smith_ggx_correlated` × N·L, Fresnel = 1), and the lobe's magnitudes.
//!
//! Consumes nothing but [`super`]'s BRDF; produces table entries in the layout
//! `shading::area` reads. Run by `cargo run -p example_game -- fit-ltc` (which writes the
//! file); `docs/area-lights.md` documents it. Method (our own implementation of the paper's
//! description, Heitz et al. 2016 §4): the view is `(sin θ, 0, cos θ)`; the LTC is
//! `M = [X Y Z] · [m11 0 m13; 0 m22 0; 0 0 1]` with `Z` the lobe's mean direction projected
//! on the view plane and `Y = +y`, and the shaded density is a **mixture**
//! (1 − w)·LTC + w·cos/π: the cosine part costs nothing to shade (its polygon integral is the
//! diffuse form factor, computed anyway) and gives rough lobes the tail one LTC cannot have
//! (an LTC with m13 ≠ 0 is exactly zero near the horizon on the view's side, where GGX at
//! roughness 0.6 still has 3–5 % of its peak).
//!
//! Two stages per entry, each view angle warm-started from the previous one:
//! 1. the paper's fit: `(ln m11, ln m22, m13)` minimise the L³ distance ∫|p − d|³ between the
//!    normalised lobe p and the LTC's density d, estimated with a fixed stratified sample set
//!    drawn half from GGX's D·cos sampling and half from the LTC (the mixture density);
//! 2. what shading needs: starting from stage 1 (w = 0) and from the previous view angle's
//!    result, `(ln m11, ln m22, m13, w)` minimise the error of the *polygon integrals* the
//!    shader computes ([`super::area::lobe_form_factors`]) over [`FIT_QUADS`] seeded quads
//!    around the point (half anywhere in the hemisphere, near the horizon and straddling it,
//!    half inside the lobe; small and large), against the lobe's integrals over the same quads
//!    by GGX importance sampling: Σ|L − I| / ΣI. The result is kept only if it also beats
//!    stage 1 on a second, independent quad set; otherwise the entry is stage 1's (w = 0).
//!
//! Both by Nelder–Mead. Deterministic: the same code gives the same bytes.

use glam::{Mat3, Vec3, Vec4};
use rayon::prelude::*;

use super::area::{LTC_SIZE, any_tangent, lobe_form_factors};
use super::{MIN_PERCEPTUAL_ROUGHNESS, d_ggx, v_smith_ggx_correlated};

/// Stratified samples per side for the error estimate (per distribution).
const FIT_SAMPLES: u32 = 24;
/// Stratified samples per side for the magnitudes and the mean direction.
const NORM_SAMPLES: u32 = 128;
/// Smallest N·V fitted (the last row).
const MIN_FIT_COS: f32 = 0.02;
/// Quads of the polygon-integral stage.
pub const FIT_QUADS: usize = 256;
/// Seeds of the training and the checking quad sets.
const TRAIN_SEED: u64 = 0x9E37_79B9_7F4A_7C15;
const CHECK_SEED: u64 = 0xD1B5_4A32_D192_ED03;
/// Stratified GGX samples per side for the quads' reference integrals.
const QUAD_SAMPLES: u32 = 64;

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
fn nelder_mead<const N: usize>(
    f: impl Fn([f32; N]) -> f32,
    x0: [f32; N],
    step: [f32; N],
    iters: u32,
) -> [f32; N] {
    let mut pts: Vec<[f32; N]> = vec![x0; N + 1];
    for (i, p) in pts.iter_mut().skip(1).enumerate() {
        p[i] += step[i];
    }
    let mut vals: Vec<f32> = pts.iter().map(|&p| f(p)).collect();
    let comb = |a: [f32; N], b: [f32; N], t: f32| -> [f32; N] {
        std::array::from_fn(|k| a[k] + (b[k] - a[k]) * t)
    };
    for _ in 0..iters {
        let mut order: Vec<usize> = (0..=N).collect();
        order.sort_by(|&a, &b| vals[a].total_cmp(&vals[b]));
        pts = order.iter().map(|&i| pts[i]).collect();
        vals = order.iter().map(|&i| vals[i]).collect();
        if (vals[N] - vals[0]).abs() <= 1e-7 * vals[0].abs().max(1e-12) {
            break;
        }
        let c: [f32; N] =
            std::array::from_fn(|k| pts[..N].iter().map(|p| p[k]).sum::<f32>() / N as f32);
        let r = comb(c, pts[N], -1.0);
        let fr = f(r);
        if fr < vals[0] {
            let e = comb(c, pts[N], -2.0);
            let fe = f(e);
            (pts[N], vals[N]) = if fe < fr { (e, fe) } else { (r, fr) };
        } else if fr < vals[N - 1] {
            (pts[N], vals[N]) = (r, fr);
        } else {
            let ct = comb(c, pts[N], 0.5);
            let fc = f(ct);
            if fc < vals[N] {
                (pts[N], vals[N]) = (ct, fc);
            } else {
                for i in 1..=N {
                    pts[i] = comb(pts[0], pts[i], 0.5);
                    vals[i] = f(pts[i]);
                }
            }
        }
    }
    let best = (0..=N)
        .min_by(|&a, &b| vals[a].total_cmp(&vals[b]))
        .unwrap();
    pts[best]
}

/// The stage-2 parameters: `ln m11, ln m22, m13` of the LTC and the cosine's weight `w`.
pub type Params = [f32; 4];

/// A quad of the polygon stage, in the LTC frame (x toward the view, z the normal), facing
/// the shading point at the origin.
struct Quad {
    center: Vec3,
    /// Unit direction from the origin to the centre (the plane's normal).
    axis: Vec3,
    t: Vec3,
    b: Vec3,
    half: f32,
}

impl Quad {
    /// Corner `k`, counter-clockwise around the emission direction −axis.
    fn vertex(&self, k: u32) -> Vec3 {
        let sx = if k == 0 || k == 3 { 1.0 } else { -1.0 };
        let sy = if k < 2 { 1.0 } else { -1.0 };
        self.center + self.t * (sx * self.half) + self.b * (sy * self.half)
    }
    /// Whether the ray from the origin along unit `l` hits the quad.
    fn hit(&self, l: Vec3) -> bool {
        let c = l.dot(self.axis);
        if c <= 0.0 {
            return false;
        }
        let q = l * (self.center.dot(self.axis) / c) - self.center;
        q.dot(self.t).abs() <= self.half && q.dot(self.b).abs() <= self.half
    }
}

/// A seeded quad set for `lobe`: half with centres uniform in z over the hemisphere (more of
/// them near the horizon than a cosine would put), half with centres drawn from the lobe
/// itself (so narrow lobes are seen by many quads, not a handful); 1–4 m away, half sizes
/// 0.02–1.5 m (log-uniform), spun at random. A seeded xorshift: every run sees the same set.
fn fit_quads(seed: u64, lobe: &Lobe) -> Vec<Quad> {
    let mut state = seed;
    let mut next = move || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state >> 40) as f32 / (1u64 << 24) as f32
    };
    (0..FIT_QUADS)
        .map(|k| {
            let axis = if k % 2 == 0 {
                let z = 0.02 + 0.98 * next();
                let phi = std::f32::consts::TAU * next();
                let s = (1.0 - z * z).max(0.0).sqrt();
                Vec3::new(s * phi.cos(), s * phi.sin(), z)
            } else {
                let (u1, u2) = (next(), next());
                lobe.sample(u1, u2).normalize_or(Vec3::Z)
            };
            let distance = 1.0 + 3.0 * next();
            let half = 0.02 * 75f32.powf(next());
            let spin = std::f32::consts::TAU * next();
            let t0 = any_tangent(axis);
            let t = t0 * spin.cos() + axis.cross(t0) * spin.sin();
            Quad {
                center: axis * distance,
                axis,
                t,
                b: axis.cross(t),
                half,
            }
        })
        .collect()
}

/// The normalised lobe's integral over each quad (GGX importance sampling).
fn quad_integrals(lobe: &Lobe, quads: &[Quad]) -> Vec<f32> {
    let mut sums = vec![0.0f64; quads.len()];
    let count = QUAD_SAMPLES * QUAD_SAMPLES;
    for k in 0..count {
        let (u1, u2) = stratum(k, QUAD_SAMPLES);
        let l = lobe.sample(u1, u2);
        let pdf = lobe.pdf(l);
        let f = lobe.eval(l);
        if pdf <= 0.0 || f <= 0.0 {
            continue;
        }
        let w = (f / pdf / lobe.norm) as f64;
        for (sum, q) in sums.iter_mut().zip(quads) {
            if q.hit(l) {
                *sum += w;
            }
        }
    }
    sums.iter().map(|s| (s / count as f64) as f32).collect()
}

/// The table's normalised inverse matrix `a b c d` of the LTC `p` in `frame`.
fn table_matrix(frame: Mat3, p: [f32; 3]) -> Option<Vec4> {
    let ltc = Ltc::new(frame, p)?;
    let inv = ltc.inv * (1.0 / ltc.inv.z_axis.z);
    let m = Vec4::new(inv.x_axis.x, inv.z_axis.x, inv.y_axis.y, inv.x_axis.z);
    m.is_finite().then_some(m)
}

/// The polygon stage's error of the mixture `p`: Σ|L − I| / ΣI over the quads.
fn polygon_error(frame: Mat3, p: Params, quads: &[Quad], reference: &[f32]) -> f32 {
    let w = p[3];
    if !(0.0..=1.0).contains(&w) {
        return f32::INFINITY;
    }
    let Some(m) = table_matrix(frame, [p[0], p[1], p[2]]) else {
        return f32::INFINITY;
    };
    let (mut err, mut total) = (0.0f64, 0.0f64);
    for (q, &i) in quads.iter().zip(reference) {
        let (_, l) = lobe_form_factors(m, w, 4, |k| q.vertex(k));
        err += (l - i).abs() as f64;
        total += i as f64;
    }
    let e = (err / total.max(1e-30)) as f32;
    if e.is_finite() { e } else { f32::INFINITY }
}

/// Stage 2 from `starts` (the first is stage 1's single LTC): the best of a Nelder–Mead run
/// from each on the training quads, kept only if it also beats the single LTC on a second,
/// independent quad set (so a fit to a handful of quads cannot make the table worse).
fn fit_polygons(frame: Mat3, lobe: &Lobe, starts: &[Params]) -> Params {
    let train = fit_quads(TRAIN_SEED, lobe);
    let check = fit_quads(CHECK_SEED, lobe);
    let (train_ref, check_ref) = (quad_integrals(lobe, &train), quad_integrals(lobe, &check));
    let f = |p: Params| polygon_error(frame, p, &train, &train_ref);
    let single = starts[0];
    let mut best = (single, f(single));
    for &x0 in starts {
        let scale = x0[0].exp().max(0.01);
        let w_step = if x0[3] > 0.5 { -0.05 } else { 0.05 };
        let p = nelder_mead(f, x0, [0.1, 0.1, 0.05 * scale, w_step], 300);
        let e = f(p);
        if e < best.1 {
            best = (p, e);
        }
    }
    let checked = |p: Params| polygon_error(frame, p, &check, &check_ref);
    if checked(best.0) < checked(single) {
        best.0
    } else {
        single
    }
}

/// What the next view angle starts from: stage 1's and stage 2's parameters.
pub type Start = ([f32; 3], Params);

/// One fitted entry and the parameters to warm-start the next view angle from.
pub fn fit_entry(i: usize, j: usize, start: Option<Start>) -> ([f32; 8], Start) {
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
    let x0 = start.map_or([alpha.max(1e-4).ln(), alpha.max(1e-4).ln(), 0.0], |s| s.0);
    let scale = x0[0].exp();
    let p = nelder_mead(
        |p| error(&lobe, frame, p),
        x0,
        [0.2, 0.2, 0.1 * scale.max(0.01)],
        400,
    );
    let single = [p[0], p[1], p[2], 0.0];
    // The first row has no previous result: it also starts from two cosine weights, so rough
    // lobes at normal incidence find the mixture the next rows continue.
    let mixed = match start {
        Some((_, previous)) => fit_polygons(frame, &lobe, &[single, previous]),
        None => fit_polygons(
            frame,
            &lobe,
            &[single, [p[0], p[1], p[2], 0.3], [p[0], p[1], p[2], 0.6]],
        ),
    };
    let m = table_matrix(frame, [mixed[0], mixed[1], mixed[2]])
        .expect("the fit keeps the matrix invertible");
    let entry = [m.x, m.y, m.z, m.w, n1, n2, mixed[3], 0.0];
    (entry, (p, mixed))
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

    /// The polygon stage never loses to the single LTC it starts from, and at roughness 0.6
    /// (where one LTC has no tail on the view's side) it cuts the quads' error by more than
    /// half (measured at this entry: see docs/area-lights.md).
    #[test]
    fn the_mixture_beats_the_single_ltc_on_polygon_integrals() {
        let (i, j) = (38usize, 40usize);
        let (entry, (single, mixed)) = fit_entry(i, j, None);
        let (r, cos_v) = entry_params(i, j);
        let v = Vec3::new((1.0 - cos_v * cos_v).sqrt(), 0.0, cos_v);
        let mut lobe = Lobe {
            v,
            alpha: r * r,
            norm: 1.0,
        };
        lobe.norm = entry[4] + entry[5];
        let z = {
            // The same frame as the fit: recompute the mean direction.
            let mut mean = Vec3::ZERO;
            for k in 0..NORM_SAMPLES * NORM_SAMPLES {
                let (u1, u2) = stratum(k, NORM_SAMPLES);
                let l = lobe.sample(u1, u2);
                let (pdf, f) = (lobe.pdf(l), lobe.eval(l));
                if pdf > 0.0 && f > 0.0 {
                    mean += l * (f / pdf);
                }
            }
            Vec3::new(mean.x, 0.0, mean.z).normalize()
        };
        let frame = Mat3::from_cols(Vec3::new(z.z, 0.0, -z.x), Vec3::Y, z);
        let quads = fit_quads(CHECK_SEED, &lobe);
        let reference = quad_integrals(&lobe, &quads);
        let error = |p| polygon_error(frame, p, &quads, &reference);
        let (before, after) = (error([single[0], single[1], single[2], 0.0]), error(mixed));
        assert!(mixed[3] > 0.05, "cosine weight {}", mixed[3]);
        assert!(after < 0.5 * before, "polygon error {before} → {after}");
    }
}
