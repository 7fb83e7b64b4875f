//! Stencil shadow volumes (Crow 1977; Heidmann 1991; z-fail: Everitt & Kilgard 2002) for
//! lights with `ShadowTechnique::Volume`, written into their screen-space mask layers
//! (`render::shadow::mask`; docs/shadow-volumes.md).
//!
//! Consumes the frame (`FrameCtx`: rebased view, packed lights and draws, `FrameShadows`'
//! `casts_shadow`, the `MeshStore`) and the `Volume` lights' [`MaskLayer`]s; produces V = 0
//! in each such layer wherever that light's shadow-volume count is not zero (the layer was
//! cleared to 1 before). Per frame, in the `shadow masks` group:
//! 1. `shadow volume depth`: the scene's opaque depth into the stage's own depth-stencil
//!    texture (the scene's `Depth32Float` has no stencil), the standard depth pre-pass shader;
//! 2. `shadow volume extrude` (compute, one dispatch per frame over a job table of every
//!    caster and light): the silhouette edges' sides
//!    (and the caps for z-fail) as clip-space triangles, extruded to infinity (w = 0) — the
//!    infinite reverse-Z projection puts w = 0 at depth 0 exactly, so the far plane clips
//!    nothing and `unclipped_depth` is not needed (`render/workarounds.rs`);
//! 3. per light, `shadow volume stencil`: stencil cleared, scissored to the light's reach,
//!    the z-pass volumes then the z-fail volumes drawn two-sided in one pass
//!    (`draw_indirect`, counts from the compute pass's atomics), then a full-screen triangle
//!    writing 0 where the stencil is not 0. In a native frame (`FrameCtx::native_stencil`:
//!    forward multi-pass at 1×) this step is left to the mode: [`native::NativeVolumes`]
//!    records each light's stencil before that light's stencil-tested draws, and the layers
//!    stay 1.
//!
//! Pipelines: one set (`gpu::Pipelines`), compiled by the renderer's pipeline compiler
//! (`Variants::exact("shadow volumes")`), warmed from the first frame whose scene has a
//! `Volume` light ([`VolumeStage::warm`]); until it is ready (`Compilation::Background` only)
//! the volume lights are drawn unshadowed (their layers stay 1), as other features' stand-ins
//! draw the frame without the feature (docs/pipeline-compilation.md).
//!
//! Invariants: a mesh's edge list is built once, at its first use (`edges::VolumeMesh`), and
//! appended to its mesh store's shared lists (`gpu::SharedMeshes`);
//! open meshes are shadowed correctly by per-triangle volumes, with a warning naming them,
//! always counted z-fail (the eye can see through their culled back side, which z-pass
//! would miscount; blended casters likewise: they are not in the depth); for closed opaque
//! casters, per caster and light, `choice::choose_method` picks z-pass only where it is
//! provably exact. The 8-bit stencil counts modulo 256 (wrap ops): a pixel inside a multiple of 256
//! volumes reads lit. Why in the mask: every mode reads the mask the same way, so one writer
//! serves all seven.

pub mod choice;
pub mod edges;
pub mod fill;
pub mod gpu;
pub mod native;

use std::collections::{HashMap, HashSet};
use std::sync::Arc;

use glam::{Mat4, Vec3};
use wgpu::util::DeviceExt;

use self::choice::{LightGeometry, Method, Scissor, choose_method, light_scissor, near_radius};
use self::edges::VolumeMesh;
use self::gpu::{FLAG_CAPS, FLAG_EDGES, FLAG_OPEN, MeshBase, Pipelines, SharedMeshes, VolumeJob};
use crate::mesh::MeshId;
use crate::render::frame::FrameCtx;
use crate::render::gpu_types::{LIGHT_DIRECTIONAL, LIGHT_FLAG_UNBOUNDED};
use crate::render::pass::{self, RenderPassSpec};
use crate::render::pipeline_variants::Variants;
use crate::render::shadow::mask::MaskLayer;
use crate::shadow::ShadowTechnique;

