//! `ecolap render`: offscreen frames of the 3D view to PNG.

use std::time::Instant;

use anyhow::Context;

use super::args::{CameraArg, ColorBy, RenderArgs};
use super::simulate::{lap_index, scenario_from, scenario_strategy, strategy_for};
use super::write_png;
use ecolap::headless::{FrameSetup, Headless, scene};
use ecolap::render::{CameraMode, LapColoring};
use ecolap::sim::{BrakeMode, Course};

pub fn render(args: RenderArgs) -> anyhow::Result<()> {
    if !(args.exaggeration.is_finite() && args.exaggeration >= 0.0) {
        anyhow::bail!(
            "--exaggeration: expected a finite number ≥ 0, found {}",
            args.exaggeration
        );
    }
    if !args.at_distance.is_finite() {
        anyhow::bail!("--at-distance: expected a finite distance in m");
    }
    let s = scenario_from(&args.scenario)?;
    let lap = lap_index(&s, args.lap)?;
    let course = Course::new(&s);
    let strategy = strategy_for(
        &s,
        &course,
        args.strategy.as_deref(),
        scenario_strategy(&args.scenario)?,
        BrakeMode::Regenerative,
    )?;
    let setup = FrameSetup {
        width: args.width,
        height: args.height,
        exaggeration: args.exaggeration,
        coloring: if args.color_by == ColorBy::Mode {
            LapColoring::Mode
        } else {
            LapColoring::Speed
        },
        msaa: !args.no_msaa,
        lap,
    };
    let t0 = Instant::now();
    let mut h = Headless::new(&s, strategy.actions(), BrakeMode::Regenerative, &setup)?;
    eprintln!(
        "adapter: {} (set-up {:.2} s)",
        h.gpu.describe(),
        t0.elapsed().as_secs_f64()
    );
    let mode = match args.camera {
        CameraArg::Orbit => CameraMode::Orbit,
        CameraArg::Top => CameraMode::Top,
        CameraArg::Chase => CameraMode::Chase,
    };
    let lap_start_m = lap as f64 * s.track.length_m();
    let mut sc = scene(mode, lap_start_m + args.at_distance, args.exaggeration);
    if let Some(y) = args.yaw_deg {
        sc.camera.yaw_rad = y.to_radians();
    }
    if let Some(p) = args.pitch_deg {
        sc.camera.pitch_rad = p.clamp(-89.0, 89.0).to_radians();
    }
    if let Some(d) = args.distance_m {
        if !(d.is_finite() && d > 0.0) {
            anyhow::bail!("--distance-m: expected a positive distance, found {d}");
        }
        sc.camera.distance_m = d;
    }
    let mut write_frame =
        |sc: &ecolap::render::Scene, path: &std::path::Path| -> anyhow::Result<()> {
            let t = Instant::now();
            let img = h.frame(sc)?;
            let t_render = t.elapsed().as_secs_f64();
            write_png(path, &img)?;
            eprintln!(
                "{}: {}×{} in {:.3} s (render + readback {:.3} s, PNG {:.3} s)",
                path.display(),
                img.width(),
                img.height(),
                t.elapsed().as_secs_f64(),
                t_render,
                t.elapsed().as_secs_f64() - t_render
            );
            Ok(())
        };
    match (&args.out, &args.out_dir, args.frames) {
        (Some(out), None, _) => write_frame(&sc, out),
        (None, Some(dir), Some(n)) => {
            if n == 0 || n > 100_000 {
                anyhow::bail!("--frames: expected 1 to 100000, found {n}");
            }
            std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
            let length = s.track.length_m();
            for k in 0..n {
                sc.car_s_m = lap_start_m + length * k as f64 / n as f64;
                write_frame(&sc, &dir.join(format!("frame_{k:04}.png")))?;
            }
            Ok(())
        }
        _ => anyhow::bail!("give --out FILE, or --out-dir DIR with --frames N"),
    }
}
