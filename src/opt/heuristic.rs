//! A simple pulse-and-glide strategy: drive up to an upper speed, coast down to a
//! lower one, and brake in the braking zone so the car stops at the line. The
//! default strategy when none is given, and a seed for the optimisers.

use crate::model::Scenario;
use crate::sim::{BrakeMode, Course, Strategy, TracePoint, simulate_lap};
use crate::units::kmh_to_mps;

/// Builds a pulse-and-glide strategy between `low_kmh` and `high_kmh`.
pub fn pulse_and_glide(
    scenario: &Scenario,
    course: &Course,
    low_kmh: f64,
    high_kmh: f64,
    brake: BrakeMode,
) -> Strategy {
    let lim = &scenario.limits;
    let n = scenario.segment_count();
    let zone_first = scenario.brake_zone_first_segment();
    let (lo, hi) = (kmh_to_mps(low_kmh), kmh_to_mps(high_kmh));
    let mut z = vec![1i8; n];
    let mut trace: Vec<TracePoint> = Vec::new();
    let mut driving = true;
    for i in lim.start_drive_segments..n {
        // Speed at the start of segment i with the decisions so far (coasting after).
        for zz in z.iter_mut().skip(i) {
            *zz = 0;
        }
        trace.clear();
        simulate_lap(scenario, course, &z[..i.max(1)], brake, Some(&mut trace));
        let s_i = i as f64 * lim.segment_m;
        let v = trace
            .iter()
            .take_while(|p| p.s_m <= s_i)
            .last()
            .map_or(0.0, |p| p.speed_mps);
        if i >= zone_first {
            return Strategy {
                z: best_stop(scenario, course, z, zone_first, brake),
            };
        }
        driving = if driving { v < hi } else { v < lo };
        z[i] = if driving { 1 } else { 0 };
    }
    Strategy { z }
}

/// Coast from the zone start to segment k, brake from k on: the feasible k with the
/// lowest lap energy (or, if none is feasible, the one that stops nearest the line).
fn best_stop(
    scenario: &Scenario,
    course: &Course,
    mut z: Vec<i8>,
    zone_first: usize,
    brake: BrakeMode,
) -> Vec<i8> {
    let n = z.len();
    let mut best: Option<(bool, f64, usize)> = None;
    for k in zone_first..=n {
        for (j, zz) in z.iter_mut().enumerate().skip(zone_first) {
            *zz = if j < k { 0 } else { -1 };
        }
        let run = simulate_lap(scenario, course, &z, brake, None);
        let feasible = run.violations(scenario).feasible();
        let score = if feasible {
            run.energy_j
        } else {
            (scenario.track.length_m() - run.distance_m).abs() + 1e9
        };
        if best.is_none_or(|(_, b, _)| score < b) {
            best = Some((feasible, score, k));
        }
    }
    let k = best.map_or(n, |(_, _, k)| k);
    for (j, zz) in z.iter_mut().enumerate().skip(zone_first) {
        *zz = if j < k { 0 } else { -1 };
    }
    z
}

/// The best pulse-and-glide strategy over a small grid of speed bands: the feasible
/// one with the lowest energy, or the least short of the rules if none is.
pub fn best_pulse_and_glide(scenario: &Scenario, course: &Course, brake: BrakeMode) -> Strategy {
    let mut best: Option<(f64, Strategy)> = None;
    for low in [16.0, 18.0, 20.0, 22.0, 24.0] {
        for high in [24.0, 26.0, 27.0, 28.0, 29.0] {
            if high <= low {
                continue;
            }
            let s = pulse_and_glide(scenario, course, low, high, brake);
            let run = simulate_lap(scenario, course, &s.z, brake, None);
            let v = run.violations(scenario);
            let score = run.energy_j
                + if v.feasible() {
                    0.0
                } else {
                    1e7 + 1e4 * (v.time_over_s + v.distance_short_m + v.final_speed_over_mps)
                };
            if best.as_ref().is_none_or(|(b, _)| score < *b) {
                best = Some((score, s));
            }
        }
    }
    best.map(|(_, s)| s).unwrap_or_else(|| Strategy {
        z: vec![1; scenario.segment_count()],
    })
}
