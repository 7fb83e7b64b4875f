//! Tile light culling against a CPU oracle.
//!
//! The oracle reads the GPU depth pre-pass back, rebuilds every tile's frustum in f64 from the
//! same pixel bounds and depth bounds, and decides exactly (sphere vs convex polytope, by the
//! distance from the sphere's centre to the truncated frustum) which light spheres touch each
//! tile; it also records which lights reach a pixel centre of the tile. The GPU lists must
//! contain all of them (no false negatives); false positives are counted and printed.

use antumbra::prelude::*;
use antumbra::render::RenderMode;
use antumbra::render::tiled::{self, LIST_TILE_SIZE, TILE_SIZE, TileListsReadback};
use antumbra::scene::*;
use antumbra_tests::*;
use bevy_ecs::prelude::*;
use glam::{DMat4, DVec3, UVec2, Vec3};

struct XorShift(u32);
impl XorShift {
    fn unit(&mut self) -> f32 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 17;
        self.0 ^= self.0 << 5;
        (self.0 >> 8) as f32 / 16_777_216.0
    }
}

/// The many-lights scene plus random spheres (some close to the camera: deep tiles) and spots.
fn oracle_scene(n: usize, seed: u32) -> SceneDesc {
    let mut desc = many_lights_scene(n);
    let mut rng = XorShift(seed);
    for i in 0..12 {
        let p = Vec3::new(
            -14.0 + 28.0 * rng.unit(),
            0.5 + 5.0 * rng.unit(),
            -14.0 + 28.0 * rng.unit(),
        );
        desc.objects.push(ObjectDesc {
            name: format!("ball_{i}"),
            mesh: MeshDesc::Sphere(0.4 + 1.6 * rng.unit()),
            material: Some(MaterialDesc {
                base_color: Vec3::splat(0.6),
                roughness: 0.4,
                ..Default::default()
            }),
            position: p,
            orientation: Orientation::default(),
            scale: Vec3::ONE,
            casts_shadows: true,
            receives_shadows: true,
            planar_receiver: None,
        });
    }
    for i in 0..16 {
        let p = Vec3::new(
            -15.0 + 30.0 * rng.unit(),
            1.0 + 4.0 * rng.unit(),
            -15.0 + 30.0 * rng.unit(),
        );
        let outer = 10.0 + 70.0 * rng.unit();
        desc.lights.push(LightDesc::Spot(SpotDesc {
            name: format!("spot_{i}"),
            position: p,
            orientation: Orientation::Direction(rng.unit() - 0.5, -1.0, rng.unit() - 0.5),
            intensity: LuminousIntensity::Lumens(2000.0),
            range_m: 3.0 + 6.0 * rng.unit(),
            outer_angle_deg: outer,
            inner_angle_deg: outer * 0.5,
            ..Default::default()
        }));
    }
    desc
}

fn world_with(desc: &SceneDesc, size: UVec2) -> (World, Schedule) {
    let (mut world, schedule) = world(size);
    spawn_scene(&mut world, desc, &assets_dir()).expect("scene");
    (world, schedule)
}

fn dist_point_segment(p: DVec3, a: DVec3, b: DVec3) -> f64 {
    let ab = b - a;
    let t = ((p - a).dot(ab) / ab.length_squared()).clamp(0.0, 1.0);
    (a + ab * t - p).length()
}

/// Distance from `p` to the convex planar polygon `poly` (vertices in order).
fn dist_point_polygon(p: DVec3, poly: &[DVec3]) -> f64 {
    let n = (poly[1] - poly[0]).cross(poly[2] - poly[0]).normalize();
    let q = p - n * n.dot(p - poly[0]);
    let k = poly.len();
    let signs: Vec<f64> = (0..k)
        .map(|i| n.dot((poly[(i + 1) % k] - poly[i]).cross(q - poly[i])))
        .collect();
    if signs.iter().all(|s| *s >= 0.0) || signs.iter().all(|s| *s <= 0.0) {
        return n.dot(p - poly[0]).abs();
    }
    (0..k)
        .map(|i| dist_point_segment(p, poly[i], poly[(i + 1) % k]))
        .fold(f64::MAX, f64::min)
}

/// A tile's frustum truncated at its depth bounds, as 8 view-space corners (near quad, far quad).
struct TileVolume {
    corners: [DVec3; 8],
    /// Pixel-centre positions of the tile's geometry.
    points: Vec<DVec3>,
}

