//! A plot item for a grid of coloured cells (the efficiency maps and their colour
//! bars) that the GPU draws as one small texture on one opaque quad. egui_plot's
//! heat map is a rectangle per cell, blended by egui's shader: on a software
//! rasteriser every one of its triangles and pixels costs (the braking tab's
//! 64×45 map was 14 ms of a 55 ms frame on lavapipe). Where the wgpu painter is
//! not installed, or the grid is partly out of the plot's view (zoomed), the
//! cells are drawn as egui rectangles instead; both show the same colours.

use egui::{Color32, Shape, Ui};
use egui_plot::{PlotBounds, PlotGeometry, PlotItem, PlotItemBase, PlotPoint, PlotTransform};
use std::collections::HashMap;
use std::hash::{Hash, Hasher};
use std::sync::Arc;

use super::texel_quad;

/// How many grids' textures the painter keeps (the maps and bars of every tab).
const KEEP_TEXTURES: usize = 16;

/// The colours of a grid's cells, row by row from the plot's smallest y, with a
/// hash of them that names the texture they are uploaded to.
#[derive(Debug, PartialEq)]
pub struct Cells {
    colours: Vec<Color32>,
    cols: usize,
    rows: usize,
    key: u64,
}

impl Cells {
    /// `colours` row by row from the bottom, `cols` to a row (a last, shorter row
    /// is dropped).
    pub fn new(colours: Vec<Color32>, cols: usize) -> Self {
        let cols = cols.max(1);
        let rows = colours.len() / cols;
        let mut colours = colours;
        colours.truncate(rows * cols);
        let mut h = std::collections::hash_map::DefaultHasher::new();
        (cols, rows).hash(&mut h);
        for c in &colours {
            c.to_array().hash(&mut h);
        }
        Self {
            colours,
            cols,
            rows,
            key: h.finish(),
        }
    }

    /// The texture's bytes, RGBA, top row (the plot's largest y) first.
    fn texels(&self) -> Vec<u8> {
        let mut bytes = Vec::with_capacity(self.colours.len() * 4);
        for row in self.colours.chunks_exact(self.cols).rev() {
            for c in row {
                bytes.extend_from_slice(&c.to_array());
            }
        }
        bytes
    }
}

/// A grid of coloured cells spanning `min`..`max` in plot coordinates.
pub struct ColourGrid {
    base: PlotItemBase,
    cells: Arc<Cells>,
    min: PlotPoint,
    max: PlotPoint,
}

impl ColourGrid {
    pub fn new(name: impl ToString, cells: Cells, min: PlotPoint, max: PlotPoint) -> Self {
        Self {
            base: PlotItemBase::new(name.to_string()),
            cells: Arc::new(cells),
            min,
            max,
        }
    }

    /// The key under which the app says the GPU painter is installed.
    fn gpu_id() -> egui::Id {
        egui::Id::unique("ecolap.colour_grid.gpu")
    }

    /// Says (for this context's later frames) whether grids may be drawn by the
    /// GPU painter, i.e. whether [`GridPainter::install`] ran for its renderer.
    pub fn set_gpu(ctx: &egui::Context, installed: bool) {
        ctx.data_mut(|d| d.insert_temp(Self::gpu_id(), installed));
    }

    /// The cells as egui rectangles.
    fn mesh(&self, transform: &PlotTransform) -> Shape {
        let Cells { colours, cols, .. } = &*self.cells;
        let rows = self.cells.rows.max(1) as f64;
        let (dx, dy) = (
            (self.max.x - self.min.x) / *cols as f64,
            (self.max.y - self.min.y) / rows,
        );
        let mut mesh = egui::Mesh::default();
        for (i, colour) in colours.iter().enumerate() {
            let (x, y) = ((i % cols) as f64, (i / cols) as f64);
            let rect = transform.rect_from_values(
                &PlotPoint::new(self.min.x + x * dx, self.min.y + y * dy),
                &PlotPoint::new(self.min.x + (x + 1.0) * dx, self.min.y + (y + 1.0) * dy),
            );
            mesh.add_colored_rect(rect, *colour);
        }
        Shape::mesh(mesh)
    }
}

impl PlotItem for ColourGrid {
    fn shapes(&self, ui: &Ui, transform: &PlotTransform, shapes: &mut Vec<Shape>) {
        let rect = transform.rect_from_values(&self.min, &self.max);
        let gpu = ui.data(|d| d.get_temp::<bool>(Self::gpu_id())) == Some(true);
        // The painter fills the callback's whole viewport, which egui clamps to
        // the screen: only a grid wholly in view can go that way.
        if gpu && self.cells.rows > 0 && ui.clip_rect().expand(0.5).contains_rect(rect) {
            shapes.push(Shape::Callback(egui_wgpu::Callback::new_paint_callback(
                rect,
                GridCallback {
                    cells: self.cells.clone(),
                },
            )));
        } else {
            shapes.push(self.mesh(transform));
        }
    }

