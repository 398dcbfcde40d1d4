//! `ecolap simulate braking|lap`

use anyhow::Context;
use serde::Serialize;

use super::args::{BrakingArgs, LapArgs, OnOff, ScenarioArgs, ScenarioSaveArgs};
use super::{print_json, write_atomic};
use ecolap::model::scenario::{BrakingTorque, brake_node_speeds_kmh};
use ecolap::model::{Powertrain, Scenario, Track, Vehicle};
use ecolap::opt::heuristic::best_pulse_and_glide;
use ecolap::sim::ledger::{Ledger, lap_ledgers, ledger, segment_csv, segment_ledgers};
use ecolap::sim::{
    Action, BrakeMode, BrakingSetup, Course, LapEnd, LapSplit, LapSummary, Strategy, TracePoint,
    Violation, lap_splits, simulate_braking, simulate_lap, trace, verdict,
};
use ecolap::units::{j_to_kwh, mps_to_kmh};

/// The default scenario with the command line's changes applied.
pub fn scenario_from(args: &ScenarioArgs) -> anyhow::Result<Scenario> {
    let (mut s, mut torque_given) = match &args.scenario {
        Some(p) => {
            let l = ecolap::io::scenario_file::load(p)?;
            (l.scenario, l.torque_given)
        }
        None => (Scenario::default_embedded(), false),
    };
    torque_given |= args.torque_nm.is_some() || args.torque_file.is_some();
    if let Some(path) = &args.vehicle {
        let text = std::fs::read_to_string(path)
            .with_context(|| format!("{}: cannot read file", path.display()))?;
        let name = path.display().to_string();
        let v = Vehicle::from_toml(&name, &text)?;
        s.set_vehicle(v)
            .with_context(|| format!("{name}: [motor]"))?;
    }
    if let Some(dir) = &args.powertrain_dir {
        s.powertrain = Powertrain::from_dir(dir)?;
        s.powertrain_origin = ecolap::model::scenario::PowertrainOrigin::Maps {
            dir: dir.display().to_string(),
        };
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
    // A powertrain of the car's own brakes by its own optimum unless told otherwise.
    ecolap::opt::exact::own_torque_unless_given(&mut s, torque_given);
    if let Some(t) = &args.torque_nm {
        s.braking_torque = BrakingTorque::new(t).context("--torque-nm")?;
    }
    if let Some(path) = &args.torque_file {
        s.braking_torque = BrakingTorque::load(path)?;
    }
    if let Some(name) = &args.track {
        s.track = Track::load(name)?;
    }
    if let Some(n) = args.laps {
        s.race.laps = n;
    }
    if let Some(stops) = &args.stops_m {
        s.race.stops_m = stops.clone();
    }
    if let Some(t) = args.stop_dwell_s {
        s.race.stop_dwell_s = t;
    }
    if let Some(t) = args.race_time_s {
        s.race.time_max_s = Some(t);
    }
    if let Some(t) = args.time_margin_s {
        s.drivability.time_margin_s = t;
    }
    if let Some(m) = args.min_action_m {
        s.drivability.min_action_m = m;
    }
    if let Some(p) = args.max_pulses_per_lap {
        s.drivability.max_pulses_per_lap = Some(p);
    }
    if let Some(w) = args.wind_mps {
        s.weather.wind_speed_mps = w;
    }
    if let Some(d) = args.wind_from_deg {
        s.weather.wind_from_deg = d;
    }
    s.weather.validate().map_err(|e| {
        anyhow::anyhow!("wind (--wind-mps, --wind-from-deg or the scenario's [weather]): {e}")
    })?;
    s.refresh_road_load();
    s.drivability.validate().map_err(|e| {
        anyhow::anyhow!(
            "drivability (--time-margin-s, --min-action-m, --max-pulses-per-lap or the scenario's [drivability]): {e}"
        )
    })?;
    s.race
        .validate(s.track.length_m(), s.track.closed, &s.limits)
        .map_err(|msg| {
            anyhow::anyhow!(
                "race rules (--laps, --stops-m, --stop-dwell-s, --race-time-s or the scenario's [race]): {msg}"
            )
        })?;
    Ok(s)
}

fn write_trace(path: &std::path::Path, trace: &[TracePoint]) -> anyhow::Result<()> {
    let mut buf = Vec::new();
    trace::write_csv(trace, &mut buf)?;
    Ok(write_atomic(path, &buf)?)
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
            "the car never slows to 3 km/h: at some speed neither the braking \
                torque nor the resistance decelerates it (zero torque with \
                --resistance-ratio 0?)"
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
    if args.output.json {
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
    print_braking_outcome(
        report.recovery_efficiency,
        report.braking_distance_m,
        report.braking_time_s,
    );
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

/// What a lap or race run produced, as the CLI prints it (text or JSON); shared by
/// `simulate lap` and `optimize strategy`.
#[derive(Serialize, Clone)]
pub struct LapReport {
    pub energy_j: f64,
    pub drive_energy_j: f64,
    pub recovered_energy_j: f64,
    /// Time of the whole run (the race, if several laps), s.
    pub lap_time_s: f64,
    /// Its limit, s.
    pub lap_time_limit_s: f64,
    pub distance_m: f64,
    pub final_speed_kmh: f64,
    pub km_per_kwh: f64,
    pub brake_start_m: Option<f64>,
    pub brake_start_speed_kmh: Option<f64>,
    pub end: LapEnd,
    pub feasible: bool,
    pub track: String,
    /// The car: its name, mass and road load as resolved (A, B, C), and where its
    /// powertrain comes from.
    pub vehicle: String,
    pub mass_kg: f64,
    pub road_load: RoadLoad,
    pub powertrain: String,
    pub laps: usize,
    pub stops_required: usize,
    pub stops_made: u32,
    pub stops_missed: u32,
    pub stop_position_error_m: f64,
    /// Every rule the strategy and its run broke, each with its numbers (empty when legal).
    pub violations: Vec<Violation>,
    /// One entry per lap reached (time, energy, speeds at the lap lines).
    pub splits: Vec<LapSplit>,
    /// Where the energy went (`ecolap::sim::ledger`), over the run and per lap.
    pub ledger: Ledger,
    pub lap_ledgers: Vec<Ledger>,
}

/// The road load F = A + B·v + C·v² as the run used it (derived terms resolved,
/// the resistance ratio applied).
#[derive(Serialize, Clone, Copy)]
pub struct RoadLoad {
    pub a_n: f64,
    pub b_n_per_mps: f64,
    pub c_n_per_mps2: f64,
    pub air_density_kg_per_m3: f64,
}

impl RoadLoad {
    pub fn of(s: &Scenario) -> Self {
        let r = &s.vehicle.resistance;
        Self {
            a_n: r.ratio * r.a_n,
            b_n_per_mps: r.ratio * r.b_n_per_mps,
            c_n_per_mps2: r.ratio * r.c_n_per_mps2,
            air_density_kg_per_m3: r.air_density_kg_per_m3,
        }
    }
}

/// The report of a run of strategy `z`: its summary, the splits read off its
/// trace, and the rules it broke ([`ecolap::sim::rules::verdict`]).
pub fn lap_report(s: &Scenario, sum: &LapSummary, trace: &[TracePoint], z: &[Action]) -> LapReport {
    let verdict = verdict(s, z, sum);
    LapReport {
        energy_j: sum.energy_j,
        drive_energy_j: sum.drive_energy_j,
        recovered_energy_j: sum.recovered_energy_j,
        lap_time_s: sum.lap_time_s,
        lap_time_limit_s: s.race_time_max_s(),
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
        feasible: verdict.is_legal(),
        track: s.track.name.clone(),
        vehicle: s.vehicle.name.clone(),
        mass_kg: s.vehicle.mass_kg,
        road_load: RoadLoad::of(s),
        powertrain: s.powertrain_description(),
        laps: s.race.laps,
        stops_required: s.race.laps * s.race.stops_m.len(),
        stops_made: sum.stops_made,
        stops_missed: sum.stops_missed,
        stop_position_error_m: sum.stop_position_error_m,
        violations: verdict.violations,
        splits: lap_splits(trace, s.track.length_m(), s.race.laps),
        ledger: ledger(s, trace),
        lap_ledgers: lap_ledgers(s, trace),
    }
}

/// Runs strategy `z` with a trace and reports it.
pub fn run_report(
    s: &Scenario,
    course: &Course,
    z: &[Action],
    brake: BrakeMode,
) -> (LapReport, Vec<TracePoint>) {
    let mut tr = Vec::new();
    let sum = simulate_lap(s, course, z, brake, Some(&mut tr));
    (lap_report(s, &sum, &tr, z), tr)
}

pub fn lap(args: LapArgs) -> anyhow::Result<()> {
    let s = scenario_from(&args.scenario)?;
    let course = Course::new(&s);
    let brake = BrakeMode::with_regen(args.regen == OnOff::On);
    let strategy = strategy_for(
        &s,
        &course,
        args.strategy.as_deref(),
        scenario_strategy(&args.scenario)?,
        brake,
    )?;
    let (report, tr) = run_report(&s, &course, strategy.actions(), brake);
    if let Some(p) = &args.trace_csv {
        write_trace(p, &tr)?;
    }
    if let Some(p) = &args.ledger_csv {
        let rows = segment_ledgers(&s, strategy.actions(), &tr);
        write_atomic(p, segment_csv(&rows).as_bytes())?;
    }
    if args.output.json {
        return print_json(&report);
    }
    print_lap(&report, &s);
    if args.ledger {
        print_ledger(&report);
    }
    Ok(())
}

/// The energy ledger as a table: each term, J and share of the drive energy.
fn print_ledger(r: &LapReport) {
    let l = &r.ledger;
    println!("where the energy goes            J   of drive");
    for (name, j) in l.terms() {
        println!(
            "  {name:<27} {j:>9.1} {:>8.2} %",
            100.0 * j / r.drive_energy_j.max(1e-9)
        );
    }
    println!(
        "  {:<27} {:>9.1}   (net {:.1} J: the loss terms close on it to {:.3} %)",
        "sum of the loss terms",
        l.net_j(),
        r.energy_j,
        100.0 * (l.net_j() - r.energy_j).abs() / r.energy_j.abs().max(1.0)
    );
}

/// The lines of a braking report after the energies: efficiency, distance, time.
pub fn print_braking_outcome(recovery_efficiency: f64, distance_m: f64, time_s: f64) {
    println!(
        "  recovery efficiency  {:>9.2} %",
        100.0 * recovery_efficiency
    );
    println!("  braking distance     {distance_m:>9.2} m");
    println!("  braking time         {time_s:>9.2} s");
}

/// The 0-based index of `--lap K` (1-based), checked against the race's laps.
#[cfg(feature = "render")]
pub fn lap_index(s: &Scenario, lap: usize) -> anyhow::Result<usize> {
    if lap == 0 || lap > s.race.laps {
        anyhow::bail!(
            "--lap: expected a lap from 1 to {} (the race's laps), found {lap}",
            s.race.laps
        );
    }
    Ok(lap - 1)
}

/// The strategy a scenario file carries, if any.
pub fn scenario_strategy(args: &ScenarioArgs) -> anyhow::Result<Option<Vec<Action>>> {
    Ok(match &args.scenario {
        Some(p) => ecolap::io::scenario_file::load(p)?.strategy,
        None => None,
    })
}

/// The strategy from a file (checked against the track), else the scenario file's,
/// else the default one.
pub fn strategy_for(
    s: &Scenario,
    course: &Course,
    path: Option<&std::path::Path>,
    from_scenario: Option<Vec<Action>>,
    brake: BrakeMode,
) -> anyhow::Result<Strategy> {
    let strategy = match (path, from_scenario) {
        (Some(p), _) => Strategy::load(p)?,
        (None, Some(z)) => Strategy::new(z)?,
        (None, None) => return Ok(best_pulse_and_glide(s, course, brake)),
    };
    let n = s.segment_count();
    if strategy.len() != n {
        anyhow::bail!(
            "strategy has {} values but {} lap(s) of the track '{}' ({:.0} m) need {n} (one per {} m of every lap)",
            strategy.len(),
            s.race.laps,
            s.track.name,
            s.track.length_m(),
            s.limits.segment_m
        );
    }
    Ok(strategy)
}

/// Prints a run report as text.
pub fn print_lap(r: &LapReport, s: &Scenario) {
    if r.laps > 1 {
        println!(
            "race of {} laps of {} ({:.0} m), {}, {:.1} kg",
            r.laps,
            r.track,
            s.race_length_m(),
            r.vehicle,
            s.vehicle.mass_kg
        );
    } else {
        println!(
            "lap of {} ({:.0} m), {}, {:.1} kg",
            r.track,
            s.track.length_m(),
            r.vehicle,
            s.vehicle.mass_kg
        );
    }
    let l = r.road_load;
    println!(
        "  road load         A {:.3} N, B {:.4} N/(m/s), C {:.5} N/(m/s)²; {}",
        l.a_n, l.b_n_per_mps, l.c_n_per_mps2, r.powertrain
    );
    println!(
        "  net energy        {:>9.1} J  ({:.0} km/kWh)",
        r.energy_j, r.km_per_kwh
    );
    println!("  drive energy      {:>9.1} J", r.drive_energy_j);
    println!("  recovered energy  {:>9.1} J", r.recovered_energy_j);
    println!(
        "  {}          {:>9.1} s  (limit {:.0} s)",
        if r.laps > 1 { "race time" } else { "lap time " },
        r.lap_time_s,
        r.lap_time_limit_s
    );
    println!("  distance          {:>9.1} m", r.distance_m);
    println!("  final speed       {:>9.2} km/h", r.final_speed_kmh);
    if let (Some(bs), Some(bv)) = (r.brake_start_m, r.brake_start_speed_kmh) {
        println!("  braking from      {bs:>9.0} m at {bv:.1} km/h");
    }
    if r.stops_required > 0 {
        println!(
            "  mandatory stops   {:>9} of {} made at {} m{}{}",
            r.stops_made,
            r.stops_required,
            s.race
                .stops_m
                .iter()
                .map(|d| format!("{d:.0}"))
                .collect::<Vec<_>>()
                .join(", "),
            if r.stops_missed > 0 {
                format!(", {} MISSED", r.stops_missed)
            } else {
                String::new()
            },
            if r.stop_position_error_m > 0.0 {
                format!(", {:.2} m outside the stop boxes", r.stop_position_error_m)
            } else {
                String::new()
            }
        );
    }
    if r.laps > 1 {
        println!("  lap   time s   energy J   start km/h   end km/h");
        for l in &r.splits {
            println!(
                "  {:>3} {:>8.1} {:>10.1} {:>12.1} {:>10.1}",
                l.lap, l.time_s, l.energy_j, l.start_speed_kmh, l.end_speed_kmh
            );
        }
    }
    if r.violations.is_empty() {
        println!(
            "  {}",
            if r.laps > 1 || r.stops_required > 0 {
                "meets the race rules"
            } else {
                "meets the lap rules"
            }
        );
    } else {
        println!("  VIOLATES {} rule(s):", r.violations.len());
        for v in &r.violations {
            println!("    - {v}");
        }
    }
}

pub fn save_scenario(args: ScenarioSaveArgs) -> anyhow::Result<()> {
    let s = scenario_from(&args.scenario)?;
    if args.scenario.powertrain_dir.is_some() {
        anyhow::bail!(
            "--powertrain-dir: scenario files made by `scenario save` carry the \
                embedded powertrain; write `powertrain_dir = \"…\"` into the file by \
                hand"
        );
    }
    let course = Course::new(&s);
    let z = match (&args.strategy, scenario_strategy(&args.scenario)?) {
        (None, None) => None,
        (p, from) => Some(
            strategy_for(&s, &course, p.as_deref(), from, BrakeMode::Regenerative)?.into_actions(),
        ),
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
    // The team's logger, as the scenario given describes it.
    let logger = match &args.scenario.scenario {
        Some(p) => ecolap::io::scenario_file::load(p)?.log_columns,
        None => None,
    };
    ecolap::io::scenario_file::save(
        &args.out,
        &args.name,
        &s,
        &track,
        z.as_deref(),
        logger.as_ref(),
    )?;
    eprintln!("wrote {}", args.out.display());
    Ok(())
}
