//! The command-line grammar.

use ecolap::opt::defaults;
use std::path::PathBuf;

use clap::{Args, Parser, Subcommand, ValueEnum};

#[derive(Parser, Debug)]
#[command(
    name = "ecolap",
    version,
    about = "Energy-efficient driving strategy for the Shell Eco-Marathon (SZEmission at TT Circuit Assen)"
)]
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
    /// Optimise the braking-torque function or the lap strategy.
    Optimize {
        #[command(subcommand)]
        command: OptimizeCommand,
    },
    /// The braking optimisation repeated with scaled mass and resistance (paper's sensitivity analysis).
    Sensitivity(SensitivityArgs),
    /// What-if: the DP optimum of the scenario and of changed copies of it, with
    /// each case's energy, time and difference from the baseline.
    Whatif(WhatifArgs),
    /// Render the 3D view offscreen to PNG (no window or display needed).
    #[cfg(feature = "render")]
    Render(RenderArgs),
    /// Render the whole app offscreen to PNG (egui + the 3D view; no display needed).
    #[cfg(feature = "gui")]
    Screenshot(ScreenshotArgs),
    /// Scenario files.
    Scenario {
        #[command(subcommand)]
        command: ScenarioCommand,
    },
    /// Vehicle files: a commented template, and a check of your car as ecolap sees it.
    Vehicle {
        #[command(subcommand)]
        command: VehicleCommand,
    },
    /// Fit model parameters to measurements.
    Fit {
        #[command(subcommand)]
        command: FitCommand,
    },
    /// Render a one-page driver briefing sheet (map with numbered action changes,
    /// the list of changes, speed profile, summary) to PNG.
    #[cfg(feature = "gui")]
    Briefing(BriefingArgs),
    /// Inspect tracks.
    Track {
        #[command(subcommand)]
        command: TrackCommand,
    },
    /// Plan against reality: a logged run beside the plan, lap by lap (measured,
    /// the driver's actions replayed through the model, the plan), with the speed
    /// residual and where the driver's action differed from the plan.
    Compare(CompareArgs),
    /// A plan driven many times as a driver drives it (switch points and speeds
    /// missed, a reaction delay) with an uncertain car (mass, resistance, wind):
    /// energy and finish time as distributions, the chance of finishing on time.
    Robustness(RobustnessArgs),
    /// Logged runs from the car's logger.
    Log {
        #[command(subcommand)]
        command: LogCommand,
    },
    /// Race day: follow the race from the car's telemetry.
    Race {
        #[command(subcommand)]
        command: RaceCommand,
    },
}

#[derive(Subcommand, Debug)]
pub enum RaceCommand {
    /// Follow a race as it is driven: every sample placed in the race with time
    /// ahead of or behind the plan, energy against it and the projected finish;
    /// at each lap line the laps left re-planned from the measured state and the
    /// lap's instructions given as a radio call. The telemetry is logger CSV (the
    /// header line first, as `log import` reads it, or --columns; distance_m or
    /// GPS), from a growing file, standard input or an MQTT topic (one line per
    /// message).
    Follow(RaceFollowArgs),
}

#[derive(Args, Debug)]
#[command(group(clap::ArgGroup::new("source").required(true).args(["log", "mqtt"])))]
pub struct RaceFollowArgs {
    /// The logger's CSV as it grows (`-`: standard input). Without
    /// --replay-speed, the end of the file is waited at, as `tail -f` does.
    #[arg(long)]
    pub log: Option<PathBuf>,
    /// Play a finished log as if live at this multiple of real time (0: as fast
    /// as it can); the end of the file ends it.
    #[arg(long, requires = "log")]
    pub replay_speed: Option<f64>,
    /// An MQTT broker, HOST:PORT, to subscribe to --topic.
    #[arg(long, requires = "topic")]
    pub mqtt: Option<String>,
    /// The MQTT topic the logger's lines arrive on.
    #[arg(long, requires = "mqtt")]
    pub topic: Option<String>,
    /// Stop after this long without a sample, s.
    #[arg(long, default_value_t = 300.0)]
    pub idle_timeout_s: f64,
    /// Print a position line at most this often (race clock), s; every event
    /// else is printed as it comes (JSON: every sample).
    #[arg(long, default_value_t = 10.0)]
    pub every_s: f64,
    /// Regenerative braking in the model (off: the hydraulic-brake reference).
    #[arg(long, value_enum, default_value = "on")]
    pub regen: OnOff,
    #[command(flatten)]
    pub format: LogFormatArgs,
    #[command(flatten)]
    pub scenario: ScenarioArgs,
    /// One JSON object per line: `{"event": "position" | "lap" | "replan" |
    /// "finish" | "skipped" | "connection", …}`.
    #[arg(long)]
    pub json: bool,
}

