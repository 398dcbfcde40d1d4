//! `ecolap optimize braking` and `ecolap sensitivity`.

use std::time::Instant;

use serde::Serialize;

use super::args::{GaArgs, OptBrakingArgs, SensitivityArgs};
use super::progress::bar;
use super::simulate::scenario_from;
use super::{print_json, write_atomic};
use ecolap::model::scenario::brake_node_speeds_kmh;
use ecolap::opt::braking::{Attempt, optimize_braking};
use ecolap::opt::ga::GaSettings;
use ecolap::opt::sensitivity::{cases, sensitivity as run_sensitivity};
use ecolap::sim::BrakingSetup;

fn ga_settings(ga: &GaArgs, population: usize) -> anyhow::Result<GaSettings> {
    if population < 4 {
        anyhow::bail!("--population: expected at least 4, found {population}");
    }
    let mut s = GaSettings::new(population, ga.seed);
    if let Some(g) = ga.generations {
        if g == 0 {
            anyhow::bail!("--generations: expected at least 1");
        }
        s.max_generations = g;
    }
    Ok(s)
}

#[derive(Serialize)]
struct BrakingOptReport<'a> {
    speeds_kmh: Vec<f64>,
    torque_nm: Vec<f64>,
    recovered_energy_j: f64,
    braking_work_j: f64,
    recovery_efficiency: f64,
    braking_distance_m: f64,
    braking_time_s: f64,
    generations: usize,
    evaluations: usize,
    attempts: &'a [Attempt],
    variance_j2: f64,
    exact_recovered_energy_j: f64,
    exact_recovery_efficiency: f64,
    ga_share_of_exact: f64,
    mass_kg: f64,
    resistance_ratio: f64,
    population: usize,
    elapsed_s: f64,
    evaluations_per_s: f64,
}

pub fn braking(args: OptBrakingArgs) -> anyhow::Result<()> {
    if args.attempts == 0 {
        anyhow::bail!("--attempts: expected at least 1");
    }
    let s = scenario_from(&args.scenario)?;
    let settings = ga_settings(&args.ga, args.population)?;
    let setup = BrakingSetup::paper(&s);
    let pb = bar(
        (args.attempts * settings.max_generations) as u64,
        "braking GA",
    );
    let t0 = Instant::now();
    let max_g = settings.max_generations;
    let best = optimize_braking(
        &s.vehicle,
        &s.powertrain,
        setup,
        &settings,
        args.attempts,
        None,
        |k, p| {
            pb.set_position((k * max_g + p.generation) as u64);
            pb.set_message(format!("attempt {} best {:.1} J", k + 1, -p.best_cost));
        },
    );
    let elapsed_s = t0.elapsed().as_secs_f64();
    pb.finish_and_clear();
    let total_evals: usize = best.attempts.iter().map(|a| a.evaluations).sum();
    let report = BrakingOptReport {
        speeds_kmh: brake_node_speeds_kmh().to_vec(),
        torque_nm: best.torque_nm.clone(),
        recovered_energy_j: best.summary.recovered_energy_j,
        braking_work_j: best.summary.braking_work_j,
        recovery_efficiency: best.summary.recovery_efficiency,
        braking_distance_m: best.summary.braking_distance_m,
        braking_time_s: best.summary.braking_time_s,
        generations: best.generations,
        evaluations: best.evaluations,
        attempts: &best.attempts,
        variance_j2: best.variance_j2,
        exact_recovered_energy_j: best.exact.recovered_energy_j,
        exact_recovery_efficiency: best.exact.recovery_efficiency,
        ga_share_of_exact: best.summary.recovered_energy_j / best.exact.recovered_energy_j,
        mass_kg: s.vehicle.mass_kg,
        resistance_ratio: s.vehicle.resistance.ratio,
        population: settings.population,
        elapsed_s,
        evaluations_per_s: total_evals as f64 / elapsed_s,
    };
    if let Some(path) = &args.save {
        write_atomic(path, serde_json::to_string_pretty(&report)?.as_bytes())?;
    }
    if args.json {
        return print_json(&report);
    }
    println!(
        "optimal braking torque, {:.1} kg, resistance ratio {} ({} attempts × population {})",
        report.mass_kg,
        report.resistance_ratio,
        best.attempts.len(),
        report.population
    );
    println!("  speed (km/h)  torque (Nm)");
    for (v, t) in report.speeds_kmh.iter().zip(&report.torque_nm) {
        println!("  {v:>10.1}  {t:>10.2}");
    }
    println!(
        "  recovered energy     {:>9.1} J   (exact optimum {:.1} J: GA reaches {:.3} %)",
        report.recovered_energy_j,
        report.exact_recovered_energy_j,
        100.0 * report.ga_share_of_exact
    );
    println!(
        "  recovery efficiency  {:>9.2} %",
        100.0 * report.recovery_efficiency
    );
    println!(
        "  braking distance     {:>9.2} m",
        report.braking_distance_m
    );
    println!("  braking time         {:>9.2} s", report.braking_time_s);
    println!(
        "  best attempt         {} generations, {} evaluations",
        report.generations, report.evaluations
    );
    println!("  attempts (seed: J, generations):");
    for a in report.attempts {
        println!(
            "    {:>4}: {:.3} J, {}",
            a.seed, a.recovered_energy_j, a.generations
        );
    }
    println!("  variance over attempts {:.4} J²", report.variance_j2);
    println!(
        "  {total_evals} evaluations in {elapsed_s:.3} s ({:.0}/s)",
        report.evaluations_per_s
    );
    Ok(())
}

pub fn sensitivity(args: SensitivityArgs) -> anyhow::Result<()> {
    if args.attempts == 0 {
        anyhow::bail!("--attempts: expected at least 1");
    }
    for (flag, list) in [
        ("--mass-ratios", &args.mass_ratios),
        ("--resistance-ratios", &args.resistance_ratios),
    ] {
        if let Some(x) = list
            .iter()
            .find(|x| !x.is_finite() || **x < 0.0 || (flag == "--mass-ratios" && **x == 0.0))
        {
            anyhow::bail!(
                "{flag}: expected finite ratios{}, found {x}",
                if flag == "--mass-ratios" {
                    " > 0"
                } else {
                    " ≥ 0"
                }
            );
        }
    }
    let s = scenario_from(&args.scenario)?;
    let settings = ga_settings(&args.ga, args.population)?;
    let pairs = cases(&args.mass_ratios, &args.resistance_ratios);
    let pb = bar(pairs.len() as u64, "sensitivity");
    let out = run_sensitivity(
        &s.vehicle,
        &s.powertrain,
        BrakingSetup::paper(&s),
        &settings,
        args.attempts,
        &pairs,
        |k, _| pb.set_position(k as u64),
    )?;
    pb.finish_and_clear();
    #[derive(Serialize)]
    struct Report<'a> {
        cases: &'a [ecolap::opt::sensitivity::Case],
    }
    if args.json {
        return print_json(&Report { cases: &out });
    }
    println!(
        "{:>6} {:>6} {:>8} {:>11} {:>9} {:>10} {:>5} {:>7}",
        "mass", "resist", "mass kg", "recovered J", "eff. %", "dist. m", "gens", "evals"
    );
    for c in &out {
        println!(
            "{:>6.2} {:>6.2} {:>8.1} {:>11.1} {:>9.2} {:>10.2} {:>5} {:>7}",
            c.mass_ratio,
            c.resistance_ratio,
            c.mass_kg,
            c.recovered_energy_j,
            100.0 * c.recovery_efficiency,
            c.braking_distance_m,
            c.generations,
            c.evaluations
        );
    }
    Ok(())
}
