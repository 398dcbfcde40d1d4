//! The command-line grammar.

use std::path::PathBuf;

use clap::{Args, Parser, Subcommand, ValueEnum};

#[derive(Parser, Debug)]
#[command(name = "ecolap", version, about = "Energy-efficient driving strategy for the Shell Eco-Marathon (SZEmission at TT Circuit Assen)")]
pub struct Cli {
    #[command(subcommand)]
    pub command: Option<Command>,
}

#[derive(Subcommand, Debug)]
pub enum Command {
    /// Run one simulation and print its summary.
    Simulate {
        #[command(subcommand)]
        command: SimulateCommand,
    },
    /// Inspect tracks.
    Track {
        #[command(subcommand)]
        command: TrackCommand,
    },
}

#[derive(Subcommand, Debug)]
pub enum SimulateCommand {
    /// Braking from 30 km/h to 3 km/h on a flat straight with a braking-torque function.
    Braking(BrakingArgs),
    /// One lap from rest with a driving strategy.
    Lap(LapArgs),
}

#[derive(Subcommand, Debug)]
pub enum TrackCommand {
    /// Length, elevation range and sample count of a track.
    Info(TrackInfoArgs),
}

/// Changes to the embedded default scenario shared by several commands.
#[derive(Args, Debug, Clone)]
pub struct ScenarioArgs {
    /// Vehicle mass with driver, kg [default: 164.5].
    #[arg(long)]
    pub mass_kg: Option<f64>,
    /// Scale of the driving resistance (1.0 = reference vehicle).
    #[arg(long)]
    pub resistance_ratio: Option<f64>,
    /// Braking-torque function: 13 values in Nm (≤ 0) at 0, 2.5, …, 30 km/h.
    #[arg(long, value_delimiter = ',', allow_hyphen_values = true, num_args = 1, conflicts_with = "torque_file")]
    pub torque_nm: Option<Vec<f64>>,
    /// Braking-torque function from a JSON file with a `torque_nm` array
    /// (as written by `optimize braking --save`).
    #[arg(long)]
    pub torque_file: Option<PathBuf>,
    /// Track: a built-in name (assen_eco, assen_gp) or a track CSV file.
    #[arg(long)]
    pub track: Option<String>,
}

#[derive(Args, Debug)]
pub struct BrakingArgs {
    #[command(flatten)]
    pub scenario: ScenarioArgs,
    /// Print JSON instead of text.
    #[arg(long)]
    pub json: bool,
    /// Write the trace (t, s, v, torque, rpm, powers, energy, mode) to this CSV file.
    #[arg(long)]
    pub trace_csv: Option<PathBuf>,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum OnOff {
    On,
    Off,
}

#[derive(Args, Debug)]
pub struct LapArgs {
    #[command(flatten)]
    pub scenario: ScenarioArgs,
    /// Strategy JSON file with a `z` array (−1 brake, 0 coast, 1 drive; one per 10 m).
    /// Default: the best pulse-and-glide strategy over a small grid of speed bands.
    #[arg(long)]
    pub strategy: Option<PathBuf>,
    /// Regenerative braking for z = −1 (off: the hydraulic brake, nothing recovered).
    #[arg(long, value_enum, default_value = "on")]
    pub regen: OnOff,
    /// Print JSON instead of text.
    #[arg(long)]
    pub json: bool,
    /// Write the trace to this CSV file.
    #[arg(long)]
    pub trace_csv: Option<PathBuf>,
}

#[derive(Args, Debug)]
pub struct TrackInfoArgs {
    /// A built-in name (assen_eco, assen_gp) or a track CSV file.
    #[arg(long, default_value = "assen_eco")]
    pub track: String,
    /// Print JSON instead of text.
    #[arg(long)]
    pub json: bool,
}