    fn initialize(&mut self, _x_range: std::ops::RangeInclusive<f64>) {}

    fn color(&self) -> Color32 {
        Color32::TRANSPARENT
    }

    fn allow_hover(&self) -> bool {
        false
    }

    fn geometry(&self) -> PlotGeometry<'_> {
        PlotGeometry::None
    }

    fn bounds(&self) -> PlotBounds {
        PlotBounds::from_min_max([self.min.x, self.min.y], [self.max.x, self.max.y])
    }

    fn base(&self) -> &PlotItemBase {
        &self.base
    }

    fn base_mut(&mut self) -> &mut PlotItemBase {
        &mut self.base
    }
}

/// A plot shown over a backdrop of egui_plot's own background colour drawn as
/// a one-cell grid: egui_plot's background is an egui rectangle the size of the
/// plot, and a software rasteriser pays for each layer of pixels (the strategy
/// tab's three plots cover 0.3 Mpx). The backdrop goes under the plot's shapes
/// (a slot taken before the plot is drawn), with the plot's thin frame on it.
pub trait OnBackdrop<'a> {
    fn show_on_backdrop<R>(
        self,
        ui: &mut Ui,
        build: impl FnOnce(&mut egui_plot::PlotUi<'a>) -> R + 'a,
    ) -> egui_plot::PlotResponse<R>;
}

impl<'a> OnBackdrop<'a> for egui_plot::Plot<'a> {
    fn show_on_backdrop<R>(
        self,
        ui: &mut Ui,
        build: impl FnOnce(&mut egui_plot::PlotUi<'a>) -> R + 'a,
    ) -> egui_plot::PlotResponse<R> {
        let slot = ui.painter().add(Shape::Noop);
        let shown = self.show_background(false).show(ui, build);
        ui.painter()
            .set(slot, backdrop(ui, *shown.transform.frame()));
        shown
    }
}

/// The backdrop of a plot whose frame is `rect`: egui_plot's background colour
/// (through the grid painter where it is installed) and its thin frame.
fn backdrop(ui: &Ui, rect: egui::Rect) -> Shape {
    let visuals = ui.visuals();
    let (fill, stroke) = (
        visuals.extreme_bg_color,
        visuals.widgets.noninteractive.bg_stroke,
    );
    let gpu = ui.data(|d| d.get_temp::<bool>(ColourGrid::gpu_id())) == Some(true);
    let fill = if gpu {
        Shape::Callback(egui_wgpu::Callback::new_paint_callback(
            rect,
            GridCallback {
                cells: Arc::new(Cells::new(vec![fill], 1)),
            },
        ))
    } else {
        Shape::rect_filled(rect, 0.0, fill)
    };
    let frame = Shape::Rect(egui::epaint::RectShape::stroke(
        rect,
        0.0,
        stroke,
        egui::StrokeKind::Inside,
    ));
    Shape::Vec(vec![fill, frame])
}

/// The GPU side, kept in egui-wgpu's callback resources: one pipeline, and a
/// texture for each grid recently drawn (by the hash of its colours).
pub struct GridPainter {
    pipeline: wgpu::RenderPipeline,
    layout: wgpu::BindGroupLayout,
    /// The cells' texture format: sRGB where egui's target is (so the colours
    /// arrive as they are), else the bytes as they are.
    format: wgpu::TextureFormat,
    textures: HashMap<u64, Slot>,
    uses: u64,
}

struct Slot {
    bind: wgpu::BindGroup,
    used: u64,
}

impl GridPainter {
    /// Builds the pipeline for the render state's target format.
    pub fn install(rs: &egui_wgpu::RenderState) {
        let layout = texel_quad::layout(&rs.device, "colour grid");
        let pipeline = texel_quad::pipeline(&rs.device, &layout, rs.target_format, "colour grid");
        let format = texel_quad::view_format(rs.target_format);
        rs.renderer.write().callback_resources.insert(Self {
            pipeline,
            layout,
            format,
            textures: HashMap::new(),
            uses: 0,
        });
    }

