//! The GA engine on known problems, its guarantees (bounds, determinism across
//! thread counts, cancellation), and the braking optimum against the exact one and
//! against the paper.

use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

use ecolap::model::Scenario;
use ecolap::model::scenario::BrakingTorque;
use ecolap::opt::braking::{BrakingProblem, optimize_braking};
use ecolap::opt::ga::{self, GaSettings, Gene, Problem, Termination};
use ecolap::sim::{BrakingSetup, simulate_braking_with};

struct Sphere(Vec<Gene>);
impl Problem for Sphere {
    fn genes(&self) -> &[Gene] {
        &self.0
    }
    fn cost(&self, x: &[f64]) -> f64 {
        x.iter().map(|v| (v - 1.0) * (v - 1.0)).sum()
    }
}

struct Rastrigin(Vec<Gene>);
impl Problem for Rastrigin {
    fn genes(&self) -> &[Gene] {
        &self.0
    }
    fn cost(&self, x: &[f64]) -> f64 {
        10.0 * x.len() as f64
            + x.iter()
                .map(|v| v * v - 10.0 * (std::f64::consts::TAU * v).cos())
                .sum::<f64>()
    }
}

/// Discrete: match a target pattern over {−1, 0, 1} with per-position sets.
struct Pattern {
    genes: Vec<Gene>,
    target: Vec<f64>,
    out_of_bounds: AtomicUsize,
}
impl Problem for Pattern {
    fn genes(&self) -> &[Gene] {
        &self.genes
    }
    fn cost(&self, x: &[f64]) -> f64 {
        if x.iter().zip(&self.genes).any(|(v, g)| !g.contains(*v)) {
            self.out_of_bounds.fetch_add(1, Ordering::Relaxed);
        }
        x.iter().zip(&self.target).map(|(a, b)| (a - b).abs()).sum()
    }
}

fn pattern() -> Pattern {
    let n = 60;
    let genes: Vec<Gene> = (0..n)
        .map(|i| match i {
            0..4 => Gene::Discrete(vec![1.0]),
            i if i >= n - 7 => Gene::Discrete(vec![-1.0, 0.0]),
            _ => Gene::Discrete(vec![0.0, 1.0]),
        })
        .collect();
    let target = (0..n)
        .map(|i| {
            if i < 4 {
                1.0
            } else if i >= n - 7 {
                if i % 2 == 0 { -1.0 } else { 0.0 }
            } else {
                (i % 3 == 0) as u8 as f64
            }
        })
        .collect();
    Pattern {
        genes,
        target,
        out_of_bounds: AtomicUsize::new(0),
    }
}

/// Independent answer: the sphere's known minimum, cost 0 at x = (1, …, 1).
#[test]
fn sphere_minimum_found() {
    let p = Sphere(vec![Gene::Real { lo: -5.0, hi: 5.0 }; 5]);
    let r = ga::run(&p, &GaSettings::new(100, 7), &[], None, |_| {});
    // Tolerance: cost < 1e-3, every coordinate within 0.03 of the optimum at 1.
    assert!(r.best_cost < 1e-3, "cost {}", r.best_cost);
    assert!(
        r.best.iter().all(|x| (x - 1.0).abs() < 0.03),
        "{:?}",
        r.best
    );
}

/// Independent answer: Rastrigin's known global minimum, cost 0 at the origin.
#[test]
fn rastrigin_global_minimum_found() {
    let p = Rastrigin(vec![
        Gene::Real {
            lo: -5.12,
            hi: 5.12
        };
        3
    ]);
    let r = ga::run(&p, &GaSettings::new(300, 3), &[], None, |_| {});
    assert!(r.best_cost < 1e-2, "cost {} at {:?}", r.best_cost, r.best);
}

/// Independent answer: the target pattern (cost 0) and each position's allowed set.
#[test]
fn discrete_pattern_found_and_bounds_respected() {
    let p = pattern();
    let r = ga::run(&p, &GaSettings::new(200, 11), &[], None, |_| {});
    assert_eq!(r.best_cost, 0.0, "best {:?}", r.best);
    assert_eq!(p.out_of_bounds.load(Ordering::Relaxed), 0);
}

/// Independent answer: the bounds [−1, 2] and the optimum −8 on the upper bound.
#[test]
fn real_bounds_never_violated() {
    struct Edge(Vec<Gene>, AtomicUsize);
    impl Problem for Edge {
        fn genes(&self) -> &[Gene] {
            &self.0
        }
        fn cost(&self, x: &[f64]) -> f64 {
            if x.iter().any(|v| !(-1.0..=2.0).contains(v)) {
                self.1.fetch_add(1, Ordering::Relaxed);
            }
            -x.iter().sum::<f64>() // optimum on the upper bound: mutation pushes against it
        }
    }
    let p = Edge(
        vec![Gene::Real { lo: -1.0, hi: 2.0 }; 4],
        AtomicUsize::new(0),
    );
    let r = ga::run(
        &p,
        &GaSettings::new(80, 5),
        &[vec![5.0, -9.0, 0.0, 1.0]],
        None,
        |_| {},
    );
    assert_eq!(p.1.load(Ordering::Relaxed), 0);
    assert!((r.best_cost + 8.0).abs() < 1e-3);
}

