//! Photometric unit conventions, written down once.
//!
//! Consumes plain `f32` quantities (lumens, candela, metres, cosines, EV100) and produces the
//! converted quantity. Nothing here knows about ECS or the GPU; `light::LuminousIntensity` and
//! `shading::exposure_from_ev100` follow the same conventions and the tests check they agree.
//!
//! | quantity | unit | meaning |
//! | --- | --- | --- |
//! | luminous flux Φ | lumen (lm) | total visible power a source emits |
//! | luminous intensity I | candela (cd = lm/sr) | flux per solid angle in one direction |
//! | illuminance E | lux (lx = lm/m²) | flux arriving per area of a surface |
//! | luminance L | nit (cd/m²) | intensity per projected area; what a camera pixel measures |
//! | exposure | EV100 | camera setting; 0 EV100 = f/1, 1 s at ISO 100 |
//!
//! **Point lights** emit isotropically: `I = Φ / 4π`.
//!
//! **Spot lights, this project's convention**: a spot's lumens are spread over the *whole*
//! sphere exactly like a point light (`I = Φ / 4π`) and the cone only masks. Narrowing the cone
//! therefore dims nothing and brightens nothing inside it, so an artist can tune the cone angle
//! without the exposure of the lit area jumping. The physically "all the lumens go into the
//! cone" reading is available as [`spot_cd_from_lm_in_cone`] for importers whose source data
//! means that (e.g. a manufacturer's beam lumens).

use std::f32::consts::PI;

/// Solid angle of the whole sphere, sr.
pub const SPHERE_SR: f32 = 4.0 * PI;
/// ISO arithmetic sensitivity of the EV100 scale.
pub const ISO_S: f32 = 100.0;
/// Reflected-light meter calibration constant (Canon, Nikon, Sekonic use 12.5).
pub const METER_K: f32 = 12.5;
/// Lens transmission × vignetting factor of the saturation-based sensitivity model.
pub const LENS_Q: f32 = 0.65;

/// Point light: intensity from flux, `I = Φ / 4π` (cd).
pub fn point_cd_from_lm(lm: f32) -> f32 {
    lm / SPHERE_SR
}

/// Point light: flux from intensity, `Φ = 4π · I` (lm).
pub fn point_lm_from_cd(cd: f32) -> f32 {
    cd * SPHERE_SR
}

/// Spot light under this project's convention (lumens over the whole sphere, the cone masks):
/// `I = Φ / 4π`, independent of the cone angle. Same as [`point_cd_from_lm`] on purpose.
pub fn spot_cd_from_lm(lm: f32) -> f32 {
    lm / SPHERE_SR
}

/// Inverse of [`spot_cd_from_lm`]: `Φ = 4π · I`. Note the spot actually *emits* only the part
/// of this inside its cone, [`spot_lm_in_cone_from_cd`].
pub fn spot_lm_from_cd(cd: f32) -> f32 {
    cd * SPHERE_SR
}

/// Solid angle of a cone of half-angle `outer_rad`: `Ω = 2π(1 − cos θ)` (sr).
pub fn cone_solid_angle(outer_rad: f32) -> f32 {
    2.0 * PI * (1.0 - outer_rad.cos())
}

/// Alternative spot convention, "all the lumens go into the cone": `I = Φ / (2π(1 − cos θ))`.
///
/// Use it when converting data whose lumens were measured inside the beam. Narrow cones get
/// very bright (a 10° half-angle is ≈ 66× the isotropic intensity). `outer_rad` must be in
/// (0, π]; at 0 the result is infinite, as the physics says.
pub fn spot_cd_from_lm_in_cone(lm: f32, outer_rad: f32) -> f32 {
    lm / cone_solid_angle(outer_rad)
}

/// Flux a uniform spot of intensity `cd` emits inside its cone: `Φ = I · 2π(1 − cos θ)`.
pub fn spot_lm_in_cone_from_cd(cd: f32, outer_rad: f32) -> f32 {
    cd * cone_solid_angle(outer_rad)
}

/// Illuminance from a punctual source: `E = I · cos α / d²` (lx), with `cos_incidence` the
/// cosine between the surface normal and the direction to the light (clamped at 0).
pub fn lux_from_cd(cd: f32, distance_m: f32, cos_incidence: f32) -> f32 {
    cd * cos_incidence.max(0.0) / (distance_m * distance_m)
}

/// Illuminance of flux spread evenly over an area: `E = Φ / A` (lx = lm/m²).
pub fn lux_from_lm_over_area(lm: f32, area_m2: f32) -> f32 {
    lm / area_m2
}

/// Luminance of a Lambertian surface of albedo `reflectance` under illuminance `lux`:
/// `L = ρ · E / π` (nits). A Lambertian emitter's exitance is `M = π L`, hence the π.
pub fn nits_from_lux_lambertian(lux: f32, reflectance: f32) -> f32 {
    reflectance * lux / PI
}

/// Luminance of a uniformly glowing flat emitter of intensity `cd` (measured along its normal)
/// and area `area_m2`: `L = I / A` (nits).
pub fn nits_from_cd_over_area(cd: f32, area_m2: f32) -> f32 {
    cd / area_m2
}

/// Luminance that just saturates the sensor at `ev100`: `L_max = 78 / (S · q) · 2^EV100`, with
/// S = 100 and q = 0.65, i.e. `1.2 · 2^EV100` nits.
pub fn max_luminance_from_ev100(ev100: f32) -> f32 {
    78.0 / (ISO_S * LENS_Q) * 2f32.powf(ev100)
}

