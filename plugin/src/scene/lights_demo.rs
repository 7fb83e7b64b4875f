//! Generator of `assets/models/lights_demo.gltf` + `lights_demo.bin` (test-only; a test checks
//! the committed files match, and regenerates them first when asked):
//!
//! ```text
//! ANTUMBRA_REGENERATE_ASSETS=1 cargo test -p antumbra committed_lights_demo_matches_the_generator
//! ```
//!
//! Consumes nothing; produces a small KHR_lights_punctual scene whose values are easy to check
//! by hand (the expected world-space values are worked out in `gltf/tests.rs`):
//!
//! - `Floor` (10 × 10 m plane) and `Block` (1 m cube at y = 0.5 with base-colour,
//!   metallic-roughness, normal and emissive textures and KHR_materials_emissive_strength 4).
//! - `Bulb`: a point light, 80 cd, range 6 m, at (2, 1.5, 1).
//! - `SpotHead`: a spot light, 300 cd, range 8 m, cone 0.3/0.5 rad, pitched −60° about X under a
//!   `Gantry` node yawed +90° about Y at (0, 3, 0), 1 m along the gantry's +X.
//! - `Sun`: a directional light, 2000 lux, yaw −30°, pitch −45°.
//! - `Glow`: a point light, 5 cd, no `range` (unbounded), under a node scaled ×2 (glTF lights
//!   ignore scale).

use std::io::Cursor;

use glam::{EulerRot, Quat, Vec3};

use super::glb_writer::GlbBuilder;
use crate::mesh::{MeshData, primitives};

/// A 4 × 4 PNG from a per-pixel function.
fn png(f: impl Fn(u32, u32) -> [u8; 3]) -> Vec<u8> {
    let img = image::RgbImage::from_fn(4, 4, |x, y| image::Rgb(f(x, y)));
    let mut out = Vec::new();
    img.write_to(&mut Cursor::new(&mut out), image::ImageFormat::Png)
        .expect("PNG encoding into memory");
    out
}

fn quat(q: Quat) -> String {
    format!("[{},{},{},{}]", q.x, q.y, q.z, q.w)
}

fn mesh_json(b: &mut GlbBuilder, name: &str, mesh: &MeshData, material: usize) -> String {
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
    format!(
        "{{\"name\":\"{name}\",\"primitives\":[{{\"attributes\":{{\"POSITION\":{p},\"NORMAL\":{n},\
         \"TEXCOORD_0\":{t}}},\"indices\":{i},\"material\":{material}}}]}}"
    )
}

