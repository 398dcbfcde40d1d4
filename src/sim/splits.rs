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

/// Splits of a run of `laps` laps of `lap_length_m` from its trace, for the laps
/// the run reached (a run that stalled in lap 1 of 3 has one split). The last lap
/// reached ends where the run ended (for the final lap: the car at rest behind or
/// just short of the line).
pub fn lap_splits(trace: &[TracePoint], lap_length_m: f64, laps: usize) -> Vec<LapSplit> {
    let Some(last) = trace.last() else {
        return Vec::new();
    };
    let reached = ((last.s_m / lap_length_m).floor() as usize + 1).min(laps);
    let mut out = Vec::with_capacity(reached);
    let mut prev = at(trace, 0.0);
    for lap in 1..=reached {
        let end = if lap == reached {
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
/// the next line, so the whole lap is covered; it is empty for a lap the run never
/// reached.
pub fn lap_trace(trace: &[TracePoint], lap: usize, lap_length_m: f64) -> Vec<TracePoint> {
    let (s0, s1) = (lap as f64 * lap_length_m, (lap + 1) as f64 * lap_length_m);
    let first = trace.partition_point(|p| p.s_m < s0).saturating_sub(1);
    let last = trace
        .partition_point(|p| p.s_m < s1)
        .min(trace.len().saturating_sub(1));
    // Nothing for a lap the run never reached.
    if trace.last().is_none_or(|p| p.s_m < s0) || first > last {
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::Mode;

    fn point(s_m: f64, t_s: f64) -> TracePoint {
        TracePoint {
            t_s,
            s_m,
            speed_mps: 5.0,
            torque_nm: 0.0,
            wheel_speed_rpm: 0.0,
            mech_power_w: 0.0,
            electric_power_w: 0.0,
            loss_w: 0.0,
            energy_j: 10.0 * s_m,
            friction_brake_j: 0.0,
            motor_loss_j: 0.0,
            generator_loss_j: 0.0,
            mode: Mode::Coast,
        }
    }

    #[test]
    fn a_run_that_stops_in_lap_one_has_one_split_and_no_later_laps() {
        let trace: Vec<TracePoint> = (0..=60).map(|i| point(i as f64, i as f64 / 5.0)).collect();
        let splits = lap_splits(&trace, 100.0, 3);
        assert_eq!(splits.len(), 1);
        assert_eq!(splits[0].time_s, 12.0);
        assert_eq!(splits[0].energy_j, 600.0);
        assert!(lap_trace(&trace, 1, 100.0).is_empty());
        assert!(lap_trace(&[], 0, 100.0).is_empty());
        assert!(lap_splits(&[], 100.0, 3).is_empty());
    }

    /// Independent answer: a lap line between two samples reads the linear mix of
    /// them (time and energy are linear in s here, so the mix is exact).
    #[test]
    fn a_lap_line_between_samples_is_read_linearly() {
        let trace: Vec<TracePoint> = (0..=150)
            .map(|i| point(2.0 * i as f64, 2.0 * i as f64 / 5.0))
            .collect();
        let splits = lap_splits(&trace, 101.0, 2);
        assert_eq!(splits.len(), 2);
        assert!((splits[0].time_s - 101.0 / 5.0).abs() < 1e-12, "{splits:?}");
        assert!((splits[0].energy_j - 1010.0).abs() < 1e-9, "{splits:?}");
        assert!(
            (splits[1].time_s - (60.0 - 101.0 / 5.0)).abs() < 1e-12,
            "{splits:?}"
        );
    }

    #[test]
    fn a_lap_trace_counts_from_its_line() {
        let trace: Vec<TracePoint> = (0..=250).map(|i| point(i as f64, i as f64 / 5.0)).collect();
        let lap2 = lap_trace(&trace, 1, 100.0);
        // From the sample before the line to the one on the next line, counted
        // from the line.
        assert_eq!(lap2.first().unwrap().s_m, -1.0);
        assert_eq!(lap2[1].s_m, 0.0);
        assert_eq!(lap2[1].t_s, 0.0);
        assert_eq!(lap2.last().unwrap().s_m, 100.0);
        assert_eq!(lap2.last().unwrap().energy_j, 1000.0);
        let splits = lap_splits(&trace, 100.0, 3);
        assert_eq!(splits.len(), 3);
        assert_eq!(splits[1].time_s, 20.0);
        assert_eq!(
            splits[2].time_s, 10.0,
            "the last lap ends where the run ended"
        );
    }
}
