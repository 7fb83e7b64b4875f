//! The [`Renderer`]'s read-back and shadow controls: offscreen renders returned as images, the
//! linear HDR and depth of the last frame, per-pass GPU times, and the shadow stage's switches
//! (cache invalidation, debug tint, profiling, lean and deferred lookups).
//!
//! Consumes the renderer's targets and shadow stage; produces CPU copies (waiting for the GPU)
//! and setting changes that take effect on the next frame.

use bevy_ecs::prelude::*;

use super::*;

impl Renderer {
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

    /// Reads the last frame's depth buffer (reverse Z: 1 at the near plane, 0 = nothing drawn).
    pub fn read_depth(&self) -> Result<Vec<f32>, RenderError> {
        let targets = self
            .targets
            .as_ref()
            .ok_or(RenderError::Readback("nothing rendered yet".into()))?;
        let bytes = readback::read_texture(&self.device, &self.queue, &targets.depth, 4)
            .map_err(RenderError::Readback)?;
        Ok(bytemuck::cast_slice(&bytes).to_vec())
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

    /// Forgets the shadow atlas contents: every shadow view is re-rendered next frame. Call it
    /// when calling [`Renderer::render`] directly with `FrameShadows` from another source
    /// (`render_world` does it when the world changes).
    pub fn invalidate_shadow_cache(&mut self) {
        self.shadow.invalidate();
    }

    /// The shadow views (tile keys) the last frame rendered into the atlas, over its views
    /// (tests, benchmarks).
    pub fn shadow_tiles_rendered(&self) -> &[crate::shadow::TileKey] {
        self.shadow.rendered()
    }

    /// The shadow atlas texture, once a frame had shadows (tests, debug views).
    pub fn shadow_atlas(&self) -> Option<&wgpu::Texture> {
        self.shadow.atlas()
    }

    /// Adds a pass that writes the screen-space shadow mask layers of `ScreenMask` lights
    /// before lighting, every frame from the next one on, after the ones added before
    /// (see `render::shadow::mask` for what it receives and must do).
    pub fn add_shadow_mask_writer(&mut self, writer: Box<dyn shadow::mask::ShadowMaskWriter>) {
        self.shadow.add_mask_writer(writer);
    }

    /// Removes every shadow mask writer: masked lights then read lit.
    pub fn clear_shadow_mask_writers(&mut self) {
        self.shadow.clear_mask_writers();
    }

    /// The screen-space shadow mask texture, while the last frame had masked lights (tests).
    pub fn shadow_mask(&self) -> Option<&wgpu::Texture> {
        self.shadow.mask()
    }

    /// Shadow debug view (e.g. tint by cascade), every mode, from the next frame.
    pub fn set_shadow_debug(&mut self, debug: shadow::ShadowDebug) {
        self.shadow.set_debug(debug);
    }

    /// One timed pass per shadow view part instead of one `shadows` pass (benchmarks' per-view
    /// breakdown; see `ShadowStage::set_profile`).
    pub fn set_shadow_profile(&mut self, on: bool) {
        self.shadow.set_profile(on);
    }

    /// Whether Hard/PCF-only frames get the lean `SHADOW_PCF_ONLY` shader (default) or the
    /// general one (see `ShadowStage::set_lean`).
    pub fn set_shadow_lean(&mut self, on: bool) {
        self.shadow.set_lean(on);
    }

    /// Whether Forward may defer shadow lookups to where each shadowed light lights the pixel
    /// (default) or looks every shadowed light up at every pixel (see `ShadowStage::set_defer`).
    pub fn set_shadow_defer(&mut self, on: bool) {
        self.shadow.set_defer(on);
    }

    /// The shadow moment atlas format, while the frame has a VSM/ESM/EVSM/MSM light.
    pub fn shadow_moment_format(&self) -> Option<wgpu::TextureFormat> {
        self.shadow.moment_format()
    }
}
