//! Logged laps: a logger's CSV, with a header naming its columns. Read (any order,
//! other columns ignored):
//!
//! - `time_s` (required, strictly increasing, no gap over [`MAX_GAP_S`]);
//! - speed: `speed_kmh` or `speed_mps` (required);
//! - position: `distance_m` (along the race from the start line) and/or
//!   `latitude_deg` with `longitude_deg` (at least one of the two);
//! - electric power: the cumulative `energy_j` (used when present), or `power_w`,
//!   or `voltage_v` and `current_a` (integrated by the trapezoid rule); positive
//!   is drawn from the battery.
//!
//! ```text
//! time_s,speed_kmh,distance_m,power_w
//! 0.0,0.0,0.0,0.0
//! 1.0,4.1,0.6,2110.4
//! ```
//! Every refusal names the file, the line and column, and what was expected.

use std::path::Path;

use serde::Serialize;

use super::input::{Row, Table, read_text};
use crate::model::ModelError;

/// The longest gap between two samples, s: more is missing data.
pub const MAX_GAP_S: f64 = 5.0;

/// One logged sample.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct LogSample {
    /// The file's line it was read from.
    pub line: u64,
    pub t_s: f64,
    pub speed_mps: f64,
    pub distance_m: Option<f64>,
    pub lat_lon_deg: Option<(f64, f64)>,
    /// Electric power drawn, W (negative: recovered); from `power_w` or voltage ×
    /// current, or from the cumulative energy's slope.
    pub power_w: Option<f64>,
    /// Cumulative electric energy, J (when logged).
    pub energy_j: Option<f64>,
}

/// Where a log's electric power comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum PowerColumn {
    Power,
    VoltageCurrent,
    Energy,
}

/// A logged run: its samples in time order.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Log {
    pub source: String,
    pub samples: Vec<LogSample>,
    pub power: PowerColumn,
}

impl Log {
    /// Reads a log file.
    pub fn load(path: &Path) -> Result<Self, ModelError> {
        let text = read_text(path)?;
        Self::parse(&path.display().to_string(), &text)
    }

    /// Parses a log's text; `source` names it in messages.
    pub fn parse(source: &str, text: &str) -> Result<Self, ModelError> {
        Self::parse_table(source, &Table::parse(source, text)?)
    }

    /// Reads a log file whose columns `map` names (a logger that writes no
    /// header; a header line, if there is one, is skipped).
    pub fn load_mapped(path: &Path, map: &ColumnMap) -> Result<Self, ModelError> {
        let text = read_text(path)?;
        Self::parse_mapped(&path.display().to_string(), &text, map)
    }

    /// Parses a log's text with the columns `map` names.
    pub fn parse_mapped(source: &str, text: &str, map: &ColumnMap) -> Result<Self, ModelError> {
        let headers = map.headers();
        let headers: Vec<&str> = headers.iter().map(String::as_str).collect();
        // A first record whose time is not a time is a header line.
        let first = Table::parse_headerless(source, &headers, text, false)?;
        let time_col = map.column_of("time_s").unwrap_or(0);
        let skip = first
            .rows()
            .next()
            .is_some_and(|r| r.time(time_col, "time_s").is_err());
        Self::parse_table(
            source,
            &Table::parse_headerless(source, &headers, text, skip)?,
        )
    }

    fn parse_table(source: &str, table: &Table) -> Result<Self, ModelError> {
        let cols = Columns::find(source, table)?;
        let mut samples: Vec<LogSample> = Vec::new();
        let mut last_line = 0;
        for row in table.rows() {
            let sample = cols.sample(source, &row)?;
            if let Some(prev) = samples.last() {
                check_step(source, &row, prev.t_s, sample.t_s, last_line)?;
            }
            samples.push(sample);
            last_line = row.line;
        }
        if samples.len() < 2 {
            return Err(ModelError::invalid(
                source,
                "rows",
                format!("expected at least 2 samples, found {}", samples.len()),
            ));
        }
        from_first_sample(&mut samples);
        one_per_fix(&mut samples);
        Ok(Self {
            source: source.to_string(),
            samples,
            power: cols.power,
        })
    }

