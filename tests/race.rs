//! Race rules: several laps (the speed at a lap line carries into the next lap) and
//! mandatory stops within a lap, in the simulator and in both optimisers.

use ecolap::model::{Scenario, SegmentRule};
use ecolap::opt::dp::{DpSettings, optimize_strategy_dp};
use ecolap::opt::heuristic::best_pulse_and_glide;
use ecolap::opt::strategy::{StrategyProblem, optimize_strategy_ga, strategy_settings};
use ecolap::sim::drivable;
use ecolap::sim::rules::Shortfalls;
use ecolap::sim::{Action, BrakeMode, Course, LapEnd, TracePoint, lap_splits, simulate_lap};

const N: usize = 232;

mod common;
use common::race;

/// Every value of `z` is allowed by its segment's rule.
fn obeys_rules(s: &Scenario, z: &[Action]) {
    let rules = s.segment_rules();
    assert_eq!(z.len(), rules.len());
    for (k, (a, r)) in z.iter().zip(&rules).enumerate() {
        assert!(r.allows(*a), "z[{k}] = {a:?} under {r:?}");
    }
}

fn balance_closes(s: &Scenario, r: &ecolap::sim::LapSummary) {
    let ke = 0.5 * s.vehicle.mass_kg * r.final_speed_mps * r.final_speed_mps;
    let work =
        r.traction_work_j - r.resistance_work_j - r.hydraulic_work_j - r.potential_energy_change_j;
    assert!(
        (ke - work).abs() < 1e-3 * r.traction_work_j.abs(),
        "KE {ke} vs work {work}"
    );
}

/// Independent answer: the rules' segments (40 m start, 1130–1200 m stop zone, flying lap, 684 s).
#[test]
fn segment_rules_follow_the_stops_and_the_laps() {
    let s = race(2, &[1200.0]);
    assert_eq!(s.segment_count(), 2 * N);
    let r = s.segment_rules();
    use SegmentRule::*;
    // Race start: drive 40 m.
    assert!(r[..4].iter().all(|&x| x == Drive));
    assert_eq!(r[4], Free);
    // Stop at 1200 m: braking zone 1130–1200 m, then drive off for 40 m.
    assert!(r[113..120].iter().all(|&x| x == BrakeZone));
    assert_eq!(r[112], Free);
    assert!(r[120..124].iter().all(|&x| x == Drive));
    assert_eq!(r[124], Free);
    // The first lap line is crossed flying: no braking zone, no forced drive.
    assert!(r[225..N].iter().all(|&x| x == Free));
    assert!(r[N..N + 4].iter().all(|&x| x == Free));
    // The second lap's stop, and the finish of the race.
    assert!(r[N + 113..N + 120].iter().all(|&x| x == BrakeZone));
    assert!(r[2 * N - 7..].iter().all(|&x| x == BrakeZone));
    assert_eq!(r[2 * N - 8], Free);
    assert_eq!(s.segment_start_m(N + 120), 2312.0 + 1200.0);
    assert_eq!(s.race_time_max_s(), 2.0 * 342.0);
}

/// Self-consistency: the two-lap trace against the one-lap one, the splits against the trace, and
/// the energy balance; the line speed is only bounded (> 10 km/h).
#[test]
fn speed_carries_across_the_lap_line() {
    let one = Scenario::default_embedded();
    let two = race(2, &[]);
    let (c1, c2) = (Course::new(&one), Course::new(&two));
    // The same first lap, but driving through the last 70 m instead of stopping.
    let mut lap: Vec<Action> =
        best_pulse_and_glide(&one, &c1, BrakeMode::Regenerative).into_actions();
    lap[225..].fill(Action::Coast);
    lap[200..225].fill(Action::Drive);
    let mut z2 = lap.clone();
    z2.extend(best_pulse_and_glide(&one, &c1, BrakeMode::Regenerative).into_actions());
    z2[N..N + 4].fill(Action::Drive);
    obeys_rules(&two, &z2);

    let (mut t1, mut t2): (Vec<TracePoint>, Vec<TracePoint>) = (vec![], vec![]);
    // One lap alone with the same actions (its zone holds only coasting).
    simulate_lap(&one, &c1, &lap, BrakeMode::Regenerative, Some(&mut t1));
    let r2 = simulate_lap(&two, &c2, &z2, BrakeMode::Regenerative, Some(&mut t2));
    // Identical up to the first lap's braking zone, where the single lap may stop.
    for (a, b) in t1.iter().zip(&t2).take_while(|(a, _)| a.s_m < 2250.0) {
        assert_eq!(a.s_m, b.s_m);
        assert!((a.speed_mps - b.speed_mps).abs() < 1e-12);
    }
    // The car crosses the first lap line moving: the samples either side of it.
    let i = t2
        .iter()
        .position(|p| p.s_m >= 2312.0)
        .expect("past the line");
    let (a, b) = (t2[i - 1], t2[i]);
    assert!(a.speed_mps > 2.0 && b.speed_mps > 2.0, "{a:?} {b:?}");
    assert!(b.s_m - a.s_m <= 2.0 + 1e-9, "no gap at the line");
    // The splits read the same line off the trace.
    let f = (2312.0 - a.s_m) / (b.s_m - a.s_m);
    let v_line_kmh = 3.6 * (a.speed_mps + f * (b.speed_mps - a.speed_mps));
    let t_line_s = a.t_s + f * (b.t_s - a.t_s);
    let splits = lap_splits(&t2, two.track.length_m(), 2);
    assert_eq!(splits.len(), 2);
    assert!((splits[0].end_speed_kmh - v_line_kmh).abs() < 1e-9);
    assert!((splits[1].start_speed_kmh - v_line_kmh).abs() < 1e-9);
    assert!((splits[0].time_s - t_line_s).abs() < 1e-9);
    assert!((splits[1].time_s - (r2.lap_time_s - t_line_s)).abs() < 1e-9);
    assert!(v_line_kmh > 10.0);
    assert!(r2.distance_m > 2.0 * 2312.0 - 3.0);
    balance_closes(&two, &r2);
}

