//! Generator of `assets/models/pillar.glb` (test-only; a test checks the committed
//! file matches, and regenerates it first when asked):
//!
//! ```text
//! ANTUMBRA_REGENERATE_ASSETS=1 cargo test -p antumbra committed_pillar_glb_matches_the_generator
//! ```
//!
//! Consumes nothing; produces a fluted Doric-style column, 2.96 m tall, standing on y = 0:
//! a square plinth with a half-round moulding ("Base"), a shaft with 12 flutes and a slight
//! taper ("Shaft", with a procedural marble base-colour texture), and a flared echinus under
//! a square abacus ("Capital"). Three nodes under a "Pillar" root, each translated, so the
//! importer's node transforms are exercised. About 650 triangles, all geometry computed here.

use std::f32::consts::{FRAC_PI_2, PI, TAU};
use std::io::Cursor;

use glam::{Vec2, Vec3};

use super::glb_writer::GlbBuilder;
use crate::mesh::{MeshData, Vertex, primitives};

const SHAFT_BOTTOM_M: f32 = 0.36;
const SHAFT_TOP_M: f32 = 2.56;
const FLUTES: u32 = 12;

/// A surface of revolution about +Y. `radius(θ, i)` and `y[i]` give ring `i`; the profile
/// must run with the solid on its left (upwards on the outside, inwards on a top face) so
/// that ∂P/∂θ × ∂P/∂profile points outwards. Central differences give smooth normals, so
/// hard edges need separate calls.
fn lathe(segments: u32, y: &[f32], radius: impl Fn(f32, usize) -> f32, v_scale: f32) -> MeshData {
    let point = |theta: f32, i: usize| {
        let r = radius(theta, i);
        Vec3::new(r * theta.cos(), y[i], -r * theta.sin())
    };
    let rings = y.len();
    let mut vertices = Vec::new();
    for i in 0..rings {
        for j in 0..=segments {
            let theta = TAU * j as f32 / segments as f32;
            let eps = 1e-3;
            let d_theta = point(theta + eps, i) - point(theta - eps, i);
            let d_profile =
                point(theta, (i + 1).min(rings - 1)) - point(theta, i.saturating_sub(1));
            let n = d_theta.cross(d_profile).normalize_or(Vec3::Y);
            let p = point(theta, i);
            let uv = Vec2::new(j as f32 / segments as f32, (y[i] - y[0]) * v_scale);
            vertices.push(Vertex {
                position: p.to_array(),
                normal: n.to_array(),
                uv: uv.to_array(),
            });
        }
    }
    let row = segments + 1;
    let mut indices = Vec::new();
    for i in 0..rings as u32 - 1 {
        for j in 0..segments {
            let (a, b) = (i * row + j, i * row + j + 1);
            let (c, d) = (a + row, b + row);
            indices.extend_from_slice(&[a, b, d, a, d, c]);
        }
    }
    let mut mesh = MeshData {
        name: String::new(),
        vertices,
        indices,
        tangents: Vec::new(),
    };
    orient_outward(&mut mesh);
    mesh
}

/// Makes every triangle wind counter-clockwise about its vertex normals.
fn orient_outward(m: &mut MeshData) {
    for tri in m.indices.chunks_exact_mut(3) {
        let v = |k: usize| &m.vertices[tri[k] as usize];
        let [a, b, c] = [0, 1, 2].map(|k| Vec3::from_array(v(k).position));
        let n: Vec3 = [0, 1, 2]
            .map(|k| Vec3::from_array(v(k).normal))
            .iter()
            .sum();
        if (b - a).cross(c - a).dot(n) < 0.0 {
            tri.swap(1, 2);
        }
    }
}

fn append(dst: &mut MeshData, src: MeshData, offset: Vec3) {
    let base = dst.vertices.len() as u32;
    dst.vertices.extend(src.vertices.into_iter().map(|mut v| {
        v.position = (Vec3::from_array(v.position) + offset).to_array();
        v
    }));
    dst.indices
        .extend(src.indices.into_iter().map(|i| i + base));
}

