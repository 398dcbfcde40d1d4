//! Command-line definitions (clap) and dispatch. Each command prints JSON with
//! `--json`, readable text otherwise; errors go to stderr with a non-zero exit.

mod args;
mod fit;
mod optimize;
mod progress;
#[cfg(feature = "render")]
mod render;
#[cfg(feature = "gui")]
mod screenshot;
mod simulate;
mod track;

pub use args::Cli;
use args::{Command, FitCommand, OptimizeCommand, ScenarioCommand, SimulateCommand, TrackCommand};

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
        #[cfg(feature = "render")]
        Some(Command::Render(a)) => render::render(a),
        Some(Command::Scenario { command }) => match command {
            ScenarioCommand::Save(a) => simulate::save_scenario(a),
        },
        Some(Command::Fit { command }) => match command {
            FitCommand::Coastdown(a) => fit::coastdown(a),
            FitCommand::Powertrain(a) => fit::powertrain(a),
        },
        Some(Command::Track { command }) => match command {
            TrackCommand::Info(a) => track::info(a),
            TrackCommand::Import(a) => track::import(a),
        },
    }
}

/// Prints `value` as pretty JSON on stdout.
pub fn print_json<T: serde::Serialize>(value: &T) -> anyhow::Result<()> {
    println!("{}", serde_json::to_string_pretty(value)?);
    Ok(())
}

/// Encodes an image as PNG and writes it atomically.
#[cfg(feature = "render")]
pub fn write_png(path: &std::path::Path, img: &image::RgbaImage) -> anyhow::Result<()> {
    use anyhow::Context;
    let mut png = std::io::Cursor::new(Vec::new());
    img.write_to(&mut png, image::ImageFormat::Png)
        .context("encoding PNG")?;
    write_atomic(path, &png.into_inner())
}

/// Writes a file atomically: a temporary file next to it, then a rename.
pub fn write_atomic(path: &std::path::Path, bytes: &[u8]) -> anyhow::Result<()> {
    use anyhow::Context;
    let dir = path
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(std::path::Path::new("."));
    let name = path
        .file_name()
        .context("output path has no file name")?
        .to_string_lossy();
    let tmp = dir.join(format!(".{name}.tmp{}", std::process::id()));
    std::fs::write(&tmp, bytes).with_context(|| format!("writing {}", tmp.display()))?;
    std::fs::rename(&tmp, path)
        .with_context(|| format!("renaming {} to {}", tmp.display(), path.display()))?;
    Ok(())
}
