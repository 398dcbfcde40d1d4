//! The renderer: pipelines, GPU buffers and the draw of one frame into any
//! texture view (a window's surface or an offscreen texture).

use glam::{Mat4, Vec3};
use wgpu::util::DeviceExt;

use super::camera::project;
use super::mesh::{Mesh, Vertex};
use super::mesh::{height_color, speed_color};
use super::overlay::{Overlay, OverlayVertex};
use super::scene::{
    BRAKE_COLOR, COAST_COLOR, DRIVE_COLOR, LapColoring, SPEED_SCALE_KMH, Scene, World,
};

const DEPTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;
/// Sky, and the haze that hides the terrain's far edge (linear RGB; the shader's
/// haze colour is the same).
const SKY: wgpu::Color = wgpu::Color {
    r: 0.52,
    g: 0.66,
    b: 0.80,
    a: 1.0,
};

#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct Globals {
    view_proj: [[f32; 4]; 4],
    light: [f32; 4],
    eye: [f32; 4],
}

struct GpuMesh {
    vertices: wgpu::Buffer,
    indices: wgpu::Buffer,
    count: u32,
}

impl GpuMesh {
    fn new(device: &wgpu::Device, mesh: &Mesh, label: &str) -> Self {
        Self {
            vertices: device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some(label),
                contents: bytemuck::cast_slice(&mesh.vertices),
                usage: wgpu::BufferUsages::VERTEX,
            }),
            indices: device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some(label),
                contents: bytemuck::cast_slice(&mesh.indices),
                usage: wgpu::BufferUsages::INDEX,
            }),
            count: mesh.indices.len() as u32,
        }
    }
}

/// Draws a [`World`] for a [`Scene`].
pub struct Renderer {
    device: wgpu::Device,
    queue: wgpu::Queue,
    format: wgpu::TextureFormat,
    samples: u32,
    size: (u32, u32),
    scene_pipeline: wgpu::RenderPipeline,
    overlay_pipeline: wgpu::RenderPipeline,
    globals: wgpu::Buffer,
    globals_bind: wgpu::BindGroup,
    screen: wgpu::Buffer,
    screen_bind: wgpu::BindGroup,
    depth: wgpu::TextureView,
    msaa: Option<wgpu::TextureView>,
    terrain: GpuMesh,
    roads: GpuMesh,
    pub world: World,
}

