//! egui's frames painted as the desktop window paints them, for the offscreen
//! harness (tests, `ecolap screenshot`, benchmarks): the output tessellated and
//! rendered, paint callbacks (the 3D view) included, into a texture kept from
//! frame to frame, cleared to the app's background as eframe clears the window
//! ([`background`]). [`Painter::paint`] stops there, as a window does (less the
//! present); the harness's `render` also reads the pixels back, a row at a time.

use egui_wgpu::{RenderState, ScreenDescriptor};
use std::sync::{Arc, Mutex};
use std::time::Duration;

/// How long a frame may take on the GPU before it counts as lost (software
/// rasterisers are slow, but not this slow).
const GPU_TIMEOUT: Duration = Duration::from_secs(10);

/// The window's background: the panels are drawn without a fill of their own
/// and this is the clear colour instead. On a software rasteriser each egui
/// layer over the whole window costs about 60 ms at 1600×900 (lavapipe
/// shades both of egui's texture-filtering paths for every pixel); a clear
/// costs about 2 ms.
pub fn background(visuals: &egui::Visuals) -> egui::Color32 {
    visuals.panel_fill
}

/// Why a frame could not be painted or read back.
#[derive(Debug, thiserror::Error)]
pub enum PaintError {
    #[error("the GPU did not finish the frame: {0}")]
    Gpu(String),
    #[error("nothing painted yet")]
    NothingPainted,
    #[error("could not read the frame back: {0}")]
    ReadBack(String),
}

/// The window-like painter; cloned, it shares its render state and target.
#[derive(Clone)]
pub struct Painter {
    render_state: RenderState,
    target: Arc<Mutex<Option<Target>>>,
}

struct Target {
    texture: wgpu::Texture,
    view: wgpu::TextureView,
    size: [u32; 2],
}

impl Painter {
    /// A painter on a fresh render state, egui's renderer set by `options`.
    pub fn new(options: egui_wgpu::RendererOptions) -> Self {
        let render_state = egui_kittest::wgpu::create_render_state(
            egui_kittest::wgpu::default_wgpu_setup(),
            options,
        );
        Self {
            render_state,
            target: Arc::new(Mutex::new(None)),
        }
    }

