//! A logged run cut into laps on a track: each lap's measured time, energy and
//! distance, from the log's distance along the race (`distance_m`, from the start
//! line, as logged: an odometer that drifts cuts later laps off their lines).
//! The laps are cut where the distance crosses each multiple of the lap length,
//! the time and energy there interpolated between samples; only complete laps
//! are kept (a finish at rest within the rules' distance tolerance of the
//! line completes its lap).
//!
//! A log with GPS positions only is first matched onto the track
//! ([`super::gps_match::place_on_track`]), which needs a geo-referenced track
//! (the built-in ones and GPX imports are).

use serde::Serialize;

use crate::io::log_csv::Log;
use crate::model::Track;

/// One complete logged lap.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct LoggedLap {
    /// 1-based.
    pub lap: usize,
    /// Log time at its start and end, s.
    pub start_s: f64,
    pub end_s: f64,
    pub time_s: f64,
    /// Electric energy drawn over it, J (net of what was recovered).
    pub energy_j: f64,
    pub distance_m: f64,
    /// Speed at its start and end lines, km/h.
    pub start_speed_kmh: f64,
    pub end_speed_kmh: f64,
}

/// Why a log could not be cut into laps.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum LogError {
    #[error(
        "{file}: the log has positions only as latitude/longitude, and the track '{track}' \
         carries no geographic coordinates to match them on (import it from GPX, or log \
         distance_m along the race from the start line)"
    )]
    NeedsDistance { file: String, track: String },
    #[error("{file}: line {line}, columns latitude_deg/longitude_deg: {message}")]
    Projection {
        file: String,
        line: u64,
        message: String,
    },
    #[error(
        "{file}: line {line}: fewer than two GPS fixes (latitude_deg/longitude_deg) to place \
         the run on the track"
    )]
    MissingPosition { file: String, line: u64 },
    #[error(
        "{file}: line {line}, columns latitude_deg/longitude_deg: at {t_s} s the position is \
         {offset_m:.1} m from the centreline (near {near_m:.0} m), more than the {limit_m:.1} m \
         the road and the GPS allow: off the track, or a log of another track?"
    )]
    OffTrack {
        file: String,
        line: u64,
        t_s: f64,
        offset_m: f64,
        near_m: f64,
        limit_m: f64,
    },
    #[error(
        "{file}: no complete lap of the {length_m:.0} m track '{track}': the log covers \
         {covered_m:.0} m from its first sample"
    )]
    NoCompleteLap {
        file: String,
        track: String,
        length_m: f64,
        covered_m: f64,
    },
    #[error(
        "{file}: line {line}, column distance_m: goes backwards at {t_s} s ({from_m:.1} m → \
         {to_m:.1} m); it must count along the race"
    )]
    DistanceBackwards {
        file: String,
        line: u64,
        t_s: f64,
        from_m: f64,
        to_m: f64,
    },
    #[error("the plan has {found} values, the race needs {expected}")]
    PlanLength { found: usize, expected: usize },
}

/// How far an odometer may read off before its reading is not taken for one:
/// 0.5 % of the distance (a tyre's rolling radius off by 1.3 mm on the
/// SZEmission's wheel).
pub const MAX_ODOMETER_ERROR: f64 = 0.005;

/// An odometer's reading corrected by the track's known length.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct OdometerScale {
    /// The factor applied to every logged distance.
    pub scale: f64,
    /// How long the odometer read, % (negative: short).
    pub read_long_pct: f64,
    /// The distance at the end of the log as logged and as corrected, m.
    pub logged_m: f64,
    pub corrected_m: f64,
    /// The laps whose line the run ended at.
    pub laps: usize,
}

/// Corrects the logged distance of a run that ends at rest near a lap line but
/// not inside the finish window of it (`tolerance_m` before the line): an
/// odometer that reads 0.1 % long puts the finish 7 m past the line of a 3-lap
/// race and cuts the last lap before the car stops. The reading is scaled so
/// the car stops in the middle of the window, when that takes a scale within
/// [`MAX_ODOMETER_ERROR`]; `None` (and the log as it is) otherwise, and for a
/// distance matched from GPS (already on the track's length).
pub fn calibrate_odometer(log: &mut Log, track: &Track, tolerance_m: f64) -> Option<OdometerScale> {
    let s = &log.samples;
    let last = s.last()?;
    let logged_m = last.distance_m?;
    if last.speed_mps >= 0.5 / 3.6 || logged_m <= 0.0 {
        return None;
    }
    let length = track.length_m();
    let laps = (logged_m / length).round().max(1.0) as usize;
    let line_m = laps as f64 * length;
    if (line_m - tolerance_m..=line_m).contains(&logged_m) {
        return None;
    }
    let corrected_m = line_m - 0.5 * tolerance_m;
    let scale = corrected_m / logged_m;
    if (scale - 1.0).abs() > MAX_ODOMETER_ERROR {
        return None;
    }
    for p in &mut log.samples {
        if let Some(d) = p.distance_m.as_mut() {
            *d *= scale;
        }
    }
    Some(OdometerScale {
        scale,
        read_long_pct: 100.0 * (1.0 / scale - 1.0),
        logged_m,
        corrected_m,
        laps,
    })
}

