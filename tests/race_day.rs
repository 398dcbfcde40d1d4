//! Race day: plans from a mid-race state, and the race followed from telemetry
//! (a log replayed, standard input, a growing file, a real MQTT broker).

mod common;

use std::io::{BufRead, BufReader, Write};
use std::process::{Child, Command, Stdio};
use std::sync::mpsc::{Receiver, channel};
use std::time::{Duration, Instant};

use ecolap::fit::log_laps::laps;
use ecolap::io::log_csv::{Log, LogLineReader};
use ecolap::live::follow::{Event, Follower};
use ecolap::model::Scenario;
use ecolap::opt::dp::{DpSettings, optimize_strategy_dp};
use ecolap::opt::replan::{RaceState, Replanner, replan, replan_near};
use ecolap::sim::lap::simulate_from;
use ecolap::sim::rules::Shortfalls;
use ecolap::sim::{Action, BrakeMode, Course, TracePoint, simulate_lap};

const REGEN: BrakeMode = BrakeMode::Regenerative;

/// A 3-lap race with a stop per lap, its DP plan and the plan's trace.
fn race_and_plan() -> (Scenario, Vec<Action>, Vec<TracePoint>) {
    plan_of(common::race(3, &[1200.0]))
}

/// The DP plan of `s` and its trace.
fn plan_of(s: Scenario) -> (Scenario, Vec<Action>, Vec<TracePoint>) {
    let o = optimize_strategy_dp(&s, REGEN, &DpSettings::default());
    let mut tr = Vec::new();
    simulate_lap(&s, &Course::new(&s), &o.z, REGEN, Some(&mut tr));
    (s, o.z, tr)
}

/// The race state `late_s` behind the traced run `lap_m` into lap `lap` (of
/// `length_m`).
fn on_trace(tr: &[TracePoint], length_m: f64, lap: usize, lap_m: f64, late_s: f64) -> RaceState {
    let (t, v, e) = at(tr, (lap - 1) as f64 * length_m + lap_m);
    RaceState {
        lap,
        lap_m,
        speed_mps: v,
        elapsed_s: t + late_s,
        energy_j: e,
    }
}

/// Time, speed and energy of a trace at race distance `x` (interpolated).
fn at(tr: &[TracePoint], x: f64) -> (f64, f64, f64) {
    let i = tr.partition_point(|p| p.s_m < x).clamp(1, tr.len() - 1);
    let (a, b) = (tr[i - 1], tr[i]);
    let f = ((x - a.s_m) / (b.s_m - a.s_m)).clamp(0.0, 1.0);
    let mix = |p: f64, q: f64| p + f * (q - p);
    (
        mix(a.t_s, b.t_s),
        mix(a.speed_mps, b.speed_mps),
        mix(a.energy_j, b.energy_j),
    )
}

#[test]
fn a_plan_from_rest_on_the_start_line_is_the_whole_race_plan() {
    let s = common::race(2, &[1200.0]);
    let o = optimize_strategy_dp(&s, REGEN, &DpSettings::default());
    let start = RaceState {
        lap: 1,
        lap_m: 0.0,
        speed_mps: 0.0,
        elapsed_s: 0.0,
        energy_j: 0.0,
    };
    let r = replan(&s, REGEN, &DpSettings::default(), &start).unwrap();
    assert_eq!(r.z, o.z);
    assert_eq!(r.summary.energy_j, o.summary.energy_j);
    assert_eq!(r.projected_race_time_s, o.summary.lap_time_s);
    assert!(r.feasible && r.legal);
}

