//! The physics held to account: energy balances, closed-form coast-downs, the
//! tracks, the lap rules and the calibration against the paper.

use ecolap::model::scenario::BrakingTorque;
use ecolap::model::track::Track;
use ecolap::model::{Resistance, Scenario};
use ecolap::opt::heuristic::best_pulse_and_glide;
use ecolap::sim::rules::Shortfalls;
use ecolap::sim::{
    Action, BrakeMode, BrakingSetup, Course, LapEnd, simulate_braking, simulate_lap,
};
use ecolap::units::kmh_to_mps;

mod common;

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs().max(1e-12)
}

/// Self-consistency: the run's braking plus resistance work against its own kinetic-energy drop.
#[test]
fn braking_energy_balance_closes() {
    let mut s = Scenario::default_embedded();
    for torque in [-5.0, -12.0, -20.0, -35.0] {
        s.braking_torque = BrakingTorque::new(&[torque; 13]).unwrap();
        let r = simulate_braking(&s, BrakingSetup::paper(&s), None);
        assert!(r.stops);
        let work = r.braking_work_j + r.resistance_work_j;
        assert!(
            rel(work, r.kinetic_energy_j) < 1e-3,
            "{work} vs {}",
            r.kinetic_energy_j
        );
        assert!(r.recovered_energy_j < r.braking_work_j);
    }
}

/// Independent answer: the closed form s = m(v0² − v1²)/2F, t = m(v0 − v1)/F under a constant F.
#[test]
fn braking_coast_down_under_constant_force_matches_closed_form() {
    let mut s = Scenario::default_embedded();
    s.vehicle.resistance = Resistance::coast_down(12.0, 0.0, 0.0, 1e4);
    s.braking_torque = BrakingTorque::new(&[0.0; 13]).unwrap();
    let setup = BrakingSetup::paper(&s);
    let r = simulate_braking(&s, setup, None);
    let m = s.vehicle.mass_kg;
    let (v0, v1) = (setup.start_speed_mps, setup.end_speed_mps);
    assert!(rel(r.braking_distance_m, m * (v0 * v0 - v1 * v1) / (2.0 * 12.0)) < 1e-9);
    assert!(rel(r.braking_time_s, m * (v0 - v1) / 12.0) < 1e-9);
    assert_eq!(r.recovered_energy_j, 0.0);
}

/// Self-consistency: the whole run against the sum of its two halves (a 2× finer quadrature).
#[test]
fn braking_quadrature_is_converged() {
    let s = Scenario::default_embedded();
    let coarse = simulate_braking(&s, BrakingSetup::paper(&s), None);
    // Split the run at a speed node and add the halves: the quadrature on each half
    // uses STEPS intervals too, so the sum is a 2× finer integration.
    let mid = kmh_to_mps(16.5);
    let a = simulate_braking(
        &s,
        BrakingSetup {
            start_speed_mps: kmh_to_mps(30.0),
            end_speed_mps: mid,
        },
        None,
    );
    let b = simulate_braking(
        &s,
        BrakingSetup {
            start_speed_mps: mid,
            end_speed_mps: kmh_to_mps(3.0),
        },
        None,
    );
    let fine = a.recovered_energy_j + b.recovered_energy_j;
    assert!(
        rel(coarse.recovered_energy_j, fine) < 5e-4,
        "{} vs {fine}",
        coarse.recovered_energy_j
    );
    assert!(
        rel(
            coarse.braking_distance_m,
            a.braking_distance_m + b.braking_distance_m
        ) < 5e-4
    );
}

/// Independent answer: with no decelerating force the car never stops (Newton's first law).
#[test]
fn braking_with_no_decelerating_force_never_stops() {
    let mut s = Scenario::default_embedded();
    s.vehicle.resistance = s.vehicle.resistance.with_ratio(0.0).unwrap();
    s.braking_torque = BrakingTorque::new(&[0.0; 13]).unwrap();
    assert!(!simulate_braking(&s, BrakingSetup::paper(&s), None).stops);
}