/// Independent answer: the car rests at 1197–1200 m; a 10 s dwell adds exactly 10 s and no energy.
#[test]
fn a_mandatory_stop_is_made_booked_and_costs_its_dwell() {
    let mut s = race(1, &[1200.0]);
    let course = Course::new(&s);
    let z = best_pulse_and_glide(&s, &course, BrakeMode::Regenerative).into_actions();
    obeys_rules(&s, &z);
    let mut tr = Vec::new();
    let r = simulate_lap(&s, &course, &z, BrakeMode::Regenerative, Some(&mut tr));
    let v = Shortfalls::of(&s, &r);
    assert!(v.is_legal(), "{v:?}");
    assert_eq!((r.stops_made, r.stops_missed), (1, 0));
    balance_closes(&s, &r);
    // At rest in the stop box before the line, then off again.
    let rest = tr
        .iter()
        .position(|p| p.speed_mps == 0.0 && p.s_m > 1000.0 && p.s_m < 2000.0)
        .expect("the car comes to rest");
    assert!(
        (1197.0..=1200.0).contains(&tr[rest].s_m),
        "{}",
        tr[rest].s_m
    );
    assert!(tr[rest + 3].speed_mps > 0.5, "and drives off");
    assert!(tr[rest + 3].s_m < 1210.0);

    // Standing time counts against the limit and costs no energy.
    s.race.stop_dwell_s = 10.0;
    let r10 = simulate_lap(&s, &course, &z, BrakeMode::Regenerative, None);
    assert!((r10.lap_time_s - r.lap_time_s - 10.0).abs() < 1e-9);
    assert_eq!(r10.energy_j, r.energy_j);
}

/// Independent answer: a car coasting fast through the stop zone misses the stop and is illegal.
#[test]
fn a_missed_stop_breaks_the_rules() {
    let s = race(1, &[1200.0]);
    let course = Course::new(&s);
    let mut z = best_pulse_and_glide(&s, &course, BrakeMode::Regenerative).into_actions();
    // Arrive fast and coast through the zone: the car crosses the line moving.
    z[90..113].fill(Action::Drive);
    z[113..120].fill(Action::Coast);
    let r = simulate_lap(&s, &course, &z, BrakeMode::Regenerative, None);
    assert_eq!((r.stops_made, r.stops_missed), (0, 1));
    assert!(r.stop_missed_speed_kmh > 3.0);
    let v = Shortfalls::of(&s, &r);
    assert!(!v.is_legal());
    assert_eq!(v.stops_missing, 1);
    assert!(v.penalty_j() > 0.0);
    assert_eq!(r.end, LapEnd::Stopped, "the finish itself is still made");
}

/// Independent answer: the race rules (two stops made, ≤ 684 s).
/// The re-run, GA ≤ its seed and DP < GA are self-consistency.
#[test]
fn ga_and_dp_solve_a_two_lap_race_with_a_stop() {
    let s = race(2, &[1200.0]);
    let brake = BrakeMode::Regenerative;
    let course = Course::new(&s);
    // The GA's seed, as its repair makes it drivable.
    let mut seed_z = best_pulse_and_glide(&s, &course, brake).into_actions();
    drivable::repair(&s, &s.segment_rules(), &mut seed_z);
    let problem = StrategyProblem::new(&s, &course, brake);
    let seed_cost = problem.cost_of(&simulate_lap(&s, &course, &seed_z, brake, None));
    let ga = optimize_strategy_ga(
        &s,
        brake,
        &strategy_settings(120, 30, 3, s.segment_count()),
        None,
        |_| {},
    );
    let dp = optimize_strategy_dp(&s, brake, &DpSettings::default());
    for (name, z, r, feasible) in [
        ("GA", &ga.z, &ga.summary, ga.feasible),
        ("DP", &dp.z, &dp.summary, dp.feasible),
    ] {
        assert!(feasible, "{name}");
        obeys_rules(&s, z);
        let v = Shortfalls::of(&s, r);
        assert!(v.is_legal(), "{name}: {v:?}");
        assert_eq!(r.stops_made, 2, "{name}");
        assert!(r.lap_time_s <= 684.0, "{name}");
        let d = drivable::check(&s, z, r);
        assert!(d.is_drivable(), "{name}: {:?}", d.faults());
        // The reported summary is the re-run of the strategy.
        assert_eq!(*r, simulate_lap(&s, &course, z, brake, None), "{name}");
    }
    assert!(
        problem.cost_of(&ga.summary) <= seed_cost,
        "GA keeps its seed"
    );
    assert!(
        dp.summary.energy_j < ga.summary.energy_j,
        "DP {} vs GA {}",
        dp.summary.energy_j,
        ga.summary.energy_j
    );
}