#[derive(Subcommand, Debug)]
pub enum LogCommand {
    /// Read a logger CSV (time_s; speed_kmh or speed_mps; distance_m and/or
    /// latitude_deg + longitude_deg; power_w, voltage_v + current_a, or energy_j) and
    /// cut it into laps of the track: each lap's measured time, energy and speeds.
    Import(LogImportArgs),
}

#[derive(Args, Debug)]
pub struct CompareArgs {
    /// The logger's CSV file (see `log import`).
    #[arg(long)]
    pub log: PathBuf,
    /// The plan (JSON with `z`) [default: the scenario's strategy, else its DP
    /// optimum].
    #[arg(long)]
    pub strategy: Option<PathBuf>,
    /// Write a plot of logged and planned speed by distance, deviations shaded.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Regenerative braking in the model (off: the hydraulic-brake reference).
    #[arg(long, value_enum, default_value = "on")]
    pub regen: OnOff,
    #[command(flatten)]
    pub format: LogFormatArgs,
    #[command(flatten)]
    pub scenario: ScenarioArgs,
    #[command(flatten)]
    pub output: OutputArgs,
}

#[derive(Args, Debug)]
pub struct RobustnessArgs {
    /// The plan (JSON with `z`) [default: the scenario's strategy, else its DP
    /// optimum].
    #[arg(long)]
    pub strategy: Option<PathBuf>,
    /// Runs of the Monte Carlo.
    #[arg(long, default_value_t = 10_000)]
    pub runs: usize,
    /// Seed of the draws (run k draws from stream k: the same for any thread count).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    #[command(flatten)]
    pub spreads: SpreadArgs,
    /// Write histograms of energy and finish time to this PNG.
    #[arg(long)]
    pub plot: Option<PathBuf>,
    /// Also find a plan for the expected energy: a local search from the plan
    /// (switches moved a segment at a time) costed by the mean of `--search-runs`
    /// runs with the same draws, never less often on time; both plans are then
    /// reported on `--runs` runs of the next seed.
    #[arg(long)]
    pub expected: bool,
    /// Runs per plan tried by `--expected`.
    #[arg(long, default_value_t = 400)]
    pub search_runs: usize,
    /// Most moves of the `--expected` search.
    #[arg(long, default_value_t = 40)]
    pub search_rounds: usize,
    /// With `--expected`: write the plan for the expected energy (JSON with `z`,
    /// loadable by `--strategy` anywhere).
    #[arg(long)]
    pub save: Option<PathBuf>,
    /// Regenerative braking in the model (off: the hydraulic-brake reference).
    #[arg(long, value_enum, default_value = "on")]
    pub regen: OnOff,
    #[command(flatten)]
    pub scenario: ScenarioArgs,
    #[command(flatten)]
    pub output: OutputArgs,
}

/// How far a driver and the car stray from the plan (docs/robustness.md gives
/// the defaults' sources).
#[derive(Args, Debug, Clone)]
pub struct SpreadArgs {
    /// Standard deviation of a switch made by the track (a marker), m.
    #[arg(long, allow_negative_numbers = true, default_value_t = ecolap::sim::robustness::Spreads::DEFAULT.switch_sd_m)]
    pub switch_sd_m: f64,
    /// Standard deviation of a switch made by the speedometer (inside a pulse
    /// stretch, the end of a drive-off), km/h.
    #[arg(long, allow_negative_numbers = true, default_value_t = ecolap::sim::robustness::Spreads::DEFAULT.speed_sd_kmh)]
    pub speed_sd_kmh: f64,
    /// The driver's delay at every switch, s.
    #[arg(long, allow_negative_numbers = true, default_value_t = ecolap::sim::robustness::Spreads::DEFAULT.reaction_s)]
    pub reaction_s: f64,
    /// Standard deviation of the car's mass, kg.
    #[arg(long, allow_negative_numbers = true, default_value_t = ecolap::sim::robustness::Spreads::DEFAULT.mass_sd_kg)]
    pub mass_sd_kg: f64,
    /// Relative standard deviation of the resistance ratio (0.03: 3 %).
    #[arg(long, allow_negative_numbers = true, default_value_t = ecolap::sim::robustness::Spreads::DEFAULT.resistance_sd)]
    pub resistance_sd: f64,
    /// Standard deviation of each component (east, north) of a steady wind, m/s.
    #[arg(long, allow_negative_numbers = true, default_value_t = ecolap::sim::robustness::Spreads::DEFAULT.wind_sd_mps)]
    pub wind_sd_mps: f64,
}