impl Renderer {
    /// A renderer for targets of `format` and `size`, with `samples` MSAA samples (1 = off).
    pub fn new(
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        format: wgpu::TextureFormat,
        size: (u32, u32),
        samples: u32,
        world: World,
    ) -> Self {
        let uniform_layout = |label| {
            device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
                label: Some(label),
                entries: &[wgpu::BindGroupLayoutEntry {
                    binding: 0,
                    visibility: wgpu::ShaderStages::VERTEX_FRAGMENT,
                    ty: wgpu::BindingType::Buffer {
                        ty: wgpu::BufferBindingType::Uniform,
                        has_dynamic_offset: false,
                        min_binding_size: None,
                    },
                    count: None,
                }],
            })
        };
        let globals_layout = uniform_layout("globals");
        let screen_layout = uniform_layout("screen");
        let globals = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("globals"),
            size: std::mem::size_of::<Globals>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let screen = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("screen"),
            size: 16,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let bind = |layout: &wgpu::BindGroupLayout, buffer: &wgpu::Buffer| {
            device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: None,
                layout,
                entries: &[wgpu::BindGroupEntry {
                    binding: 0,
                    resource: buffer.as_entire_binding(),
                }],
            })
        };
        let globals_bind = bind(&globals_layout, &globals);
        let screen_bind = bind(&screen_layout, &screen);
        let multisample = wgpu::MultisampleState {
            count: samples,
            ..Default::default()
        };
        let scene_pipeline = Self::scene_pipeline(device, &globals_layout, format, multisample);
        let overlay_pipeline = Self::overlay_pipeline(device, &screen_layout, format, multisample);
        let (depth, msaa) = targets(device, format, size, samples);
        let terrain = GpuMesh::new(device, &world.terrain, "terrain");
        let roads = GpuMesh::new(device, &world.roads, "roads");
        Self {
            device: device.clone(),
            queue: queue.clone(),
            format,
            samples,
            size,
            scene_pipeline,
            overlay_pipeline,
            globals,
            globals_bind,
            screen,
            screen_bind,
            depth,
            msaa,
            terrain,
            roads,
            world,
        }
    }

    /// Recolours the lap from a new run (strategy or scenario edits).
    pub fn set_lap_trace(
        &mut self,
        lap: &crate::model::Track,
        trace: &[crate::sim::TracePoint],
        coloring: LapColoring,
    ) {
        if self.world.set_lap_trace(lap, trace, coloring) {
            self.terrain = GpuMesh::new(&self.device, &self.world.terrain, "terrain");
        }
        self.roads = GpuMesh::new(&self.device, &self.world.roads, "roads");
    }

    /// Adapts to a new target size.
    pub fn resize(&mut self, size: (u32, u32)) {
        if size != self.size && size.0 > 0 && size.1 > 0 {
            self.size = size;
            (self.depth, self.msaa) = targets(&self.device, self.format, size, self.samples);
        }
    }

    /// The target size, pixels.
    pub fn size(&self) -> (u32, u32) {
        self.size
    }

    /// The view-projection matrix and eye for a scene at the current size.
    pub fn view_proj(&self, scene: &Scene) -> (Mat4, Vec3) {
        let aspect = self.size.0 as f32 / self.size.1 as f32;
        scene.camera.view_proj(
            aspect,
            self.world.lap_centre,
            self.world.lap_half_extent,
            self.world.car_pose(scene.car_s_m),
        )
    }

    /// Pixel position of the car's centre in this scene.
    pub fn car_screen_px(&self, scene: &Scene) -> Option<(f32, f32)> {
        let (pos, _) = self.world.car_pose(scene.car_s_m);
        let centre = pos + Vec3::Z * 0.35 * scene.car_scale;
        project(self.view_proj(scene).0, centre, self.size.0, self.size.1)
    }

    /// The pipeline of the 3D scene: lit triangles with depth, opaque.
    fn scene_pipeline(
        device: &wgpu::Device,
        globals_layout: &wgpu::BindGroupLayout,
        format: wgpu::TextureFormat,
        multisample: wgpu::MultisampleState,
    ) -> wgpu::RenderPipeline {
        let scene_shader = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("scene.wgsl"),
            source: wgpu::ShaderSource::Wgsl(include_str!("../../shaders/scene.wgsl").into()),
        });
        let scene_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("scene"),
            bind_group_layouts: &[Some(globals_layout)],
            immediate_size: 0,
        });
        device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
        label: Some("scene"),
        layout: Some(&scene_layout),
        vertex: wgpu::VertexState {
            module: &scene_shader,
            entry_point: Some("vs_main"),
            compilation_options: Default::default(),
            buffers: &[Some(wgpu::VertexBufferLayout {
                array_stride: std::mem::size_of::<Vertex>() as u64,
                step_mode: wgpu::VertexStepMode::Vertex,
                attributes: &wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32x3, 2 => Float32x4],
            })],
        },
        primitive: wgpu::PrimitiveState { cull_mode: None, ..Default::default() },
        depth_stencil: Some(wgpu::DepthStencilState {
            format: DEPTH_FORMAT,
            depth_write_enabled: Some(true),
            depth_compare: Some(wgpu::CompareFunction::LessEqual),
            stencil: Default::default(),
            bias: Default::default(),
        }),
        multisample,
        fragment: Some(wgpu::FragmentState {
            module: &scene_shader,
            entry_point: Some("fs_main"),
            compilation_options: Default::default(),
            targets: &[Some(wgpu::ColorTargetState { format, blend: None, write_mask: wgpu::ColorWrites::ALL })],
        }),
        multiview_mask: None,
        cache: None,
    })
    }

    /// The pipeline of the screen-space overlay (legend, labels): alpha-blended, no depth test.
    fn overlay_pipeline(
        device: &wgpu::Device,
        screen_layout: &wgpu::BindGroupLayout,
        format: wgpu::TextureFormat,
        multisample: wgpu::MultisampleState,
    ) -> wgpu::RenderPipeline {
        let overlay_shader = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("overlay.wgsl"),
            source: wgpu::ShaderSource::Wgsl(include_str!("../../shaders/overlay.wgsl").into()),
        });
        let overlay_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("overlay"),
            bind_group_layouts: &[Some(screen_layout)],
            immediate_size: 0,
        });
        device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some("overlay"),
            layout: Some(&overlay_layout),
            vertex: wgpu::VertexState {
                module: &overlay_shader,
                entry_point: Some("vs_main"),
                compilation_options: Default::default(),
                buffers: &[Some(wgpu::VertexBufferLayout {
                    array_stride: std::mem::size_of::<OverlayVertex>() as u64,
                    step_mode: wgpu::VertexStepMode::Vertex,
                    attributes: &wgpu::vertex_attr_array![0 => Float32x2, 1 => Float32x4],
                })],
            },
            primitive: wgpu::PrimitiveState {
                cull_mode: None,
                ..Default::default()
            },
            depth_stencil: Some(wgpu::DepthStencilState {
                format: DEPTH_FORMAT,
                depth_write_enabled: Some(false),
                depth_compare: Some(wgpu::CompareFunction::Always),
                stencil: Default::default(),
                bias: Default::default(),
            }),
            multisample,
            fragment: Some(wgpu::FragmentState {
                module: &overlay_shader,
                entry_point: Some("fs_main"),
                compilation_options: Default::default(),
                targets: &[Some(wgpu::ColorTargetState {
                    format,
                    blend: Some(wgpu::BlendState::ALPHA_BLENDING),
                    write_mask: wgpu::ColorWrites::ALL,
                })],
            }),
            multiview_mask: None,
            cache: None,
        })
    }

    /// Draws one frame into `target` (which must have the renderer's format and size).
    pub fn render(&mut self, target: &wgpu::TextureView, scene: &Scene) {
        if (scene.exaggeration - self.world.frame.exaggeration).abs() > 1e-6 {
            self.world.rebuild(scene.exaggeration);
            self.terrain = GpuMesh::new(&self.device, &self.world.terrain, "terrain");
            self.roads = GpuMesh::new(&self.device, &self.world.roads, "roads");
        }
        let (view_proj, eye) = self.view_proj(scene);
        // Afternoon sun from the south-west, 35° high.
        let sun = Vec3::new(-0.58, -0.58, 0.57).normalize();
        let fog_m = if scene.camera.mode == super::CameraMode::Top {
            0.0
        } else {
            3200.0
        };
        let g = Globals {
            view_proj: view_proj.to_cols_array_2d(),
            light: [sun.x, sun.y, sun.z, 0.38],
            eye: [eye.x, eye.y, eye.z, fog_m],
        };
        self.queue
            .write_buffer(&self.globals, 0, bytemuck::bytes_of(&g));
        let (w, h) = self.size;
        self.queue.write_buffer(
            &self.screen,
            0,
            bytemuck::cast_slice(&[w as f32, h as f32, 0.0, 0.0]),
        );
        let car = GpuMesh::new(&self.device, &self.world.car_mesh(scene), "car");
        let mut overlay = if scene.legend {
            legend(&self.world, scene, w, h)
        } else {
            Overlay::default()
        };
        car_markers(&self.world, scene, view_proj, (w, h), &mut overlay);
        let overlay_buf = (!overlay.vertices.is_empty()).then(|| {
            self.device
                .create_buffer_init(&wgpu::util::BufferInitDescriptor {
                    label: Some("overlay"),
                    contents: bytemuck::cast_slice(&overlay.vertices),
                    usage: wgpu::BufferUsages::VERTEX,
                })
        });
        let mut encoder = self
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("frame"),
            });
        {
            let (view, resolve) = match &self.msaa {
                Some(m) => (m, Some(target)),
                None => (target, None),
            };
            let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("scene"),
                color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                    view,
                    depth_slice: None,
                    resolve_target: resolve,
                    ops: wgpu::Operations {
                        load: wgpu::LoadOp::Clear(SKY),
                        store: wgpu::StoreOp::Store,
                    },
                })],
                depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                    view: &self.depth,
                    depth_ops: Some(wgpu::Operations {
                        load: wgpu::LoadOp::Clear(1.0),
                        store: wgpu::StoreOp::Discard,
                    }),
                    stencil_ops: None,
                }),
                timestamp_writes: None,
                occlusion_query_set: None,
                multiview_mask: None,
            });
            pass.set_pipeline(&self.scene_pipeline);
            pass.set_bind_group(0, &self.globals_bind, &[]);
            for m in [&self.terrain, &self.roads, &car] {
                pass.set_vertex_buffer(0, m.vertices.slice(..));
                pass.set_index_buffer(m.indices.slice(..), wgpu::IndexFormat::Uint32);
                pass.draw_indexed(0..m.count, 0, 0..1);
            }
            if let Some(buf) = &overlay_buf {
                pass.set_pipeline(&self.overlay_pipeline);
                pass.set_bind_group(0, &self.screen_bind, &[]);
                pass.set_vertex_buffer(0, buf.slice(..));
                pass.draw(0..overlay.vertices.len() as u32, 0..1);
            }
        }
        self.queue.submit([encoder.finish()]);
    }
}

