//! The ray tracer without a GPU: its WGSL validates, its structs match naga's layout, and the
//! flattened BVH answers occlusion queries like a brute-force test over every triangle —
//! after a build, after a refit, and far from the world origin.

use glam::{DVec3, Mat4, Quat, Vec3};

use super::bvh_gpu::{Caster, GpuBvhNode, GpuRtTriangle, SceneBvhGpu, intersect};
use super::gpu::{GpuRtLight, GpuRtParams};
use crate::mesh::{MeshData, primitives};
use crate::render::tests::check_layout;

#[test]
fn raytrace_shaders_validate_and_their_structs_match_rust() {
    let module = crate::render::tests::validate("raytrace", &super::gpu::trace_source());
    check_layout!(module, GpuBvhNode, [min, first, max, count]);
    assert_eq!(std::mem::size_of::<GpuBvhNode>(), 32);
    check_layout!(module, GpuRtTriangle, [v0, e1, e2]);
    check_layout!(
        module,
        GpuRtParams,
        [
            world_from_clip,
            eye,
            light_count,
            size,
            row_words,
            node_count,
            seed,
            layer_pixels,
            layer_words,
            denoise_radius
        ]
    );
    check_layout!(
        module,
        GpuRtLight,
        [
            position,
            kind,
            direction,
            range,
            radius,
            sin_max,
            cos_outer,
            rays,
            slot,
            flags,
            pad_a,
            pad_b,
            tangent,
            half_height
        ]
    );
    crate::render::tests::validate("raytrace surfaces", &super::gpu::surfaces_source());
}

/// A little scene: a floor, a sphere, a rotated box and a long thin slab. Translations are
/// multiples of 1/8 m, so the scene moved by 2·10⁶ m is exact in f32.
fn scene() -> (Vec<MeshData>, Vec<Mat4>) {
    let meshes = vec![
        primitives::plane(10.0, 10.0),
        primitives::uv_sphere(0.7, 24, 12),
        primitives::cuboid(Vec3::new(0.8, 1.2, 0.5)),
        primitives::cuboid(Vec3::new(4.0, 0.05, 0.3)),
    ];
    let matrices = vec![
        Mat4::IDENTITY,
        Mat4::from_translation(Vec3::new(0.5, 1.5, -0.25)),
        Mat4::from_rotation_translation(Quat::from_rotation_y(0.6), Vec3::new(-1.5, 0.625, 1.0)),
        Mat4::from_translation(Vec3::new(0.0, 2.5, 1.5)),
    ];
    (meshes, matrices)
}

fn casters<'a>(meshes: &'a [MeshData], matrices: &[Mat4], shift: Vec3) -> Vec<Caster<'a>> {
    meshes
        .iter()
        .zip(matrices)
        .map(|(mesh, m)| Caster {
            mesh,
            world_from_local: Mat4::from_translation(shift) * *m,
        })
        .collect()
}

fn brute_force(bvh: &SceneBvhGpu, o: Vec3, d: Vec3, tmax: f32) -> bool {
    bvh.triangles.iter().any(|t| intersect(t, o, d, tmax))
}

/// Deterministic rays from points over the floor toward points above the scene.
fn rays(n: usize) -> Vec<(Vec3, Vec3, f32)> {
    let mut state = 0x2545_f491u32;
    let mut next = move || {
        state ^= state << 13;
        state ^= state >> 17;
        state ^= state << 5;
        state as f32 / u32::MAX as f32
    };
    (0..n)
        .map(|_| {
            let o = Vec3::new(next() * 8.0 - 4.0, 0.01, next() * 8.0 - 4.0);
            let target = Vec3::new(next() * 6.0 - 3.0, 4.0, next() * 6.0 - 3.0);
            let d = (target - o).normalize();
            (o, d, (target - o).length())
        })
        .collect()
}

