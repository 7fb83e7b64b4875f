//! Tile light culling shared by both tiled modes (`tile_cull.wgsl`).
//!
//! Consumes the frame's lights and view and the depth buffer (single- or multisampled);
//! produces, on the GPU, per 8×8 list tile the indices of the punctual lights whose bounding
//! sphere touches the list tile's frustum (culled in two levels per 16×16 workgroup tile; see
//! the WGSL file for the tests), and an overflow counter read back asynchronously.
//!
//! CPU side per frame: the [`GpuTileParams`] uniform and one view-space bounding sphere per
//! punctual light ([`cull_spheres`]: point = position + range, spot = the tightest sphere
//! around its cone, [`crate::light::spot_bounding_sphere`]), 16 B per light.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

use bytemuck::{Pod, Zeroable};
use glam::{Mat4, Vec3};

use crate::camera::ExtractedView;
use crate::render::gpu_types::{GpuLight, LIGHT_DIRECTIONAL, LIGHT_SPOT};
use crate::render::shaders::{ShaderDefs, ShaderSpec};

/// Tile edge, pixels. Must match `TILE_SIZE` in tiled.inc.wgsl.
pub const TILE_SIZE: u32 = 16;
/// Light indices one tile list holds. Must match `TILE_CAPACITY` in tiled.inc.wgsl.
pub const TILE_CAPACITY: u32 = 256;
/// Edge of a light-list tile, pixels (2×2 per cull tile). Must match `LIST_TILE_SIZE`.
pub const LIST_TILE_SIZE: u32 = 8;

pub const TILE_CULL: &str = include_str!("tile_cull.wgsl");
pub const TILED_FORWARD: &str = include_str!("tiled_forward.wgsl");
pub const GBUFFER: &str = include_str!("gbuffer.wgsl");
pub const TILED_DEFERRED: &str = include_str!("tiled_deferred.wgsl");
pub const BLIT: &str = include_str!("blit.wgsl");

pub use crate::render::shaders::compose;

/// Mirrors `TileParams` in tiled.inc.wgsl (176 bytes).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct GpuTileParams {
    pub view_from_world: [[f32; 4]; 4],
    pub view_from_clip: [[f32; 4]; 4],
    pub size: [u32; 2],
    pub tiles: [u32; 2],
    pub first_punctual: u32,
    pub light_count: u32,
    /// The light-list grid, 2 × `tiles` (8×8-pixel lists).
    pub list_tiles: [u32; 2],
    /// Slots per list ([`list_capacity`]): the list of list tile t starts at t × this.
    pub list_capacity: u32,
    pub _pad: [u32; 3],
}

/// Bytes the light-list buffer may take: wgpu's default `max_storage_buffer_binding_size`
/// (128 MiB, lavapipe's limit too).
pub const LIST_BUFFER_MAX_BYTES: u64 = 128 << 20;

/// Slots per light list for a list grid: [`TILE_CAPACITY`], or fewer when that many would
/// not fit [`LIST_BUFFER_MAX_BYTES`] (from 3840 × 2160 up: 4096² gets 128; further lights of a
/// list are dropped and counted as overflow, as past `TILE_CAPACITY`).
pub fn list_capacity(list_tiles: (u32, u32)) -> u32 {
    let lists = (u64::from(list_tiles.0) * u64::from(list_tiles.1)).max(1);
    (LIST_BUFFER_MAX_BYTES / 4 / lists).clamp(1, u64::from(TILE_CAPACITY)) as u32
}

/// Tile grid for a target size.
pub fn tile_grid(size: (u32, u32)) -> (u32, u32) {
    (
        size.0.max(1).div_ceil(TILE_SIZE),
        size.1.max(1).div_ceil(TILE_SIZE),
    )
}

/// The light-list grid for a target size: 2 × [`tile_grid`] (lists past the edge stay empty).
pub fn list_grid(size: (u32, u32)) -> (u32, u32) {
    let (x, y) = tile_grid(size);
    (2 * x, 2 * y)
}