/// A race's re-planner (its transitions built once) plans what the one-off
/// functions plan, to the bit: the whole race from rest, and the laps left from
/// states on and off the plan (mid-lap, at a lap line, late), one after another;
/// so it does for the unconstrained race, whose plans are refined on a tube.
#[test]
fn the_race_s_replanner_plans_what_a_replan_from_scratch_plans() {
    let states: [&[(usize, f64, f64)]; 2] = [
        &[
            (2, 0.0, 0.0),
            (2, 1500.0, 4.0),
            (3, 0.0, 10.0),
            (1, 700.0, -3.0),
        ],
        &[(2, 1500.0, 4.0), (3, 0.0, 10.0)],
    ];
    let (drivable, _, _) = race_and_plan();
    for (s, states) in [drivable.clone(), drivable.unconstrained()]
        .into_iter()
        .zip(states)
    {
        let (s, z, tr) = plan_of(s);
        let settings = DpSettings::default();
        let replanner = Replanner::new(&s, REGEN, &settings);
        let whole = replanner.plan_race();
        assert_eq!(whole.z, z);
        let refines = settings.refine.applies(&s);
        assert_eq!(whole.refined_j.is_some(), refines);
        for &(lap, lap_m, late_s) in states {
            let state = on_trace(&tr, s.track.length_m(), lap, lap_m, late_s);
            let hint = Some(whole.lambda_j_per_s);
            let kept = replanner.replan(&state, hint).unwrap();
            let fresh = replan_near(&s, REGEN, &settings, &state, hint).unwrap();
            let place = format!("lap {lap} at {lap_m} m, {late_s} s late (refined: {refines})");
            assert_eq!(kept.z, fresh.z, "{place}");
            assert_eq!(kept.rest_energy_j, fresh.rest_energy_j, "{place}");
            assert_eq!(kept.projected_race_time_s, fresh.projected_race_time_s);
            assert_eq!(kept.lambda_j_per_s, fresh.lambda_j_per_s);
        }
    }
}

/// A re-plan started from the plan's multiplier (a guard without a bracket,
/// [`Replanner::replan`]) spends about what the full search of the laps left
/// finds (within 0.1 %; it may spend less: the multiplier's search is a
/// heuristic on a step function), on time and legal, from states on and off the
/// plan.
#[test]
fn a_replan_from_the_plan_s_multiplier_spends_what_the_full_search_finds() {
    let (s, _, tr) = race_and_plan();
    let settings = DpSettings::default();
    let replanner = Replanner::new(&s, REGEN, &settings);
    let whole = replanner.plan_race();
    let length_m = s.track.length_m();
    for (lap, lap_m, late_s) in [
        (2, 0.0, 0.0),
        (2, 0.0, 10.0),
        (2, 1500.0, -5.0),
        (3, 0.0, 6.0),
    ] {
        let state = on_trace(&tr, length_m, lap, lap_m, late_s);
        let quick = replanner
            .replan(&state, Some(whole.lambda_j_per_s))
            .unwrap();
        let full = replan(&s, REGEN, &settings, &state).unwrap();
        let what = format!("lap {lap} at {lap_m} m, {late_s} s late");
        assert!(quick.feasible && quick.legal, "{what}: {:?}", quick.broken);
        assert!(full.feasible && full.legal, "{what}: {:?}", full.broken);
        let extra = (quick.rest_energy_j - full.rest_energy_j) / full.rest_energy_j;
        eprintln!(
            "{what}: quick {:.1} J, full {:.1} J ({:+.4} %)",
            quick.rest_energy_j,
            full.rest_energy_j,
            100.0 * extra
        );
        assert!(extra < 1e-3, "{what}: {:+.4} %", 100.0 * extra);
    }
}

/// The driver loses 10 s on lap 2 (at the lap-3 line the clock reads 10 s more
/// than planned): the laps left re-planned are on time and legal, and cost less
/// than driving the old plan faster (the race's DP with every lap 10 s quicker,
/// driven from the same state).
#[test]
fn after_losing_10_s_the_replan_is_legal_and_cheaper_than_the_old_plan_driven_faster() {
    let (s, _, tr) = race_and_plan();
    let state = on_trace(&tr, s.track.length_m(), 3, 0.0, 10.0);
    let r = replan(&s, REGEN, &DpSettings::default(), &state).unwrap();
    assert!(r.feasible && r.legal, "{:?}", r.broken);
    assert!(r.projected_race_time_s <= s.race_time_max_s());
    assert!(r.projected_race_time_s >= state.elapsed_s);

    let mut faster = s.clone();
    faster.race.time_max_s = Some(s.race_time_max_s() - 3.0 * 10.0);
    let fast = optimize_strategy_dp(&faster, REGEN, &DpSettings::default());
    assert!(fast.feasible);
    let driven = simulate_from(
        &s,
        &Course::new(&s),
        &fast.z,
        REGEN,
        r.start,
        r.from_segment,
        None,
    );
    assert!(
        Shortfalls::of(&s, &driven).is_legal(),
        "the faster plan from this state is on time: the comparison means something"
    );
    assert!(
        r.rest_energy_j < driven.energy_j,
        "replan {} J, the old plan faster {} J",
        r.rest_energy_j,
        driven.energy_j
    );
}