    /// The electric energy drawn from sample 0 to each sample, J: the cumulative
    /// column as logged (from its first value), or the power integrated by the
    /// trapezoid rule.
    pub fn cumulative_energy_j(&self) -> Vec<f64> {
        let s = &self.samples;
        if self.power == PowerColumn::Energy {
            let e0 = s[0].energy_j.unwrap_or(0.0);
            return s.iter().map(|p| p.energy_j.unwrap_or(e0) - e0).collect();
        }
        let mut out = Vec::with_capacity(s.len());
        let mut e = 0.0;
        out.push(0.0);
        for w in s.windows(2) {
            let (a, b) = (w[0].power_w.unwrap_or(0.0), w[1].power_w.unwrap_or(0.0));
            e += 0.5 * (a + b) * (w[1].t_s - w[0].t_s);
            out.push(e);
        }
        out
    }
}

/// Times this large are dates (seconds since 1970, or ISO-8601 read as such), s:
/// they are counted from the first sample.
const DATE_S: f64 = 1e8;

/// Dates (ISO-8601 or seconds since 1970) counted from the first sample.
fn from_first_sample(samples: &mut [LogSample]) {
    let t0 = samples[0].t_s;
    if t0 > DATE_S {
        samples.iter_mut().for_each(|p| p.t_s -= t0);
    }
}

/// A logger that samples faster than its GPS repeats the last fix (10 Hz samples,
/// a 1 Hz fix): a position equal to the one before is the same fix, kept once.
fn one_per_fix(samples: &mut [LogSample]) {
    let mut last = None;
    for p in samples.iter_mut() {
        match p.lat_lon_deg {
            Some(fix) if last == Some(fix) => p.lat_lon_deg = None,
            Some(fix) => last = Some(fix),
            None => {}
        }
    }
}

/// The quantities a column map may name, with the column name they stand for.
const MAP_NAMES: [(&str, &str); 15] = [
    ("time", "time_s"),
    ("time_s", "time_s"),
    ("speed_kmh", "speed_kmh"),
    ("speed_mps", "speed_mps"),
    ("distance_m", "distance_m"),
    ("lat", "latitude_deg"),
    ("latitude_deg", "latitude_deg"),
    ("lon", "longitude_deg"),
    ("longitude_deg", "longitude_deg"),
    ("power_w", "power_w"),
    ("voltage_v", "voltage_v"),
    ("current_a", "current_a"),
    ("energy_j", "energy_j"),
    ("throttle_pct", "throttle_pct"),
    ("ignore", ""),
];

/// Which column (1-based) of a logger's file holds what, for loggers that write
/// no header: `time=1,lat=2,lon=3,speed_kmh=4,throttle_pct=5,power_w=6`.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct ColumnMap {
    /// (column name as in a header, 1-based column).
    pub columns: Vec<(String, usize)>,
}

impl ColumnMap {
    /// Reads `quantity=column,…`; refuses an unknown quantity, a column that is
    /// not a number from 1, and a quantity or column given twice.
    pub fn parse(spec: &str) -> Result<Self, ModelError> {
        let bad = |m: String| ModelError::parameter("columns", m);
        let known = || {
            MAP_NAMES
                .iter()
                .map(|(n, _)| *n)
                .collect::<Vec<_>>()
                .join(", ")
        };
        let mut columns: Vec<(String, usize)> = Vec::new();
        for item in spec.split(',').map(str::trim).filter(|i| !i.is_empty()) {
            let (name, col) = item
                .split_once('=')
                .ok_or_else(|| bad(format!("expected quantity=column, found '{item}'")))?;
            let (name, col) = (name.trim(), col.trim());
            let header = MAP_NAMES
                .iter()
                .find(|(n, _)| *n == name)
                .map(|(_, h)| *h)
                .ok_or_else(|| {
                    bad(format!(
                        "unknown quantity '{name}' (expected one of {})",
                        known()
                    ))
                })?;
            let col: usize = col.parse().ok().filter(|&c| c >= 1).ok_or_else(|| {
                bad(format!(
                    "{name}: expected a column number from 1, found '{col}'"
                ))
            })?;
            if columns.iter().any(|(_, c)| *c == col) {
                return Err(bad(format!("column {col} is given twice")));
            }
            if !header.is_empty() && columns.iter().any(|(h, _)| h == header) {
                return Err(bad(format!("{name} is given twice")));
            }
            if !header.is_empty() {
                columns.push((header.to_string(), col));
            }
        }
        if columns.is_empty() {
            return Err(bad("expected at least one quantity=column".into()));
        }
        Ok(Self { columns })
    }