/// Number of leading directional lights (the frame's lights are sorted directional, point, spot).
pub fn first_punctual(lights: &[GpuLight]) -> u32 {
    lights
        .iter()
        .take_while(|l| l.kind == LIGHT_DIRECTIONAL)
        .count() as u32
}

/// View-space bounding spheres (centre, radius) of lights `first_punctual(lights)..`, in order.
/// A directional light out of order gets an all-covering sphere.
pub fn cull_spheres(lights: &[GpuLight], view_from_world: Mat4) -> Vec<[f32; 4]> {
    let first = first_punctual(lights) as usize;
    lights[first..]
        .iter()
        .map(|l| {
            let (centre, radius) = match l.kind {
                LIGHT_SPOT => crate::light::spot_bounding_sphere(
                    Vec3::from(l.position),
                    Vec3::from(l.direction),
                    l.range,
                    l.spot_cos_outer.clamp(-1.0, 1.0).acos(),
                ),
                LIGHT_DIRECTIONAL => (Vec3::ZERO, 3.0e38),
                _ => l.area_sphere().unwrap_or((Vec3::from(l.position), l.range)),
            };
            view_from_world
                .transform_point3(centre)
                .extend(radius)
                .to_array()
        })
        .collect()
}

pub fn tile_params(view: &ExtractedView, lights: &[GpuLight], size: (u32, u32)) -> GpuTileParams {
    let tiles = tile_grid(size);
    GpuTileParams {
        view_from_world: view.view_from_world.to_cols_array_2d(),
        view_from_clip: view.clip_from_view.inverse().to_cols_array_2d(),
        size: [size.0.max(1), size.1.max(1)],
        tiles: [tiles.0, tiles.1],
        first_punctual: first_punctual(lights),
        light_count: lights.len() as u32,
        list_tiles: [2 * tiles.0, 2 * tiles.1],
        list_capacity: list_capacity((2 * tiles.0, 2 * tiles.1)),
        _pad: [0; 3],
    }
}

pub fn buffer(
    device: &wgpu::Device,
    label: &str,
    size: u64,
    usage: wgpu::BufferUsages,
) -> wgpu::Buffer {
    device.create_buffer(&wgpu::BufferDescriptor {
        label: Some(label),
        size,
        usage,
        mapped_at_creation: false,
    })
}

pub fn layout_entry(
    binding: u32,
    visibility: wgpu::ShaderStages,
    ty: wgpu::BindingType,
) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility,
        ty,
        count: None,
    }
}

pub fn uniform_ty() -> wgpu::BindingType {
    wgpu::BindingType::Buffer {
        ty: wgpu::BufferBindingType::Uniform,
        has_dynamic_offset: false,
        min_binding_size: None,
    }
}

pub fn storage_ty(read_only: bool) -> wgpu::BindingType {
    wgpu::BindingType::Buffer {
        ty: wgpu::BufferBindingType::Storage { read_only },
        has_dynamic_offset: false,
        min_binding_size: None,
    }
}

pub fn texture_ty(sample_type: wgpu::TextureSampleType) -> wgpu::BindingType {
    wgpu::BindingType::Texture {
        sample_type,
        view_dimension: wgpu::TextureViewDimension::D2,
        multisampled: false,
    }
}

/// The cull's feature set: `base` plus `MSAA_DEPTH` for a multisampled depth buffer.
pub fn cull_features(base: ShaderDefs, samples: u32) -> ShaderDefs {
    base.with_if(ShaderDefs::MSAA_DEPTH, samples > 1)
}

