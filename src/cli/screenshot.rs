//! `ecolap screenshot`: the real app rendered offscreen through egui_kittest's wgpu
//! harness (3D view included), on the scenario the usual options give, and the
//! driver briefing sheet.

use super::args::{BriefingArgs, OnOff, ScreenshotArgs, TabArg};
use super::simulate::{lap_index, scenario_from, scenario_strategy, strategy_for};
use super::write_png;
use ecolap::session::state::Tab;
use ecolap::sim::{BrakeMode, Course};

/// Writes the PNG and says how long it took since `t0`.
fn write_timed(
    out: &std::path::Path,
    img: &image::RgbaImage,
    t0: std::time::Instant,
) -> anyhow::Result<()> {
    write_png(out, img)?;
    eprintln!(
        "{}: {}×{} in {:.2} s",
        out.display(),
        img.width(),
        img.height(),
        t0.elapsed().as_secs_f64()
    );
    Ok(())
}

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
        TabArg::TradeOff => Tab::TradeOff,
        TabArg::Race => Tab::Race,
    };
    let s = scenario_from(&args.scenario)?;
    // A strategy given (on the command line or in the scenario file) is shown as
    // it is; otherwise the app shows the optimum, as it does on screen.
    let from_file = scenario_strategy(&args.scenario)?;
    let z = if args.strategy.is_some() || from_file.is_some() {
        let course = Course::new(&s);
        let path = args.strategy.as_deref();
        Some(strategy_for(&s, &course, path, from_file, BrakeMode::Regenerative)?.into_actions())
    } else {
        None
    };
    let t0 = std::time::Instant::now();
    let (img, shown) = ecolap::app::screenshot(
        args.width,
        args.height,
        tab,
        Some((&s, z)),
        args.log.as_deref(),
    )?;
    write_timed(&args.out, &img, t0)?;
    if args.output.json {
        super::print_json(&shown)?;
    }
    Ok(())
}

pub fn briefing(args: BriefingArgs) -> anyhow::Result<()> {
    let s = scenario_from(&args.scenario)?;
    let lap = lap_index(&s, args.lap)?;
    let brake = BrakeMode::with_regen(args.regen == OnOff::On);
    let given = scenario_strategy(&args.scenario)?;
    let z = if args.strategy.is_none() && given.is_none() {
        // No plan given: brief the DP optimum, drivable as the scenario asks.
        let o = ecolap::opt::dp::optimize_strategy_dp(
            &s,
            brake,
            &ecolap::opt::dp::DpSettings::default(),
        );
        if !o.feasible {
            anyhow::bail!(
                "no plan meets the rules and the drivability asked for (raise \
                 --race-time-s or lower --time-margin-s); give one with --strategy"
            );
        }
        eprintln!(
            "briefing the DP optimum: {:.0} J in {:.1} s",
            o.summary.energy_j, o.summary.lap_time_s
        );
        o.z
    } else {
        strategy_for(&s, &Course::new(&s), args.strategy.as_deref(), given, brake)?.into_actions()
    };
    let t0 = std::time::Instant::now();
    let img = ecolap::app::briefing::briefing(&s, &z, brake, lap, args.width, args.height)?;
    write_timed(&args.out, &img, t0)
}