/// Independent answer: the closed form v² = 2(F − A)s/m and t = v/a on a flat straight.
#[test]
fn lap_acceleration_under_constant_force_matches_closed_form() {
    // Flat straight, constant drive torque (below the envelope's fade) and constant
    // resistance: v² = 2·(F − A)/m·s.
    let mut s = Scenario::default_embedded();
    s.track = common::straight_track(30, 0.0);
    s.vehicle.resistance = Resistance::coast_down(10.0, 0.0, 0.0, 1e4);
    let course = Course::new(&s);
    let z = vec![Action::Drive; s.segment_count()];
    let r = simulate_lap(&s, &course, &z, BrakeMode::Regenerative, None);
    let f = 40.0 / s.vehicle.wheel_radius_m;
    let a = (f - 10.0) / s.vehicle.mass_kg;
    let v_expected = (2.0 * a * 30.0).sqrt();
    assert!(
        v_expected < kmh_to_mps(28.0),
        "test stays below the envelope fade"
    );
    assert!(
        rel(r.final_speed_mps, v_expected) < 1e-9,
        "{} vs {v_expected}",
        r.final_speed_mps
    );
    assert!(rel(r.lap_time_s, v_expected / a) < 1e-6);
    assert_eq!(r.end, LapEnd::Finished);
}

/// Self-consistency: final kinetic energy against the lap's own work terms; battery > wheel work.
#[test]
fn lap_energy_balance_closes() {
    let s = Scenario::default_embedded();
    let course = Course::new(&s);
    for brake in [BrakeMode::Regenerative, BrakeMode::Hydraulic] {
        let z = best_pulse_and_glide(&s, &course, brake).into_actions();
        let r = simulate_lap(&s, &course, &z, brake, None);
        let ke = 0.5 * s.vehicle.mass_kg * r.final_speed_mps * r.final_speed_mps;
        let balance = r.traction_work_j
            - r.resistance_work_j
            - r.hydraulic_work_j
            - r.potential_energy_change_j;
        assert!(
            (ke - balance).abs() < 1e-3 * r.traction_work_j.abs(),
            "{brake:?}: KE {ke} vs work {balance}"
        );
        assert!(
            r.drive_energy_j > r.traction_work_j.max(0.0),
            "losses make the battery pay more than the wheel gets"
        );
    }
}

/// Independent answer: coasting up a 2 % grade after 40 m of drive, the car stalls before 400 m.
#[test]
fn climb_stall_is_reported() {
    let mut s = Scenario::default_embedded();
    s.track = common::straight_track(400, 0.02);
    let course = Course::new(&s);
    let mut z = vec![Action::Coast; s.segment_count()];
    z[..4].fill(Action::Drive);
    let r = simulate_lap(&s, &course, &z, BrakeMode::Regenerative, None);
    match r.end {
        LapEnd::Stalled { s_m } => assert!(s_m > 40.0 && s_m < 400.0, "stalled at {s_m}"),
        other => panic!("expected a stall, got {other:?}"),
    }
    assert!(!Shortfalls::of(&s, &r).is_legal());
    assert!(r.lap_time_s.is_finite());
}

/// Independent answer: the track data: a closed, clockwise (−360°) 2312 m eco lap that starts on
/// the 4547.9 m GP course, 232 segments.
#[test]
fn eco_lap_is_2312_m_and_closed() {
    let t = Track::load("assen_eco").unwrap();
    assert!((t.length_m() - 2312.0).abs() <= 1.0, "{}", t.length_m());
    assert!(t.closed);
    let (a, b) = (t.points[0], t.points[t.points.len() - 1]);
    assert!((a.x_m - b.x_m).hypot(a.y_m - b.y_m) < 0.01);
    assert!(
        t.points
            .windows(2)
            .all(|w| w[1].s_m - w[0].s_m <= 1.0 + 1e-6)
    );
    let turn: f64 = t
        .points
        .windows(2)
        .map(|w| ecolap::model::geometry::wrap_pi(w[1].heading_rad - w[0].heading_rad))
        .sum();
    assert!(
        (turn.to_degrees() + 360.0).abs() < 1.0,
        "clockwise loop, total turn {}",
        turn.to_degrees()
    );
    let gp = Track::load("assen_gp").unwrap();
    assert!((gp.length_m() - 4547.9).abs() < 1.0);
    // The lap starts on the GP course: the first kilometre is the same road.
    for p in t.points.iter().step_by(100).take(10) {
        let q = gp.sample_at(p.s_m);
        assert!((p.x_m - q.x_m).hypot(p.y_m - q.y_m) < 0.5);
    }
    assert_eq!(Scenario::default_embedded().segment_count(), 232);
}

