//! The adapter between egui and the wgpu renderer: the 3D view is drawn into an
//! offscreen texture in the paint callback's `prepare` and put on screen in `paint`
//! texel for pixel ([`texel_quad`]). The renderer itself knows nothing of egui.

use crate::render::offscreen::FORMAT;
use crate::render::{LapColoring, Renderer, Scene, World, WorldInput};
use crate::sim::TracePoint;

use super::texel_quad;

/// GPU state kept in egui-wgpu's callback resources.
pub struct View3d {
    pub renderer: Renderer,
    texture: Option<(wgpu::Texture, wgpu::BindGroup, (u32, u32))>,
    layout: wgpu::BindGroupLayout,
    pipeline: wgpu::RenderPipeline,
    /// The format the blit reads the texture through ([`texel_quad::view_format`]).
    read_format: wgpu::TextureFormat,
    device: wgpu::Device,
    /// The revision of the ribbon the renderer shows ([`Ribbon::rev`]).
    ribbon_rev: u64,
    /// What the texture holds (scene, size, ribbon revision): a frame asking for
    /// the same is drawn from it without rendering the 3D view again.
    drawn: Option<(Scene, (u32, u32), u64)>,
    /// 3D renders so far (frames that reused the texture do not count).
    pub renders: u64,
}

/// The lap the ribbon shows and what colours it, with a revision: every frame's
/// callback carries the latest (shared, not copied), and `prepare` recolours when
/// the revision is new. A frame that is laid out but never painted (an offscreen
/// harness stepping without rendering) then loses nothing.
pub struct Ribbon {
    pub rev: u64,
    pub lap: crate::model::Track,
    pub trace: Vec<TracePoint>,
    pub coloring: LapColoring,
}

impl View3d {
    /// Builds the renderer for the egui render state's device and target format.
    pub fn install(
        rs: &egui_wgpu::RenderState,
        course: &crate::model::Track,
        lap: &crate::model::Track,
        trace: &[TracePoint],
        coloring: LapColoring,
        exaggeration: f32,
    ) {
        let device = &rs.device;
        let world = World::new(
            &WorldInput {
                course,
                lap,
                trace,
                coloring,
            },
            exaggeration,
        );
        let samples = if rs
            .adapter
            .get_texture_format_features(FORMAT)
            .flags
            .sample_count_supported(4)
        {
            4
        } else {
            1
        };
        let renderer = Renderer::new(device, &rs.queue, FORMAT, (64, 64), samples, world);
        let layout = texel_quad::layout(device, "view3d");
        let pipeline = texel_quad::pipeline(device, &layout, rs.target_format, "view3d");
        rs.renderer.write().callback_resources.insert(Self {
            renderer,
            texture: None,
            layout,
            pipeline,
            read_format: texel_quad::view_format(rs.target_format),
            device: device.clone(),
            ribbon_rev: 0,
            drawn: None,
            renders: 0,
        });
    }

    fn target(&mut self, size: (u32, u32)) -> &wgpu::Texture {
        if self.texture.as_ref().is_none_or(|t| t.2 != size) {
            let texture = self.device.create_texture(&wgpu::TextureDescriptor {
                label: Some("view3d"),
                size: wgpu::Extent3d {
                    width: size.0,
                    height: size.1,
                    depth_or_array_layers: 1,
                },
                mip_level_count: 1,
                sample_count: 1,
                dimension: wgpu::TextureDimension::D2,
                format: FORMAT,
                usage: wgpu::TextureUsages::RENDER_ATTACHMENT
                    | wgpu::TextureUsages::TEXTURE_BINDING,
                // Rendered as sRGB, read as the target wants it.
                view_formats: &[self.read_format],
            });
            let view = texture.create_view(&wgpu::TextureViewDescriptor {
                format: Some(self.read_format),
                ..Default::default()
            });
            let bind = texel_quad::bind(&self.device, &self.layout, &view, "view3d");
            self.texture = Some((texture, bind, size));
        }
        &self.texture.as_ref().expect("just created").0
    }
}

/// One frame's request: the scene, the pixel size, and the ribbon to show.
pub struct View3dCallback {
    pub scene: Scene,
    pub size_px: (u32, u32),
    pub ribbon: std::sync::Arc<Ribbon>,
}

impl egui_wgpu::CallbackTrait for View3dCallback {
    fn prepare(
        &self,
        _device: &wgpu::Device,
        _queue: &wgpu::Queue,
        _screen: &egui_wgpu::ScreenDescriptor,
        _encoder: &mut wgpu::CommandEncoder,
        resources: &mut egui_wgpu::CallbackResources,
    ) -> Vec<wgpu::CommandBuffer> {
        let Some(view) = resources.get_mut::<View3d>() else {
            return Vec::new();
        };
        let size = (self.size_px.0.max(16), self.size_px.1.max(16));
        let key = (self.scene, size, self.ribbon.rev);
        // Nothing the 3D view shows has changed: the last texture is drawn again.
        // Software rendering makes a 3D frame cost a fifth of a second here.
        if view.drawn == Some(key) && view.texture.as_ref().is_some_and(|t| t.2 == size) {
            return Vec::new();
        }
        if view.ribbon_rev != self.ribbon.rev {
            let r = &self.ribbon;
            view.renderer.set_lap_trace(&r.lap, &r.trace, r.coloring);
            view.ribbon_rev = r.rev;
        }
        let target = view.target(size).create_view(&Default::default());
        view.renderer.resize(size);
        view.renderer.render(&target, &self.scene);
        view.drawn = Some(key);
        view.renders += 1;
        Vec::new()
    }

    fn paint(
        &self,
        _info: egui::PaintCallbackInfo,
        pass: &mut wgpu::RenderPass<'static>,
        resources: &egui_wgpu::CallbackResources,
    ) {
        let Some(view) = resources.get::<View3d>() else {
            return;
        };
        let Some((_, bind, _)) = &view.texture else {
            return;
        };
        texel_quad::draw(pass, &view.pipeline, bind);
    }
}