#[derive(Args, Debug)]
pub struct LogImportArgs {
    /// The logger's CSV file.
    pub input: PathBuf,
    #[command(flatten)]
    pub format: LogFormatArgs,
    #[command(flatten)]
    pub scenario: ScenarioArgs,
    #[command(flatten)]
    pub output: OutputArgs,
}

#[derive(Subcommand, Debug)]
pub enum SimulateCommand {
    /// Braking from 30 km/h to 3 km/h on a flat straight with a braking-torque function.
    Braking(BrakingArgs),
    /// One lap from rest with a driving strategy.
    Lap(LapArgs),
}

#[derive(Subcommand, Debug)]
pub enum OptimizeCommand {
    /// The regenerative braking-torque function (GA, several attempts, certified against the exact optimum).
    Braking(OptBrakingArgs),
    /// The lap (or race) driving strategy: GA over z ∈ {−1, 0, 1} per 10 m, or DP.
    Strategy(OptStrategyArgs),
}

#[derive(Args, Debug)]
pub struct OptStrategyArgs {
    #[command(flatten)]
    pub scenario: ScenarioArgs,
    #[command(flatten)]
    pub ga: GaArgs,
    /// Optimiser: the genetic algorithm, or the dynamic-programming global optimum.
    #[arg(long, value_enum, default_value = "ga")]
    pub method: Method,
    /// The GA's genome: a speed band per 100 m with a local search of the actions
    /// at the end (bands), or the paper's one action per 10 m (plain).
    #[arg(long = "ga", value_enum, default_value = "bands")]
    pub ga_genome: GaGenomeArg,
    /// Regenerative braking in the final stop (off: the hydraulic-brake reference).
    #[arg(long, value_enum, default_value = "on")]
    pub regen: OnOff,
    /// DP speed-grid step, m/s.
    #[arg(long, default_value_t = 0.01)]
    pub dp_speed_step_mps: f64,
    /// Also solve the DP at half the speed step and report how far the energy
    /// moves (`dp_resolution_j`); about doubles the solve.
    #[arg(long)]
    pub resolution_check: bool,
    /// DP: solve again on a tube about the plan (a 4× finer speed grid, 0.6 m/s
    /// either side of its speeds) and keep the better plan (`dp_refined_j`: what
    /// it saved). auto: where the actions are free (no minimum run beyond one
    /// segment, no pulse cap), as in the unconstrained optimum behind the price of
    /// drivability.
    #[arg(long, value_enum, default_value = "auto")]
    pub dp_refine: DpRefineArg,
    /// Population size.
    #[arg(long, default_value_t = defaults::STRATEGY_POPULATION)]
    pub population: usize,
    /// Lap time limit, s [default: 342, or the scenario file's]; a race of several
    /// laps must finish within laps × this unless --race-time-s says otherwise.
    #[arg(long, allow_negative_numbers = true)]
    pub lap_time_s: Option<f64>,
    /// Run GA and DP, each with regen on and off, and print one comparison table.
    #[arg(long)]
    pub compare: bool,
    /// Save the strategy (JSON with `z`, loadable by `simulate lap --strategy`).
    #[arg(long)]
    pub save: Option<PathBuf>,
    /// Write the trace of the optimal lap to this CSV file.
    #[arg(long)]
    pub trace_csv: Option<PathBuf>,
    /// Choose the time margin by risk: the smallest margin whose DP plan,
    /// driven as a driver drives it (the spreads below, `ecolap robustness`),
    /// finishes on time with this probability (e.g. 0.95). Chosen on `--seed`,
    /// reported on the next seed.
    #[arg(long)]
    pub on_time_probability: Option<f64>,
    /// Runs of the Monte Carlo per margin tried with `--on-time-probability`.
    #[arg(long, default_value_t = 2000)]
    pub risk_runs: usize,
    #[command(flatten)]
    pub spreads: SpreadArgs,
    #[command(flatten)]
    pub from: FromStateArgs,
    #[command(flatten)]
    pub output: OutputArgs,
}

