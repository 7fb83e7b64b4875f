//! Unit tests of the froxel assignment (brute-force oracles over random light sets).

use super::*;
use crate::camera::Camera;
use crate::render::clustered::area_bounds::AreaBox;
use crate::render::gpu_types::LIGHT_DIRECTIONAL;
use crate::transform::{GlobalTransform, Transform};
use glam::UVec2;

/// The clustered tests' seeded xorshift32 (also `binning_tests`).
pub(crate) struct Rng(pub(crate) u32);
impl Rng {
    pub(crate) fn next(&mut self) -> f32 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 17;
        self.0 ^= self.0 << 5;
        (self.0 >> 8) as f32 / (1u32 << 24) as f32
    }
    pub(crate) fn range(&mut self, a: f32, b: f32) -> f32 {
        a + (b - a) * self.next()
    }
}

/// The renderer's grid for the tests' 320×180 view (20 × 12 tiles, the last row cut).
fn grid() -> ClusterGrid {
    ClusterGrid::for_viewport(UVec2::new(320, 180))
}

fn view() -> ExtractedView {
    view_of_size(UVec2::new(320, 180))
}

/// A random point or spot light (a spot's cone narrow to wider than a hemisphere) anywhere
/// around and behind the camera, its range drawn from `ranges`: the short band (10 %), the
/// long band (10 %) and the typical one (80 %). The clustered builders' tests share it.
pub(crate) fn random_point_or_spot(rng: &mut Rng, ranges: [(f32, f32); 3]) -> GpuLight {
    let spot = rng.next() < 0.4;
    let [short, long, typical] = ranges;
    let range = match rng.next() {
        u if u < 0.1 => rng.range(short.0, short.1),
        u if u < 0.2 => rng.range(long.0, long.1),
        _ => rng.range(typical.0, typical.1),
    };
    let dir = Vec3::new(
        rng.range(-1.0, 1.0),
        rng.range(-1.0, 1.0),
        rng.range(-1.0, 1.0),
    );
    GpuLight {
        position: [
            rng.range(-20.0, 20.0),
            rng.range(-5.0, 10.0),
            rng.range(-40.0, 16.0),
        ],
        range,
        direction: dir.normalize_or(Vec3::NEG_Y).to_array(),
        kind: if spot { LIGHT_SPOT } else { LIGHT_POINT },
        spot_cos_outer: rng.range(0.02, 2.0).cos(),
        ..Default::default()
    }
}

/// The clustered tests' camera (also `binning_tests`) for a target of `size`.
pub(crate) fn view_of_size(size: UVec2) -> ExtractedView {
    let t = Transform::looking_at(
        Vec3::new(1.0, 6.0, 12.0),
        Vec3::new(0.0, 0.0, -3.0),
        Vec3::Y,
    );
    let cam = Camera {
        fov_y_rad: 55f32.to_radians(),
        near_m: 0.1,
        ..Default::default()
    };
    ExtractedView::new(&cam, &GlobalTransform(t.to_affine()), size)
}

fn random_lights(rng: &mut Rng, n: usize) -> Vec<GpuLight> {
    let mut lights = vec![GpuLight {
        kind: LIGHT_DIRECTIONAL,
        direction: [0.0, -1.0, 0.0],
        ..Default::default()
    }];
    for i in 0..n {
        let spot = i % 3 == 0;
        let outer = rng.range(0.1, 1.5);
        let dir = Vec3::new(
            rng.range(-1.0, 1.0),
            rng.range(-1.0, 0.2),
            rng.range(-1.0, 1.0),
        )
        .normalize();
        lights.push(GpuLight {
            position: [
                rng.range(-15.0, 15.0),
                rng.range(-2.0, 8.0),
                rng.range(-30.0, 14.0),
            ],
            range: rng.range(0.3, 6.0),
            direction: dir.to_array(),
            kind: if spot { LIGHT_SPOT } else { LIGHT_POINT },
            spot_cos_outer: outer.cos(),
            ..Default::default()
        });
    }
    lights
}

