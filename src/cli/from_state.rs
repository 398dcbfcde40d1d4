//! `optimize strategy --from-lap L --from-m S --from-speed-kmh V --elapsed-s T`: the
//! DP's plan for the rest of a race from a mid-race state, its projected finish
//! time and energy, and the instructions of the lap the car is on.

use std::time::Instant;

use anyhow::Context;
use serde::Serialize;

use super::args::{OnOff, OptStrategyArgs};
use super::print_json;
use ecolap::model::Scenario;
use ecolap::opt::dp::DpSettings;
use ecolap::opt::replan::{RaceState, Replan, replan};
use ecolap::sim::BrakeMode;
use ecolap::units::kmh_to_mps;

#[derive(Serialize)]
struct Report<'a> {
    #[serde(flatten)]
    replan: &'a Replan,
    race_time_max_s: f64,
    /// Time left against the limit at the projected finish, s.
    projected_margin_s: f64,
    /// The instructions of the lap the car is on, from where it is.
    instructions: Vec<String>,
    elapsed_s: f64,
}

/// The state the options give, or why not.
fn state_of(args: &OptStrategyArgs) -> anyhow::Result<RaceState> {
    let f = &args.from;
    let need =
        |v: Option<f64>, name: &str| v.with_context(|| format!("{name} is needed with --from-lap"));
    Ok(RaceState {
        lap: f.from_lap.context("--from-lap")?,
        lap_m: need(f.from_m, "--from-m")?,
        speed_mps: kmh_to_mps(need(f.from_speed_kmh, "--from-speed-kmh")?),
        elapsed_s: need(f.elapsed_s, "--elapsed-s")?,
        energy_j: f.energy_so_far_j,
    })
}

/// Plans the rest of the race and prints it.
pub fn rest_of_race(
    args: &OptStrategyArgs,
    s: &Scenario,
    t_command: Instant,
) -> anyhow::Result<()> {
    if args.save.is_some() || args.trace_csv.is_some() || args.compare {
        anyhow::bail!(
            "--from-lap plans the rest of a race: --save, --trace-csv and --compare are for whole-race plans"
        );
    }
    let state = state_of(args)?;
    let brake = BrakeMode::with_regen(args.regen == OnOff::On);
    let settings = DpSettings {
        speed_step_mps: args.dp_speed_step_mps,
        ..DpSettings::default()
    };
    let r = replan(s, brake, &settings, &state).map_err(|e| {
        // The options by the names the user typed.
        anyhow::anyhow!(
            "{}",
            e.to_string()
                .replace("from_lap", "--from-lap")
                .replace("from_m", "--from-m")
                .replace("from_speed", "--from-speed-kmh")
                .replace("elapsed_s", "--elapsed-s")
                .replace("energy_j", "--energy-so-far-j")
        )
    })?;
    let instructions: Vec<String> = r
        .lap_instructions(s, brake, state.lap)
        .iter()
        .map(|i| i.text())
        .collect();
    let limit_s = s.race_time_max_s();
    let report = Report {
        replan: &r,
        race_time_max_s: limit_s,
        projected_margin_s: limit_s - r.projected_race_time_s,
        instructions,
        elapsed_s: t_command.elapsed().as_secs_f64(),
    };
    if args.output.json {
        return print_json(&report);
    }
    println!(
        "From lap {} of {} at {:.0} m ({:.0} m: where the plan starts, coasting to it), {:.1} km/h, {:.1} s on the clock:",
        state.lap,
        s.race.laps,
        state.lap_m,
        r.from_race_m - (state.lap - 1) as f64 * s.track.length_m(),
        3.6 * state.speed_mps,
        state.elapsed_s
    );
    println!(
        "  rest of the race  {:.1} J, finish at {:.1} s (limit {:.1} s, margin {:+.1} s)",
        r.rest_energy_j, r.projected_race_time_s, limit_s, report.projected_margin_s
    );
    println!(
        "  projected energy  {:.1} J ({:.1} J so far)",
        r.projected_energy_j, state.energy_j
    );
    if !r.feasible || !r.legal {
        println!(
            "  NOT ON TIME OR NOT LEGAL from this state: the fastest plan found breaks {}",
            if r.broken.is_empty() {
                "the plan's margin".to_string()
            } else {
                r.broken.join(", ")
            }
        );
    }
    println!("  this lap:");
    for line in &report.instructions {
        println!("    {line}");
    }
    println!(
        "  solved in {:.3} s ({:.3} s the whole command)",
        r.solve_s, report.elapsed_s
    );
    Ok(())
}
