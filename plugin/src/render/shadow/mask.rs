//! Screen-space shadow masks: a per-light visibility input that every mode's lighting reads
//! instead of a shadow-map lookup, for lights whose `ShadowTechnique::uses_screen_mask`.
//!
//! Consumes `FrameShadows` (each screen-mask light's `mask_layer`, from
//! `shadow::assign_mask_layers`), the render target's size and the registered
//! [`ShadowMaskWriter`]s; produces the mask texture bound at group 3, binding 8
//! (`shadow.inc.wgsl`: `shadow_mask`, read by `shadow_mask_visibility`).
//!
//! ## The texture
//! One `R8Unorm` 2D array ([`MASK_FORMAT`], 1 B/px per layer), the render target's size,
//! one layer per screen-mask light, usage RENDER_ATTACHMENT | TEXTURE_BINDING | COPY_DST |
//! COPY_SRC; recreated when the size or the layer count changes. With no masked light it is
//! a 1×1×1 placeholder, so the binding always exists and a frame without masks allocates and
//! records nothing. A texel is V ∈ [0, 1] of that light at that pixel's surface (the depth
//! buffer's: the opaque surface), 1 = lit; fractional values (soft shadows) are fine.
//!
//! ## Each frame (in `ShadowStage::record`, before the mode's passes)
//! Debug group `shadow masks`: every layer is cleared to 1 (one render pass per layer,
//! named `shadow mask clear`, untimed), so a layer no writer touches reads lit, never last
//! frame's or garbage; then the renderer's own writers (shadow volumes, ray-traced shadows,
//! `planar`: `ShadowTechnique::Planar` lights), then each registered writer, in registration
//! order, is called once with every masked light's [`MaskLayer`] and writes the layers it owns (by technique or entity),
//! recording into the frame's encoder. Its passes go through `render::pass` like the
//! renderer's (debug group, label, timestamps and counters come with it).
//!
//! What a writer can use: `FrameCtx` (device, queue, the frame's rebased `FrameInput` — view,
//! lights, draws, shadows —, the frame bind group 0 and its layout, uploaded meshes, the
//! targets: `stages::record_depth_prepass` fills `stages::depth_texture(ctx)` with the
//! scene's depth when the writer needs it before lighting; the mode then clears it as usual),
//! the layer's single-layer `D2` view (a render attachment of [`MASK_FORMAT`]) and the mask
//! texture itself (copies). R8Unorm is not a storage format without adapter-specific
//! features: compute writers (ray-traced masks) write their own buffer or texture and copy
//! or draw it into the layer.
//!
//! ## Reading
//! The entry point of each mode's lighting shader sets the pixel (`shadow_at_pixel`):
//! fragment position in the forward, clustered, tiled-forward, multi-pass light passes and
//! the deferred light volumes, the compute pixel in tiled deferred. With MSAA the fragment
//! shader runs once per pixel at its centre, so every sample of a pixel reads that pixel's
//! texel. The transparent pass does not set it: masked lights light transparent surfaces
//! unshadowed (the mask holds the visibility of the opaque surface behind them).
//! The branch on the record's technique is per light (uniform), so no new permutation.

use bevy_ecs::entity::Entity;

use crate::render::frame::FrameCtx;
use crate::render::pass::{self, RenderPassSpec, Timing};
use crate::shadow::{FrameShadows, ShadowTechnique};

/// Format of the screen-space shadow mask.
pub const MASK_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::R8Unorm;

/// One masked light's layer, as a writer sees it.
pub struct MaskLayer<'a> {
    /// The light's entity.
    pub entity: Entity,
    /// Index of the light in `FrameLights::lights`.
    pub frame_light: u32,
    pub technique: ShadowTechnique,
    /// The layer of the mask texture.
    pub layer: u32,
    /// A `D2` view of that one layer (render attachment, [`MASK_FORMAT`]).
    pub view: &'a wgpu::TextureView,
    /// The whole mask texture (copy destination; `layer` is its `origin.z`).
    pub texture: &'a wgpu::Texture,
}

/// A pass that writes screen-mask layers before lighting (`Renderer::add_shadow_mask_writer`).
pub trait ShadowMaskWriter: Send + Sync {
    /// Called once per frame that has masked lights, after the layers were cleared to 1:
    /// record into `encoder` what fills the layers this writer owns in `layers`.
    fn write(
        &mut self,
        ctx: &mut FrameCtx,
        encoder: &mut wgpu::CommandEncoder,
        layers: &[MaskLayer],
    );

    /// Called every frame before its passes (with or without masked lights): request in the
    /// background (`FrameCtx::pipelines`) the pipelines this writer will need, e.g. when the
    /// frame's scene has lights of its technique. Default: nothing.
    fn warm(&self, _ctx: &FrameCtx) {}
}

