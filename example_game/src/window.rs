//! Windowed mode: a winit window with a wgpu surface, an orbit/fly camera and a stats title.
//!
//! Consumes the command-line `RunArgs` (scene path, initial size), keyboard and mouse events;
//! produces frames presented to the window (the scene advanced by the real frame time), edits
//! of the active camera's `Transform`, and `FrameStats` in the title (twice a second) and on
//! stdout (once a second). Orbit (default): left-drag rotates around the initial look target,
//! the wheel zooms. `F` toggles fly: WASD, Q/E down/up, right-drag looks, Shift is faster.
//! WASD in orbit mode switches to fly. Game keys ([`play`]): `P` pauses the day/night cycle,
//! `N` skips half a day, `T` the torch, `L` the light at the screen centre, `G` all point and
//! spot lights; a click toggles the light under the cursor. Renderer keys ([`render_keys`]):
//! `M` MSAA 1×/4× (a refusal, e.g. in a deferred mode, shows in the title), `F2` the next debug
//! view the mode shows, `C` the shadow-cascade tint.
//! `Esc` quits. `F1` toggles the Antumbra inspector (egui; see [`overlay`]), which gets every
//! event first: what it takes (clicks on the panel, typing into a field) the camera ignores.
//! `--screenshot-after N --out FILE` saves frame N of the window, overlay included, and exits.
//! The scene file is watched ([`HotReload`]): a saved edit replaces the scene within a second;
//! a bad one is printed and shown in a red banner (and the inspector) while the last good
//! scene keeps running.

mod camera_control;
mod overlay;
mod play;
mod render_keys;

/// The window's keys, for `example_game --help`.
pub const KEYS: &str = render_keys::HELP;

use std::sync::Arc;
use std::time::Instant;

use antumbra::camera::Camera;
use antumbra::render::{GpuContext, Renderer, context::instance_flags};
use antumbra::stats::FrameStats;
use antumbra::transform::Transform;
use bevy_ecs::prelude::*;
use glam::{UVec2, Vec2, Vec3};
use wgpu::CurrentSurfaceTexture;
use winit::application::ApplicationHandler;
use winit::dpi::PhysicalSize;
use winit::event::{MouseButton, MouseScrollDelta, WindowEvent};
use winit::event_loop::{ActiveEventLoop, EventLoop, OwnedDisplayHandle};
use winit::keyboard::{KeyCode, PhysicalKey};
use winit::window::{Window, WindowId};

use antumbra::scene::{HotReload, ReloadEvent};

use crate::args::RunArgs;
use crate::setup::{Game, assets_root};
use camera_control::{Control, hold};
use overlay::{Overlay, Routed};
use play::Play;

pub fn display_available() -> bool {
    ["DISPLAY", "WAYLAND_DISPLAY"]
        .iter()
        .any(|v| std::env::var_os(v).is_some_and(|s| !s.is_empty()))
}

/// The window and everything drawn into it.
struct Gpu {
    window: Arc<Window>,
    surface: wgpu::Surface<'static>,
    config: wgpu::SurfaceConfiguration,
    view_format: wgpu::TextureFormat,
    renderer: Renderer,
    overlay: Overlay,
    /// Whether the surface texture can be copied from (for `--screenshot-after`).
    surface_copy: bool,
}

