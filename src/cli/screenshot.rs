//! `ecolap screenshot`: the real app rendered offscreen through egui_kittest's wgpu
//! harness (3D view included), on the default scenario.

use anyhow::Context;

use super::args::{BriefingArgs, OnOff, ScreenshotArgs, TabArg};
use super::simulate::{scenario_from, scenario_strategy, strategy_for};
use super::write_atomic;
use ecolap::app::state::Tab;
use ecolap::sim::{BrakeMode, Course};

pub fn screenshot(args: ScreenshotArgs) -> anyhow::Result<()> {
    if !(320..=8192).contains(&args.width) || !(240..=8192).contains(&args.height) {
        anyhow::bail!(
            "--width/--height: expected 320…8192 × 240…8192 pixels, found {}×{}",
            args.width,
            args.height
        );
    }
    let tab = match args.tab {
        TabArg::Braking => Tab::Braking,
        TabArg::Efficiency => Tab::Efficiency,
        TabArg::Strategy => Tab::Strategy,
        TabArg::Optimizer => Tab::Optimizer,
        TabArg::Sensitivity => Tab::Sensitivity,
    };
    let t0 = std::time::Instant::now();
    let img = ecolap::app::screenshot(args.width, args.height, tab)
        .map_err(|e| anyhow::anyhow!("{e}"))?;
    let mut png = std::io::Cursor::new(Vec::new());
    img.write_to(&mut png, image::ImageFormat::Png)
        .context("encoding PNG")?;
    write_atomic(&args.out, &png.into_inner())?;
    eprintln!(
        "{}: {}×{} in {:.2} s",
        args.out.display(),
        img.width(),
        img.height(),
        t0.elapsed().as_secs_f64()
    );
    Ok(())
}

pub fn briefing(args: BriefingArgs) -> anyhow::Result<()> {
    let s = scenario_from(&args.scenario)?;
    if args.lap == 0 || args.lap > s.race.laps {
        anyhow::bail!(
            "--lap: expected a lap from 1 to {} (the race's laps), found {}",
            s.race.laps,
            args.lap
        );
    }
    let brake = if args.regen == OnOff::On {
        BrakeMode::Regenerative
    } else {
        BrakeMode::Hydraulic
    };
    let z = strategy_for(
        &s,
        &Course::new(&s),
        args.strategy.as_deref(),
        scenario_strategy(&args.scenario)?,
        brake,
    )?
    .z;
    let t0 = std::time::Instant::now();
    let img = ecolap::app::briefing::briefing(&s, &z, brake, args.lap - 1, args.width, args.height)
        .map_err(|e| anyhow::anyhow!("{e}"))?;
    let mut png = std::io::Cursor::new(Vec::new());
    img.write_to(&mut png, image::ImageFormat::Png)
        .context("encoding PNG")?;
    write_atomic(&args.out, &png.into_inner())?;
    eprintln!(
        "{}: {}×{} in {:.2} s",
        args.out.display(),
        img.width(),
        img.height(),
        t0.elapsed().as_secs_f64()
    );
    Ok(())
}
