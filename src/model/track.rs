//! Tracks: the one validated file format (CSV with `# key: value` metadata lines)
//! and the built-in tracks embedded in the binary. Tracks are data, not code: the
//! files in tracks/ are made by `examples/build_tracks.rs` from ../shared/data.

use std::path::Path;

use serde::Serialize;

use super::error::ModelError;
use super::input::{Table, read_text};

/// The columns of a track file, in order.
pub const TRACK_COLUMNS: [&str; 8] = [
    "s_m",
    "x_m",
    "y_m",
    "elevation_m",
    "heading_rad",
    "curvature_1pm",
    "grade",
    "width_m",
];

/// Largest allowed spacing between samples, m.
pub const MAX_SPACING_M: f64 = 1.0 + 1e-6;

/// Fewest samples a track may have.
pub const MIN_POINTS: usize = 10;

/// Built-in tracks: (name, file text).
const BUILTIN: [(&str, &str); 2] = [
    ("assen_eco", include_str!("../../tracks/assen_eco.csv")),
    ("assen_gp", include_str!("../../tracks/assen_gp.csv")),
];

/// The default track: the reconstructed Eco-Marathon lap at Assen.
pub const DEFAULT_TRACK: &str = "assen_eco";

/// One sample of the centreline.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct TrackPoint {
    /// Distance from the start line along the centreline, m.
    pub s_m: f64,
    /// East, m (local frame).
    pub x_m: f64,
    /// North, m (local frame).
    pub y_m: f64,
    /// Elevation, m.
    pub elevation_m: f64,
    /// Direction of travel, rad, counter-clockwise from east.
    pub heading_rad: f64,
    /// Signed curvature, 1/m, positive = left turn.
    pub curvature_1pm: f64,
    /// dh/ds, dimensionless.
    pub grade: f64,
    /// Road width, m.
    pub width_m: f64,
}

/// A validated track.
#[derive(Debug, Clone, PartialEq)]
pub struct Track {
    pub name: String,
    /// Closed loop: the last sample repeats the first at s = length.
    pub closed: bool,
    /// Free-text provenance from the file's metadata.
    pub source: String,
    pub points: Vec<TrackPoint>,
}