/// Independent answer: regeneration recovers energy and costs less than friction braking, which
/// recovers none; the rule check is ecolap's own.
#[test]
fn default_strategy_meets_the_rules_and_regen_saves_energy() {
    let s = Scenario::default_embedded();
    let course = Course::new(&s);
    let z = best_pulse_and_glide(&s, &course, BrakeMode::Regenerative).into_actions();
    let with = simulate_lap(&s, &course, &z, BrakeMode::Regenerative, None);
    let without = simulate_lap(&s, &course, &z, BrakeMode::Hydraulic, None);
    assert!(Shortfalls::of(&s, &with).is_legal(), "{with:?}");
    assert!(with.recovered_energy_j > 0.0);
    assert_eq!(without.recovered_energy_j, 0.0);
    assert!(with.energy_j < without.energy_j);
}

/// Self-consistency: the 2 m step against a 1 m step (step halving converges).
#[test]
fn lap_integration_is_converged() {
    let s = Scenario::default_embedded();
    let z = best_pulse_and_glide(&s, &Course::new(&s), BrakeMode::Regenerative).into_actions();
    // Halving the step (one 1 m track sample per step) moves the result by little:
    // the 2 m default is converged to well under 0.5 %.
    let coarse = simulate_lap(&s, &Course::new(&s), &z, BrakeMode::Regenerative, None);
    let fine = simulate_lap(
        &s,
        &Course::with_max_step(&s, 1.0),
        &z,
        BrakeMode::Regenerative,
        None,
    );
    assert!(Course::new(&s).ds_m.iter().all(|d| *d <= 2.0 + 0.1));
    assert!(Course::new(&s).ds_m.len() < Course::with_max_step(&s, 1.0).ds_m.len() * 6 / 10);
    assert!(
        rel(coarse.energy_j, fine.energy_j) < 5e-3,
        "{} vs {}",
        coarse.energy_j,
        fine.energy_j
    );
    assert!(rel(coarse.lap_time_s, fine.lap_time_s) < 5e-3);
    assert!((coarse.distance_m - fine.distance_m).abs() < 0.2);
}