    /// The texture of `cells`, uploaded if it is not kept already (the least
    /// recently drawn one goes when too many are kept).
    fn upload(&mut self, device: &wgpu::Device, queue: &wgpu::Queue, cells: &Cells) {
        self.uses += 1;
        if let Some(slot) = self.textures.get_mut(&cells.key) {
            slot.used = self.uses;
            return;
        }
        if self.textures.len() >= KEEP_TEXTURES
            && let Some(oldest) = self
                .textures
                .iter()
                .min_by_key(|(_, s)| s.used)
                .map(|(k, _)| *k)
        {
            self.textures.remove(&oldest);
        }
        let size = wgpu::Extent3d {
            width: cells.cols as u32,
            height: cells.rows as u32,
            depth_or_array_layers: 1,
        };
        let texture = device.create_texture(&wgpu::TextureDescriptor {
            label: Some("colour grid"),
            size,
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: self.format,
            usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
            view_formats: &[],
        });
        queue.write_texture(
            texture.as_image_copy(),
            &cells.texels(),
            wgpu::TexelCopyBufferLayout {
                offset: 0,
                bytes_per_row: Some(4 * size.width),
                rows_per_image: None,
            },
            size,
        );
        let view = texture.create_view(&Default::default());
        let bind = texel_quad::bind(device, &self.layout, &view, "colour grid");
        self.textures.insert(
            cells.key,
            Slot {
                bind,
                used: self.uses,
            },
        );
    }
}

/// One grid's draw in a frame.
struct GridCallback {
    cells: Arc<Cells>,
}

impl egui_wgpu::CallbackTrait for GridCallback {
    fn prepare(
        &self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        _screen: &egui_wgpu::ScreenDescriptor,
        _encoder: &mut wgpu::CommandEncoder,
        resources: &mut egui_wgpu::CallbackResources,
    ) -> Vec<wgpu::CommandBuffer> {
        if let Some(painter) = resources.get_mut::<GridPainter>() {
            painter.upload(device, queue, &self.cells);
        }
        Vec::new()
    }

    fn paint(
        &self,
        _info: egui::PaintCallbackInfo,
        pass: &mut wgpu::RenderPass<'static>,
        resources: &egui_wgpu::CallbackResources,
    ) {
        let Some(painter) = resources.get::<GridPainter>() else {
            return;
        };
        let Some(slot) = painter.textures.get(&self.cells.key) else {
            return;
        };
        texel_quad::draw(pass, &painter.pipeline, &slot.bind);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use egui::Rect;

    #[test]
    fn cells_upload_top_row_first_and_name_their_colours() {
        let (a, b) = (Color32::RED, Color32::BLUE);
        let cells = Cells::new(vec![a, a, b, b], 2);
        assert_eq!((cells.cols, cells.rows), (2, 2));
        // Row 0 is the plot's bottom: the texture's last row.
        assert_eq!(&cells.texels()[..4], &b.to_array());
        assert_eq!(&cells.texels()[8..12], &a.to_array());
        assert_ne!(cells.key, Cells::new(vec![b, b, a, a], 2).key);
        assert_eq!(cells.key, Cells::new(vec![a, a, b, b], 2).key);
        assert_ne!(cells.key, Cells::new(vec![a, a, b, b], 4).key);
        // A short last row is dropped rather than read past.
        assert_eq!(Cells::new(vec![a, a, b], 2).rows, 1);
    }

    #[test]
    fn the_fallback_mesh_puts_a_rectangle_on_each_cell() {
        let frame = Rect::from_min_size(egui::pos2(0.0, 0.0), egui::vec2(100.0, 50.0));
        let bounds = PlotBounds::from_min_max([0.0, 0.0], [2.0, 1.0]);
        let transform = PlotTransform::new(frame, bounds, egui::Vec2b::FALSE);
        let grid = ColourGrid::new(
            "g",
            Cells::new(vec![Color32::RED, Color32::BLUE], 2),
            PlotPoint::new(0.0, 0.0),
            PlotPoint::new(2.0, 1.0),
        );
        let Shape::Mesh(mesh) = grid.mesh(&transform) else {
            panic!("a mesh");
        };
        assert_eq!(mesh.vertices.len(), 8);
        // The second cell is the right half of the frame, in blue.
        let right: Vec<_> = mesh.vertices[4..].iter().map(|v| v.pos.x).collect();
        assert!(
            right.iter().all(|&x| (50.0..=100.0).contains(&x)),
            "{right:?}"
        );
        assert!(mesh.vertices[4..].iter().all(|v| v.color == Color32::BLUE));
        let whole = transform.rect_from_values(&grid.min, &grid.max);
        assert_eq!(whole, frame);
    }
}