/// How to read a logger's file.
#[derive(Args, Debug, Clone, Default)]
pub struct LogFormatArgs {
    /// The logger's columns, for a file without a header: quantity=column (from
    /// 1), e.g. `time=1,lat=2,lon=3,speed_kmh=4,throttle_pct=5,power_w=6`
    /// (quantities: time, speed_kmh, speed_mps, distance_m, lat, lon, power_w,
    /// voltage_v, current_a, energy_j, throttle_pct, ignore; a header line is
    /// skipped) [default: the scenario's `[logger] columns`, else the header].
    #[arg(long)]
    pub columns: Option<String>,
}

/// A mid-race state to plan the rest of the race from (the DP's plan).
#[derive(Args, Debug, Clone, Copy)]
pub struct FromStateArgs {
    /// Plan the rest of the race from this lap (1-based), with --from-m,
    /// --from-speed-kmh and --elapsed-s.
    #[arg(long, requires_all = ["from_m", "from_speed_kmh", "elapsed_s"])]
    pub from_lap: Option<usize>,
    /// Distance into that lap, m (inside a 10 m segment the car is taken to coast
    /// to its end, where the plan starts).
    #[arg(long, allow_negative_numbers = true, requires = "from_lap")]
    pub from_m: Option<f64>,
    /// Speed there, km/h.
    #[arg(long, allow_negative_numbers = true, requires = "from_lap")]
    pub from_speed_kmh: Option<f64>,
    /// The race clock there, s.
    #[arg(long, allow_negative_numbers = true, requires = "from_lap")]
    pub elapsed_s: Option<f64>,
    /// Net energy spent so far, J (added to the projected energy).
    #[arg(
        long,
        allow_negative_numbers = true,
        requires = "from_lap",
        default_value_t = 0.0
    )]
    pub energy_so_far_j: f64,
}

/// GA settings shared by the optimisers.
#[derive(Args, Debug, Clone)]
pub struct GaArgs {
    /// Base seed; attempt k uses seed + k.
    #[arg(long, default_value_t = defaults::SEED)]
    pub seed: u64,
    /// Maximum generations per attempt (the run may stop earlier on stall).
    #[arg(long)]
    pub generations: Option<usize>,
}

#[derive(Args, Debug)]
pub struct OptBrakingArgs {
    #[command(flatten)]
    pub scenario: ScenarioArgs,
    #[command(flatten)]
    pub ga: GaArgs,
    /// Independent attempts; the best is kept.
    #[arg(long, default_value_t = defaults::BRAKING_ATTEMPTS)]
    pub attempts: usize,
    /// Population size.
    #[arg(long, default_value_t = defaults::BRAKING_POPULATION)]
    pub population: usize,
    /// Save the optimal torque function (JSON, usable as --torque-file).
    #[arg(long)]
    pub save: Option<PathBuf>,
    #[command(flatten)]
    pub output: OutputArgs,
}

#[derive(Args, Debug)]
pub struct SensitivityArgs {
    #[command(flatten)]
    pub scenario: ScenarioArgs,
    #[command(flatten)]
    pub ga: GaArgs,
    /// Mass ratios (resistance held at 1).
    #[arg(long, value_delimiter = ',', default_values_t = defaults::SWEEP_MASS_RATIOS)]
    pub mass_ratios: Vec<f64>,
    /// Resistance ratios (mass held at 1).
    #[arg(long, value_delimiter = ',', default_values_t = defaults::SWEEP_RESISTANCE_RATIOS)]
    pub resistance_ratios: Vec<f64>,
    /// GA attempts per case.
    #[arg(long, default_value_t = defaults::SWEEP_ATTEMPTS)]
    pub attempts: usize,
    /// Population size.
    #[arg(long, default_value_t = defaults::BRAKING_POPULATION)]
    pub population: usize,
    #[command(flatten)]
    pub output: OutputArgs,
}

#[derive(Subcommand, Debug)]
pub enum ScenarioCommand {
    /// Write the scenario (the default, or --scenario with the other options applied)
    /// as a self-contained scenario file.
    Save(ScenarioSaveArgs),
}