/// The energy ledger: its eight loss terms, each computed on its own
/// from the trace and the track, close on the simulator's net energy within 0.1 %,
/// with and without regen, on a lap, a race with a stop, the GP course and a
/// drive-efficiency scale; per lap and per segment they add up to the whole; the
/// recovered term is the simulator's.
/// Self-consistency: the ledger's terms against the simulator's own energy totals.
#[test]
fn the_energy_ledger_closes_on_the_net_energy() {
    use ecolap::sim::ledger::{lap_ledgers, ledger, segment_ledgers};
    let mut scaled = Scenario::default_embedded();
    scaled.vehicle.drive_efficiency_scale = 0.9;
    let mut gp = Scenario::default_embedded();
    gp.track = ecolap::model::Track::builtin("assen_gp").unwrap().unwrap();
    let cases = [
        ("lap", Scenario::default_embedded()),
        ("race with a stop", {
            let mut r = Scenario::default_embedded();
            r.race.laps = 3;
            r.race.stops_m = vec![1200.0];
            r
        }),
        ("GP course", gp),
        ("drive efficiency 0.9", scaled),
    ];
    for (name, s) in cases {
        for brake in [BrakeMode::Regenerative, BrakeMode::Hydraulic] {
            let z = best_pulse_and_glide(&s, &Course::new(&s), brake).into_actions();
            let mut tr = Vec::new();
            let sum = simulate_lap(&s, &Course::new(&s), &z, brake, Some(&mut tr));
            let l = ledger(&s, &tr);
            let gap = (l.net_j() - sum.energy_j).abs() / sum.energy_j;
            assert!(
                gap < 1e-3,
                "{name}, {brake:?}: {} J vs {} J",
                l.net_j(),
                sum.energy_j
            );
            assert!((l.recovered_j - sum.recovered_energy_j).abs() < 1e-6 * sum.drive_energy_j);
            assert!(
                (l.net_j() + l.recovered_j - sum.drive_energy_j).abs() < 1e-3 * sum.drive_energy_j,
                "{name}: the terms and the recovered energy make the drive energy"
            );
            if brake == BrakeMode::Hydraulic {
                assert_eq!(l.generator_loss_j, 0.0);
                assert_eq!(l.recovered_j, 0.0);
                assert!(l.friction_brake_j > 0.0);
            } else {
                assert!(
                    l.generator_loss_j > 0.0 && l.recovered_j > 0.0,
                    "{name}: {l:?}"
                );
            }
            // Every term a loss (the climb aside), the road load the largest.
            for (term, j) in l.terms() {
                assert!(term == "net climb" || j >= -1e-6, "{name}: {term} {j}");
            }
            assert!(l.rolling_j > l.aerodynamic_j && l.aerodynamic_j > 0.0);
            let laps: f64 = lap_ledgers(&s, &tr).iter().map(|x| x.net_j()).sum();
            assert!(
                (laps - l.net_j()).abs() < 1e-6 * l.net_j().abs(),
                "{name}: per lap"
            );
            let segs = segment_ledgers(&s, &z, &tr);
            let by_seg: f64 = segs.iter().map(|g| g.ledger.net_j()).sum();
            let drawn: f64 = segs.iter().map(|g| g.net_electric_j).sum();
            assert!(
                (by_seg - l.net_j()).abs() < 1e-6 * l.net_j().abs(),
                "{name}: per segment"
            );
            assert!((drawn - sum.energy_j).abs() < 1e-6 * sum.energy_j.abs());
        }
    }
}