impl super::ShadowStage {
    /// Adds a pass that writes screen-mask layers before lighting (run in registration order).
    pub fn add_mask_writer(&mut self, writer: Box<dyn ShadowMaskWriter>) {
        self.masks.writers.push(writer);
    }

    /// Removes every mask writer (their layers then read lit).
    pub fn clear_mask_writers(&mut self) {
        self.masks.writers.clear();
    }

    /// The built-in shadow-volume writer (its counts, its fill read-back).
    pub fn volume_stage(&self) -> &super::volume::VolumeStage {
        &self.masks.volumes
    }

    pub(crate) fn volume_stage_mut(&mut self) -> &mut super::volume::VolumeStage {
        &mut self.masks.volumes
    }

    /// The built-in ray-traced shadow writer (its stats).
    pub fn raytrace_stage(&self) -> &super::raytrace::RaytraceStage {
        &self.masks.raytrace
    }

    /// The screen-space mask texture while the frame has masked lights (tests, debug views).
    pub fn mask(&self) -> Option<&wgpu::Texture> {
        self.masks.size.map(|_| &self.masks.texture)
    }
}

/// The layers' state: the texture and one view per layer.
pub(super) struct MaskStage {
    texture: wgpu::Texture,
    /// All layers (`D2Array`, the binding).
    array: wgpu::TextureView,
    layers: Vec<wgpu::TextureView>,
    /// (width, height, layers); `None` for the placeholder.
    size: Option<[u32; 3]>,
    /// The built-in writer of `ShadowTechnique::Planar` lights (runs after `raytrace`, before
    /// `writers`; its native lights are the mode's: `planar::native`).
    pub(super) planar: super::planar::PlanarMaskWriter,
    writers: Vec<Box<dyn ShadowMaskWriter>>,
    /// The built-in writer of `ShadowTechnique::Volume` lights (runs before `writers`).
    pub(super) volumes: super::volume::VolumeStage,
    /// The built-in writer of `ShadowTechnique::Raytraced` lights (runs after `volumes`).
    raytrace: super::raytrace::RaytraceStage,
}

fn texture(device: &wgpu::Device, size: [u32; 3], label: &str) -> wgpu::Texture {
    device.create_texture(&wgpu::TextureDescriptor {
        label: Some(label),
        size: wgpu::Extent3d {
            width: size[0],
            height: size[1],
            depth_or_array_layers: size[2],
        },
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format: MASK_FORMAT,
        usage: wgpu::TextureUsages::RENDER_ATTACHMENT
            | wgpu::TextureUsages::TEXTURE_BINDING
            | wgpu::TextureUsages::COPY_DST
            | wgpu::TextureUsages::COPY_SRC,
        view_formats: &[],
    })
}

fn array_view(texture: &wgpu::Texture) -> wgpu::TextureView {
    texture.create_view(&wgpu::TextureViewDescriptor {
        label: Some("antumbra shadow mask array"),
        dimension: Some(wgpu::TextureViewDimension::D2Array),
        ..Default::default()
    })
}

impl MaskStage {
    pub(super) fn new(device: &wgpu::Device) -> Self {
        let placeholder = texture(device, [1, 1, 1], "antumbra shadow mask placeholder");
        Self {
            array: array_view(&placeholder),
            texture: placeholder,
            layers: Vec::new(),
            size: None,
            planar: Default::default(),
            writers: Vec::new(),
            volumes: Default::default(),
            raytrace: Default::default(),
        }
    }

    /// Background compilation of the built-in writers' pipelines, from the first frame
    /// whose scene has their lights (`ShadowStage::warm`, before the frame's passes).
    pub(super) fn warm(&self, ctx: &FrameCtx) {
        let Some(shadows) = ctx.input.shadows else {
            return;
        };
        if shadows
            .lights
            .iter()
            .any(|l| l.technique == crate::shadow::ShadowTechnique::Volume)
        {
            self.volumes.warm(ctx);
        }
        self.planar.warm(ctx);
    }

    /// The binding (all layers, or the placeholder).
    pub(super) fn view(&self) -> &wgpu::TextureView {
        &self.array
    }

    /// Sizes the texture for `layers` layers of `target` pixels (0 layers: the placeholder).
    /// Returns whether it was recreated (the sampling group must be rebuilt).
    pub(super) fn ensure(
        &mut self,
        device: &wgpu::Device,
        target: (u32, u32),
        layers: u32,
    ) -> bool {
        let want = (layers > 0).then(|| [target.0.max(1), target.1.max(1), layers]);
        if want == self.size {
            return false;
        }
        let label = if want.is_some() {
            "antumbra shadow mask"
        } else {
            "antumbra shadow mask placeholder"
        };
        self.texture = texture(device, want.unwrap_or([1, 1, 1]), label);
        self.array = array_view(&self.texture);
        self.layers = (0..want.map_or(0, |s| s[2]))
            .map(|layer| {
                self.texture.create_view(&wgpu::TextureViewDescriptor {
                    label: Some(&format!("antumbra shadow mask layer {layer}")),
                    dimension: Some(wgpu::TextureViewDimension::D2),
                    base_array_layer: layer,
                    array_layer_count: Some(1),
                    ..Default::default()
                })
            })
            .collect();
        self.size = want;
        true
    }