impl TileVolume {
    /// Exact: does the sphere intersect the volume?
    fn touches(&self, c: DVec3, r: f64) -> bool {
        let k = &self.corners;
        let faces: [[usize; 4]; 6] = [
            [0, 1, 2, 3],
            [4, 5, 6, 7],
            [0, 1, 5, 4],
            [1, 2, 6, 5],
            [2, 3, 7, 6],
            [3, 0, 4, 7],
        ];
        if (k[4] - k[0]).length() < 1e-9 * k[0].length() {
            // Flat (one depth): the volume is the near quad.
            return dist_point_polygon(c, &k[..4]) <= r;
        }
        let centroid = k.iter().copied().sum::<DVec3>() / 8.0;
        let inside = faces.iter().all(|f| {
            let n = (k[f[1]] - k[f[0]]).cross(k[f[2]] - k[f[0]]);
            (n.dot(c - k[f[0]]) >= 0.0) == (n.dot(centroid - k[f[0]]) >= 0.0)
        });
        inside
            || faces
                .iter()
                .any(|f| dist_point_polygon(c, &f.map(|i| k[i])) <= r)
    }
}

struct OracleStats {
    gpu: usize,
    exact: usize,
    pixel: usize,
    missed: Vec<String>,
}

/// Checks every tile's GPU list against the oracle.
fn check_tiles(lists: &TileListsReadback, clip_from_view: glam::Mat4) -> OracleStats {
    let view_from_clip: DMat4 = clip_from_view.as_dmat4().inverse();
    let (w, h) = lists.size;
    let p = &lists.params;
    let unproject = |x: f64, y: f64, d: f64| {
        view_from_clip.project_point3(DVec3::new(
            x / w as f64 * 2.0 - 1.0,
            1.0 - y / h as f64 * 2.0,
            d,
        ))
    };
    let mut stats = OracleStats {
        gpu: 0,
        exact: 0,
        pixel: 0,
        missed: Vec::new(),
    };
    for ty in 0..lists.tiles.1 {
        for tx in 0..lists.tiles.0 {
            let listed = lists.tile(tx, ty);
            stats.gpu += listed.len();
            let mut seen = std::collections::HashSet::new();
            for &i in listed {
                assert!(
                    i >= p.first_punctual && i < p.light_count,
                    "tile ({tx},{ty}): index {i} out of range"
                );
                assert!(seen.insert(i), "tile ({tx},{ty}): light {i} listed twice");
            }
            // Lists are per 8×8 list tile, each culled with its own depth bounds.
            let (x0, y0) = (tx * LIST_TILE_SIZE, ty * LIST_TILE_SIZE);
            let (x1, y1) = ((x0 + LIST_TILE_SIZE).min(w), (y0 + LIST_TILE_SIZE).min(h));
            if x0 >= w || y0 >= h {
                assert!(listed.is_empty(), "list tile ({tx},{ty}) is off screen");
                continue;
            }
            let mut points = Vec::new();
            let (mut dmin, mut dmax) = (f32::MAX, 0f32);
            for y in y0..y1 {
                for x in x0..x1 {
                    let d = lists.depth[(y * w + x) as usize];
                    if d > 0.0 {
                        dmin = dmin.min(d);
                        dmax = dmax.max(d);
                        points.push(unproject(x as f64 + 0.5, y as f64 + 0.5, d as f64));
                    }
                }
            }
            if points.is_empty() {
                assert!(
                    listed.is_empty(),
                    "tile ({tx},{ty}) has no geometry but lists lights"
                );
                continue;
            }
            let near = -unproject(0.0, 0.0, dmax as f64).z;
            let far = -unproject(0.0, 0.0, dmin as f64).z;
            let quad = [(x0, y0), (x0, y1), (x1, y1), (x1, y0)]
                .map(|(x, y)| unproject(x as f64, y as f64, 1.0))
                .map(|c| c / -c.z);
            let mut corners = [DVec3::ZERO; 8];
            for i in 0..4 {
                corners[i] = quad[i] * near;
                corners[i + 4] = quad[i] * far;
            }
            let volume = TileVolume { corners, points };

            for (j, s) in lists.spheres.iter().enumerate() {
                let light = p.first_punctual + j as u32;
                let c = DVec3::new(s[0] as f64, s[1] as f64, s[2] as f64);
                // Shrunk a little: f32 on the GPU against f64 here.
                let r = s[3] as f64 * (1.0 - 1e-4) - 1e-4;
                let in_list = listed.contains(&light);
                if volume.touches(c, r) {
                    stats.exact += 1;
                    if !in_list {
                        stats.missed.push(format!(
                            "tile ({tx},{ty}) misses light {light} (sphere {s:?})"
                        ));
                    }
                }
                if volume
                    .points
                    .iter()
                    .any(|q| (*q - c).length_squared() <= r * r)
                {
                    stats.pixel += 1;
                    if !in_list {
                        stats.missed.push(format!(
                            "tile ({tx},{ty}) misses light {light} reaching a pixel"
                        ));
                    }
                }
            }
        }
    }
    stats
}