fn targets(
    device: &wgpu::Device,
    format: wgpu::TextureFormat,
    size: (u32, u32),
    samples: u32,
) -> (wgpu::TextureView, Option<wgpu::TextureView>) {
    let extent = wgpu::Extent3d {
        width: size.0,
        height: size.1,
        depth_or_array_layers: 1,
    };
    let texture = |label, format, samples| {
        device
            .create_texture(&wgpu::TextureDescriptor {
                label: Some(label),
                size: extent,
                mip_level_count: 1,
                sample_count: samples,
                dimension: wgpu::TextureDimension::D2,
                format,
                usage: wgpu::TextureUsages::RENDER_ATTACHMENT,
                view_formats: &[],
            })
            .create_view(&Default::default())
    };
    let depth = texture("depth", DEPTH_FORMAT, samples);
    let msaa = (samples > 1).then(|| texture("msaa", format, samples));
    (depth, msaa)
}

fn rgba(c: [f32; 3], a: f32) -> [f32; 4] {
    [c[0], c[1], c[2], a]
}

/// Smallest on-screen radius of the car's marker, px per 300 px of height.
const CAR_MARKER_MIN_PX: f32 = 7.0;

/// In the map views (orbit and top), a ring around the car (and the baseline's
/// ghost) that keeps a minimum size on screen, so the car is found at any zoom;
/// the chase view shows the car itself.
fn car_markers(world: &World, scene: &Scene, vp: Mat4, size: (u32, u32), o: &mut Overlay) {
    if scene.camera.mode == super::CameraMode::Chase || scene.car_scale <= 0.0 {
        return;
    }
    let px = (size.1 as f32 / 300.0).max(1.0);
    let r = CAR_MARKER_MIN_PX * px;
    let mut ring = |s_m: f64, color: [f32; 3]| {
        let (pos, _) = world.car_pose(s_m);
        if let Some((x, y)) = project(vp, pos + Vec3::Z * 0.35 * scene.car_scale, size.0, size.1) {
            let white = [1.0, 1.0, 1.0, 1.0];
            let c = [color[0], color[1], color[2], 1.0];
            annulus(o, (x, y), r + 1.5 * px, r + 2.6 * px, [0.0, 0.0, 0.0, 0.8]);
            annulus(o, (x, y), r, r + 1.5 * px, white);
            annulus(o, (x, y), r - 1.8 * px, r, c);
        }
    };
    if let Some(g) = scene.ghost_s_m {
        ring(g, super::mesh::GHOST_COLOR);
    }
    ring(scene.car_s_m, super::mesh::CAR_COLOR);
}

