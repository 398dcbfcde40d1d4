//! `ecolap fit coastdown`.

use super::args::{FitCoastdownArgs, FitPowertrainArgs};
use super::{print_json, write_atomic};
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