impl Gpu {
    fn new(
        el: &ActiveEventLoop,
        display: OwnedDisplayHandle,
        size: UVec2,
        args: &RunArgs,
        mode: antumbra::render::RenderMode,
    ) -> Result<Self, String> {
        let attrs = Window::default_attributes()
            .with_title("Antumbra")
            .with_inner_size(PhysicalSize::new(size.x, size.y));
        let window = el
            .create_window(attrs)
            .map_err(|e| format!("window: {e}"))?;
        let window = Arc::new(window);
        let mut desc = wgpu::InstanceDescriptor::new_with_display_handle(Box::new(display));
        desc.flags = instance_flags();
        desc.backends = wgpu::Backends::from_env().unwrap_or_default();
        let instance = wgpu::Instance::new(desc);
        let surface = instance.create_surface(window.clone());
        let surface = surface.map_err(|e| format!("surface: {e}"))?;
        let context = GpuContext::from_instance(instance, Some(&surface));
        let context = context.map_err(|e| e.to_string())?;
        // An sRGB format if the surface has one, else its first format through an sRGB view.
        let formats = surface.get_capabilities(&context.adapter).formats;
        let format = formats.iter().find(|f| f.is_srgb()).or(formats.first());
        let format = *format.ok_or("the surface supports no format on this adapter")?;
        let view_format = format.add_srgb_suffix();
        let mut config = surface
            .get_default_config(&context.adapter, size.x, size.y)
            .ok_or("the surface is not supported by the adapter")?;
        config.format = format;
        config.present_mode = wgpu::PresentMode::AutoVsync;
        config.view_formats = vec![view_format];
        let caps = surface.get_capabilities(&context.adapter);
        let surface_copy = caps.usages.contains(wgpu::TextureUsages::COPY_SRC);
        if surface_copy {
            config.usage |= wgpu::TextureUsages::COPY_SRC;
        }
        let renderer = Renderer::new(context.device.clone(), context.queue.clone(), view_format);
        let overlay = Overlay::new(
            &window,
            &renderer.device,
            view_format,
            args.inspector,
            mode,
            &args.scene,
        );
        let mut gpu = Self {
            window,
            surface,
            config,
            view_format,
            renderer,
            overlay,
            surface_copy,
        };
        if !gpu.configure() {
            // A 0×0 window: use the requested size until the first resize.
            gpu.surface.configure(&gpu.renderer.device, &gpu.config);
        }
        println!("adapter: {} ({format:?})", context.adapter.get_info().name);
        gpu.renderer.context = Some(context);
        Ok(gpu)
    }

    /// Configures the surface at the window's size; false (nothing done) while it is 0×0.
    fn configure(&mut self) -> bool {
        let size = self.window.inner_size();
        if size.width == 0 || size.height == 0 {
            return false;
        }
        (self.config.width, self.config.height) = (size.width, size.height);
        self.surface.configure(&self.renderer.device, &self.config);
        true
    }
}

struct App {
    game: Game,
    camera: Option<Entity>,
    control: Control,
    size: UVec2,
    display: OwnedDisplayHandle,
    gpu: Option<Gpu>,
    error: Option<String>,
    viewport_dirty: bool,
    /// Last frame, last title update, last stdout line, frames since the title update.
    clock: (Instant, Instant, Instant, u32),
    /// Render mode (keys 1–7, 0 = auto, or the inspector's combo).
    mode: antumbra::render::RenderMode,
    args: RunArgs,
    /// Frames presented so far.
    frames: u32,
    /// Watches the scene file; `None` when watching failed (then the game runs without it).
    reload: Option<HotReload>,
    /// Day/night, the torch, toggling lights.
    play: Play,
    /// M / F2 / C and their notice in the title.
    render_keys: render_keys::RenderKeys,
}