/// Threads per workgroup of `extrude_main`.
const WORKGROUP: u32 = 64;
/// The most workgroups per job (dispatch x): a bigger job's threads loop. Rows of a job
/// with fewer items exit at once.
const MAX_GROUPS_PER_JOB: u32 = 64;

/// What the last frame's volumes did (tests, benchmarks).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct VolumeCounts {
    /// Volume lights drawn (a light whose reach is off-screen draws nothing).
    pub lights: u32,
    /// (caster, light) pairs counted z-pass and z-fail.
    pub zpass: u32,
    pub zfail: u32,
    /// Pairs whose caster is an open mesh (per-triangle volumes).
    pub open: u32,
    /// Vertices the volume buffer can hold (the worst case of every pair).
    pub vertex_capacity: u64,
    /// Of `lights`, those shadowed natively by the mode's stencil test (`native`).
    pub native: u32,
}

struct Mesh {
    data: VolumeMesh,
    base: MeshBase,
}

/// One caster's extrusion from one light.
struct Job {
    region: u32,
    draw: usize,
    mesh: Arc<Mesh>,
    method: Method,
}

/// One light's pass.
struct LightPass<'a> {
    layer: &'a MaskLayer<'a>,
    scissor: Scissor,
}

/// The shadow-volume writer (run by the mask stage for `Volume` lights).
pub struct VolumeStage {
    /// The one pipeline set (key `()`), through the renderer's compiler.
    pipelines: Variants<(), Pipelines>,
    /// Per (mesh store, mesh): the edge list and where it starts in `shared` (`None`: no
    /// triangles, or too big for the shared lists).
    meshes: HashMap<(u64, MeshId), Option<Arc<Mesh>>>,
    /// Per mesh store: its used meshes' lists, concatenated.
    shared: HashMap<u64, SharedMeshes>,
    warned: HashSet<(u64, MeshId)>,
    depth: Option<((u32, u32), wgpu::TextureView)>,
    /// Volume vertex buffer and its capacity, vertices.
    vertices: Option<(u64, wgpu::Buffer)>,
    /// The last frame's draw arguments (`fill::fill` reads them back).
    last_args: Option<wgpu::Buffer>,
    pub counts: VolumeCounts,
    /// This frame's natively shadowed lights (`FrameCtx::native_stencil` frames).
    native: Option<native::NativeVolumes>,
    /// `Renderer::set_native_stencil` (default on).
    native_allowed: bool,
}

impl Default for VolumeStage {
    fn default() -> Self {
        Self {
            pipelines: Variants::exact("shadow volumes").warm_on_cpu(),
            meshes: HashMap::new(),
            shared: HashMap::new(),
            warned: HashSet::new(),
            depth: None,
            vertices: None,
            last_args: None,
            counts: VolumeCounts::default(),
            native: None,
            native_allowed: true,
        }
    }
}

/// The world box of a local box under `m`.
fn world_box(m: &Mat4, (lo, hi): ([f32; 3], [f32; 3])) -> (Vec3, Vec3) {
    let (mut a, mut b) = (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY));
    for corner in 0..8 {
        let p = Vec3::new(
            if corner & 1 == 0 { lo[0] } else { hi[0] },
            if corner & 2 == 0 { lo[1] } else { hi[1] },
            if corner & 4 == 0 { lo[2] } else { hi[2] },
        );
        let w = m.transform_point3(p);
        a = a.min(w);
        b = b.max(w);
    }
    (a, b)
}

fn sphere_meets_box(center: Vec3, radius: f32, (lo, hi): (Vec3, Vec3)) -> bool {
    center.clamp(lo, hi).distance_squared(center) <= radius * radius
}