fn list(lists: &ClusterLists, cluster: usize) -> &[u32] {
    let [o, n] = lists.offsets_counts[cluster];
    &lists.indices[o as usize..(o + n) as usize]
}

/// The shader's binning of a view-space point (`x, y, depth`), `None` off screen.
fn bin(cv: &ClusterView, lists: &ClusterLists, p: Vec3) -> Option<usize> {
    let (nx, ny) = (cv.proj_scale.x * p.x / p.z, cv.proj_scale.y * p.y / p.z);
    if p.z < cv.near || nx.abs() >= 1.0 || ny.abs() >= 1.0 {
        return None;
    }
    let g = grid();
    let (x, y) = g.tile_of_ndc(nx, ny);
    let z = slice_of(p.z, lists.start, lists.slice_scale(SLICES), SLICES);
    Some(g.index(x, y, z))
}

/// Brute-force oracle over a random light set: points sampled throughout each light's
/// sphere land only in clusters that list the light; and every listed light touches its
/// cluster's AABB (lists are never looser than the AABB test).
#[test]
fn every_touched_cluster_lists_the_light() {
    let mut rng = Rng(0x1234_5678);
    let (ev, grid) = (view(), grid());
    let cv = ClusterView::new(&ev);
    let lights = random_lights(&mut rng, 200);
    let lists = assign_lights(&cv, &lights, &grid);
    assert_eq!((lists.overflow, lists.directional), (0, 1));
    let mut found = std::collections::HashSet::new();
    for (li, light) in lights.iter().enumerate().skip(1) {
        let (c, r) = light_sphere(light).unwrap();
        for _ in 0..3000 {
            let u = Vec3::new(
                rng.range(-1.0, 1.0),
                rng.range(-1.0, 1.0),
                rng.range(-1.0, 1.0),
            );
            if u.length() > 1.0 {
                continue;
            }
            // Half the samples on the sphere's surface, where misses would show first.
            let u = if rng.next() < 0.5 {
                u.normalize_or_zero() * 0.9999
            } else {
                u
            };
            let p = ev.view_from_world.transform_point3(c + u * r);
            if let Some(cluster) = bin(&cv, &lists, Vec3::new(p.x, p.y, -p.z)) {
                assert!(
                    list(&lists, cluster).contains(&(li as u32)),
                    "light {li} missing in {cluster}"
                );
                found.insert((cluster, li as u32));
            }
        }
    }
    let [gx, gy, gz] = grid.dims;
    let (mut listed, mut aabb_touching) = (0, 0);
    for k in 0..gz {
        let zn = slice_depth(k, lists.start, lists.far, gz);
        let zf = slice_depth(k + 1, lists.start, lists.far, gz);
        for j in 0..gy {
            for i in 0..gx {
                let (lo, hi) = cluster_aabb(&cv, &grid, i, j, zn, zf);
                let touches = |li: u32| {
                    let (c, r) = view_sphere(&cv, &lights[li as usize]).unwrap();
                    sphere_touches_aabb(c, r, lo, hi)
                };
                let l = list(&lists, grid.index(i, j, k));
                assert!(l.windows(2).all(|w| w[0] < w[1]), "ascending");
                assert!(
                    l.iter().all(|&li| touches(li)),
                    "cluster {i},{j},{k} lists a light off its AABB"
                );
                listed += l.len();
                aabb_touching += (1..lights.len() as u32).filter(|&li| touches(li)).count();
            }
        }
    }
    assert!(
        found.len() > 2000,
        "sampled (cluster, light) pairs: {}",
        found.len()
    );
    println!(
        "entries: sampled {} ≤ listed {listed} ≤ AABB-only {aabb_touching}",
        found.len()
    );
    assert!(found.len() <= listed && listed <= aabb_touching);
}

