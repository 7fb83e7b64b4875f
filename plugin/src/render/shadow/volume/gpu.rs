//! GPU side of the shadow volumes: the job table's [`VolumeJob`] (checked against
//! `silhouette.wgsl`'s layout by naga), the mesh store's concatenated edge lists
//! ([`SharedMeshes`]), and the pipelines.
//!
//! Consumes [`VolumeMesh`]es and the device; produces storage buffers (positions as vec4,
//! triangles and edges as `vec4<u32>`, mesh-local indices, every mesh appended once at its
//! first use: a [`MeshBase`] says where), the one compute pipeline (`extrude_main`: one
//! dispatch per frame, per-dispatch cost dominated the extrusion on CPU drivers),
//! the depth pre-pass into the volume stage's own depth-stencil texture, the z-pass and
//! z-fail stencil pipelines and the mask-writing pipeline. Invariants: no buffer binding is
//! empty (a 16-byte placeholder where a mesh has no edges); every pipeline targets
//! `DEPTH_STENCIL_FORMAT` and one `MASK_FORMAT` colour target, so they share one pass.

use bytemuck::{Pod, Zeroable};
use wgpu::util::DeviceExt;

use super::edges::VolumeMesh;
use crate::render::shaders::{self, ShaderDefs, ShaderSpec};
use crate::render::shadow::mask::MASK_FORMAT;

/// The stage's depth-stencil format: 32-bit float depth like the scene's
/// (`targets::DEPTH_FORMAT`) where the device has `DEPTH32FLOAT_STENCIL8`, else the core
/// `Depth24PlusStencil8`.
pub fn depth_stencil_format(device: &wgpu::Device) -> wgpu::TextureFormat {
    if device
        .features()
        .contains(wgpu::Features::DEPTH32FLOAT_STENCIL8)
    {
        wgpu::TextureFormat::Depth32FloatStencil8
    } else {
        wgpu::TextureFormat::Depth24PlusStencil8
    }
}

/// Bit of [`VolumeJob::info`]`[3]`: emit the light and dark caps (z-fail).
pub const FLAG_CAPS: u32 = 1;
/// Bit of [`VolumeJob::info`]`[3]`: the mesh is open, every triangle gets its own volume.
pub const FLAG_OPEN: u32 = 2;
/// Bit of [`VolumeJob::info`]`[3]`: the items are edges (sides), else triangles.
pub const FLAG_EDGES: u32 = 4;

/// One row of the job table: part of a caster's extrusion from one light
/// (`silhouette.wgsl` `VolumeJob`; workgroup row y runs job y).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct VolumeJob {
    /// The frame's rebased `clip_from_world`.
    pub clip_from_world: [[f32; 4]; 4],
    /// The caster's rebased `world_from_local` (`GpuDraw::world_from_local`).
    pub world_from_local: [[f32; 4]; 4],
    /// xyz: camera-relative position (w = 1) or direction of travel (w = 0).
    pub light: [f32; 4],
    /// Items (edges or triangles), region (args slot), region's first vertex, flags.
    pub info: [u32; 4],
    /// The mesh's [`MeshBase`]: first position, triangle, edge; 0.
    pub base: [u32; 4],
}

/// Where a mesh starts in the [`SharedMeshes`] lists.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct MeshBase {
    pub positions: u32,
    pub triangles: u32,
    pub edges: u32,
}

/// One mesh store's volume meshes, concatenated: the CPU lists (appended at a mesh's first
/// use) and their GPU copy (re-uploaded at the next frame after an append, so a scene
/// whose meshes are all known uploads nothing).
#[derive(Default)]
pub struct SharedMeshes {
    positions: Vec<[f32; 4]>,
    triangles: Vec<[u32; 4]>,
    edges: Vec<[u32; 4]>,
    gpu: Option<MeshBuffers>,
}