impl VolumeStage {
    /// The pipelines' build, for the compiling thread.
    fn build(ctx: &FrameCtx) -> impl FnOnce() -> Pipelines + Send + 'static {
        let (device, frame) = (ctx.device.clone(), ctx.layouts.frame.clone());
        move || Pipelines::new(&device, &frame)
    }

    /// Requests the pipelines in the background, once (the mask stage calls it from the first
    /// frame whose scene has a `Volume` light; every adapter: small pipelines).
    pub fn warm(&self, ctx: &FrameCtx) {
        self.pipelines.warm_once(ctx, [()], |()| Self::build(ctx));
    }

    /// The edge list of `mesh`, built and uploaded at its first use.
    fn mesh(&mut self, ctx: &FrameCtx, id: MeshId) -> Option<Arc<Mesh>> {
        let key = (ctx.input.meshes.store_id(), id);
        if let Some(m) = self.meshes.get(&key) {
            return m.clone();
        }
        let shared = self.shared.entry(key.0).or_default();
        let made = ctx.input.meshes.get(id).and_then(|data| {
            let v = VolumeMesh::build(data);
            if v.triangles.is_empty() {
                return None;
            }
            let Some(base) = shared.append(&v) else {
                log::warn!(
                    "shadow volumes: mesh {:?} does not fit the shared edge lists: not shadowed",
                    data.name
                );
                return None;
            };
            if !v.closed && self.warned.insert(key) {
                log::warn!(
                    "shadow volumes: mesh {:?} is not closed ({} boundary, {} non-manifold edges): \
                     every triangle gets its own volume (correct, ~4x the fill of a closed mesh)",
                    data.name,
                    v.boundary_edges,
                    v.nonmanifold_edges
                );
            }
            Some(Arc::new(Mesh { data: v, base }))
        });
        self.meshes.insert(key, made.clone());
        made
    }

    /// Writes the `Volume` lights' layers (see the module docs).
    pub fn write(
        &mut self,
        ctx: &mut FrameCtx,
        encoder: &mut wgpu::CommandEncoder,
        layers: &[MaskLayer],
    ) {
        self.counts = VolumeCounts::default();
        self.native = None;
        let mine: Vec<&MaskLayer> = layers
            .iter()
            .filter(|l| l.technique == ShadowTechnique::Volume)
            .collect();
        let Some(shadows) = ctx.input.shadows else {
            return;
        };
        if mine.is_empty() {
            return;
        }
        // Compiling (Background only): the volume lights unshadowed this frame.
        let Some(pipelines) = self.pipelines.if_ready(ctx, (), Self::build(ctx)) else {
            return;
        };
        let pipelines = &pipelines;
        let view = &ctx.prepared.view;
        let size = ctx.size();
        let eye = view.position.as_vec3();
        let aspect = size.0.max(1) as f32 / size.1.max(1) as f32;
        let near = near_radius(view.fov_y_rad, aspect, view.near_m);
        let clip_from_world = view.clip_from_world;

        // Plan: the lights on screen, their casters, each pair's method and region.
        let mut passes = Vec::new();
        let mut jobs: Vec<Job> = Vec::new();
        for layer in &mine {
            let Some(light) = ctx.prepared.lights.get(layer.frame_light as usize).copied() else {
                continue;
            };
            let (geometry, sphere) = if light.kind == LIGHT_DIRECTIONAL {
                let direction = Vec3::from_array(light.direction);
                (LightGeometry::Directional { direction }, None)
            } else {
                let position = Vec3::from_array(light.position);
                let bounded = light.flags & LIGHT_FLAG_UNBOUNDED == 0;
                (
                    LightGeometry::Point { position },
                    bounded.then_some((position, light.range)),
                )
            };
            let Some(scissor) = light_scissor(&clip_from_world, size, sphere) else {
                continue;
            };
            let slot = passes.len() as u32;
            passes.push(LightPass { layer, scissor });
            for (i, item) in ctx.input.draws.items.iter().enumerate() {
                if !shadows.casts_shadow.get(i).copied().unwrap_or(true) {
                    continue;
                }
                let Some(draw) = ctx.prepared.draws.get(i) else {
                    continue;
                };
                let Some(mesh) = self.mesh(ctx, item.mesh) else {
                    continue;
                };
                let model = Mat4::from_cols_array_2d(&draw.world_from_local);
                let aabb = world_box(&model, mesh.data.aabb);
                if sphere.is_some_and(|(c, r)| !sphere_meets_box(c, r, aabb)) {
                    continue;
                }
                // z-pass assumes the eye ray never crosses the caster before the visible
                // surface. An open mesh's culled back side and a blended caster (not in the
                // depth) can be crossed unseen: z-fail, which counts only what lies behind.
                let method = if mesh.data.closed && !item.blend {
                    choose_method(aabb, geometry, eye, near)
                } else {
                    Method::ZFail
                };
                jobs.push(Job {
                    region: 2 * slot + u32::from(method == Method::ZFail),
                    draw: i,
                    mesh,
                    method,
                });
            }
        }
        if passes.is_empty() {
            return;
        }

        // Regions: each light's z-pass then z-fail vertices, sized for the worst case.
        let regions = 2 * passes.len();
        let mut region_size = vec![0u64; regions];
        for job in &jobs {
            region_size[job.region as usize] += job_vertices(&job.mesh.data, job.method);
        }
        let mut first = vec![0u64; regions];
        let mut total = 0u64;
        for r in 0..regions {
            first[r] = total;
            total += region_size[r];
        }
        let limits = ctx.device.limits();
        let max_vertices = limits
            .max_storage_buffer_binding_size
            .min(limits.max_buffer_size)
            / 16;
        if total > max_vertices || total > u32::MAX as u64 {
            log::warn!(
                "shadow volumes: {total} volume vertices exceed the device's buffer limit \
                 ({max_vertices}): the volume lights are drawn unshadowed this frame"
            );
            return;
        }
        self.counts = VolumeCounts {
            lights: passes.len() as u32,
            zpass: jobs.iter().filter(|j| j.method == Method::ZPass).count() as u32,
            zfail: jobs.iter().filter(|j| j.method == Method::ZFail).count() as u32,
            open: jobs.iter().filter(|j| !j.mesh.data.closed).count() as u32,
            vertex_capacity: total,
            native: 0,
        };

        let device = ctx.device;
        if self.depth.as_ref().map(|d| d.0) != Some(size) {
            let texture = device.create_texture(&wgpu::TextureDescriptor {
                label: Some("antumbra volume depth-stencil"),
                size: wgpu::Extent3d {
                    width: size.0.max(1),
                    height: size.1.max(1),
                    depth_or_array_layers: 1,
                },
                mip_level_count: 1,
                sample_count: 1,
                dimension: wgpu::TextureDimension::D2,
                format: gpu::depth_stencil_format(device),
                usage: wgpu::TextureUsages::RENDER_ATTACHMENT,
                view_formats: &[],
            });
            self.depth = Some((size, texture.create_view(&Default::default())));
        }
        let want = total.max(3);
        if self.vertices.as_ref().is_none_or(|v| v.0 < want) {
            // Grow by half again, so a scene that grows a little does not reallocate each frame.
            let capacity = (want + want / 2).min(max_vertices.max(want));
            let buffer = device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("antumbra volume vertices"),
                size: capacity * 16,
                usage: wgpu::BufferUsages::STORAGE
                    | wgpu::BufferUsages::VERTEX
                    | wgpu::BufferUsages::COPY_SRC,
                mapped_at_creation: false,
            });
            self.vertices = Some((capacity, buffer));
        }
        let (_, vertices) = self.vertices.as_ref().expect("made above");
        let (_, depth_view) = self.depth.as_ref().expect("made above");

        // Indirect arguments per region: (count, 1 instance, first vertex, 0). Fresh buffers
        // each call (not queue writes): several views of one frame share the encoder.
        let args: Vec<[u32; 4]> = (0..regions).map(|r| [0, 1, first[r] as u32, 0]).collect();
        let args = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("antumbra volume draw args"),
            contents: bytemuck::cast_slice(&args),
            usage: wgpu::BufferUsages::STORAGE
                | wgpu::BufferUsages::INDIRECT
                | wgpu::BufferUsages::COPY_SRC,
        });
        // The job table: per pair, its edges (closed) and its triangles (caps or open).
        let mut table: Vec<VolumeJob> = Vec::new();
        for job in &jobs {
            let m = &job.mesh.data;
            let light =
                &ctx.prepared.lights[passes[(job.region / 2) as usize].layer.frame_light as usize];
            let light = if light.kind == LIGHT_DIRECTIONAL {
                [
                    light.direction[0],
                    light.direction[1],
                    light.direction[2],
                    0.0,
                ]
            } else {
                [light.position[0], light.position[1], light.position[2], 1.0]
            };
            let base = job.mesh.base;
            let mut push = |items: usize, flags: u32| {
                table.push(VolumeJob {
                    clip_from_world: clip_from_world.to_cols_array_2d(),
                    world_from_local: ctx.prepared.draws[job.draw].world_from_local,
                    light,
                    info: [
                        items as u32,
                        job.region,
                        first[job.region as usize] as u32,
                        flags,
                    ],
                    base: [base.positions, base.triangles, base.edges, 0],
                });
            };
            let caps = if job.method == Method::ZFail {
                FLAG_CAPS
            } else {
                0
            };
            if m.closed {
                push(m.edges.len(), FLAG_EDGES);
                if caps != 0 {
                    push(m.triangles.len(), caps);
                }
            } else {
                push(m.triangles.len(), FLAG_OPEN | caps);
            }
        }
        table.retain(|j| j.info[0] > 0);
        let shared = self.shared.entry(ctx.input.meshes.store_id()).or_default();
        if shared.largest_bytes() > limits.max_storage_buffer_binding_size {
            log::warn!(
                "shadow volumes: the casters' edge lists ({} bytes) exceed the device's binding \
                 limit: the volume lights are drawn unshadowed this frame",
                shared.largest_bytes()
            );
            return;
        }
        let meshes = shared.buffers(device);
        // Dispatch y is the job; chunks of at most `max_groups` rows, bound at an offset the
        // device's storage alignment allows.
        let max_groups = limits.max_compute_workgroups_per_dimension;
        let job_size = size_of::<VolumeJob>() as u64;
        let align = limits.min_storage_buffer_offset_alignment as u64;
        let step = align / gcd(job_size, align);
        let chunk = ((max_groups as u64 / step) * step).max(step) as usize;
        let groups_x = table
            .iter()
            .map(|j| j.info[0].div_ceil(WORKGROUP))
            .max()
            .unwrap_or(0)
            .clamp(1, MAX_GROUPS_PER_JOB.min(max_groups));
        let job_buffer = (!table.is_empty()).then(|| {
            device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some("antumbra volume jobs"),
                contents: bytemuck::cast_slice(&table),
                usage: wgpu::BufferUsages::STORAGE,
            })
        });
        let dispatches: Vec<(wgpu::BindGroup, u32)> = match &job_buffer {
            None => Vec::new(),
            Some(job_buffer) => (0..table.len())
                .step_by(chunk)
                .map(|start| {
                    let rows = chunk.min(table.len() - start);
                    let entries = [
                        wgpu::BindGroupEntry {
                            binding: 0,
                            resource: wgpu::BindingResource::Buffer(wgpu::BufferBinding {
                                buffer: job_buffer,
                                offset: start as u64 * job_size,
                                size: wgpu::BufferSize::new(rows as u64 * job_size),
                            }),
                        },
                        entry(1, &meshes.positions),
                        entry(2, &meshes.triangles),
                        entry(3, &meshes.edges),
                        entry(4, vertices),
                        entry(5, &args),
                    ];
                    let group = device.create_bind_group(&wgpu::BindGroupDescriptor {
                        label: Some("antumbra volume extrude"),
                        layout: &pipelines.layout,
                        entries: &entries,
                    });
                    (group, rows as u32)
                })
                .collect(),
        };

        let depth_attachment = |clear_depth: bool| wgpu::RenderPassDepthStencilAttachment {
            view: depth_view,
            depth_ops: Some(wgpu::Operations {
                load: if clear_depth {
                    wgpu::LoadOp::Clear(0.0)
                } else {
                    wgpu::LoadOp::Load
                },
                store: wgpu::StoreOp::Store,
            }),
            stencil_ops: Some(wgpu::Operations {
                load: wgpu::LoadOp::Clear(0),
                store: wgpu::StoreOp::Discard,
            }),
        };
        let depth_pipeline = &pipelines.depth;
        let spec = RenderPassSpec::new("shadow volume depth", &[], Some(depth_attachment(true)));
        pass::render(ctx, encoder, spec, |pass, ctx| {
            pass.set_bind_group(0, ctx.frame_group, &[]);
            crate::render::stages::draw_meshes(pass, ctx, depth_pipeline, None)
        });
        pass::compute(ctx, encoder, "shadow volume extrude", |pass, _| {
            pass.set_pipeline(&pipelines.extrude);
            for (group, rows) in &dispatches {
                pass.set_bind_group(0, group, &[]);
                pass.dispatch_workgroups(groups_x, *rows, 1);
            }
        });
        self.last_args = Some(args.clone());
        if ctx.native_stencil {
            // The mode records each light's stencil before that light's draws.
            self.counts.native = passes.len() as u32;
            self.native = Some(native::NativeVolumes {
                pipelines: pipelines.clone(),
                vertices: vertices.clone(),
                args: args.clone(),
                depth: depth_view.clone(),
                format: gpu::depth_stencil_format(device),
                lights: passes
                    .iter()
                    .enumerate()
                    .map(|(slot, p)| {
                        native::NativeLight::new(
                            p.layer.frame_light,
                            slot as u32,
                            p.scissor,
                            p.layer.view.clone(),
                        )
                    })
                    .collect(),
            });
            return;
        }
        for (slot, light) in passes.iter().enumerate() {
            let color = [Some(pass::color(light.layer.view, None))];
            let spec = RenderPassSpec::new(
                "shadow volume stencil",
                &color,
                Some(depth_attachment(false)),
            );
            let s = light.scissor;
            pass::render(ctx, encoder, spec, |pass, _| {
                pass.set_scissor_rect(s.x, s.y, s.width, s.height);
                pass.set_vertex_buffer(0, vertices.slice(..));
                pass.set_pipeline(&pipelines.zpass);
                pass.draw_indirect(&args, (2 * slot as u64) * 16);
                pass.set_pipeline(&pipelines.zfail);
                pass.draw_indirect(&args, (2 * slot as u64 + 1) * 16);
                pass.set_pipeline(&pipelines.mask);
                pass.set_stencil_reference(0);
                pass.draw(0..3, 0..1);
                3
            });
        }
    }
}