/// Random points in the view, binned like the shader bins fragments: every light whose
/// sphere holds the point is in the point's cluster.
#[test]
fn points_find_every_light_that_reaches_them() {
    let mut rng = Rng(0x9e37_79b9);
    let (ev, grid) = (view(), grid());
    let cv = ClusterView::new(&ev);
    let lights = random_lights(&mut rng, 300);
    let lists = assign_lights(&cv, &lights, &grid);
    let scale = lists.slice_scale(SLICES);
    let mut hits = 0;
    for _ in 0..20_000 {
        let (px, py) = (rng.next(), rng.next());
        let depth = cv.near * (lists.far * 1.2 / cv.near).powf(rng.next());
        let (nx, ny) = (px * 2.0 - 1.0, 1.0 - py * 2.0);
        let p_view = Vec3::new(
            nx * depth / cv.proj_scale.x,
            ny * depth / cv.proj_scale.y,
            -depth,
        );
        let p = ev.world_from_view.transform_point3(p_view);
        let (x, y) = grid.tile_of_ndc(nx, ny);
        let cluster = list(
            &lists,
            grid.index(x, y, slice_of(depth, lists.start, scale, SLICES)),
        );
        for (li, l) in lights.iter().enumerate().skip(1) {
            let (c, r) = light_sphere(l).unwrap();
            if (p - c).length() < r {
                hits += 1;
                assert!(cluster.contains(&(li as u32)), "light {li} missing at {p}");
            }
        }
    }
    assert!(hits > 1000, "points inside lights: {hits}");
}

#[test]
fn full_clusters_drop_and_count_lights() {
    let ev = view();
    let cv = ClusterView::new(&ev);
    let target = ev
        .world_from_view
        .transform_point3(Vec3::new(0.0, 0.0, -8.0));
    let light = GpuLight {
        position: target.to_array(),
        range: 0.5,
        kind: LIGHT_POINT,
        ..Default::default()
    };
    let lights = vec![light; 40];
    let roomy = assign_lights(&cv, &lights, &grid());
    let touched = roomy.offsets_counts.iter().filter(|oc| oc[1] > 0).count() as u32;
    assert!(touched > 0 && roomy.overflow == 0);
    let small = ClusterGrid {
        max_per_cluster: 10,
        ..grid()
    };
    let capped = assign_lights(&cv, &lights, &small);
    assert_eq!(capped.overflow, touched * 30);
    assert!(
        capped
            .offsets_counts
            .iter()
            .all(|oc| oc[1] == 0 || oc[1] == 10)
    );
    assert_eq!(
        list(
            &capped,
            capped
                .offsets_counts
                .iter()
                .position(|oc| oc[1] > 0)
                .unwrap()
        ),
        &(0..10).collect::<Vec<_>>()[..]
    );
    let budget = ClusterGrid {
        index_budget: 25,
        ..grid()
    };
    let spent = assign_lights(&cv, &lights, &budget);
    assert_eq!(spent.indices.len(), 25);
    assert_eq!(spent.overflow, touched * 40 - 25);
}

#[test]
fn far_follows_the_lights_and_directional_lights_stay_out_of_lists() {
    let ev = view();
    let cv = ClusterView::new(&ev);
    let dir = GpuLight {
        kind: LIGHT_DIRECTIONAL,
        ..Default::default()
    };
    let lists = assign_lights(&cv, &[dir, dir], &grid());
    assert_eq!((lists.directional, lists.indices.len()), (2, 0));
    assert_eq!(lists.far, 2.0 * cv.near);
    let p = ev
        .world_from_view
        .transform_point3(Vec3::new(0.0, 0.0, -20.0));
    let point = GpuLight {
        position: p.to_array(),
        range: 5.0,
        kind: LIGHT_POINT,
        ..Default::default()
    };
    let lists = assign_lights(&cv, &[dir, point], &grid());
    assert!((lists.far - 25.0).abs() < 0.1, "{}", lists.far);
    assert!((lists.start - 15.0).abs() < 0.1, "{}", lists.start);
    // The light reaches the last slice, which holds everything beyond far.
    assert!(list(&lists, grid().index(10, 6, SLICES - 1)).contains(&1));
}

