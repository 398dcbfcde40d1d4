//! Physics against independent answers: each case is checked
//! against a formula written here, with the constants written here (g = 9.81
//! m/s², the car's numbers read from its file), not against another ecolap
//! output. The lap integrator is second order in the step (the midpoint rule on
//! ½v² over 2 m steps), so its error on these smooth cases is far below the
//! tolerances, which are set by what a wrong law would move (a g of 9.31 m/s²
//! moves the terminal speed on a 0.8 % grade by about 7 %, the distance to a
//! speed by more).

use ecolap::model::track::Track;
use ecolap::model::{Action, Resistance, Scenario};
use ecolap::sim::{BrakeMode, Course, LapEnd, LapStepper, TracePoint, simulate_lap};

mod common;

/// Standard gravity, as the tests know it.
const G_MPS2: f64 = 9.81;

/// The default car on `track`, with `laps` = 1 and no drivability constraint.
fn car_on(track: Track) -> Scenario {
    let mut s = Scenario::default_embedded();
    s.track = track;
    s.drivability = ecolap::model::Drivability::NONE;
    s
}

/// The run's trace of `z`.
fn trace(s: &Scenario, z: &[Action]) -> Vec<TracePoint> {
    let mut tr = Vec::new();
    simulate_lap(
        s,
        &Course::new(s),
        z,
        BrakeMode::Regenerative,
        Some(&mut tr),
    );
    tr
}

/// ∫ f over [a, b] by composite Simpson with `n` (even) intervals.
fn simpson(f: impl Fn(f64) -> f64, a: f64, b: f64, n: usize) -> f64 {
    let h = (b - a) / n as f64;
    let inner: f64 = (1..n)
        .map(|k| f(a + k as f64 * h) * if k % 2 == 1 { 4.0 } else { 2.0 })
        .sum();
    (f(a) + f(b) + inner) * h / 3.0
}

/// Coasting from rest down a constant grade: the car tends to the terminal speed
/// where m·g·grade = A + B·v + C·v², and at every speed it has come the distance
/// s(v) = ∫₀^v m·u / (m·g·grade − F(u)) du.
#[test]
fn coasting_down_a_grade_reaches_the_terminal_speed() {
    let grade = -0.008;
    let s = car_on(common::straight_track(8000, grade));
    let r = s.vehicle.resistance;
    let m = s.vehicle.mass_kg;
    let (a, b, c) = (r.a_n, r.b_n_per_mps, r.c_n_per_mps2);
    let push = m * G_MPS2 * -grade;
    // The positive root of C·v² + B·v + A − push = 0.
    let v_terminal = (-b + (b * b - 4.0 * c * (a - push)).sqrt()) / (2.0 * c);
    let z = vec![Action::Coast; s.segment_count()];
    let tr = trace(&s, &z);
    let last = tr.last().unwrap();
    assert!(last.s_m > 7999.0, "rolled the whole straight");
    // After 8 km (about six of its time constants) it is within 0.5 % of the
    // terminal speed, and below it.
    assert!(
        last.speed_mps < v_terminal && last.speed_mps > 0.995 * v_terminal,
        "{} m/s against a terminal {v_terminal} m/s",
        last.speed_mps
    );
    // The distance-speed curve, every 100 m up to 95 % of the terminal speed.
    let f = |u: f64| a + b * u + c * u * u;
    for p in tr
        .iter()
        .filter(|p| p.speed_mps < 0.95 * v_terminal)
        .step_by(50)
    {
        let s_of_v = simpson(|u| m * u / (push - f(u)), 0.0, p.speed_mps, 400);
        assert!(
            (s_of_v - p.s_m).abs() < 0.01 * p.s_m.max(10.0),
            "at {:.3} m/s: {:.2} m simulated, {s_of_v:.2} m analytic",
            p.speed_mps,
            p.s_m
        );
    }
}

