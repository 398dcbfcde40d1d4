//! `ecolap optimize braking` and `ecolap sensitivity`.

use std::time::Instant;

use anyhow::Context;

use serde::Serialize;

use super::args::{GaArgs, Method, OnOff, OptBrakingArgs, OptStrategyArgs, SensitivityArgs};
use super::progress::bar;
use super::simulate::{LapReport, print_braking_outcome, print_lap, run_report, scenario_from};
use super::{print_json, write_atomic};
use ecolap::model::scenario::brake_node_speeds_kmh;
use ecolap::opt::braking::{Attempt, optimize_braking};
use ecolap::opt::defaults;
use ecolap::opt::dp::DpSettings;
use ecolap::opt::ga::{GaSettings, Progress};
use ecolap::opt::price::{Price, unconstrained_optimum};
use ecolap::opt::sensitivity::{cases, sensitivity as run_sensitivity};
use ecolap::opt::solver::{Control, DpSolver, GaSolver, StrategySolver};
use ecolap::opt::strategy::GaGenome;
use ecolap::sim::drivable;
use ecolap::sim::{Action, BrakeMode, BrakingSetup, Course};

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
    /// Of all attempts' evaluations, the braking runs made: a child that repeats
    /// a genome of its generation or an earlier child takes that genome's cost.
    cost_runs: usize,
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
        cost_runs: best.attempts.iter().map(|a| a.cost_runs).sum(),
    };
    if let Some(path) = &args.save {
        write_atomic(path, serde_json::to_string_pretty(&report)?.as_bytes())?;
    }
    if args.output.json {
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
    print_braking_outcome(
        report.recovery_efficiency,
        report.braking_distance_m,
        report.braking_time_s,
    );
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
        "  {total_evals} evaluations in {elapsed_s:.3} s ({:.0}/s; {} braking runs, the rest repeats of a genome already costed)",
        report.evaluations_per_s, report.cost_runs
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
    let mut observe = |p: &ecolap::opt::ga::Progress| pb.set_position(p.generation as u64);
    let out = run_sensitivity(
        &s.vehicle,
        &s.powertrain,
        BrakingSetup::paper(&s),
        &settings,
        args.attempts,
        &pairs,
        &mut Control::new(None, &mut observe),
    )?
    .ok_or_else(|| anyhow::anyhow!("the sweep was cancelled"))?;
    pb.finish_and_clear();
    #[derive(Serialize)]
    struct Report<'a> {
        cases: &'a [ecolap::opt::sensitivity::Case],
    }
    if args.output.json {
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

#[derive(Serialize, Clone)]
struct StrategyReport {
    method: &'static str,
    /// GA only: its genome (`bands` or `plain`).
    #[serde(skip_serializing_if = "Option::is_none")]
    ga: Option<&'static str>,
    regen: bool,
    #[serde(flatten)]
    run: LapReport,
    z: Vec<Action>,
    generations: usize,
    evaluations: usize,
    /// Wall time, s: of this case (solve, check, re-run); for a single case, of
    /// the whole command up to its output (loading the scenario included).
    elapsed_s: f64,
    /// DP only: the lap-time multiplier, J/s.
    #[serde(skip_serializing_if = "Option::is_none")]
    lambda_j_per_s: Option<f64>,
    /// DP only: energy change when the speed grid step is halved, J.
    #[serde(skip_serializing_if = "Option::is_none")]
    dp_resolution_j: Option<f64>,
    /// The energy the DP's refinement on a finer tube saved, J (where it ran).
    dp_refined_j: Option<f64>,
    /// How drivable the plan is (time margin, short runs, pulses per lap).
    drivability: drivable::Report,
    /// The plan's energy above the unconstrained DP optimum (None when the
    /// scenario asks for no drivability).
    price_of_drivability: Option<Price>,
}

fn infeasible(s: &ecolap::model::Scenario, sum: &ecolap::sim::LapSummary) -> anyhow::Error {
    let stops = if s.race.stops_m.is_empty() {
        String::new()
    } else {
        format!(
            ", comes to rest before each stop line at {} m",
            s.race
                .stops_m
                .iter()
                .map(|d| format!("{d:.0}"))
                .collect::<Vec<_>>()
                .join(", ")
        )
    };
    anyhow::anyhow!(
        "infeasible: no strategy found that finishes {} within {:.0} s{stops} \
            and stops within {} m of the line at ≤ 3 km/h (best attempt: {:.1} s, \
            {:.1} m, {} of {} stops made); raise --lap-time-s or --race-time-s",
        if s.race.laps > 1 {
            format!("{} laps of {:.0} m", s.race.laps, s.track.length_m())
        } else {
            format!("the {:.0} m lap", s.track.length_m())
        },
        s.race_time_max_s(),
        s.limits.distance_tolerance_m,
        sum.lap_time_s,
        sum.distance_m,
        sum.stops_made,
        s.race.laps * s.race.stops_m.len()
    )
}

/// Runs one optimiser on one brake mode.
fn strategy_case(
    s: &ecolap::model::Scenario,
    method: Method,
    regen: bool,
    genome: GaGenome,
    settings: &GaSettings,
    dp: DpSettings,
    unconstrained: &mut Vec<(bool, Option<(f64, f64)>)>,
) -> anyhow::Result<StrategyReport> {
    let brake = BrakeMode::with_regen(regen);
    let t0 = Instant::now();
    // Both methods through the one solver seam, with a progress bar as observer.
    let solver: Box<dyn StrategySolver> = match method {
        Method::Ga => Box::new(GaSolver {
            genome,
            settings: settings.clone(),
        }),
        // The price of drivability is searched on the DP's own transitions.
        Method::Dp => Box::new(DpSolver(dp)),
    };
    let what = format!(
        "strategy {}{} ({})",
        solver.name(),
        if method == Method::Ga {
            format!(" {}", genome.name())
        } else {
            String::new()
        },
        if regen { "regen" } else { "no regen" }
    );
    let pb = match method {
        Method::Ga => bar(settings.max_generations as u64, &what),
        Method::Dp => bar(DpSettings::default().bisection_iterations as u64 * 2, &what),
    };
    let mut observe = |p: &Progress| {
        pb.set_position(p.generation as u64);
        pb.set_message(format!("{:.0} J", p.best_cost));
    };
    let o = solver
        .solve(s, brake, &mut Control::new(None, &mut observe))
        .context("the solver stopped without a result")?;
    pb.finish_and_clear();
    if !o.feasible {
        return Err(infeasible(s, &o.summary));
    }
    let (z, generations, evaluations, lambda, resolution, refined) = (
        o.z,
        o.generations,
        o.evaluations,
        o.lambda_j_per_s,
        o.resolution_j,
        o.refined_j,
    );
    if method == Method::Dp && !unconstrained.iter().any(|(r, _)| *r == regen) {
        unconstrained.push((regen, o.unconstrained));
    }
    let (run, _) = run_report(s, &Course::new(s), &z, brake);
    let drivability = drivable::check(s, &z, &o.summary);
    // The unconstrained optimum, solved once per brake mode.
    let reference = match unconstrained.iter().find(|(r, _)| *r == regen) {
        Some((_, found)) => *found,
        None => {
            let never = std::sync::atomic::AtomicBool::new(false);
            let found = unconstrained_optimum(s, brake, &never);
            unconstrained.push((regen, found));
            found
        }
    };
    let price_of_drivability = reference.map(|(e, t)| Price::of(o.summary.energy_j, e, t));
    let elapsed_s = t0.elapsed().as_secs_f64();
    Ok(StrategyReport {
        method: if method == Method::Ga { "ga" } else { "dp" },
        ga: (method == Method::Ga).then_some(genome.name()),
        regen,
        run,
        z,
        generations,
        evaluations,
        elapsed_s,
        lambda_j_per_s: lambda,
        dp_resolution_j: resolution,
        dp_refined_j: refined,
        drivability,
        price_of_drivability,
    })
}

/// The paper's regen comparison: one plan with and without recovery.
#[derive(serde::Serialize)]
struct SameStrategy {
    /// (friction − regen) / friction, %.
    percent: f64,
    friction_energy_j: f64,
    regen_energy_j: f64,
    /// Whether the plan still keeps the rules on the friction brake (its stop
    /// moves with the brake).
    friction_legal: bool,
    /// Why not, when not: the friction brake stops harder than the regen torque,
    /// so the plan's stop moves, and the 10 m grid cannot put it back in the 3 m
    /// finish window.
    friction_violations: Vec<String>,
}

/// The plan's drivability and its price, in two lines.
fn print_drivability(r: &StrategyReport) {
    let d = &r.drivability;
    let pulses = d.pulses_range();
    let shortest = d
        .shortest_free_run_m
        .map_or("-".into(), |m| format!("{m:.0} m"));
    println!(
        "{} plan: {:.1} s under the limit ({:.1} s asked), {} actions, {} drive pulses per lap, shortest free run {} (≥ {:.0} m asked){}",
        r.method.to_uppercase(),
        d.margin_s,
        d.required_margin_s,
        d.actions,
        pulses,
        shortest,
        d.min_action_m,
        d.max_pulses_per_lap
            .map_or(String::new(), |p| format!(", at most {p} pulses asked"))
    );
    if !d.is_drivable() {
        println!("  NOT DRIVABLE as asked: {}", d.faults().join("; "));
    }
    if let Some(p) = r.price_of_drivability {
        println!(
            "  price of drivability: {:+.1} J ({:+.2} %) over the unconstrained DP optimum, {:.1} J in {:.1} s",
            p.extra_j, p.extra_percent, p.unconstrained_j, p.unconstrained_time_s
        );
    }
}

pub fn strategy(args: OptStrategyArgs) -> anyhow::Result<()> {
    let t_command = Instant::now();
    let s = strategy_scenario(&args)?;
    if let Some(p) = args.on_time_probability {
        return super::on_time::by_risk(&args, &s, p);
    }
    if args.from.from_lap.is_some() {
        return super::from_state::rest_of_race(&args, &s, t_command);
    }
    // (Validated as for every GA command.)
    let checked = ga_settings(&args.ga, args.population)?;
    let genome = GaGenome::from(args.ga_genome);
    let settings = genome.settings(
        &s,
        checked.population,
        args.ga
            .generations
            .unwrap_or(defaults::STRATEGY_GENERATIONS),
        args.ga.seed,
    );
    let cases: Vec<(Method, bool)> = if args.compare {
        vec![
            (Method::Ga, true),
            (Method::Ga, false),
            (Method::Dp, true),
            (Method::Dp, false),
        ]
    } else {
        vec![(args.method, args.regen == OnOff::On)]
    };
    let mut reports = Vec::new();
    let mut unconstrained = Vec::new();
    for (method, regen) in cases {
        reports.push(strategy_case(
            &s,
            method,
            regen,
            genome,
            &settings,
            DpSettings {
                speed_step_mps: args.dp_speed_step_mps,
                resolution_check: args.resolution_check,
                refine: args.dp_refine.into(),
                price_of_drivability: true,
                ..DpSettings::default()
            },
            &mut unconstrained,
        )?);
    }
    if !args.compare {
        reports[0].elapsed_s = t_command.elapsed().as_secs_f64();
    }
    let first = &reports[0];
    write_outputs(&args, &s, first)?;
    let same: Vec<SameStrategy> = if args.compare {
        // The paper's comparison, for GA (case 0) and DP (case 2).
        [0, 2]
            .iter()
            .map(|&i| same_strategy(&s, &reports[i]))
            .collect()
    } else {
        Vec::new()
    };
    if args.output.json {
        if args.compare {
            let e = |i: usize| reports[i].run.energy_j;
            return print_json(&serde_json::json!({
                "cases": reports,
                "elapsed_s": t_command.elapsed().as_secs_f64(),
                "regen_saving_same_strategy": { "ga": same[0], "dp": same[1] },
                "regen_saving_reoptimised": { "ga": pct(e(1), e(0)), "dp": pct(e(3), e(2)) },
                "ga_gap_to_dp_percent": { "regen": 100.0 * (e(0) - e(2)) / e(2), "no_regen": 100.0 * (e(1) - e(3)) / e(3) },
            }));
        }
        return print_json(first);
    }
    print_cases(&reports);
    if !args.compare && (s.race.laps > 1 || !s.race.stops_m.is_empty()) {
        print_lap(&first.run, &s);
    }
    for r in &reports {
        print_drivability(r);
    }
    print_dp_notes(&reports);
    if reports.len() == 4 {
        print_regen_comparison(&reports, &same);
    }
    Ok(())
}

/// The DP's own lines: the resolution check (when asked) and the refinement
/// (where it ran), for each brake mode.
fn print_dp_notes(reports: &[StrategyReport]) {
    for r in reports.iter().filter(|r| r.method == "dp") {
        let brake = if r.regen { "regen" } else { "no regen" };
        if let (Some(l), Some(d)) = (r.lambda_j_per_s, r.dp_resolution_j) {
            println!(
                "DP ({brake}): λ = {l:.2} J/s; halving the speed grid moves the energy by {d:+.2} J"
            );
        }
        if let Some(saved) = r.dp_refined_j {
            println!(
                "DP ({brake}): refined on a 4× finer speed grid about the plan: {saved:.1} J saved"
            );
        }
    }
}

/// The scenario `optimize strategy` solves, its own options checked.
fn strategy_scenario(args: &OptStrategyArgs) -> anyhow::Result<ecolap::model::Scenario> {
    let mut s = scenario_from(&args.scenario)?;
    if let Some(t) = args.lap_time_s {
        if !(t.is_finite() && t > 0.0) {
            anyhow::bail!("--lap-time-s: expected a positive time in s, found {t}");
        }
        s.limits.lap_time_max_s = t;
    }
    if !(args.dp_speed_step_mps.is_finite()
        && args.dp_speed_step_mps > 0.0
        && args.dp_speed_step_mps <= 1.0)
    {
        anyhow::bail!(
            "--dp-speed-step-mps: expected a step in (0, 1] m/s, found {}",
            args.dp_speed_step_mps
        );
    }
    Ok(s)
}

/// `--save` and `--trace-csv` for the first case.
fn write_outputs(
    args: &OptStrategyArgs,
    s: &ecolap::model::Scenario,
    first: &StrategyReport,
) -> anyhow::Result<()> {
    if let Some(p) = &args.save {
        write_atomic(p, serde_json::to_string_pretty(first)?.as_bytes())?;
    }
    if let Some(p) = &args.trace_csv {
        let brake = BrakeMode::with_regen(first.regen);
        let (_, tr) = run_report(s, &Course::new(s), &first.z, brake);
        let mut buf = Vec::new();
        ecolap::sim::trace::write_csv(&tr, &mut buf)?;
        write_atomic(p, &buf)?;
    }
    Ok(())
}

/// How much more `worse` is than `better`, % of `worse`.
fn pct(worse: f64, better: f64) -> f64 {
    100.0 * (worse - better) / worse
}

/// The paper's comparison: a regen optimum driven again with the friction brake
/// (the same driving, without recovery).
fn same_strategy(s: &ecolap::model::Scenario, r: &StrategyReport) -> SameStrategy {
    let (friction, _) = run_report(s, &Course::new(s), &r.z, BrakeMode::Hydraulic);
    SameStrategy {
        percent: pct(friction.energy_j, r.run.energy_j),
        friction_energy_j: friction.energy_j,
        regen_energy_j: r.run.energy_j,
        friction_legal: friction.violations.is_empty(),
        friction_violations: friction.violations.iter().map(|v| v.to_string()).collect(),
    }
}

/// One row per case: energy, drive, recovered, km/kWh, time, distance, braking.
fn print_cases(reports: &[StrategyReport]) {
    println!(
        "{:<20} {:>10} {:>10} {:>10} {:>8} {:>8} {:>8} {:>13} {:>8}",
        "case",
        "energy J",
        "drive J",
        "recov. J",
        "km/kWh",
        "time s",
        "dist. m",
        "brake at",
        "time, s"
    );
    for (r, run) in reports.iter().map(|r| (r, &r.run)) {
        let brake = match (run.brake_start_m, run.brake_start_speed_kmh) {
            (Some(m), Some(v)) => format!("{m:.0} m/{v:.1}"),
            _ => "-".into(),
        };
        let name = format!(
            "{}{}, {}",
            r.method.to_uppercase(),
            r.ga.map_or(String::new(), |g| format!(" {g}")),
            if r.regen { "regen" } else { "no regen" }
        );
        println!(
            "{:<20} {:>10.1} {:>10.1} {:>10.1} {:>8.0} {:>8.1} {:>8.1} {:>13} {:>8.2}",
            name,
            run.energy_j,
            run.drive_energy_j,
            run.recovered_energy_j,
            run.km_per_kwh,
            run.lap_time_s,
            run.distance_m,
            brake,
            r.elapsed_s
        );
    }
}

/// `--compare`'s summary: the two regen savings and the GA's gap to the DP.
fn print_regen_comparison(reports: &[StrategyReport], same: &[SameStrategy]) {
    let e = |i: usize| reports[i].run.energy_j;
    println!(
        "regen saving, same strategy (the regen optimum driven again on the friction brake): \
         {:.2} % (GA, {:.1} J → {:.1} J) and {:.2} % (DP, {:.1} J → {:.1} J)",
        same[0].percent,
        same[0].friction_energy_j,
        same[0].regen_energy_j,
        same[1].percent,
        same[1].friction_energy_j,
        same[1].regen_energy_j
    );
    for (name, x) in ["GA", "DP"].iter().zip(same) {
        if !x.friction_legal {
            println!(
                "  (not legal on the friction brake, an energy comparison only: the {name} plan {})",
                x.friction_violations.join("; ")
            );
        }
    }
    println!(
        "regen saving, re-optimised (the best plan without regen against the best with): {:.2} % (GA) and {:.2} % (DP)",
        pct(e(1), e(0)),
        pct(e(3), e(2))
    );
    println!(
        "GA above the DP optimum by {:.2} % (regen) and {:.2} % (no regen)",
        100.0 * (e(0) - e(2)) / e(2),
        100.0 * (e(1) - e(3)) / e(3)
    );
}
