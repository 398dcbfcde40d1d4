//! Track import: GPX track walks, CSVs of latitude and longitude (a logger's or a
//! phone's export), the competition's track-coordinate CSV, and centreline CSVs
//! of public racetrack databases (x/y in metres), into the one validated track
//! format (projection to local metres, resampling to 1 m, smoothing, checks).
//!
//! Choices (documented in tracks/README.md):
//! - GPX latitude/longitude are projected by a transverse Mercator projection
//!   (scale 1, WGS84) centred on the track's mean position, through `proj4rs`;
//!   the track keeps it and every resampled point's latitude and longitude
//!   ([`crate::model::geo`]). The competition CSV's UTM metres are used as they
//!   are, relative to the first point (it names no zone, so it has no geographic
//!   reference).
//! - Elevation is smoothed by a centred moving average over ±`elevation_smoothing_m`
//!   (default 15 m: GPS heights are noisy); curvature over ±`curvature_smoothing_m`
//!   (default 4 m).
//! - The horizontal path is smoothed before anything is measured on it
//!   ([`crate::model::path_smoothing`]: a Whittaker smoother, the amount chosen by
//!   cross-validation and the GPS noise it finds reported), so metre-level jitter
//!   does not lengthen the lap; `smooth_path: false` keeps the points as they are.
//! - Checks: no gap between raw points over `max_gap_m` (default 50 m); a closed
//!   track's ends within `closure_tolerance_m` (default 25 m), then joined; no
//!   self-intersection; at least 10 m long.

use std::path::Path;

use serde::Serialize;

use super::input::{Table, read_text};
use crate::model::ModelError;
use crate::model::geo::{Georef, Projector, tmerc_proj};
use crate::model::geometry::{Vertex, resample, self_intersection, smooth, track_points};
use crate::model::path_smoothing::{path_length, smooth_path};
use crate::model::track::Track;

/// The largest coordinate, height or width an imported point may have, m.
pub const MAX_COORDINATE_M: f64 = 1e7;

/// The name a GPX track's projection is recorded under.
pub const GPX_CRS: &str = "local transverse Mercator (WGS84)";

/// Whether the track is a loop.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Closure {
    /// A loop when its ends are within the closure tolerance, else open.
    Auto,
    /// A loop: its ends must be within the closure tolerance.
    Closed,
    /// Open, wherever its ends are.
    Open,
}

/// Import parameters.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ImportOptions {
    pub closure: Closure,
    /// Road width where the source has none, m.
    pub default_width_m: f64,
    pub elevation_smoothing_m: f64,
    pub curvature_smoothing_m: f64,
    pub max_gap_m: f64,
    pub closure_tolerance_m: f64,
    /// Smooth the horizontal path (GPS jitter) before measuring it.
    pub smooth_path: bool,
}

impl Default for ImportOptions {
    fn default() -> Self {
        Self {
            closure: Closure::Auto,
            default_width_m: 8.0,
            elevation_smoothing_m: 15.0,
            curvature_smoothing_m: 4.0,
            max_gap_m: 50.0,
            closure_tolerance_m: 25.0,
            smooth_path: true,
        }
    }
}

/// Which format a file is in.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum SourceFormat {
    Gpx,
    LatLonCsv,
    CompetitionCsv,
    CentrelineCsv,
}

/// Column names read as latitude, longitude, elevation and distance (compared
/// lower case, a unit in brackets dropped).
pub const LATITUDE_NAMES: [&str; 4] = ["latitude", "lat", "latitude_deg", "lat_deg"];
pub const LONGITUDE_NAMES: [&str; 6] = [
    "longitude",
    "lon",
    "lng",
    "long",
    "longitude_deg",
    "lon_deg",
];
pub const ELEVATION_NAMES: [&str; 7] = [
    "elevation",
    "elevation_m",
    "altitude",
    "altitude_m",
    "alt",
    "ele",
    "height",
];
pub const DISTANCE_NAMES: [&str; 4] = ["distance", "distance_m", "dist", "s_m"];

