//! `ecolap track …`

use serde::Serialize;

use super::args::TrackInfoArgs;
use super::print_json;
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
    if args.json {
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
