//! The windowed game's egui overlay: the Antumbra inspector (F1), and `--screenshot-after`.
//!
//! Consumes the window's events (egui sees them first), the game's `World` after each
//! Antumbra frame, and the frame's target texture; produces the inspector drawn over that
//! target, flags telling the camera controls which events egui took, and a PNG of the frame
//! (read back from the surface texture, or from an offscreen copy of the frame where the
//! surface cannot be copied from).

use std::path::{Path, PathBuf};

use antumbra::inspector::{
    EguiIntegration, InspectorState, SaveTarget, draw_inspector, draw_scene_error,
};
use antumbra::render::RenderMode;
use antumbra::scene::HotReload;
use antumbra::transform::Transform;
use bevy_ecs::prelude::*;
use winit::event::WindowEvent;
use winit::window::Window;

use crate::setup::Orbiting;

pub struct Overlay {
    pub egui: EguiIntegration,
    pub inspector: InspectorState,
}

/// How an event should reach the camera controls after egui saw it.
pub enum Routed {
    /// egui took it (or it was F1): the game ignores it.
    Consumed,
    /// The game handles it as usual.
    Game,
}

impl Overlay {
    pub fn new(
        window: &Window,
        device: &wgpu::Device,
        format: wgpu::TextureFormat,
        open: bool,
        mode: RenderMode,
        scene: &Path,
    ) -> Self {
        let mut inspector = InspectorState::new(mode);
        inspector.open = open;
        // The cookie / IES / environment / probe file fields resolve against the assets root.
        inspector.shaping.assets_root = crate::setup::assets_root(scene);
        // "Save" writes back to the scene file; its objects come from the loaded SceneDesc.
        match antumbra::scene::load_scene_file(scene) {
            Ok(base) => {
                inspector.save = Some(SaveTarget {
                    path: PathBuf::from(scene),
                    base,
                })
            }
            Err(e) => log::warn!("inspector: saving disabled: {e}"),
        }
        Self {
            egui: EguiIntegration::new(window, device, format),
            inspector,
        }
    }

    /// Gives egui the event first. Key and button presses and wheel turns egui wants are
    /// consumed; releases and cursor moves always reach the game too (a drag that began on the
    /// panel never pressed a camera button), so nothing stays held. F1 toggles the panel.
    pub fn route(&mut self, window: &Window, event: &WindowEvent) -> Routed {
        let consumed = self.egui.on_window_event(window, event);
        match event {
            WindowEvent::KeyboardInput { event: e, .. } => {
                if !consumed
                    && e.state.is_pressed()
                    && !e.repeat
                    && e.physical_key
                        == winit::keyboard::PhysicalKey::Code(winit::keyboard::KeyCode::F1)
                {
                    self.inspector.open = !self.inspector.open;
                    return Routed::Consumed;
                }
                if (consumed || self.egui.wants_keyboard()) && e.state.is_pressed() {
                    return Routed::Consumed;
                }
                Routed::Game
            }
            WindowEvent::MouseInput { state, .. } => {
                if state.is_pressed() && (consumed || self.egui.wants_pointer()) {
                    Routed::Consumed
                } else {
                    Routed::Game
                }
            }
            WindowEvent::MouseWheel { .. } if consumed || self.egui.wants_pointer() => {
                Routed::Consumed
            }
            _ => Routed::Game,
        }
    }

    /// Draws the inspector over `target` (the Antumbra frame is already in it). `mode` is the
    /// game's render mode: the panel shows it and may change it.
    pub fn paint(
        &mut self,
        window: &Window,
        renderer: &antumbra::render::Renderer,
        world: &mut World,
        target: &wgpu::TextureView,
        size: [u32; 2],
        mode: &mut RenderMode,
    ) {
        self.inspector.render_mode = *mode;
        let selected = self.inspector.selected;
        let before = selected.and_then(|e| world.get::<Transform>(e).copied());
        let inspector = &mut self.inspector;
        self.egui.paint(
            window,
            &renderer.device,
            &renderer.queue,
            target,
            size,
            |ctx| {
                draw_inspector(ctx, world, inspector);
                if let Some(err) = &inspector.scene_error {
                    draw_scene_error(ctx, err);
                }
            },
        );
        *mode = self.inspector.render_mode;
        // A light moved in the panel stops orbiting, or the animation would undo the edit.
        if let Some(e) = selected
            && let Ok(mut entity) = world.get_entity_mut(e)
            && entity.contains::<Orbiting>()
            && entity.get::<Transform>().copied() != before
        {
            entity.remove::<Orbiting>();
            println!("inspector: light {e} moved by hand, its orbit animation stopped");
        }
    }
}

impl Overlay {
    /// After a hot reload: "Save" now writes the reloaded scene (its objects, its order).
    pub fn reloaded(&mut self, reload: &HotReload) {
        if let Some(target) = &mut self.inspector.save {
            target.base = reload.desc.clone();
        }
        self.inspector.scene_error = None;
    }

    /// After the inspector saved the file, tells the watcher, so the save is not reloaded.
    pub fn sync_saved(&mut self, reload: &mut HotReload) {
        if let Some(target) = &self.inspector.save
            && target.base != reload.desc
            && let Ok(text) = std::fs::read_to_string(&target.path)
        {
            reload.note_saved(target.base.clone(), text);
        }
    }
}

/// A texture like the surface's, that can be rendered to and read back.
pub fn offscreen_target(
    device: &wgpu::Device,
    format: wgpu::TextureFormat,
    width: u32,
    height: u32,
) -> wgpu::Texture {
    device.create_texture(&wgpu::TextureDescriptor {
        label: Some("screenshot target"),
        size: wgpu::Extent3d {
            width,
            height,
            depth_or_array_layers: 1,
        },
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format,
        usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC,
        view_formats: &[],
    })
}

/// Reads an 8-bit RGBA or BGRA texture back and writes it as PNG.
pub fn save_screenshot(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    texture: &wgpu::Texture,
    path: &Path,
) -> Result<(), String> {
    let format = texture.format().remove_srgb_suffix();
    let bgra = match format {
        wgpu::TextureFormat::Bgra8Unorm => true,
        wgpu::TextureFormat::Rgba8Unorm => false,
        other => return Err(format!("screenshot: unsupported surface format {other:?}")),
    };
    let mut bytes = antumbra::render::readback::read_texture(device, queue, texture, 4)?;
    for px in bytes.chunks_exact_mut(4) {
        if bgra {
            px.swap(0, 2);
        }
        px[3] = 255;
    }
    let (w, h) = (texture.width(), texture.height());
    let image = image::RgbaImage::from_raw(w, h, bytes).ok_or("screenshot: size mismatch")?;
    image
        .save(path)
        .map_err(|e| format!("{}: {e}", path.display()))?;
    println!(
        "wrote {} ({w}x{h}, screenshot of the window)",
        path.display()
    );
    Ok(())
}
