//! The wgpu renderer a game owns.
//!
//! Consumes the plugin's plain-data frame resources (`ExtractedView`, `FrameLights`,
//! `FrameDraws`) and the asset stores — never ECS queries; produces an image in a texture view
//! the game provides (its swapchain, or an offscreen texture), plus `FrameStats`.
//!
//! A forward frame, as recorded by [`Renderer::render`]:
//! 1. upload: view constants always; lights and draws only when their resources changed;
//! 2. `forward`: opaque meshes shaded with every visible light into the HDR target;
//! 3. `tonemap`: exposed HDR → PBR Neutral → the game's target.

pub mod assets;
pub mod context;
pub mod forward;
pub mod preprocess;
pub mod readback;
pub mod shaders;
pub mod targets;
pub mod timing;
pub mod tonemap;
mod upload;

#[cfg(test)]
mod tests;

use std::sync::{Arc, Mutex};

use bevy_ecs::prelude::*;
use glam::Mat4;

use crate::camera::ExtractedView;
use crate::draws::FrameDraws;
use crate::light::FrameLights;
use crate::mesh::{MeshStore, TextureStore};
use crate::stats::FrameStats;

pub use context::{ContextError, GpuContext, NO_ADAPTER_HELP};

#[derive(Debug, thiserror::Error)]
pub enum RenderError {
    #[error(transparent)]
    Context(#[from] ContextError),
    #[error("readback failed: {0}")]
    Readback(String),
    #[error("the world has no {0} resource: call antumbra::add_plugin first")]
    MissingResource(&'static str),
}

/// Everything one frame needs, as plain data.
pub struct FrameInput<'a> {
    pub view: &'a ExtractedView,
    pub lights: &'a FrameLights,
    pub draws: &'a FrameDraws,
    pub meshes: &'a MeshStore,
    pub textures: &'a TextureStore,
    /// False when `lights` is the same as last frame's (skips the upload).
    pub lights_changed: bool,
    pub draws_changed: bool,
}

/// What the renderer did this frame (merged into `FrameStats`).
#[derive(Clone, Debug, Default)]
pub struct RenderReport {
    pub draw_calls: u32,
    pub passes: u32,
    pub pipeline_key: String,
    pub lights_uploaded: bool,
}

/// Linear radiance read back from the HDR target.
#[derive(Clone, Debug)]
pub struct HdrImage {
    pub width: u32,
    pub height: u32,
    /// RGB radiance in nits (exposure removed), row-major, top row first.
    pub rgb: Vec<[f32; 3]>,
}

impl HdrImage {
    pub fn at(&self, x: u32, y: u32) -> [f32; 3] {
        self.rgb[(y * self.width + x) as usize]
    }
}

pub struct Renderer {
    pub device: wgpu::Device,
    pub queue: wgpu::Queue,
    /// Set when the renderer created its own device.
    pub context: Option<GpuContext>,
    output_format: wgpu::TextureFormat,
    targets: Option<targets::Targets>,
    frame: upload::FrameBuffers,
    assets: assets::GpuAssets,
    forward: forward::ForwardPipelines,
    tonemap: tonemap::TonemapPass,
    sampler: wgpu::Sampler,
    timer: Option<timing::GpuTimer>,
    last_exposure: f32,
    /// Change ticks of the last uploaded `FrameLights` / `FrameDraws`, with their world.
    lights_tick: Option<(bevy_ecs::world::WorldId, bevy_ecs::change_detection::Tick)>,
    draws_tick: Option<(bevy_ecs::world::WorldId, bevy_ecs::change_detection::Tick)>,
    /// The offscreen target used by `render_world_to_image`.
    offscreen: Option<wgpu::Texture>,
}

impl Renderer {
    /// A renderer on the game's device, drawing into targets of `output_format`.
    pub fn new(
        device: wgpu::Device,
        queue: wgpu::Queue,
        output_format: wgpu::TextureFormat,
    ) -> Self {
        let forward = forward::ForwardPipelines::new(&device);
        let frame = upload::FrameBuffers::new(&device, forward.frame_layout());
        let sampler = device.create_sampler(&wgpu::SamplerDescriptor {
            label: Some("antumbra material sampler"),
            address_mode_u: wgpu::AddressMode::Repeat,
            address_mode_v: wgpu::AddressMode::Repeat,
            mag_filter: wgpu::FilterMode::Linear,
            min_filter: wgpu::FilterMode::Linear,
            ..Default::default()
        });
        Self {
            timer: timing::GpuTimer::new(&device, &queue),
            tonemap: tonemap::TonemapPass::new(&device),
            device,
            queue,
            context: None,
            output_format,
            targets: None,
            frame,
            assets: Default::default(),
            forward,
            sampler,
            last_exposure: 1.0,
            lights_tick: None,
            draws_tick: None,
            offscreen: None,
        }
    }

