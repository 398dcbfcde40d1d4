//! GPS positions of a logged run matched onto a geo-referenced track: each sample's
//! latitude/longitude projected into the track's frame ([`crate::model::geo`]),
//! its nearest point on the centreline found (distance along the lap and lateral
//! offset), and the lap distances unwrapped into a distance along the race.
//!
//! Matching searches a window around where the car should be (the previous match
//! plus speed × time), so the places where a circuit passes close to itself do not
//! swap; a sample outside the window's reach is searched on the whole lap. A
//! sample more than [`OFF_TRACK_MARGIN_M`] beyond the road's edge is refused.
//!
//! Metre-level GPS noise along the track would make the matched distance jitter
//! backwards; the race distance is therefore the logged speed integrated (smooth,
//! but drifting with the wheel's calibration) plus the GPS's correction to it,
//! averaged over ±[`CORRECTION_HALF_WINDOW_S`]. A log that starts at rest within
//! [`START_SNAP_M`] of the start line starts on it.

use serde::Serialize;

use super::log_laps::LogError;
use crate::io::log_csv::{Log, LogSample};
use crate::model::Track;

/// How far beyond the road's edge a GPS position may lie before it is not on the
/// track, m (GPS error of a few metres, with margin).
pub const OFF_TRACK_MARGIN_M: f64 = 10.0;

/// Half-width of the time window over which the GPS correction to the speed
/// integral is averaged, s.
pub const CORRECTION_HALF_WINDOW_S: f64 = 15.0;

/// A log that starts at rest (below [`REST_MPS`]) this close to the start line,
/// either side, starts on it, m.
pub const START_SNAP_M: f64 = 3.0;
/// At rest, m/s (0.5 km/h).
pub const REST_MPS: f64 = 0.5 / 3.6;

/// How the log's positions were matched.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct GpsMatch {
    pub samples: usize,
    /// Lateral offset from the centreline, RMS and largest, m.
    pub lateral_rms_m: f64,
    pub lateral_max_m: f64,
    /// The RMS of the matched lap distance about the race distance used, m (about
    /// the GPS noise along the track).
    pub along_rms_m: f64,
}

