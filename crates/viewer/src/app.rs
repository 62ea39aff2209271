//! The window, the GPU objects and the frame loop (winit 0.30 `ApplicationHandler`).
//!
//! One frame (`RedrawRequested`):
//! 1. poll watched files (once a second) and reload what changed;
//! 2. take egui's input from egui-winit and append this frame's replay events;
//! 3. run the UI (it edits the scene and camera and reports the 3-D view's size);
//! 4. advance the playhead, evaluate the scene;
//! 5. encode the 3-D view with the puppetry renderer into the view texture, then egui
//!    into the surface, submit, present;
//! 6. screenshots (P, the button, `--screenshot`) render the same pose and settings into
//!    an offscreen target and write the PNG.

use crate::capture::WindowCapture;
use crate::panels::{BOTTOM_PANEL, LEFT_PANEL, RIGHT_PANEL, TOP_PANEL};
use crate::replay::{self, ReplayEvent, ReplayInput};
use crate::state::scene::display_name;
use crate::state::{Action, Viewer};
use crate::{ViewerError, ViewerOptions};
use puppetry_render::{Gpu, GpuModel, Renderer, wgpu};
use std::path::Path;
use std::sync::Arc;
use std::time::{Duration, Instant};
use winit::application::ApplicationHandler;
use winit::event::WindowEvent;
use winit::event_loop::{ActiveEventLoop, ControlFlow, EventLoop};
use winit::window::{Window, WindowId};

const VIEW_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8UnormSrgb;
const EGUI_VIEW_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8Unorm;

pub fn run(options: ViewerOptions) -> Result<(), ViewerError> {
    // Everything that can fail on bad input is checked before a window opens.
    options.validate().map_err(ViewerError::Options)?;
    let environment = options
        .render
        .environment
        .image()
        .map_err(|e| ViewerError::Options(e.to_string()))?;
    let viewer = Viewer::new(&options)?;
    let replay = match &options.replay {
        Some(p) => replay::load(p)?,
        None => Vec::new(),
    };
    let event_loop = EventLoop::new().map_err(|e| ViewerError::Window(e.to_string()))?;
    event_loop.set_control_flow(ControlFlow::Poll);
    let mut app = App {
        options,
        environment,
        viewer: Some(viewer),
        replay,
        running: None,
        result: Ok(()),
    };
    event_loop
        .run_app(&mut app)
        .map_err(|e| ViewerError::Window(e.to_string()))?;
    app.result
}

struct App {
    options: ViewerOptions,
    /// `--environment`'s image, read before the window opens.
    environment: Option<puppetry_render::EquirectImage>,
    viewer: Option<Viewer>,
    replay: Vec<ReplayEvent>,
    running: Option<Running>,
    result: Result<(), ViewerError>,
}

struct ViewTexture {
    /// Kept alive with its view.
    _texture: wgpu::Texture,
    view: wgpu::TextureView,
    id: egui::TextureId,
    width: u32,
    height: u32,
}

struct Running {
    window: Arc<Window>,
    gpu: Gpu,
    surface: wgpu::Surface<'static>,
    config: wgpu::SurfaceConfiguration,
    renderer: Renderer,
    model: GpuModel,
    egui_state: egui_winit::State,
    egui_renderer: egui_wgpu::Renderer,
    view: ViewTexture,
    viewer: Viewer,
    frame: u64,
    replay_cursor: usize,
    pointer: egui::Pos2,
    last_frame: Instant,
    last_poll: Instant,
    quit: bool,
}

fn view_texture(
    device: &wgpu::Device,
    width: u32,
    height: u32,
) -> (wgpu::Texture, wgpu::TextureView, wgpu::TextureView) {
    let texture = device.create_texture(&wgpu::TextureDescriptor {
        label: Some("viewer 3-D view"),
        size: wgpu::Extent3d {
            width,
            height,
            depth_or_array_layers: 1,
        },
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format: VIEW_FORMAT,
        usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::TEXTURE_BINDING,
        view_formats: &[EGUI_VIEW_FORMAT],
    });
    let view = texture.create_view(&wgpu::TextureViewDescriptor::default());
    // egui samples textures as gamma-encoded values (its own are `Rgba8Unorm`), so it reads
    // the same bytes through a non-sRGB view: the window shows what the PNG holds.
    let egui_view = texture.create_view(&wgpu::TextureViewDescriptor {
        label: Some("viewer 3-D view (egui)"),
        format: Some(EGUI_VIEW_FORMAT),
        ..Default::default()
    });
    (texture, view, egui_view)
}

