//! `ecolap robustness`: a plan driven many times as a driver drives it, with an
//! uncertain car: energy and finish time as distributions, the chance of
//! finishing on time, the rules broken and how often.

use std::path::Path;
use std::time::Instant;

use anyhow::Context;
use serde::Serialize;

use super::args::{OnOff, RobustnessArgs, SpreadArgs};
use super::print_json;
use super::simulate::{scenario_from, scenario_strategy, strategy_for};
use ecolap::io::atomic::write_atomic;
use ecolap::io::atomic::write_png;
use ecolap::io::plot_png::{self, LinePlot, Series};
use ecolap::model::Scenario;
use ecolap::opt::dp::{DpSettings, optimize_strategy_dp};
use ecolap::opt::expected::expected_energy_plan;
use ecolap::sim::robustness::{Robustness, Spreads, Trials, drive_plan};
use ecolap::sim::{Action, BrakeMode, Course};

/// Bins of each histogram.
const BINS: usize = 40;

#[derive(Serialize)]
struct Report<'a> {
    /// Where the plan came from.
    plan: &'a str,
    #[serde(flatten)]
    result: &'a Robustness,
    race_time_limit_s: f64,
    /// With `--expected`: the plan and the plan for the expected energy, both on
    /// the reporting seed.
    #[serde(skip_serializing_if = "Option::is_none")]
    expected: Option<ExpectedReport>,
    elapsed_s: f64,
}

/// One plan's figures on the reporting runs.
#[derive(Serialize)]
struct PlanFigures {
    nominal_energy_j: f64,
    nominal_time_s: f64,
    expected_energy_j: f64,
    p_on_time: f64,
    p_legal: f64,
}

impl PlanFigures {
    fn of(r: &Robustness) -> Self {
        Self {
            nominal_energy_j: r.nominal_energy_j,
            nominal_time_s: r.nominal_time_s,
            expected_energy_j: r.energy_j.mean,
            p_on_time: r.p_on_time,
            p_legal: r.p_legal,
        }
    }
}

#[derive(Serialize)]
struct ExpectedReport {
    search_seed: u64,
    search_runs: usize,
    report_seed: u64,
    report_runs: usize,
    rounds: usize,
    evaluations: usize,
    /// Segments whose action differs from the plan's.
    segments_changed: usize,
    plan: PlanFigures,
    expected_plan: PlanFigures,
    /// True when the search moved nothing: the plan is already the best found
    /// for the expected energy.
    robustness_costs_nothing: bool,
    #[serde(skip)]
    z: Vec<Action>,
}

impl SpreadArgs {
    /// The spreads as given (each defaults to [`Spreads::DEFAULT`]'s).
    pub fn spreads(&self) -> Spreads {
        Spreads {
            switch_sd_m: self.switch_sd_m,
            speed_sd_kmh: self.speed_sd_kmh,
            reaction_s: self.reaction_s,
            mass_sd_kg: self.mass_sd_kg,
            resistance_sd: self.resistance_sd,
            wind_sd_mps: self.wind_sd_mps,
        }
    }
}

pub fn robustness(args: RobustnessArgs) -> anyhow::Result<()> {
    // Every option is checked before any work or any file.
    let spreads = args.spreads.spreads();
    spreads.validate()?;
    if args.runs == 0 {
        anyhow::bail!("--runs: expected at least 1 run");
    }
    let s = scenario_from(&args.scenario)?;
    let brake = BrakeMode::with_regen(args.regen == OnOff::On);
    let (plan, z) = plan_for(&s, &args, brake)?;
    let t0 = Instant::now();
    let r = drive_plan(&s, brake, &z, &spreads, args.runs, args.seed)?;
    let expected = if args.expected {
        Some(expected_plan(&s, brake, &z, &spreads, &args)?)
    } else {
        None
    };
    let elapsed_s = t0.elapsed().as_secs_f64();
    if let Some(path) = &args.plot {
        write_histograms(path, &r, s.race_time_max_s())?;
    }
    if let (Some(path), Some(e)) = (&args.save, &expected) {
        let z: Vec<i8> = e.z.iter().map(|a| a.z()).collect();
        write_atomic(
            path,
            serde_json::to_string_pretty(&serde_json::json!({ "z": z }))?.as_bytes(),
        )?;
    }
    let report = Report {
        plan: &plan,
        result: &r,
        race_time_limit_s: s.race_time_max_s(),
        expected,
        elapsed_s,
    };
    if args.output.json {
        return print_json(&report);
    }
    print_report(&report);
    Ok(())
}

