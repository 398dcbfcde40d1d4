//! The track file format: CSV with `# key: value` metadata lines (`name`, `closed`,
//! `source`) and the columns [`TRACK_COLUMNS`], 1 m or finer spacing, checked on read.

use std::path::Path;

use super::input::{Table, read_text};
use crate::model::ModelError;
use crate::model::track::{MAX_SPACING_M, MIN_POINTS, Track, TrackPoint};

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

impl Track {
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
