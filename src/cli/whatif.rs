//! `ecolap whatif`: the DP optimum of the baseline scenario and of each changed
//! case, as a table or JSON, and for a sweep a plot of race energy against the
//! swept setting.

use anyhow::Context;
use ecolap::io::plot_png::{self, LinePlot, Series};
use ecolap::opt::dp::DpSettings;
use ecolap::opt::whatif::{self, CaseResult, Change, Report};
use ecolap::sim::BrakeMode;

use super::args::{OnOff, WhatifArgs};
use super::print_json;
use super::progress::bar;
use super::simulate::scenario_from;

#[derive(serde::Serialize)]
struct Output<'a> {
    #[serde(flatten)]
    report: &'a Report,
    /// Wall time of everything the command did, s.
    elapsed_s: f64,
}

pub fn whatif(args: WhatifArgs) -> anyhow::Result<()> {
    let t0 = std::time::Instant::now();
    let mut base = scenario_from(&args.scenario)?;
    if let Some(t) = args.lap_time_s {
        if !(t.is_finite() && t > 0.0) {
            anyhow::bail!("--lap-time-s: expected a positive time in s, found {t}");
        }
        base.limits.lap_time_max_s = t;
    }
    let brake = BrakeMode::with_regen(args.regen == OnOff::On);
    let sets: Vec<Change> = args
        .set
        .iter()
        .map(|t| whatif::parse_set(t).context("--set"))
        .collect::<anyhow::Result<_>>()?;
    let cases: Vec<Vec<Change>> = match &args.sweep {
        Some(t) => whatif::parse_sweep(t)
            .context("--sweep")?
            .into_iter()
            .map(|c| sets.iter().cloned().chain([c]).collect())
            .collect(),
        None if sets.is_empty() => {
            anyhow::bail!(
                "nothing to compare: give --set NAME=VALUE and/or --sweep NAME=FROM:TO:STEP"
            )
        }
        None => vec![sets],
    };
    let pb = bar(cases.len() as u64 + 1, "optimising");
    let report = whatif::run(&base, brake, &cases, &DpSettings::default(), &|| pb.inc(1))?;
    pb.finish_and_clear();
    if let (Some(path), Some(sweep)) = (&args.plot, &args.sweep) {
        write_plot(path, sweep, &report, &base, &cases)?;
    }
    let elapsed_s = t0.elapsed().as_secs_f64();
    if args.output.json {
        return print_json(&Output {
            report: &report,
            elapsed_s,
        });
    }
    print_table(&report, base.race.laps);
    if let Some(p) = &args.plot {
        eprintln!("wrote {}", p.display());
    }
    eprintln!(
        "{} case(s) and the baseline optimised (DP) in {elapsed_s:.2} s",
        cases.len()
    );
    Ok(())
}

fn describe(c: &CaseResult) -> String {
    if c.set.is_empty() {
        return "baseline".into();
    }
    c.set
        .iter()
        .map(|(k, v)| format!("{k}={}", v.to_string().trim_matches('"')))
        .collect::<Vec<_>>()
        .join(" ")
}

fn print_table(r: &Report, laps: usize) {
    println!(
        "{:<34} {:>10} {:>11} {:>9} {:>9} {:>10} {:>8}  rules",
        "case", "J/lap", "J/race", "time s", "km/kWh", "Δ J", "Δ %"
    );
    for (k, c) in std::iter::once(&r.baseline).chain(&r.cases).enumerate() {
        let (dj, dp) = if k == 0 {
            ("".into(), "".into())
        } else {
            (format!("{:+.0}", c.delta_j), format!("{:+.2}", c.delta_pct))
        };
        println!(
            "{:<34} {:>10.0} {:>11.0} {:>9.1} {:>9.1} {:>10} {:>8}  {}",
            describe(c),
            c.energy_j,
            c.race_energy_j,
            c.lap_time_s,
            c.km_per_kwh,
            dj,
            dp,
            if c.feasible { "met" } else { "BROKEN" }
        );
    }
    if laps > 1 {
        println!("(J/lap is the race energy over its {laps} laps)");
    }
}

fn write_plot(
    path: &std::path::Path,
    sweep: &str,
    r: &Report,
    base: &ecolap::model::Scenario,
    cases: &[Vec<Change>],
) -> anyhow::Result<()> {
    let param = cases
        .first()
        .and_then(|c| c.last())
        .map(|c| c.param)
        .context("an empty sweep")?;
    let x_of = |c: &[Change]| c.last().and_then(|c| c.values.first().copied());
    let points: Vec<(f64, f64)> = cases
        .iter()
        .zip(&r.cases)
        .filter(|(_, res)| res.feasible)
        .filter_map(|(c, res)| Some((x_of(c)?, res.race_energy_j)))
        .collect();
    let base_x = match param {
        whatif::Param::MassKg => Some(base.vehicle.mass_kg),
        whatif::Param::ResistanceRatio => Some(base.vehicle.resistance.ratio),
        whatif::Param::LapTimeS => Some(base.limits.lap_time_max_s),
        whatif::Param::Laps => Some(base.race.laps as f64),
        whatif::Param::StopDwellS => Some(base.race.stop_dwell_s),
        whatif::Param::StopsM => base.race.stops_m.first().copied(),
        whatif::Param::Regen => None,
    };
    let title = format!("Race energy at the DP optimum: {sweep}");
    let plot = LinePlot {
        title: &title,
        x_label: param.axis_label(),
        y_label: "race energy at the optimum (J)",
        series: vec![Series {
            name: "optimum (legal cases)",
            points,
            dots: true,
        }],
        // The baseline lies on the curve only when the sweep changes nothing else.
        marked: base_x
            .filter(|_| cases.iter().all(|c| c.len() == 1))
            .map(|x| ("baseline", (x, r.baseline.race_energy_j))),
        shaded: None,
    };
    plot_png::write(path, &plot, 1000, 640)?;
    Ok(())
}
