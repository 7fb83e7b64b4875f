//! Procedural environment maps with known character, for tests and for regenerating the small
//! HDR assets in `assets/textures/` (so those files are reproducible, not hand-made).
//!
//! Consumes a resolution; produces [`EnvironmentMap`]s in plausible daylight units (nits).

use glam::Vec3;

use super::EnvironmentMap;

/// Direction of the sun in [`sky_gradient_sun`]: 35° above the horizon, 40° from −Z toward +X.
pub fn sun_dir() -> Vec3 {
    let (elevation, azimuth) = (35f32.to_radians(), 40f32.to_radians());
    Vec3::new(
        elevation.cos() * azimuth.sin(),
        elevation.sin(),
        -elevation.cos() * azimuth.cos(),
    )
}

/// Angular radius of the real sun, 0.27° — far below a texel of a 128-wide map, which is what
/// makes it a test of small, bright sources.
pub const SUN_ANGULAR_RADIUS: f32 = 0.004_7;

/// Clear-sky stand-in: bluish zenith (≈ 3 000 nits) brightening toward a warm horizon
/// (≈ 6 000 nits), over a dim brown ground (≤ 600 nits) with a step at the horizon. Smooth
/// apart from that step, whose irradiance is exactly SH9 (a hemisphere step projects only onto
/// l = 0 and odd l, and the cosine kernel's Â_l vanishes for odd l ≥ 3).
pub fn sky(dir: Vec3) -> Vec3 {
    let zenith = Vec3::new(0.30, 0.50, 1.00) * 3000.0;
    let horizon = Vec3::new(1.00, 0.95, 0.85) * 6000.0;
    let ground = Vec3::new(0.35, 0.30, 0.25) * 1700.0;
    if dir.y >= 0.0 {
        horizon.lerp(zenith, dir.y.sqrt())
    } else {
        ground * (1.0 + 0.5 * dir.y) // darker toward the nadir
    }
}

/// [`sky`] alone (smooth lighting).
pub fn sky_gradient(width: u32, height: u32) -> EnvironmentMap {
    EnvironmentMap::from_fn(width, height, sky)
}

/// [`sky`] plus a 100 000 lx sun of the real sun's size at [`sun_dir`]: HDR, with > 99 % of the
/// sun's energy in a few texels. Saved as `assets/textures/sky_gradient_sun.exr` at 128×64.
pub fn sky_gradient_sun(width: u32, height: u32) -> EnvironmentMap {
    let mut env = sky_gradient(width, height);
    env.add_disc(
        sun_dir(),
        SUN_ANGULAR_RADIUS,
        Vec3::new(1.0, 0.95, 0.88) * 100_000.0,
    );
    env
}

/// Low-frequency lighting: 400 nits of fill plus three broad coloured spherical Gaussians
/// `a·exp(λ(d·axis − 1))` with sharpness λ ≤ 3 (a soft key, a cool rim, a warm bounce).
/// Saved as `assets/textures/soft_lobes.exr` at 128×64.
pub fn soft_lobes(width: u32, height: u32) -> EnvironmentMap {
    let lobes = [
        (
            Vec3::new(0.6, 0.6, -0.5),
            3.0,
            Vec3::new(5000.0, 4600.0, 4000.0),
        ),
        (
            Vec3::new(-0.8, 0.3, 0.5),
            2.0,
            Vec3::new(1200.0, 1800.0, 3000.0),
        ),
        (
            Vec3::new(0.1, -1.0, 0.2),
            1.5,
            Vec3::new(1400.0, 900.0, 500.0),
        ),
    ];
    EnvironmentMap::from_fn(width, height, |d| {
        let mut l = Vec3::splat(400.0);
        for (axis, sharpness, amplitude) in lobes {
            l += amplitude * (sharpness * (d.dot(axis.normalize()) - 1.0)).exp();
        }
        l
    })
}

/// A black environment with one tiny disc of `illuminance` (lux, facing it) centred exactly on
/// texel (x, y), so all of its energy lands in that one texel: the discrete form of a single
/// directional light, as in R&H's worst case.
pub fn single_sun(width: u32, height: u32, x: u32, y: u32, illuminance: f32) -> EnvironmentMap {
    let mut env = EnvironmentMap::from_fn(width, height, |_| Vec3::ZERO);
    let dir = env.texel_dir(x, y);
    env.add_disc(dir, SUN_ANGULAR_RADIUS, Vec3::splat(illuminance));
    env
}

/// Direction toward the sun of the showcase scene (its `sun` light shines along
/// (−0.75, −0.36, −0.55)): ≈ 21° above the horizon.
pub fn dusk_sun_dir() -> Vec3 {
    Vec3::new(0.75, 0.36, 0.55).normalize()
}

/// An evening sky without a sun disc (the scene's directional light is the sun): a deep blue
/// zenith (≈ 45 nits) over a pale horizon (≈ 75 nits), a warm glow around [`dusk_sun_dir`]
/// (a spherical Gaussian of sharpness 6, +240 nits at its centre) and a dim ground (≤ 18 nits).
/// Saved as `assets/textures/sky_dusk.exr` at 128×64 (the showcase's environment).
pub fn dusk_sky(width: u32, height: u32) -> EnvironmentMap {
    let zenith = Vec3::new(0.22, 0.36, 0.80) * 56.0;
    let horizon = Vec3::new(0.80, 0.78, 0.80) * 75.0;
    let ground = Vec3::new(0.30, 0.26, 0.22) * 60.0;
    let glow = Vec3::new(1.0, 0.62, 0.32) * 240.0;
    let sun = dusk_sun_dir();
    EnvironmentMap::from_fn(width, height, |d| {
        let sky = if d.y >= 0.0 {
            horizon.lerp(zenith, d.y.sqrt())
        } else {
            ground * (1.0 + 0.5 * d.y)
        };
        let elevation = d.y.max(0.0);
        sky + glow * (6.0 * (d.dot(sun) - 1.0)).exp() * (1.0 - 0.5 * elevation)
    })
}