/// The nearest point of the centreline segment `i` (points i and i + 1) to `p`:
/// (distance along the lap, squared distance, signed lateral offset, + left).
fn on_segment(track: &Track, i: usize, p: (f64, f64)) -> (f64, f64, f64) {
    let (a, b) = (track.points[i], track.points[i + 1]);
    let (dx, dy) = (b.x_m - a.x_m, b.y_m - a.y_m);
    let len2 = dx * dx + dy * dy;
    let f = if len2 > 0.0 {
        (((p.0 - a.x_m) * dx + (p.1 - a.y_m) * dy) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    let (qx, qy) = (a.x_m + f * dx, a.y_m + f * dy);
    let (ex, ey) = (p.0 - qx, p.1 - qy);
    let side = if dx * ey - dy * ex >= 0.0 { 1.0 } else { -1.0 };
    let d2 = ex * ex + ey * ey;
    (a.s_m + f * (b.s_m - a.s_m), d2, side * d2.sqrt())
}

/// The nearest centreline point among segments `range` (wrapped on a closed track):
/// (segment, distance along, squared distance, lateral offset).
fn nearest(track: &Track, p: (f64, f64), range: Option<(f64, f64)>) -> (usize, f64, f64, f64) {
    let n = track.points.len() - 1;
    let mut best = (0, 0.0, f64::INFINITY, f64::INFINITY);
    let mut visit = |i: usize| {
        let (s, d2, lat) = on_segment(track, i, p);
        if d2 < best.2 {
            best = (i, s, d2, lat);
        }
    };
    match range {
        None => (0..n).for_each(&mut visit),
        Some((from_m, to_m)) => {
            // Segments whose start lies in [from, to], wrapped on a closed track.
            let length = track.length_m();
            let span = |a: f64, b: f64, visit: &mut dyn FnMut(usize)| {
                let lo = track
                    .points
                    .partition_point(|q| q.s_m < a)
                    .saturating_sub(1);
                let hi = track.points.partition_point(|q| q.s_m <= b).min(n);
                (lo..hi).for_each(visit);
            };
            if !track.closed || to_m - from_m >= length {
                span(from_m.max(0.0), to_m.min(length), &mut visit);
            } else {
                let (a, b) = (from_m.rem_euclid(length), to_m.rem_euclid(length));
                if a <= b {
                    span(a, b, &mut visit);
                } else {
                    span(a, length, &mut visit);
                    span(0.0, b, &mut visit);
                }
            }
        }
    }
    best
}

/// The nearest centreline point to `p` within `window` (the whole lap if none
/// there is on the road), and how far off the centreline a fix may be there
/// (half the road plus [`OFF_TRACK_MARGIN_M`]).
fn matched(
    track: &Track,
    p: (f64, f64),
    window: Option<(f64, f64)>,
) -> ((usize, f64, f64, f64), f64) {
    let limit =
        |m: &(usize, f64, f64, f64)| 0.5 * track.sample_at(m.1).width_m + OFF_TRACK_MARGIN_M;
    let mut m = nearest(track, p, window);
    if window.is_some() && m.3.abs() > limit(&m) {
        m = nearest(track, p, None);
    }
    (m, limit(&m))
}

/// Fills the race distance (`distance_m`) of a log that has only GPS positions,
/// by matching them onto `track`. A log with a logged distance is left as it is
/// (`Ok(None)`); one with positions only and a track without a geographic
/// reference is refused.
pub fn place_on_track(log: &mut Log, track: &Track) -> Result<Option<GpsMatch>, LogError> {
    if log.samples[0].distance_m.is_some() {
        return Ok(None);
    }
    let file = log.source.clone();
    let Some(geo) = &track.geo else {
        return Err(LogError::NeedsDistance {
            file,
            track: track.name.clone(),
        });
    };
    let proj = geo.projector().map_err(|e| LogError::Projection {
        file: file.clone(),
        line: 0,
        message: e.to_string(),
    })?;
    let length = track.length_m();
    // The samples with a fix of their own (a repeated fix is kept once).
    let fixed: Vec<usize> = (0..log.samples.len())
        .filter(|&k| log.samples[k].lat_lon_deg.is_some())
        .collect();
    if fixed.len() < 2 {
        return Err(LogError::MissingPosition {
            file,
            line: log.samples.get(1).map_or(0, |p| p.line),
        });
    }
    let mut lap_s = Vec::with_capacity(fixed.len());
    let mut lateral = Vec::with_capacity(fixed.len());
    let mut prev: Option<(f64, f64)> = None;
    for &k in &fixed {
        let smp = &log.samples[k];
        let Some((lat, lon)) = smp.lat_lon_deg else {
            continue;
        };
        let p = proj.to_local(lat, lon).map_err(|e| LogError::Projection {
            file: file.clone(),
            line: smp.line,
            message: e.to_string(),
        })?;
        let window = prev.map(|(s0, t0)| {
            let ahead_m = smp.speed_mps * (smp.t_s - t0);
            (s0 - 30.0, s0 + ahead_m + 30.0)
        });
        let (m, limit_m) = matched(track, p, window);
        if m.3.abs() > limit_m {
            return Err(LogError::OffTrack {
                file,
                line: smp.line,
                t_s: smp.t_s,
                offset_m: m.3.abs(),
                near_m: m.1,
                limit_m,
            });
        }
        lap_s.push(m.1);
        lateral.push(m.3);
        prev = Some((m.1, smp.t_s));
    }
    let gps_fixed = unwrapped(&lap_s, track.closed, length);
    let mut gps_d = vec![None; log.samples.len()];
    for (&k, &d) in fixed.iter().zip(&gps_fixed) {
        gps_d[k] = Some(d);
    }
    let mut race = corrected_odometer(&log.samples, &gps_d);
    let s = &log.samples;
    // A run that starts at rest within a few metres of the start line starts on
    // it (the GPS cannot place a standing car to better than its noise, and the
    // lap's drive-off energy would be cut at the wrong place).
    if s[0].speed_mps < REST_MPS && race[0].abs() <= START_SNAP_M {
        let d0 = race[0];
        race.iter_mut().for_each(|d| *d -= d0);
    }
    let n = fixed.len() as f64;
    let rms = |v: &mut dyn Iterator<Item = f64>| (v.map(|x| x * x).sum::<f64>() / n).sqrt();
    let along_rms_m = rms(&mut fixed.iter().zip(&gps_fixed).map(|(&k, b)| race[k] - b));
    let placed = GpsMatch {
        samples: fixed.len(),
        lateral_rms_m: rms(&mut lateral.iter().copied()),
        lateral_max_m: lateral.iter().fold(0.0, |a: f64, b| a.max(b.abs())),
        along_rms_m,
    };
    for (smp, d) in log.samples.iter_mut().zip(race) {
        smp.distance_m = Some(d);
    }
    Ok(Some(placed))
}

/// The lap distances unwrapped along the race: a closed lap's distance steps back
/// by a lap at the line; a log that starts in the second half of a lap starts
/// before the line.
fn unwrapped(lap_s: &[f64], closed: bool, length: f64) -> Vec<f64> {
    let mut gps_d = Vec::with_capacity(lap_s.len());
    for (k, &s) in lap_s.iter().enumerate() {
        let d = match gps_d.last() {
            None if closed && s > 0.5 * length => s - length,
            None => s,
            Some(&d0) if closed => {
                let prev_s = lap_s[k - 1];
                let step = (s - prev_s + 0.5 * length).rem_euclid(length) - 0.5 * length;
                d0 + step
            }
            Some(_) => s,
        };
        gps_d.push(d);
    }
    gps_d
}

/// The race distance of every sample: the speed integral, corrected by the GPS
/// (`gps_d`, where a sample has a fix) averaged over a moving window, never
/// backwards.
fn corrected_odometer(s: &[LogSample], gps_d: &[Option<f64>]) -> Vec<f64> {
    // The speed integral, corrected by the GPS over a moving window.
    let mut odo = vec![0.0; s.len()];
    for k in 1..s.len() {
        odo[k] =
            odo[k - 1] + 0.5 * (s[k].speed_mps + s[k - 1].speed_mps) * (s[k].t_s - s[k - 1].t_s);
    }
    let r: Vec<Option<f64>> = gps_d
        .iter()
        .zip(&odo)
        .map(|(g, o)| g.map(|g| g - o))
        .collect();
    let (mut lo, mut hi, mut sum, mut count) = (0usize, 0usize, 0.0, 0usize);
    let mut last_correction = 0.0;
    let mut race = Vec::with_capacity(s.len());
    for k in 0..s.len() {
        while hi < s.len() && s[hi].t_s <= s[k].t_s + CORRECTION_HALF_WINDOW_S {
            if let Some(x) = r[hi] {
                sum += x;
                count += 1;
            }
            hi += 1;
        }
        while s[lo].t_s < s[k].t_s - CORRECTION_HALF_WINDOW_S {
            if let Some(x) = r[lo] {
                sum -= x;
                count -= 1;
            }
            lo += 1;
        }
        // (A window without a fix keeps the last correction.)
        if count > 0 {
            last_correction = sum / count as f64;
        }
        let d: f64 = odo[k] + last_correction;
        // Never backwards: the correction may not undo the car's own motion.
        race.push(race.last().map_or(d, |&p: &f64| p.max(d)));
    }
    race
}

/// GPS fixes placed one at a time as they come (a race followed live, where the
/// later samples the log's matching averages over are not there yet): each fix
/// is matched onto the track near where the car should be (the last place plus
/// speed × time) and unwrapped along the race; a sample without a fix of its own
/// (a repeated one) goes on by its speed. The race distance never runs backwards.
pub struct LivePlacer {
    projector: crate::model::geo::Projector,
    /// The last race distance placed and its time.
    last: Option<(f64, f64)>,
}

impl LivePlacer {
    /// A placer for `track`, which must be geo-referenced.
    pub fn new(track: &Track, file: &str) -> Result<Self, LogError> {
        let geo = track.geo.as_ref().ok_or_else(|| LogError::NeedsDistance {
            file: file.to_string(),
            track: track.name.clone(),
        })?;
        let projector = geo.projector().map_err(|e| LogError::Projection {
            file: file.to_string(),
            line: 0,
            message: e.to_string(),
        })?;
        Ok(Self {
            projector,
            last: None,
        })
    }

    /// The race distance of `smp`, m; an error for a fix off the track.
    pub fn place(&mut self, track: &Track, file: &str, smp: &LogSample) -> Result<f64, LogError> {
        let length = track.length_m();
        let predicted = self
            .last
            .map(|(d, t)| d + smp.speed_mps * (smp.t_s - t).max(0.0));
        let Some((lat, lon)) = smp.lat_lon_deg else {
            let d = predicted.ok_or_else(|| LogError::MissingPosition {
                file: file.to_string(),
                line: smp.line,
            })?;
            self.last = Some((d, smp.t_s));
            return Ok(d);
        };
        let p = self
            .projector
            .to_local(lat, lon)
            .map_err(|e| LogError::Projection {
                file: file.to_string(),
                line: smp.line,
                message: e.to_string(),
            })?;
        let window = predicted
            .zip(self.last)
            .map(|(pred, (d0, _))| (d0 - 30.0, pred + 30.0));
        let (m, limit_m) = matched(track, p, window);
        if m.3.abs() > limit_m {
            return Err(LogError::OffTrack {
                file: file.to_string(),
                line: smp.line,
                t_s: smp.t_s,
                offset_m: m.3.abs(),
                near_m: m.1,
                limit_m,
            });
        }
        let lap_s = m.1;
        let d = match (predicted, self.last) {
            (Some(pred), Some((d0, _))) if track.closed => {
                // The lap the car is on: the unwrapping nearest the prediction.
                let k = ((pred - lap_s) / length).round();
                (k * length + lap_s).max(d0)
            }
            (Some(_), Some((d0, _))) => lap_s.max(d0),
            // The first fix: a standing car near the line is on it; a car in the
            // lap's second half is before it.
            _ if smp.speed_mps < REST_MPS && lap_s.min(length - lap_s) <= START_SNAP_M => 0.0,
            _ if track.closed && lap_s > 0.5 * length => lap_s - length,
            _ => lap_s,
        };
        self.last = Some((d, smp.t_s));
        Ok(d)
    }
}