impl App {
    fn start(&mut self, event_loop: &ActiveEventLoop) -> Result<(), ViewerError> {
        let Some(mut viewer) = self.viewer.take() else {
            return Ok(());
        };
        let size = self.options.render.size;
        let (w, h) = (size.width, size.height);
        let attrs = Window::default_attributes()
            .with_title(format!(
                "puppetry view — {}",
                display_name(viewer.scene.model_path.as_deref())
            ))
            .with_inner_size(winit::dpi::LogicalSize::new(
                f64::from(w) + f64::from(LEFT_PANEL + RIGHT_PANEL),
                f64::from(h) + f64::from(TOP_PANEL + BOTTOM_PANEL),
            ));
        let window = Arc::new(
            event_loop
                .create_window(attrs)
                .map_err(|e| ViewerError::Window(e.to_string()))?,
        );
        let gpu = Gpu::new(&self.options.render.adapter.0)?;
        log::info!("puppetry view: {}", gpu.info);
        let surface = gpu
            .instance
            .create_surface(window.clone())
            .map_err(|e| ViewerError::Gpu(format!("window surface: {e}")))?;
        let size = window.inner_size();
        let caps = surface.get_capabilities(&gpu.adapter);
        let format = caps
            .formats
            .iter()
            .copied()
            .find(|f| {
                matches!(
                    f,
                    wgpu::TextureFormat::Bgra8Unorm | wgpu::TextureFormat::Rgba8Unorm
                )
            })
            .or_else(|| caps.formats.first().copied())
            .ok_or_else(|| {
                ViewerError::Gpu(format!(
                    "adapter {} cannot present to this window",
                    gpu.info.name
                ))
            })?;
        let mut usage = wgpu::TextureUsages::RENDER_ATTACHMENT;
        if caps.usages.contains(wgpu::TextureUsages::COPY_SRC) {
            usage |= wgpu::TextureUsages::COPY_SRC;
        }
        let config = wgpu::SurfaceConfiguration {
            usage,
            format,
            width: size.width.max(1),
            height: size.height.max(1),
            present_mode: wgpu::PresentMode::AutoVsync,
            desired_maximum_frame_latency: 2,
            alpha_mode: caps
                .alpha_modes
                .first()
                .copied()
                .unwrap_or(wgpu::CompositeAlphaMode::Auto),
            view_formats: vec![],
            color_space: wgpu::SurfaceColorSpace::Auto,
        };
        surface.configure(&gpu.device, &config);
        let mut renderer = Renderer::new(
            &gpu,
            &puppetry_session::renderer_options(&self.options.render),
        )
        .map_err(|e| ViewerError::Gpu(e.to_string()))?;
        if self.environment.is_some() {
            renderer.set_environment(self.environment.as_ref());
        }
        viewer.environment_applied(self.options.render.environment.clone());
        let model = renderer.upload(&viewer.scene.model.asset)?;
        let egui_ctx = egui::Context::default();
        install_fonts(&egui_ctx);
        let egui_state = egui_winit::State::new(
            egui_ctx,
            egui::ViewportId::ROOT,
            &window,
            Some(window.scale_factor() as f32),
            None,
            Some(gpu.device.limits().max_texture_dimension_2d as usize),
        );
        let mut egui_renderer =
            egui_wgpu::Renderer::new(&gpu.device, format, egui_wgpu::RendererOptions::default());
        let (texture, view, egui_view) = view_texture(&gpu.device, w, h);
        let id = egui_renderer.register_native_texture(
            &gpu.device,
            &egui_view,
            wgpu::FilterMode::Nearest,
        );
        let now = Instant::now();
        self.running = Some(Running {
            window,
            surface,
            config,
            renderer,
            model,
            egui_state,
            egui_renderer,
            view: ViewTexture {
                _texture: texture,
                view,
                id,
                width: w,
                height: h,
            },
            viewer,
            frame: 0,
            replay_cursor: 0,
            pointer: egui::Pos2::ZERO,
            last_frame: now,
            last_poll: now,
            quit: false,
            gpu,
        });
        Ok(())
    }

