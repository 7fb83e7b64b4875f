//! Light volumes shared by the deferred modes: unit meshes that circumscribe a light's range,
//! their pipelines and the instanced draws that rasterize "L" once per light.
//!
//! Consumes the frame's light list (sorted directional, point, spot — `FrameLights`' contract)
//! and a fragment shader; produces additive draws: one instanced draw per light kind (spots
//! take two: narrow ones as a cone, wide ones as a sphere). Cost O(n) vertices + the pixels each
//! volume covers; nothing is uploaded per frame (the vertex stage reads `lights[instance]`).
//!
//! Depth: volumes draw their *back* faces (front-face culling) with `LessEqual` on the stored
//! reverse-Z depth and no depth write. A back face passes where it lies behind (or on) the
//! visible surface, i.e. where that surface can be inside the volume. Unlike testing the front
//! faces, this needs no special case when the camera is inside the volume (its front faces
//! are then behind the camera or clipped, the back faces are not), and the infinite far plane
//! never clips a back face. Surfaces in front of the volume also pass; the range window and
//! the cone factor make their contribution exactly 0 (it costs shading, not correctness; a
//! stencil pass would remove it at the price of a pass per light). Sky pixels (depth 0) fail
//! every test. Full-screen triangles (directional lights) sit at depth 0 and test `Less`, so
//! they shade every pixel but the sky.
//!
//! Natively stencil-shadowed `Volume` lights (deferred only, `volumes/native.rs`): drawn alone
//! after their own stencil pass with the `native` variant of their draw's pipeline (same depth
//! test, plus stencil `Equal 0` against the volume stage's depth-stencil).

use std::collections::HashMap;

use glam::Vec3;

use crate::render::frame::FrameCtx;
use crate::render::pipeline_variants::Variants;
use wgpu::util::DeviceExt;

use crate::light::LightKinds;
use crate::render::gpu_types::{GpuLight, LIGHT_DIRECTIONAL, LIGHT_POINT, LIGHT_SPOT};
use crate::render::shaders::{ShaderDefs, ShaderSpec};
use crate::render::shadow::volume::native::NativeVolumes;
use crate::render::stages;

pub(crate) use crate::render::shaders::compose;

mod native;
pub(crate) use native::{Step, plan};

/// Sides of the spot pyramid (its faces are tangent to the true cone).
const SPOT_SIDES: u32 = 16;

/// One draw of the light pass: which volume, which vertex entry point, which light kind.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub(crate) enum VolumeDraw {
    /// Full-screen triangle per directional light.
    Directional,
    /// Icosphere around the range sphere.
    Point,
    /// Pyramid around the cone (outer half-angle ≤ ~63°, see `SPOT_WIDE_COS2` in the WGSL).
    SpotCone,
    /// Bounding sphere of wide spots (the same instances; each vertex stage skips the others).
    SpotSphere,
    /// Icosphere around an area light's culling sphere (range + half-diagonal).
    Area,
}

impl VolumeDraw {
    pub(crate) const ALL: [VolumeDraw; 5] = [
        VolumeDraw::Directional,
        VolumeDraw::Point,
        VolumeDraw::SpotCone,
        VolumeDraw::SpotSphere,
        VolumeDraw::Area,
    ];

    /// The one light-kind feature its shader module is composed with.
    pub(crate) fn feature(self) -> ShaderDefs {
        match self {
            VolumeDraw::Directional => ShaderDefs::LIGHT_DIRECTIONAL,
            VolumeDraw::Point => ShaderDefs::LIGHT_POINT,
            VolumeDraw::SpotCone | VolumeDraw::SpotSphere => ShaderDefs::LIGHT_SPOT,
            VolumeDraw::Area => ShaderDefs::AREA_LIGHTS,
        }
    }