/// From the middle of lap 2, past its stop, on the plan's own state: the plan
/// counts the stops made, makes the one left, finishes on time and spends no more
/// than the plan's own rest (within the grid's resolution).
#[test]
fn a_plan_from_mid_lap_counts_the_stops_made_and_keeps_to_the_plan() {
    let (s, _, tr) = race_and_plan();
    let state = on_trace(&tr, s.track.length_m(), 2, 1500.0, 0.0);
    let (race_m, e) = (s.track.length_m() + 1500.0, state.energy_j);
    let r = replan(&s, REGEN, &DpSettings::default(), &state).unwrap();
    assert!(r.feasible && r.legal, "{:?}", r.broken);
    assert_eq!(r.summary.stops_made, 3);
    // (It coasts to the end of the segment it is in, where the plan starts.)
    assert!(r.from_race_m >= race_m && r.from_race_m - race_m < s.limits.segment_m);
    let plan_rest_j = tr.last().unwrap().energy_j - e;
    assert!(
        r.rest_energy_j <= plan_rest_j * 1.002,
        "replan {} J against the plan's rest {plan_rest_j} J",
        r.rest_energy_j
    );
    assert!((r.projected_energy_j - (e + r.rest_energy_j)).abs() < 1e-9);
    let said: Vec<String> = r
        .lap_instructions(&s, REGEN, 2)
        .iter()
        .map(|i| i.text())
        .collect();
    assert!(
        !said.is_empty() && !said.iter().any(|l| l.contains("stop")),
        "{said:?}"
    );
}

#[test]
fn a_state_outside_the_race_is_refused_by_name() {
    let s = common::race(3, &[1200.0]);
    let ok = RaceState {
        lap: 2,
        lap_m: 100.0,
        speed_mps: 6.0,
        elapsed_s: 400.0,
        energy_j: 30_000.0,
    };
    let length = s.track.length_m();
    for (bad, field) in [
        (RaceState { lap: 0, ..ok }, "from_lap"),
        (RaceState { lap: 4, ..ok }, "from_lap"),
        (
            RaceState {
                lap_m: length,
                ..ok
            },
            "from_m",
        ),
        (RaceState { lap_m: -1.0, ..ok }, "from_m"),
        (
            RaceState {
                speed_mps: -0.1,
                ..ok
            },
            "from_speed",
        ),
        (
            RaceState {
                speed_mps: 40.0,
                ..ok
            },
            "from_speed",
        ),
        (
            RaceState {
                elapsed_s: f64::NAN,
                ..ok
            },
            "elapsed_s",
        ),
    ] {
        let e = replan(&s, REGEN, &DpSettings::default(), &bad).unwrap_err();
        assert!(e.to_string().contains(field), "{bad:?}: {e}");
    }
}

/// The plan's trace as a logger writes it at 2 Hz; `late_s` is added to every
/// sample past the middle of lap 2.
fn log_text(s: &Scenario, z: &[Action], late_s: f64) -> String {
    let half_m = 1.5 * s.track.length_m();
    let (csv, _) = common::log_csv(s, z, 2.0, |t, v, d, w| {
        let t = if d > half_m { t + late_s } else { t };
        format!("{t},{v},{d},{w}\n")
    });
    csv
}

