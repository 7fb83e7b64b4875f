//! Image-based specular light: the split-sum approximation (Karis 2013, "Real Shading in
//! Unreal Engine 4"; Filament's `cmgen` and Bevy's environment map light do the same).
//!
//! Consumes perceptual roughness, N·V and radiance lookups; produces GGX importance samples,
//! the DFG term (the BRDF integrated against a white environment, split into the parts scaled
//! by F0 and by F90), the prefiltered radiance of one direction, the mip level a roughness reads
//! and the reflected radiance `prefiltered · (F0·A + F90·B)`. Mirrored in
//! `render/shaders/ibl.inc.wgsl` (same names and steps; `tests/ibl_mirror.rs` compares them
//! on random inputs).
//!
//! Conventions: roughness is perceptual (α = r², clamped like [`super::SurfaceParams::alpha`]);
//! prefiltering assumes N = V = R (the split sum's isotropic lobe), weighted by N·L as Karis
//! does; F90 is [`super::f_schlick`]'s (Filament's `saturate(50·0.33·max(F0))`), so a
//! reflectance-0 dielectric reflects nothing from the environment either.

use glam::{Vec2, Vec3};

use super::{MIN_PERCEPTUAL_ROUGHNESS, SurfaceParams, v_smith_ggx_correlated};

/// Point i of an n-point Hammersley set in [0, 1)²: (i/n, radical inverse of i in base 2).
pub fn hammersley(i: u32, n: u32) -> Vec2 {
    Vec2::new(
        i as f32 / n.max(1) as f32,
        i.reverse_bits() as f32 * 2.328_306_4e-10,
    )
}

/// α of a perceptual roughness, clamped as the BRDF clamps it.
pub fn ibl_alpha(perceptual_roughness: f32) -> f32 {
    let r = perceptual_roughness.clamp(MIN_PERCEPTUAL_ROUGHNESS, 1.0);
    r * r
}

/// A GGX-distributed half vector in the tangent frame (z = the normal) for uniform `xi`:
/// φ = 2π ξ₀, cos²θ = (1 − ξ₁) / (1 + (α² − 1) ξ₁); pdf(h) = D(h)·cos θ.
pub fn importance_sample_ggx(xi: Vec2, alpha: f32) -> Vec3 {
    let a2 = alpha * alpha;
    let phi = std::f32::consts::TAU * xi.x;
    let cos2 = ((1.0 - xi.y) / (1.0 + (a2 - 1.0) * xi.y)).clamp(0.0, 1.0);
    let cos_theta = cos2.sqrt();
    let sin_theta = (1.0 - cos2).max(0.0).sqrt();
    Vec3::new(sin_theta * phi.cos(), sin_theta * phi.sin(), cos_theta)
}

/// `local` (z up) in the frame of unit normal n (the frame of Duff et al. 2017, "Building an
/// Orthonormal Basis, Revisited"; −0 counts as +, as in the WGSL `select`).
pub fn to_world(local: Vec3, n: Vec3) -> Vec3 {
    let sign = if n.z >= 0.0 { 1.0 } else { -1.0 };
    let a = -1.0 / (sign + n.z);
    let b = n.x * n.y * a;
    let t = Vec3::new(1.0 + sign * n.x * n.x * a, sign * b, -sign * n.x);
    let bt = Vec3::new(b, sign + n.y * n.y * a, -n.y);
    t * local.x + bt * local.y + n * local.z
}