    /// The frame's shaping features this kind of light can use (IES and cube cookies on
    /// points, IES and projected cookies on spots, tiled cookies on directional lights), so
    /// a module compiles only the shaping its lights can have.
    pub(crate) fn shaping_of(self, kinds: LightKinds) -> LightKinds {
        match self {
            VolumeDraw::Directional => LightKinds {
                cookie_tiled: kinds.cookie_tiled,
                ..Default::default()
            },
            VolumeDraw::Point => LightKinds {
                ies: kinds.ies,
                cookie_cube: kinds.cookie_cube,
                ..Default::default()
            },
            VolumeDraw::SpotCone | VolumeDraw::SpotSphere => LightKinds {
                ies: kinds.ies,
                cookie_projected: kinds.cookie_projected,
                ..Default::default()
            },
            // Area lights have no shaping.
            VolumeDraw::Area => LightKinds::default(),
        }
    }

    fn entry(self) -> &'static str {
        match self {
            VolumeDraw::Directional => "vs_fullscreen",
            VolumeDraw::Point => "vs_point",
            VolumeDraw::SpotCone => "vs_spot_cone",
            VolumeDraw::SpotSphere => "vs_spot_sphere",
            VolumeDraw::Area => "vs_area",
        }
    }
}

/// A unit mesh (positions only) in GPU buffers.
struct VolumeMesh {
    vertices: wgpu::Buffer,
    indices: wgpu::Buffer,
    index_count: u32,
}

impl VolumeMesh {
    fn new(
        device: &wgpu::Device,
        label: &str,
        (positions, indices): (Vec<[f32; 3]>, Vec<u16>),
    ) -> Self {
        let vertices = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some(label),
            contents: bytemuck::cast_slice(&positions),
            usage: wgpu::BufferUsages::VERTEX,
        });
        let index_count = indices.len() as u32;
        let indices = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some(label),
            contents: bytemuck::cast_slice(&indices),
            usage: wgpu::BufferUsages::INDEX,
        });
        Self {
            vertices,
            indices,
            index_count,
        }
    }
}

/// Flips triangles so each faces away from `inside` (counter-clockwise seen from outside = the
/// front face, which the light pass culls).
fn orient_outward(positions: &[[f32; 3]], indices: &mut [u16], inside: Vec3) {
    for tri in indices.chunks_exact_mut(3) {
        let [a, b, c] = [0, 1, 2].map(|k| Vec3::from(positions[tri[k] as usize]));
        if (b - a).cross(c - a).dot((a + b + c) / 3.0 - inside) < 0.0 {
            tri.swap(1, 2);
        }
    }
}

/// An icosphere (one subdivision, 80 faces) scaled so that every face lies outside the unit
/// sphere: the vertices sit at 1/inradius, so the closest point of each face plane is ≥ 1.
pub(crate) fn unit_icosphere() -> (Vec<[f32; 3]>, Vec<u16>) {
    let t = (1.0 + 5f32.sqrt()) / 2.0;
    let mut v: Vec<Vec3> = [
        (-1.0, t, 0.0),
        (1.0, t, 0.0),
        (-1.0, -t, 0.0),
        (1.0, -t, 0.0),
        (0.0, -1.0, t),
        (0.0, 1.0, t),
        (0.0, -1.0, -t),
        (0.0, 1.0, -t),
        (t, 0.0, -1.0),
        (t, 0.0, 1.0),
        (-t, 0.0, -1.0),
        (-t, 0.0, 1.0),
    ]
    .iter()
    .map(|&(x, y, z)| Vec3::new(x, y, z).normalize())
    .collect();
    let faces: [[u16; 3]; 20] = [
        [0, 11, 5],
        [0, 5, 1],
        [0, 1, 7],
        [0, 7, 10],
        [0, 10, 11],
        [1, 5, 9],
        [5, 11, 4],
        [11, 10, 2],
        [10, 7, 6],
        [7, 1, 8],
        [3, 9, 4],
        [3, 4, 2],
        [3, 2, 6],
        [3, 6, 8],
        [3, 8, 9],
        [4, 9, 5],
        [2, 4, 11],
        [6, 2, 10],
        [8, 6, 7],
        [9, 8, 1],
    ];
    let mut midpoints = HashMap::new();
    let mut mid = |a: u16, b: u16, v: &mut Vec<Vec3>| -> u16 {
        *midpoints.entry((a.min(b), a.max(b))).or_insert_with(|| {
            v.push(((v[a as usize] + v[b as usize]) * 0.5).normalize());
            (v.len() - 1) as u16
        })
    };
    let mut indices = Vec::new();
    for [a, b, c] in faces {
        let (ab, bc, ca) = (mid(a, b, &mut v), mid(b, c, &mut v), mid(c, a, &mut v));
        indices.extend_from_slice(&[a, ab, ca, b, bc, ab, c, ca, bc, ab, bc, ca]);
    }
    let inradius = indices
        .chunks_exact(3)
        .map(|t| {
            let [a, b, c] = [0, 1, 2].map(|k| v[t[k] as usize]);
            (b - a).cross(c - a).normalize().dot(a).abs()
        })
        .fold(f32::INFINITY, f32::min);
    let positions: Vec<[f32; 3]> = v.iter().map(|p| (*p / inradius).to_array()).collect();
    orient_outward(&positions, &mut indices, Vec3::ZERO);
    (positions, indices)
}