/// Every event of following `text` line by line.
fn follow(s: &Scenario, text: &str) -> Vec<Event> {
    let mut lines = text.lines();
    let mut reader = LogLineReader::new("test.csv", lines.next().unwrap()).unwrap();
    let mut f = Follower::new(s, REGEN, DpSettings::default(), reader.power());
    let mut events = Vec::new();
    for l in lines {
        if let Some(sample) = reader.read(l).unwrap() {
            events.extend(f.feed(&sample).unwrap());
        }
    }
    assert!(f.finished());
    events
}

#[test]
fn following_the_plan_as_driven_finds_the_car_on_it_and_the_laps_of_the_comparison() {
    let (s, z, _) = race_and_plan();
    let text = log_text(&s, &z, 0.0);
    let events = follow(&s, &text);
    let replans: Vec<_> = events
        .iter()
        .filter_map(|e| match e {
            Event::Replan(r) => Some(r),
            _ => None,
        })
        .collect();
    assert_eq!(replans.iter().map(|r| r.lap).collect::<Vec<_>>(), [2, 3]);
    for r in &replans {
        assert!(r.feasible && r.legal, "{r:?}");
        assert!(r.ahead_s.abs() < 0.5, "{r:?}");
        assert!(
            r.radio
                .starts_with(&format!("Lap {} of 3, on the plan.", r.lap)),
            "{}",
            r.radio
        );
    }
    for e in &events {
        if let Event::Position(p) = e {
            assert!(p.ahead_s.abs() < 1.0 && !p.finish_at_risk, "{p:?}");
        }
    }
    let Some(Event::Finish(fin)) = events.last() else {
        panic!("ends with the finish: {:?}", events.last());
    };
    assert!(fin.on_time);
    // The laps as the post-race comparison cuts them.
    let done: Vec<_> = events
        .iter()
        .filter_map(|e| match e {
            Event::Lap(l) => Some(*l),
            _ => None,
        })
        .collect();
    let log = Log::parse("test.csv", &text).unwrap();
    let cut = laps(&log, &s.track, s.limits.distance_tolerance_m).unwrap();
    assert_eq!(done.len(), cut.len());
    // The last lap ends where the car comes to rest, in both.
    for (a, b) in done.iter().zip(&cut) {
        assert!((a.time_s - b.time_s).abs() < 1e-9, "{a:?} {b:?}");
        assert!((a.energy_j - b.energy_j).abs() < 1e-6, "{a:?} {b:?}");
    }
}

#[test]
fn following_a_driver_10_s_late_on_lap_2_replans_lap_3_to_finish_on_time() {
    let (s, z, _) = race_and_plan();
    let events = follow(&s, &log_text(&s, &z, 10.0));
    let r = events
        .iter()
        .find_map(|e| match e {
            Event::Replan(r) if r.lap == 3 => Some(r.clone()),
            _ => None,
        })
        .unwrap();
    assert!((r.ahead_s + 10.0).abs() < 0.5, "{r:?}");
    assert!(r.feasible && r.legal && r.projected_race_time_s <= s.race_time_max_s());
    assert!(r.radio.contains("10 s behind"), "{}", r.radio);
    // Catching up costs energy: more than the old plan would have from here.
    assert!(r.projected_energy_j > r.previous_projection_j, "{r:?}");
    // The log goes on with the old plan, 10 s late: the finish is over the limit.
    let Some(Event::Finish(fin)) = events.last() else {
        panic!("ends with the finish");
    };
    assert!(!fin.on_time);
}

/// The JSON lines of `race follow`.
fn json_lines(out: &[u8]) -> Vec<serde_json::Value> {
    String::from_utf8_lossy(out)
        .lines()
        .map(|l| serde_json::from_str(l).unwrap_or_else(|e| panic!("{l}: {e}")))
        .collect()
}

/// `race follow --log path --replay-speed 0 --json` with `extra`, which must
/// succeed; its JSON lines.
fn replayed(path: &str, extra: &[&str]) -> Vec<serde_json::Value> {
    let mut args = vec![
        "race",
        "follow",
        "--log",
        path,
        "--replay-speed",
        "0",
        "--json",
    ];
    args.extend(extra);
    let out = common::ecolap(&args);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    json_lines(&out.stdout)
}

