//! Benchmarks: one braking run (and one run of the braking GA's quadrature), one
//! lap run, one 7-lap race with a stop per lap, the full 10-attempt braking
//! optimisation (population 260), the strategy GA (580 × 100 generations) and DP
//! on one lap, the DP on the 7-lap race, and the robustness Monte Carlo (10 000
//! runs of the lap), and the re-plan of the laps left of the 7-lap race.
//! `cargo bench --bench sim`.

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use ecolap::model::{Race, Scenario};
use ecolap::opt::bands::{band_settings, optimize_strategy_bands};
use ecolap::opt::braking::optimize_braking;
use ecolap::opt::dp::{DpSettings, optimize_strategy_dp};
use ecolap::opt::ga::GaSettings;
use ecolap::opt::heuristic::best_pulse_and_glide;
use ecolap::opt::strategy::{optimize_strategy_ga, strategy_settings};
use ecolap::sim::{
    BrakeMode, BrakingQuadrature, BrakingSetup, Course, simulate_braking, simulate_lap,
};

/// The binary's allocator ([`mimalloc`]), so the figures are what the app and
/// the command line see.
#[global_allocator]
static ALLOCATOR: mimalloc::MiMalloc = mimalloc::MiMalloc;

fn runs(c: &mut Criterion) {
    let s = Scenario::default_embedded();
    let setup = BrakingSetup::paper(&s);
    c.bench_function("braking_run", |b| {
        b.iter(|| simulate_braking(black_box(&s), setup, None))
    });
    // The braking GA's cost: one run of the quadrature for 13 node torques.
    let quadrature = BrakingQuadrature::new(&s.vehicle, &s.powertrain, setup);
    let torque_nm: [f64; 13] = std::array::from_fn(|i| -4.0 * i as f64);
    c.bench_function("braking_quadrature_run", |b| {
        b.iter(|| quadrature.run(black_box(&torque_nm)))
    });
    let course = Course::new(&s);
    let z = best_pulse_and_glide(&s, &course, BrakeMode::Regenerative).into_actions();
    c.bench_function("lap_run", |b| {
        b.iter(|| {
            simulate_lap(
                black_box(&s),
                &course,
                black_box(&z),
                BrakeMode::Regenerative,
                None,
            )
        })
    });
    let r = race_7_laps();
    let course = Course::new(&r);
    let z = best_pulse_and_glide(&r, &course, BrakeMode::Regenerative).into_actions();
    c.bench_function("race_run_7_laps_1_stop", |b| {
        b.iter(|| {
            simulate_lap(
                black_box(&r),
                &course,
                black_box(&z),
                BrakeMode::Regenerative,
                None,
            )
        })
    });
}

/// 7 laps of Assen within 7 × 342 s, with a mandatory stop at 1200 m in every lap.
fn race_7_laps() -> Scenario {
    let mut s = Scenario::default_embedded();
    s.race = Race {
        laps: 7,
        stops_m: vec![1200.0],
        ..Race::default()
    };
    s
}

fn optimisation(c: &mut Criterion) {
    let s = Scenario::default_embedded();
    let setup = BrakingSetup::paper(&s);
    let mut g = c.benchmark_group("optimisation");
    g.sample_size(10);
    g.bench_function("braking_ga_10_attempts_pop_260", |b| {
        b.iter(|| {
            optimize_braking(
                &s.vehicle,
                &s.powertrain,
                setup,
                &GaSettings::new(260, 1),
                10,
                None,
                |_, _| {},
            )
        })
    });
    g.bench_function("strategy_ga_pop_580_100_generations", |b| {
        b.iter(|| {
            optimize_strategy_ga(
                &s,
                BrakeMode::Regenerative,
                &strategy_settings(580, 100, 1, 232),
                None,
                |_| {},
            )
        })
    });
    g.bench_function("strategy_ga_bands", |b| {
        b.iter(|| {
            optimize_strategy_bands(
                &s,
                BrakeMode::Regenerative,
                &band_settings(580, 100, 1),
                None,
                |_| {},
            )
        })
    });
    // The default scenario asks for drivable plans (3 s margin, 30 m actions); the
    // unconstrained runs are the paper's problem.
    let free = s.unconstrained();
    g.bench_function("strategy_dp_speed_step_0_01", |b| {
        b.iter(|| optimize_strategy_dp(&s, BrakeMode::Regenerative, &DpSettings::default()))
    });
    g.bench_function("strategy_dp_unconstrained", |b| {
        b.iter(|| optimize_strategy_dp(&free, BrakeMode::Regenerative, &DpSettings::default()))
    });
    let r = race_7_laps();
    let r_free = r.unconstrained();
    g.bench_function("race_dp_7_laps_1_stop", |b| {
        b.iter(|| optimize_strategy_dp(&r, BrakeMode::Regenerative, &DpSettings::default()))
    });
    g.bench_function("race_dp_7_laps_1_stop_unconstrained", |b| {
        b.iter(|| optimize_strategy_dp(&r_free, BrakeMode::Regenerative, &DpSettings::default()))
    });
    g.finish();
}