/// The complete laps of `log` on `track`. A run that ends at rest (below
/// 0.5 km/h) within `tolerance_m` before a lap line, as a finish in the rules
/// does, completes that lap where the car came to rest (the first sample of the
/// log's last stretch at rest).
pub fn laps(log: &Log, track: &Track, tolerance_m: f64) -> Result<Vec<LoggedLap>, LogError> {
    let s = &log.samples;
    if s[0].distance_m.is_none() {
        return Err(LogError::NeedsDistance {
            file: log.source.clone(),
            track: track.name.clone(),
        });
    }
    // Along the race from the start line, as logged (a log that starts before
    // the line starts below 0).
    let d: Vec<f64> = s.iter().map(|p| p.distance_m.unwrap_or(0.0)).collect();
    // A logger's odometer may jitter by a few centimetres; more is a fault.
    for (i, w) in d.windows(2).enumerate() {
        if w[1] < w[0] - 0.5 {
            return Err(LogError::DistanceBackwards {
                file: log.source.clone(),
                line: s[i + 1].line,
                t_s: s[i + 1].t_s,
                from_m: w[0],
                to_m: w[1],
            });
        }
    }
    let energy = log.cumulative_energy_j();
    let length = track.length_m();
    // Time, energy and speed where the run passes distance `x` (first crossing).
    let at = |x: f64| -> Option<(f64, f64, f64)> {
        // (The same tolerance as the count of complete laps below.)
        let i = d.iter().position(|&v| v >= x - 1e-9)?;
        if i == 0 {
            return Some((s[0].t_s, energy[0], s[0].speed_mps));
        }
        let f = if d[i] > d[i - 1] {
            (x - d[i - 1]) / (d[i] - d[i - 1])
        } else {
            1.0
        };
        let mix = |a: f64, b: f64| a + (b - a) * f;
        Some((
            mix(s[i - 1].t_s, s[i].t_s),
            mix(energy[i - 1], energy[i]),
            mix(s[i - 1].speed_mps, s[i].speed_mps),
        ))
    };
    let covered = d.last().copied().unwrap_or(0.0);
    let last = s[s.len() - 1];
    let at_rest = last.speed_mps < 0.5 / 3.6;
    let finished =
        at_rest && ((covered + tolerance_m) / length).floor() > (covered / length).floor();
    let complete = (covered / length + 1e-9).floor() as usize + usize::from(finished);
    // The finish is where the car comes to rest: the first sample of the log's
    // last stretch at rest (a logger may go on logging the parked car).
    let rest = (0..s.len())
        .rev()
        .take_while(|&i| s[i].speed_mps < 0.5 / 3.6)
        .last()
        .unwrap_or(s.len() - 1);
    let end_of_log = (s[rest].t_s, energy[rest], s[rest].speed_mps);
    let mut out = Vec::with_capacity(complete);
    for k in 0..complete {
        let end = if finished && k + 1 == complete {
            Some(end_of_log)
        } else {
            at((k + 1) as f64 * length)
        };
        let (Some(a), Some(b)) = (at(k as f64 * length), end) else {
            break;
        };
        out.push(LoggedLap {
            lap: k + 1,
            start_s: a.0,
            end_s: b.0,
            time_s: b.0 - a.0,
            energy_j: b.1 - a.1,
            distance_m: if finished && k + 1 == complete {
                covered - k as f64 * length
            } else {
                length
            },
            start_speed_kmh: 3.6 * a.2,
            end_speed_kmh: 3.6 * b.2,
        });
    }
    if out.is_empty() {
        return Err(LogError::NoCompleteLap {
            file: log.source.clone(),
            track: track.name.clone(),
            length_m: length,
            covered_m: covered,
        });
    }
    Ok(out)
}
