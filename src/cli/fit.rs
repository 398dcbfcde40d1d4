//! `ecolap fit coastdown`, `fit powertrain` and `fit lap`.

use super::args::{FitCoastdownArgs, FitLapArgs, FitPowertrainArgs};
use super::simulate::scenario_from;
use super::{print_json, write_atomic};
use ecolap::fit::gps_match::place_on_track;
use ecolap::fit::lap_fit::{LapFit, fit_lap};
use ecolap::fit::{fit_coastdown, fit_loss_map, loss_map_csv, read_bench, read_coastdown};
use ecolap::io::input::read_text;
use ecolap::model::Scenario;

pub fn coastdown(args: FitCoastdownArgs) -> anyhow::Result<()> {
    let name = args.log.display().to_string();
    let samples = read_coastdown(&name, &read_text(&args.log)?)?;
    let mass_kg = args
        .mass_kg
        .unwrap_or_else(|| Scenario::default_embedded().vehicle.mass_kg);
    let fit = fit_coastdown(&samples, mass_kg, args.window_s)
        .map_err(|e| anyhow::anyhow!("{name}: {e}"))?;
    if let Some(p) = &args.residuals_csv {
        let mut out = String::from("time_s,speed_mps,force_n,fitted_force_n,residual_n\n");
        for r in &fit.residuals {
            out.push_str(&format!(
                "{:.3},{:.4},{:.4},{:.4},{:.4}\n",
                r[0], r[1], r[2], r[3], r[4]
            ));
        }
        write_atomic(p, out.as_bytes())?;
    }
    if args.output.json {
        return print_json(&fit);
    }
    println!(
        "coast-down fit of {name} ({} points, mass {:.1} kg, {:.1} s window)",
        fit.points, fit.mass_kg, fit.window_s
    );
    println!("  A = {:>8.3} ± {:.3} N", fit.a_n, fit.a_stderr_n);
    println!(
        "  B = {:>8.4} ± {:.4} N/(m/s)",
        fit.b_n_per_mps, fit.b_stderr_n_per_mps
    );
    println!(
        "  C = {:>8.5} ± {:.5} N/(m/s)²",
        fit.c_n_per_mps2, fit.c_stderr_n_per_mps2
    );
    println!("  R² = {:.4}", fit.r_squared);
    println!("  (vehicle file: a_n, b_n_per_mps, c_n_per_mps2 in [resistance])");
    Ok(())
}

pub fn powertrain(args: FitPowertrainArgs) -> anyhow::Result<()> {
    let name = args.bench.display().to_string();
    let pts = read_bench(&name, &read_text(&args.bench)?)?;
    let speeds: Vec<f64> = (0..=33).map(|i| i as f64 * 10.0).collect();
    let torques: Vec<f64> = (0..=18).map(|i| i as f64 * 2.5).collect();
    let motor =
        fit_loss_map(&pts, false, &speeds, &torques).map_err(|e| anyhow::anyhow!("{name}: {e}"))?;
    let generator =
        fit_loss_map(&pts, true, &speeds, &torques).map_err(|e| anyhow::anyhow!("{name}: {e}"))?;
    std::fs::create_dir_all(&args.out_dir)?;
    write_atomic(
        &args.out_dir.join("motor_map.csv"),
        loss_map_csv(&motor, false, &name).as_bytes(),
    )?;
    write_atomic(
        &args.out_dir.join("generator_map.csv"),
        loss_map_csv(&generator, true, &name).as_bytes(),
    )?;
    write_atomic(
        &args.out_dir.join("envelope.csv"),
        include_str!("../../assets/powertrain/envelope.csv").as_bytes(),
    )?;
    // The written folder must load as a powertrain.
    ecolap::model::Powertrain::from_dir(&args.out_dir)?;
    #[derive(serde::Serialize)]
    struct Report<'a> {
        motor: &'a ecolap::fit::LossFit,
        generator: &'a ecolap::fit::LossFit,
        out_dir: String,
    }
    if args.output.json {
        return print_json(&Report {
            motor: &motor,
            generator: &generator,
            out_dir: args.out_dir.display().to_string(),
        });
    }
    for (mode, f) in [("motor", &motor), ("generator", &generator)] {
        println!(
            "{mode:>9}: {} points, rms error {:.2} W (max {:.2} W), {} of {} grid cells had no data",
            f.points, f.rms_error_w, f.max_error_w, f.empty_cells, f.cells
        );
    }
    println!(
        "wrote {}/{{motor_map,generator_map,envelope}}.csv (use with --powertrain-dir)",
        args.out_dir.display()
    );
    Ok(())
}

pub fn lap(args: FitLapArgs) -> anyhow::Result<()> {
    let s = scenario_from(&args.scenario)?;
    let mut log = super::log::load_log(&args.log, &args.format, &args.scenario)?;
    place_on_track(&mut log, &s.track)?;
    if let Some(o) =
        ecolap::fit::log_laps::calibrate_odometer(&mut log, &s.track, s.limits.distance_tolerance_m)
    {
        eprintln!("{}", super::log::odometer_line(&o));
    }
    let fit = fit_lap(&log, &s)?;
    if let Some(out) = &args.out {
        write_fitted_vehicle(out, &s, &fit)?;
    }
    if args.output.json {
        return print_json(&fit);
    }
    print_fit(&s, &fit);
    if let Some(out) = &args.out {
        println!("wrote {} (use it with --vehicle)", out.display());
    }
    Ok(())
}