    /// A renderer on its own headless device, drawing into `Rgba8UnormSrgb` targets.
    pub fn headless() -> Result<Self, RenderError> {
        let context = GpuContext::new_headless()?;
        let mut r = Self::new(
            context.device.clone(),
            context.queue.clone(),
            wgpu::TextureFormat::Rgba8UnormSrgb,
        );
        r.context = Some(context);
        Ok(r)
    }

    pub fn output_format(&self) -> wgpu::TextureFormat {
        self.output_format
    }

    /// Adapter name, when the renderer created its own device.
    pub fn adapter_name(&self) -> String {
        self.context
            .as_ref()
            .map(|c| c.adapter.get_info().name)
            .unwrap_or_else(|| "external".into())
    }

    /// wgpu errors caught since creation (only for renderers with their own device).
    pub fn validation_errors(&self) -> Arc<Mutex<Vec<String>>> {
        self.context
            .as_ref()
            .map(|c| c.errors.clone())
            .unwrap_or_default()
    }

    fn ensure_targets(&mut self, width: u32, height: u32) {
        if self.targets.as_ref().map(|t| t.size) != Some((width.max(1), height.max(1))) {
            self.targets = Some(targets::Targets::new(&self.device, width, height));
        }
    }

    /// Records and submits one frame into `target` (which must be `output_format` and
    /// `width × height`).
    pub fn render(
        &mut self,
        input: &FrameInput,
        target: &wgpu::TextureView,
        width: u32,
        height: u32,
    ) -> RenderReport {
        self.ensure_targets(width, height);
        if let Some(timer) = &mut self.timer {
            timer.collect(&self.device, false);
            timer.begin_frame();
        }
        let mut report = RenderReport::default();
        self.last_exposure = input.view.exposure;
        let mut encoder = self
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("antumbra frame"),
            });

        // 1. Upload: view always, lights and draws when they changed.
        report.lights_uploaded = self.frame.upload(
            &self.device,
            &self.queue,
            self.forward.frame_layout(),
            input,
            (width, height),
        );
        // 2. Forward: opaque geometry, every visible light per fragment, into the HDR target.
        self.record_forward_pass(&mut encoder, input, &mut report);
        // 3. Tonemap: exposed HDR → the game's target.
        self.record_tonemap_pass(&mut encoder, target, &mut report);

