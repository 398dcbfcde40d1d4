//! Makes the example logger files in assets/logs/ from ecolap's simulator: the
//! default scenario's drivable DP plan, one Assen Eco lap, sampled at 1 Hz (and at
//! the finish). `example_lap.csv` logs the distance; `example_lap_gps.csv` logs
//! latitude/longitude instead, the track's own with 2 m of Gaussian noise east and
//! north (seed 14), projected back through the track's RD New frame.
//! `example_race.csv` logs a 3-lap race with a stop per lap in which the driver
//! loses about 10 s on lap 2 (see `race_log`).
//!
//! Run: `cargo run --release --no-default-features --example example_logs`

use std::fmt::Write as _;

use anyhow::{Context, Result};
use ecolap::model::{Race, Scenario};
use ecolap::opt::dp::{DpSettings, optimize_strategy_dp};
use ecolap::sim::{BrakeMode, Course, TracePoint, simulate_lap};
use rand::SeedableRng;
use rand_distr::{Distribution, Normal};

/// The trace interpolated at `t`: (speed m/s, distance m, power W, energy J).
fn at(tr: &[TracePoint], t: f64) -> (f64, f64, f64, f64) {
    let i = tr.partition_point(|p| p.t_s < t).clamp(1, tr.len() - 1);
    let (a, b) = (tr[i - 1], tr[i]);
    let f = if b.t_s > a.t_s {
        ((t - a.t_s) / (b.t_s - a.t_s)).clamp(0.0, 1.0)
    } else {
        1.0
    };
    let mix = |x: f64, y: f64| x + (y - x) * f;
    (
        mix(a.speed_mps, b.speed_mps),
        mix(a.s_m, b.s_m),
        b.electric_power_w,
        mix(a.energy_j, b.energy_j),
    )
}

fn main() -> Result<()> {
    let s = Scenario::default_embedded();
    let brake = BrakeMode::Regenerative;
    let dp = optimize_strategy_dp(&s, brake, &DpSettings::default());
    let mut tr = Vec::new();
    let sum = simulate_lap(&s, &Course::new(&s), &dp.z, brake, Some(&mut tr));
    let end = tr[tr.len() - 1];
    let mut times: Vec<f64> = (0..).map(f64::from).take_while(|t| *t < end.t_s).collect();
    times.push(end.t_s);
    let geo = s
        .track
        .geo
        .as_ref()
        .context("the default track is geo-referenced")?;
    let proj = geo.projector()?;
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(14);
    let noise = Normal::new(0.0, 2.0)?;
    let what = format!(
        "the default scenario's drivable DP plan (one Assen Eco lap,\n# {:.0} J in {:.1} s), sampled at 1 Hz by ecolap's simulator",
        sum.energy_j, sum.lap_time_s
    );
    let mut plain = format!(
        "# An example logger file: {what}.\n\
         # Made by examples/example_logs.rs. See README, \"Logged laps\".\n\
         time_s,speed_kmh,distance_m,power_w,energy_j\n"
    );
    let mut gps = format!(
        "# An example GPS logger file: {what}, with positions as latitude and longitude\n\
         # (the track's, with 2 m of Gaussian noise east and north, seed 14) instead of\n\
         # distance. Made by examples/example_logs.rs. See README, \"Logged laps\".\n\
         time_s,speed_kmh,latitude_deg,longitude_deg,power_w,energy_j\n"
    );
    for (k, &t) in times.iter().enumerate() {
        let (v, d, p, e) = at(&tr, t);
        let p = if k + 1 == times.len() { 0.0 } else { p };
        writeln!(plain, "{t:.1},{:.2},{d:.2},{p:.1},{e:.1}", 3.6 * v)?;
        let q = s.track.sample_at(d);
        let (lat, lon) = proj.to_geographic(
            q.x_m + noise.sample(&mut rng),
            q.y_m + noise.sample(&mut rng),
        )?;
        writeln!(gps, "{t:.1},{:.2},{lat:.7},{lon:.7},{p:.1},{e:.1}", 3.6 * v)?;
    }
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/logs");
    for (name, text) in [("example_lap.csv", plain), ("example_lap_gps.csv", gps)] {
        let path = dir.join(name);
        ecolap::io::atomic::write_atomic(&path, text.as_bytes())?;
        println!("wrote {}", path.display());
    }
    println!("{:.1} J in {:.1} s", sum.energy_j, sum.lap_time_s);
    race_log(&dir)
}

/// `example_race.csv`: a 3-lap race with a stop at 1200 m each lap, driven to its
/// DP plan but for lap 2, driven to the plan of a race 45 s slower (about 10 s
/// lost on the lap): `race follow` finds the car behind at the lap-3 line and
/// re-plans the last lap.
fn race_log(dir: &std::path::Path) -> Result<()> {
    let mut s = Scenario::default_embedded();
    s.race = Race {
        laps: 3,
        stops_m: vec![1200.0],
        ..Race::default()
    };
    let brake = BrakeMode::Regenerative;
    let plan = optimize_strategy_dp(&s, brake, &DpSettings::default());
    let mut slower = s.clone();
    slower.race.time_max_s = Some(s.race_time_max_s() + 45.0);
    let slow = optimize_strategy_dp(&slower, brake, &DpSettings::default());
    let per_lap = s.segments_per_lap();
    let mut z = plan.z.clone();
    z[per_lap..2 * per_lap].copy_from_slice(&slow.z[per_lap..2 * per_lap]);
    let mut tr = Vec::new();
    let sum = simulate_lap(&s, &Course::new(&s), &z, brake, Some(&mut tr));
    let end = tr[tr.len() - 1];
    let mut times: Vec<f64> = (0..).map(f64::from).take_while(|t| *t < end.t_s).collect();
    times.push(end.t_s);
    let mut text = format!(
        "# An example logger file of a race: 3 Assen Eco laps with a stop at 1200 m each\n\
         # lap, driven to the DP plan but for lap 2 (driven to the plan of a race 45 s\n\
         # slower): {:.0} J in {:.1} s, over the {:.0} s limit. Sampled at 1 Hz by\n\
         # ecolap's simulator; made by examples/example_logs.rs. See README, \"Follow the race\".\n\
         time_s,speed_kmh,distance_m,power_w,energy_j\n",
        sum.energy_j,
        sum.lap_time_s,
        s.race_time_max_s()
    );
    for (k, &t) in times.iter().enumerate() {
        let (v, d, p, e) = at(&tr, t);
        let p = if k + 1 == times.len() { 0.0 } else { p };
        writeln!(text, "{t:.1},{:.2},{d:.2},{p:.1},{e:.1}", 3.6 * v)?;
    }
    let path = dir.join("example_race.csv");
    ecolap::io::atomic::write_atomic(&path, text.as_bytes())?;
    println!(
        "wrote {}: {:.1} J in {:.1} s",
        path.display(),
        sum.energy_j,
        sum.lap_time_s
    );
    Ok(())
}