fn of_event<'a>(lines: &'a [serde_json::Value], kind: &str) -> Vec<&'a serde_json::Value> {
    lines.iter().filter(|l| l["event"] == kind).collect()
}

#[test]
fn race_follow_replays_a_log_skips_a_damaged_line_and_reads_standard_input() {
    let (s, z, _) = race_and_plan();
    let mut text = log_text(&s, &z, 0.0);
    // A damaged line in lap 1.
    let at = text.match_indices('\n').nth(200).unwrap().0 + 1;
    text.insert_str(at, "100.25,abc,600,5\n");
    let dir = common::tmp_dir("race-follow");
    let path = dir.join("race.csv");
    std::fs::write(&path, &text).unwrap();
    let race = ["--laps", "3", "--stops-m", "1200"];
    let lines = replayed(path.to_str().unwrap(), &race);
    let skipped = of_event(&lines, "skipped");
    assert_eq!(skipped.len(), 1, "{skipped:?}");
    assert_eq!(skipped[0]["line"], 202);
    assert!(
        skipped[0]["message"]
            .as_str()
            .unwrap()
            .contains("speed_mps")
    );
    let replans = of_event(&lines, "replan");
    assert_eq!(replans.len(), 2);
    for r in &replans {
        assert!(r["solve_s"].as_f64().unwrap() > 0.0);
        assert_eq!(r["feasible"], true);
    }
    assert_eq!(of_event(&lines, "finish").len(), 1);
    assert!(of_event(&lines, "position").len() > 1000);

    // The same from standard input, in text.
    let mut child = Command::new(env!("CARGO_BIN_EXE_ecolap"))
        .args(["race", "follow", "--log", "-"])
        .args(race)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    child
        .stdin
        .take()
        .unwrap()
        .write_all(text.as_bytes())
        .unwrap();
    let out = child.wait_with_output().unwrap();
    let said = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(said.contains("RADIO Lap 3 of 3, on the plan."), "{said}");
    assert!(said.contains("FINISH at"), "{said}");
    assert!(String::from_utf8_lossy(&out.stderr).contains("skipped line 202"));
}

/// Lines of a child's standard output, as they come.
fn lines_of(child: &mut Child) -> Receiver<String> {
    let out = child.stdout.take().unwrap();
    let (tx, rx) = channel();
    std::thread::spawn(move || {
        for l in BufReader::new(out).lines().map_while(Result::ok) {
            if tx.send(l).is_err() {
                return;
            }
        }
    });
    rx
}

/// Waits for a line of `rx` that contains `wanted`; every line seen is kept.
fn wait_for(rx: &Receiver<String>, seen: &mut Vec<String>, wanted: &str) {
    let until = Instant::now() + Duration::from_secs(60);
    while Instant::now() < until {
        if let Ok(l) = rx.recv_timeout(Duration::from_millis(100)) {
            let hit = l.contains(wanted);
            seen.push(l);
            if hit {
                return;
            }
        }
    }
    panic!("no line with '{wanted}' within 60 s: {seen:?}");
}

#[test]
fn race_follow_waits_at_the_end_of_a_growing_file() {
    let (s, z, _) = race_and_plan();
    let text = log_text(&s, &z, 0.0);
    let dir = common::tmp_dir("race-tail");
    let path = dir.join("growing.csv");
    let cut = text.len() / 2;
    // Half the log, the last line written in part.
    std::fs::write(&path, &text[..cut]).unwrap();
    let mut child = Command::new(env!("CARGO_BIN_EXE_ecolap"))
        .args(["race", "follow", "--log", path.to_str().unwrap(), "--json"])
        .args(["--laps", "3", "--stops-m", "1200"])
        .stdout(Stdio::piped())
        .spawn()
        .unwrap();
    let rx = lines_of(&mut child);
    let mut seen = Vec::new();
    wait_for(&rx, &mut seen, "\"replan\"");
    std::thread::sleep(Duration::from_millis(500));
    let mut f = std::fs::OpenOptions::new()
        .append(true)
        .open(&path)
        .unwrap();
    f.write_all(&text.as_bytes()[cut..]).unwrap();
    drop(f);
    wait_for(&rx, &mut seen, "\"finish\"");
    assert!(child.wait().unwrap().success());
    let lines: Vec<serde_json::Value> = seen
        .iter()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert!(
        of_event(&lines, "skipped").is_empty(),
        "the line written in part is read whole"
    );
    assert_eq!(of_event(&lines, "replan").len(), 2);
}