    fn finish(&mut self, event_loop: &ActiveEventLoop, result: Result<(), ViewerError>) {
        if let Some(r) = &self.running
            && let Some(path) = &self.options.report
        {
            let written = r.viewer.write_report(path, r.frame);
            if self.result.is_ok() {
                self.result = written;
            }
        }
        if self.result.is_ok() {
            self.result = result;
        }
        self.close();
        event_loop.exit();
    }

    /// Drops the surface before the window and both while the X connection of the event
    /// loop still exists (Mesa's WSI crashes when a surface outlives its display).
    fn close(&mut self) {
        if let Some(r) = self.running.take() {
            let Running {
                surface,
                window,
                gpu,
                ..
            } = r;
            gpu.wait();
            drop(surface);
            drop(window);
        }
    }
}

impl ApplicationHandler for App {
    fn resumed(&mut self, event_loop: &ActiveEventLoop) {
        if self.running.is_none()
            && let Err(e) = self.start(event_loop)
        {
            self.result = Err(e);
            event_loop.exit();
        }
    }

    fn window_event(&mut self, event_loop: &ActiveEventLoop, _id: WindowId, event: WindowEvent) {
        let Some(r) = self.running.as_mut() else {
            return;
        };
        // During a replay the replayed pointer is the only pointer: real ones (the X
        // server's cursor entering the new window, say) would move it under the replay.
        let replaying = !self.replay.is_empty();
        let pointer_event = matches!(
            event,
            WindowEvent::CursorMoved { .. }
                | WindowEvent::CursorEntered { .. }
                | WindowEvent::CursorLeft { .. }
                | WindowEvent::MouseInput { .. }
                | WindowEvent::MouseWheel { .. }
        );
        let response = if replaying && pointer_event {
            egui_winit::EventResponse {
                consumed: true,
                repaint: false,
            }
        } else {
            r.egui_state.on_window_event(&r.window, &event)
        };
        match event {
            WindowEvent::CloseRequested => self.finish(event_loop, Ok(())),
            WindowEvent::Resized(size) => {
                r.config.width = size.width.max(1);
                r.config.height = size.height.max(1);
                r.surface.configure(&r.gpu.device, &r.config);
                r.window.request_redraw();
            }
            WindowEvent::DroppedFile(path) => {
                r.viewer.open_dropped(&path);
                r.window.request_redraw();
            }
            WindowEvent::RedrawRequested => {
                let out = r.redraw(&self.options, &self.replay);
                match out {
                    Ok(true) => self.finish(event_loop, Ok(())),
                    Ok(false) => {}
                    Err(e) => self.finish(event_loop, Err(e)),
                }
            }
            _ => {
                if response.repaint {
                    r.window.request_redraw();
                }
            }
        }
    }

    fn exiting(&mut self, _event_loop: &ActiveEventLoop) {
        self.close();
    }

    fn about_to_wait(&mut self, event_loop: &ActiveEventLoop) {
        let Some(r) = self.running.as_ref() else {
            return;
        };
        let busy = r.viewer.busy()
            || r.replay_cursor < self.replay.len()
            || self.options.screenshot.is_some()
            || self.options.window_screenshot.is_some();
        if busy {
            event_loop.set_control_flow(ControlFlow::Poll);
            r.window.request_redraw();
        } else {
            // Idle: wake once a second to look for changed files.
            event_loop.set_control_flow(ControlFlow::WaitUntil(
                Instant::now() + Duration::from_millis(500),
            ));
            if r.last_poll.elapsed() >= Duration::from_secs(1) {
                r.window.request_redraw();
            }
        }
    }
}