#[test]
fn flattened_bvh_agrees_with_brute_force() {
    let (meshes, matrices) = scene();
    let bvh = SceneBvhGpu::build(&casters(&meshes, &matrices, Vec3::ZERO), DVec3::ZERO);
    let total: usize = meshes.iter().map(|m| m.indices.len() / 3).sum();
    assert_eq!(bvh.triangles.len(), total);
    assert!(bvh.nodes.len() > 1 && bvh.depth <= super::bvh_gpu::MAX_DEPTH);
    let (mut hits, mut misses) = (0, 0);
    for (o, d, tmax) in rays(3000) {
        let want = brute_force(&bvh, o, d, tmax);
        assert_eq!(bvh.occluded(o, d, tmax), want, "ray {o} {d}");
        if want { hits += 1 } else { misses += 1 }
    }
    assert!(hits > 300 && misses > 300, "{hits} hits, {misses} misses");
    // Axis-aligned rays (exact zero components, −0.0 included) straight up from under the
    // slab and the sphere.
    for d in [Vec3::Y, Vec3::new(-0.0, 1.0, -0.0)] {
        assert!(bvh.occluded(Vec3::new(0.0, 0.01, 1.5), d, 10.0));
        assert!(bvh.occluded(Vec3::new(0.5, 0.01, -0.25), d, 10.0));
        assert!(!bvh.occluded(Vec3::new(4.0, 0.01, -4.0), d, 10.0));
    }
    // Nothing to trace: no tree, nothing occludes.
    let empty = SceneBvhGpu::build(&[], DVec3::ZERO);
    assert!(empty.nodes.is_empty() && !empty.occluded(Vec3::ZERO, Vec3::Y, 1.0));
}

#[test]
fn refit_matches_a_fresh_build_after_casters_move() {
    let (meshes, mut matrices) = scene();
    let mut bvh = SceneBvhGpu::build(&casters(&meshes, &matrices, Vec3::ZERO), DVec3::ZERO);
    let nodes = bvh.nodes.len();
    matrices[1] = Mat4::from_translation(Vec3::new(-2.0, 1.0, 2.0));
    matrices[3] =
        Mat4::from_rotation_translation(Quat::from_rotation_y(1.2), Vec3::new(0.5, 2.0, -1.0));
    let moved = casters(&meshes, &matrices, Vec3::ZERO);
    assert!(bvh.refit(&moved, DVec3::ZERO));
    assert_eq!(bvh.nodes.len(), nodes, "a refit keeps the tree");
    let fresh = SceneBvhGpu::build(&moved, DVec3::ZERO);
    for (o, d, tmax) in rays(3000) {
        let want = brute_force(&fresh, o, d, tmax);
        assert_eq!(bvh.occluded(o, d, tmax), want, "ray {o} {d}");
    }
    // Every box contains its children (or its triangles).
    for n in &bvh.nodes {
        let (lo, hi) = (Vec3::from_array(n.min), Vec3::from_array(n.max));
        let inside = |a: [f32; 3], b: [f32; 3]| {
            lo.cmple(Vec3::from_array(a)).all() && Vec3::from_array(b).cmple(hi).all()
        };
        if n.count == 0 {
            for c in [n.first, n.first + 1] {
                let c = bvh.nodes[c as usize];
                assert!(inside(c.min, c.max));
            }
        }
    }
    // A refit with another caster set is refused.
    assert!(!bvh.refit(&moved[..2], DVec3::ZERO));
}

/// The scene moved 10⁶ m away with the render origin beside it: the rebased triangles are
/// those of the scene at the world origin to f32 rounding of small numbers, so every ray
/// answers the same.
#[test]
fn rebased_bvh_far_from_the_origin_answers_as_at_the_origin() {
    let (meshes, matrices) = scene();
    let near = SceneBvhGpu::build(&casters(&meshes, &matrices, Vec3::ZERO), DVec3::ZERO);
    // 1e6 and 2e6 are exact in f32, and so are the scene's offsets added to them (1/8 m).
    let shift = Vec3::new(1.0e6, 0.0, -2.0e6);
    let origin = DVec3::new(1.0e6 - 64.0, 0.0, -2.0e6 + 128.0);
    let far = SceneBvhGpu::build(&casters(&meshes, &matrices, shift), origin);
    let offset = (shift.as_dvec3() - origin).as_vec3();
    let mut differ = 0;
    let all = rays(3000);
    for &(o, d, tmax) in &all {
        if near.occluded(o, d, tmax) != far.occluded(o + offset, d, tmax) {
            differ += 1;
        }
    }
    // Rays grazing an edge may flip with the rounding of the rebased corners (~1e-5 m).
    assert!(differ <= 3, "{differ} of {} rays differ", all.len());
    // The same scene traced in world coordinates (f32, no rebase): corners and ray origins
    // round to 1/16 m and 1/8 m there, and many answers change — what the rebase prevents.
    let world = SceneBvhGpu::build(&casters(&meshes, &matrices, shift), DVec3::ZERO);
    let unrebased = all
        .iter()
        .filter(|&&(o, d, tmax)| near.occluded(o, d, tmax) != world.occluded(o + shift, d, tmax))
        .count();
    assert!(
        unrebased > 10 * differ.max(3),
        "{unrebased} rays differ without the rebase"
    );
}
