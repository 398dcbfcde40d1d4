//! Builds tracks/assen_gp.csv and tracks/assen_eco.csv from the Assen GP centreline
//! in tracks/source/ (see tracks/source/README.md for its provenance and licence, and
//! tracks/README.md for the derivation and the reconstruction of the Eco-Marathon lap).
//!
//! Run: `cargo run --release --no-default-features --example build_tracks [-- CENTERLINE.csv]`
//!
//! Paths are resolved against the crate root, so it runs from any directory.
//! `tests/build_tracks.rs` includes this file and checks that the committed tracks are
//! exactly what [`build_tracks`] makes from tracks/source/.

use std::f64::consts::TAU;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use ecolap::model::geo::{Georef, RD_NEW_PROJ};
use ecolap::model::geometry::{Vertex, resample, self_intersection, track_points, wrap_pi};
use ecolap::model::track::Track;

/// RD New (EPSG:28992) easting and northing of the source's local origin
/// (tracks/source/README.md).
const RD_ORIGIN_M: (f64, f64) = (231_390.0, 553_413.0);

/// Target length of the Eco-Marathon lap, m (paper: 2312 m at Assen 2022).
const ECO_LAP_M: f64 = 2312.0;
/// Radius of the connector's two designed bends, m.
const CONNECTOR_RADIUS_M: f64 = 15.0;
/// Curvature smoothing: ± samples (1 m apart).
const CURVATURE_HALF_WINDOW: usize = 4;
/// The committed centreline the built-in tracks are made from, relative to the crate root.
pub const SOURCE_CENTERLINE: &str = "tracks/source/assen_gp_centerline.csv";
/// Where the built tracks go, relative to the crate root.
pub const TRACKS_DIR: &str = "tracks";
const ATTRIBUTION: &str = "TT Circuit Assen GP centreline from tracks/source \
    (skeptrunedev/thunderhill-rl @4bbf2942); (c) OpenStreetMap \
    contributors (ODbL 1.0); Beeldmateriaal Nederland / PDOK (CC BY 4.0); \
    AHN / PDOK (CC0 1.0)";

struct Source {
    s_m: Vec<f64>,
    v: Vec<Vertex>,
}

/// A path relative to the crate root (the directory holding Cargo.toml).
pub fn crate_path(relative: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(relative)
}

fn read_source(path: &Path) -> Result<Source> {
    let mut reader =
        csv::Reader::from_path(path).with_context(|| format!("opening {}", path.display()))?;
    let headers = reader.headers()?.clone();
    let col = |name: &str| {
        headers
            .iter()
            .position(|h| h == name)
            .with_context(|| format!("{}: no column {name}", path.display()))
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
        let r = r.with_context(|| format!("reading {}", path.display()))?;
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

/// One track file: resampled to 1 m, checked for self-intersection, and validated by
/// parsing it back. Returns the file name and the CSV text.
fn build_track(name: &str, source: String, vertices: &[Vertex]) -> Result<(String, String)> {
    let samples = resample(vertices, 1.0);
    let points = track_points(&samples, true, CURVATURE_HALF_WINDOW);
    let xy: Vec<_> = points.iter().map(|p| (p.x_m, p.y_m)).collect();
    if let Some((i, j)) = self_intersection(&xy, true) {
        bail!("{name}: the centreline crosses itself at samples {i} and {j}");
    }
    let geo = Georef::new(
        "EPSG:28992",
        RD_NEW_PROJ,
        RD_ORIGIN_M,
        points.iter().map(|p| (p.x_m, p.y_m)),
    )?;
    let track = Track {
        name: name.to_string(),
        closed: true,
        source,
        points,
        geo: Some(geo),
    };
    let file = format!("{name}.csv");
    let text = track.to_csv();
    // Round trip through the validated parser.
    let label = format!("{TRACKS_DIR}/{file}");
    let loaded = Track::from_csv(&label, &text)?;
    let (lo, hi) = loaded.elevation_range_m();
    let turn: f64 = loaded
        .points
        .windows(2)
        .map(|w| wrap_pi(w[1].heading_rad - w[0].heading_rad))
        .sum();
    println!(
        "{label}: {} samples, {:.3} m, elevation {lo:.2}..{hi:.2} m, total turn {:.1} deg",
        loaded.points.len(),
        loaded.length_m(),
        turn.to_degrees()
    );
    Ok((file, text))
}

/// Builds the full GP course and the Eco-Marathon lap from a centreline CSV (columns
/// `s_m`, `x_east_m`, `y_north_m`, `elevation_m`, `width_m`). Returns each track's
/// file name in tracks/ and its CSV text; nothing is written.
pub fn build_tracks(centerline_path: &Path) -> Result<Vec<(String, String)>> {
    let src = read_source(centerline_path)?;
    if src.v.len() < 2 {
        bail!("{}: fewer than two samples", centerline_path.display());
    }

    let mut gp = src.v.clone();
    gp.push(src.v[0]);
    let gp = build_track("assen_gp", format!("full GP course, {ATTRIBUTION}"), &gp)?;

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
    let eco = build_track(
        "assen_eco",
        format!(
            "reconstructed Eco-Marathon lap: GP course 0..{split:.1} m + designed connector (tracks/README.md); {ATTRIBUTION}"
        ),
        &eco,
    )?;
    Ok(vec![gp, eco])
}

/// Builds both tracks (from tracks/source/ unless a centreline is given), then writes
/// each through a temporary file and a rename, so a failed run leaves tracks/ as it was.
fn main() -> Result<()> {
    let centerline = std::env::args_os()
        .nth(1)
        .map(PathBuf::from)
        .unwrap_or_else(|| crate_path(SOURCE_CENTERLINE));
    let dir = crate_path(TRACKS_DIR);
    for (file, text) in build_tracks(&centerline)? {
        let path = dir.join(&file);
        let tmp = dir.join(format!("{file}.tmp"));
        std::fs::write(&tmp, text).with_context(|| format!("writing {}", tmp.display()))?;
        std::fs::rename(&tmp, &path)
            .with_context(|| format!("renaming {} to {}", tmp.display(), path.display()))?;
        println!("wrote {TRACKS_DIR}/{file}");
    }
    Ok(())
}