/// Full torque from rest on the flat: the traction is the envelope's flat 40 Nm
/// at the wheel (below 28 km/h), so m·dv/dt = F_t − (A + B·v + C·v²) gives
/// s(v) = ∫ m·u du / (F_t − F(u)) and t(v) = ∫ m du / (F_t − F(u)).
#[test]
fn full_torque_acceleration_follows_the_closed_form() {
    let s = car_on(common::straight_track(200, 0.0));
    let r = s.vehicle.resistance;
    let m = s.vehicle.mass_kg;
    let traction_n = 40.0 / s.vehicle.wheel_radius_m;
    let f = |u: f64| r.a_n + r.b_n_per_mps * u + r.c_n_per_mps2 * u * u;
    let z = vec![Action::Drive; s.segment_count()];
    let tr = trace(&s, &z);
    let v_max = 25.0 / 3.6;
    let mut checked = 0;
    for p in tr
        .iter()
        .filter(|p| p.speed_mps > 1.0 && p.speed_mps < v_max)
    {
        let s_of_v = simpson(|u| m * u / (traction_n - f(u)), 0.0, p.speed_mps, 400);
        let t_of_v = simpson(|u| m / (traction_n - f(u)), 0.0, p.speed_mps, 400);
        assert!(
            (s_of_v - p.s_m).abs() < 0.01 * p.s_m + 0.05,
            "{:.3} m/s: s {} vs {s_of_v}",
            p.speed_mps,
            p.s_m
        );
        assert!(
            (t_of_v - p.t_s).abs() < 0.01 * p.t_s + 0.05,
            "{:.3} m/s: t {} vs {t_of_v}",
            p.speed_mps,
            p.t_s
        );
        checked += 1;
    }
    assert!(checked > 10);
    // And the battery gave the traction's work plus the map's losses: at least
    // the kinetic energy and the road load's work, never less.
    let p = tr.iter().rfind(|p| p.speed_mps < v_max).unwrap();
    let work =
        0.5 * m * p.speed_mps * p.speed_mps + simpson(|x| f(tr_speed(&tr, x)), 0.0, p.s_m, 200);
    assert!(
        p.energy_j > work,
        "{} J drawn for {work} J of work",
        p.energy_j
    );
}

/// The speed of a trace at distance `s_m` (linear between points).
fn tr_speed(tr: &[TracePoint], s_m: f64) -> f64 {
    let i = tr.partition_point(|p| p.s_m < s_m).clamp(1, tr.len() - 1);
    let (a, b) = (tr[i - 1], tr[i]);
    let f = if b.s_m > a.s_m {
        (s_m - a.s_m) / (b.s_m - a.s_m)
    } else {
        0.0
    };
    a.speed_mps + (b.speed_mps - a.speed_mps) * f
}

/// On a circle of radius R the lateral force m·v²/R needs a slip angle
/// F_y / C_α, which tilts the tyre force back by F_y² / C_α: the cornering drag is
/// (m·v²/R)² / C_α at every speed, on top of the straight-line road load.
#[test]
fn cornering_drag_on_a_circle_is_the_slip_angle_drag() {
    let r = Resistance::coast_down(6.0, 0.8, 0.02, 20_000.0);
    let m = 164.5;
    for radius_m in [15.0, 40.0, 120.0] {
        for kmh in [5.0, 15.0, 25.0, 30.0] {
            let v: f64 = kmh / 3.6;
            let lateral_n = m * v * v / radius_m;
            let want = r.a_n
                + r.b_n_per_mps * v
                + r.c_n_per_mps2 * v * v
                + lateral_n * lateral_n / 20_000.0;
            for kappa in [1.0 / radius_m, -1.0 / radius_m] {
                let got = r.force_n(v, kappa, m);
                assert!(
                    (got - want).abs() < 1e-9 * want,
                    "R {radius_m} m, {kmh} km/h: {got} vs {want}"
                );
            }
        }
    }
}

/// One lap of a straight and a constant climb, by hand: full torque from rest,
/// 200 m flat then 200 m at +1 %; the battery's energy is ½m·v² + m·g·Δh + ∫F ds
/// plus the motor's losses as the trace books them (the one term taken from
/// ecolap: the loss map is data, not a law).
#[test]
fn a_straight_and_a_climb_by_hand() {
    let mut track = common::straight_track(400, 0.0);
    // 200 m flat, then 200 m at +1 %.
    for p in track.points.iter_mut() {
        if p.s_m > 200.0 {
            p.elevation_m = 0.01 * (p.s_m - 200.0);
            p.grade = 0.01;
        }
    }
    let s = car_on(track);
    let r = s.vehicle.resistance;
    let m = s.vehicle.mass_kg;
    let z = vec![Action::Drive; s.segment_count()];
    let tr = trace(&s, &z);
    let end = tr.last().unwrap();
    assert!(end.s_m > 399.0);
    let road_j = simpson(
        |x| {
            let v = tr_speed(&tr, x);
            r.a_n + r.b_n_per_mps * v + r.c_n_per_mps2 * v * v
        },
        0.0,
        end.s_m,
        800,
    );
    let climb_j = m * G_MPS2 * 0.01 * (end.s_m - 200.0);
    let kinetic_j = 0.5 * m * end.speed_mps * end.speed_mps;
    let by_hand = kinetic_j + climb_j + road_j + end.motor_loss_j;
    assert!(
        (end.energy_j - by_hand).abs() < 0.002 * end.energy_j,
        "{} J drawn, {by_hand} J by hand (kinetic {kinetic_j}, climb {climb_j}, road {road_j})",
        end.energy_j
    );
}