/// A ring of quads between radii `r0` and `r1` around `c`, px.
fn annulus(o: &mut Overlay, c: (f32, f32), r0: f32, r1: f32, color: [f32; 4]) {
    const SEGMENTS: usize = 28;
    let at = |r: f32, i: usize| {
        let a = std::f32::consts::TAU * i as f32 / SEGMENTS as f32;
        [c.0 + r * a.cos(), c.1 + r * a.sin()]
    };
    for i in 0..SEGMENTS {
        o.quad(
            at(r0, i),
            at(r1, i),
            at(r1, i + 1),
            at(r0, i + 1),
            [color; 4],
        );
    }
}

/// The legend: an elevation bar in metres (with the exaggeration), and the lap's
/// colour key (drive / coast / brake, or speed in km/h).
fn legend(world: &World, scene: &Scene, width: u32, height: u32) -> Overlay {
    let mut o = Overlay::default();
    let px = (height as f32 / 300.0).round().max(1.0);
    let white = [1.0, 1.0, 1.0, 1.0];
    let pad = 10.0 * px;
    let (bar_w, bar_h) = (70.0 * px, 6.0 * px);
    let (lo, hi) = world.elevation_range_m;
    let title = format!("ELEVATION (m) x{}", fmt_num(scene.exaggeration));
    let key_w = match world.coloring {
        LapColoring::Mode => 3.0 * 11.0 * px + Overlay::text_width("DRIVECOASTBRAKE", 0.75 * px),
        LapColoring::Speed => 43.0 * px + Overlay::text_width("0-30 km/h", 0.75 * px),
    };
    let panel_w = bar_w.max(Overlay::text_width(&title, px)).max(key_w) + 2.0 * pad;
    let panel_h = 52.0 * px;
    let (x0, y0) = (pad, height as f32 - panel_h - pad);
    if x0 + panel_w > width as f32 {
        return o;
    }
    o.rect(x0, y0, panel_w, panel_h, [0.05, 0.07, 0.10, 0.72]);
    o.text(x0 + pad, y0 + pad * 0.6, px, white, &title);
    let by = y0 + pad * 0.6 + 10.0 * px;
    let steps = 24;
    for k in 0..steps {
        let (t0, t1) = (k as f32 / steps as f32, (k + 1) as f32 / steps as f32);
        let (c0, c1) = (rgba(height_color(t0), 1.0), rgba(height_color(t1), 1.0));
        let (xa, xb) = (x0 + pad + bar_w * t0, x0 + pad + bar_w * t1);
        o.quad(
            [xa, by],
            [xb, by],
            [xb, by + bar_h],
            [xa, by + bar_h],
            [c0, c1, c1, c0],
        );
    }
    let ly = by + bar_h + 2.0 * px;
    o.text(x0 + pad, ly, px, white, &format!("{lo:.1}"));
    let hs = format!("{hi:.1}");
    o.text(
        x0 + pad + bar_w - Overlay::text_width(&hs, px) + px,
        ly,
        px,
        white,
        &hs,
    );
    // Lap key.
    let ky = ly + 12.0 * px;
    match world.coloring {
        LapColoring::Mode => {
            let mut x = x0 + pad;
            for (c, name) in [
                (DRIVE_COLOR, "DRIVE"),
                (COAST_COLOR, "COAST"),
                (BRAKE_COLOR, "BRAKE"),
            ] {
                o.rect(x, ky, 5.0 * px, 7.0 * px, rgba(c, 1.0));
                x += 7.0 * px;
                x += o.text(x, ky, px * 0.75, white, name) + 4.0 * px;
            }
        }
        LapColoring::Speed => {
            let w = 40.0 * px;
            for k in 0..16 {
                let (t0, t1) = (k as f32 / 16.0, (k + 1) as f32 / 16.0);
                let (c0, c1) = (rgba(speed_color(t0), 1.0), rgba(speed_color(t1), 1.0));
                let (xa, xb) = (x0 + pad + w * t0, x0 + pad + w * t1);
                o.quad(
                    [xa, ky],
                    [xb, ky],
                    [xb, ky + 6.0 * px],
                    [xa, ky + 6.0 * px],
                    [c0, c1, c1, c0],
                );
            }
            o.text(
                x0 + pad + w + 3.0 * px,
                ky,
                px * 0.75,
                white,
                &format!("0-{SPEED_SCALE_KMH:.0} km/h"),
            );
        }
    }
    o
}

fn fmt_num(x: f32) -> String {
    if (x - x.round()).abs() < 1e-3 {
        format!("{}", x.round() as i64)
    } else {
        format!("{x:.1}")
    }
}