#[derive(Subcommand, Debug)]
pub enum VehicleCommand {
    /// Write a commented vehicle template (every field with its unit, meaning and
    /// typical values) that loads as it is.
    New(VehicleNewArgs),
    /// Print the car a vehicle file describes (A, B, C, the envelope at a few
    /// speeds, peak efficiencies) or name every missing or invalid field at once.
    Check(VehicleCheckArgs),
}

/// Which kind of Eco-Marathon car a template is for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum VehicleClass {
    Prototype,
    UrbanConcept,
}

#[derive(Args, Debug)]
pub struct VehicleNewArgs {
    /// The file to write (folders are created).
    #[arg(long)]
    pub out: PathBuf,
    /// Typical values for this class of car.
    #[arg(long, value_enum, default_value_t = VehicleClass::Prototype)]
    pub class: VehicleClass,
    /// Replace the file if it exists.
    #[arg(long)]
    pub force: bool,
}

#[derive(Args, Debug)]
pub struct VehicleCheckArgs {
    /// The vehicle TOML file.
    pub file: PathBuf,
    #[command(flatten)]
    pub output: OutputArgs,
}

#[derive(Args, Debug)]
pub struct ScenarioSaveArgs {
    #[command(flatten)]
    pub scenario: ScenarioArgs,
    /// Strategy JSON to include.
    #[arg(long)]
    pub strategy: Option<PathBuf>,
    /// The file to write.
    #[arg(long)]
    pub out: PathBuf,
    /// A name for the scenario.
    #[arg(long, default_value = "ecolap scenario")]
    pub name: String,
}

#[derive(Subcommand, Debug)]
pub enum FitCommand {
    /// Least-squares A, B, C of F = A + B·v + C·v² from a coast-down log
    /// (columns time_s and speed_mps or speed_kmh; optionally distance_m and elevation_m).
    Coastdown(FitCoastdownArgs),
    /// Gridded motor and generator loss maps from scattered test-bench points
    /// (speed_rpm, torque_nm signed, electric_power_w or efficiency).
    Powertrain(FitPowertrainArgs),
    /// Recalibrate from a logged run: the road load A, B, C from its coasting
    /// phases and the drive's efficiency scale from its drive phases, with standard
    /// errors; --out writes a vehicle file that --vehicle reads.
    Lap(Box<FitLapArgs>),
}

#[derive(Args, Debug)]
pub struct FitLapArgs {
    /// The logger's CSV file (the format of `ecolap log import`).
    pub log: PathBuf,
    /// Write the recalibrated vehicle (TOML) here: the scenario's vehicle with the
    /// fitted A, B, C, drive efficiency scale and mass.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// The car, track and mass during the run (--mass-kg: with the driver).
    #[command(flatten)]
    pub format: LogFormatArgs,
    #[command(flatten)]
    pub scenario: ScenarioArgs,
    #[command(flatten)]
    pub output: OutputArgs,
}

#[derive(Args, Debug)]
pub struct FitPowertrainArgs {
    /// The bench data (CSV).
    pub bench: PathBuf,
    /// Folder to write motor_map.csv, generator_map.csv and envelope.csv into
    /// (the envelope is copied from the current one: scattered points do not define it).
    #[arg(long)]
    pub out_dir: PathBuf,
    #[command(flatten)]
    pub output: OutputArgs,
}

#[derive(Args, Debug)]
pub struct FitCoastdownArgs {
    /// The log (CSV).
    pub log: PathBuf,
    /// Vehicle mass during the run, kg [default: the scenario's, 164.5].
    #[arg(long, allow_negative_numbers = true)]
    pub mass_kg: Option<f64>,
    /// Width of the window for the deceleration (local linear regression), s.
    #[arg(long, default_value_t = 2.0)]
    pub window_s: f64,
    /// Write time, speed, measured and fitted force and residual to this CSV.
    #[arg(long)]
    pub residuals_csv: Option<PathBuf>,
    #[command(flatten)]
    pub output: OutputArgs,
}

#[derive(Subcommand, Debug)]
pub enum TrackCommand {
    /// Length, elevation range and sample count of a track.
    Info(TrackInfoArgs),
    /// Import a GPX walk, the competition's track-coordinate CSV, or a centreline CSV
    /// (x_m, y_m[, w_tr_right_m, w_tr_left_m]) into the track format.
    Import(TrackImportArgs),
}