impl Track {
    /// Names of the built-in tracks.
    pub fn builtin_names() -> Vec<&'static str> {
        BUILTIN.iter().map(|(n, _)| *n).collect()
    }

    /// A built-in track by name (`None` if unknown).
    pub fn builtin(name: &str) -> Option<Result<Self, ModelError>> {
        BUILTIN
            .iter()
            .find(|(n, _)| *n == name)
            .map(|(n, text)| Self::from_csv(&format!("built-in track '{n}'"), text))
    }

    /// The default track.
    pub fn default_track() -> Self {
        match Self::builtin(DEFAULT_TRACK) {
            Some(Ok(t)) => t,
            // The embedded file is checked by the test suite; reaching this is a build defect.
            _ => panic!("embedded default track is invalid"),
        }
    }

    /// A built-in name or a path to a track CSV.
    pub fn load(name_or_path: &str) -> Result<Self, ModelError> {
        if let Some(t) = Self::builtin(name_or_path) {
            return t;
        }
        let path = Path::new(name_or_path);
        if path.exists() {
            let text = read_text(path)?;
            return Self::from_csv(&path.display().to_string(), &text);
        }
        Err(ModelError::UnknownTrack {
            name: name_or_path.to_string(),
            known: Self::builtin_names().join(", "),
        })
    }

    /// Parses and validates a track file.
    pub fn from_csv(source_name: &str, text: &str) -> Result<Self, ModelError> {
        let mut name = None;
        let mut closed = None;
        let mut source = String::new();
        for (k, line) in text.lines().enumerate() {
            let Some(meta) = line.strip_prefix('#') else {
                continue;
            };
            let Some((key, value)) = meta.split_once(':') else {
                continue;
            };
            let value = value.trim();
            match key.trim() {
                "name" => name = Some(value.to_string()),
                "closed" => {
                    closed = Some(match value {
                        "true" => true,
                        "false" => false,
                        other => {
                            return Err(ModelError::invalid(
                                source_name,
                                format!("line {}", k + 1),
                                format!("'closed' must be true or false, found '{other}'"),
                            ));
                        }
                    })
                }
                "source" => source = value.to_string(),
                _ => {}
            }
        }
        let table = Table::parse(source_name, text)?;
        let mut cols = [0usize; 8];
        for (k, wanted) in TRACK_COLUMNS.iter().enumerate() {
            cols[k] = table.column(wanted, &TRACK_COLUMNS.join(", "))?;
        }
        let mut points = Vec::new();
        for row in table.rows() {
            let mut v = [0.0; 8];
            for k in 0..8 {
                v[k] = row.number(cols[k], TRACK_COLUMNS[k])?;
            }
            if let Some(prev) = points.last().map(|p: &TrackPoint| p.s_m) {
                if v[0] <= prev {
                    return Err(ModelError::invalid(
                        source_name,
                        row.place("s_m"),
                        format!("distance must increase, found {} after {prev}", v[0]),
                    ));
                }
                if v[0] - prev > MAX_SPACING_M {
                    return Err(ModelError::invalid(
                        source_name,
                        row.place("s_m"),
                        format!(
                            "samples must be at most 1 m apart, found a gap of {:.3} m (resample with `ecolap track import`)",
                            v[0] - prev
                        ),
                    ));
                }
            } else if v[0] != 0.0 {
                return Err(ModelError::invalid(
                    source_name,
                    row.place("s_m"),
                    format!("the first sample must be at s_m = 0, found {}", v[0]),
                ));
            }
            if v[7] <= 0.0 {
                return Err(ModelError::invalid(
                    source_name,
                    row.place("width_m"),
                    format!("expected a positive width, found {}", v[7]),
                ));
            }
            points.push(TrackPoint {
                s_m: v[0],
                x_m: v[1],
                y_m: v[2],
                elevation_m: v[3],
                heading_rad: v[4],
                curvature_1pm: v[5],
                grade: v[6],
                width_m: v[7],
            });
        }
        if points.len() < MIN_POINTS {
            return Err(ModelError::invalid(
                source_name,
                "rows",
                format!(
                    "expected at least {MIN_POINTS} samples, found {}",
                    points.len()
                ),
            ));
        }
        let closed = closed.ok_or_else(|| {
            ModelError::invalid(
                source_name,
                "metadata",
                "missing '# closed: true|false' line",
            )
        })?;
        if closed {
            let (a, b) = (points[0], points[points.len() - 1]);
            let gap_m = (a.x_m - b.x_m).hypot(a.y_m - b.y_m);
            if gap_m > 1.0 {
                return Err(ModelError::invalid(
                    source_name,
                    "last row",
                    format!(
                        "a closed track must end where it starts (last sample repeats the first); the ends are {gap_m:.2} m apart"
                    ),
                ));
            }
        }
        Ok(Self {
            name: name.unwrap_or_else(|| source_name.to_string()),
            closed,
            source,
            points,
        })
    }

    /// Length along the centreline, m.
    pub fn length_m(&self) -> f64 {
        self.points[self.points.len() - 1].s_m
    }

    /// Lowest and highest elevation, m.
    pub fn elevation_range_m(&self) -> (f64, f64) {
        self.points
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| {
                (lo.min(p.elevation_m), hi.max(p.elevation_m))
            })
    }

    /// The centreline sample interpolated at distance `s_m` (wrapped on closed tracks,
    /// clamped on open ones).
    pub fn sample_at(&self, s_m: f64) -> TrackPoint {
        let len = self.length_m();
        let s = if self.closed {
            s_m.rem_euclid(len)
        } else {
            s_m.clamp(0.0, len)
        };
        let i = self
            .points
            .partition_point(|p| p.s_m <= s)
            .clamp(1, self.points.len() - 1);
        let (a, b) = (self.points[i - 1], self.points[i]);
        let f = ((s - a.s_m) / (b.s_m - a.s_m)).clamp(0.0, 1.0);
        let lerp = |x: f64, y: f64| x + (y - x) * f;
        let mut dh = b.heading_rad - a.heading_rad;
        dh = (dh + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU) - std::f64::consts::PI;
        TrackPoint {
            s_m: s,
            x_m: lerp(a.x_m, b.x_m),
            y_m: lerp(a.y_m, b.y_m),
            elevation_m: lerp(a.elevation_m, b.elevation_m),
            heading_rad: a.heading_rad + dh * f,
            curvature_1pm: lerp(a.curvature_1pm, b.curvature_1pm),
            grade: lerp(a.grade, b.grade),
            width_m: lerp(a.width_m, b.width_m),
        }
    }

    /// Writes the track in the validated format.
    pub fn to_csv(&self) -> String {
        let mut out = format!(
            "# ecolap track v1\n# name: {}\n# closed: {}\n# source: {}\n{}\n",
            self.name,
            self.closed,
            self.source,
            TRACK_COLUMNS.join(",")
        );
        for p in &self.points {
            out.push_str(&format!(
                "{:.3},{:.4},{:.4},{:.4},{:.6},{:.6},{:.6},{:.3}\n",
                p.s_m,
                p.x_m,
                p.y_m,
                p.elevation_m,
                p.heading_rad,
                p.curvature_1pm,
                p.grade,
                p.width_m
            ));
        }
        out
    }
}