/// The layouts a track CSV may have, for messages.
const CSV_LAYOUTS: &str = "latitude/longitude in degrees (Latitude | lat | latitude_deg, \
    Longitude | lon | lng | longitude_deg, optional Elevation | altitude | ele | elevation_m \
    and a distance column); x_m, y_m in metres (optional w_tr_right_m, w_tr_left_m, \
    elevation_m); or the competition's Distance from Lap Line (m), Elevation (m), UTMX, UTMY";

const COMPETITION_COLUMNS: [&str; 4] = [
    "Distance from Lap Line (m)",
    "Elevation (m)",
    "UTMX",
    "UTMY",
];

/// Reads a GPX file's track points (all segments, in order) as local metres.
/// Also returns the PROJ definition of the projection used: a transverse Mercator
/// centred on the points' mean position.
fn from_gpx(
    name: &str,
    text: &str,
    opt: &ImportOptions,
) -> Result<(Vec<Vertex>, String), ModelError> {
    let g =
        gpx::read(text.as_bytes()).map_err(|e| ModelError::invalid(name, "GPX", e.to_string()))?;
    let pts: Vec<(f64, f64, Option<f64>)> = g
        .tracks
        .iter()
        .flat_map(|t| t.segments.iter())
        .flat_map(|s| s.points.iter())
        .map(|w| (w.point().y(), w.point().x(), w.elevation))
        .collect();
    if pts.is_empty() {
        return Err(ModelError::invalid(
            name,
            "GPX",
            "no track points (<trkpt>) found",
        ));
    }
    project_lat_lon(name, "track point", &pts, opt)
}

/// Projects (latitude, longitude, elevation) points onto local metres by a
/// transverse Mercator centred on their mean; also returns its PROJ definition.
fn project_lat_lon(
    name: &str,
    what: &str,
    pts: &[(f64, f64, Option<f64>)],
    opt: &ImportOptions,
) -> Result<(Vec<Vertex>, String), ModelError> {
    if let Some(i) = pts.iter().position(|p| {
        !(p.0.abs() <= 90.0 && p.1.abs() <= 180.0 && p.0.is_finite() && p.1.is_finite())
    }) {
        return Err(ModelError::invalid(
            name,
            format!("{what} {}", i + 1),
            "latitude or longitude out of range",
        ));
    }
    let lat0 = pts.iter().map(|p| p.0).sum::<f64>() / pts.len() as f64;
    let lon0 = pts.iter().map(|p| p.1).sum::<f64>() / pts.len() as f64;
    let proj = tmerc_proj(lat0, lon0);
    let frame = Projector::new(&proj, (0.0, 0.0))?;
    let vertices = pts
        .iter()
        .enumerate()
        .map(|(i, &(lat, lon, ele))| {
            let (x_m, y_m) = frame.to_local(lat, lon).map_err(|e| {
                ModelError::invalid(name, format!("{what} {}", i + 1), e.to_string())
            })?;
            Ok(Vertex {
                x_m,
                y_m,
                elevation_m: ele.unwrap_or(0.0),
                width_m: opt.default_width_m,
            })
        })
        .collect::<Result<_, ModelError>>()?;
    Ok((vertices, proj))
}

/// Reads a CSV of latitude, longitude and (optionally) elevation columns, in
/// file order; a distance column, if any, is not needed (the length is measured
/// on the projected path) and is ignored.
fn from_lat_lon_csv(
    table: &Table,
    opt: &ImportOptions,
) -> Result<(Vec<Vertex>, String), ModelError> {
    let name = table_name(table);
    let (Some(clat), Some(clon)) = (
        table.column_named(&LATITUDE_NAMES),
        table.column_named(&LONGITUDE_NAMES),
    ) else {
        return Err(unknown_layout(table));
    };
    let cele = table.column_named(&ELEVATION_NAMES);
    let headers = table.headers();
    let mut pts = Vec::new();
    for row in table.rows() {
        let lat = row.number(clat, headers[clat])?;
        let lon = row.number(clon, headers[clon])?;
        let ele = cele.map(|c| row.number(c, headers[c])).transpose()?;
        pts.push((lat, lon, ele));
    }
    if pts.is_empty() {
        return Err(ModelError::invalid(name, "rows", "no points found"));
    }
    project_lat_lon(name, "row", &pts, opt)
}