#[derive(Args, Debug)]
pub struct TrackImportArgs {
    /// The input file (.gpx or .csv; the format is detected).
    pub input: PathBuf,
    /// The track file to write (e.g. tracks/NAME.csv).
    #[arg(long)]
    pub out: PathBuf,
    /// The track is a loop: join its ends (they must be within --closure-tolerance-m)
    /// [default: a loop when its ends are within the tolerance].
    #[arg(long, conflicts_with = "open")]
    pub closed: bool,
    /// The track is open (a point-to-point course), even if its ends meet.
    #[arg(long)]
    pub open: bool,
    /// Track name [default: the output file's stem].
    #[arg(long)]
    pub name: Option<String>,
    /// Road width where the source gives none, m.
    #[arg(long, default_value_t = 8.0)]
    pub width_m: f64,
    /// Elevation smoothing: centred moving average over ± this distance, m.
    #[arg(long, default_value_t = 15.0)]
    pub elevation_smoothing_m: f64,
    /// Curvature smoothing: ± this distance, m.
    #[arg(long, default_value_t = 4.0)]
    pub curvature_smoothing_m: f64,
    /// Largest allowed gap between input points, m.
    #[arg(long, default_value_t = 50.0)]
    pub max_gap_m: f64,
    /// Largest distance between the ends of a closed track, m (also what makes a
    /// track a loop when neither --closed nor --open is given).
    #[arg(long, default_value_t = 25.0)]
    pub closure_tolerance_m: f64,
    /// Keep the horizontal path as measured (by default it is smoothed, the amount
    /// chosen from the data, so GPS jitter does not lengthen the lap).
    #[arg(long)]
    pub no_path_smoothing: bool,
    #[command(flatten)]
    pub output: OutputArgs,
}

/// Changes to the embedded default scenario shared by several commands.
#[derive(Args, Debug, Clone)]
pub struct ScenarioArgs {
    /// Scenario TOML (schema version 1): vehicle, powertrain, track, torque function,
    /// strategy, limits. The other options below override its values.
    #[arg(long)]
    pub scenario: Option<PathBuf>,
    /// Vehicle TOML file [default: the embedded SZEmission].
    #[arg(long)]
    pub vehicle: Option<PathBuf>,
    /// Folder with motor_map.csv, generator_map.csv and envelope.csv
    /// [default: the embedded surrogate].
    #[arg(long)]
    pub powertrain_dir: Option<PathBuf>,
    /// Vehicle mass with driver, kg [default: 164.5].
    #[arg(long, allow_negative_numbers = true)]
    pub mass_kg: Option<f64>,
    /// Scale of the driving resistance (1.0 = reference vehicle).
    #[arg(long, allow_negative_numbers = true)]
    pub resistance_ratio: Option<f64>,
    /// Braking-torque function: 13 values in Nm (≤ 0) at 0, 2.5, …, 30 km/h.
    #[arg(
        long,
        value_delimiter = ',',
        allow_hyphen_values = true,
        num_args = 1,
        conflicts_with = "torque_file"
    )]
    pub torque_nm: Option<Vec<f64>>,
    /// Braking-torque function from a JSON file with a `torque_nm` array
    /// (as written by `optimize braking --save`).
    #[arg(long)]
    pub torque_file: Option<PathBuf>,
    /// Track: a built-in name (assen_eco, assen_gp) or a track CSV file.
    #[arg(long)]
    pub track: Option<String>,
    /// Laps of the race; the speed at each lap line carries into the next lap
    /// [default: 1, or the scenario file's].
    #[arg(long)]
    pub laps: Option<usize>,
    /// Mandatory stop lines in every lap, m from the lap line, on the 10 m strategy
    /// grid (comma-separated, e.g. 1200 or 800,1600). The car must come to rest in
    /// the stop box before each line.
    #[arg(
        long,
        value_delimiter = ',',
        num_args = 1,
        allow_negative_numbers = true
    )]
    pub stops_m: Option<Vec<f64>>,
    /// Time standing still at each mandatory stop, s [default: 0].
    #[arg(long, allow_negative_numbers = true)]
    pub stop_dwell_s: Option<f64>,
    /// Race-time limit, s [default: laps × the lap-time limit].
    #[arg(long, allow_negative_numbers = true)]
    pub race_time_s: Option<f64>,
    /// Drivability: plans finish at least this much under the time limit, s
    /// [default: 3, or the scenario file's].
    #[arg(long, allow_negative_numbers = true)]
    pub time_margin_s: Option<f64>,
    /// Drivability: every drive or coast the driver has to hold lasts at least this
    /// many metres (rounded up to whole strategy segments, 10 m by default; the
    /// drive-off and braking zones stay as the rules fix them) [default: 30, or the
    /// scenario file's; 0: none].
    #[arg(long, allow_negative_numbers = true)]
    pub min_action_m: Option<f64>,
    /// Drivability: at most this many drive pulses in each lap [default: no cap].
    #[arg(long, alias = "max-switches-per-lap")]
    pub max_pulses_per_lap: Option<usize>,
    /// A steady wind, m/s [default: calm, or the scenario file's].
    #[arg(long, allow_negative_numbers = true)]
    pub wind_mps: Option<f64>,
    /// Where the wind blows from, degrees clockwise from north (270: a westerly)
    /// [default: 270, or the scenario file's].
    #[arg(long, allow_negative_numbers = true)]
    pub wind_from_deg: Option<f64>,
}

