//! The track file format: CSV with `# key: value` metadata lines (`name`, `closed`,
//! `source`) and the columns [`TRACK_COLUMNS`], 1 m or finer spacing, checked on read.
//! A geo-referenced track adds the lines `crs` (a name), `proj` (its PROJ
//! definition) and `origin_m` (the easting and northing of x = y = 0), and the
//! columns [`GEO_COLUMNS`]; every 100th sample's latitude and longitude is checked
//! against the projection of its x and y on read.

use std::path::Path;

use super::input::{Table, read_text};
use crate::model::ModelError;
use crate::model::geo::Georef;
use crate::model::track::{MAX_SPACING_M, MIN_POINTS, Track, TrackPoint};

/// The extra columns of a geo-referenced track, after [`TRACK_COLUMNS`].
pub const GEO_COLUMNS: [&str; 2] = ["latitude_deg", "longitude_deg"];

/// How far a sample's stored latitude/longitude may lie from its projected x/y, m
/// (the files keep 8 decimals of a degree, about 1 mm).
const GEO_CHECK_TOLERANCE_M: f64 = 0.05;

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
        let meta = TrackMeta::parse(source_name, text)?;
        let table = Table::parse(source_name, text)?;
        let mut cols = [0usize; 8];
        for (k, wanted) in TRACK_COLUMNS.iter().enumerate() {
            cols[k] = table.column(wanted, &TRACK_COLUMNS.join(", "))?;
        }
        let geo_cols = table.optional_pair(GEO_COLUMNS[0], GEO_COLUMNS[1])?;
        let (points, lat_lon_deg) = read_points(source_name, &table, cols, geo_cols)?;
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
        let closed = meta.closed.ok_or_else(|| {
            ModelError::invalid(
                source_name,
                "metadata",
                "missing '# closed: true|false' line",
            )
        })?;
        if closed {
            check_ends_meet(source_name, &points)?;
        }
        let geo = match (geo_cols, meta.crs, meta.proj, meta.origin_m) {
            (None, None, None, None) => None,
            (Some(_), Some(crs), Some(proj), Some(origin)) => {
                let georef = Georef {
                    crs,
                    proj,
                    origin_east_m: origin.0,
                    origin_north_m: origin.1,
                    lat_lon_deg,
                };
                check_geo(source_name, &points, &georef)?;
                Some(georef)
            }
            _ => {
                return Err(ModelError::invalid(
                    source_name,
                    "metadata",
                    "a geo-referenced track needs the lines '# crs:', '# proj:' and \
                     '# origin_m:' and the columns latitude_deg, longitude_deg together",
                ));
            }
        };
        Ok(Self {
            name: meta.name.unwrap_or_else(|| source_name.to_string()),
            closed,
            source: meta.source,
            points,
            geo,
        })
    }

    /// Writes the track in the validated format.
    pub fn to_csv(&self) -> String {
        let mut out = format!(
            "# ecolap track v1\n# name: {}\n# closed: {}\n# source: {}\n",
            self.name, self.closed, self.source,
        );
        let mut header = TRACK_COLUMNS.join(",");
        if let Some(g) = &self.geo {
            out.push_str(&format!(
                "# crs: {}\n# proj: {}\n# origin_m: {} {}\n",
                g.crs, g.proj, g.origin_east_m, g.origin_north_m
            ));
            header = format!("{header},{}", GEO_COLUMNS.join(","));
        }
        out.push_str(&header);
        out.push('\n');
        for (k, p) in self.points.iter().enumerate() {
            out.push_str(&format!(
                "{:.3},{:.4},{:.4},{:.4},{:.6},{:.6},{:.6},{:.3}",
                p.s_m,
                p.x_m,
                p.y_m,
                p.elevation_m,
                p.heading_rad,
                p.curvature_1pm,
                p.grade,
                p.width_m
            ));
            if let Some((lat, lon)) = self.geo.as_ref().map(|g| g.lat_lon_deg[k]) {
                out.push_str(&format!(",{lat:.8},{lon:.8}"));
            }
            out.push('\n');
        }
        out
    }
}

/// The `# key: value` lines of a track file.
#[derive(Default)]
struct TrackMeta {
    name: Option<String>,
    closed: Option<bool>,
    source: String,
    crs: Option<String>,
    proj: Option<String>,
    /// The easting and northing of x = y = 0, m.
    origin_m: Option<(f64, f64)>,
}

impl TrackMeta {
    /// Reads the metadata lines; an unknown key is ignored, a bad value refused.
    fn parse(source_name: &str, text: &str) -> Result<Self, ModelError> {
        let mut meta = Self::default();
        for (k, line) in text.lines().enumerate() {
            let Some((key, value)) = line.strip_prefix('#').and_then(|m| m.split_once(':')) else {
                continue;
            };
            let value = value.trim();
            let bad =
                |what: String| ModelError::invalid(source_name, format!("line {}", k + 1), what);
            match key.trim() {
                "name" => meta.name = Some(value.to_string()),
                "closed" => {
                    meta.closed = Some(match value {
                        "true" => true,
                        "false" => false,
                        other => {
                            return Err(bad(format!(
                                "'closed' must be true or false, found '{other}'"
                            )));
                        }
                    })
                }
                "source" => meta.source = value.to_string(),
                "crs" => meta.crs = Some(value.to_string()),
                "proj" => meta.proj = Some(value.to_string()),
                "origin_m" => {
                    let v: Vec<Option<f64>> = value
                        .split_whitespace()
                        .map(|t| t.parse().ok().filter(|x: &f64| x.is_finite()))
                        .collect();
                    meta.origin_m = match v[..] {
                        [Some(e), Some(n)] => Some((e, n)),
                        _ => {
                            return Err(bad(format!(
                                "'origin_m' must be two numbers (easting northing), found '{value}'"
                            )));
                        }
                    };
                }
                _ => {}
            }
        }
        Ok(meta)
    }
}