impl App {
    fn frame(&mut self, el: &ActiveEventLoop) {
        self.poll_reload();
        let Some(gpu) = self.gpu.as_mut() else { return };
        let now = Instant::now();
        let dt = (now - self.clock.0).as_secs_f32().min(0.25);
        self.clock.0 = now;
        self.control.update(dt);
        if self.control.dirty
            && let Some(e) = self.camera
            && let Some(mut t) = self.game.world.get_mut::<Transform>(e)
        {
            t.set_if_neq(self.control.transform());
            self.control.dirty = false;
        }
        self.play.update(&mut self.game.world, self.camera, dt);
        let (w, h) = (gpu.config.width, gpu.config.height);
        if std::mem::take(&mut self.viewport_dirty) {
            self.game.set_viewport(UVec2::new(w, h));
        }
        self.game.advance(dt);
        let (frame, suboptimal) = match gpu.surface.get_current_texture() {
            CurrentSurfaceTexture::Success(f) => (f, false),
            CurrentSurfaceTexture::Suboptimal(f) => (f, true),
            CurrentSurfaceTexture::Outdated | CurrentSurfaceTexture::Lost => {
                self.viewport_dirty |= gpu.configure();
                return;
            }
            CurrentSurfaceTexture::Timeout | CurrentSurfaceTexture::Occluded => return,
            CurrentSurfaceTexture::Validation => return log::warn!("surface validation error"),
        };
        let shoot = self.args.screenshot_after.filter(|n| self.frames + 1 >= *n);
        // The screenshot frame goes to an offscreen copy where the surface cannot be read.
        let offscreen = (shoot.is_some() && !gpu.surface_copy)
            .then(|| overlay::offscreen_target(&gpu.renderer.device, gpu.view_format, w, h));
        let target = offscreen.as_ref().unwrap_or(&frame.texture);
        let view = target.create_view(&wgpu::TextureViewDescriptor {
            format: Some(gpu.view_format),
            ..Default::default()
        });
        gpu.renderer.set_mode(self.mode);
        if let Err(e) = gpu.renderer.render_world(&mut self.game.world, &view, w, h) {
            self.error.get_or_insert(e.to_string());
            return el.exit();
        }
        let world = &mut self.game.world;
        let (window, renderer) = (&gpu.window, &gpu.renderer);
        let mode = &mut self.mode;
        gpu.overlay
            .paint(window, renderer, world, &view, [w, h], mode);
        if let Some(reload) = self.reload.as_mut() {
            gpu.overlay.sync_saved(reload);
        }
        self.frames += 1;
        if shoot.is_some() {
            let (device, queue) = (&gpu.renderer.device, &gpu.renderer.queue);
            if let Err(e) = overlay::save_screenshot(device, queue, target, &self.args.out) {
                self.error.get_or_insert(e);
            }
            el.exit();
        }
        gpu.window.pre_present_notify();
        gpu.renderer.queue.present(frame);
        if suboptimal {
            self.viewport_dirty |= gpu.configure();
        }
        self.report(now);
    }

    /// Applies a settled change of the scene file: the new scene replaces the old, or the
    /// error goes to the console (by `HotReload`), the inspector and the window's banner.
    fn poll_reload(&mut self) {
        let Some(reload) = self.reload.as_mut() else {
            return;
        };
        let old_mode = reload.desc.render_mode;
        let event = reload.poll(&mut self.game.world);
        if let Some(ReloadEvent::Reloaded {
            camera_changed,
            took,
        }) = event
        {
            println!("{}: reloaded in {took:.1?}", reload.path().display());
            self.game.animate_first_point_light();
            self.play.find_sun(&mut self.game.world);
            if camera_changed {
                let camera = reload.spawned.camera;
                self.camera = Some(camera);
                if let Some(t) = self.game.world.get::<Transform>(camera) {
                    self.control = Control::new(t);
                }
            }
            if let Some(mode) = reload.desc.render_mode.filter(|m| Some(*m) != old_mode) {
                self.mode = mode;
            }
            if let Some(gpu) = self.gpu.as_mut() {
                gpu.overlay.reloaded(reload);
            }
        }
        if let Some(gpu) = self.gpu.as_mut() {
            gpu.overlay.inspector.scene_error = reload.error().map(str::to_owned);
        }
    }

    fn viewport_size(&self) -> Option<Vec2> {
        let gpu = self.gpu.as_ref()?;
        Some(Vec2::new(gpu.config.width as f32, gpu.config.height as f32))
    }

    /// The camera's view ray through window pixel `cursor`.
    fn view_ray(&self, cursor: Vec2) -> Option<(Vec3, Vec3)> {
        let e = self.camera?;
        let t = self.game.world.get::<Transform>(e)?;
        let c = self.game.world.get::<Camera>(e)?;
        Some(play::pick_ray(
            t,
            c.fov_y_rad,
            self.viewport_size()?,
            cursor,
        ))
    }

