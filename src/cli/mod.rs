//! Command-line definitions (clap) and dispatch. Each command prints JSON with
//! `--json`, readable text otherwise; errors go to stderr with a non-zero exit.

mod args;
mod compare;
mod fit;
mod from_state;
mod log;
mod on_time;
mod optimize;
mod progress;
mod race;
#[cfg(feature = "render")]
mod render;
mod robustness;
#[cfg(feature = "gui")]
mod screenshot;
mod simulate;
mod track;
mod vehicle;
mod whatif;

pub use args::Cli;
use args::{
    Command, FitCommand, LogCommand, OptimizeCommand, RaceCommand, ScenarioCommand,
    SimulateCommand, TrackCommand, VehicleCommand,
};

/// Runs one parsed command line.
pub fn run(cli: Cli) -> anyhow::Result<()> {
    match cli.command {
        #[cfg(feature = "gui")]
        None => ecolap::app::run(),
        #[cfg(not(feature = "gui"))]
        None => anyhow::bail!(
            "this build has no desktop app (feature `gui`); try `ecolap --help` for the command-line tools"
        ),
        #[cfg(feature = "gui")]
        Some(Command::Screenshot(a)) => screenshot::screenshot(a),
        #[cfg(feature = "gui")]
        Some(Command::Briefing(a)) => screenshot::briefing(a),
        Some(Command::Simulate { command }) => match command {
            SimulateCommand::Braking(a) => simulate::braking(a),
            SimulateCommand::Lap(a) => simulate::lap(a),
        },
        Some(Command::Optimize { command }) => match command {
            OptimizeCommand::Braking(a) => optimize::braking(a),
            OptimizeCommand::Strategy(a) => optimize::strategy(a),
        },
        Some(Command::Sensitivity(a)) => optimize::sensitivity(a),
        Some(Command::Whatif(a)) => whatif::whatif(a),
        #[cfg(feature = "render")]
        Some(Command::Render(a)) => render::render(a),
        Some(Command::Scenario { command }) => match command {
            ScenarioCommand::Save(a) => simulate::save_scenario(a),
        },
        Some(Command::Vehicle { command }) => match command {
            VehicleCommand::New(a) => vehicle::new(a),
            VehicleCommand::Check(a) => vehicle::check(a),
        },
        Some(Command::Fit { command }) => match command {
            FitCommand::Coastdown(a) => fit::coastdown(a),
            FitCommand::Powertrain(a) => fit::powertrain(a),
            FitCommand::Lap(a) => fit::lap(*a),
        },
        Some(Command::Track { command }) => match command {
            TrackCommand::Info(a) => track::info(a),
            TrackCommand::Import(a) => track::import(a),
        },
        Some(Command::Compare(a)) => compare::compare(a),
        Some(Command::Robustness(a)) => robustness::robustness(a),
        Some(Command::Log { command }) => match command {
            LogCommand::Import(a) => log::import(a),
        },
        Some(Command::Race { command }) => match command {
            RaceCommand::Follow(a) => race::follow(a),
        },
    }
}

/// Prints `value` as pretty JSON on stdout.
pub fn print_json<T: serde::Serialize>(value: &T) -> anyhow::Result<()> {
    println!("{}", serde_json::to_string_pretty(value)?);
    Ok(())
}

pub use ecolap::io::write_atomic;
#[cfg(feature = "render")]
pub use ecolap::io::write_png;