    /// The map as `quantity=column,…`, as [`ColumnMap::parse`] reads it back.
    pub fn spec(&self) -> String {
        self.columns
            .iter()
            .map(|(h, c)| format!("{h}={c}"))
            .collect::<Vec<_>>()
            .join(",")
    }

    /// The header the map stands for: a name per column, `_` for the others.
    pub fn headers(&self) -> Vec<String> {
        let width = self.columns.iter().map(|(_, c)| *c).max().unwrap_or(0);
        (1..=width)
            .map(|c| {
                self.columns
                    .iter()
                    .find(|(_, k)| *k == c)
                    .map_or_else(|| format!("_{c}"), |(h, _)| h.clone())
            })
            .collect()
    }

    /// The 0-based index of a column name.
    fn column_of(&self, header: &str) -> Option<usize> {
        self.columns
            .iter()
            .find(|(h, _)| h == header)
            .map(|(_, c)| c - 1)
    }
}

/// A log read line by line as it arrives (a growing file, a stream of messages):
/// the header first, then one sample per line. A bad line is refused on its own
/// (the reader goes on with the next); time must still go forwards, but a gap is
/// not an error (a dropped connection).
pub struct LogLineReader {
    source: String,
    header: String,
    cols: Columns,
    line_no: u64,
    last_t_s: Option<f64>,
    /// The first sample's date, where times are dates (they count from it).
    t0: Option<f64>,
    last_fix: Option<(f64, f64)>,
    /// With a column map: the first line may be a header to skip.
    may_be_header: bool,
}

impl LogLineReader {
    /// A reader for the columns `header` names (line 1 of the stream).
    pub fn new(source: &str, header: &str) -> Result<Self, ModelError> {
        let table = Table::parse(source, header)?;
        let cols = Columns::find(source, &table)?;
        Ok(Self {
            source: source.to_string(),
            header: header.trim_end().to_string(),
            cols,
            line_no: 1,
            last_t_s: None,
            t0: None,
            last_fix: None,
            may_be_header: false,
        })
    }

    /// A reader for a logger that writes no header: `map` names its columns (a
    /// header line, if one comes first, is skipped).
    pub fn mapped(source: &str, map: &ColumnMap) -> Result<Self, ModelError> {
        let mut r = Self::new(source, &map.headers().join(","))?;
        r.line_no = 0;
        r.may_be_header = true;
        Ok(r)
    }

    /// Where the electric power comes from.
    pub fn power(&self) -> PowerColumn {
        self.cols.power
    }