#[test]
fn gpu_tile_lists_contain_every_light_touching_each_tile() {
    let cases = [
        (
            "many_lights_256+balls+spots",
            oracle_scene(256, 0x1234_5678),
            UVec2::new(320, 180),
        ),
        (
            "many_lights_1024+balls+spots",
            oracle_scene(1024, 0x0BAD_F00D),
            UVec2::new(250, 150),
        ),
    ];
    for (name, desc, size) in cases {
        let (mut world, mut schedule) = world_with(&desc, size);
        schedule.run(&mut world);
        let mut r = renderer();
        r.set_mode(RenderMode::TiledForward);
        r.render_world_to_image(&mut world, size.x, size.y)
            .expect("render");
        let lists = tiled::debug_read_tile_lists(&r, &world).expect("tile lists");
        drop(r);
        let view = world.resource::<ExtractedView>();
        let s = check_tiles(&lists, view.clip_from_view);
        let max = lists.counts.iter().max().copied().unwrap_or(0);
        println!(
            "{name}: {}×{} tiles, {} punctual lights, {} listed (max {max}/tile), exact {} (false positives {:.1} %), reaching a pixel {} ({:.1} % of listed are not), overflow {}",
            lists.tiles.0,
            lists.tiles.1,
            lists.spheres.len(),
            s.gpu,
            s.exact,
            100.0 * (s.gpu - s.exact.min(s.gpu)) as f64 / s.gpu.max(1) as f64,
            s.pixel,
            100.0 * (s.gpu - s.pixel.min(s.gpu)) as f64 / s.gpu.max(1) as f64,
            lists.overflow,
        );
        assert!(
            s.gpu > 0 && s.pixel > 0,
            "{name}: the oracle saw no lit geometry"
        );
        assert_eq!(lists.overflow, 0, "{name}: lists overflowed");
        assert!(
            s.missed.is_empty(),
            "{name}: {} false negatives, e.g.\n{}",
            s.missed.len(),
            s.missed[..s.missed.len().min(10)].join("\n")
        );
    }
}

#[test]
fn overflow_is_counted_and_lists_stay_valid() {
    // 300 lights in one spot: every tile that sees them lists 256 and drops the rest.
    let mut desc = many_lights_scene(0);
    let mut rng = XorShift(7);
    for i in 0..300 {
        desc.lights.push(LightDesc::Point(PointDesc {
            name: format!("crowd_{i}"),
            position: Vec3::new(rng.unit() - 0.5, 0.5 + rng.unit(), rng.unit() - 0.5),
            range_m: 30.0,
            ..Default::default()
        }));
    }
    let size = UVec2::new(128, 72);
    let (mut world, mut schedule) = world_with(&desc, size);
    schedule.run(&mut world);
    let mut r = renderer();
    r.set_mode(RenderMode::TiledForward);
    let mut overflow = 0;
    for _ in 0..4 {
        schedule.run(&mut world);
        r.render_world_to_image(&mut world, size.x, size.y)
            .expect("render");
        overflow = world.resource::<FrameStats>().light_list_overflow;
    }
    let lists = tiled::debug_read_tile_lists(&r, &world).expect("tile lists");
    r.set_mode(RenderMode::Forward);
    drop(r);
    // Overflow is counted per 16×16 cull tile (its level-1 list); a tile that dropped lights
    // has full 8×8 lists (every crowd light reaches all of it).
    let per_tile = TILE_SIZE / LIST_TILE_SIZE;
    let full = (0..lists.tiles.1 / per_tile)
        .flat_map(|ty| (0..lists.tiles.0 / per_tile).map(move |tx| (tx, ty)))
        .filter(|&(tx, ty)| {
            (0..per_tile * per_tile).any(|s| {
                let (x, y) = (tx * per_tile + s % per_tile, ty * per_tile + s / per_tile);
                lists.tile(x, y).len() as u32 == tiled::TILE_CAPACITY
            })
        })
        .count() as u32;
    println!(
        "overflow: {} dropped, {full} tiles with full lists, reported {overflow}",
        lists.overflow
    );
    assert!(
        full > 0 && lists.overflow == full * 44,
        "every full tile drops 300 − 256 lights"
    );
    assert_eq!(
        overflow, lists.overflow,
        "FrameStats reports the (late) overflow count"
    );
    assert!(lists.counts.iter().all(|c| *c <= tiled::TILE_CAPACITY));
}

fn many_lights_world(n: usize, size: UVec2) -> (World, Schedule) {
    world_with(&many_lights_scene(n), size)
}