pub fn compute_pipeline(
    device: &wgpu::Device,
    label: &str,
    source: ShaderSpec,
    entry: &str,
    layouts: &[Option<&wgpu::BindGroupLayout>],
) -> wgpu::ComputePipeline {
    let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some(label),
        source: source.wgpu_source(),
    });
    let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
        label: Some(label),
        bind_group_layouts: layouts,
        immediate_size: 0,
    });
    device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
        label: Some(label),
        layout: Some(&layout),
        module: &module,
        entry_point: Some(entry),
        compilation_options: Default::default(),
        cache: None,
    })
}

/// Per-frame culling inputs (bind group 1 of the culling shaders): params, spheres, depth.
pub struct TileCuller {
    /// For a single-sample depth buffer.
    pub layout: wgpu::BindGroupLayout,
    /// For a multisampled one (`MSAA_DEPTH`: tiled forward with MSAA).
    pub layout_msaa: wgpu::BindGroupLayout,
    params: wgpu::Buffer,
    spheres: wgpu::Buffer,
    /// The bind group and the depth texture it was made for.
    group: Option<(wgpu::Texture, wgpu::BindGroup)>,
    pub overflow: OverflowCounter,
    pub tiles: (u32, u32),
}

impl TileCuller {
    pub fn new(device: &wgpu::Device) -> Self {
        let c = wgpu::ShaderStages::COMPUTE;
        let layout = |multisampled| {
            device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
                label: Some("tile cull inputs layout"),
                entries: &[
                    layout_entry(0, c, uniform_ty()),
                    layout_entry(1, c, storage_ty(true)),
                    layout_entry(
                        2,
                        c,
                        wgpu::BindingType::Texture {
                            sample_type: wgpu::TextureSampleType::Depth,
                            view_dimension: wgpu::TextureViewDimension::D2,
                            multisampled,
                        },
                    ),
                ],
            })
        };
        let u = wgpu::BufferUsages::COPY_DST;
        Self {
            layout: layout(false),
            layout_msaa: layout(true),
            params: buffer(
                device,
                "tile params",
                size_of::<GpuTileParams>() as u64,
                wgpu::BufferUsages::UNIFORM | u,
            ),
            spheres: buffer(
                device,
                "tile cull spheres",
                64 * 16,
                wgpu::BufferUsages::STORAGE | u,
            ),
            group: None,
            overflow: OverflowCounter::new(device),
            tiles: (0, 0),
        }
    }

    pub fn params_buffer(&self) -> &wgpu::Buffer {
        &self.params
    }

    /// Writes this frame's params and spheres; returns the inputs bind group (group 1).
    pub fn prepare(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        view: &ExtractedView,
        lights: &[GpuLight],
        depth: &wgpu::Texture,
    ) -> &wgpu::BindGroup {
        let size = (depth.width(), depth.height());
        self.tiles = tile_grid(size);
        queue.write_buffer(
            &self.params,
            0,
            bytemuck::bytes_of(&tile_params(view, lights, size)),
        );
        let spheres = cull_spheres(lights, view.view_from_world);
        let bytes = (spheres.len() * 16) as u64;
        if bytes > self.spheres.size() {
            let usage = wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST;
            self.spheres = buffer(
                device,
                "tile cull spheres",
                bytes.next_power_of_two(),
                usage,
            );
            self.group = None;
        }
        if !spheres.is_empty() {
            queue.write_buffer(&self.spheres, 0, bytemuck::cast_slice(&spheres));
        }
        if self.group.as_ref().is_none_or(|(t, _)| t != depth) {
            let depth_view = depth.create_view(&Default::default());
            let group = device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("tile cull inputs"),
                layout: if depth.sample_count() > 1 {
                    &self.layout_msaa
                } else {
                    &self.layout
                },
                entries: &[
                    wgpu::BindGroupEntry {
                        binding: 0,
                        resource: self.params.as_entire_binding(),
                    },
                    wgpu::BindGroupEntry {
                        binding: 1,
                        resource: self.spheres.as_entire_binding(),
                    },
                    wgpu::BindGroupEntry {
                        binding: 2,
                        resource: wgpu::BindingResource::TextureView(&depth_view),
                    },
                ],
            });
            self.group = Some((depth.clone(), group));
        }
        &self.group.as_ref().expect("group was just made").1
    }
}

