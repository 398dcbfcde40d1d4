//! The one definition of a drivable plan ([`crate::model::drivability`]): the runs of
//! a strategy, whether they meet the minimum action and the pulse cap, the time
//! margin a run leaves, and the repair that makes any strategy meet the action
//! rules (the GA's operator). Drivability is not legality ([`super::rules`]): a plan
//! that breaks it is legal, only harder to drive.

use serde::Serialize;

use super::lap::LapSummary;
use crate::model::{Action, Scenario, SegmentRule};

/// A maximal stretch of segments with one action.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct Run {
    pub first_segment: usize,
    pub last_segment: usize,
    pub action: Action,
    /// Every segment of it is free (the driver's choice, not a zone's).
    pub free: bool,
}

impl Run {
    /// Segments in it.
    pub fn segments(&self) -> usize {
        self.last_segment + 1 - self.first_segment
    }

    /// Whether it is a drive pulse: a drive run that begins in a free segment.
    pub fn is_pulse(&self, rules: &[SegmentRule]) -> bool {
        self.action == Action::Drive && rules[self.first_segment] == SegmentRule::Free
    }
}

/// The runs of `z`, in order.
pub fn runs(rules: &[SegmentRule], z: &[Action]) -> Vec<Run> {
    let mut out: Vec<Run> = Vec::new();
    for (k, &a) in z.iter().enumerate() {
        let free = rules.get(k) == Some(&SegmentRule::Free);
        match out.last_mut() {
            Some(r) if r.action == a => {
                r.last_segment = k;
                r.free &= free;
            }
            _ => out.push(Run {
                first_segment: k,
                last_segment: k,
                action: a,
                free,
            }),
        }
    }
    out
}

/// A free run shorter than the minimum action.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ShortRun {
    pub action: Action,
    /// Race distance where it starts and ends, m.
    pub from_m: f64,
    pub to_m: f64,
}

/// How drivable a plan is.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Report {
    /// The race-time limit less the run's time, s (negative: over the limit).
    pub margin_s: f64,
    /// The margin the scenario asks for, s.
    pub required_margin_s: f64,
    /// The minimum action, m, and the free runs shorter than it.
    pub min_action_m: f64,
    pub short_runs: Vec<ShortRun>,
    /// Drive pulses begun in each lap, and the cap.
    pub pulses_per_lap: Vec<usize>,
    pub max_pulses_per_lap: Option<usize>,
    /// Action runs in the whole plan (what the driver has to do).
    pub actions: usize,
    /// The shortest free run, m (None when there is none).
    pub shortest_free_run_m: Option<f64>,
}

impl Report {
    /// Whether the margin is kept (to a millisecond).
    pub fn margin_kept(&self) -> bool {
        self.margin_s >= self.required_margin_s - 1e-3
    }

    /// Whether the pulse cap is kept in every lap.
    pub fn pulses_kept(&self) -> bool {
        self.max_pulses_per_lap
            .is_none_or(|p| self.pulses_per_lap.iter().all(|&n| n <= p))
    }

    /// Whether every drivability choice is kept.
    pub fn is_drivable(&self) -> bool {
        self.margin_kept() && self.short_runs.is_empty() && self.pulses_kept()
    }

    /// The drive pulses per lap, in words: "12", or "10–14" over a race's laps.
    pub fn pulses_range(&self) -> String {
        match (
            self.pulses_per_lap.iter().min(),
            self.pulses_per_lap.iter().max(),
        ) {
            (Some(a), Some(b)) if a != b => format!("{a}–{b}"),
            (Some(a), _) => a.to_string(),
            _ => "-".into(),
        }
    }

    /// What is not kept, in words (empty when drivable).
    pub fn faults(&self) -> Vec<String> {
        let mut out = Vec::new();
        if !self.margin_kept() {
            out.push(format!(
                "time margin {:.1} s, under the {:.1} s asked for",
                self.margin_s, self.required_margin_s
            ));
        }
        if let Some(r) = self.short_runs.first() {
            out.push(format!(
                "{} run(s) shorter than {:.0} m (first: {} from {:.0} to {:.0} m)",
                self.short_runs.len(),
                self.min_action_m,
                r.action.verb(),
                r.from_m,
                r.to_m
            ));
        }
        if !self.pulses_kept() {
            let most = self.pulses_per_lap.iter().max().copied().unwrap_or(0);
            out.push(format!(
                "{most} drive pulses in a lap, over the cap of {}",
                self.max_pulses_per_lap.unwrap_or(0)
            ));
        }
        out
    }
}

/// Drive pulses begun in each lap of `z`.
pub fn pulses_per_lap(scenario: &Scenario, rules: &[SegmentRule], z: &[Action]) -> Vec<usize> {
    let per_lap = scenario.segments_per_lap();
    let mut out = vec![0; scenario.race.laps];
    for r in runs(rules, z).iter().filter(|r| r.is_pulse(rules)) {
        if let Some(n) = out.get_mut(r.first_segment / per_lap) {
            *n += 1;
        }
    }
    out
}