/// The shared lists on the GPU.
pub struct MeshBuffers {
    pub positions: wgpu::Buffer,
    pub triangles: wgpu::Buffer,
    pub edges: wgpu::Buffer,
}

impl SharedMeshes {
    /// Appends `mesh`; `None` (nothing appended) where an index would pass `u32`.
    pub fn append(&mut self, mesh: &VolumeMesh) -> Option<MeshBase> {
        let fits = |len: usize, more: usize| u32::try_from(len + more).is_ok();
        if !fits(self.positions.len(), mesh.positions.len())
            || !fits(self.triangles.len(), mesh.triangles.len())
            || !fits(self.edges.len(), mesh.edges.len())
        {
            return None;
        }
        let base = MeshBase {
            positions: self.positions.len() as u32,
            triangles: self.triangles.len() as u32,
            edges: self.edges.len() as u32,
        };
        self.positions
            .extend(mesh.positions.iter().map(|p| [p[0], p[1], p[2], 1.0]));
        self.triangles
            .extend(mesh.triangles.iter().map(|t| [t[0], t[1], t[2], 0]));
        self.edges.extend(
            mesh.edges
                .iter()
                .map(|e| [e.v[0], e.v[1], e.faces[0], e.faces[1]]),
        );
        self.gpu = None;
        Some(base)
    }

    /// The largest list, bytes (checked against the device's binding limit).
    pub fn largest_bytes(&self) -> u64 {
        16 * self
            .positions
            .len()
            .max(self.triangles.len())
            .max(self.edges.len()) as u64
    }

    /// The GPU copy, uploaded if an append came since the last.
    pub fn buffers(&mut self, device: &wgpu::Device) -> &MeshBuffers {
        self.gpu.get_or_insert_with(|| MeshBuffers {
            positions: storage(
                device,
                "antumbra volume positions",
                bytemuck::cast_slice(&self.positions),
            ),
            triangles: storage(
                device,
                "antumbra volume triangles",
                bytemuck::cast_slice(&self.triangles),
            ),
            edges: storage(
                device,
                "antumbra volume edges",
                bytemuck::cast_slice(&self.edges),
            ),
        })
    }
}

fn storage(device: &wgpu::Device, label: &str, bytes: &[u8]) -> wgpu::Buffer {
    let placeholder = [0u8; 16];
    device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
        label: Some(label),
        contents: if bytes.is_empty() {
            &placeholder
        } else {
            bytes
        },
        usage: wgpu::BufferUsages::STORAGE,
    })
}

/// WGSL of the extrusion compute pass.
pub const SILHOUETTE_WGSL: &str = include_str!("silhouette.wgsl");
/// WGSL of the stencil and mask passes.
pub const STENCIL_WGSL: &str = include_str!("stencil.wgsl");

/// The extrusion shader (no defs: one variant), composed like every other.
pub fn silhouette_source() -> ShaderSpec {
    shaders::compose(SILHOUETTE_WGSL, ShaderDefs::empty())
}

/// The stencil and mask shader (no defs: one variant).
pub fn stencil_source() -> ShaderSpec {
    shaders::compose(STENCIL_WGSL, ShaderDefs::empty())
}

/// Every pipeline of the stage (cheap clones: the pipeline cache hands out copies).
#[derive(Clone)]
pub struct Pipelines {
    pub layout: wgpu::BindGroupLayout,
    pub extrude: wgpu::ComputePipeline,
    pub depth: wgpu::RenderPipeline,
    pub zpass: wgpu::RenderPipeline,
    pub zfail: wgpu::RenderPipeline,
    pub mask: wgpu::RenderPipeline,
}

/// Volume fragments are pushed this many depth units away from the eye (reverse-Z: down), so
/// a light cap drawn over the caster's own back-facing surface counts as behind it (that
/// surface is then inside the volume, V = 0, as the reference's shadow ray says) even where
/// the extrusion's transform rounds differently from the vertex shader's. 16 units of a
/// 32-bit float depth are ~2e-6 of the depth: micrometres at metres, far below a pixel.
pub const VOLUME_DEPTH_BIAS: i32 = -16;

