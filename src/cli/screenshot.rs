//! `ecolap screenshot`: the real app rendered offscreen through egui_kittest's wgpu
//! harness (3D view included), on the default scenario.

use anyhow::Context;

use super::args::{ScreenshotArgs, TabArg};
use super::write_atomic;
use ecolap::app::state::Tab;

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