#[test]
fn large_targets_keep_the_grid_of_960_by_540() {
    let g = ClusterGrid::for_viewport(UVec2::new(960, 540));
    assert_eq!(
        (g.dims, g.tile_ndc * Vec2::new(480.0, 270.0)),
        ([60, 34, SLICES], Vec2::splat(16.0))
    );
    let g = ClusterGrid::for_viewport(UVec2::new(1920, 1080));
    assert_eq!(
        (g.dims, g.tile_ndc * Vec2::new(960.0, 540.0)),
        ([60, 34, SLICES], Vec2::splat(32.0))
    );
    let g = ClusterGrid::for_viewport(UVec2::new(4096, 4096));
    assert_eq!(g.dims, [32, 32, SLICES]);
    assert_eq!(
        ClusterGrid::for_viewport(UVec2::new(1, 1)).dims,
        [1, 1, SLICES]
    );
}

/// An area light (a 2 × 1 m panel facing down, range 1.5 m) is listed in every cluster a
/// point it can light falls in (points of its range box that are within range of the panel,
/// in front of it), and in no cluster outside its range box, though many such clusters touch
/// its bounding sphere (behind the panel and beyond its side).
#[test]
fn area_lights_are_listed_where_they_light_and_not_outside_their_box() {
    use crate::light::{ExtractedLight, RectLight};
    let (ev, grid) = (view(), grid());
    let cv = ClusterView::new(&ev);
    let rect = RectLight {
        width_m: 2.0,
        height_m: 1.0,
        range_m: 1.5,
        ..Default::default()
    };
    let t = Transform::looking_at(
        Vec3::new(0.0, 2.5, -3.0),
        Vec3::new(0.0, 0.0, -3.0),
        Vec3::Z,
    );
    let extracted: ExtractedLight = rect.extract(&GlobalTransform(t.to_affine())).unwrap();
    let light = crate::render::prepare::pack_light(&extracted, glam::DVec3::ZERO);
    let g = extracted.area_geometry().unwrap();
    let lists = assign_lights(&cv, &[light], &grid);
    let mut rng = Rng(0xa4ea_0001);
    let mut lit = 0;
    for _ in 0..20_000 {
        let p = g.center
            + Vec3::new(
                rng.range(-2.6, 2.6),
                rng.range(-1.6, 0.0),
                rng.range(-2.1, 2.1),
            );
        let reached = g.distance_sq(p) < 1.5 * 1.5 && (p - g.center).dot(g.normal) > 0.0;
        let v = ev.view_from_world.transform_point3(p);
        if let (true, Some(cluster)) = (reached, bin(&cv, &lists, Vec3::new(v.x, v.y, -v.z))) {
            assert_eq!(
                list(&lists, cluster),
                &[0],
                "a lit point's cluster {cluster}"
            );
            lit += 1;
        }
    }
    assert!(lit > 2000, "{lit}");
    // Clusters whose AABB misses the range box get nothing, and there are such clusters
    // inside the sphere (which is what a sphere-only test would list).
    let area = AreaBox::of(&light)
        .unwrap()
        .transformed(&cv.view_from_world, true);
    let (c, r) = view_sphere(&cv, &light).unwrap();
    let [gx, gy, gz] = grid.dims;
    let mut saved = 0;
    for k in 0..gz {
        let zn = slice_depth(k, lists.start, lists.far, gz);
        let zf = slice_depth(k + 1, lists.start, lists.far, gz);
        for y in 0..gy {
            for x in 0..gx {
                let (lo, hi) = cluster_aabb(&cv, &grid, x, y, zn, zf);
                let listed = !list(&lists, grid.index(x, y, k)).is_empty();
                if !area.touches_aabb(lo, hi) {
                    assert!(!listed, "cluster ({x}, {y}, {k}) outside the box");
                    saved += u32::from(sphere_touches_aabb(c, r, lo, hi));
                }
            }
        }
    }
    assert!(
        saved > 50,
        "clusters inside the sphere but outside the box: {saved}"
    );
}