/// Braking with a constant torque T through a generator of constant efficiency η,
/// with no road load: the deceleration is T/(r·m), so from v₀ to v₁ the car
/// brakes over (v₀² − v₁²)·r·m/(2T) in (v₀ − v₁)·r·m/T, and the battery gets η
/// of the braking work (T/r)·distance.
#[test]
fn constant_torque_braking_through_a_constant_efficiency_generator() {
    use ecolap::model::interp::{Axis, Grid};
    use ecolap::model::powertrain::LossMap;
    use ecolap::model::scenario::BrakingTorque;
    use ecolap::sim::{BrakingSetup, simulate_braking};
    let mut s = Scenario::default_embedded();
    s.vehicle.resistance = s.vehicle.resistance.with_ratio(0.0).unwrap();
    let eta = 0.8;
    // loss = (1 − η)·|T|·ω: bilinear in (ω, |T|), so the map holds it exactly.
    let omegas: Vec<f64> = (0..=40).map(|k| k as f64 * 1.0).collect();
    let torques: Vec<f64> = (0..=10).map(|k| k as f64 * 5.0).collect();
    let values = omegas
        .iter()
        .flat_map(|w| torques.iter().map(move |t| (1.0 - eta) * t * w))
        .collect();
    s.powertrain.generator = LossMap::from_grid(
        Grid::new(
            Axis::new(omegas).unwrap(),
            Axis::new(torques).unwrap(),
            values,
        )
        .unwrap(),
    );
    let t_nm = 12.0;
    s.braking_torque = BrakingTorque::new(&[-t_nm; 13]).unwrap();
    let setup = BrakingSetup::paper(&s);
    let (v0, v1) = (setup.start_speed_mps, setup.end_speed_mps);
    let (m, r) = (s.vehicle.mass_kg, s.vehicle.wheel_radius_m);
    let decel = t_nm / (r * m);
    let distance_m = (v0 * v0 - v1 * v1) / (2.0 * decel);
    let time_s = (v0 - v1) / decel;
    let recovered_j = eta * t_nm / r * distance_m;
    let b = simulate_braking(&s, setup, None);
    assert!(b.stops);
    assert!(
        (b.braking_distance_m - distance_m).abs() < 1e-6 * distance_m,
        "{} vs {distance_m}",
        b.braking_distance_m
    );
    assert!(
        (b.braking_time_s - time_s).abs() < 1e-6 * time_s,
        "{} vs {time_s}",
        b.braking_time_s
    );
    assert!(
        (b.recovered_energy_j - recovered_j).abs() < 1e-6 * recovered_j,
        "{} vs {recovered_j}",
        b.recovered_energy_j
    );
    assert!((b.recovery_efficiency - eta).abs() < 1e-9);
}

/// Independent answer: a car that rolls into the finish's braking zone below the
/// hand-over speed (3 km/h) is stopped by the hydraulic brake from its own speed
/// v₀: v₀²/(2a) further on, after v₀/a, the brake's work its kinetic energy.
#[test]
fn a_car_entering_the_braking_zone_below_the_hand_over_speed_stops_from_its_own_speed() {
    let s = car_on(common::straight_track(400, 0.0));
    let course = Course::new(&s);
    let stepper = LapStepper::new(&s, &course, BrakeMode::Regenerative);
    let i = course
        .s_m
        .partition_point(|&x| x < s.brake_zone_start_m() + 1e-9);
    let (s0, v0) = (course.s_m[i], 0.5);
    assert!(v0 < s.vehicle.brake_handover_speed_mps());
    let mut st = stepper.state_at(v0, s0);
    assert!(stepper.advance(&mut st, i, Action::Coast, &mut None));
    assert_eq!(st.end, Some(LapEnd::Stopped));
    let a = s.vehicle.hydraulic_decel_mps2;
    assert!(
        (st.s_m - (s0 + v0 * v0 / (2.0 * a))).abs() < 1e-9,
        "{}",
        st.s_m
    );
    assert!((st.t_s - v0 / a).abs() < 1e-9, "{}", st.t_s);
    let kinetic_j = 0.5 * s.vehicle.mass_kg * v0 * v0;
    let work_j = stepper.summary(&st).hydraulic_work_j;
    assert!((work_j - kinetic_j).abs() < 1e-9, "{work_j} J");
}