/// A pyramid around the unit cone (apex at the origin, axis +z, half-angle 45°, height 1):
/// the ring's edges are tangent to the circle of radius 1 at z = 1 (vertices at 1/cos(π/N)), and
/// the flat base at z = 1 bounds the spherical cap, whose points all have z ≤ 1. The vertex
/// stage scales x, y by tan θ_outer and everything by the range.
pub(crate) fn unit_spot_pyramid() -> (Vec<[f32; 3]>, Vec<u16>) {
    let n = SPOT_SIDES;
    let r = 1.0 / (std::f32::consts::PI / n as f32).cos();
    let mut positions = vec![[0.0, 0.0, 0.0], [0.0, 0.0, 1.0]];
    for j in 0..n {
        let phi = j as f32 / n as f32 * std::f32::consts::TAU;
        positions.push([r * phi.cos(), r * phi.sin(), 1.0]);
    }
    let mut indices = Vec::new();
    for j in 0..n as u16 {
        let (a, b) = (2 + j, 2 + (j + 1) % n as u16);
        indices.extend_from_slice(&[0, a, b, 1, b, a]);
    }
    orient_outward(&positions, &mut indices, Vec3::new(0.0, 0.0, 0.5));
    (positions, indices)
}

/// Start of each kind's range in a sorted light list: `[directional, point, spot, area, end]`
/// (rectangles and disks are one range: one volume draw shades both).
pub(crate) fn kind_ranges(lights: &[GpuLight]) -> [u32; 5] {
    debug_assert!(
        lights.is_sorted_by_key(|l| l.kind),
        "FrameLights are sorted by kind"
    );
    let dir_end = lights.partition_point(|l| l.kind == LIGHT_DIRECTIONAL) as u32;
    let point_end = lights.partition_point(|l| l.kind <= LIGHT_POINT) as u32;
    let spot_end = lights.partition_point(|l| l.kind <= LIGHT_SPOT) as u32;
    [0, dir_end, point_end, spot_end, lights.len() as u32]
}

/// The light pass of a deferred mode: volume meshes and pipelines built lazily per
/// [`VolumeDraw`] and shadows on/off (so only the light kinds present are compiled) and cached.
pub(crate) struct LightVolumes {
    label: &'static str,
    /// Composes the light pass's WGSL for one light-kind feature set (+ `SHADOWS`).
    compose: fn(ShaderDefs) -> ShaderSpec,
    layout: wgpu::PipelineLayout,
    /// The `SHADOWS` permutations' layout: the same groups 0 and 1, the shadow group at 3.
    shadowed_layout: wgpu::PipelineLayout,
    targets: Vec<Option<wgpu::ColorTargetState>>,
    sphere: VolumeMesh,
    cone: VolumeMesh,
    /// By draw, shadow features (`stages::shadow_features`) and the shaping features of that
    /// draw (`VolumeDraw::shaping_of`); a superset of the shaping stands in (`pipeline_variants`).
    pipelines: Variants<VolumeKey, wgpu::RenderPipeline>,
    /// This frame's pipeline per draw ([`LightVolumes::select`], in `VolumeDraw::ALL` order).
    selected: [Option<wgpu::RenderPipeline>; 5],
    /// This frame's stencil-testing pipeline per draw for its native `Volume` lights
    /// (`select_native`, `volumes/native.rs`); all `None` unless the frame is native.
    selected_native: [Option<wgpu::RenderPipeline>; 5],
}