/// The default lap's DP plan driven 10 000 times with the default spreads
/// (`ecolap robustness`'s Monte Carlo, less its DP solve).
fn robustness(c: &mut Criterion) {
    use ecolap::sim::robustness::{Spreads, drive_plan};
    let s = Scenario::default_embedded();
    let z = optimize_strategy_dp(&s, BrakeMode::Regenerative, &DpSettings::default()).z;
    let mut g = c.benchmark_group("robustness");
    g.sample_size(10);
    g.bench_function("10000_runs", |b| {
        b.iter(|| {
            drive_plan(
                &s,
                BrakeMode::Regenerative,
                &z,
                &Spreads::DEFAULT,
                10_000,
                1,
            )
            .unwrap()
        })
    });
    g.finish();
}

/// The laps left of the 7-lap race re-planned at the lap-2 and lap-7 lines from
/// the plan's own state (`race follow`'s re-plan: started near the plan's λ; and
/// `optimize strategy --from-lap`'s: without it).
fn replan(c: &mut Criterion) {
    use ecolap::opt::replan::{RaceState, Replanner, replan, replan_near};
    let s = race_7_laps();
    let brake = BrakeMode::Regenerative;
    let o = optimize_strategy_dp(&s, brake, &DpSettings::default());
    let mut trace = Vec::new();
    simulate_lap(&s, &Course::new(&s), &o.z, brake, Some(&mut trace));
    let length = s.track.length_m();
    let state_at_line = |lap: usize| {
        let line_m = (lap - 1) as f64 * length;
        let p = trace[trace.partition_point(|p| p.s_m < line_m)];
        RaceState {
            lap,
            lap_m: 0.0,
            speed_mps: p.speed_mps,
            elapsed_s: p.t_s,
            energy_j: p.energy_j,
        }
    };
    let mut g = c.benchmark_group("replan");
    g.sample_size(10);
    // `race follow`'s re-plans: the race's transitions built once (before the
    // start), each re-plan the search alone; from the plan's state, and 10 s
    // behind it.
    let replanner = Replanner::new(&s, brake, &DpSettings::default());
    for lap in [2, 7] {
        let on_plan = state_at_line(lap);
        let behind = RaceState {
            elapsed_s: on_plan.elapsed_s + 10.0,
            ..on_plan
        };
        for (name, state) in [("on_plan", on_plan), ("10_s_behind", behind)] {
            g.bench_function(format!("replanner_from_lap_{lap}_{name}"), |b| {
                b.iter(|| replanner.replan(&state, Some(o.lambda_j_per_s)).unwrap())
            });
        }
    }
    for lap in [2, 7] {
        let state = state_at_line(lap);
        g.bench_function(format!("7_laps_from_lap_{lap}"), |b| {
            b.iter(|| replan(&s, brake, &DpSettings::default(), &state).unwrap())
        });
        g.bench_function(format!("7_laps_from_lap_{lap}_near_plan"), |b| {
            b.iter(|| {
                replan_near(
                    &s,
                    brake,
                    &DpSettings::default(),
                    &state,
                    Some(o.lambda_j_per_s),
                )
                .unwrap()
            })
        });
    }
    g.finish();
}

criterion_group!(benches, runs, optimisation, robustness, replan);
criterion_main!(benches);