/// Self-consistency: a run on one thread against the same run on two; another seed differs.
#[test]
fn same_seed_same_result_with_one_and_two_threads() {
    let s = Scenario::default_embedded();
    let setup = BrakingSetup::paper(&s);
    let problem = BrakingProblem::new(&s.vehicle, &s.powertrain, setup);
    let mut settings = GaSettings::new(60, 42);
    settings.max_generations = 15;
    let runs: Vec<_> = [1, 2]
        .iter()
        .map(|&threads| {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            pool.install(|| ga::run(&problem, &settings, &[], None, |_| {}))
        })
        .collect();
    assert_eq!(runs[0].best, runs[1].best);
    assert_eq!(runs[0].history, runs[1].history);
    let other = ga::run(
        &problem,
        &GaSettings {
            seed: 43,
            ..settings.clone()
        },
        &[],
        None,
        |_| {},
    );
    assert_ne!(
        other.best, runs[0].best,
        "a different seed explores differently"
    );
}

/// Independent answer: the cancel contract: a flag set at generation 3 stops it there, 4 reports.
#[test]
fn cancellation_stops_within_one_generation() {
    let p = Sphere(vec![Gene::Real { lo: -5.0, hi: 5.0 }; 5]);
    let cancel = AtomicBool::new(false);
    let mut seen = Vec::new();
    let r = ga::run(&p, &GaSettings::new(50, 1), &[], Some(&cancel), |prog| {
        seen.push(prog.clone());
        if prog.generation == 3 {
            cancel.store(true, Ordering::Relaxed);
        }
    });
    assert_eq!(r.termination, Termination::Cancelled);
    assert_eq!(r.generations, 3);
    assert_eq!(seen.len(), 4);
    assert!(
        seen.windows(2)
            .all(|w| w[1].evaluations > w[0].evaluations && w[1].best_cost <= w[0].best_cost)
    );
}

/// Self-consistency: the GA against ecolap's own exact optimum and its own constant-torque runs.
#[test]
fn braking_optimum_beats_constant_torque_and_stays_under_the_exact_bound() {
    let s = Scenario::default_embedded();
    let setup = BrakingSetup::paper(&s);
    let best = optimize_braking(
        &s.vehicle,
        &s.powertrain,
        setup,
        &GaSettings::new(260, 1),
        3,
        None,
        |_, _| {},
    );
    let e_ga = best.summary.recovered_energy_j;
    for k in 1..=45 {
        let c = BrakingTorque::new(&[-(k as f64); 13]).unwrap();
        let e = simulate_braking_with(&s.vehicle, &s.powertrain, &c, setup).recovered_energy_j;
        assert!(e < e_ga, "constant {k} Nm recovers {e} ≥ GA {e_ga}");
    }
    // The attempts are seeded seed, seed + 1, …, so they are different searches.
    let seeds: Vec<u64> = best.attempts.iter().map(|a| a.seed).collect();
    assert_eq!(seeds, [1, 2, 3]);
    let first = &best.attempts[0].result.best;
    assert!(
        best.attempts[1..].iter().any(|a| &a.result.best != first),
        "three seeds gave one genome"
    );
    for a in &best.attempts {
        assert!(
            a.recovered_energy_j <= best.exact.recovered_energy_j + 1e-6,
            "attempt {} beats the exact optimum",
            a.seed
        );
    }
    assert!(
        e_ga >= 0.995 * best.exact.recovered_energy_j,
        "GA {e_ga} vs exact {}",
        best.exact.recovered_energy_j
    );
}

/// Independent answer: the paper's Table 2 (4121 J, 84 %, 64.75 m; 85.6 % without resistance).
#[test]
fn calibration_reproduces_the_paper_table_2() {
    let s = Scenario::default_embedded();
    let setup = BrakingSetup::paper(&s);
    let best = optimize_braking(
        &s.vehicle,
        &s.powertrain,
        setup,
        &GaSettings::new(260, 1),
        3,
        None,
        |_, _| {},
    );
    let r = best.summary;
    assert!(
        (r.recovered_energy_j - 4121.0).abs() <= 0.03 * 4121.0,
        "recovered {}",
        r.recovered_energy_j
    );
    assert!(
        (r.recovery_efficiency - 0.84).abs() <= 0.01,
        "efficiency {}",
        r.recovery_efficiency
    );
    assert!(
        (r.braking_distance_m - 64.75).abs() <= 0.03 * 64.75,
        "distance {}",
        r.braking_distance_m
    );
    // Torque on the envelope at high speed and off it at low speed (transition near 220 rpm).
    let pt = &s.powertrain;
    let r_w = s.vehicle.wheel_radius_m;
    let envelope_at = |kmh: f64| pt.max_brake_torque_nm(kmh / 3.6 / r_w);
    let applied = |kmh: f64| {
        -BrakingTorque::new(&best.torque_nm)
            .unwrap()
            .torque_nm(kmh / 3.6)
            .max(-envelope_at(kmh))
    };
    assert!(
        (applied(27.5) - envelope_at(27.5)).abs() < 0.3,
        "on the envelope at 27.5 km/h (276 rpm)"
    );
    assert!(
        applied(15.0) < envelope_at(15.0) - 5.0,
        "well inside the envelope at 15 km/h (151 rpm)"
    );

    let mut v0 = s.vehicle.clone();
    v0.resistance = v0.resistance.with_ratio(0.0).unwrap();
    let zero = optimize_braking(
        &v0,
        &s.powertrain,
        setup,
        &GaSettings::new(260, 1),
        2,
        None,
        |_, _| {},
    );
    assert!(
        (zero.summary.recovery_efficiency - 0.856).abs() <= 0.005,
        "efficiency without resistance {}",
        zero.summary.recovery_efficiency
    );
}