    /// Clears every layer to 1 and runs the writers (nothing without masked lights).
    pub(super) fn record(
        &mut self,
        ctx: &mut FrameCtx,
        encoder: &mut wgpu::CommandEncoder,
        shadows: &FrameShadows,
    ) {
        // Last frame's native planar lights are never this frame's.
        self.planar.clear_native();
        if self.layers.is_empty() {
            return;
        }
        let (planar, writers) = (&mut self.planar, &mut self.writers);
        let (volumes, raytrace) = (&mut self.volumes, &mut self.raytrace);
        let (views, texture) = (&self.layers, &self.texture);
        pass::group(ctx, encoder, "shadow masks", |ctx, encoder| {
            for view in views {
                let color = [Some(pass::color(view, Some(wgpu::Color::WHITE)))];
                let spec = RenderPassSpec::new("shadow mask clear", &color, None);
                pass::render(ctx, encoder, spec.timing(Timing::Off), |_, _| 0);
            }
            let layers: Vec<MaskLayer> = shadows
                .lights
                .iter()
                .filter_map(|l| {
                    let layer = l.mask_layer?;
                    Some(MaskLayer {
                        entity: l.entity,
                        frame_light: l.frame_light,
                        technique: l.technique,
                        layer,
                        view: views.get(layer as usize)?,
                        texture,
                    })
                })
                .collect();
            volumes.write(ctx, encoder, &layers);
            raytrace.write(ctx, encoder, &layers);
            planar.write(ctx, encoder, &layers);
            for writer in writers.iter_mut() {
                writer.write(ctx, encoder, &layers);
            }
        });
    }
}

/// A mask writer that uploads a CPU-made image into one light's layer each frame: `pattern(x,
/// y, width, height)` gives V ∈ [0, 255] of pixel (x, y) at the frame's size. A synthetic
/// writer (tests, fixed screen-space masks); real writers render or compute their masks.
pub struct ImageMaskWriter {
    light: Entity,
    pattern: Box<dyn Fn(u32, u32, u32, u32) -> u8 + Send + Sync>,
    /// The uploaded image and its size (re-made when the size changes).
    staging: Option<([u32; 2], wgpu::Texture)>,
}

impl ImageMaskWriter {
    /// Writes `pattern` into the layer of the screen-mask light `light`.
    pub fn new(
        light: Entity,
        pattern: impl Fn(u32, u32, u32, u32) -> u8 + Send + Sync + 'static,
    ) -> Self {
        Self {
            light,
            pattern: Box::new(pattern),
            staging: None,
        }
    }
}

impl ShadowMaskWriter for ImageMaskWriter {
    fn write(
        &mut self,
        ctx: &mut FrameCtx,
        encoder: &mut wgpu::CommandEncoder,
        layers: &[MaskLayer],
    ) {
        let Some(target) = layers.iter().find(|l| l.entity == self.light) else {
            return;
        };
        let (w, h) = ctx.size();
        if self.staging.as_ref().map(|s| s.0) != Some([w, h]) {
            let texture = texture(ctx.device, [w, h, 1], "antumbra image mask upload");
            let texels: Vec<u8> = (0..h)
                .flat_map(|y| (0..w).map(move |x| (x, y)))
                .map(|(x, y)| (self.pattern)(x, y, w, h))
                .collect();
            // Queue writes land before the frame's commands: the copy below reads them.
            ctx.queue.write_texture(
                texture.as_image_copy(),
                &texels,
                wgpu::TexelCopyBufferLayout {
                    offset: 0,
                    bytes_per_row: Some(w),
                    rows_per_image: Some(h),
                },
                wgpu::Extent3d {
                    width: w,
                    height: h,
                    depth_or_array_layers: 1,
                },
            );
            self.staging = Some(([w, h], texture));
        }
        let (_, staging) = self.staging.as_ref().expect("made above");
        pass::group(ctx, encoder, "image mask", |_, encoder| {
            encoder.copy_texture_to_texture(
                staging.as_image_copy(),
                wgpu::TexelCopyTextureInfo {
                    texture: target.texture,
                    mip_level: 0,
                    origin: wgpu::Origin3d {
                        x: 0,
                        y: 0,
                        z: target.layer,
                    },
                    aspect: wgpu::TextureAspect::All,
                },
                wgpu::Extent3d {
                    width: w,
                    height: h,
                    depth_or_array_layers: 1,
                },
            );
        });
    }
}