/// The DFG term (A, B) at N·V for `perceptual_roughness`, by `samples` GGX importance samples:
/// ∫ f·cos over the hemisphere under unit radiance = F0·A + F90·B, with
/// A = mean(G_vis·(1 − Fc)), B = mean(G_vis·Fc), Fc = (1 − V·H)⁵,
/// G_vis = V_smith·4·(N·L)(V·H)/(N·H) (the sample weight f·cos/pdf without F).
pub fn dfg(n_dot_v: f32, perceptual_roughness: f32, samples: u32) -> Vec2 {
    let alpha = ibl_alpha(perceptual_roughness);
    let nv = n_dot_v.clamp(1e-4, 1.0);
    let v = Vec3::new((1.0 - nv * nv).max(0.0).sqrt(), 0.0, nv);
    let mut sum = Vec2::ZERO;
    for i in 0..samples {
        let h = importance_sample_ggx(hammersley(i, samples), alpha);
        let v_dot_h = v.dot(h);
        let l = h * (2.0 * v_dot_h) - v;
        let n_dot_l = l.z;
        if n_dot_l > 0.0 && v_dot_h > 0.0 {
            let n_dot_h = h.z.max(1e-8);
            let g = v_smith_ggx_correlated(nv, n_dot_l, alpha) * 4.0 * n_dot_l * v_dot_h / n_dot_h;
            let fc = (1.0 - v_dot_h).clamp(0.0, 1.0).powi(5);
            sum += Vec2::new(g * (1.0 - fc), g * fc);
        }
    }
    sum / samples.max(1) as f32
}

/// The prefiltered radiance toward unit `r` for `perceptual_roughness` (N = V = R): the N·L
/// weighted mean of `radiance(l, solid_angle_sr)` over `samples` GGX-sampled directions l,
/// where `solid_angle_sr` is the solid angle one sample stands for (1 / (samples · pdf(l))),
/// so the caller can read a source mip of that footprint (Křivánek & Colbert 2008: few
/// samples without aliasing on small bright sources).
pub fn prefilter(
    radiance: &dyn Fn(Vec3, f32) -> Vec3,
    r: Vec3,
    perceptual_roughness: f32,
    samples: u32,
) -> Vec3 {
    let alpha = ibl_alpha(perceptual_roughness);
    let mut sum = Vec3::ZERO;
    let mut weight = 0.0;
    for i in 0..samples {
        let h = importance_sample_ggx(hammersley(i, samples), alpha);
        // N = V = R: V·H = N·H = h.z, and pdf(l) = D·(N·H) / (4 V·H) = D / 4.
        let l_local = h * (2.0 * h.z) - Vec3::Z;
        let n_dot_l = l_local.z;
        if n_dot_l > 0.0 {
            let pdf = super::d_ggx(h.z, alpha) * 0.25;
            let omega = 1.0 / (samples as f32 * pdf.max(1e-8));
            sum += radiance(to_world(l_local, r), omega) * n_dot_l;
            weight += n_dot_l;
        }
    }
    if weight > 0.0 {
        sum / weight
    } else {
        Vec3::ZERO
    }
}

/// The (fractional) mip level of a prefiltered chain of `levels` that holds
/// `perceptual_roughness`: level k was filtered for roughness k / (levels − 1).
pub fn specular_lod(perceptual_roughness: f32, levels: u32) -> f32 {
    perceptual_roughness.clamp(0.0, 1.0) * levels.saturating_sub(1) as f32
}

/// Reflected specular radiance (nits) of `surface` from the environment: the prefiltered
/// radiance toward the reflection direction times F0·A + F90·B (`dfg` at the pixel's N·V).
pub fn env_specular(surface: &SurfaceParams, dfg: Vec2, prefiltered: Vec3) -> Vec3 {
    let f0 = surface.f0();
    let f90 = (f0.max_element() * 50.0 * 0.33).clamp(0.0, 1.0);
    prefiltered * (f0 * dfg.x + Vec3::splat(f90 * dfg.y))
}

/// The reflection of unit view vector v (toward the viewer) about unit normal n.
pub fn reflect_view(v: Vec3, n: Vec3) -> Vec3 {
    n * (2.0 * n.dot(v)) - v
}