/// The search for the plan for the expected energy, and both plans on the
/// reporting seed.
fn expected_plan(
    s: &Scenario,
    brake: BrakeMode,
    z: &[Action],
    spreads: &Spreads,
    args: &RobustnessArgs,
) -> anyhow::Result<ExpectedReport> {
    let search = Trials::new(s, brake, *spreads, args.search_runs, args.seed)
        .map_err(|e| anyhow::anyhow!("--search-runs: {e}"))?;
    let found = expected_energy_plan(s, brake, &search, z, args.search_rounds)?;
    let report_seed = args.seed.wrapping_add(1);
    let report = Trials::new(s, brake, *spreads, args.runs, report_seed)?;
    let (plan, better) = (report.drive(z)?, report.drive(&found.z)?);
    Ok(ExpectedReport {
        search_seed: args.seed,
        search_runs: args.search_runs,
        report_seed,
        report_runs: args.runs,
        rounds: found.rounds,
        evaluations: found.evaluations,
        segments_changed: z.iter().zip(&found.z).filter(|(a, b)| a != b).count(),
        plan: PlanFigures::of(&plan),
        expected_plan: PlanFigures::of(&better),
        robustness_costs_nothing: found.rounds == 0,
        z: found.z,
    })
}

/// The plan to drive: `--strategy`, else the scenario file's, else its DP optimum.
fn plan_for(
    s: &Scenario,
    args: &RobustnessArgs,
    brake: BrakeMode,
) -> anyhow::Result<(String, Vec<Action>)> {
    let given = scenario_strategy(&args.scenario)?;
    if let Some(p) = &args.strategy {
        let z = strategy_for(s, &Course::new(s), Some(p), None, brake)
            .with_context(|| format!("--strategy {}", p.display()))?;
        return Ok((p.display().to_string(), z.into_actions()));
    }
    if let Some(z) = given {
        let z = strategy_for(s, &Course::new(s), None, Some(z), brake)?;
        return Ok(("the scenario file's strategy".into(), z.into_actions()));
    }
    let o = optimize_strategy_dp(s, brake, &DpSettings::default());
    if !o.feasible {
        anyhow::bail!("no plan meets the rules here; give one with --strategy");
    }
    Ok(("the scenario's DP optimum".into(), o.z))
}

fn print_report(r: &Report) {
    let x = r.result;
    let sp = &x.spreads;
    println!(
        "{} driven {} times (seed {}): switches ±{} m, speeds ±{} km/h, reaction {} s, mass ±{} kg, resistance ±{:.0} %, wind ±{} m/s",
        r.plan,
        x.runs,
        x.seed,
        sp.switch_sd_m,
        sp.speed_sd_kmh,
        sp.reaction_s,
        sp.mass_sd_kg,
        100.0 * sp.resistance_sd,
        sp.wind_sd_mps
    );
    println!(
        "  as planned      {:.1} J in {:.1} s (limit {:.1} s)",
        x.nominal_energy_j, x.nominal_time_s, r.race_time_limit_s
    );
    for (name, st, unit) in [
        ("energy", &x.energy_j, "J"),
        ("finish time", &x.time_s, "s"),
    ] {
        println!(
            "  {name:<15} mean {:.1} {unit} (sd {:.1}) · 5 % {:.1} · median {:.1} · 95 % {:.1}",
            st.mean, st.sd, st.p5, st.p50, st.p95
        );
    }
    println!("  on time         {:.1} % of runs", 100.0 * x.p_on_time);
    println!("  legal           {:.1} % of runs", 100.0 * x.p_legal);
    for b in &x.broken {
        println!(
            "    {:<20} broken in {:.1} % ({} runs)",
            b.rule,
            100.0 * b.share,
            b.runs
        );
    }
    if let Some(e) = &r.expected {
        print_expected(e);
    }
    println!("  {} runs in {:.3} s", x.runs, r.elapsed_s);
}

