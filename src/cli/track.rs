//! `ecolap track …`

use serde::Serialize;

use super::args::{TrackImportArgs, TrackInfoArgs};
use super::{print_json, write_atomic};
use ecolap::io::import::{Closure, ImportOptions, import as import_track};
use ecolap::model::Track;

#[derive(Serialize)]
struct TrackInfo {
    name: String,
    length_m: f64,
    elevation_min_m: f64,
    elevation_max_m: f64,
    points: usize,
    closed: bool,
    source: String,
}

pub fn info(args: TrackInfoArgs) -> anyhow::Result<()> {
    let track = Track::load(&args.track)?;
    let (lo, hi) = track.elevation_range_m();
    let info = TrackInfo {
        name: track.name.clone(),
        length_m: track.length_m(),
        elevation_min_m: lo,
        elevation_max_m: hi,
        points: track.points.len(),
        closed: track.closed,
        source: track.source.clone(),
    };
    if args.output.json {
        return print_json(&info);
    }
    println!("track      {}", info.name);
    println!(
        "length     {:.1} m ({} samples, {})",
        info.length_m,
        info.points,
        if info.closed { "closed loop" } else { "open" }
    );
    println!(
        "elevation  {:.2} … {:.2} m",
        info.elevation_min_m, info.elevation_max_m
    );
    println!("source     {}", info.source);
    Ok(())
}

/// What `track import` reports.
#[derive(Serialize)]
struct ImportReport<'a> {
    name: &'a str,
    format: ecolap::io::import::SourceFormat,
    out: String,
    length_m: f64,
    points: usize,
    closed: bool,
    elevation_min_m: f64,
    elevation_max_m: f64,
    /// The horizontal path's smoothing (noise found, m; raw length, m).
    path_smoothing: Option<ecolap::io::import::PathSmoothing>,
}

pub fn import(args: TrackImportArgs) -> anyhow::Result<()> {
    let opt = import_options(&args)?;
    let name = args
        .name
        .clone()
        .or_else(|| {
            args.out
                .file_stem()
                .map(|s| s.to_string_lossy().to_string())
        })
        .unwrap_or_else(|| "imported".into());
    let imported = import_track(&args.input, &name, &opt)?;
    let (track, format) = (&imported.track, imported.format);
    if let Some(dir) = args.out.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir)
            .map_err(|e| anyhow::anyhow!("--out: cannot create folder {}: {e}", dir.display()))?;
    }
    write_atomic(&args.out, track.to_csv().as_bytes())?;
    let (lo, hi) = track.elevation_range_m();
    let r = ImportReport {
        name: &track.name,
        format,
        out: args.out.display().to_string(),
        length_m: track.length_m(),
        points: track.points.len(),
        closed: track.closed,
        elevation_min_m: lo,
        elevation_max_m: hi,
        path_smoothing: imported.path,
    };
    if args.output.json {
        return print_json(&r);
    }
    print_import(&args, &opt, &r);
    Ok(())
}

/// The import options, each distance checked.
fn import_options(args: &TrackImportArgs) -> anyhow::Result<ImportOptions> {
    for (flag, v) in [
        ("--width-m", args.width_m),
        ("--elevation-smoothing-m", args.elevation_smoothing_m),
        ("--curvature-smoothing-m", args.curvature_smoothing_m),
        ("--max-gap-m", args.max_gap_m),
        ("--closure-tolerance-m", args.closure_tolerance_m),
    ] {
        if !(v.is_finite() && v >= 0.0) || (flag == "--width-m" && v == 0.0) {
            anyhow::bail!(
                "{flag}: expected a finite distance ≥ 0 m{}, found {v}",
                if flag == "--width-m" { " (> 0)" } else { "" }
            );
        }
    }
    Ok(ImportOptions {
        closure: if args.closed {
            Closure::Closed
        } else if args.open {
            Closure::Open
        } else {
            Closure::Auto
        },
        default_width_m: args.width_m,
        elevation_smoothing_m: args.elevation_smoothing_m,
        curvature_smoothing_m: args.curvature_smoothing_m,
        max_gap_m: args.max_gap_m,
        closure_tolerance_m: args.closure_tolerance_m,
        smooth_path: !args.no_path_smoothing,
    })
}

fn print_import(args: &TrackImportArgs, opt: &ImportOptions, r: &ImportReport) {
    println!(
        "imported {} ({:?}) → {}: {:.1} m, {} samples, {}, elevation {:.2} … {:.2} m",
        args.input.display(),
        r.format,
        r.out,
        r.length_m,
        r.points,
        match (r.closed, opt.closure) {
            (true, Closure::Auto) => format!(
                "a closed loop (its ends are within {} m; --open keeps it open)",
                opt.closure_tolerance_m
            ),
            (false, Closure::Auto) => format!(
                "open (its ends are more than {} m apart; --closed with a larger \
                 --closure-tolerance-m joins them)",
                opt.closure_tolerance_m
            ),
            (true, _) => "a closed loop".to_string(),
            (false, _) => "open".to_string(),
        },
        r.elevation_min_m,
        r.elevation_max_m
    );
    if let Some(p) = r.path_smoothing {
        println!(
            "  path smoothed: GPS noise about {:.2} m (raw length {:.1} m, {:+.2} %; λ {:.3e}, {:.0} degrees of freedom)",
            p.noise_m,
            p.raw_length_m,
            100.0 * (p.raw_length_m - r.length_m) / r.length_m,
            p.lambda,
            p.dof
        );
    }
}
