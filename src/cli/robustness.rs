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
use ecolap::io::atomic::write_png;
use ecolap::io::plot_png::{self, LinePlot, Series};
use ecolap::model::Scenario;
use ecolap::opt::dp::{DpSettings, optimize_strategy_dp};
use ecolap::sim::robustness::{Robustness, Spreads, drive_plan};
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
    elapsed_s: f64,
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
    let elapsed_s = t0.elapsed().as_secs_f64();
    if let Some(path) = &args.plot {
        write_histograms(path, &r, s.race_time_max_s())?;
    }
    let report = Report {
        plan: &plan,
        result: &r,
        race_time_limit_s: s.race_time_max_s(),
        elapsed_s,
    };
    if args.output.json {
        return print_json(&report);
    }
    print_report(&report);
    Ok(())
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
    println!("  {} runs in {:.3} s", x.runs, r.elapsed_s);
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
