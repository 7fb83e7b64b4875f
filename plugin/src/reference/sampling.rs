//! Deterministic random numbers and light-source sample patterns for the reference tracer.
//!
//! Consumes a pixel/light seed and a sample count; produces stratified points on the unit
//! square and the directions they map to inside a cone (the solid angle a spherical light or
//! the sun subtends). Everything here is pure and allocation-free, so a pixel's samples depend
//! only on (pixel, light, sample count): images are bit-identical across runs and thread counts.

use glam::Vec3;

/// PCG32 (O'Neill's `pcg32_random_r`, XSH-RR output). Own implementation rather than a crate:
/// it is 20 lines, and the reference must never change its sequence under a dependency bump.
#[derive(Clone, Debug)]
pub struct Pcg32 {
    state: u64,
    inc: u64,
}

impl Pcg32 {
    const MUL: u64 = 6_364_136_223_846_793_005;

    /// A generator whose stream is chosen by `seed` (both state and stream are derived from it
    /// through SplitMix64, so neighbouring seeds give unrelated sequences).
    pub fn new(seed: u64) -> Self {
        let mut s = seed;
        let state = splitmix64(&mut s);
        let inc = (splitmix64(&mut s) << 1) | 1;
        let mut rng = Self { state: 0, inc };
        rng.next_u32();
        rng.state = rng.state.wrapping_add(state);
        rng.next_u32();
        rng
    }

    pub fn next_u32(&mut self) -> u32 {
        let old = self.state;
        self.state = old.wrapping_mul(Self::MUL).wrapping_add(self.inc);
        let xorshifted = (((old >> 18) ^ old) >> 27) as u32;
        let rot = (old >> 59) as u32;
        xorshifted.rotate_right(rot)
    }

    /// Uniform in [0, 1): the top 24 bits, so the value is exactly representable and never 1.
    pub fn next_f32(&mut self) -> f32 {
        (self.next_u32() >> 8) as f32 * (1.0 / 16_777_216.0)
    }
}

fn splitmix64(s: &mut u64) -> u64 {
    *s = s.wrapping_add(0x9E37_79B9_7F4A_7C15);
    let mut z = *s;
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// Seed for pixel (x, y) and light `light`: distinct for every triple.
pub fn pixel_seed(x: u32, y: u32, light: u32) -> u64 {
    ((y as u64) << 40) ^ ((x as u64) << 16) ^ (light as u64) ^ 0xA5A5_0000_0000_0000
}

/// Van der Corput radical inverse in base 2 (bit reversal).
fn radical_inverse_2(i: u32) -> f32 {
    (i.reverse_bits() >> 8) as f32 * (1.0 / 16_777_216.0)
}

/// Sample `i` of `n` of a jittered Hammersley set with a Cranley–Patterson rotation `rot` in v.
///
/// u is stratified into n equal strata (one jittered sample each); v is the van der Corput
/// sequence shifted by `rot`. For n a power of two the unrotated set is a (0, m, 2)-net, so
/// it is stratified in every elementary box of area 1/n (including the √n × √n grid when n is
/// a power of four); jittering u inside its stratum keeps that property.
pub fn stratified_2d(i: u32, n: u32, jitter_u: f32, rot: f32) -> (f32, f32) {
    let u = (i as f32 + jitter_u) / n as f32;
    let v = radical_inverse_2(i) + rot;
    (u.min(1.0 - f32::EPSILON), v - v.floor())
}

/// Shirley–Chiu concentric map from the unit square to the unit disc. Area-preserving, and it
/// maps strata to compact cells, so stratification survives the mapping.
pub fn concentric_disc(u: f32, v: f32) -> (f32, f32) {
    let a = 2.0 * u - 1.0;
    let b = 2.0 * v - 1.0;
    if a == 0.0 && b == 0.0 {
        return (0.0, 0.0);
    }
    let (r, phi) = if a.abs() > b.abs() {
        (a, std::f32::consts::FRAC_PI_4 * (b / a))
    } else {
        (
            b,
            std::f32::consts::FRAC_PI_2 - std::f32::consts::FRAC_PI_4 * (a / b),
        )
    };
    (r * phi.cos(), r * phi.sin())
}

/// Any two unit vectors completing `w` to a right-handed orthonormal basis (Duff et al. 2017,
/// branchless and continuous except at w.z = −1's sign flip).
pub fn orthonormal_basis(w: Vec3) -> (Vec3, Vec3) {
    let sign = 1f32.copysign(w.z);
    let a = -1.0 / (sign + w.z);
    let b = w.x * w.y * a;
    (
        Vec3::new(1.0 + sign * w.x * w.x * a, sign * b, -sign * w.x),
        Vec3::new(b, sign + w.y * w.y * a, -w.y),
    )
}

/// Maps a square sample to a direction uniformly distributed in solid angle inside the cone
/// of unit axis `w` whose half-angle has sine `sin_max` (and cosine `cos_max`).
///
/// Uniform in solid angle is what "fraction of the source that is visible" means for a
/// uniformly bright sphere or sun disc. `1 − cos θ` is computed as `sin²/(1 + cos)` because
/// for the sun's 0.27° half-angle `1 − cos` in f32 would be mostly rounding error.
pub fn sample_cone(w: Vec3, sin_max: f32, cos_max: f32, u: f32, v: f32) -> Vec3 {
    let (dx, dy) = concentric_disc(u, v);
    let r2 = dx * dx + dy * dy;
    if r2 == 0.0 {
        return w;
    }
    let one_minus_cos_max = sin_max * sin_max / (1.0 + cos_max);
    let one_minus_cos = r2 * one_minus_cos_max;
    let cos_t = 1.0 - one_minus_cos;
    // sin² = (1 − cos)(1 + cos), again without cancellation.
    let sin_t = (one_minus_cos * (2.0 - one_minus_cos)).max(0.0).sqrt();
    let r = r2.sqrt();
    let (t, b) = orthonormal_basis(w);
    (w * cos_t + t * (dx / r * sin_t) + b * (dy / r * sin_t)).normalize()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rng_is_deterministic_and_uniform() {
        let mut a = Pcg32::new(7);
        let mut b = Pcg32::new(7);
        let mut sum = 0.0;
        for _ in 0..10_000 {
            let x = a.next_f32();
            assert_eq!(x, b.next_f32());
            assert!((0.0..1.0).contains(&x));
            sum += x as f64;
        }
        assert!((sum / 10_000.0 - 0.5).abs() < 0.01);
        assert_ne!(Pcg32::new(1).next_u32(), Pcg32::new(2).next_u32());
    }

    #[test]
    fn cone_samples_stay_inside_the_cone() {
        let w = Vec3::new(0.3, -0.8, 0.52).normalize();
        let half = 0.2f32;
        let (s, c) = half.sin_cos();
        let mut max_angle = 0.0f32;
        for i in 0..256 {
            let (u, v) = stratified_2d(i, 256, 0.5, 0.3);
            let d = sample_cone(w, s, c, u, v);
            assert!((d.length() - 1.0).abs() < 1e-5);
            max_angle = max_angle.max(d.dot(w).clamp(-1.0, 1.0).acos());
        }
        assert!(
            max_angle <= half + 1e-4 && max_angle > 0.9 * half,
            "{max_angle}"
        );
    }
}