#[derive(Clone, Copy, PartialEq, Eq)]
enum Slot {
    Idle,
    /// A copy into it was recorded (submitted by the time the next frame records).
    Copied,
    Mapping,
}

const READBACK_SLOTS: usize = 3;

/// The frame's overflow counter (dropped (tile, light) pairs), read back without stalling:
/// cleared and copied to a free staging slot each frame, mapped on the next frame's record,
/// read when mapped. [`Self::last`] is therefore one (sometimes two) frames late; a frame
/// that finds no free slot is not counted.
pub struct OverflowCounter {
    pub buffer: wgpu::Buffer,
    slots: Vec<(wgpu::Buffer, Slot, Arc<AtomicBool>)>,
    pub last: u32,
}

impl OverflowCounter {
    fn new(device: &wgpu::Device) -> Self {
        let storage = wgpu::BufferUsages::STORAGE
            | wgpu::BufferUsages::COPY_DST
            | wgpu::BufferUsages::COPY_SRC;
        let map = wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST;
        Self {
            buffer: buffer(device, "tile overflow", 4, storage),
            slots: (0..READBACK_SLOTS)
                .map(|_| {
                    (
                        buffer(device, "tile overflow readback", 4, map),
                        Slot::Idle,
                        Arc::new(AtomicBool::new(false)),
                    )
                })
                .collect(),
            last: 0,
        }
    }

    /// Before the culling pass: collects finished readbacks and clears the counter.
    pub fn begin(&mut self, device: &wgpu::Device, encoder: &mut wgpu::CommandEncoder) {
        for (buffer, state, done) in &mut self.slots {
            if *state == Slot::Copied {
                let done = done.clone();
                buffer.slice(..).map_async(wgpu::MapMode::Read, move |r| {
                    done.store(r.is_ok(), Ordering::Release)
                });
                *state = Slot::Mapping;
            }
        }
        let _ = device.poll(wgpu::PollType::Poll);
        for (buffer, state, done) in &mut self.slots {
            if *state == Slot::Mapping && done.swap(false, Ordering::AcqRel) {
                if let Ok(view) = buffer.slice(..).get_mapped_range() {
                    self.last = bytemuck::pod_read_unaligned(&view[..4]);
                }
                buffer.unmap();
                *state = Slot::Idle;
            }
        }
        encoder.clear_buffer(&self.buffer, 0, None);
    }

    /// After the culling pass: copies the counter into a free staging slot.
    pub fn end(&mut self, encoder: &mut wgpu::CommandEncoder) {
        if let Some((buffer, state, _)) = self.slots.iter_mut().find(|(_, s, _)| *s == Slot::Idle) {
            encoder.copy_buffer_to_buffer(&self.buffer, 0, buffer, 0, 4);
            *state = Slot::Copied;
        }
    }
}

/// Light lists of the 8×8 list tiles in storage (tiled forward; the debug readback).
/// Memory: 4 B × list tiles × ([`list_capacity`] + 1), e.g. 8.4 MB at 960×540 (120 × 68).
pub struct TileLists {
    /// The list grid ([`list_grid`]).
    pub tiles: (u32, u32),
    pub counts: wgpu::Buffer,
    pub lists: wgpu::Buffer,
}

impl TileLists {
    pub fn new(device: &wgpu::Device, tiles: (u32, u32)) -> Self {
        let n = (tiles.0 * tiles.1) as u64;
        let usage = wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC;
        Self {
            tiles,
            counts: buffer(device, "tile light counts", n * 4, usage),
            lists: buffer(
                device,
                "tile light lists",
                n * u64::from(list_capacity(tiles)) * 4,
                usage,
            ),
        }
    }
}