fn base() -> MeshData {
    let mut m = MeshData::default();
    append(
        &mut m,
        primitives::cuboid(Vec3::new(0.9, 0.22, 0.9)),
        Vec3::new(0.0, 0.11, 0.0),
    );
    // Half-round moulding (torus section) from the plinth top to the shaft foot.
    let steps = 4;
    let angles: Vec<f32> = (0..=steps)
        .map(|k| -FRAC_PI_2 + PI * k as f32 / steps as f32)
        .collect();
    let ys: Vec<f32> = angles.iter().map(|a| 0.29 + 0.07 * a.sin()).collect();
    append(
        &mut m,
        lathe(24, &ys, |_, i| 0.36 + 0.07 * angles[i].cos(), 1.0),
        Vec3::ZERO,
    );
    // Its flat top, inwards to under the shaft so no gap shows from above.
    append(
        &mut m,
        lathe(24, &[0.36, 0.36], |_, i| [0.36, 0.27][i], 1.0),
        Vec3::ZERO,
    );
    m
}

/// The fluted shaft in node space (its node sits at y = `SHAFT_BOTTOM_M`).
fn shaft() -> MeshData {
    let height = SHAFT_TOP_M - SHAFT_BOTTOM_M;
    let ts = [0.0, 0.4, 0.75, 1.0];
    let ys: Vec<f32> = ts.iter().map(|t| t * height).collect();
    // Entasis: the radius shrinks from 0.30 m to 0.26 m, faster near the top.
    let radius = |theta: f32, i: usize| {
        let r = 0.30 - 0.04 * ts[i] * ts[i];
        // Concave flutes between sharp arrises: r dips by 5 % midway between arrises.
        r * (1.0 - 0.05 * (FLUTES as f32 * 0.5 * theta).sin().abs())
    };
    lathe(FLUTES * 4, &ys, radius, 0.5)
}

/// The capital in node space (its node sits at y = `SHAFT_TOP_M`).
fn capital() -> MeshData {
    let mut m = MeshData::default();
    let s = [0.0, 0.35, 0.7, 1.0];
    let ys: Vec<f32> = s.iter().map(|s| 0.2 * s).collect();
    append(
        &mut m,
        lathe(24, &ys, |_, i| 0.27 + 0.17 * s[i] * s[i], 1.0),
        Vec3::ZERO,
    );
    append(
        &mut m,
        primitives::cuboid(Vec3::new(0.95, 0.2, 0.95)),
        Vec3::new(0.0, 0.3, 0.0),
    );
    m
}

/// 64 × 64 sRGB marble: soft grey veins from a few octaves of hashed value noise.
fn marble_png() -> Vec<u8> {
    let hash = |x: i32, y: i32| {
        let mut h = (x as u32).wrapping_mul(0x8DA6_B343) ^ (y as u32).wrapping_mul(0xD816_3841);
        h ^= h >> 13;
        h = h.wrapping_mul(0x85EB_CA6B);
        (h ^ (h >> 16)) as f32 / u32::MAX as f32
    };
    let noise = |x: f32, y: f32, period: i32| {
        let (x0, y0) = (x.floor(), y.floor());
        let (fx, fy) = (x - x0, y - y0);
        let (sx, sy) = (fx * fx * (3.0 - 2.0 * fx), fy * fy * (3.0 - 2.0 * fy));
        let h = |dx: i32, dy: i32| {
            hash(
                (x0 as i32 + dx).rem_euclid(period),
                (y0 as i32 + dy).rem_euclid(period),
            )
        };
        let top = h(0, 0) + (h(1, 0) - h(0, 0)) * sx;
        let bottom = h(0, 1) + (h(1, 1) - h(0, 1)) * sx;
        top + (bottom - top) * sy
    };
    let size = 64u32;
    let img = image::RgbImage::from_fn(size, size, |px, py| {
        let (u, v) = (px as f32 / size as f32, py as f32 / size as f32);
        let turbulence: f32 = (0..3)
            .map(|o| noise(u * (4 << o) as f32, v * (4 << o) as f32, 4 << o) / (1 << o) as f32)
            .sum();
        // Tileable in u (the texture wraps around the shaft): the vein phase is periodic in u.
        let vein = (TAU * (u * 2.0 + v) + 4.0 * turbulence)
            .sin()
            .abs()
            .powf(0.3);
        let c = 0.80 + 0.20 * vein;
        image::Rgb([(c * 255.0) as u8, (c * 250.0) as u8, (c * 240.0) as u8])
    });
    let mut png = Vec::new();
    img.write_to(&mut Cursor::new(&mut png), image::ImageFormat::Png)
        .expect("PNG encoding into memory");
    png
}