/// A mosquitto broker on a free loopback port, from the system's packages.
struct Broker {
    child: Child,
    port: u16,
    config: std::path::PathBuf,
}

impl Broker {
    fn start(port: Option<u16>, dir: &std::path::Path) -> Self {
        let port = port.unwrap_or_else(|| {
            std::net::TcpListener::bind("127.0.0.1:0")
                .unwrap()
                .local_addr()
                .unwrap()
                .port()
        });
        let config = dir.join("mosquitto.conf");
        std::fs::write(
            &config,
            format!("listener {port} 127.0.0.1\nallow_anonymous true\n"),
        )
        .unwrap();
        let exe = ["mosquitto", "/usr/sbin/mosquitto"]
            .into_iter()
            .find(|e| Command::new(e).arg("-h").output().is_ok())
            .expect("mosquitto is installed (.ci/run installs it)");
        let child = Command::new(exe)
            .args(["-c", config.to_str().unwrap()])
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .unwrap();
        // Ready when it accepts connections.
        let until = Instant::now() + Duration::from_secs(10);
        while std::net::TcpStream::connect(("127.0.0.1", port)).is_err() {
            assert!(Instant::now() < until, "mosquitto did not start on {port}");
            std::thread::sleep(Duration::from_millis(50));
        }
        Self {
            child,
            port,
            config,
        }
    }

    fn stop(mut self) -> (u16, std::path::PathBuf) {
        self.child.kill().unwrap();
        self.child.wait().unwrap();
        (self.port, self.config.clone())
    }
}

/// Publishes `lines` to `topic` at QoS 1 and waits until every one is acknowledged.
fn publish(port: u16, topic: &str, lines: &[&str]) {
    let opts = rumqttc::MqttOptions::new(
        format!("ecolap-test-{}", std::process::id()),
        "127.0.0.1",
        port,
    );
    let (client, mut connection) = rumqttc::Client::new(opts, 64);
    let n = lines.len();
    let pump = std::thread::spawn(move || {
        let mut acked = 0;
        for ev in connection.iter() {
            match ev {
                Ok(rumqttc::Event::Incoming(rumqttc::Packet::PubAck(_))) => {
                    acked += 1;
                    if acked == n {
                        return;
                    }
                }
                Ok(_) => {}
                Err(e) => panic!("publisher: {e}"),
            }
        }
    });
    for l in lines {
        client
            .publish(
                topic,
                rumqttc::QoS::AtLeastOnce,
                false,
                l.as_bytes().to_vec(),
            )
            .unwrap();
    }
    pump.join().unwrap();
    client.disconnect().ok();
}