/// The .gltf JSON and the .bin buffer it references as `lights_demo.bin`.
pub fn lights_demo() -> (String, Vec<u8>) {
    let mut b = GlbBuilder::default();
    let floor = mesh_json(&mut b, "Floor", &primitives::plane(10.0, 10.0), 0);
    let block = mesh_json(&mut b, "Block", &primitives::cuboid(Vec3::ONE), 1);
    let checker = png(|x, y| {
        if (x + y) % 2 == 0 {
            [230, 230, 230]
        } else {
            [60, 90, 160]
        }
    });
    let images = [
        ("checker", checker),
        // G = roughness 0.5, B = metallic 1.
        ("metal_rough", png(|_, _| [0, 128, 255])),
        ("flat_normal", png(|_, _| [128, 128, 255])),
        ("ember", png(|x, _| [255, (x * 40) as u8, 0])),
    ];
    let views: Vec<usize> = images.iter().map(|(_, png)| b.view(png, None)).collect();
    let images_json: Vec<String> = images
        .iter()
        .zip(&views)
        .map(|((name, _), v)| {
            format!("{{\"name\":\"{name}\",\"bufferView\":{v},\"mimeType\":\"image/png\"}}")
        })
        .collect();
    let gantry = Quat::from_rotation_y(90f32.to_radians());
    let spot_head = Quat::from_rotation_x(-60f32.to_radians());
    let sun = Quat::from_euler(EulerRot::YXZ, -30f32.to_radians(), -45f32.to_radians(), 0.0);
    let light = |i: usize| format!("\"extensions\":{{\"KHR_lights_punctual\":{{\"light\":{i}}}}}");
    let rest = format!(
        "\"extensionsUsed\":[\"KHR_lights_punctual\",\"KHR_materials_emissive_strength\"],\
         \"extensions\":{{\"KHR_lights_punctual\":{{\"lights\":[\
           {{\"name\":\"bulb\",\"type\":\"point\",\"color\":[1,0.8,0.6],\"intensity\":80,\"range\":6}},\
           {{\"name\":\"spot\",\"type\":\"spot\",\"color\":[0.6,0.8,1],\"intensity\":300,\"range\":8,\
             \"spot\":{{\"innerConeAngle\":0.3,\"outerConeAngle\":0.5}}}},\
           {{\"name\":\"sun\",\"type\":\"directional\",\"color\":[1,0.95,0.9],\"intensity\":2000}},\
           {{\"name\":\"glow\",\"type\":\"point\",\"color\":[1,0.3,0.1],\"intensity\":5}}]}}}},\
         \"scene\":0,\"scenes\":[{{\"name\":\"LightsDemo\",\"nodes\":[0,1,2,3,5,6]}}],\
         \"nodes\":[\
           {{\"name\":\"Floor\",\"mesh\":0}},\
           {{\"name\":\"Block\",\"mesh\":1,\"translation\":[0,0.5,0]}},\
           {{\"name\":\"Bulb\",\"translation\":[2,1.5,1],{}}},\
           {{\"name\":\"Gantry\",\"translation\":[0,3,0],\"rotation\":{},\"children\":[4]}},\
           {{\"name\":\"SpotHead\",\"translation\":[1,0,0],\"rotation\":{},{}}},\
           {{\"name\":\"Sun\",\"rotation\":{},{}}},\
           {{\"name\":\"Glow\",\"translation\":[-2,0.3,-1],\"scale\":[2,2,2],{}}}],\
         \"meshes\":[{floor},{block}],\
         \"materials\":[\
           {{\"name\":\"floor\",\"pbrMetallicRoughness\":{{\"baseColorFactor\":[0.6,0.6,0.6,1],\
             \"metallicFactor\":0,\"roughnessFactor\":0.9}}}},\
           {{\"name\":\"block\",\"pbrMetallicRoughness\":{{\"baseColorFactor\":[1,1,1,1],\
             \"baseColorTexture\":{{\"index\":0}},\"metallicFactor\":0.5,\"roughnessFactor\":0.8,\
             \"metallicRoughnessTexture\":{{\"index\":1}}}},\
             \"normalTexture\":{{\"index\":2,\"scale\":0.5}},\
             \"emissiveTexture\":{{\"index\":3}},\"emissiveFactor\":[1,0.5,0.25],\
             \"extensions\":{{\"KHR_materials_emissive_strength\":{{\"emissiveStrength\":4}}}}}}],\
         \"textures\":[{{\"source\":0,\"sampler\":0}},{{\"source\":1,\"sampler\":0}},\
           {{\"source\":2,\"sampler\":0}},{{\"source\":3,\"sampler\":0}}],\
         \"samplers\":[{{\"magFilter\":9728,\"wrapS\":10497,\"wrapT\":10497}}],\
         \"images\":[{}]",
        light(0),
        quat(gantry),
        quat(spot_head),
        light(1),
        quat(sun),
        light(2),
        light(3),
        images_json.join(",")
    );
    let json = b.json(&rest, Some("lights_demo.bin"));
    let mut bin = b.bin.clone();
    bin.resize(bin.len().next_multiple_of(4), 0);
    (json, bin)
}

/// With `ANTUMBRA_REGENERATE_ASSETS=1` this writes `assets/models/lights_demo.{gltf,bin}` first.
#[test]
fn committed_lights_demo_matches_the_generator() {
    let dir = super::tests::assets_root().join("models");
    let (json, bin) = lights_demo();
    if crate::tests::regenerate_assets() {
        std::fs::write(dir.join("lights_demo.gltf"), &json).expect("write lights_demo.gltf");
        std::fs::write(dir.join("lights_demo.bin"), &bin).expect("write lights_demo.bin");
    }
    let on_disk = std::fs::read_to_string(dir.join("lights_demo.gltf")).unwrap();
    assert!(
        on_disk == json && std::fs::read(dir.join("lights_demo.bin")).unwrap() == bin,
        "assets/models/lights_demo.* differ from the generator: rerun with ANTUMBRA_REGENERATE_ASSETS=1"
    );
}