/// A volume pipeline's key: draw, shadow features, the draw's shaping kinds, and whether it
/// tests the volume stage's stencil (`NativeVolumes::stencil_tested`: native frames only).
type VolumeKey = (VolumeDraw, ShaderDefs, LightKinds, bool);

impl LightVolumes {
    /// `layouts`: group 0 = frame, group 1 = the mode's G-buffer reads; `shadow`: the shadow
    /// sampling layout (group 3 of the shadowed permutations; group 1 stays the G-buffer, so
    /// it is never empty, see `render::shadow`). `targets`: the additive colour targets the
    /// fragment stage (`fs_main`) writes.
    pub(crate) fn new(
        device: &wgpu::Device,
        label: &'static str,
        compose: fn(ShaderDefs) -> ShaderSpec,
        layouts: &[Option<&wgpu::BindGroupLayout>],
        shadow: &wgpu::BindGroupLayout,
        targets: Vec<Option<wgpu::ColorTargetState>>,
    ) -> Self {
        let mut shadowed = layouts.to_vec();
        shadowed.resize(crate::render::shadow::GROUP as usize, None);
        shadowed.push(Some(shadow));
        Self {
            label,
            compose,
            layout: device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
                label: Some(label),
                bind_group_layouts: layouts,
                immediate_size: 0,
            }),
            shadowed_layout: device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
                label: Some(label),
                bind_group_layouts: &shadowed,
                immediate_size: 0,
            }),
            targets,
            sphere: VolumeMesh::new(device, "light volume: icosphere", unit_icosphere()),
            cone: VolumeMesh::new(device, "light volume: spot pyramid", unit_spot_pyramid()),
            pipelines: Variants::new(
                "light volume",
                |(draw, shadow, shaping, _)| {
                    let f = draw.feature() | crate::render::shaping::features(*shaping);
                    stages::with_shadow_features(f, *shadow)
                },
                // A stencil-testing pipeline has another depth-stencil format: never a
                // stand-in for a plain one, nor the reverse.
                |c, k| (c.0, c.3) == (k.0, k.3),
            ),
            selected: Default::default(),
            selected_native: Default::default(),
        }
    }

    /// The WGSL of one draw's module (also used by validation tests): its light-kind
    /// feature, the frame's shaping features that kind uses, `SHADOWS`.
    #[cfg(test)]
    pub(crate) fn source_of(
        compose: fn(ShaderDefs) -> ShaderSpec,
        draw: VolumeDraw,
        shadows: bool,
        kinds: LightKinds,
    ) -> ShaderSpec {
        let shadow = stages::with_shadows(ShaderDefs::empty(), shadows);
        Self::source_with(compose, draw, shadow, kinds)
    }

    /// [`LightVolumes::source_of`] with the frame's shadow features (`stages::shadow_features`:
    /// the lean build when the frame allows it).
    pub(crate) fn source_with(
        compose: fn(ShaderDefs) -> ShaderSpec,
        draw: VolumeDraw,
        shadow: ShaderDefs,
        kinds: LightKinds,
    ) -> ShaderSpec {
        let f = draw.feature() | crate::render::shaping::features(draw.shaping_of(kinds));
        compose(stages::with_shadow_features(f, shadow))
    }

    /// The build of one draw's pipeline, to run on the compiling thread.
    fn build(
        &self,
        device: &wgpu::Device,
        (draw, shadow, shaping, native): VolumeKey,
    ) -> impl FnOnce() -> wgpu::RenderPipeline + Send + 'static {
        let shadows = !shadow.is_empty();
        let (label, compose, targets) = (self.label, self.compose, self.targets.clone());
        let layout = if shadows {
            self.shadowed_layout.clone()
        } else {
            self.layout.clone()
        };
        let device = device.clone();
        move || {
            let label = format!(
                "{label}: {draw:?}{}{}",
                if shadows { "+shadows" } else { "" },
                if native { "+stencil" } else { "" }
            );
            let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
                label: Some(&label),
                source: Self::source_with(compose, draw, shadow, shaping).wgpu_source(),
            });
            let fullscreen = draw == VolumeDraw::Directional;
            let depth = if fullscreen {
                wgpu::CompareFunction::Less
            } else {
                wgpu::CompareFunction::LessEqual
            };
            let positions = wgpu::VertexBufferLayout {
                array_stride: 12,
                step_mode: wgpu::VertexStepMode::Vertex,
                attributes: &wgpu::vertex_attr_array![0 => Float32x3],
            };
            let buffers = [Some(positions)];
            device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                label: Some(&label),
                layout: Some(&layout),
                vertex: wgpu::VertexState {
                    module: &module,
                    entry_point: Some(draw.entry()),
                    compilation_options: Default::default(),
                    buffers: if fullscreen { &[] } else { &buffers },
                },
                primitive: wgpu::PrimitiveState {
                    // Back faces only: see the module docs.
                    cull_mode: (!fullscreen).then_some(wgpu::Face::Front),
                    ..Default::default()
                },
                depth_stencil: Some(if native {
                    let format = crate::render::shadow::volume::gpu::depth_stencil_format(&device);
                    NativeVolumes::stencil_tested(format, depth)
                } else {
                    stages::depth_state(false, depth)
                }),
                multisample: Default::default(),
                fragment: Some(wgpu::FragmentState {
                    module: &module,
                    entry_point: Some("fs_main"),
                    compilation_options: Default::default(),
                    targets: &targets,
                }),
                multiview_mask: None,
                cache: None,
            })
        }
    }

    /// Looks this frame's pipelines up (before its light pass; stand-ins counted): one per
    /// light kind present in `ctx.prepared.lights`, with `shadow` (`stages::shadow_features`)
    /// and the shaping of `kinds` that draw uses; then warms each draw's forward warm set
    /// (`pipeline_fallback::warm_keys`: the superset shaping where supersets pay, unshadowed
    /// and with the lean shadow build).
    pub(crate) fn select(&mut self, ctx: &mut FrameCtx, shadow: ShaderDefs, kinds: LightKinds) {
        let [dir, point, spot, area, end] = kind_ranges(&ctx.prepared.lights);
        let ranges = [dir..point, point..spot, spot..area, spot..area, area..end];
        let mut fallbacks = 0;
        for (i, draw) in VolumeDraw::ALL.into_iter().enumerate() {
            let selected = (!ranges[i].is_empty())
                .then(|| {
                    let key = (draw, shadow, draw.shaping_of(kinds), false);
                    self.pipelines.get(ctx, key, self.build(ctx.device, key))
                })
                .flatten()
                .map(|(p, fallback)| {
                    fallbacks += u32::from(fallback);
                    p
                });
            self.selected[i] = selected;
        }
        ctx.report.fallback_pipelines += fallbacks;
        let warm = crate::render::pipeline_fallback::warm_keys(ctx, false);
        let keys = VolumeDraw::ALL.into_iter().flat_map(|draw| {
            warm[..2]
                .iter()
                .map(move |(k, f)| (draw, *f, draw.shaping_of(k.kinds), false))
        });
        let device = ctx.device;
        self.pipelines
            .warm_once(ctx, keys, |key| self.build(device, key));
    }

    /// Records one instanced draw per light kind present with the pipelines
    /// [`LightVolumes::select`] chose for the same `shadow` and `kinds` (the caller set groups
    /// 0 and 1 — and 3 when `shadow` is not empty — and began a pass with a read-only depth
    /// attachment). Returns the draw calls.
    pub(crate) fn draw(
        &self,
        _device: &wgpu::Device,
        pass: &mut wgpu::RenderPass<'_>,
        lights: &[GpuLight],
        _shadow: ShaderDefs,
        _kinds: LightKinds,
    ) -> u32 {
        let [dir, point, spot, area, end] = kind_ranges(lights);
        let mut calls = 0;
        for (draw, instances) in [
            (VolumeDraw::Directional, dir..point),
            (VolumeDraw::Point, point..spot),
            (VolumeDraw::SpotCone, spot..area),
            (VolumeDraw::SpotSphere, spot..area),
            (VolumeDraw::Area, area..end),
        ] {
            // A pipeline that failed to compile (reported): that kind is not drawn.
            let Some(pipeline) = self.selected[draw as usize].as_ref() else {
                continue;
            };
            calls += self.draw_instances(pass, draw, pipeline, instances);
        }
        calls
    }

    /// One instanced draw of `draw`'s volume with `pipeline` (none for an empty range).
    fn draw_instances(
        &self,
        pass: &mut wgpu::RenderPass<'_>,
        draw: VolumeDraw,
        pipeline: &wgpu::RenderPipeline,
        instances: std::ops::Range<u32>,
    ) -> u32 {
        if instances.is_empty() {
            return 0;
        }
        pass.set_pipeline(pipeline);
        let mesh = match draw {
            VolumeDraw::Directional => {
                pass.draw(0..3, instances);
                return 1;
            }
            VolumeDraw::Point | VolumeDraw::SpotSphere | VolumeDraw::Area => &self.sphere,
            VolumeDraw::SpotCone => &self.cone,
        };
        pass.set_vertex_buffer(0, mesh.vertices.slice(..));
        pass.set_index_buffer(mesh.indices.slice(..), wgpu::IndexFormat::Uint16);
        // instance_index starts at `instances.start`: the vertex stage reads lights[i].
        pass.draw_indexed(0..mesh.index_count, 0, instances);
        1
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every face plane of a closed convex mesh is at distance ≥ `min` from the origin along
    /// its outward normal (i.e. the mesh contains the ball of radius `min`).
    fn min_face_distance((p, idx): &(Vec<[f32; 3]>, Vec<u16>), inside: Vec3) -> f32 {
        idx.chunks_exact(3)
            .map(|t| {
                let [a, b, c] = [0, 1, 2].map(|k| Vec3::from(p[t[k] as usize]));
                let n = (b - a).cross(c - a).normalize();
                assert!(
                    n.dot((a + b + c) / 3.0 - inside) > 0.0,
                    "faces point outward"
                );
                n.dot(a - inside)
            })
            .fold(f32::INFINITY, f32::min)
    }

    #[test]
    fn icosphere_circumscribes_the_unit_sphere() {
        let mesh = unit_icosphere();
        assert_eq!(mesh.1.len(), 80 * 3);
        let d = min_face_distance(&mesh, Vec3::ZERO);
        assert!((1.0 - 1e-5..1.01).contains(&d), "closest face at {d}");
    }

    #[test]
    fn pyramid_contains_the_spherical_sector() {
        let (p, idx) = unit_spot_pyramid();
        // Sample the 45°, range 1 sector (the vertex stage maps other angles affinely, which
        // keeps the containment) and check each point against every face plane.
        let planes: Vec<(Vec3, Vec3)> = idx
            .chunks_exact(3)
            .map(|t| {
                let [a, b, c] = [0, 1, 2].map(|k| Vec3::from(p[t[k] as usize]));
                ((b - a).cross(c - a).normalize(), a)
            })
            .collect();
        let theta = std::f32::consts::FRAC_PI_4;
        for i in 0..=20 {
            for j in 0..64 {
                let (a, phi) = (
                    theta * i as f32 / 20.0,
                    j as f32 / 64.0 * std::f32::consts::TAU,
                );
                let q = Vec3::new(a.sin() * phi.cos(), a.sin() * phi.sin(), a.cos());
                for (n, o) in &planes {
                    assert!(
                        n.dot(q - *o) <= 1e-5,
                        "sector point {q} outside the pyramid"
                    );
                }
            }
        }
        min_face_distance(&(p, idx), Vec3::new(0.0, 0.0, 0.5));
    }

    #[test]
    fn kind_ranges_split_the_sorted_list() {
        let l = |kind| GpuLight {
            kind,
            ..Default::default()
        };
        assert_eq!(kind_ranges(&[l(0), l(1), l(1), l(2)]), [0, 1, 3, 4, 4]);
        assert_eq!(kind_ranges(&[l(2), l(2)]), [0, 0, 0, 2, 2]);
        assert_eq!(kind_ranges(&[]), [0, 0, 0, 0, 0]);
        // Rectangles and disks are one range after the spots.
        assert_eq!(kind_ranges(&[l(1), l(2), l(3), l(4)]), [0, 0, 1, 2, 4]);
    }
}