    /// The next line's sample; `Ok(None)` for a blank or comment line.
    pub fn read(&mut self, line: &str) -> Result<Option<LogSample>, ModelError> {
        self.line_no += 1;
        let text = line.trim_end();
        if text.trim().is_empty() || text.trim_start().starts_with('#') {
            return Ok(None);
        }
        let table = Table::parse_line(&self.source, &self.header, text, self.line_no)?;
        let Some(row) = table.rows().next() else {
            return Ok(None);
        };
        if std::mem::take(&mut self.may_be_header) && row.time(self.cols.time, "time_s").is_err() {
            return Ok(None);
        }
        let mut sample = self.cols.sample(&self.source, &row)?;
        if sample.t_s > DATE_S {
            sample.t_s -= *self.t0.get_or_insert(sample.t_s);
        }
        match sample.lat_lon_deg {
            Some(fix) if self.last_fix == Some(fix) => sample.lat_lon_deg = None,
            Some(fix) => self.last_fix = Some(fix),
            None => {}
        }
        if let Some(prev) = self.last_t_s
            && sample.t_s <= prev
        {
            return Err(ModelError::invalid(
                &self.source,
                row.place("time_s"),
                format!(
                    "time goes backwards or stands still: {} s after {prev} s",
                    sample.t_s
                ),
            ));
        }
        self.last_t_s = Some(sample.t_s);
        Ok(Some(sample))
    }
}

/// What the header said: the column of each quantity a log may hold.
struct Columns {
    time: usize,
    /// The speed's column, its name and its factor to m/s.
    speed: (usize, &'static str, f64),
    distance: Option<usize>,
    lat_lon: Option<(usize, usize)>,
    power_col: Option<usize>,
    vi: Option<(usize, usize)>,
    energy_col: Option<usize>,
    power: PowerColumn,
}

impl Columns {
    /// The columns of `table`, or what is missing, said with what is expected.
    fn find(source: &str, table: &Table) -> Result<Self, ModelError> {
        let expected = "time_s, speed_kmh or speed_mps, distance_m and/or latitude_deg + \
                        longitude_deg, and power_w, voltage_v + current_a or energy_j";
        let time = table.column("time_s", expected)?;
        let speed = match (
            table.optional_column("speed_kmh"),
            table.optional_column("speed_mps"),
        ) {
            (Some(c), _) => (c, "speed_kmh", 1.0 / 3.6),
            (None, Some(c)) => (c, "speed_mps", 1.0),
            (None, None) => {
                return Err(ModelError::invalid(
                    source,
                    "header",
                    format!("missing a speed column: speed_kmh or speed_mps (expected {expected})"),
                ));
            }
        };
        let distance = table.optional_column("distance_m");
        let lat_lon = table.optional_pair("latitude_deg", "longitude_deg")?;
        if distance.is_none() && lat_lon.is_none() {
            return Err(ModelError::invalid(
                source,
                "header",
                format!(
                    "missing a position: distance_m or latitude_deg + longitude_deg (expected {expected})"
                ),
            ));
        }
        let power_col = table.optional_column("power_w");
        let vi = table
            .optional_column("voltage_v")
            .zip(table.optional_column("current_a"));
        let energy_col = table.optional_column("energy_j");
        // A cumulative energy counter, where logged, is the measurement itself;
        // power must be integrated between samples.
        let power = match (energy_col, power_col, vi) {
            (Some(_), _, _) => PowerColumn::Energy,
            (None, Some(_), _) => PowerColumn::Power,
            (None, None, Some(_)) => PowerColumn::VoltageCurrent,
            _ => {
                return Err(ModelError::invalid(
                    source,
                    "header",
                    format!(
                        "missing the electric power: power_w, voltage_v + current_a, or energy_j (expected {expected})"
                    ),
                ));
            }
        };
        Ok(Self {
            time,
            speed,
            distance,
            lat_lon,
            power_col,
            vi,
            energy_col,
            power,
        })
    }