fn print_expected(e: &ExpectedReport) {
    println!(
        "  for the expected energy ({} runs of seed {} per plan tried; reported on {} runs of seed {}):",
        e.search_runs, e.search_seed, e.report_runs, e.report_seed
    );
    for (name, f) in [("the plan", &e.plan), ("expected plan", &e.expected_plan)] {
        println!(
            "    {name:<14} {:.1} J as planned, {:.1} J expected, on time {:.1} %, legal {:.1} %",
            f.nominal_energy_j,
            f.expected_energy_j,
            100.0 * f.p_on_time,
            100.0 * f.p_legal
        );
    }
    if e.robustness_costs_nothing {
        println!("    robustness costs nothing: no switch moved lowers the expected energy");
    } else {
        println!(
            "    {} moves ({} segments changed, {} plans driven): {:+.1} J expected, {:+.1} J as planned",
            e.rounds,
            e.segments_changed,
            e.evaluations,
            e.expected_plan.expected_energy_j - e.plan.expected_energy_j,
            e.expected_plan.nominal_energy_j - e.plan.nominal_energy_j
        );
    }
}

/// A histogram as a stepped line: the share of runs (%) in each of [`BINS`] bins.
fn histogram(values: &[f64]) -> Vec<(f64, f64)> {
    let (lo, hi) = values
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
            (a.min(v), b.max(v))
        });
    let width = ((hi - lo) / BINS as f64).max(1e-6);
    let mut counts = [0usize; BINS];
    for v in values {
        counts[(((v - lo) / width) as usize).min(BINS - 1)] += 1;
    }
    let share = 100.0 / values.len().max(1) as f64;
    let mut points = vec![(lo, 0.0)];
    for (i, c) in counts.iter().enumerate() {
        let (a, b) = (lo + i as f64 * width, lo + (i + 1) as f64 * width);
        points.extend([(a, *c as f64 * share), (b, *c as f64 * share)]);
    }
    points.push((lo + BINS as f64 * width, 0.0));
    points
}

/// The energy and finish-time histograms, one above the other, the plan as
/// planned marked, the runs over the time limit shaded.
fn write_histograms(path: &Path, r: &Robustness, limit_s: f64) -> anyhow::Result<()> {
    let energies: Vec<f64> = r.driven.iter().map(|d| d.energy_j).collect();
    let times: Vec<f64> = r.driven.iter().map(|d| d.time_s).collect();
    let energy = LinePlot {
        title: "energy of the runs as driven",
        x_label: "energy (J)",
        y_label: "runs (%)",
        series: vec![Series {
            name: "runs",
            points: histogram(&energies),
            dots: false,
        }],
        marked: Some(("as planned", (r.nominal_energy_j, 0.0))),
        shaded: None,
    };
    let t_max = times.iter().copied().fold(limit_s, f64::max);
    let time = LinePlot {
        title: "finish time of the runs as driven",
        x_label: "finish time (s)",
        y_label: "runs (%)",
        series: vec![Series {
            name: "runs",
            points: histogram(&times),
            dots: false,
        }],
        marked: Some(("as planned", (r.nominal_time_s, 0.0))),
        shaded: (t_max > limit_s).then(|| ("over the time limit", vec![(limit_s, t_max)])),
    };
    let (w, h) = (900, 420);
    let top = plot_png::draw(&energy, w, h)?;
    let bottom = plot_png::draw(&time, w, h)?;
    let mut both = image::RgbaImage::new(w, 2 * h);
    image::imageops::replace(
        &mut both,
        &image::DynamicImage::ImageRgb8(top).to_rgba8(),
        0,
        0,
    );
    image::imageops::replace(
        &mut both,
        &image::DynamicImage::ImageRgb8(bottom).to_rgba8(),
        0,
        i64::from(h),
    );
    write_png(path, &both)?;
    Ok(())
}