/// The whole .glb file.
pub fn pillar_glb() -> Vec<u8> {
    let mut b = GlbBuilder::default();
    let mut meshes = Vec::new();
    for (name, mesh, material) in [
        ("Base", base(), 1),
        ("Shaft", shaft(), 0),
        ("Capital", capital(), 1),
    ] {
        let pos: Vec<[f32; 3]> = mesh.vertices.iter().map(|v| v.position).collect();
        let nrm: Vec<[f32; 3]> = mesh.vertices.iter().map(|v| v.normal).collect();
        let uv: Vec<[f32; 2]> = mesh.vertices.iter().map(|v| v.uv).collect();
        let idx: Vec<u16> = mesh.indices.iter().map(|&i| i as u16).collect();
        let (p, n, t, i) = (
            b.vec3(&pos, true),
            b.vec3(&nrm, false),
            b.vec2(&uv),
            b.indices_u16(&idx),
        );
        meshes.push(format!(
            "{{\"name\":\"{name}\",\"primitives\":[{{\"attributes\":{{\"POSITION\":{p},\"NORMAL\":{n},\"TEXCOORD_0\":{t}}},\
             \"indices\":{i},\"material\":{material}}}]}}"
        ));
    }
    let image_view = b.view(&marble_png(), None);
    let rest = format!(
        "\"scene\":0,\"scenes\":[{{\"nodes\":[0]}}],\
         \"nodes\":[{{\"name\":\"Pillar\",\"children\":[1,2,3]}},\
         {{\"name\":\"Base\",\"mesh\":0}},\
         {{\"name\":\"Shaft\",\"mesh\":1,\"translation\":[0,{SHAFT_BOTTOM_M},0]}},\
         {{\"name\":\"Capital\",\"mesh\":2,\"translation\":[0,{SHAFT_TOP_M},0]}}],\
         \"meshes\":[{}],\
         \"materials\":[\
         {{\"name\":\"marble\",\"pbrMetallicRoughness\":{{\"baseColorFactor\":[0.85,0.82,0.76,1],\
         \"baseColorTexture\":{{\"index\":0}},\"metallicFactor\":0,\"roughnessFactor\":0.45}}}},\
         {{\"name\":\"stone\",\"pbrMetallicRoughness\":{{\"baseColorFactor\":[0.55,0.52,0.47,1],\
         \"metallicFactor\":0,\"roughnessFactor\":0.85}}}}],\
         \"textures\":[{{\"source\":0,\"sampler\":0}}],\
         \"samplers\":[{{\"wrapS\":10497,\"wrapT\":10497}}],\
         \"images\":[{{\"name\":\"marble\",\"bufferView\":{image_view},\"mimeType\":\"image/png\"}}]",
        meshes.join(",")
    );
    b.glb(&rest)
}

/// With `ANTUMBRA_REGENERATE_ASSETS=1` this writes `assets/models/pillar.glb` first.
#[test]
fn committed_pillar_glb_matches_the_generator() {
    let path = super::tests::assets_root().join("models/pillar.glb");
    if crate::tests::regenerate_assets() {
        std::fs::write(&path, pillar_glb()).expect("write pillar.glb");
    }
    assert!(
        std::fs::read(&path).expect("read pillar.glb") == pillar_glb(),
        "assets/models/pillar.glb differs from the generator: rerun with ANTUMBRA_REGENERATE_ASSETS=1"
    );
}
