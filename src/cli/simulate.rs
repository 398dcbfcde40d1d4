//! `ecolap simulate braking|lap`

use anyhow::Context;
use serde::Serialize;

use super::args::{BrakingArgs, LapArgs, OnOff, ScenarioArgs, ScenarioSaveArgs};
use super::{print_json, write_atomic};
use ecolap::model::scenario::{BrakingTorque, brake_node_speeds_kmh};
use ecolap::model::{Powertrain, Scenario, Track, Vehicle};
use ecolap::opt::heuristic::best_pulse_and_glide;
use ecolap::sim::{
    BrakeMode, BrakingSetup, Course, LapEnd, Strategy, TracePoint, simulate_braking, simulate_lap,
    trace,
};
use ecolap::units::{j_to_kwh, mps_to_kmh};

/// The default scenario with the command line's changes applied.
pub fn scenario_from(args: &ScenarioArgs) -> anyhow::Result<Scenario> {
    let mut s = match &args.scenario {
        Some(p) => ecolap::model::scenario_file::load(p)?.scenario,
        None => Scenario::default_embedded(),
    };
    if let Some(path) = &args.vehicle {
        let text = std::fs::read_to_string(path)
            .with_context(|| format!("{}: cannot read file", path.display()))?;
        s.vehicle = Vehicle::from_toml(&path.display().to_string(), &text)?;
    }
    if let Some(dir) = &args.powertrain_dir {
        s.powertrain = Powertrain::from_dir(dir)?;
    }
    if let Some(m) = args.mass_kg {
        s.vehicle = s.vehicle.with_mass(m).context("--mass-kg")?;
    }
    if let Some(r) = args.resistance_ratio {
        s.vehicle.resistance = s
            .vehicle
            .resistance
            .with_ratio(r)
            .context("--resistance-ratio")?;
    }
    if let Some(t) = &args.torque_nm {
        s.braking_torque = BrakingTorque::new(t).context("--torque-nm")?;
    }
    if let Some(path) = &args.torque_file {
        s.braking_torque = BrakingTorque::load(path)?;
    }
    if let Some(name) = &args.track {
        s.track = Track::load(name)?;
    }
    Ok(s)
}

fn write_trace(path: &std::path::Path, trace: &[TracePoint]) -> anyhow::Result<()> {
    let mut buf = Vec::new();
    trace::write_csv(trace, &mut buf)?;
    write_atomic(path, &buf)
}

#[derive(Serialize)]
struct BrakingReport {
    recovered_energy_j: f64,
    braking_work_j: f64,
    resistance_work_j: f64,
    recovery_efficiency: f64,
    braking_distance_m: f64,
    braking_time_s: f64,
    mass_kg: f64,
    resistance_ratio: f64,
    torque_nm: Vec<f64>,
    speeds_kmh: Vec<f64>,
}

pub fn braking(args: BrakingArgs) -> anyhow::Result<()> {
    let s = scenario_from(&args.scenario)?;
    let mut tr = Vec::new();
    let sum = simulate_braking(&s, BrakingSetup::paper(&s), Some(&mut tr));
    if !sum.stops {
        anyhow::bail!(
            "the car never slows to 3 km/h: at some speed neither the braking torque nor the resistance decelerates it (zero torque with --resistance-ratio 0?)"
        );
    }
    if let Some(p) = &args.trace_csv {
        write_trace(p, &tr)?;
    }
    let report = BrakingReport {
        recovered_energy_j: sum.recovered_energy_j,
        braking_work_j: sum.braking_work_j,
        resistance_work_j: sum.resistance_work_j,
        recovery_efficiency: sum.recovery_efficiency,
        braking_distance_m: sum.braking_distance_m,
        braking_time_s: sum.braking_time_s,
        mass_kg: s.vehicle.mass_kg,
        resistance_ratio: s.vehicle.resistance.ratio,
        torque_nm: s.braking_torque.values_nm().to_vec(),
        speeds_kmh: brake_node_speeds_kmh().to_vec(),
    };
    if args.json {
        return print_json(&report);
    }
    println!(
        "braking 30 → 3 km/h, {:.1} kg, resistance ratio {}",
        report.mass_kg, report.resistance_ratio
    );
    println!(
        "  recovered energy     {:>9.1} J",
        report.recovered_energy_j
    );
    println!("  braking work         {:>9.1} J", report.braking_work_j);
    println!("  resistance work      {:>9.1} J", report.resistance_work_j);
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
        "  torque (Nm) at {} km/h:",
        report
            .speeds_kmh
            .iter()
            .map(|v| format!("{v}"))
            .collect::<Vec<_>>()
            .join(", ")
    );
    println!(
        "    {}",
        report
            .torque_nm
            .iter()
            .map(|v| format!("{v:.2}"))
            .collect::<Vec<_>>()
            .join(", ")
    );
    Ok(())
}

#[derive(Serialize)]
pub struct LapReport {
    pub energy_j: f64,
    pub drive_energy_j: f64,
    pub recovered_energy_j: f64,
    pub lap_time_s: f64,
    pub distance_m: f64,
    pub final_speed_kmh: f64,
    pub km_per_kwh: f64,
    pub brake_start_m: Option<f64>,
    pub brake_start_speed_kmh: Option<f64>,
    pub end: LapEnd,
    pub feasible: bool,
    pub track: String,
}

