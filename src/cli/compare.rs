//! `ecolap compare`: a logged run beside the plan, lap by lap.

use anyhow::Context;

use super::args::{CompareArgs, OnOff};
use super::print_json;
use super::simulate::{scenario_from, scenario_strategy, strategy_for};
use ecolap::fit::compare::compare as run_compare;
use ecolap::fit::gps_match::place_on_track;
use ecolap::fit::log_laps::calibrate_odometer;
use ecolap::io::log_csv::Log;
use ecolap::io::plot_png::{self, LinePlot, Series};
use ecolap::opt::dp::{DpSettings, optimize_strategy_dp};
use ecolap::sim::{BrakeMode, Course};

pub fn compare(args: CompareArgs) -> anyhow::Result<()> {
    let mut s = scenario_from(&args.scenario)?;
    let brake = BrakeMode::with_regen(args.regen == OnOff::On);
    let mut log = super::log::load_log(&args.log, &args.format, &args.scenario)?;
    place_on_track(&mut log, &s.track)?;
    let odometer = calibrate_odometer(&mut log, &s.track, s.limits.distance_tolerance_m);
    let follows = race_follows_log(&mut s, &args, &log)?;
    let given = scenario_strategy(&args.scenario)?;
    let plan = if args.strategy.is_none() && given.is_none() {
        let o = optimize_strategy_dp(&s, brake, &DpSettings::default());
        if !o.feasible {
            anyhow::bail!("no plan meets the rules here to compare with; give one with --strategy");
        }
        o.z
    } else {
        strategy_for(&s, &Course::new(&s), args.strategy.as_deref(), given, brake)?.into_actions()
    };
    let c = run_compare(&s, brake, &log, &plan)?;
    if c.laps.is_empty() {
        anyhow::bail!(
            "{}: none of the log's {} complete lap(s) falls within the scenario's {} lap(s)",
            args.log.display(),
            c.logged.len(),
            s.race.laps
        );
    }
    if let Some(out) = &args.out {
        write_plot(out, &s, &log, &c)?;
    }
    if args.output.json {
        let mut j = serde_json::to_value(&c)?;
        j["race_laps"] = s.race.laps.into();
        j["race_laps_from_log"] = follows.is_some().into();
        j["odometer"] = serde_json::to_value(odometer)?;
        return print_json(&j);
    }
    if let Some(o) = &odometer {
        println!("{}", super::log::odometer_line(o));
    }
    if let Some(n) = follows {
        println!(
            "the race follows the log: {n} complete laps (the scenario's race has 1; --laps sets it)"
        );
    }
    print_laps(&c);
    Ok(())
}

/// Without a race of its own (`--laps`, or more than one lap in the scenario), the
/// race is as many laps as the log completes, so that no logged lap is dropped;
/// returns that count when it changed the race.
fn race_follows_log(
    s: &mut ecolap::model::Scenario,
    args: &CompareArgs,
    log: &Log,
) -> anyhow::Result<Option<usize>> {
    if args.scenario.laps.is_some() || s.race.laps > 1 || !s.track.closed {
        return Ok(None);
    }
    let complete = ecolap::fit::log_laps::laps(log, &s.track, s.limits.distance_tolerance_m)?.len();
    if complete <= 1 {
        return Ok(None);
    }
    let mut race = s.race.clone();
    race.laps = complete;
    race.validate(s.track.length_m(), s.track.closed, &s.limits)?;
    s.race = race;
    Ok(Some(complete))
}

/// The plot of logged and planned speed by distance, the deviations shaded.
fn write_plot(
    out: &std::path::Path,
    s: &ecolap::model::Scenario,
    log: &Log,
    c: &ecolap::fit::compare::Comparison,
) -> anyhow::Result<()> {
    let logged: Vec<(f64, f64)> = log
        .samples
        .iter()
        .filter_map(|p| p.distance_m.map(|d| (d, 3.6 * p.speed_mps)))
        .collect();
    let end = logged.last().map_or(0.0, |p| p.0);
    let planned: Vec<(f64, f64)> = c
        .planned_trace
        .iter()
        .filter(|p| p.s_m <= end)
        .map(|p| (p.s_m, 3.6 * p.speed_mps))
        .collect();
    let length = s.track.length_m();
    let shaded = c
        .laps
        .iter()
        .flat_map(|l| {
            let base = (l.lap - 1) as f64 * length;
            l.deviations
                .iter()
                .map(move |d| (base + d.from_m, base + d.to_m))
        })
        .collect();
    let plot = LinePlot {
        title: "Logged against planned speed",
        x_label: "distance from the start line (m)",
        y_label: "speed (km/h)",
        series: vec![
            Series {
                name: "logged",
                points: logged,
                dots: false,
            },
            Series {
                name: "plan",
                points: planned,
                dots: false,
            },
        ],
        marked: None,
        shaded: Some(("action differs from the plan", shaded)),
    };
    plot_png::write(out, &plot, 1400, 600).context("writing the comparison plot")?;
    Ok(())
}

/// The comparison lap by lap, with the first deviations of each.
fn print_laps(c: &ecolap::fit::compare::Comparison) {
    println!(
        "{:>4} {:>11} {:>9} {:>11} {:>9} {:>11} {:>9} {:>9} {:>10}",
        "lap", "measured J", "s", "replayed J", "s", "planned J", "s", "RMS km/h", "deviations"
    );
    for l in &c.laps {
        println!(
            "{:>4} {:>11.0} {:>9.1} {:>11.0} {:>9.1} {:>11.0} {:>9.1} {:>9.2} {:>10}",
            l.lap,
            l.measured_energy_j,
            l.measured_time_s,
            l.replayed_energy_j,
            l.replayed_time_s,
            l.planned_energy_j,
            l.planned_time_s,
            l.speed_rms_kmh,
            l.deviations.len()
        );
        for d in l.deviations.iter().take(8) {
            println!(
                "       {:>6.0}–{:.0} m: planned {}, driven {}",
                d.from_m,
                d.to_m,
                d.planned.verb(),
                d.actual.verb()
            );
        }
        if l.deviations.len() > 8 {
            println!("       … {} more (see --json)", l.deviations.len() - 8);
        }
    }
}