    /// One row's sample, every number checked.
    fn sample(&self, source: &str, row: &Row) -> Result<LogSample, ModelError> {
        let speed = self.speed;
        let t_s = row.time(self.time, "time_s")?;
        let v = row.number(speed.0, speed.1)? * speed.2;
        if v < 0.0 {
            return Err(ModelError::invalid(
                source,
                row.place(speed.1),
                format!("expected a speed ≥ 0, found {}", row.raw(speed.0)),
            ));
        }
        let distance_m = self
            .distance
            .map(|c| row.number(c, "distance_m"))
            .transpose()?;
        let lat_lon_deg = self
            .lat_lon
            .map(|(a, b)| -> Result<(f64, f64), ModelError> {
                Ok((
                    row.number(a, "latitude_deg")?,
                    row.number(b, "longitude_deg")?,
                ))
            })
            .transpose()?;
        let power_w = match (self.power_col, self.vi) {
            (Some(c), _) => Some(row.number(c, "power_w")?),
            (None, Some((cv, ci))) => {
                Some(row.number(cv, "voltage_v")? * row.number(ci, "current_a")?)
            }
            (None, None) => None,
        };
        let energy_j = self
            .energy_col
            .map(|c| row.number(c, "energy_j"))
            .transpose()?;
        Ok(LogSample {
            line: row.line,
            t_s,
            speed_mps: v,
            distance_m,
            lat_lon_deg,
            power_w,
            energy_j,
        })
    }
}

/// Time must go forwards, without a gap of more than [`MAX_GAP_S`].
fn check_step(
    source: &str,
    row: &Row,
    prev_t_s: f64,
    t_s: f64,
    last_line: u64,
) -> Result<(), ModelError> {
    if t_s <= prev_t_s {
        return Err(ModelError::invalid(
            source,
            row.place("time_s"),
            format!(
                "time goes backwards or stands still: {t_s} s after {prev_t_s} s on line {last_line}"
            ),
        ));
    }
    if t_s - prev_t_s > MAX_GAP_S {
        return Err(ModelError::invalid(
            source,
            row.place("time_s"),
            format!(
                "a gap of {:.1} s after line {last_line} (more than {MAX_GAP_S} s): missing data?",
                t_s - prev_t_s
            ),
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_column_map_reads_back_from_its_spec() {
        let m = ColumnMap::parse("time=1, lat=2,lon=3,ignore=4,speed_kmh=5,power_w=6").unwrap();
        assert_eq!(
            m.spec(),
            "time_s=1,latitude_deg=2,longitude_deg=3,speed_kmh=5,power_w=6"
        );
        assert_eq!(ColumnMap::parse(&m.spec()).unwrap(), m);
    }

    #[test]
    fn a_log_reads_and_bad_ones_are_named() {
        let ok = "time_s,speed_kmh,distance_m,voltage_v,current_a,extra\n\
                  0,0,0,48,0,x\n1,3.6,0.5,48,10,y\n2,7.2,2.0,48,10,z\n";
        let log = Log::parse("ok.csv", ok).unwrap();
        assert_eq!(log.samples.len(), 3);
        assert_eq!(log.power, PowerColumn::VoltageCurrent);
        assert!((log.samples[2].speed_mps - 2.0).abs() < 1e-12);
        let e = log.cumulative_energy_j();
        assert!((e[2] - (240.0 + 480.0)).abs() < 1e-9, "{e:?}");
        for (text, wanted) in [
            ("time_s,distance_m,power_w\n0,0,0\n1,1,1\n", "speed"),
            ("time_s,speed_kmh,power_w\n0,0,0\n1,1,1\n", "position"),
            (
                "time_s,speed_kmh,distance_m\n0,0,0\n1,1,1\n",
                "electric power",
            ),
            (
                "time_s,speed_kmh,distance_m,power_w\n0,0,0,0\n2,1,1,1\n1,1,2,1\n",
                "line 4, column time_s",
            ),
            (
                "time_s,speed_kmh,distance_m,power_w\n0,0,0,0\n9,1,1,1\n",
                "a gap of 9.0 s",
            ),
            (
                "time_s,speed_kmh,distance_m,power_w\n0,0,0,0\n1,-1,1,1\n",
                "speed ≥ 0",
            ),
            (
                "time_s,speed_kmh,latitude_deg,power_w\n0,0,0,0\n",
                "come together",
            ),
        ] {
            let e = Log::parse("bad.csv", text).unwrap_err().to_string();
            assert!(e.contains("bad.csv") && e.contains(wanted), "{e}");
        }
    }
}