pub fn lap_report(s: &Scenario, sum: &ecolap::sim::LapSummary) -> LapReport {
    LapReport {
        energy_j: sum.energy_j,
        drive_energy_j: sum.drive_energy_j,
        recovered_energy_j: sum.recovered_energy_j,
        lap_time_s: sum.lap_time_s,
        distance_m: sum.distance_m,
        final_speed_kmh: mps_to_kmh(sum.final_speed_mps),
        km_per_kwh: if sum.energy_j > 0.0 {
            sum.distance_m / 1000.0 / j_to_kwh(sum.energy_j)
        } else {
            f64::INFINITY
        },
        brake_start_m: sum.brake_start_m,
        brake_start_speed_kmh: sum.brake_start_speed_mps.map(mps_to_kmh),
        end: sum.end,
        feasible: sum.violations(s).feasible(),
        track: s.track.name.clone(),
    }
}

pub fn lap(args: LapArgs) -> anyhow::Result<()> {
    let s = scenario_from(&args.scenario)?;
    let course = Course::new(&s);
    let brake = if args.regen == OnOff::On {
        BrakeMode::Regenerative
    } else {
        BrakeMode::Hydraulic
    };
    let strategy = strategy_for(
        &s,
        &course,
        args.strategy.as_deref(),
        scenario_strategy(&args.scenario)?,
        brake,
    )?;
    let mut tr = Vec::new();
    let sum = simulate_lap(&s, &course, &strategy.z, brake, Some(&mut tr));
    if let Some(p) = &args.trace_csv {
        write_trace(p, &tr)?;
    }
    let report = lap_report(&s, &sum);
    if args.json {
        return print_json(&report);
    }
    print_lap(&report, &s);
    Ok(())
}

/// The strategy a scenario file carries, if any.
pub fn scenario_strategy(args: &ScenarioArgs) -> anyhow::Result<Option<Vec<i8>>> {
    Ok(match &args.scenario {
        Some(p) => ecolap::model::scenario_file::load(p)?.strategy,
        None => None,
    })
}

/// The strategy from a file (checked against the track), else the scenario file's,
/// else the default one.
pub fn strategy_for(
    s: &Scenario,
    course: &Course,
    path: Option<&std::path::Path>,
    from_scenario: Option<Vec<i8>>,
    brake: BrakeMode,
) -> anyhow::Result<Strategy> {
    let strategy = match (path, from_scenario) {
        (Some(p), _) => Strategy::load(p)?,
        (None, Some(z)) => Strategy::new(z)?,
        (None, None) => return Ok(best_pulse_and_glide(s, course, brake)),
    };
    let n = s.segment_count();
    if strategy.z.len() != n {
        anyhow::bail!(
            "strategy has {} values but the track '{}' ({:.0} m) needs {n} (one per {} m)",
            strategy.z.len(),
            s.track.name,
            s.track.length_m(),
            s.limits.segment_m
        );
    }
    Ok(strategy)
}

pub fn print_lap(r: &LapReport, s: &Scenario) {
    println!(
        "lap of {} ({:.0} m), {:.1} kg",
        r.track,
        s.track.length_m(),
        s.vehicle.mass_kg
    );
    println!(
        "  net energy        {:>9.1} J  ({:.0} km/kWh)",
        r.energy_j, r.km_per_kwh
    );
    println!("  drive energy      {:>9.1} J", r.drive_energy_j);
    println!("  recovered energy  {:>9.1} J", r.recovered_energy_j);
    println!(
        "  lap time          {:>9.1} s  (limit {:.0} s)",
        r.lap_time_s, s.limits.lap_time_max_s
    );
    println!("  distance          {:>9.1} m", r.distance_m);
    println!("  final speed       {:>9.2} km/h", r.final_speed_kmh);
    if let (Some(bs), Some(bv)) = (r.brake_start_m, r.brake_start_speed_kmh) {
        println!("  braking from      {bs:>9.0} m at {bv:.1} km/h");
    }
    match r.end {
        LapEnd::Stalled { s_m } => {
            println!("  STALLED at {s_m:.1} m: the car stopped before the finish")
        }
        _ => println!(
            "  {}",
            if r.feasible {
                "meets the lap rules"
            } else {
                "VIOLATES the lap rules (time, distance or final speed)"
            }
        ),
    }
}

pub fn save_scenario(args: ScenarioSaveArgs) -> anyhow::Result<()> {
    let s = scenario_from(&args.scenario)?;
    if args.scenario.powertrain_dir.is_some() {
        anyhow::bail!(
            "--powertrain-dir: scenario files made by `scenario save` carry the embedded powertrain; write `powertrain_dir = \"…\"` into the file by hand"
        );
    }
    let course = Course::new(&s);
    let z = match (&args.strategy, scenario_strategy(&args.scenario)?) {
        (None, None) => None,
        (p, from) => {
            Some(strategy_for(&s, &course, p.as_deref(), from, BrakeMode::Regenerative)?.z)
        }
    };
    // Built-in names as they are; a track file by its absolute path (the loader
    // resolves relative paths against the scenario file's folder).
    let track = match &args.scenario.track {
        Some(t) if Track::builtin(t).is_none() => std::fs::canonicalize(t)
            .with_context(|| format!("--track {t}"))?
            .display()
            .to_string(),
        Some(t) => t.clone(),
        None if Track::builtin(&s.track.name).is_some() => s.track.name.clone(),
        None => anyhow::bail!(
            "the scenario's track '{}' is not built in: give its file with --track",
            s.track.name
        ),
    };
    ecolap::model::scenario_file::save(&args.out, &args.name, &s, &track, z.as_deref())?;
    eprintln!("wrote {}", args.out.display());
    Ok(())
}