/// The direction a prefiltered lookup reads for unit normal n and reflection r: the GGX
/// lobe's dominant direction, which leans from r toward n as roughness grows (the lobe of a
/// rough surface seen at an angle is cut by the horizon and its peak moves toward the normal,
/// which prefiltering at N = V = R cannot know). Lagarde & de Rousiers 2014 ("Moving
/// Frostbite to PBR", §4.9.3) fit the lerp factor s = (1 − α)(√(1 − α) + α); normalised.
pub fn specular_dominant_direction(n: Vec3, r: Vec3, perceptual_roughness: f32) -> Vec3 {
    let alpha = ibl_alpha(perceptual_roughness);
    let smooth = 1.0 - alpha;
    let s = smooth * (smooth.sqrt() + alpha);
    n.lerp(r, s).normalize_or(n)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ggx_samples_are_unit_upper_hemisphere_and_the_frame_is_orthonormal() {
        for i in 0..64 {
            let h = importance_sample_ggx(hammersley(i, 64), 0.3);
            assert!((h.length() - 1.0).abs() < 1e-5 && h.z >= 0.0, "{h}");
        }
        for n in [
            Vec3::Z,
            Vec3::NEG_Z,
            Vec3::X,
            Vec3::new(0.3, -0.5, 0.81).normalize(),
        ] {
            assert!((to_world(Vec3::Z, n) - n).length() < 1e-6);
            let (x, y) = (to_world(Vec3::X, n), to_world(Vec3::Y, n));
            assert!(x.dot(y).abs() < 1e-6 && x.dot(n).abs() < 1e-6 && y.dot(n).abs() < 1e-6);
            assert!((x.cross(y) - n).length() < 1e-5, "right-handed for {n}");
        }
    }

    #[test]
    fn dfg_is_one_for_a_smooth_head_on_mirror_and_loses_energy_with_roughness() {
        let smooth = dfg(1.0, 0.0, 256);
        assert!((smooth.x - 1.0).abs() < 0.01 && smooth.y < 0.01, "{smooth}");
        let mut last = smooth.x + smooth.y;
        for r in [0.25, 0.5, 0.75, 1.0] {
            let e = dfg(0.7, r, 256);
            let total = e.x + e.y;
            assert!(total < last + 1e-3 && total > 0.3, "roughness {r}: {e}");
            last = total;
        }
        // Grazing views reflect more through F90 (B grows toward N·V → 0).
        assert!(dfg(0.05, 0.3, 256).y > dfg(0.9, 0.3, 256).y);
    }

    #[test]
    fn prefiltering_a_constant_sky_gives_the_constant_and_no_f0_reflects_nothing() {
        let c = Vec3::new(3.0, 2.0, 1.0);
        for r in [0.0, 0.4, 1.0] {
            let p = prefilter(&|_, _| c, Vec3::new(0.0, 0.6, 0.8), r, 32);
            assert!((p - c).abs().max_element() < 1e-4, "{p}");
        }
        let rough_dielectric = SurfaceParams {
            base_color: Vec3::ONE,
            metallic: 0.0,
            perceptual_roughness: 1.0,
            reflectance: 0.0,
        };
        assert_eq!(env_specular(&rough_dielectric, Vec2::ONE, c), Vec3::ZERO);
        assert_eq!(specular_lod(0.5, 6), 2.5);
        assert!(
            (reflect_view(Vec3::new(0.6, 0.8, 0.0), Vec3::Y) - Vec3::new(-0.6, 0.8, 0.0)).length()
                < 1e-6
        );
    }

    #[test]
    fn the_dominant_direction_is_the_mirror_when_smooth_and_leans_to_the_normal_when_rough() {
        let n = Vec3::Y;
        let r = Vec3::new(0.8, 0.6, 0.0);
        // Perceptual 0 clamps to the BRDF's minimum roughness: within 0.1 % of the mirror.
        assert!((specular_dominant_direction(n, r, 0.0) - r).length() < 1e-3);
        let mut last = 0.6;
        for roughness in [0.3, 0.6, 1.0] {
            let d = specular_dominant_direction(n, r, roughness);
            assert!((d.length() - 1.0).abs() < 1e-6, "{d}");
            assert!(d.y > last, "roughness {roughness}: {d}");
            last = d.y;
        }
        // Fully rough: s = 0, the normal itself.
        assert!((specular_dominant_direction(n, r, 1.0) - n).length() < 1e-6);
        // Opposite n and r (a grazing, back-facing sample) still returns a unit vector.
        let d = specular_dominant_direction(n, -n, 0.9);
        assert!(d.is_finite() && (d.length() - 1.0).abs() < 1e-5, "{d}");
    }
}