impl crate::render::Renderer {
    /// What the shadow volumes did in the last frame (tests, benchmarks).
    pub fn shadow_volume_counts(&self) -> VolumeCounts {
        self.shadow.volume_stage().counts
    }

    /// The last frame's shadow-volume stencil fill: volume pixels rasterized per screen
    /// pixel, over every volume light (benchmarks; reads back, blocking).
    pub fn shadow_volume_fill(&self) -> Option<f64> {
        self.shadow
            .volume_stage()
            .read_fill(&self.device, &self.queue)
    }
}

fn entry(binding: u32, buffer: &wgpu::Buffer) -> wgpu::BindGroupEntry<'_> {
    wgpu::BindGroupEntry {
        binding,
        resource: buffer.as_entire_binding(),
    }
}

/// The most vertices one pair writes (`VolumeMesh::max_volume_vertices` by method).
fn job_vertices(m: &VolumeMesh, method: Method) -> u64 {
    let (e, t) = (m.edges.len() as u64, m.triangles.len() as u64);
    match (m.closed, method) {
        (true, Method::ZPass) => 6 * e,
        (true, Method::ZFail) => 6 * e + 6 * t,
        (false, Method::ZPass) => 18 * t,
        (false, Method::ZFail) => 24 * t,
    }
}

fn gcd(a: u64, b: u64) -> u64 {
    if b == 0 { a } else { gcd(b, a % b) }
}