/// The error for a CSV in none of the layouts: the columns found and the ones read.
fn unknown_layout(table: &Table) -> ModelError {
    ModelError::invalid(
        table_name(table),
        "header",
        format!(
            "not a track layout ecolap reads: found columns {}; expected {CSV_LAYOUTS}",
            table
                .headers()
                .iter()
                .map(|h| format!("'{h}'"))
                .collect::<Vec<_>>()
                .join(", ")
        ),
    )
}

fn from_competition_csv(table: &Table, opt: &ImportOptions) -> Result<Vec<Vertex>, ModelError> {
    let expected = COMPETITION_COLUMNS.join(", ");
    let cols: Vec<usize> = COMPETITION_COLUMNS
        .iter()
        .map(|c| table.column(c, &expected))
        .collect::<Result<_, _>>()?;
    let mut out = Vec::new();
    let mut origin = None;
    for row in table.rows() {
        let (e, x, y) = (
            row.number(cols[1], COMPETITION_COLUMNS[1])?,
            row.number(cols[2], "UTMX")?,
            row.number(cols[3], "UTMY")?,
        );
        let (x0, y0) = *origin.get_or_insert((x, y));
        out.push(Vertex {
            x_m: x - x0,
            y_m: y - y0,
            elevation_m: e,
            width_m: opt.default_width_m,
        });
    }
    Ok(out)
}

fn from_centreline_csv(table: &Table, opt: &ImportOptions) -> Result<Vec<Vertex>, ModelError> {
    let (Some(cx), Some(cy)) = (table.optional_column("x_m"), table.optional_column("y_m")) else {
        return Err(unknown_layout(table));
    };
    let (cr, cl) = (
        table.optional_column("w_tr_right_m"),
        table.optional_column("w_tr_left_m"),
    );
    let ce = table.optional_column("elevation_m");
    let mut out = Vec::new();
    for row in table.rows() {
        let width_m = match (cr, cl) {
            (Some(r), Some(l)) => {
                let w = row.number(r, "w_tr_right_m")? + row.number(l, "w_tr_left_m")?;
                if w <= 0.0 {
                    return Err(ModelError::invalid(
                        table_name(table),
                        row.place("w_tr_right_m"),
                        format!("expected a positive total width, found {w}"),
                    ));
                }
                w
            }
            _ => opt.default_width_m,
        };
        out.push(Vertex {
            x_m: row.number(cx, "x_m")?,
            y_m: row.number(cy, "y_m")?,
            elevation_m: ce
                .map(|c| row.number(c, "elevation_m"))
                .transpose()?
                .unwrap_or(0.0),
            width_m,
        });
    }
    Ok(out)
}

fn table_name<'a>(t: &'a Table) -> &'a str {
    t.source_name()
}

/// Detects the format: `.gpx`, or the CSV's header.
pub fn detect(path: &Path, text: &str) -> SourceFormat {
    if path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("gpx"))
        || text.trim_start().starts_with("<?xml")
        || text.contains("<gpx")
    {
        SourceFormat::Gpx
    } else if text
        .lines()
        .find(|l| !l.starts_with('#'))
        .is_some_and(|h| h.contains("UTMX"))
    {
        SourceFormat::CompetitionCsv
    } else if text.lines().find(|l| !l.starts_with('#')).is_some_and(|h| {
        let names: Vec<String> = h.split(',').map(super::input::normal_name).collect();
        let has = |aliases: &[&str]| names.iter().any(|n| aliases.contains(&n.as_str()));
        has(&LATITUDE_NAMES) && has(&LONGITUDE_NAMES)
    }) {
        SourceFormat::LatLonCsv
    } else {
        SourceFormat::CentrelineCsv
    }
}

/// An imported track and what the import found.
#[derive(Debug, Clone)]
pub struct Imported {
    pub track: Track,
    pub format: SourceFormat,
    /// The horizontal path's smoothing, when it was smoothed.
    pub path: Option<PathSmoothing>,
}