fn layout_entry(binding: u32, ty: wgpu::BufferBindingType) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility: wgpu::ShaderStages::COMPUTE,
        ty: wgpu::BindingType::Buffer {
            ty,
            has_dynamic_offset: false,
            min_binding_size: None,
        },
        count: None,
    }
}

fn stencil_face(
    pass_op: wgpu::StencilOperation,
    depth_fail_op: wgpu::StencilOperation,
) -> wgpu::StencilFaceState {
    wgpu::StencilFaceState {
        compare: wgpu::CompareFunction::Always,
        fail_op: wgpu::StencilOperation::Keep,
        depth_fail_op,
        pass_op,
    }
}

impl Pipelines {
    pub fn new(device: &wgpu::Device, frame_layout: &wgpu::BindGroupLayout) -> Self {
        use wgpu::BufferBindingType as B;
        use wgpu::StencilOperation as S;
        let format = depth_stencil_format(device);
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("antumbra volume extrude"),
            entries: &[
                layout_entry(0, B::Storage { read_only: true }),
                layout_entry(1, B::Storage { read_only: true }),
                layout_entry(2, B::Storage { read_only: true }),
                layout_entry(3, B::Storage { read_only: true }),
                layout_entry(4, B::Storage { read_only: false }),
                layout_entry(5, B::Storage { read_only: false }),
            ],
        });
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("antumbra volume extrude"),
            source: silhouette_source().wgpu_source(),
        });
        let compute_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("antumbra volume extrude"),
            bind_group_layouts: &[Some(&layout)],
            immediate_size: 0,
        });
        let extrude = device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
            label: Some("antumbra volume extrude"),
            layout: Some(&compute_layout),
            module: &module,
            entry_point: Some("extrude_main"),
            compilation_options: Default::default(),
            cache: None,
        });

        let depth = crate::render::stages::mesh_pipeline(
            device,
            crate::render::stages::MeshPipelineDesc {
                label: "antumbra volume depth pre-pass",
                source: crate::render::shaders::compose(
                    crate::render::shaders::DEPTH_PREPASS,
                    crate::render::shaders::ShaderDefs::empty(),
                ),
                layouts: &[Some(frame_layout)],
                fragment: None,
                targets: &[],
                depth: Some(wgpu::DepthStencilState {
                    format,
                    depth_write_enabled: Some(true),
                    depth_compare: Some(wgpu::CompareFunction::Greater),
                    stencil: Default::default(),
                    bias: Default::default(),
                }),
                cull: Some(wgpu::Face::Back),
            },
        );

        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("antumbra volume stencil"),
            source: stencil_source().wgpu_source(),
        });
        let render_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("antumbra volume stencil"),
            bind_group_layouts: &[],
            immediate_size: 0,
        });
        let no_color = [Some(wgpu::ColorTargetState {
            format: MASK_FORMAT,
            blend: None,
            write_mask: wgpu::ColorWrites::empty(),
        })];
        let color = [Some(wgpu::ColorTargetState {
            format: MASK_FORMAT,
            blend: None,
            write_mask: wgpu::ColorWrites::ALL,
        })];
        let vertex_layout = wgpu::VertexBufferLayout {
            array_stride: 16,
            step_mode: wgpu::VertexStepMode::Vertex,
            attributes: &[wgpu::VertexAttribute {
                format: wgpu::VertexFormat::Float32x4,
                offset: 0,
                shader_location: 0,
            }],
        };
        let render = |label: &str, volume: bool, stencil: wgpu::StencilState| {
            let (vs, fs, targets) = if volume {
                ("vs_volume", "fs_none", &no_color)
            } else {
                ("vs_fullscreen", "fs_shadow", &color)
            };
            let buffers = [Some(vertex_layout.clone())];
            device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                label: Some(label),
                layout: Some(&render_layout),
                vertex: wgpu::VertexState {
                    module: &module,
                    entry_point: Some(vs),
                    compilation_options: Default::default(),
                    buffers: if volume { &buffers } else { &[] },
                },
                // Two-sided: both faces in one pass, the stencil ops per face.
                primitive: wgpu::PrimitiveState::default(),
                depth_stencil: Some(wgpu::DepthStencilState {
                    format,
                    depth_write_enabled: Some(false),
                    depth_compare: Some(if volume {
                        wgpu::CompareFunction::Greater
                    } else {
                        wgpu::CompareFunction::Always
                    }),
                    stencil,
                    bias: wgpu::DepthBiasState {
                        constant: if volume { VOLUME_DEPTH_BIAS } else { 0 },
                        slope_scale: 0.0,
                        clamp: 0.0,
                    },
                }),
                multisample: Default::default(),
                fragment: Some(wgpu::FragmentState {
                    module: &module,
                    entry_point: Some(fs),
                    compilation_options: Default::default(),
                    targets,
                }),
                multiview_mask: None,
                cache: None,
            })
        };
        let counting =
            |front: wgpu::StencilFaceState, back: wgpu::StencilFaceState| wgpu::StencilState {
                front,
                back,
                read_mask: 0xff,
                write_mask: 0xff,
            };
        // z-pass: faces in front of the surface; entering (front) +1, leaving (back) −1.
        let zpass = render(
            "antumbra volume z-pass",
            true,
            counting(
                stencil_face(S::IncrementWrap, S::Keep),
                stencil_face(S::DecrementWrap, S::Keep),
            ),
        );
        // z-fail: faces behind the surface; back +1, front −1.
        let zfail = render(
            "antumbra volume z-fail",
            true,
            counting(
                stencil_face(S::Keep, S::DecrementWrap),
                stencil_face(S::Keep, S::IncrementWrap),
            ),
        );
        let test = wgpu::StencilFaceState {
            compare: wgpu::CompareFunction::NotEqual,
            fail_op: S::Keep,
            depth_fail_op: S::Keep,
            pass_op: S::Keep,
        };
        let mask = render(
            "antumbra volume mask",
            false,
            wgpu::StencilState {
                front: test,
                back: test,
                read_mask: 0xff,
                write_mask: 0,
            },
        );
        Self {
            layout,
            extrude,
            depth,
            zpass,
            zfail,
            mask,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn module(spec: ShaderSpec) -> naga::Module {
        crate::render::tests::validate("shadow volumes", &spec)
    }

    #[test]
    fn volume_shaders_validate_and_job_matches_wgsl_layout() {
        module(stencil_source());
        let module = module(silhouette_source());
        let mut layouter = naga::proc::Layouter::default();
        layouter.update(module.to_ctx()).unwrap();
        let (handle, ty) = module
            .types
            .iter()
            .find(|(_, t)| t.name.as_deref() == Some("VolumeJob"))
            .expect("VolumeJob");
        assert_eq!(layouter[handle].size as usize, size_of::<VolumeJob>());
        let naga::TypeInner::Struct { members, .. } = &ty.inner else {
            panic!("not a struct")
        };
        let offsets: Vec<(String, usize)> = members
            .iter()
            .map(|m| (m.name.clone().unwrap_or_default(), m.offset as usize))
            .collect();
        assert_eq!(
            offsets,
            vec![
                (
                    "clip_from_world".into(),
                    std::mem::offset_of!(VolumeJob, clip_from_world)
                ),
                (
                    "world_from_local".into(),
                    std::mem::offset_of!(VolumeJob, world_from_local)
                ),
                ("light".into(), std::mem::offset_of!(VolumeJob, light)),
                ("info".into(), std::mem::offset_of!(VolumeJob, info)),
                ("base".into(), std::mem::offset_of!(VolumeJob, base)),
            ]
        );
    }
}