/// Wind: calm air is today's model to the bit (a self-consistency
/// check of the switch: any direction of a zero wind takes the calm code path);
/// a headwind along the
/// longest straight costs more aerodynamic work there than the same wind behind;
/// a steady wind over the closed lap costs more than calm air, from every
/// direction, for the same plan and for the DP's optimum.
/// Independent answer: a headwind costs over 1.5× a tailwind's aerodynamic work, and a steady wind
/// from any direction costs more than calm air over a closed lap.
#[test]
fn wind_acts_on_the_air_speed_along_the_heading() {
    use ecolap::model::Weather;
    use ecolap::sim::ledger::segment_ledgers;
    let calm = Scenario::default_embedded();
    let z =
        best_pulse_and_glide(&calm, &Course::new(&calm), BrakeMode::Regenerative).into_actions();
    let run = |s: &Scenario| {
        let mut tr = Vec::new();
        let sum = simulate_lap(
            s,
            &Course::new(s),
            &z,
            BrakeMode::Regenerative,
            Some(&mut tr),
        );
        (sum, tr)
    };
    let (calm_run, _) = run(&calm);
    let mut still = calm.clone();
    still.weather = Weather {
        wind_speed_mps: 0.0,
        wind_from_deg: 123.0,
        ..Weather::default()
    };
    assert_eq!(
        run(&still).0.energy_j.to_bits(),
        calm_run.energy_j.to_bits()
    );
    assert!(Course::new(&still).headwind_mps.iter().all(|&w| w == 0.0));

    // The longest straight: the longest stretch whose heading stays within 3°.
    let pts = &calm.track.points;
    let (mut best, mut start) = ((0, 0), 0);
    for i in 1..pts.len() {
        let turn = (pts[i].heading_rad - pts[start].heading_rad + std::f64::consts::PI)
            .rem_euclid(std::f64::consts::TAU)
            - std::f64::consts::PI;
        if turn.abs() > 3f64.to_radians() {
            start = i;
        }
        if i - start > best.1 - best.0 {
            best = (start, i);
        }
    }
    let (a_m, b_m) = (pts[best.0].s_m, pts[best.1].s_m);
    assert!(b_m - a_m > 200.0, "{a_m}..{b_m}");
    let heading = pts[(best.0 + best.1) / 2].heading_rad;
    // Meteorological direction the car drives into: the wind from ahead.
    let ahead_deg = (90.0 - heading.to_degrees()).rem_euclid(360.0);
    let aero_on_straight = |from_deg: f64| {
        let mut s = calm.clone();
        s.weather = Weather {
            wind_speed_mps: 3.0,
            wind_from_deg: from_deg,
            ..Weather::default()
        };
        let (_, tr) = run(&s);
        segment_ledgers(&s, &z, &tr)
            .iter()
            .filter(|g| g.from_m >= a_m && g.to_m <= b_m)
            .map(|g| g.ledger.aerodynamic_j)
            .sum::<f64>()
    };
    let (head, tail) = (
        aero_on_straight(ahead_deg),
        aero_on_straight(ahead_deg + 180.0),
    );
    assert!(
        head > 1.5 * tail,
        "on the straight {a_m:.0}–{b_m:.0} m: {head:.1} J against {tail:.1} J"
    );

    // A steady wind over the closed lap, from every direction.
    let dp_calm =
        ecolap::opt::dp::optimize_strategy_dp(&calm, BrakeMode::Regenerative, &Default::default());
    for k in 0..8 {
        let mut s = calm.clone();
        s.weather = Weather {
            wind_speed_mps: 3.0,
            wind_from_deg: 45.0 * k as f64,
            ..Weather::default()
        };
        let e = run(&s).0.energy_j;
        assert!(
            e > calm_run.energy_j,
            "from {}°: {e} J against {} J calm",
            45 * k,
            calm_run.energy_j
        );
        if k % 2 == 0 {
            let dp = ecolap::opt::dp::optimize_strategy_dp(
                &s,
                BrakeMode::Regenerative,
                &Default::default(),
            );
            assert!(dp.feasible);
            assert!(
                dp.summary.energy_j > dp_calm.summary.energy_j,
                "DP from {}°",
                45 * k
            );
        }
    }
}

/// Self-consistency, over random plans: the lap integrator's energy
/// balance closes to rounding for 300 seeded random strategies on the lap, a
/// race with a stop and the GP course, whatever they do (stall, miss the stop,
/// cross the line too fast); `simulate_lap` asserts the same in debug builds.
#[test]
fn the_energy_balance_closes_for_random_plans() {
    use ecolap::sim::lap::energy_balance_tolerance_j;
    use rand::{Rng, SeedableRng};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
    let mut race = Scenario::default_embedded();
    race.race.laps = 2;
    race.race.stops_m = vec![1200.0];
    let mut gp = Scenario::default_embedded();
    gp.track = Track::builtin("assen_gp").unwrap().unwrap();
    for s in [Scenario::default_embedded(), race, gp] {
        let course = Course::new(&s);
        for k in 0..100 {
            let p_drive = rng.random_range(0.05..0.6);
            let z: Vec<Action> = (0..s.segment_count())
                .map(|_| {
                    let u: f64 = rng.random();
                    if u < p_drive {
                        Action::Drive
                    } else if u < p_drive + 0.05 {
                        Action::Brake
                    } else {
                        Action::Coast
                    }
                })
                .collect();
            let brake = if k % 2 == 0 {
                BrakeMode::Regenerative
            } else {
                BrakeMode::Hydraulic
            };
            let r = simulate_lap(&s, &course, &z, brake, None);
            let e = r.energy_balance_residual_j(s.vehicle.mass_kg);
            assert!(
                e.abs() <= energy_balance_tolerance_j(r.traction_work_j),
                "plan {k}: {e} J"
            );
        }
    }
}