#[derive(Args, Debug)]
pub struct BrakingArgs {
    #[command(flatten)]
    pub scenario: ScenarioArgs,
    #[command(flatten)]
    pub output: OutputArgs,
    /// Write the trace (t, s, v, torque, rpm, powers, energy, mode) to this CSV file.
    #[arg(long)]
    pub trace_csv: Option<PathBuf>,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum GaGenomeArg {
    Bands,
    Plain,
}

impl From<GaGenomeArg> for ecolap::opt::strategy::GaGenome {
    fn from(g: GaGenomeArg) -> Self {
        match g {
            GaGenomeArg::Bands => Self::Bands,
            GaGenomeArg::Plain => Self::Plain,
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum DpRefineArg {
    Auto,
    On,
    Off,
}

impl From<DpRefineArg> for ecolap::opt::dp::Refine {
    fn from(r: DpRefineArg) -> Self {
        match r {
            DpRefineArg::Auto => Self::Auto,
            DpRefineArg::On => Self::On,
            DpRefineArg::Off => Self::Off,
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum Method {
    Ga,
    Dp,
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
    #[command(flatten)]
    pub output: OutputArgs,
    /// Write the trace to this CSV file.
    #[arg(long)]
    pub trace_csv: Option<PathBuf>,
    /// Print where the energy goes: road load, climb, losses, friction brake,
    /// kinetic energy and what was recovered (in JSON always, as `ledger`).
    #[arg(long)]
    pub ledger: bool,
    /// Write the energy ledger of every 10 m strategy segment to this CSV file.
    #[arg(long)]
    pub ledger_csv: Option<PathBuf>,
}

#[derive(Args, Debug)]
pub struct TrackInfoArgs {
    /// A built-in name (assen_eco, assen_gp) or a track CSV file.
    #[arg(long, default_value = "assen_eco")]
    pub track: String,
    #[command(flatten)]
    pub output: OutputArgs,
}

#[cfg(feature = "render")]
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum CameraArg {
    Orbit,
    Top,
    Chase,
}

#[cfg(feature = "render")]
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum ColorBy {
    Mode,
    Speed,
}

#[cfg(feature = "render")]
#[derive(Args, Debug)]
pub struct RenderArgs {
    #[command(flatten)]
    pub scenario: ScenarioArgs,
    /// Output PNG (one frame).
    #[arg(long, required_unless_present = "out_dir")]
    pub out: Option<PathBuf>,
    /// Write a fly-along sequence of --frames frames (frame_0000.png …) here.
    #[arg(long, requires = "frames", conflicts_with = "out")]
    pub out_dir: Option<PathBuf>,
    /// Number of frames of the sequence, evenly spaced around the lap.
    #[arg(long)]
    pub frames: Option<usize>,
    #[arg(long, default_value_t = 1280)]
    pub width: u32,
    #[arg(long, default_value_t = 720)]
    pub height: u32,
    #[arg(long, value_enum, default_value = "orbit")]
    pub camera: CameraArg,
    /// Where the car is along the lap, m.
    #[arg(long, default_value_t = 150.0)]
    pub at_distance: f64,
    /// Which lap of a race the frame shows (colours and car), 1-based.
    #[arg(long, default_value_t = 1)]
    pub lap: usize,
    /// Vertical exaggeration of heights (Assen is nearly flat).
    #[arg(long, default_value_t = 20.0)]
    pub exaggeration: f32,
    /// Strategy JSON (`z` array); default: the best pulse-and-glide strategy.
    #[arg(long)]
    pub strategy: Option<PathBuf>,
    /// Colour the lap by strategy mode or by speed.
    #[arg(long, value_enum, default_value = "mode")]
    pub color_by: ColorBy,
    /// Orbit camera: heading of the eye, degrees (0 = from the east).
    #[arg(long, allow_negative_numbers = true)]
    pub yaw_deg: Option<f32>,
    /// Orbit camera: elevation of the eye, degrees.
    #[arg(long, allow_negative_numbers = true)]
    pub pitch_deg: Option<f32>,
    /// Orbit camera: distance from the target, m.
    #[arg(long)]
    pub distance_m: Option<f32>,
    /// Turn multisampling off (tests compare single-sampled frames).
    #[arg(long)]
    pub no_msaa: bool,
}

#[cfg(feature = "gui")]
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum TabArg {
    Braking,
    Efficiency,
    Strategy,
    Optimizer,
    Sensitivity,
    TradeOff,
    Race,
}

#[cfg(feature = "gui")]
#[derive(Args, Debug)]
pub struct ScreenshotArgs {
    #[command(flatten)]
    pub scenario: ScenarioArgs,
    /// Strategy JSON (`z`), shown as it is; default: the scenario file's, else the
    /// app's live optimum of the scenario (the DP), as the app shows it.
    #[arg(long)]
    pub strategy: Option<PathBuf>,
    /// Output PNG.
    #[arg(long)]
    pub out: PathBuf,
    #[arg(long, default_value_t = 1600)]
    pub width: u32,
    #[arg(long, default_value_t = 900)]
    pub height: u32,
    /// The tab to show (the trade-off waits for its curve).
    #[arg(long, value_enum, default_value = "braking")]
    pub tab: TabArg,
    /// A logger CSV to open over the plan (as "Open log" does).
    #[arg(long)]
    pub log: Option<PathBuf>,
    /// Also print the lap panel's figures as drawn (energy_j, lap_time_s, legal,
    /// state, vehicle, track) as JSON, for CI checks of what the app shows.
    #[command(flatten)]
    pub output: OutputArgs,
}

#[cfg(feature = "gui")]
#[derive(Args, Debug)]
pub struct BriefingArgs {
    #[command(flatten)]
    pub scenario: ScenarioArgs,
    /// Strategy JSON (`z`); default: the scenario file's, else the DP optimum of the
    /// scenario (drivable as it asks).
    #[arg(long)]
    pub strategy: Option<PathBuf>,
    /// Output PNG.
    #[arg(long)]
    pub out: PathBuf,
    /// Which lap of a race the sheet is for, 1-based (the summary covers the race).
    #[arg(long, default_value_t = 1)]
    pub lap: usize,
    #[arg(long, default_value_t = 2400)]
    pub width: u32,
    #[arg(long, default_value_t = 1700)]
    pub height: u32,
    /// Regenerative braking for z = −1.
    #[arg(long, value_enum, default_value = "on")]
    pub regen: OnOff,
}

/// How a command reports: readable text, or JSON for scripts.
#[derive(Args, Debug, Clone, Copy)]
pub struct OutputArgs {
    /// Print JSON instead of text.
    #[arg(long)]
    pub json: bool,
}

#[derive(Args, Debug)]
pub struct WhatifArgs {
    /// The baseline scenario.
    #[command(flatten)]
    pub scenario: ScenarioArgs,
    /// Regenerative braking in the baseline.
    #[arg(long, value_enum, default_value = "on")]
    pub regen: OnOff,
    /// Lap-time limit of the baseline, s [default: 342, or the scenario file's].
    #[arg(long, allow_negative_numbers = true)]
    pub lap_time_s: Option<f64>,
    /// A change, NAME=VALUE (repeatable; all together make one case). Settable:
    /// mass-kg, resistance-ratio, lap-time-s, laps, stops-m (e.g. 800,1600),
    /// stop-dwell-s, regen (on/off).
    #[arg(long = "set", value_name = "NAME=VALUE")]
    pub set: Vec<String>,
    /// A sweep, NAME=FROM:TO:STEP: one case per value (with the --set changes).
    #[arg(long, value_name = "NAME=FROM:TO:STEP")]
    pub sweep: Option<String>,
    /// Write a plot of race energy against the swept setting (PNG; needs --sweep).
    #[arg(long, requires = "sweep")]
    pub plot: Option<PathBuf>,
    #[command(flatten)]
    pub output: OutputArgs,
}