/// How the horizontal path was smoothed.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PathSmoothing {
    /// The position noise the residuals estimate, m (one standard deviation).
    pub noise_m: f64,
    /// The smoothing parameter (cross-validated) and the degrees of freedom left.
    pub lambda: f64,
    pub dof: f64,
    /// The raw path's length, m (point to point, jitter included).
    pub raw_length_m: f64,
}

/// Imports a file into a validated track named `name`.
pub fn import(path: &Path, name: &str, opt: &ImportOptions) -> Result<Imported, ModelError> {
    let text = read_text(path)?;
    let source = path.display().to_string();
    let format = detect(path, &text);
    let (raw, proj) = match format {
        SourceFormat::Gpx => {
            let (raw, proj) = from_gpx(&source, &text, opt)?;
            (raw, Some(proj))
        }
        SourceFormat::LatLonCsv => {
            let (raw, proj) = from_lat_lon_csv(&Table::parse(&source, &text)?, opt)?;
            (raw, Some(proj))
        }
        SourceFormat::CompetitionCsv => (
            from_competition_csv(&Table::parse(&source, &text)?, opt)?,
            None,
        ),
        SourceFormat::CentrelineCsv => (
            from_centreline_csv(&Table::parse(&source, &text)?, opt)?,
            None,
        ),
    };
    let (mut track, path) = build(&source, name, raw, opt)?;
    if let Some(proj) = proj {
        // A GPX track keeps its latitudes and longitudes: each resampled point's,
        // through the same projection.
        let xy = track.points.iter().map(|p| (p.x_m, p.y_m));
        track.geo = Some(Georef::new(GPX_CRS, &proj, (0.0, 0.0), xy)?);
        // What is returned is what the file holds (8 decimals of a degree).
        track = Track::from_csv(&source, &track.to_csv())?;
    }
    Ok(Imported {
        track,
        format,
        path,
    })
}

/// Checks, smooths and resamples raw vertices into a track.
pub fn build(
    source: &str,
    name: &str,
    mut raw: Vec<Vertex>,
    opt: &ImportOptions,
) -> Result<(Track, Option<PathSmoothing>), ModelError> {
    check_vertices(source, &mut raw, opt.max_gap_m)?;
    let ends_gap_m = {
        let (a, b) = (raw[0], raw[raw.len() - 1]);
        (a.x_m - b.x_m).hypot(a.y_m - b.y_m)
    };
    let closed = match opt.closure {
        Closure::Closed => true,
        Closure::Open => false,
        // A walk that ends where it started is a loop; a short one is not.
        Closure::Auto => {
            ends_gap_m <= opt.closure_tolerance_m
                && raw_length_m(&raw) > 4.0 * opt.closure_tolerance_m
        }
    };
    let opt = &ImportOptions {
        closure: if closed {
            Closure::Closed
        } else {
            Closure::Open
        },
        ..*opt
    };
    if closed {
        let gap = ends_gap_m;
        if gap > opt.closure_tolerance_m {
            return Err(ModelError::invalid(
                source,
                "ends",
                format!(
                    "--closed, but the last point is {gap:.1} m from the first (tolerance {} m; \
                     --closure-tolerance-m sets it)",
                    opt.closure_tolerance_m
                ),
            ));
        }
        if gap <= 1e-3 {
            raw.pop();
        }
    }
    let path = opt.smooth_path.then(|| smooth_raw(&mut raw, closed));
    if closed {
        raw.push(raw[0]);
    }
    let points = resampled_points(source, &raw, closed, opt)?;
    let xy: Vec<(f64, f64)> = points.iter().map(|p| (p.x_m, p.y_m)).collect();
    if let Some((i, j)) = self_intersection(&xy, closed) {
        return Err(ModelError::invalid(
            source,
            "geometry",
            format!(
                "the centreline crosses or touches itself near {:.0} m and {:.0} m",
                points[i].s_m, points[j].s_m
            ),
        ));
    }
    let track = Track {
        name: name.to_string(),
        closed,
        source: format!("imported from {source}"),
        points,
        geo: None,
    };
    // Round trip through the validated format.
    Ok((Track::from_csv(source, &track.to_csv())?, path))
}

