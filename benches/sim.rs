//! Benchmarks: one braking run, one lap run, and the full 10-attempt braking
//! optimisation (population 260), and the strategy GA (580 × 100 generations).
//! `cargo bench --bench sim`.

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use ecolap::model::Scenario;
use ecolap::opt::braking::optimize_braking;
use ecolap::opt::dp::{DpSettings, optimize_strategy_dp};
use ecolap::opt::ga::GaSettings;
use ecolap::opt::heuristic::best_pulse_and_glide;
use ecolap::opt::strategy::{optimize_strategy_ga, strategy_settings};
use ecolap::sim::{BrakeMode, BrakingSetup, Course, simulate_braking, simulate_lap};

fn runs(c: &mut Criterion) {
    let s = Scenario::default_embedded();
    let setup = BrakingSetup::paper(&s);
    c.bench_function("braking_run", |b| {
        b.iter(|| simulate_braking(black_box(&s), setup, None))
    });
    let course = Course::new(&s);
    let z = best_pulse_and_glide(&s, &course, BrakeMode::Regenerative).z;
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
    g.bench_function("strategy_dp_speed_step_0_01", |b| {
        b.iter(|| optimize_strategy_dp(&s, BrakeMode::Regenerative, &DpSettings::default()))
    });
    g.finish();
}

criterion_group!(benches, runs, optimisation);
criterion_main!(benches);