    /// Title twice a second, the stats summary on stdout once a second.
    fn report(&mut self, now: Instant) {
        self.clock.3 += 1;
        let (Some(stats), Some(gpu)) = (self.game.world.get_resource::<FrameStats>(), &self.gpu)
        else {
            return;
        };
        let since = (now - self.clock.1).as_secs_f32();
        if since >= 0.5 {
            let fps = self.clock.3 as f32 / since;
            let gpu_ms: f64 = stats.gpu_ms.iter().map(|(_, ms)| ms).sum();
            let (v, t, d) = (stats.lights_visible, stats.lights_total, stats.draw_calls);
            let mode = if self.control.fly { "fly" } else { "orbit" };
            let notice = self.render_keys.notice().map(|n| format!(" — {n}"));
            gpu.window.set_title(&format!(
                "Antumbra — {fps:.0} fps — lights {v}/{t} draws {d} gpu {gpu_ms:.2} ms — {mode} (F){}",
                notice.unwrap_or_default()
            ));
            (self.clock.1, self.clock.3) = (now, 0);
        }
        if (now - self.clock.2).as_secs_f32() >= 1.0 {
            println!("{}", stats.summary());
            self.clock.2 = now;
        }
    }
}

impl ApplicationHandler for App {
    fn resumed(&mut self, el: &ActiveEventLoop) {
        if self.gpu.is_none() {
            match Gpu::new(el, self.display.clone(), self.size, &self.args, self.mode) {
                Ok(gpu) => (self.gpu, self.viewport_dirty) = (Some(gpu), true),
                Err(e) => {
                    self.error.get_or_insert(e);
                    el.exit();
                }
            }
            self.clock.0 = Instant::now();
        }
    }

    fn window_event(&mut self, el: &ActiveEventLoop, _id: WindowId, event: WindowEvent) {
        if let Some(gpu) = self.gpu.as_mut()
            && let Routed::Consumed = gpu.overlay.route(&gpu.window, &event)
        {
            return;
        }
        if let WindowEvent::KeyboardInput { event: e, .. } = &event
            && e.state.is_pressed()
            && !e.repeat
            && let PhysicalKey::Code(code) = e.physical_key
        {
            let centre = self.viewport_size().map(|s| s * 0.5);
            let ray = centre.and_then(|c| self.view_ray(c));
            if let Some(msg) = self.play.key(&mut self.game.world, code, self.camera, ray) {
                return println!("{msg}");
            }
            if let Some(gpu) = self.gpu.as_mut()
                && let Some(msg) = self.render_keys.key(&mut gpu.renderer, code)
            {
                return println!("{msg}");
            }
            // WASD in orbit mode starts flying from where the camera is.
            let walk = [KeyCode::KeyW, KeyCode::KeyA, KeyCode::KeyS, KeyCode::KeyD];
            if !self.control.fly && walk.contains(&code) {
                self.control.toggle_mode();
            }
        }
        if let WindowEvent::MouseInput {
            state,
            button: MouseButton::Left,
            ..
        } = &event
        {
            let cursor = self.control.cursor;
            if state.is_pressed() {
                self.play.press = cursor;
            } else if let (Some(p), Some(c)) = (self.play.press.take(), cursor)
                && (p - c).length() < 4.0
                && let Some(msg) = self
                    .view_ray(c)
                    .and_then(|(o, d)| play::toggle_hit(&mut self.game.world, o, d))
            {
                println!("{msg}");
            }
        }
        let control = &mut self.control;
        match event {
            WindowEvent::KeyboardInput { event: ref e, .. }
                if e.state.is_pressed()
                    && !e.repeat
                    && matches!(e.physical_key, PhysicalKey::Code(c) if mode_for_key(c).is_some()) =>
            {
                if let PhysicalKey::Code(c) = e.physical_key {
                    self.mode = mode_for_key(c).unwrap_or_default();
                    println!("render mode: {}", self.mode);
                }
            }
            WindowEvent::CloseRequested => el.exit(),
            WindowEvent::Resized(_) => {
                if let Some(gpu) = self.gpu.as_mut() {
                    self.viewport_dirty |= gpu.configure();
                }
            }
            WindowEvent::KeyboardInput { event: e, .. } => match e.physical_key {
                PhysicalKey::Code(KeyCode::Escape) => el.exit(),
                PhysicalKey::Code(KeyCode::KeyF) if e.state.is_pressed() && !e.repeat => {
                    control.toggle_mode()
                }
                PhysicalKey::Code(code) => hold(&mut control.keys, code, e.state.is_pressed()),
                _ => {}
            },
            WindowEvent::Focused(false) => (control.keys, control.buttons) = Default::default(),
            WindowEvent::MouseInput { state, button, .. } => {
                hold(&mut control.buttons, button, state.is_pressed())
            }
            WindowEvent::CursorMoved { position: p, .. } => {
                control.cursor_moved(Vec2::new(p.x as f32, p.y as f32))
            }
            WindowEvent::CursorLeft { .. } => control.cursor = None,
            WindowEvent::MouseWheel { delta, .. } => control.wheel(match delta {
                MouseScrollDelta::LineDelta(_, y) => y,
                MouseScrollDelta::PixelDelta(p) => p.y as f32 / 40.0,
            }),
            WindowEvent::RedrawRequested => self.frame(el),
            _ => {}
        }
    }