/// Refuses positions no circuit has and gaps in the data; drops repeated points
/// (GPS loggers repeat positions while standing).
fn check_vertices(source: &str, raw: &mut Vec<Vertex>, max_gap_m: f64) -> Result<(), ModelError> {
    // Positions and heights a circuit can have (a number like 1e308 would
    // overflow every difference taken later).
    if let Some((i, v)) = raw.iter().enumerate().find(|(_, v)| {
        ![v.x_m, v.y_m, v.elevation_m, v.width_m]
            .iter()
            .all(|x| x.is_finite() && x.abs() <= MAX_COORDINATE_M)
    }) {
        return Err(ModelError::invalid(
            source,
            format!("point {}", i + 1),
            format!(
                "expected positions, heights and widths within ±{MAX_COORDINATE_M:.0e} m, found \
                 ({}, {}, {}, {})",
                v.x_m, v.y_m, v.elevation_m, v.width_m
            ),
        ));
    }
    // Drop repeated points (GPS loggers repeat positions while standing).
    raw.dedup_by(|b, a| (a.x_m - b.x_m).hypot(a.y_m - b.y_m) < 1e-3);
    if raw.len() < 3 {
        return Err(ModelError::invalid(
            source,
            "points",
            format!("expected at least 3 distinct points, found {}", raw.len()),
        ));
    }
    for (i, w) in raw.windows(2).enumerate() {
        let d = (w[1].x_m - w[0].x_m).hypot(w[1].y_m - w[0].y_m);
        if d > max_gap_m {
            return Err(ModelError::invalid(
                source,
                format!("points {} to {}", i + 1, i + 2),
                format!(
                    "a gap of {d:.1} m (more than {} m): missing data?",
                    max_gap_m
                ),
            ));
        }
    }
    Ok(())
}

/// The centreline resampled every metre, its elevation and curvature smoothed.
fn resampled_points(
    source: &str,
    raw: &[Vertex],
    closed: bool,
    opt: &ImportOptions,
) -> Result<Vec<crate::model::track::TrackPoint>, ModelError> {
    let mut v = resample(raw, 1.0);
    let length: f64 = v
        .windows(2)
        .map(|w| (w[1].x_m - w[0].x_m).hypot(w[1].y_m - w[0].y_m))
        .sum();
    if length < 10.0 {
        return Err(ModelError::invalid(
            source,
            "length",
            format!("the track is only {length:.1} m long"),
        ));
    }
    let spacing = length / (v.len() - 1) as f64;
    let elev: Vec<f64> = v.iter().map(|p| p.elevation_m).collect();
    let elev = smooth(
        &elev,
        (opt.elevation_smoothing_m / spacing).round() as usize,
        closed,
    );
    for (p, e) in v.iter_mut().zip(elev) {
        p.elevation_m = e;
    }
    let points = track_points(
        &v,
        closed,
        (opt.curvature_smoothing_m / spacing).round() as usize,
    );
    Ok(points)
}

/// Point-to-point length of raw vertices, m.
fn raw_length_m(raw: &[Vertex]) -> f64 {
    raw.windows(2)
        .map(|w| (w[1].x_m - w[0].x_m).hypot(w[1].y_m - w[0].y_m))
        .sum()
}

