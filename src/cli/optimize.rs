//! `ecolap optimize braking` and `ecolap sensitivity`.

use std::time::Instant;

use serde::Serialize;

use super::args::{GaArgs, OnOff, OptBrakingArgs, OptStrategyArgs, SensitivityArgs};
use super::progress::bar;
use super::simulate::scenario_from;
use super::{print_json, write_atomic};
use ecolap::model::scenario::brake_node_speeds_kmh;
use ecolap::opt::braking::{Attempt, optimize_braking};
use ecolap::opt::ga::GaSettings;
use ecolap::opt::sensitivity::{cases, sensitivity as run_sensitivity};
use ecolap::opt::strategy::{StrategyOutcome, optimize_strategy_ga, strategy_settings};
use ecolap::sim::{BrakeMode, BrakingSetup, Course, simulate_lap};
use ecolap::units::{j_to_kwh, mps_to_kmh};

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

#[derive(Serialize)]
struct StrategyReport {
    method: &'static str,
    regen: bool,
    energy_j: f64,
    drive_energy_j: f64,
    recovered_energy_j: f64,
    lap_time_s: f64,
    lap_time_limit_s: f64,
    distance_m: f64,
    final_speed_kmh: f64,
    km_per_kwh: f64,
    brake_start_m: Option<f64>,
    brake_start_speed_kmh: Option<f64>,
    z: Vec<i8>,
    generations: usize,
    evaluations: usize,
    elapsed_s: f64,
}

fn strategy_report(
    o: &StrategyOutcome,
    regen: bool,
    limit_s: f64,
    elapsed_s: f64,
) -> StrategyReport {
    let s = &o.summary;
    StrategyReport {
        method: "ga",
        regen,
        energy_j: s.energy_j,
        drive_energy_j: s.drive_energy_j,
        recovered_energy_j: s.recovered_energy_j,
        lap_time_s: s.lap_time_s,
        lap_time_limit_s: limit_s,
        distance_m: s.distance_m,
        final_speed_kmh: mps_to_kmh(s.final_speed_mps),
        km_per_kwh: s.distance_m / 1000.0 / j_to_kwh(s.energy_j),
        brake_start_m: s.brake_start_m,
        brake_start_speed_kmh: s.brake_start_speed_mps.map(mps_to_kmh),
        z: o.z.clone(),
        generations: o.generations,
        evaluations: o.evaluations,
        elapsed_s,
    }
}

pub fn strategy(args: OptStrategyArgs) -> anyhow::Result<()> {
    let mut s = scenario_from(&args.scenario)?;
    if !(args.lap_time_s.is_finite() && args.lap_time_s > 0.0) {
        anyhow::bail!(
            "--lap-time-s: expected a positive time in s, found {}",
            args.lap_time_s
        );
    }
    s.limits.lap_time_max_s = args.lap_time_s;
    let n = s.segment_count();
    let mut settings = strategy_settings(
        args.population,
        args.ga.generations.unwrap_or(100),
        args.ga.seed,
        n,
    );
    settings.population = ga_settings(&args.ga, args.population)?.population;
    let modes: Vec<bool> = if args.compare {
        vec![true, false]
    } else {
        vec![args.regen == OnOff::On]
    };
    let mut reports = Vec::new();
    for regen in modes {
        let brake = if regen {
            BrakeMode::Regenerative
        } else {
            BrakeMode::Hydraulic
        };
        let pb = bar(
            settings.max_generations as u64,
            if regen {
                "strategy GA (regen)"
            } else {
                "strategy GA (no regen)"
            },
        );
        let t0 = Instant::now();
        let o = optimize_strategy_ga(&s, brake, &settings, None, |p| {
            pb.set_position(p.generation as u64);
            pb.set_message(format!("best {:.0} J", p.best_cost));
        });
        pb.finish_and_clear();
        if !o.feasible {
            anyhow::bail!(
                "infeasible: no strategy found that finishes the {:.0} m lap within {:.0} s and stops within {} m of the line at ≤ 3 km/h (best attempt: {:.1} s, {:.1} m); raise --lap-time-s",
                s.track.length_m(),
                s.limits.lap_time_max_s,
                s.limits.distance_tolerance_m,
                o.summary.lap_time_s,
                o.summary.distance_m
            );
        }
        reports.push((
            strategy_report(&o, regen, args.lap_time_s, t0.elapsed().as_secs_f64()),
            o,
        ));
    }
    let (first, best) = &reports[0];
    if let Some(p) = &args.save {
        write_atomic(p, serde_json::to_string_pretty(first)?.as_bytes())?;
    }
    if let Some(p) = &args.trace_csv {
        let mut tr = Vec::new();
        let brake = if first.regen {
            BrakeMode::Regenerative
        } else {
            BrakeMode::Hydraulic
        };
        simulate_lap(&s, &Course::new(&s), &best.z, brake, Some(&mut tr));
        let mut buf = Vec::new();
        ecolap::sim::trace::write_csv(&tr, &mut buf)?;
        write_atomic(p, &buf)?;
    }
    if args.json {
        if args.compare {
            let improvement =
                100.0 * (reports[1].0.energy_j - reports[0].0.energy_j) / reports[1].0.energy_j;
            return print_json(&serde_json::json!({
                "regen": reports[0].0, "no_regen": reports[1].0, "improvement_percent": improvement
            }));
        }
        return print_json(first);
    }
    println!(
        "{:<14} {:>10} {:>10} {:>10} {:>9} {:>9} {:>9} {:>13} {:>6}",
        "case",
        "energy J",
        "drive J",
        "recov. J",
        "km/kWh",
        "time s",
        "dist. m",
        "brake at",
        "gens"
    );
    for (r, _) in &reports {
        let brake = match (r.brake_start_m, r.brake_start_speed_kmh) {
            (Some(m), Some(v)) => format!("{m:.0} m/{v:.1}"),
            _ => "-".into(),
        };
        println!(
            "{:<14} {:>10.1} {:>10.1} {:>10.1} {:>9.0} {:>9.1} {:>9.1} {:>13} {:>6}",
            if r.regen { "GA, regen" } else { "GA, no regen" },
            r.energy_j,
            r.drive_energy_j,
            r.recovered_energy_j,
            r.km_per_kwh,
            r.lap_time_s,
            r.distance_m,
            brake,
            r.generations
        );
    }
    if reports.len() == 2 {
        let (a, b) = (&reports[0].0, &reports[1].0);
        println!(
            "regenerative braking saves {:.1} J per lap ({:.2} %)",
            b.energy_j - a.energy_j,
            100.0 * (b.energy_j - a.energy_j) / b.energy_j
        );
    }
    println!(
        "({} evaluations in {:.2} s)",
        reports.iter().map(|r| r.0.evaluations).sum::<usize>(),
        reports.iter().map(|r| r.0.elapsed_s).sum::<f64>()
    );
    Ok(())
}