/// Independent answer: a flying lap (not from rest, not to a stop) costs less than a standing lap.
#[test]
fn flying_laps_cost_less_than_a_standing_lap() {
    let brake = BrakeMode::Regenerative;
    let single = optimize_strategy_dp(&race(1, &[]), brake, &DpSettings::default());
    let s3 = race(3, &[]);
    let three = optimize_strategy_dp(&s3, brake, &DpSettings::default());
    assert!(single.feasible && three.feasible);
    let mut tr = Vec::new();
    simulate_lap(&s3, &Course::new(&s3), &three.z, brake, Some(&mut tr));
    let splits = lap_splits(&tr, s3.track.length_m(), 3);
    // The middle lap neither starts from rest nor stops at its end.
    assert!(splits[1].start_speed_kmh > 10.0 && splits[1].end_speed_kmh > 10.0);
    assert!(
        splits[1].energy_j < single.summary.energy_j,
        "flying lap {} J vs standing lap {} J",
        splits[1].energy_j,
        single.summary.energy_j
    );
    assert!(three.summary.energy_j < 3.0 * single.summary.energy_j);
    assert!(three.summary.lap_time_s <= 3.0 * 342.0);
}

/// Independent answer: 2 laps and a stop in 400 s are beyond the car; both optimisers say so.
#[test]
fn an_impossible_race_time_is_infeasible() {
    let mut s = race(2, &[1200.0]);
    s.race.time_max_s = Some(400.0);
    let dp = optimize_strategy_dp(&s, BrakeMode::Regenerative, &DpSettings::default());
    assert!(!dp.feasible);
    let ga = optimize_strategy_ga(
        &s,
        BrakeMode::Regenerative,
        &strategy_settings(60, 5, 1, s.segment_count()),
        None,
        |_| {},
    );
    assert!(!ga.feasible);
    assert!(Shortfalls::of(&s, &ga.summary).time_over_s > 0.0);
}

/// Independent answer: a stop line at d m ends a step exactly and the stop is made; Δh is exact.
#[test]
fn stops_between_track_samples_are_step_boundaries_and_are_made() {
    for d in [800.0, 1200.0, 1730.0] {
        let s = race(1, &[d]);
        let course = Course::new(&s);
        // The line ends the last step of its segment exactly.
        let k = (d / 10.0) as usize - 1;
        let last_step = course.segment_first_step[k + 1] - 1;
        assert_eq!(course.step_end_m(last_step), d);
        assert_eq!(course.s_m[last_step + 1], d);
        // A line that already falls on a step boundary is not cut again: no step
        // has zero length.
        assert!(course.ds_m.iter().all(|&ds| ds > 1e-6), "{d} m");
        let dh: f64 = course.dh_m.iter().sum();
        let track_dh = s.track.points.last().unwrap().elevation_m - s.track.points[0].elevation_m;
        assert!((dh - track_dh).abs() < 1e-9, "the cut keeps Δh exact");
        for brake in [BrakeMode::Regenerative, BrakeMode::Hydraulic] {
            let z = best_pulse_and_glide(&s, &course, brake).into_actions();
            obeys_rules(&s, &z);
            let r = simulate_lap(&s, &course, &z, brake, None);
            assert_eq!((r.stops_made, r.stops_missed), (1, 0), "{d} m, {brake:?}");
            assert!(
                Shortfalls::of(&s, &r).is_legal(),
                "{d} m, {brake:?}: {:?}",
                Shortfalls::of(&s, &r)
            );
        }
    }
    let s = race(1, &[800.0]);
    let dp = optimize_strategy_dp(&s, BrakeMode::Hydraulic, &DpSettings::default());
    assert!(dp.feasible);
    assert_eq!(dp.summary.stops_made, 1);
}

/// Independent answer: a stop line that already falls on a step boundary (a
/// straight track sampled every metre, a stop at 300 m) is a boundary once, with
/// no zero-length step beside it.
#[test]
fn a_stop_line_on_a_step_boundary_is_not_cut_again() {
    let mut s = Scenario::default_embedded();
    s.track = common::straight_track(600, 0.0);
    s.race.stops_m = vec![300.0];
    let course = Course::new(&s);
    assert_eq!(course.s_m.iter().filter(|&&x| x == 300.0).count(), 1);
    assert!(course.ds_m.iter().all(|&ds| ds > 1e-6));
    assert!((course.ds_m.iter().sum::<f64>() - 600.0).abs() < 1e-9);
}
