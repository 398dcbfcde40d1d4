//! `ecolap log import`: a logger CSV cut into laps of the track.

use serde::Serialize;

use super::args::{LogFormatArgs, LogImportArgs, ScenarioArgs};
use super::print_json;
use super::simulate::scenario_from;
use ecolap::fit::gps_match::{GpsMatch, place_on_track};
use ecolap::fit::log_laps::{LoggedLap, OdometerScale, calibrate_odometer, laps};
use ecolap::io::log_csv::{ColumnMap, Log, PowerColumn};
use ecolap::units::j_to_kwh;

#[derive(Serialize)]
struct Report<'a> {
    file: String,
    track: &'a str,
    track_length_m: f64,
    samples: usize,
    duration_s: f64,
    power_from: PowerColumn,
    /// How GPS positions were matched onto the track (`null`: the log's own
    /// `distance_m` was used).
    gps: Option<GpsMatch>,
    /// The logged distance corrected by the track's length (`null`: as logged).
    odometer: Option<OdometerScale>,
    laps: Vec<LoggedLap>,
}

/// The column map the options or the scenario's `[logger]` give, if any.
pub fn column_map(
    format: &LogFormatArgs,
    scenario: &ScenarioArgs,
) -> anyhow::Result<Option<ColumnMap>> {
    if let Some(spec) = &format.columns {
        return Ok(Some(ColumnMap::parse(spec).map_err(|e| {
            anyhow::anyhow!("{}", e.to_string().replacen("columns", "--columns", 1))
        })?));
    }
    Ok(match &scenario.scenario {
        Some(p) => ecolap::io::scenario_file::load(p)?.log_columns,
        None => None,
    })
}

/// A logger's file, read by its header or by the column map given.
pub fn load_log(
    path: &std::path::Path,
    format: &LogFormatArgs,
    scenario: &ScenarioArgs,
) -> anyhow::Result<Log> {
    Ok(match column_map(format, scenario)? {
        Some(map) => Log::load_mapped(path, &map)?,
        None => Log::load(path)?,
    })
}

pub fn import(args: LogImportArgs) -> anyhow::Result<()> {
    let s = scenario_from(&args.scenario)?;
    let mut log = load_log(&args.input, &args.format, &args.scenario)?;
    let gps = place_on_track(&mut log, &s.track)?;
    let odometer = calibrate_odometer(&mut log, &s.track, s.limits.distance_tolerance_m);
    let laps = laps(&log, &s.track, s.limits.distance_tolerance_m)?;
    let samples = &log.samples;
    let r = Report {
        file: args.input.display().to_string(),
        track: &s.track.name,
        track_length_m: s.track.length_m(),
        samples: samples.len(),
        duration_s: samples[samples.len() - 1].t_s - samples[0].t_s,
        power_from: log.power,
        gps,
        odometer,
        laps,
    };
    if args.output.json {
        return print_json(&r);
    }
    println!(
        "{}: {} samples over {:.1} s on {} ({:.0} m laps), {} complete lap(s)",
        r.file,
        r.samples,
        r.duration_s,
        r.track,
        r.track_length_m,
        r.laps.len()
    );
    if let Some(g) = &r.gps {
        println!(
            "positions from GPS, matched onto the track: {:.1} m RMS off the centreline \
             (at most {:.1} m), {:.1} m RMS along it about the distance used",
            g.lateral_rms_m, g.lateral_max_m, g.along_rms_m
        );
    }
    if let Some(o) = &r.odometer {
        println!("{}", odometer_line(o));
    }
    println!(
        "{:>4} {:>10} {:>11} {:>8} {:>11} {:>11}",
        "lap", "time s", "energy J", "km/kWh", "start km/h", "end km/h"
    );
    for l in &r.laps {
        // A lap that drew nothing (or recovered more) has no km/kWh.
        let km_per_kwh = if l.energy_j > 0.0 {
            format!("{:.0}", l.distance_m / 1000.0 / j_to_kwh(l.energy_j))
        } else {
            "-".into()
        };
        println!(
            "{:>4} {:>10.1} {:>11.1} {:>8} {:>11.1} {:>11.1}",
            l.lap, l.time_s, l.energy_j, km_per_kwh, l.start_speed_kmh, l.end_speed_kmh
        );
    }
    Ok(())
}

/// The odometer's correction in words.
pub fn odometer_line(o: &OdometerScale) -> String {
    format!(
        "the odometer read {:.2} % {} (the run stops at {:.1} m, {} lap(s) of the track end \
         at its finish window): distances scaled by {:.5}",
        o.read_long_pct.abs(),
        if o.read_long_pct > 0.0 {
            "long"
        } else {
            "short"
        },
        o.logged_m,
        o.laps,
        o.scale
    )
}
