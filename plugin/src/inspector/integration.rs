//! [`EguiIntegration`]: egui-winit (input) + egui-wgpu (painting) for games that have neither.
//!
//! Consumes winit window events and, once a frame, a target texture view (the game's surface
//! view, already holding the Antumbra frame); produces `consumed` flags for the events (so the
//! game's own controls can ignore what egui took) and the egui overlay drawn on top of the
//! target with `LoadOp::Load`. Every `TexturesDelta` is applied and drained, so nothing panics
//! in debug builds.

use egui_wgpu::{Renderer as EguiRenderer, RendererOptions, ScreenDescriptor};
use winit::event::WindowEvent;
use winit::window::Window;

/// One egui context wired to one winit window and one wgpu device.
pub struct EguiIntegration {
    pub ctx: egui::Context,
    winit: egui_winit::State,
    renderer: EguiRenderer,
}

impl EguiIntegration {
    /// `format` is the format of the views [`Self::paint`] draws into (sRGB or not; egui-wgpu
    /// picks the matching shader).
    pub fn new(window: &Window, device: &wgpu::Device, format: wgpu::TextureFormat) -> Self {
        let ctx = egui::Context::default();
        let winit = egui_winit::State::new(
            ctx.clone(),
            egui::ViewportId::ROOT,
            window,
            Some(window.scale_factor() as f32),
            window.theme(),
            Some(device.limits().max_texture_dimension_2d as usize),
        );
        let renderer = EguiRenderer::new(device, format, RendererOptions::default());
        Self {
            ctx,
            winit,
            renderer,
        }
    }

    /// Feeds one window event to egui; true when egui consumed it (a click on the panel, typing
    /// into a field), i.e. the game should not react to it.
    pub fn on_window_event(&mut self, window: &Window, event: &WindowEvent) -> bool {
        self.winit.on_window_event(window, event).consumed
    }

    /// Whether egui wants pointer input (the pointer is over or dragging an egui area).
    pub fn wants_pointer(&self) -> bool {
        self.ctx.egui_wants_pointer_input() || self.ctx.is_pointer_over_egui()
    }

    /// Whether egui wants keyboard input (a text field has focus).
    pub fn wants_keyboard(&self) -> bool {
        self.ctx.egui_wants_keyboard_input()
    }

    /// Runs one egui pass with `run_ui`, then draws its output over `target` (which is
    /// `size_px` pixels and of the format given to [`Self::new`]) and submits it on `queue`.
    pub fn paint(
        &mut self,
        window: &Window,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        target: &wgpu::TextureView,
        size_px: [u32; 2],
        mut run_ui: impl FnMut(&egui::Context),
    ) {
        let input = self.winit.take_egui_input(window);
        let mut output = self.ctx.run_pass(input, |ctx| run_ui(ctx));
        let platform = std::mem::take(&mut output.platform_output);
        self.winit.handle_platform_output(window, platform);
        let shapes = std::mem::take(&mut output.shapes);
        let jobs = self.ctx.tessellate(shapes, output.pixels_per_point);
        let screen = ScreenDescriptor {
            size_in_pixels: size_px,
            pixels_per_point: output.pixels_per_point,
        };
        for (id, deltas) in std::mem::take(&mut output.textures_delta.set) {
            for delta in &deltas {
                self.renderer.update_texture(device, queue, id, delta);
            }
        }
        let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor {
            label: Some("egui overlay"),
        });
        let mut buffers = self
            .renderer
            .update_buffers(device, queue, &mut encoder, &jobs, &screen);
        {
            use crate::render::pass;
            let color = [Some(pass::color(target, None))];
            let spec = pass::RenderPassSpec::new("egui overlay", &color, None);
            let pass = pass::begin_render(&mut encoder, pass::Labels::for_device(device), &spec);
            self.renderer
                .render(&mut pass.forget_lifetime(), &jobs, &screen);
        }
        buffers.push(encoder.finish());
        queue.submit(buffers);
        for id in std::mem::take(&mut output.textures_delta.free) {
            self.renderer.free_texture(&id);
        }
    }
}