/// The drivability of plan `z` and its run.
pub fn check(scenario: &Scenario, z: &[Action], run: &LapSummary) -> Report {
    let d = scenario.drivability;
    let rules = scenario.segment_rules();
    let min = d.min_run_segments(scenario.limits.segment_m);
    let all = runs(&rules, z);
    let span = |r: &Run| {
        (
            scenario.segment_start_m(r.first_segment),
            scenario.segment_start_m(r.last_segment) + scenario.limits.segment_m,
        )
    };
    let short_runs = all
        .iter()
        .filter(|r| r.free && r.segments() < min)
        .map(|r| {
            let (from_m, to_m) = span(r);
            ShortRun {
                action: r.action,
                from_m,
                to_m,
            }
        })
        .collect();
    let shortest_free_run_m = all
        .iter()
        .filter(|r| r.free)
        .map(|r| r.segments() as f64 * scenario.limits.segment_m)
        .min_by(f64::total_cmp);
    Report {
        margin_s: scenario.race_time_max_s() - run.lap_time_s,
        required_margin_s: d.time_margin_s,
        min_action_m: d.min_action_m,
        short_runs,
        pulses_per_lap: pulses_per_lap(scenario, &rules, z),
        max_pulses_per_lap: d.max_pulses_per_lap,
        actions: all.len(),
        shortest_free_run_m,
    }
}

/// Makes `z` meet the minimum action and the pulse cap of `scenario` (the segment
/// rules stay met). From the start on, every free run shorter than the minimum is
/// lengthened over the segments after it (so a short pulse stays a pulse, long
/// enough to drive); where a zone leaves no room after it, it takes the action of
/// the run before it instead (merging the two). Then, in each lap over the cap, the
/// shortest pulses become coasts. Deterministic; a strategy that already meets
/// the rules is left as it is.
pub fn repair(scenario: &Scenario, rules: &[SegmentRule], z: &mut [Action]) {
    let d = scenario.drivability;
    let min = d.min_run_segments(scenario.limits.segment_m);
    if min > 1 {
        // Short runs are mended from the start on; the search resumes after each
        // one mended, so this ends after at most one pass over the race. A run
        // that cannot be mended (a free gap shorter than the minimum between two
        // zones that both brake at once) is left as it is.
        let mut cursor = 0;
        while let Some(r) = runs(rules, z)
            .into_iter()
            .find(|r| r.first_segment >= cursor && r.free && r.segments() < min)
        {
            cursor = r.first_segment + 1;
            let end = r.first_segment + min;
            let room = end <= z.len()
                && rules[r.last_segment + 1..end]
                    .iter()
                    .all(|x| *x == SegmentRule::Free);
            if room {
                z[r.last_segment + 1..end].fill(r.action);
                continue;
            }
            let before = r.first_segment.checked_sub(1).map(|k| z[k]);
            let fill = match before {
                Some(a) if a != r.action && SegmentRule::Free.allows(a) => a,
                // A zone of the other kind before it (or the race start): the other
                // free action, merging it into the run after.
                _ if r.action == Action::Drive => Action::Coast,
                _ => Action::Drive,
            };
            z[r.first_segment..=r.last_segment].fill(fill);
        }
    }
    if let Some(cap) = d.max_pulses_per_lap {
        let per_lap = scenario.segments_per_lap();
        for lap in 0..scenario.race.laps {
            let mut pulses: Vec<Run> = runs(rules, z)
                .into_iter()
                .filter(|r| r.is_pulse(rules) && r.first_segment / per_lap == lap)
                .collect();
            if pulses.len() <= cap {
                continue;
            }
            // Shortest first; ties by position, so the result is deterministic.
            pulses.sort_by_key(|r| (r.segments(), r.first_segment));
            for r in &pulses[..pulses.len() - cap] {
                z[r.first_segment..=r.last_segment].fill(Action::Coast);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::Drivability;

    fn z(values: &[i8]) -> Vec<Action> {
        Action::list_from_values(values).unwrap()
    }

    #[test]
    fn runs_know_whether_they_are_free() {
        use SegmentRule::*;
        let rules = [Drive, Drive, Free, Free, Free, BrakeZone];
        let r = runs(&rules, &z(&[1, 1, 1, 0, 1, 0]));
        assert_eq!(r.len(), 4);
        assert!(!r[0].free && r[0].segments() == 3);
        assert!(r[1].free && r[1].action == Action::Coast);
        assert!(r[2].free && r[2].is_pulse(&rules));
        assert!(!r[3].free);
    }

    #[test]
    fn repair_leaves_no_short_run_and_keeps_the_segment_rules() {
        let mut s = Scenario::default_embedded();
        s.drivability = Drivability {
            min_action_m: 30.0,
            max_pulses_per_lap: Some(3),
            ..Drivability::NONE
        };
        let rules = s.segment_rules();
        // Alternate every segment where the driver is free.
        let mut plan: Vec<Action> = rules
            .iter()
            .enumerate()
            .map(|(k, r)| match r {
                SegmentRule::Free if k % 2 == 0 => Action::Drive,
                SegmentRule::Free => Action::Coast,
                r => r.actions()[0],
            })
            .collect();
        repair(&s, &rules, &mut plan);
        assert!(plan.iter().zip(&rules).all(|(a, r)| r.allows(*a)));
        let all = runs(&rules, &plan);
        assert!(all.iter().all(|r| !r.free || r.segments() >= 3));
        assert!(pulses_per_lap(&s, &rules, &plan).iter().all(|&n| n <= 3));
        // A plan that meets the rules is left alone.
        let before = plan.clone();
        repair(&s, &rules, &mut plan);
        assert_eq!(plan, before);
    }
}
