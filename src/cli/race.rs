//! `ecolap race follow`: the race followed from the car's telemetry (a growing
//! file, standard input, an MQTT topic), re-planned at every lap line
//! ([`ecolap::live::follow`]).

use std::path::Path;
use std::time::Instant;

use anyhow::Context;
use serde::Serialize;

use super::args::{OnOff, RaceFollowArgs};
use super::simulate::scenario_from;
use ecolap::io::telemetry::{FileSource, MqttSource, Next, Source};
use ecolap::live::feed::{LineFeed, Said};
use ecolap::live::follow::Event;
use ecolap::sim::BrakeMode;

/// A line of `--json` output that is not the follower's.
#[derive(Serialize)]
#[serde(tag = "event", rename_all = "snake_case")]
enum Notice<'a> {
    Skipped { line: u64, message: &'a str },
    Connection { message: &'a str },
    Ended { message: &'a str },
}

/// The source the options name.
fn source_of(args: &RaceFollowArgs) -> anyhow::Result<(String, Box<dyn Source>)> {
    if let Some(broker) = &args.mqtt {
        let topic = args.topic.clone().unwrap_or_default();
        let src =
            MqttSource::connect(broker, &topic).map_err(|e| anyhow::anyhow!("--mqtt: {e}"))?;
        return Ok((format!("mqtt://{broker}/{topic}"), Box::new(src)));
    }
    let path = args.log.clone().unwrap_or_default();
    let tail = args.replay_speed.is_none();
    if path == Path::new("-") {
        return Ok((
            "standard input".into(),
            Box::new(FileSource::new(std::io::stdin(), false)),
        ));
    }
    let file = std::fs::File::open(&path)
        .with_context(|| format!("cannot open the log {}", path.display()))?;
    Ok((
        path.display().to_string(),
        Box::new(FileSource::new(file, tail)),
    ))
}

/// Follows the race until it finishes, the source ends or it stays idle.
pub fn follow(args: RaceFollowArgs) -> anyhow::Result<()> {
    if let Some(x) = args.replay_speed
        && !(x.is_finite() && x >= 0.0)
    {
        anyhow::bail!("--replay-speed: expected a multiple of real time ≥ 0, found {x}");
    }
    if !(args.idle_timeout_s.is_finite() && args.idle_timeout_s > 0.0) {
        anyhow::bail!(
            "--idle-timeout-s: expected a positive time, found {}",
            args.idle_timeout_s
        );
    }
    let scenario = scenario_from(&args.scenario)?;
    let brake = BrakeMode::with_regen(args.regen == OnOff::On);
    let map = super::log::column_map(&args.format, &args.scenario)?;
    let (name, mut source) = source_of(&args)?;
    let mut out = Printer {
        json: args.json,
        every_s: args.every_s,
        last_print_s: f64::NEG_INFINITY,
    };
    let mut feed = LineFeed::new(&name, &scenario, brake, map.as_ref(), args.replay_speed)?;
    let mut last_data = Instant::now();
    loop {
        let line = match source.next() {
            Next::Line(l) => l,
            Next::Idle if last_data.elapsed().as_secs_f64() > args.idle_timeout_s => {
                out.notice(&Notice::Ended {
                    message: &format!(
                        "no telemetry for {:.0} s: stopped before the finish",
                        args.idle_timeout_s
                    ),
                });
                return Ok(());
            }
            Next::Idle => continue,
            Next::End => {
                out.notice(&Notice::Ended {
                    message: "the telemetry ended before the finish",
                });
                return Ok(());
            }
            Next::Connection(m) => {
                out.notice(&Notice::Connection { message: &m });
                continue;
            }
        };
        last_data = Instant::now();
        for said in feed.line(&line) {
            match said {
                Said::Event(e) => out.event(&e),
                Said::Skipped { line, message } => out.notice(&Notice::Skipped {
                    line,
                    message: &message,
                }),
            }
        }
        if feed.finished() {
            return Ok(());
        }
    }
}

/// Text or JSON lines on standard output.
struct Printer {
    json: bool,
    every_s: f64,
    last_print_s: f64,
}

impl Printer {
    fn notice(&self, n: &Notice) {
        if self.json {
            println!("{}", serde_json::to_string(n).unwrap_or_default());
            return;
        }
        match n {
            Notice::Skipped { line, message } => eprintln!("skipped line {line}: {message}"),
            Notice::Connection { message } => eprintln!("{message}"),
            Notice::Ended { message } => println!("{message}"),
        }
    }

    fn event(&mut self, e: &Event) {
        if self.json {
            println!("{}", serde_json::to_string(e).unwrap_or_default());
            return;
        }
        match e {
            Event::Position(p) => {
                if p.race_s - self.last_print_s < self.every_s {
                    return;
                }
                self.last_print_s = p.race_s;
                println!(
                    "{:7.1} s  lap {} {:6.0} m  {:4.1} km/h  {:+5.1} s vs plan  {:+6.0} J vs plan  \
                     finish {:.0} s, {:.0} J{}",
                    p.race_s,
                    p.lap,
                    p.lap_m,
                    p.speed_kmh,
                    p.ahead_s,
                    p.energy_over_plan_j,
                    p.projected_finish_s,
                    p.projected_energy_j,
                    if p.finish_at_risk {
                        "  FINISH AT RISK"
                    } else {
                        ""
                    }
                );
            }
            Event::Lap(l) => println!(
                "LAP {} done: {:.1} s, {:.0} J, {:.1} km/h at the line",
                l.lap, l.time_s, l.energy_j, l.end_speed_kmh
            ),
            Event::Replan(r) => {
                println!("RADIO {}", r.radio);
                println!(
                    "  re-planned in {:.2} s: finish {:.1} s, {:.0} J (the plan before: {:.0} J){}",
                    r.solve_s,
                    r.projected_race_time_s,
                    r.projected_energy_j,
                    r.previous_projection_j,
                    if r.feasible && r.legal {
                        ""
                    } else {
                        "  NOT ON TIME"
                    }
                );
            }
            Event::Finish(f) => println!(
                "FINISH at {:.1} s, {:.0} J, {:.1} m{}",
                f.race_s,
                f.energy_j,
                f.race_m,
                if f.on_time {
                    ", on time"
                } else {
                    ", OVER THE TIME LIMIT"
                }
            ),
        }
    }
}