/// The logger's lines over a real broker, one per message, the header first; the
/// broker goes down mid-race and comes back: the follower reconnects, subscribes
/// again and follows the race to its finish.
#[test]
fn race_follow_reads_telemetry_over_mqtt_and_reconnects() {
    let (s, z, _) = race_and_plan();
    let text = log_text(&s, &z, 0.0);
    let lines: Vec<&str> = text.lines().collect();
    let dir = common::tmp_dir("race-mqtt");
    let broker = Broker::start(None, &dir);
    let port = broker.port;
    let mut child = Command::new(env!("CARGO_BIN_EXE_ecolap"))
        .args([
            "race",
            "follow",
            "--mqtt",
            &format!("127.0.0.1:{port}"),
            "--topic",
            "car/log",
        ])
        .args(["--laps", "3", "--stops-m", "1200", "--json"])
        .stdout(Stdio::piped())
        .spawn()
        .unwrap();
    let rx = lines_of(&mut child);
    let mut seen = Vec::new();
    wait_for(&rx, &mut seen, "subscribed to car/log");
    let half = lines.len() / 2;
    publish(port, "car/log", &lines[..half]);
    wait_for(&rx, &mut seen, "\"replan\"");
    // The broker goes down and comes back on the same port.
    let (port, _) = broker.stop();
    wait_for(&rx, &mut seen, "connection lost");
    let broker = Broker::start(Some(port), &dir);
    wait_for(&rx, &mut seen, "subscribed to car/log");
    publish(port, "car/log", &lines[half..]);
    wait_for(&rx, &mut seen, "\"finish\"");
    assert!(child.wait().unwrap().success());
    broker.stop();
    let events: Vec<serde_json::Value> = seen
        .iter()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(of_event(&events, "replan").len(), 2);
    assert_eq!(of_event(&events, "lap").len(), 3);
    assert!(
        of_event(&events, "skipped").is_empty(),
        "{:?}",
        of_event(&events, "skipped")
    );
}

/// A team's logger as it streams: no header, ISO-8601 times, 10 Hz samples with
/// the 1 Hz GPS fix repeated, no distance. `race follow --columns …` places each
/// fix on the track as it comes and follows the race to its finish; its laps are
/// those `log import` cuts from the whole file, to within the GPS's resolution.
#[test]
fn race_follow_places_a_gps_only_headerless_logger_as_it_comes() {
    let s = common::race(2, &[1200.0]);
    let z = optimize_strategy_dp(&s, REGEN, &DpSettings::default()).z;
    let proj = s.track.geo.as_ref().unwrap().projector().unwrap();
    let length = s.track.length_m();
    let mut fix = (0.0, 0.0);
    let mut next_fix_s = 0.0;
    let (csv, _) = common::log_csv(&s, &z, 10.0, |t, v, d, w| {
        if t >= next_fix_s - 1e-9 {
            let p = s.track.sample_at(d.min(2.0 * length - 1e-6));
            fix = proj.to_geographic(p.x_m, p.y_m).unwrap();
            next_fix_s += 1.0;
        }
        let ms = (t * 1000.0).round() as i64;
        format!(
            "2026-06-12T10:{:02}:{:02}.{:03}Z,{:.8},{:.8},{:.3},{w:.1}\n",
            15 + ms / 60_000,
            (ms / 1000) % 60,
            ms % 1000,
            fix.0,
            fix.1,
            3.6 * v
        )
    });
    let body: String = csv.lines().skip(1).map(|l| format!("{l}\n")).collect();
    let dir = common::tmp_dir("race-gps");
    let path = dir.join("logger.csv");
    std::fs::write(&path, body).unwrap();
    let p = path.to_str().unwrap();
    let map = "time=1,lat=2,lon=3,speed_kmh=4,power_w=5";
    let race = ["--laps", "2", "--stops-m", "1200", "--columns", map];
    let lines = replayed(p, &race);
    assert!(
        of_event(&lines, "skipped").is_empty(),
        "{:?}",
        of_event(&lines, "skipped")
    );
    let replans = of_event(&lines, "replan");
    assert_eq!(replans.len(), 1);
    assert!(
        replans[0]["ahead_s"].as_f64().unwrap().abs() < 2.0,
        "{}",
        replans[0]
    );
    assert_eq!(of_event(&lines, "finish").len(), 1);
    let followed = of_event(&lines, "lap");
    let mut import = vec!["log", "import", p, "--json"];
    import.extend(race);
    let cut = common::json(&import);
    let cut = cut["laps"].as_array().unwrap();
    assert_eq!(followed.len(), cut.len());
    for (a, b) in followed.iter().zip(cut) {
        let dt = (a["time_s"].as_f64().unwrap() - b["time_s"].as_f64().unwrap()).abs();
        let de = (a["energy_j"].as_f64().unwrap() - b["energy_j"].as_f64().unwrap()).abs();
        assert!(
            dt < 1.0 && de < 0.01 * b["energy_j"].as_f64().unwrap(),
            "{a} {b}"
        );
    }
}