/// Smooths the raw path's horizontal positions in place (a closed path without
/// its repeated end point).
fn smooth_raw(raw: &mut [Vertex], closed: bool) -> PathSmoothing {
    let xy: Vec<(f64, f64)> = raw.iter().map(|v| (v.x_m, v.y_m)).collect();
    let s = smooth_path(&xy, closed);
    for (v, p) in raw.iter_mut().zip(&s.points) {
        (v.x_m, v.y_m) = *p;
    }
    PathSmoothing {
        noise_m: s.noise_m,
        lambda: s.lambda,
        dof: s.dof,
        raw_length_m: path_length(&xy, closed),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn circle_csv(r: f64, n: usize, widths: bool) -> String {
        let mut s = String::from(if widths {
            "x_m,y_m,w_tr_right_m,w_tr_left_m\n"
        } else {
            "x_m,y_m\n"
        });
        for k in 0..n {
            let a = std::f64::consts::TAU * k as f64 / n as f64;
            s.push_str(&format!(
                "{},{}{}\n",
                r * a.cos(),
                r * a.sin(),
                if widths { ",4,5" } else { "" }
            ));
        }
        s
    }

    fn write(name: &str, text: &str) -> std::path::PathBuf {
        let p = std::env::temp_dir().join(format!("ecolap-import-{}-{name}", std::process::id()));
        std::fs::write(&p, text).unwrap();
        p
    }

    #[test]
    fn centreline_circle_imports_closed() {
        let p = write("circle.csv", &circle_csv(100.0, 200, true));
        let Imported {
            track: t,
            format: f,
            ..
        } = import(
            &p,
            "ring",
            &ImportOptions {
                closure: Closure::Closed,
                ..Default::default()
            },
        )
        .unwrap();
        assert_eq!(f, SourceFormat::CentrelineCsv);
        assert!(
            (t.length_m() - std::f64::consts::TAU * 100.0).abs() < 1.0,
            "{}",
            t.length_m()
        );
        assert!(t.points.iter().all(|p| (p.width_m - 9.0).abs() < 1e-9));
        assert!(
            t.points[10..t.points.len() - 10]
                .iter()
                .all(|p| (p.curvature_1pm - 0.01).abs() < 5e-4)
        );
    }

    /// A GPX walk round a 300 m circle with metre-level jitter: the raw polyline
    /// is far too long, the smoothed track within 0.5 % of the circle, and the
    /// noise found is the noise put in.
    #[test]
    fn a_noisy_gpx_loop_keeps_its_length() {
        use rand::SeedableRng;
        use rand_distr::{Distribution, Normal};
        let (lat0, lon0) = (52.96f64, 6.52f64);
        let m_per_deg_lat = 111_250.0;
        let m_per_deg_lon = m_per_deg_lat * lat0.to_radians().cos();
        for (sigma, seed) in [(0.5, 1), (1.0, 2), (2.0, 3)] {
            let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
            let noise = Normal::new(0.0, sigma).unwrap();
            let mut gpx = String::from(
                r#"<?xml version="1.0"?><gpx version="1.1" creator="test" xmlns="http://www.topografix.com/GPX/1/1"><trk><trkseg>"#,
            );
            let n = 380; // about 5 m apart
            for k in 0..n {
                let a = std::f64::consts::TAU * k as f64 / n as f64;
                let (x, y) = (
                    300.0 * a.cos() + noise.sample(&mut rng),
                    300.0 * a.sin() + noise.sample(&mut rng),
                );
                gpx.push_str(&format!(
                    r#"<trkpt lat="{}" lon="{}"><ele>13.0</ele></trkpt>"#,
                    lat0 + y / m_per_deg_lat,
                    lon0 + x / m_per_deg_lon
                ));
            }
            gpx.push_str("</trkseg></trk></gpx>");
            let path = write(&format!("noisy-{seed}.gpx"), &gpx);
            let opt = ImportOptions {
                closure: Closure::Closed,
                ..Default::default()
            };
            let truth = std::f64::consts::TAU * 300.0;
            let got = import(&path, "noisy", &opt).unwrap();
            let err = (got.track.length_m() - truth) / truth;
            assert!(err.abs() < 0.005, "σ {sigma}: {:+.3} %", 100.0 * err);
            let p = got.path.expect("smoothed");
            assert!(
                (0.6 * sigma..1.5 * sigma).contains(&p.noise_m),
                "σ {sigma}: {p:?}"
            );
            let raw = import(
                &path,
                "raw",
                &ImportOptions {
                    smooth_path: false,
                    ..opt
                },
            )
            .unwrap();
            assert!(raw.path.is_none());
            assert!(
                raw.track.length_m() > got.track.length_m(),
                "jitter lengthens the raw path"
            );
        }
    }

    #[test]
    fn competition_csv_and_gpx_are_read() {
        let mut csv = format!(
            "{}\n",
            [
                "Distance from Lap Line (m)",
                "Elevation (m)",
                "UTMX",
                "UTMY",
                "LongX",
                "LatY"
            ]
            .join(",")
        );
        for k in 0..=100 {
            csv.push_str(&format!(
                "{},{},{},{},0,0\n",
                k * 5,
                12.0 + 0.01 * k as f64,
                231_000.0 + 5.0 * k as f64,
                553_000.0
            ));
        }
        let Imported {
            track: t,
            format: f,
            ..
        } = import(
            &write("comp.csv", &csv),
            "straight",
            &ImportOptions::default(),
        )
        .unwrap();
        assert_eq!(f, SourceFormat::CompetitionCsv);
        assert!((t.length_m() - 500.0).abs() < 0.01);
        assert!((t.points[250].grade - 0.002).abs() < 1e-4);
        // A GPX walk north along a meridian: 0.001° of latitude ≈ 111.2 m at 53°N.
        let mut gpx = String::from(
            r#"<?xml version="1.0"?><gpx version="1.1" creator="test" xmlns="http://www.topografix.com/GPX/1/1"><trk><trkseg>"#,
        );
        for k in 0..=50 {
            gpx.push_str(&format!(
                r#"<trkpt lat="{}" lon="6.52"><ele>13.0</ele></trkpt>"#,
                52.96 + 0.0001 * k as f64
            ));
        }
        gpx.push_str("</trkseg></trk></gpx>");
        let Imported {
            track: t,
            format: f,
            ..
        } = import(&write("walk.gpx", &gpx), "walk", &ImportOptions::default()).unwrap();
        assert_eq!(f, SourceFormat::Gpx);
        assert!((t.length_m() - 556.2).abs() < 1.0, "{}", t.length_m());
        // It keeps its latitudes and longitudes: the ends of the walk, and the
        // file written keeps them too.
        assert!(t.geo.as_ref().is_some_and(|g| g.crs == GPX_CRS));
        let (lat0, lon0) = t.lat_lon_at(0.0).unwrap();
        let (lat1, lon1) = t.lat_lon_at(t.length_m()).unwrap();
        assert!(
            (lat0 - 52.96).abs() < 2e-6 && (lon0 - 6.52).abs() < 2e-6,
            "{lat0} {lon0}"
        );
        assert!(
            (lat1 - 52.965).abs() < 2e-6 && (lon1 - 6.52).abs() < 2e-6,
            "{lat1} {lon1}"
        );
        assert!(Track::from_csv("walk", &t.to_csv()).unwrap() == t);
        // The competition CSV names no UTM zone: no geographic reference.
        assert!(
            import(&write("comp.csv", &csv), "s", &ImportOptions::default())
                .unwrap()
                .track
                .geo
                .is_none()
        );
    }

    #[test]
    fn bad_tracks_are_refused_with_reasons() {
        let open = write("open.csv", "x_m,y_m\n0,0\n40,0\n80,0\n80,40\n80,80\n");
        let e = import(
            &open,
            "x",
            &ImportOptions {
                closure: Closure::Closed,
                ..Default::default()
            },
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("from the first"), "{e}");
        let gap = write("gap.csv", "x_m,y_m\n0,0\n10,0\n200,0\n");
        assert!(
            import(&gap, "x", &ImportOptions::default())
                .unwrap_err()
                .to_string()
                .contains("gap of 190.0 m")
        );
        let cross = write("cross.csv", "x_m,y_m\n0,0\n30,30\n30,0\n0,30\n");
        assert!(
            import(&cross, "x", &ImportOptions::default())
                .unwrap_err()
                .to_string()
                .contains("crosses or touches itself")
        );
        let nan = write("nan.csv", "x_m,y_m\n0,0\nNaN,3\n");
        assert!(
            import(&nan, "x", &ImportOptions::default())
                .unwrap_err()
                .to_string()
                .contains("line 3")
        );
        let bad_gpx = write("bad.gpx", "<gpx><trk>");
        assert!(import(&bad_gpx, "x", &ImportOptions::default()).is_err());
    }
}
