//! The course: the track cut into integration steps once per scenario (ds, Δh,
//! mean curvature, the strategy segment of each step and whether it lies in a
//! braking zone), repeated over the laps of a race.

use crate::model::{Scenario, SegmentRule};

/// Longest integration step of the lap run, m (the track itself is sampled at ≤ 1 m).
/// Two 1 m track samples per step: the lap runs in about half the time of 1 m steps,
/// and the lap energy moves by ~0.15 % between the two (tests/physics.rs measures it).
pub const MAX_STEP_M: f64 = 2.0;

/// Per-step track data precomputed once per track (ds, Δh, mean curvature).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Course {
    /// Start distance of each step, m.
    pub s_m: Vec<f64>,
    pub ds_m: Vec<f64>,
    pub dh_m: Vec<f64>,
    /// Mean grade Δh/ds of the step.
    pub grade: Vec<f64>,
    pub curvature_1pm: Vec<f64>,
    /// The wind against the car at the step's midpoint heading, m/s (positive a
    /// headwind; all zero in calm air).
    pub headwind_mps: Vec<f64>,
    /// Strategy segment of each step (by its midpoint).
    pub segment: Vec<usize>,
    /// First step of each segment; one more entry than segments (the end).
    pub segment_first_step: Vec<usize>,
    /// Whether the step lies in a braking zone (where z ≤ 0 stops the car at the
    /// hand-over speed with the hydraulic brake).
    pub in_zone: Vec<bool>,
}

impl Course {
    /// Integration steps of the lap: consecutive track samples merged up to
    /// [`MAX_STEP_M`], never across a strategy-segment boundary (so every action
    /// switch falls on a step boundary). Curvature is the length-weighted mean of the
    /// merged intervals; Δh is exact, so the potential energy stays exact.
    pub fn new(scenario: &Scenario) -> Self {
        Self::with_max_step(scenario, MAX_STEP_M)
    }

    /// As [`Course::new`] with another step limit (for convergence checks).
    pub fn with_max_step(scenario: &Scenario, max_step_m: f64) -> Self {
        let lap = Self::lap_steps(scenario, max_step_m);
        let n_lap = scenario.segments_per_lap();
        let length = scenario.track.length_m();
        let laps = scenario.race.laps.max(1);
        let mut c = Course::default();
        for l in 0..laps {
            let offset_m = l as f64 * length;
            c.s_m.extend(lap.s_m.iter().map(|s| s + offset_m));
            c.ds_m.extend_from_slice(&lap.ds_m);
            c.dh_m.extend_from_slice(&lap.dh_m);
            c.grade.extend_from_slice(&lap.grade);
            c.curvature_1pm.extend_from_slice(&lap.curvature_1pm);
            c.headwind_mps.extend_from_slice(&lap.headwind_mps);
            c.segment.extend(lap.segment.iter().map(|k| k + l * n_lap));
        }
        let n_seg = laps * n_lap;
        c.segment_first_step = (0..=n_seg)
            .map(|k| c.segment.partition_point(|&g| g < k))
            .collect();
        let rules = scenario.segment_rules();
        c.in_zone = c
            .segment
            .iter()
            .map(|&k| rules[k] == SegmentRule::BrakeZone)
            .collect();
        c
    }

    /// The steps of one lap, with their segment within the lap.
    fn lap_steps(scenario: &Scenario, max_step_m: f64) -> Self {
        let pts = &scenario.track.points;
        let seg = scenario.limits.segment_m;
        let mut c = Course::default();
        let (mut start, mut kappa_ds) = (0usize, 0.0);
        for i in 1..pts.len() {
            let (a, b) = (pts[i - 1], pts[i]);
            kappa_ds += 0.5 * (a.curvature_1pm + b.curvature_1pm) * (b.s_m - a.s_m);
            let s0 = pts[start].s_m;
            let next_len = pts.get(i + 1).map(|n| n.s_m - s0);
            // Samples are not exactly on the 10 m marks: allow 5 cm of slack.
            const SLACK_M: f64 = 0.05;
            let boundary = (((s0 + SLACK_M) / seg).floor() + 1.0) * seg;
            let close = match next_len {
                None => true,
                Some(len) => len > max_step_m + SLACK_M || pts[i + 1].s_m > boundary + SLACK_M,
            };
            if close {
                let ds = b.s_m - s0;
                let dh = b.elevation_m - pts[start].elevation_m;
                c.s_m.push(s0);
                c.ds_m.push(ds);
                c.dh_m.push(dh);
                c.grade.push(dh / ds);
                c.curvature_1pm.push(kappa_ds / ds);
                start = i;
                kappa_ds = 0.0;
            }
        }
        // A mandatory stop line is a step boundary, exactly: the stop box then ends
        // at the end of the line's segment and the drive-off starts at the line.
        // The step that holds the line is cut at constant grade, so Δh stays exact.
        for &d in &scenario.race.stops_m {
            let j = c.s_m.partition_point(|&s0| s0 < d - 1e-9);
            let Some(j) = j.checked_sub(1) else { continue };
            let (s0, ds, dh) = (c.s_m[j], c.ds_m[j], c.dh_m[j]);
            let first = d - s0;
            if first > 1e-6 && ds - first > 1e-6 {
                let (g, k) = (c.grade[j], c.curvature_1pm[j]);
                c.ds_m[j] = first;
                c.dh_m[j] = g * first;
                c.s_m.insert(j + 1, d);
                c.ds_m.insert(j + 1, ds - first);
                c.dh_m.insert(j + 1, dh - g * first);
                c.grade.insert(j + 1, g);
                c.curvature_1pm.insert(j + 1, k);
            }
        }
        c.headwind_mps = c
            .s_m
            .iter()
            .zip(&c.ds_m)
            .map(|(s, ds)| {
                let heading = scenario.track.sample_at(s + 0.5 * ds).heading_rad;
                scenario.weather.headwind_mps(heading)
            })
            .collect();
        let n_seg = scenario.segments_per_lap();
        c.segment = c
            .s_m
            .iter()
            .zip(&c.ds_m)
            .map(|(s, ds)| (((s + 0.5 * ds) / seg) as usize).min(n_seg - 1))
            .collect();
        c
    }

    /// Race distance at the end of step `i`, m.
    #[inline]
    pub fn step_end_m(&self, i: usize) -> f64 {
        self.s_m[i] + self.ds_m[i]
    }
}
