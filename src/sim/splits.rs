//! Lap splits of a race run: the time, energy and speed at each lap line, read off
//! the run's trace (linear between samples).

use serde::Serialize;

use super::trace::TracePoint;

/// One lap of a race.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct LapSplit {
    /// 1-based lap number.
    pub lap: usize,
    pub time_s: f64,
    /// Net electric energy of the lap, J.
    pub energy_j: f64,
    /// Speed when the lap began, km/h.
    pub start_speed_kmh: f64,
    /// Speed at its end (the next lap line, or the car at rest after the finish), km/h.
    pub end_speed_kmh: f64,
}

/// The trace's (t, energy, speed) at race distance `s_m`, linear between samples;
/// the last sample if the run ended before.
fn at(trace: &[TracePoint], s_m: f64) -> (f64, f64, f64) {
    let i = trace.partition_point(|p| p.s_m < s_m);
    match (i.checked_sub(1).and_then(|j| trace.get(j)), trace.get(i)) {
        (Some(a), Some(b)) if b.s_m > a.s_m => {
            let f = (s_m - a.s_m) / (b.s_m - a.s_m);
            let mix = |x: f64, y: f64| x + (y - x) * f;
            (
                mix(a.t_s, b.t_s),
                mix(a.energy_j, b.energy_j),
                mix(a.speed_mps, b.speed_mps),
            )
        }
        (_, Some(b)) => (b.t_s, b.energy_j, b.speed_mps),
        (Some(a), None) => (a.t_s, a.energy_j, a.speed_mps),
        (None, None) => (0.0, 0.0, 0.0),
    }
}

/// Splits of a run of `laps` laps of `lap_length_m` from its trace. The last lap
/// ends where the run ended (the car at rest behind or just short of the line).
pub fn lap_splits(trace: &[TracePoint], lap_length_m: f64, laps: usize) -> Vec<LapSplit> {
    let Some(last) = trace.last() else {
        return Vec::new();
    };
    let mut out = Vec::with_capacity(laps);
    let mut prev = at(trace, 0.0);
    for lap in 1..=laps {
        let end = if lap == laps {
            (last.t_s, last.energy_j, last.speed_mps)
        } else {
            at(trace, lap as f64 * lap_length_m)
        };
        out.push(LapSplit {
            lap,
            time_s: end.0 - prev.0,
            energy_j: end.1 - prev.1,
            start_speed_kmh: 3.6 * prev.2,
            end_speed_kmh: 3.6 * end.2,
        });
        prev = end;
    }
    out
}

/// The part of a race trace on lap `lap` (0-based), with distance, time and energy
/// counted from that lap's line: what a one-lap view (the 3D ribbon, a briefing)
/// shows. It runs from the last sample before the line to the first one at or past
/// the next line, so the whole lap is covered.
pub fn lap_trace(trace: &[TracePoint], lap: usize, lap_length_m: f64) -> Vec<TracePoint> {
    let (s0, s1) = (lap as f64 * lap_length_m, (lap + 1) as f64 * lap_length_m);
    let first = trace.partition_point(|p| p.s_m < s0).saturating_sub(1);
    let last = trace
        .partition_point(|p| p.s_m < s1)
        .min(trace.len().saturating_sub(1));
    if trace.is_empty() || first > last {
        return Vec::new();
    }
    let (t0, e0, _) = at(trace, s0);
    trace[first..=last]
        .iter()
        .map(|p| TracePoint {
            s_m: p.s_m - s0,
            t_s: p.t_s - t0,
            energy_j: p.energy_j - e0,
            ..*p
        })
        .collect()
}