    fn about_to_wait(&mut self, _el: &ActiveEventLoop) {
        let Some(gpu) = &self.gpu else { return };
        let size = gpu.window.inner_size();
        if size.width > 0 && size.height > 0 && gpu.window.is_minimized() != Some(true) {
            gpu.window.request_redraw();
        }
    }
}

/// Keys 1–7 pick a render mode in `RenderMode::ALL` order, 0 picks `Auto`.
pub fn mode_for_key(code: KeyCode) -> Option<antumbra::render::RenderMode> {
    use antumbra::render::RenderMode;
    let digits = [
        KeyCode::Digit1,
        KeyCode::Digit2,
        KeyCode::Digit3,
        KeyCode::Digit4,
        KeyCode::Digit5,
        KeyCode::Digit6,
        KeyCode::Digit7,
    ];
    if code == KeyCode::Digit0 {
        return Some(RenderMode::Auto);
    }
    digits
        .iter()
        .position(|&d| d == code)
        .map(|i| RenderMode::ALL[i])
}

/// Opens the window and runs until it closes or `Esc`; scene, device and render errors are `Err`.
pub fn run(args: &RunArgs) -> Result<(), String> {
    let size = args.size;
    let mut game = Game::load(&args.scene, size, true)?;
    let mut cameras = game.world.query::<(Entity, &Camera, &Transform)>();
    let active = cameras.iter(&game.world).filter(|(_, c, _)| c.active);
    let camera = active.min_by_key(|(e, _, _)| *e).map(|(e, _, t)| (e, *t));
    let mode = args.render_mode(game.scene_mode);
    let reload = game.scene.take().and_then(|(desc, spawned)| {
        let root = assets_root(&args.scene);
        match HotReload::adopt(&args.scene, &root, desc, spawned) {
            Ok(r) => {
                println!("watching {} (edits reload live)", args.scene.display());
                Some(r)
            }
            Err(e) => {
                log::warn!("hot reload off: {e}");
                None
            }
        }
    });
    let event_loop = EventLoop::new().map_err(|e| format!("event loop: {e}"))?;
    println!("{}", render_keys::HELP);
    let now = Instant::now();
    let play = Play::new(&mut game.world);
    let render_keys = render_keys::RenderKeys::default();
    let mut app = App {
        control: Control::new(&camera.map_or(Transform::IDENTITY, |c| c.1)),
        camera: camera.map(|c| c.0),
        game,
        size,
        display: event_loop.owned_display_handle(),
        gpu: None,
        error: None,
        viewport_dirty: true,
        clock: (now, now, now, 0),
        mode,
        args: args.clone(),
        frames: 0,
        reload,
        play,
        render_keys,
    };
    let result = event_loop.run_app(&mut app);
    app.error
        .map_or(result.map_err(|e| format!("event loop: {e}")), Err)
}