        if let Some(timer) = &mut self.timer {
            timer.resolve(&mut encoder);
        }
        self.queue.submit([encoder.finish()]);
        if let Some(timer) = &mut self.timer {
            timer.after_submit();
        }
        report
    }

    fn record_forward_pass(
        &mut self,
        encoder: &mut wgpu::CommandEncoder,
        input: &FrameInput,
        report: &mut RenderReport,
    ) {
        let targets = self
            .targets
            .as_ref()
            .expect("targets exist after ensure_targets");
        // Upload every mesh/texture first: the pass borrows them immutably afterwards.
        self.assets.bind_stores(input.meshes, input.textures);
        for item in &input.draws.items {
            self.assets.mesh(&self.device, input.meshes, item.mesh);
            if let Some(t) = item.base_color_texture {
                self.assets.texture(
                    &self.device,
                    &self.queue,
                    input.textures,
                    self.forward.texture_layout(),
                    &self.sampler,
                    t,
                );
            }
        }
        let base_key = forward::ForwardKey {
            kinds: input.lights.kinds,
            base_color_texture: false,
        };
        let tex_key = forward::ForwardKey {
            base_color_texture: true,
            ..base_key
        };
        let any_textured = input
            .draws
            .items
            .iter()
            .any(|d| d.base_color_texture.is_some());
        let base_pipeline = self.forward.get(&self.device, base_key).clone();
        let tex_pipeline = any_textured.then(|| self.forward.get(&self.device, tex_key).clone());
        report.pipeline_key = base_key.label();
        let timestamps = self.timer.as_mut().and_then(|t| t.pass("forward"));
        encoder.push_debug_group("forward");
        let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("forward"),
            color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                view: &targets.hdr_view,
                depth_slice: None,
                resolve_target: None,
                ops: wgpu::Operations {
                    load: wgpu::LoadOp::Clear(wgpu::Color::BLACK),
                    store: wgpu::StoreOp::Store,
                },
            })],
            depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                view: &targets.depth_view,
                depth_ops: Some(wgpu::Operations {
                    load: wgpu::LoadOp::Clear(0.0),
                    store: wgpu::StoreOp::Store,
                }),
                stencil_ops: None,
            }),
            timestamp_writes: timestamps,
            occlusion_query_set: None,
            multiview_mask: None,
        });
        pass.set_bind_group(0, self.frame.bind_group(), &[]);
        let mut current: Option<bool> = None;
        for (i, item) in input.draws.items.iter().enumerate() {
            let Some(mesh) = self.assets.uploaded_mesh(item.mesh) else {
                continue;
            };
            let texture = item
                .base_color_texture
                .and_then(|t| self.assets.uploaded_texture(t));
            let textured = texture.is_some();
            if current != Some(textured) {
                let pipeline = match (&tex_pipeline, textured) {
                    (Some(p), true) => p,
                    _ => &base_pipeline,
                };
                pass.set_pipeline(pipeline);
                current = Some(textured);
            }
            if let Some(group) = texture {
                pass.set_bind_group(1, group, &[]);
            }
            pass.set_vertex_buffer(0, mesh.vertices.slice(..));
            pass.set_index_buffer(mesh.indices.slice(..), wgpu::IndexFormat::Uint32);
            pass.draw_indexed(0..mesh.index_count, 0, i as u32..i as u32 + 1);
            report.draw_calls += 1;
        }
        drop(pass);
        encoder.pop_debug_group();
        report.passes += 1;
    }

    fn record_tonemap_pass(
        &mut self,
        encoder: &mut wgpu::CommandEncoder,
        target: &wgpu::TextureView,
        report: &mut RenderReport,
    ) {
        let targets = self
            .targets
            .as_ref()
            .expect("targets exist after ensure_targets");
        let group = self.tonemap.bind_group(&self.device, &targets.hdr_view);
        let pipeline = self
            .tonemap
            .pipeline(&self.device, self.output_format)
            .clone();
        let timestamps = self.timer.as_mut().and_then(|t| t.pass("tonemap"));
        encoder.push_debug_group("tonemap");
        let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("tonemap"),
            color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                view: target,
                depth_slice: None,
                resolve_target: None,
                ops: wgpu::Operations {
                    load: wgpu::LoadOp::Clear(wgpu::Color::BLACK),
                    store: wgpu::StoreOp::Store,
                },
            })],
            depth_stencil_attachment: None,
            timestamp_writes: timestamps,
            occlusion_query_set: None,
            multiview_mask: None,
        });
        pass.set_pipeline(&pipeline);
        pass.set_bind_group(0, &group, &[]);
        pass.draw(0..3, 0..1);
        drop(pass);
        encoder.pop_debug_group();
        report.passes += 1;
        report.draw_calls += 1;
    }

    /// Renders the world's current frame resources into `target` and updates its `FrameStats`.
    /// Run the plugin's schedule first.
    pub fn render_world(
        &mut self,
        world: &mut World,
        target: &wgpu::TextureView,
        width: u32,
        height: u32,
    ) -> Result<RenderReport, RenderError> {
        let start = std::time::Instant::now();
        let lights = world
            .get_resource_ref::<FrameLights>()
            .ok_or(RenderError::MissingResource("FrameLights"))?;
        let draws = world
            .get_resource_ref::<FrameDraws>()
            .ok_or(RenderError::MissingResource("FrameDraws"))?;
        let lights_tick = (world.id(), lights.last_changed());
        let draws_tick = (world.id(), draws.last_changed());
        let input = FrameInput {
            view: world
                .get_resource::<ExtractedView>()
                .ok_or(RenderError::MissingResource("ExtractedView"))?,
            lights: &lights,
            draws: &draws,
            meshes: world
                .get_resource::<MeshStore>()
                .ok_or(RenderError::MissingResource("MeshStore"))?,
            textures: world
                .get_resource::<TextureStore>()
                .ok_or(RenderError::MissingResource("TextureStore"))?,
            lights_changed: self.lights_tick != Some(lights_tick),
            draws_changed: self.draws_tick != Some(draws_tick),
        };
        let report = self.render(&input, target, width, height);
        self.lights_tick = Some(lights_tick);
        self.draws_tick = Some(draws_tick);
        let summary = (
            input.lights.total,
            input.lights.lights.len() as u32,
            input.lights.culled,
            input.lights.invalid,
        );
        let gpu = self
            .timer
            .as_ref()
            .map(|t| t.last.clone())
            .unwrap_or_default();
        let mut stats = world
            .get_resource_mut::<FrameStats>()
            .ok_or(RenderError::MissingResource("FrameStats"))?;
        stats.frame += 1;
        (
            stats.lights_total,
            stats.lights_visible,
            stats.lights_culled,
            stats.lights_invalid,
        ) = summary;
        stats.draw_calls = report.draw_calls;
        stats.passes = report.passes;
        stats.pipeline_key = report.pipeline_key.clone();
        stats.light_uploads += report.lights_uploaded as u64;
        stats.gpu_ms = gpu;
        stats.record_cpu("render", start.elapsed());
        Ok(report)
    }

    /// Renders into an internal `width × height` offscreen target (`Rgba8UnormSrgb` renderers
    /// only) and returns it as an image: headless runs, tests, tools.
    pub fn render_world_to_image(
        &mut self,
        world: &mut World,
        width: u32,
        height: u32,
    ) -> Result<image::RgbaImage, RenderError> {
        let (width, height) = (width.max(1), height.max(1));
        if self.offscreen.as_ref().map(|t| (t.width(), t.height())) != Some((width, height)) {
            self.offscreen = Some(self.device.create_texture(&wgpu::TextureDescriptor {
                label: Some("antumbra offscreen output"),
                size: wgpu::Extent3d {
                    width,
                    height,
                    depth_or_array_layers: 1,
                },
                mip_level_count: 1,
                sample_count: 1,
                dimension: wgpu::TextureDimension::D2,
                format: self.output_format,
                usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC,
                view_formats: &[],
            }));
        }
        let texture = self
            .offscreen
            .clone()
            .expect("offscreen target was just created");
        let view = texture.create_view(&Default::default());
        self.render_world(world, &view, width, height)?;
        let bytes = readback::read_texture(&self.device, &self.queue, &texture, 4)
            .map_err(RenderError::Readback)?;
        let mut img = image::RgbaImage::from_raw(width, height, bytes)
            .ok_or(RenderError::Readback("size".into()))?;
        if matches!(
            self.output_format,
            wgpu::TextureFormat::Bgra8Unorm | wgpu::TextureFormat::Bgra8UnormSrgb
        ) {
            for p in img.pixels_mut() {
                p.0.swap(0, 2);
            }
        }
        Ok(img)
    }

    /// Reads the last frame's HDR target back as linear radiance in nits (exposure removed).
    pub fn read_hdr(&self) -> Result<HdrImage, RenderError> {
        let targets = self
            .targets
            .as_ref()
            .ok_or(RenderError::Readback("nothing rendered yet".into()))?;
        let bytes = readback::read_texture(&self.device, &self.queue, &targets.hdr, 8)
            .map_err(RenderError::Readback)?;
        let halfs: &[half::f16] = bytemuck::cast_slice(&bytes);
        let inv = 1.0 / self.last_exposure;
        let rgb = halfs
            .chunks_exact(4)
            .map(|p| {
                [
                    p[0].to_f32() * inv,
                    p[1].to_f32() * inv,
                    p[2].to_f32() * inv,
                ]
            })
            .collect();
        Ok(HdrImage {
            width: targets.size.0,
            height: targets.size.1,
            rgb,
        })
    }

    /// Blocks until the GPU is idle and the latest pass timings are read (benchmarks).
    pub fn wait_idle(&mut self) -> Vec<(String, f64)> {
        let _ = self.device.poll(wgpu::PollType::Wait {
            submission_index: None,
            timeout: None,
        });
        match &mut self.timer {
            Some(t) => {
                t.collect(&self.device, true);
                t.last.clone()
            }
            None => Vec::new(),
        }
    }

    pub fn has_gpu_timer(&self) -> bool {
        self.timer.is_some()
    }
}

/// `world_from_clip` for a view (used by screen-space passes).
pub fn world_from_clip(view: &ExtractedView) -> Mat4 {
    view.clip_from_world.inverse()
}