/// The vehicle with the fitted road load and drive scale, its provenance in a
/// comment, checked to read back before it is written.
fn write_fitted_vehicle(out: &std::path::Path, s: &Scenario, fit: &LapFit) -> anyhow::Result<()> {
    let vehicle = fit.vehicle(&s.vehicle)?;
    let body = toml::to_string(&vehicle)?;
    let text = format!(
        "# {} recalibrated by `ecolap fit lap` from {}, at {:.1} kg:\n\
         #   A = {:.3} ± {:.3} N, B = {:.4} ± {:.4} N/(m/s), C = {:.5} ± {:.5} N/(m/s)²\n\
         #   (from {} coasting phases, {:.1}–{:.1} km/h), drive efficiency scale\n\
         #   {:.4} ± {:.4} (from {} drive samples). Every other field is the vehicle's\n\
         #   as it was; the cornering drag is kept (ratio folded into its stiffness).\n\n{body}",
        vehicle.name,
        fit.file,
        fit.mass_kg,
        fit.a_n,
        fit.a_stderr_n,
        fit.b_n_per_mps,
        fit.b_stderr_n_per_mps,
        fit.c_n_per_mps2,
        fit.c_stderr_n_per_mps2,
        fit.coast_phases,
        fit.coast_speed_min_kmh,
        fit.coast_speed_max_kmh,
        fit.drive_efficiency_scale,
        fit.drive_efficiency_stderr,
        fit.drive_samples,
    );
    // What is written must read back.
    ecolap::model::Vehicle::from_toml(&out.display().to_string(), &text)?;
    write_atomic(out, text.as_bytes())?;
    Ok(())
}

/// The fit against the vehicle as it was, and a note where A, B and C are loose.
fn print_fit(s: &Scenario, fit: &LapFit) {
    println!(
        "{}: recalibrated at {:.1} kg on {} ({} coasting phases over {:.0} s, {:.1}–{:.1} km/h; {} drive samples)",
        fit.file,
        fit.mass_kg,
        s.track.name,
        fit.coast_phases,
        fit.coast_time_s,
        fit.coast_speed_min_kmh,
        fit.coast_speed_max_kmh,
        fit.drive_samples
    );
    let r = &s.vehicle.resistance;
    println!("  {:<24} {:>18} {:>12}", "", "fitted", "was");
    println!(
        "  {:<24} {:>9.3} ± {:<6.3} {:>12.3}",
        "A, N",
        fit.a_n,
        fit.a_stderr_n,
        r.ratio * r.a_n
    );
    println!(
        "  {:<24} {:>9.4} ± {:<6.4} {:>12.4}",
        "B, N/(m/s)",
        fit.b_n_per_mps,
        fit.b_stderr_n_per_mps,
        r.ratio * r.b_n_per_mps
    );
    println!(
        "  {:<24} {:>9.5} ± {:<6.5} {:>12.5}",
        "C, N/(m/s)²",
        fit.c_n_per_mps2,
        fit.c_stderr_n_per_mps2,
        r.ratio * r.c_n_per_mps2
    );
    println!(
        "  {:<24} {:>9.4} ± {:<6.4} {:>12.4}",
        "drive efficiency scale",
        fit.drive_efficiency_scale,
        fit.drive_efficiency_stderr,
        s.vehicle.drive_efficiency_scale
    );
    println!(
        "  coasting residual {:.1} J RMS of kinetic energy{}",
        fit.residual_rms_j,
        if fit.coast_outliers > 0 {
            format!(", {} phase(s) dropped as outliers", fit.coast_outliers)
        } else {
            String::new()
        }
    );
    let loose: Vec<String> = [
        ("A", fit.a_stderr_n / fit.a_n),
        ("B", fit.b_stderr_n_per_mps / fit.b_n_per_mps),
        ("C", fit.c_stderr_n_per_mps2 / fit.c_n_per_mps2),
    ]
    .iter()
    .filter(|(_, rel)| !rel.is_finite() || rel.abs() > LOOSE_SHARE)
    .map(|(what, rel)| {
        if rel.is_finite() {
            format!("{what} ±{:.0} %", 100.0 * rel.abs())
        } else {
            format!("{what} undetermined")
        }
    })
    .collect();
    if !loose.is_empty() {
        println!(
            "  note: {} — this log does not tell A, B and C apart well (they trade off over \
             {:.0}–{:.0} km/h); the road load they make together there is well determined. \
             Coast from top speed down to walking pace, over more laps, to pin them down.",
            loose.join(", "),
            fit.coast_speed_min_kmh,
            fit.coast_speed_max_kmh
        );
    }
}

/// A fitted coefficient whose standard error is over this share of it is
/// pointed out.
const LOOSE_SHARE: f64 = 0.05;