    /// Paints `output` (the frame `ctx` laid out) and waits for the GPU.
    pub fn paint(&self, ctx: &egui::Context, output: &egui::FullOutput) -> Result<(), PaintError> {
        let rs = &self.render_state;
        let pixels_per_point = ctx.pixels_per_point();
        let size = ctx.content_rect().size() * pixels_per_point;
        let screen = ScreenDescriptor {
            pixels_per_point,
            size_in_pixels: [size.x.round() as u32, size.y.round() as u32],
        };
        let view = self.target_view(screen.size_in_pixels);
        let tessellated = ctx.tessellate(output.shapes.clone(), pixels_per_point);
        let clear = background(&ctx.global_style().visuals).to_normalized_gamma_f32();
        let mut renderer = rs.renderer.write();
        let mut encoder = rs
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("frame"),
            });
        let user =
            renderer.update_buffers(&rs.device, &rs.queue, &mut encoder, &tessellated, &screen);
        {
            let mut pass = encoder
                .begin_render_pass(&wgpu::RenderPassDescriptor {
                    label: Some("frame"),
                    color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                        view: &view,
                        resolve_target: None,
                        ops: wgpu::Operations {
                            load: wgpu::LoadOp::Clear(wgpu::Color {
                                r: clear[0].into(),
                                g: clear[1].into(),
                                b: clear[2].into(),
                                a: clear[3].into(),
                            }),
                            store: wgpu::StoreOp::Store,
                        },
                        depth_slice: None,
                    })],
                    ..Default::default()
                })
                .forget_lifetime();
            renderer.render(&mut pass, &tessellated, &screen);
        }
        rs.queue
            .submit(user.into_iter().chain(std::iter::once(encoder.finish())));
        self.wait()
    }

    fn wait(&self) -> Result<(), PaintError> {
        self.render_state
            .device
            .poll(wgpu::PollType::Wait {
                submission_index: None,
                timeout: Some(GPU_TIMEOUT),
            })
            .map(|_| ())
            .map_err(|e| PaintError::Gpu(e.to_string()))
    }

    /// The target's view, made anew when the window's size changes.
    fn target_view(&self, size: [u32; 2]) -> wgpu::TextureView {
        let mut target = self.target.lock().unwrap_or_else(|e| e.into_inner());
        if target.as_ref().is_none_or(|t| t.size != size) {
            let texture = self
                .render_state
                .device
                .create_texture(&wgpu::TextureDescriptor {
                    label: Some("window-like surface"),
                    size: wgpu::Extent3d {
                        width: size[0].max(1),
                        height: size[1].max(1),
                        depth_or_array_layers: 1,
                    },
                    mip_level_count: 1,
                    sample_count: 1,
                    dimension: wgpu::TextureDimension::D2,
                    format: self.render_state.target_format,
                    usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC,
                    view_formats: &[],
                });
            let view = texture.create_view(&wgpu::TextureViewDescriptor::default());
            *target = Some(Target {
                texture,
                view,
                size,
            });
        }
        target.as_ref().expect("made above").view.clone()
    }

    /// The last painted frame's pixels, as RGBA.
    fn read_back(&self) -> Result<image::RgbaImage, PaintError> {
        let guard = self.target.lock().unwrap_or_else(|e| e.into_inner());
        let target = guard.as_ref().ok_or(PaintError::NothingPainted)?;
        let [width, height] = target.size;
        let row_bytes = width as usize * 4;
        let align = wgpu::COPY_BYTES_PER_ROW_ALIGNMENT as usize;
        let padded_row_bytes = row_bytes.div_ceil(align) * align;
        let rs = &self.render_state;
        let buffer = rs.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("read-back"),
            size: (padded_row_bytes * height as usize) as u64,
            usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let mut encoder = rs
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("read-back"),
            });
        encoder.copy_texture_to_buffer(
            target.texture.as_image_copy(),
            wgpu::TexelCopyBufferInfo {
                buffer: &buffer,
                layout: wgpu::TexelCopyBufferLayout {
                    offset: 0,
                    bytes_per_row: Some(padded_row_bytes as u32),
                    rows_per_image: None,
                },
            },
            wgpu::Extent3d {
                width,
                height,
                depth_or_array_layers: 1,
            },
        );
        rs.queue.submit(std::iter::once(encoder.finish()));
        let slice = buffer.slice(..);
        let (sender, receiver) = std::sync::mpsc::channel();
        slice.map_async(wgpu::MapMode::Read, move |r| drop(sender.send(r)));
        self.wait()?;
        receiver
            .recv()
            .map_err(|e| PaintError::ReadBack(e.to_string()))?
            .map_err(|e| PaintError::ReadBack(e.to_string()))?;
        let mapped = slice
            .get_mapped_range()
            .map_err(|e| PaintError::ReadBack(e.to_string()))?;
        let mut pixels = Vec::with_capacity(row_bytes * height as usize);
        for row in mapped.chunks_exact(padded_row_bytes) {
            pixels.extend_from_slice(&row[..row_bytes]);
        }
        if matches!(
            rs.target_format,
            wgpu::TextureFormat::Bgra8Unorm | wgpu::TextureFormat::Bgra8UnormSrgb
        ) {
            for px in pixels.chunks_exact_mut(4) {
                px.swap(0, 2);
            }
        }
        image::RgbaImage::from_raw(width, height, pixels)
            .ok_or(PaintError::ReadBack("a frame of the wrong size".into()))
    }
}

impl egui_kittest::TestRenderer for Painter {
    fn setup_eframe(&self, cc: &mut eframe::CreationContext<'_>, frame: &mut eframe::Frame) {
        cc.wgpu_render_state = Some(self.render_state.clone());
        frame.wgpu_render_state = Some(self.render_state.clone());
    }

    fn handle_delta(&mut self, delta: &mut egui::TexturesDelta) {
        let rs = &self.render_state;
        let mut renderer = rs.renderer.write();
        for (id, images) in std::mem::take(&mut delta.set) {
            for image in images {
                renderer.update_texture(&rs.device, &rs.queue, id, &image);
            }
        }
        for id in std::mem::take(&mut delta.free) {
            renderer.free_texture(&id);
        }
    }

    fn render(
        &mut self,
        ctx: &egui::Context,
        output: &egui::FullOutput,
    ) -> Result<image::RgbaImage, String> {
        // The harness's trait speaks in strings.
        self.paint(ctx, output)
            .and_then(|()| self.read_back())
            .map_err(|e| e.to_string())
    }
}
