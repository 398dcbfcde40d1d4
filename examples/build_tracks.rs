//! Builds tracks/assen_gp.csv and tracks/assen_eco.csv from the Assen GP centreline
//! in ../shared/data/assen (see tracks/README.md for sources, licences and the
//! reconstruction of the Eco-Marathon lap).
//!
//! Run: `cargo run --release --no-default-features --example build_tracks [-- CENTERLINE.csv]`

use std::f64::consts::TAU;

use anyhow::{Context, Result, bail};
use ecolap::model::geometry::{Vertex, resample, self_intersection, track_points, wrap_pi};
use ecolap::model::track::Track;

/// Target length of the Eco-Marathon lap, m (paper: 2312 m at Assen 2022).
const ECO_LAP_M: f64 = 2312.0;
/// Radius of the connector's two designed bends, m.
const CONNECTOR_RADIUS_M: f64 = 15.0;
/// Curvature smoothing: ± samples (1 m apart).
const CURVATURE_HALF_WINDOW: usize = 4;
const ATTRIBUTION: &str = "TT Circuit Assen GP centreline from ../shared/data/assen (skeptrunedev/thunderhill-rl @4bbf2942); (c) OpenStreetMap contributors (ODbL 1.0); Beeldmateriaal Nederland / PDOK (CC BY 4.0); AHN / PDOK (CC0 1.0)";

struct Source {
    s_m: Vec<f64>,
    v: Vec<Vertex>,
}

fn read_source(path: &str) -> Result<Source> {
    let mut reader = csv::Reader::from_path(path).with_context(|| format!("opening {path}"))?;
    let headers = reader.headers()?.clone();
    let col = |name: &str| {
        headers
            .iter()
            .position(|h| h == name)
            .with_context(|| format!("{path}: no column {name}"))
    };
    let (cs, cx, cy, ce, cw) = (
        col("s_m")?,
        col("x_east_m")?,
        col("y_north_m")?,
        col("elevation_m")?,
        col("width_m")?,
    );
    let mut src = Source {
        s_m: vec![],
        v: vec![],
    };
    for r in reader.records() {
        let r = r?;
        let f = |c: usize| -> Result<f64> { Ok(r.get(c).unwrap_or("").parse()?) };
        src.s_m.push(f(cs)?);
        src.v.push(Vertex {
            x_m: f(cx)?,
            y_m: f(cy)?,
            elevation_m: f(ce)?,
            width_m: f(cw)?,
        });
    }
    Ok(src)
}

/// The course vertex interpolated at distance s and the chord heading there.
fn pose(src: &Source, s: f64) -> (Vertex, f64) {
    let i = src
        .s_m
        .partition_point(|&x| x <= s)
        .clamp(1, src.s_m.len() - 1);
    let f = (s - src.s_m[i - 1]) / (src.s_m[i] - src.s_m[i - 1]);
    let (a, b) = (src.v[i - 1], src.v[i]);
    let l = |p: f64, q: f64| p + (q - p) * f;
    let v = Vertex {
        x_m: l(a.x_m, b.x_m),
        y_m: l(a.y_m, b.y_m),
        elevation_m: l(a.elevation_m, b.elevation_m),
        width_m: l(a.width_m, b.width_m),
    };
    (v, (b.y_m - a.y_m).atan2(b.x_m - a.x_m))
}