/// Exposure scale that maps `L_max` to 1.0: `1 / (1.2 · 2^EV100)`. Matches
/// `shading::exposure_from_ev100`.
pub fn exposure_from_ev100(ev100: f32) -> f32 {
    1.0 / max_luminance_from_ev100(ev100)
}

/// EV100 a reflected-light meter picks for a scene of average luminance `avg_nits`:
/// `EV100 = log2(L_avg · S / K)` with K = 12.5. Returns −∞ for 0 nits.
pub fn ev100_from_average_luminance(avg_nits: f32) -> f32 {
    (avg_nits * ISO_S / METER_K).log2()
}

/// EV100 of physical camera settings: `log2(N² / t · 100 / S)` for f-number `aperture`,
/// shutter time `shutter_s` and ISO `iso`.
pub fn ev100_from_camera(aperture: f32, shutter_s: f32, iso: f32) -> f32 {
    (aperture * aperture / shutter_s * ISO_S / iso).log2()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: f32, b: f32, rel: f32) -> bool {
        (a - b).abs() <= rel * b.abs().max(1e-30)
    }

    #[test]
    fn point_lumens_candela() {
        // 800 lm / (4π) = 800 / 12.566371 = 63.661977 cd.
        assert!(close(point_cd_from_lm(800.0), 63.661_977, 1e-6));
        assert!(close(point_lm_from_cd(63.661_977), 800.0, 1e-6));
        // The light component uses the same convention.
        let i = crate::light::LuminousIntensity::Lumens(800.0);
        assert!(close(i.candela(), point_cd_from_lm(800.0), 1e-7));
    }

    #[test]
    fn spot_project_convention_ignores_cone() {
        // Same as a point light: 1000 lm → 79.577472 cd, whatever the cone.
        assert!(close(spot_cd_from_lm(1000.0), 79.577_47, 1e-6));
        assert!(close(spot_lm_from_cd(79.577_47), 1000.0, 1e-6));
    }

    #[test]
    fn spot_lumens_in_cone() {
        // 60° half-angle: Ω = 2π(1 − 0.5) = π sr, so 1000 lm → 1000/π = 318.30989 cd.
        let o = 60f32.to_radians();
        assert!(close(cone_solid_angle(o), PI, 1e-6));
        assert!(close(spot_cd_from_lm_in_cone(1000.0, o), 318.309_89, 1e-5));
        assert!(close(spot_lm_in_cone_from_cd(318.309_89, o), 1000.0, 1e-5));
        // A hemisphere (90°) is 2π sr: 1000 lm → 159.15494 cd, twice the isotropic 79.577 cd.
        let h = spot_cd_from_lm_in_cone(1000.0, 90f32.to_radians());
        assert!(close(h, 159.154_94, 1e-5));
        assert!(close(h, 2.0 * spot_cd_from_lm(1000.0), 1e-5));
    }

    #[test]
    fn lux_and_nits() {
        // 100 cd at 2 m, normal incidence: 100 / 4 = 25 lx; at 60° incidence half that.
        assert!(close(lux_from_cd(100.0, 2.0, 1.0), 25.0, 1e-7));
        assert!(close(lux_from_cd(100.0, 2.0, 0.5), 12.5, 1e-7));
        assert_eq!(lux_from_cd(100.0, 2.0, -0.3), 0.0);
        // 500 lm over 2 m² = 250 lx.
        assert!(close(lux_from_lm_over_area(500.0, 2.0), 250.0, 1e-7));
        // White paper (ρ 0.8) under 500 lx: 0.8·500/π = 127.32395 nits.
        assert!(close(
            nits_from_lux_lambertian(500.0, 0.8),
            127.323_95,
            1e-6
        ));
        // A 0.25 m² panel of 1000 cd: 4000 nits.
        assert!(close(nits_from_cd_over_area(1000.0, 0.25), 4000.0, 1e-7));
    }

    #[test]
    fn ev100_exposure() {
        // 78 / (100 · 0.65) = 1.2 exactly: EV 0 saturates at 1.2 nits, EV 10 at 1228.8 nits.
        assert!(close(max_luminance_from_ev100(0.0), 1.2, 1e-6));
        assert!(close(max_luminance_from_ev100(10.0), 1228.8, 1e-6));
        assert!(close(exposure_from_ev100(10.0), 1.0 / 1228.8, 1e-6));
        for ev in [-4.0, 0.0, 3.5, 15.0] {
            let ours = exposure_from_ev100(ev);
            assert!(close(ours, crate::shading::exposure_from_ev100(ev), 1e-6));
        }
        // L_avg = 125 nits: log2(125 · 100 / 12.5) = log2(1000) = 9.9657843.
        assert!(close(ev100_from_average_luminance(125.0), 9.965_784, 1e-6));
        // L_avg = 0.125 nits → log2(1) = 0.
        assert_eq!(ev100_from_average_luminance(0.125), 0.0);
        // Sunny 16: f/16, 1/100 s, ISO 100 → log2(256 · 100) = 14.643856.
        assert!(close(
            ev100_from_camera(16.0, 0.01, 100.0),
            14.643_856,
            1e-6
        ));
        // f/1, 1 s, ISO 100 is EV 0 by definition.
        assert_eq!(ev100_from_camera(1.0, 1.0, 100.0), 0.0);
    }
}