/// As `modes.rs`'s light-change test, for the tiled modes only (their per-mode light copies
/// and spheres must follow the change in the next frame).
#[test]
fn light_changes_show_in_the_next_frame_in_tiled_modes() {
    use antumbra::metrics::{self, CompareOptions};
    for mode in [RenderMode::TiledForward, RenderMode::TiledDeferred] {
        let (mut world, mut schedule) = many_lights_world(16, UVec2::new(128, 72));
        let before = render_hdr_mode(&mut world, &mut schedule, mode);
        let mut q = world.query_filtered::<Entity, With<PointLight>>();
        let mut lights: Vec<Entity> = q.iter(&world).collect();
        lights.sort();
        world.despawn(lights[0]);
        world.get_mut::<Transform>(lights[1]).unwrap().translation += Vec3::new(0.5, 0.0, 0.5);
        world.spawn((
            PointLight {
                intensity: LuminousIntensity::Lumens(50_000.0),
                range_m: 6.0,
                ..Default::default()
            },
            Transform::from_translation(Vec3::new(0.0, 1.0, 0.0)),
        ));
        // Two frames in the mode without switching: the change must show in the second.
        schedule.run(&mut world);
        let after = {
            let mut r = renderer();
            r.set_mode(mode);
            r.render_world_to_image(&mut world, 128, 72)
                .expect("render");
            r.read_hdr().expect("hdr")
        };
        let forward = render_hdr_mode(&mut world, &mut schedule, RenderMode::Forward);
        assert!(
            after.at(64, 40)[0] > 2.0 * before.at(64, 40)[0] + 1e-3,
            "{mode}: the added light does not show"
        );
        let exposure = world.resource::<ExtractedView>().exposure;
        let r = metrics::compare(
            128,
            72,
            &forward.rgb,
            &after.rgb,
            &CompareOptions::new(exposure),
        );
        println!(
            "changed mode={mode} flip_mean={:.5} hdr_rel_p99={:.5}",
            r.flip_mean, r.hdr_rel_p99
        );
        assert!(
            r.flip_mean <= 0.005 && r.hdr_rel_p99 <= 0.01,
            "{mode}: frame after the change differs from forward"
        );
    }
}

/// Exact (covered pixel, punctual light within range) pairs of the frame whose reverse-Z depth
/// is `depth` (brute force; the scene's lights are point lights).
fn in_range_pairs(depth: &[f32], size: UVec2, world: &World) -> u64 {
    let view = world.resource::<ExtractedView>();
    let lights = &world.resource::<antumbra::light::FrameLights>().lights;
    let world_from_clip = view.clip_from_world.inverse();
    let mut pairs = 0;
    for y in 0..size.y {
        for x in 0..size.x {
            let d = depth[(y * size.x + x) as usize];
            if d <= 0.0 {
                continue;
            }
            let ndc = glam::Vec4::new(
                (x as f32 + 0.5) / size.x as f32 * 2.0 - 1.0,
                1.0 - (y as f32 + 0.5) / size.y as f32 * 2.0,
                d,
                1.0,
            );
            let w = world_from_clip * ndc;
            let p = w.truncate() / w.w;
            pairs += lights
                .iter()
                .filter(|l| !l.is_directional())
                .filter(|l| (p - l.position_f32()).length_squared() < l.range_m * l.range_m)
                .count() as u64;
        }
    }
    pairs
}

/// The counting permutations (`Renderer::set_count_light_evaluations`): every in-range pair is
/// evaluated (evaluations ≥ pairs: lists are conservative), and the ratio stays near the
/// benchmark's. Measured (many_lights N = 64, 192×108, lavapipe): tiled-forward 2.04,
/// tiled-deferred 2.04 (3.12 with 16×16 lists), clustered 2.14 evaluations per pair (small
/// images: tiles are large).
#[test]
fn light_evaluations_cover_every_in_range_pair() {
    let size = UVec2::new(192, 108);
    let mut r = renderer();
    for mode in [
        RenderMode::TiledForward,
        RenderMode::TiledDeferred,
        RenderMode::Clustered,
    ] {
        let (mut world, mut schedule) = many_lights_world(64, size);
        schedule.run(&mut world);
        r.set_mode(mode);
        r.set_count_light_evaluations(true);
        r.render_world_to_image(&mut world, size.x, size.y)
            .expect("render");
        let evals = r.light_evaluations();
        r.set_count_light_evaluations(false);
        let depth = r.read_depth().expect("depth");
        r.set_mode(RenderMode::Forward);
        let pairs = in_range_pairs(&depth, size, &world);
        let evals = evals.expect("the culled modes count");
        let ratio = evals as f64 / pairs as f64;
        println!("{mode}: evaluations {evals} pairs {pairs} per pair {ratio:.3}");
        assert!(pairs > 10_000, "{mode}: {pairs} pairs");
        assert!(
            evals >= pairs,
            "{mode}: {evals} evaluations < {pairs} in-range pairs"
        );
        assert!(ratio < 6.0, "{mode}: {ratio} evaluations per pair");
    }
    r.set_mode(RenderMode::Clustered);
    assert_eq!(r.light_evaluations(), None, "counting off");
    r.set_mode(RenderMode::Forward);
}