impl Running {
    /// One frame. Returns true when the viewer should close.
    fn redraw(
        &mut self,
        options: &ViewerOptions,
        replay_events: &[ReplayEvent],
    ) -> Result<bool, ViewerError> {
        let now = Instant::now();
        let dt = now.duration_since(self.last_frame).as_secs_f32().min(0.25);
        self.last_frame = now;
        if now.duration_since(self.last_poll) >= Duration::from_secs(1) {
            self.last_poll = now;
            if self.viewer.poll_files() {
                self.model = self.renderer.upload(&self.viewer.scene.model.asset)?;
            }
        }
        let mut raw = self.egui_state.take_egui_input(&self.window);
        while let Some(ev) = replay_events
            .get(self.replay_cursor)
            .filter(|e| e.frame <= self.frame)
        {
            self.replay_cursor += 1;
            if ev.input == ReplayInput::Quit {
                self.quit = true;
                continue;
            }
            let viewer = &self.viewer;
            let events = replay::to_egui(&ev.input, &mut self.pointer, |xy, at| {
                viewer.replay_point(xy, at)
            });
            raw.events.extend(events);
        }
        let ctx = self.egui_state.egui_ctx().clone();
        let tex = self.view.id;
        let mut full = ctx.run_ui(raw, |ui| self.viewer.ui(ui, tex));
        self.egui_state
            .handle_platform_output(&self.window, full.platform_output);

        // The view texture follows the central panel's size in pixels.
        let ppp = full.pixels_per_point;
        let (vw, vh) = self.viewer.view_pixels(ppp);
        if (vw, vh) != (self.view.width, self.view.height) {
            let (texture, view, egui_view) = view_texture(&self.gpu.device, vw, vh);
            self.egui_renderer.update_egui_texture_from_wgpu_texture(
                &self.gpu.device,
                &egui_view,
                wgpu::FilterMode::Nearest,
                self.view.id,
            );
            self.view = ViewTexture {
                _texture: texture,
                view,
                id: self.view.id,
                width: vw,
                height: vh,
            };
        }

        self.viewer.step(dt);
        if self.viewer.take_reupload() {
            self.model = self.renderer.upload(&self.viewer.scene.model.asset)?;
        }

        let device = self.gpu.device.clone();
        let queue = self.gpu.queue.clone();
        let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor {
            label: Some("viewer frame"),
        });
        self.viewer.encode_view(
            &mut self.renderer,
            &mut self.model,
            &mut encoder,
            &self.view.view,
            vw,
            vh,
        )?;

        let prims = ctx.tessellate(full.shapes, ppp);
        for (id, deltas) in &full.textures_delta.set {
            for delta in deltas {
                self.egui_renderer
                    .update_texture(&device, &queue, *id, delta);
            }
        }
        // egui asserts every delta is handled before the list is dropped: frees happen
        // after this frame's submit.
        let to_free: Vec<egui::TextureId> = full.textures_delta.free.iter().copied().collect();
        full.textures_delta.clear();
        let sd = egui_wgpu::ScreenDescriptor {
            size_in_pixels: [self.config.width, self.config.height],
            pixels_per_point: ppp,
        };
        let mut cmds =
            self.egui_renderer
                .update_buffers(&device, &queue, &mut encoder, &prims, &sd);
        let surface_texture = match self.surface.get_current_texture() {
            wgpu::CurrentSurfaceTexture::Success(t)
            | wgpu::CurrentSurfaceTexture::Suboptimal(t) => Some(t),
            wgpu::CurrentSurfaceTexture::Outdated | wgpu::CurrentSurfaceTexture::Lost => {
                self.surface.configure(&device, &self.config);
                None
            }
            _ => None,
        };
        let window_shot = options.window_screenshot.is_some()
            && self.frame + 1 >= u64::from(options.after_frames.max(1));
        let capture = window_shot
            .then(|| {
                WindowCapture::new(
                    &device,
                    self.config.format,
                    self.config.width,
                    self.config.height,
                )
            })
            .transpose()?;
        if let Some(st) = &surface_texture {
            let target = st
                .texture
                .create_view(&wgpu::TextureViewDescriptor::default());
            self.egui_pass(&mut encoder, &target, &prims, &sd);
        }
        if let Some(c) = &capture {
            self.egui_pass(&mut encoder, c.view(), &prims, &sd);
            c.encode_copy(&mut encoder);
        }
        cmds.push(encoder.finish());
        queue.submit(cmds);
        if let Some(st) = surface_texture {
            queue.present(st);
        }
        for id in &to_free {
            self.egui_renderer.free_texture(id);
        }
        self.frame += 1;