/// A track table's samples and, where it has them, their latitude and longitude (degrees).
type TrackRows = (Vec<TrackPoint>, Vec<(f64, f64)>);

/// The samples of a track table (and their latitude/longitude where the table has
/// them), each checked: distance from 0, increasing, at most 1 m apart; positive width.
fn read_points(
    source_name: &str,
    table: &Table,
    cols: [usize; 8],
    geo_cols: Option<(usize, usize)>,
) -> Result<TrackRows, ModelError> {
    let mut lat_lon_deg = Vec::new();
    let mut points: Vec<TrackPoint> = Vec::new();
    for row in table.rows() {
        if let Some((a, b)) = geo_cols {
            let lat = row.number(a, GEO_COLUMNS[0])?;
            let lon = row.number(b, GEO_COLUMNS[1])?;
            if lat.abs() > 90.0 || lon.abs() > 180.0 {
                return Err(ModelError::invalid(
                    source_name,
                    row.place(GEO_COLUMNS[0]),
                    format!("({lat}, {lon}) is not a latitude/longitude in degrees"),
                ));
            }
            lat_lon_deg.push((lat, lon));
        }
        let mut v = [0.0; 8];
        for k in 0..8 {
            v[k] = row.number(cols[k], TRACK_COLUMNS[k])?;
        }
        let spacing = match points.last() {
            Some(prev) if v[0] <= prev.s_m => Some(format!(
                "distance must increase, found {} after {}",
                v[0], prev.s_m
            )),
            Some(prev) if v[0] - prev.s_m > MAX_SPACING_M => Some(format!(
                "samples must be at most 1 m apart, found a gap of {:.3} m (resample with `ecolap track import`)",
                v[0] - prev.s_m
            )),
            None if v[0] != 0.0 => Some(format!(
                "the first sample must be at s_m = 0, found {}",
                v[0]
            )),
            _ => None,
        };
        if let Some(what) = spacing {
            return Err(ModelError::invalid(source_name, row.place("s_m"), what));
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
    Ok((points, lat_lon_deg))
}

/// A closed track must end where it starts (within 1 m).
fn check_ends_meet(source_name: &str, points: &[TrackPoint]) -> Result<(), ModelError> {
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
    Ok(())
}

/// Checks the projection and every 100th sample's (and the last) latitude and
/// longitude against its x and y.
fn check_geo(source_name: &str, points: &[TrackPoint], geo: &Georef) -> Result<(), ModelError> {
    let p = geo
        .projector()
        .map_err(|e| ModelError::invalid(source_name, "metadata 'proj'", e.to_string()))?;
    let last = points.len() - 1;
    for k in (0..points.len()).step_by(100).chain([last]) {
        let (lat, lon) = geo.lat_lon_deg[k];
        let (x, y) = p
            .to_local(lat, lon)
            .map_err(|e| ModelError::invalid(source_name, format!("sample {k}"), e.to_string()))?;
        let off_m = (x - points[k].x_m).hypot(y - points[k].y_m);
        if off_m > GEO_CHECK_TOLERANCE_M {
            return Err(ModelError::invalid(
                source_name,
                format!("sample {k} (s = {:.1} m)", points[k].s_m),
                format!(
                    "its latitude/longitude project {off_m:.2} m from its x/y in {}: \
                     the columns and the '# proj:' line disagree",
                    geo.crs
                ),
            ));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The built-in tracks carry RD New and every sample's latitude/longitude; the
    /// start line is where the source puts it (lon/lat 6.5241084, 52.9623164, to
    /// RD New's metre); the file round-trips; and a latitude that disagrees with
    /// its x/y is refused by the sample it is in.
    #[test]
    fn built_in_tracks_are_geo_referenced() {
        for name in Track::builtin_names() {
            let t = Track::builtin(name).unwrap().unwrap();
            let g = t.geo.as_ref().expect("geo-referenced");
            assert_eq!(g.crs, "EPSG:28992");
            assert_eq!(g.lat_lon_deg.len(), t.points.len());
            let (lat, lon) = t.lat_lon_at(0.0).unwrap();
            let off_m = ((lat - 52.962_316_4) * 111_250.0)
                .hypot((lon - 6.524_108_4) * 111_250.0 * lat.to_radians().cos());
            assert!(off_m < 1.0, "{name}: start line {off_m:.2} m off");
            assert!(
                Track::from_csv(name, &t.to_csv()).unwrap() == t,
                "{name} round trip"
            );
        }
        let text = Track::builtin("assen_eco").unwrap().unwrap().to_csv();
        let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
        let header = lines.iter().position(|l| l.starts_with("s_m")).unwrap();
        let row = &mut lines[header + 1 + 200];
        let mut f: Vec<String> = row.split(',').map(str::to_string).collect();
        f[8] = format!("{:.8}", f[8].parse::<f64>().unwrap() + 1e-4);
        *row = f.join(",");
        let e = Track::from_csv("edited.csv", &lines.join("\n"))
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("edited.csv") && e.contains("sample 200") && e.contains("disagree"),
            "{e}"
        );
        let no_proj: String = text
            .lines()
            .filter(|l| !l.starts_with("# proj:"))
            .collect::<Vec<_>>()
            .join("\n");
        let e = Track::from_csv("edited.csv", &no_proj)
            .unwrap_err()
            .to_string();
        assert!(e.contains("'# proj:'"), "{e}");
    }
}
