//! Line plots written as PNG (plotters on a bitmap, egui's Ubuntu font), for the
//! command line's sweeps: one or more named series against a labelled x axis, an
//! optional marked baseline point. Written atomically like every other file.

use std::path::Path;

use plotters::prelude::*;

use super::atomic::{WriteError, write_png};

/// One series of (x, y) points.
pub struct Series<'a> {
    pub name: &'a str,
    pub points: Vec<(f64, f64)>,
    /// Draw each point as a dot too (for a few points; not for a trace).
    pub dots: bool,
}

/// What a plot shows.
pub struct LinePlot<'a> {
    pub title: &'a str,
    pub x_label: &'a str,
    pub y_label: &'a str,
    pub series: Vec<Series<'a>>,
    /// A point drawn as a ring and named in the legend (e.g. the baseline).
    pub marked: Option<(&'a str, (f64, f64))>,
    /// Ranges of x shaded over the whole height, and their name in the legend.
    pub shaded: Option<(&'a str, Vec<(f64, f64)>)>,
}

const FONT: &str = "ecolap-sans";
const COLOURS: [RGBColor; 4] = [
    RGBColor(200, 90, 0),
    RGBColor(40, 110, 200),
    RGBColor(60, 160, 60),
    RGBColor(150, 60, 170),
];

fn font_registered() -> bool {
    static ONCE: std::sync::OnceLock<bool> = std::sync::OnceLock::new();
    *ONCE.get_or_init(|| {
        plotters::style::register_font(FONT, FontStyle::Normal, epaint_default_fonts::UBUNTU_LIGHT)
            .is_ok()
    })
}

/// The range of `values` with a margin, never empty.
fn padded(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = values.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
        (a.min(v), b.max(v))
    });
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    let pad = ((hi - lo) * 0.08).max(hi.abs().max(1.0) * 1e-3);
    (lo - pad, hi + pad)
}

/// Why a plot could not be drawn (plotters' own error, said in words).
#[derive(Debug, thiserror::Error)]
#[error("drawing the plot: {0}")]
pub struct PlotError(String);

fn failed(e: impl std::fmt::Display) -> PlotError {
    PlotError(e.to_string())
}

/// Draws the plot at `width`×`height` pixels into an image.
pub fn draw(plot: &LinePlot, width: u32, height: u32) -> Result<image::RgbImage, PlotError> {
    if !font_registered() {
        return Err(failed("the plot font could not be loaded"));
    }
    let mut buf = vec![255u8; (width * height * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut buf, (width, height)).into_drawing_area();
        root.fill(&WHITE).map_err(failed)?;
        let all = || {
            plot.series
                .iter()
                .flat_map(|s| s.points.iter().copied())
                .chain(plot.marked.map(|m| m.1))
        };
        let (x0, x1) = padded(all().map(|p| p.0));
        let (y0, y1) = padded(all().map(|p| p.1));
        let mut chart = ChartBuilder::on(&root)
            .caption(plot.title, (FONT, 26))
            .margin(16)
            .x_label_area_size(52)
            .y_label_area_size(86)
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(failed)?;
        chart
            .configure_mesh()
            .x_desc(plot.x_label)
            .y_desc(plot.y_label)
            .label_style((FONT, 16))
            .axis_desc_style((FONT, 18))
            .draw()
            .map_err(failed)?;
        if let Some((name, ranges)) = &plot.shaded {
            let shade = RGBColor(250, 200, 120).mix(0.45);
            chart
                .draw_series(
                    ranges
                        .iter()
                        .map(|&(a, b)| Rectangle::new([(a, y0), (b, y1)], shade.filled())),
                )
                .map_err(failed)?
                .label(*name)
                .legend(move |(x, y)| {
                    Rectangle::new([(x, y - 6), (x + 20, y + 6)], shade.filled())
                });
        }
        for (k, s) in plot.series.iter().enumerate() {
            let c = COLOURS[k % COLOURS.len()];
            chart
                .draw_series(LineSeries::new(s.points.iter().copied(), c.stroke_width(2)))
                .map_err(failed)?
                .label(s.name)
                .legend(move |(x, y)| PathElement::new([(x, y), (x + 20, y)], c.stroke_width(2)));
            if s.dots {
                chart
                    .draw_series(s.points.iter().map(|&p| Circle::new(p, 4, c.filled())))
                    .map_err(failed)?;
            }
        }
        if let Some((name, p)) = plot.marked {
            chart
                .draw_series([Circle::new(p, 8, BLACK.stroke_width(2))])
                .map_err(failed)?
                .label(name)
                .legend(|(x, y)| Circle::new((x + 10, y), 6, BLACK.stroke_width(2)));
        }
        chart
            .configure_series_labels()
            .label_font((FONT, 16))
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .draw()
            .map_err(failed)?;
        root.present().map_err(failed)?;
    }
    image::RgbImage::from_raw(width, height, buf).ok_or_else(|| failed("the buffer size"))
}

/// Draws the plot and writes it as PNG.
pub fn write(path: &Path, plot: &LinePlot, width: u32, height: u32) -> Result<(), WriteError> {
    let img = draw(plot, width, height).map_err(|e| WriteError {
        path: path.to_path_buf(),
        source: std::io::Error::other(e.to_string()),
    })?;
    write_png(path, &image::DynamicImage::ImageRgb8(img).to_rgba8())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_plot_draws_its_line_and_its_marked_point() {
        let plot = LinePlot {
            title: "energy against mass",
            x_label: "vehicle mass (kg)",
            y_label: "race energy (J)",
            series: vec![Series {
                name: "optimum",
                points: vec![(155.0, 35_000.0), (165.0, 35_400.0), (175.0, 35_900.0)],
                dots: true,
            }],
            marked: Some(("baseline", (164.5, 35_420.0))),
            shaded: Some(("a range", vec![(158.0, 160.0)])),
        };
        let img = draw(&plot, 640, 420).unwrap();
        let orange = img.pixels().filter(|p| p.0 == [200, 90, 0]).count();
        assert!(orange > 200, "the line is drawn: {orange} pixels");
        let dark = img
            .pixels()
            .filter(|p| p.0[0] < 60 && p.0[1] < 60 && p.0[2] < 60)
            .count();
        assert!(dark > 500, "axes, labels and the ring: {dark} pixels");
    }
}