        for action in self.viewer.take_actions() {
            match action {
                Action::Screenshot(path) => match self.viewer.screenshot(
                    &mut self.renderer,
                    &mut self.model,
                    &self.gpu,
                    &path,
                    puppetry_session::spec::Size {
                        width: vw,
                        height: vh,
                    },
                ) {
                    Ok(()) => self.viewer.message(format!("saved {}", path.display())),
                    Err(e) => self.viewer.error(format!("screenshot: {e}")),
                },
            }
        }
        let mut done = self.quit;
        if let (Some(c), Some(path)) = (capture, &options.window_screenshot) {
            let image = c.read(&device)?;
            puppetry_render::write_png(
                path,
                &image,
                &self.gpu.info,
                &[("puppetry:what", "viewer window")],
            )?;
            done = true;
        }
        if let Some(path) = &options.screenshot
            && self.frame >= u64::from(options.after_frames.max(1))
        {
            self.viewer.screenshot(
                &mut self.renderer,
                &mut self.model,
                &self.gpu,
                path,
                options.render.size,
            )?;
            done = true;
        }
        Ok(done)
    }

    fn egui_pass(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        target: &wgpu::TextureView,
        prims: &[egui::ClippedPrimitive],
        sd: &egui_wgpu::ScreenDescriptor,
    ) {
        let mut pass = encoder
            .begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("egui"),
                color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                    view: target,
                    depth_slice: None,
                    resolve_target: None,
                    ops: wgpu::Operations {
                        load: wgpu::LoadOp::Clear(wgpu::Color {
                            r: 0.1,
                            g: 0.1,
                            b: 0.1,
                            a: 1.0,
                        }),
                        store: wgpu::StoreOp::Store,
                    },
                })],
                depth_stencil_attachment: None,
                timestamp_writes: None,
                occlusion_query_set: None,
                multiview_mask: None,
            })
            .forget_lifetime();
        self.egui_renderer.render(&mut pass, prims, sd);
    }
}

/// Whether a path names a script (by extension), a rig file, or else a model.
pub fn dropped_kind(path: &Path) -> &'static str {
    match path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase)
        .as_deref()
    {
        Some("rhai") => "script",
        Some("toml") => "rig",
        _ => "model",
    }
}

/// egui 0.38's bundled fonts (`epaint_default_fonts`) are not published for this version,
/// so the UI uses a system font: the first of these that exists, else `PUPPETRY_FONT`.
const FONT_CANDIDATES: [&str; 5] = [
    "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/truetype/noto/NotoSans-Regular.ttf",
    "/usr/share/fonts/truetype/liberation/LiberationSans-Regular.ttf",
    "/System/Library/Fonts/Helvetica.ttc",
    "C:\\Windows\\Fonts\\arial.ttf",
];

fn install_fonts(ctx: &egui::Context) {
    let env = std::env::var_os("PUPPETRY_FONT").map(std::path::PathBuf::from);
    let found = env
        .into_iter()
        .chain(FONT_CANDIDATES.iter().map(std::path::PathBuf::from))
        .find_map(|p| std::fs::read(&p).ok().map(|b| (p, b)));
    let Some((path, bytes)) = found else {
        log::warn!(
            "puppetry view: no UI font found (set PUPPETRY_FONT to a .ttf); text will not render"
        );
        return;
    };
    log::info!("puppetry view: UI font {}", path.display());
    let mut fonts = egui::FontDefinitions::empty();
    fonts
        .font_data
        .insert("ui".to_owned(), Arc::new(egui::FontData::from_owned(bytes)));
    for family in [egui::FontFamily::Proportional, egui::FontFamily::Monospace] {
        fonts
            .families
            .entry(family)
            .or_default()
            .push("ui".to_owned());
    }
    let mono = std::path::Path::new("/usr/share/fonts/truetype/dejavu/DejaVuSansMono.ttf");
    if let Ok(b) = std::fs::read(mono) {
        fonts
            .font_data
            .insert("mono".to_owned(), Arc::new(egui::FontData::from_owned(b)));
        fonts
            .families
            .entry(egui::FontFamily::Monospace)
            .or_default()
            .insert(0, "mono".to_owned());
    }
    ctx.set_fonts(fonts);
}