/// A Dubins right–straight–right path from pose (p1, h1) to (p2, h2), sampled every
/// ~0.25 m; elevation and width blend linearly along it.
fn connector(p1: Vertex, h1: f64, p2: Vertex, h2: f64) -> Vec<Vertex> {
    let r = CONNECTOR_RADIUS_M;
    // Centres of the right-hand turning circles.
    let c1 = (p1.x_m + r * h1.sin(), p1.y_m - r * h1.cos());
    let c2 = (p2.x_m + r * h2.sin(), p2.y_m - r * h2.cos());
    let phi = (c2.1 - c1.1).atan2(c2.0 - c1.0);
    let a1 = (h1 - phi).rem_euclid(TAU);
    let a2 = (phi - h2).rem_euclid(TAU);
    let straight = (c2.0 - c1.0).hypot(c2.1 - c1.1);
    let total = r * (a1 + a2) + straight;
    let n = (total / 0.25).ceil() as usize;
    (1..n)
        .map(|k| {
            let d = total * k as f64 / n as f64;
            let (x, y) = if d < r * a1 {
                let h = h1 - d / r;
                (c1.0 - r * h.sin(), c1.1 + r * h.cos())
            } else if d < r * a1 + straight {
                let t = d - r * a1;
                (
                    c1.0 - r * phi.sin() + t * phi.cos(),
                    c1.1 + r * phi.cos() + t * phi.sin(),
                )
            } else {
                let h = phi - (d - r * a1 - straight) / r;
                (c2.0 - r * h.sin(), c2.1 + r * h.cos())
            };
            let f = d / total;
            Vertex {
                x_m: x,
                y_m: y,
                elevation_m: p1.elevation_m + (p2.elevation_m - p1.elevation_m) * f,
                width_m: p1.width_m + (p2.width_m - p1.width_m) * f,
            }
        })
        .collect()
}

fn eco_polyline(src: &Source, split_m: f64) -> Vec<Vertex> {
    let mut v: Vec<Vertex> = src
        .s_m
        .iter()
        .zip(&src.v)
        .filter(|(s, _)| **s < split_m)
        .map(|(_, v)| *v)
        .collect();
    let (end, h_end) = pose(src, split_m);
    v.push(end);
    let (start, h_start) = pose(src, 0.0);
    v.extend(connector(end, h_end, start, h_start));
    v.push(start);
    v
}

fn length_2d(v: &[Vertex]) -> f64 {
    v.windows(2)
        .map(|w| (w[1].x_m - w[0].x_m).hypot(w[1].y_m - w[0].y_m))
        .sum()
}

fn write_track(name: &str, source: String, vertices: &[Vertex]) -> Result<Track> {
    let samples = resample(vertices, 1.0);
    let points = track_points(&samples, true, CURVATURE_HALF_WINDOW);
    let xy: Vec<_> = points.iter().map(|p| (p.x_m, p.y_m)).collect();
    if let Some((i, j)) = self_intersection(&xy, true) {
        bail!("{name}: the centreline crosses itself at samples {i} and {j}");
    }
    let track = Track {
        name: name.to_string(),
        closed: true,
        source,
        points,
    };
    let path = format!("tracks/{name}.csv");
    let tmp = format!("{path}.tmp");
    std::fs::write(&tmp, track.to_csv())?;
    std::fs::rename(&tmp, &path)?;
    // Round trip through the validated loader.
    let loaded = Track::load(&path)?;
    let (lo, hi) = loaded.elevation_range_m();
    let turn: f64 = loaded
        .points
        .windows(2)
        .map(|w| wrap_pi(w[1].heading_rad - w[0].heading_rad))
        .sum();
    println!(
        "{path}: {} samples, {:.3} m, elevation {lo:.2}..{hi:.2} m, total turn {:.1} deg",
        loaded.points.len(),
        loaded.length_m(),
        turn.to_degrees()
    );
    Ok(loaded)
}

fn main() -> Result<()> {
    let path = std::env::args()
        .nth(1)
        .unwrap_or_else(|| "../shared/data/assen/assen_gp_centerline.csv".to_string());
    let src = read_source(&path)?;

    let mut gp = src.v.clone();
    gp.push(src.v[0]);
    write_track("assen_gp", format!("full GP course, {ATTRIBUTION}"), &gp)?;

    // Find the split point s_L such that course[0, s_L] + connector = 2312 m.
    let (mut lo, mut hi) = (1700.0, 1900.0);
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if length_2d(&resample(&eco_polyline(&src, mid), 1.0)) < ECO_LAP_M {
            lo = mid
        } else {
            hi = mid
        }
    }
    let split = 0.5 * (lo + hi);
    let eco = eco_polyline(&src, split);
    println!(
        "eco lap: GP course 0..{split:.2} m + designed connector of {:.2} m (two {CONNECTOR_RADIUS_M} m right-hand bends and a straight)",
        length_2d(&eco) - split
    );
    write_track(
        "assen_eco",
        format!(
            "reconstructed Eco-Marathon lap: GP course 0..{split:.1} m + designed connector (tracks/README.md); {ATTRIBUTION}"
        ),
        &eco,
    )?;
    Ok(())
}
