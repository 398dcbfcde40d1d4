//! Every reader fuzzed: a valid file of each format is mutated
//! by a seeded loop (bytes flipped, lines and fields deleted or duplicated,
//! numbers replaced by NaN, inf, 1e308, −0 or huge values, a very long line, a
//! BOM, CRLF, UTF-16, empty, truncated) and random input is tried. Each case must
//! give `Ok` or an error that names the file, never a panic, and within a time
//! bound. The seed is fixed; `ECOLAP_FUZZ_CASES` (default 2000 per reader) and
//! `ECOLAP_FUZZ_SEED` run a longer or another campaign:
//!
//!     ECOLAP_FUZZ_CASES=100000 cargo test --release --test fuzz -- --nocapture

use std::panic::{AssertUnwindSafe, catch_unwind};
use std::time::{Duration, Instant};

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// A reader under test: (file name, bytes) → read, or refused with a message.
type Reader<'a> = dyn Fn(&str, &[u8]) -> Result<(), String> + 'a;

/// How long one case may take.
const TIME_BOUND: Duration = Duration::from_secs(2);

fn cases() -> usize {
    std::env::var("ECOLAP_FUZZ_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(2000)
}

fn seed() -> u64 {
    std::env::var("ECOLAP_FUZZ_SEED")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(16)
}

/// Values a number may be replaced by.
const BAD_NUMBERS: [&str; 12] = [
    "NaN",
    "inf",
    "-inf",
    "1e308",
    "-1e308",
    "1e400",
    "-0",
    "0",
    "",
    "abc",
    "99999999999999999999999",
    "-99999999999",
];

/// One mutation of `text`, as bytes.
fn mutate(text: &str, rng: &mut ChaCha8Rng) -> Vec<u8> {
    let lines: Vec<&str> = text.lines().collect();
    let pick = |rng: &mut ChaCha8Rng, n: usize| rng.random_range(0..n.max(1));
    match rng.random_range(0..14) {
        0 => {
            let mut b = text.as_bytes().to_vec();
            for _ in 0..rng.random_range(1..8) {
                let i = pick(rng, b.len());
                if let Some(x) = b.get_mut(i) {
                    *x ^= 1 << rng.random_range(0..8);
                }
            }
            b
        }
        1 => {
            let mut l = lines.clone();
            if !l.is_empty() {
                l.remove(pick(rng, l.len()));
            }
            l.join("\n").into_bytes()
        }
        2 => {
            let mut l = lines.clone();
            let i = pick(rng, l.len());
            if let Some(x) = l.get(i).copied() {
                for _ in 0..rng.random_range(1..4) {
                    l.insert(i, x);
                }
            }
            l.join("\n").into_bytes()
        }
        3..=5 => {
            // A number (or any token) replaced.
            let mut out = String::new();
            let target = pick(rng, text.len());
            let mut done = false;
            let mut i = 0;
            for tok in text.split_inclusive([',', '\n', ' ', '=', '"', '[', ']']) {
                if !done && i + tok.len() > target {
                    let sep = tok.chars().last().filter(|c| ",\n =\"[]".contains(*c));
                    out.push_str(BAD_NUMBERS[pick(rng, BAD_NUMBERS.len())]);
                    if let Some(c) = sep {
                        out.push(c);
                    }
                    done = true;
                } else {
                    out.push_str(tok);
                }
                i += tok.len();
            }
            out.into_bytes()
        }
        6 => {
            // A field deleted or duplicated in one line.
            let mut l: Vec<String> = lines.iter().map(|s| s.to_string()).collect();
            let i = pick(rng, l.len());
            if let Some(line) = l.get_mut(i) {
                let mut f: Vec<&str> = line.split(',').collect();
                let j = pick(rng, f.len());
                if rng.random_bool(0.5) && f.len() > 1 {
                    f.remove(j);
                } else if let Some(x) = f.get(j).copied() {
                    f.insert(j, x);
                }
                *line = f.join(",");
            }
            l.join("\n").into_bytes()
        }
        7 => {
            let mut s = text.to_string();
            let at = pick(rng, lines.len());
            let long = "9".repeat(rng.random_range(10_000..200_000));
            let mut l: Vec<String> = s.lines().map(str::to_string).collect();
            if at < l.len() {
                l[at].push_str(&long);
                s = l.join("\n");
            } else {
                s.push_str(&long);
            }
            s.into_bytes()
        }
        8 => {
            let mut b = vec![0xEF, 0xBB, 0xBF];
            b.extend_from_slice(text.as_bytes());
            b
        }
        9 => text.replace('\n', "\r\n").into_bytes(),
        10 => text.encode_utf16().flat_map(|u| u.to_le_bytes()).collect(),
        11 => Vec::new(),
        12 => {
            let b = text.as_bytes();
            b[..pick(rng, b.len())].to_vec()
        }
        _ => (0..rng.random_range(0..4000))
            .map(|_| {
                const ALPHABET: &[u8] = b"0123456789.,-e\n #=[]\"abc";
                if rng.random_bool(0.7) {
                    ALPHABET[pick(rng, ALPHABET.len())]
                } else {
                    rng.random()
                }
            })
            .collect(),
    }
}

/// Runs the campaign on one reader: `read(name, bytes)` parses the bytes (as
/// the reader gets them: text, or a file) and says `Err(message)` on a refusal.
fn fuzz(
    reader: &str,
    name: &str,
    valid: &str,
    read: impl Fn(&str, &[u8]) -> Result<(), String>,
) -> (usize, usize) {
    assert!(
        read(name, valid.as_bytes()).is_ok(),
        "{reader}: the valid file must read"
    );
    let mut rng = ChaCha8Rng::seed_from_u64(seed() ^ reader.len() as u64);
    let (mut ok, mut refused) = (0, 0);
    for case in 0..cases() {
        let bytes = mutate(valid, &mut rng);
        let t0 = Instant::now();
        let outcome = catch_unwind(AssertUnwindSafe(|| read(name, &bytes)));
        let took = t0.elapsed();
        let shown = String::from_utf8_lossy(&bytes[..bytes.len().min(300)]).into_owned();
        match outcome {
            Err(_) => panic!("{reader}: case {case} panicked on input starting {shown:?}"),
            Ok(Ok(())) => ok += 1,
            Ok(Err(e)) => {
                assert!(
                    e.contains(name),
                    "{reader}: case {case}: the error does not name the file: {e} (input {shown:?})"
                );
                refused += 1;
            }
        }
        assert!(
            took < TIME_BOUND,
            "{reader}: case {case} took {took:?} on {shown:?}"
        );
    }
    println!(
        "{reader}: {} cases, {ok} read, {refused} refused",
        ok + refused
    );
    (ok, refused)
}

/// The bytes as text for the readers that take text: invalid UTF-8 replaced, so
/// that flipped bytes and UTF-16 reach the parser (the file readers refuse
/// non-UTF-8 themselves, in `read_text`).
fn text(_name: &str, bytes: &[u8]) -> Result<String, String> {
    Ok(String::from_utf8_lossy(bytes).into_owned())
}

/// Writes the bytes to a scratch file for the readers that take a path.
fn scratch(dir: &std::path::Path, name: &str, bytes: &[u8]) -> std::path::PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, bytes).unwrap();
    p
}

fn asset(path: &str) -> String {
    std::fs::read_to_string(path).unwrap()
}

#[test]
#[ignore = "slow tier: .ci/run runs it with --ignored"]
fn every_reader_survives_mutated_and_random_input() {
    use ecolap::fit::{read_bench, read_coastdown};
    use ecolap::io::import::{ImportOptions, import};
    use ecolap::io::log_csv::Log;
    use ecolap::model::powertrain::{Envelope, LossMap};
    use ecolap::model::scenario::BrakingTorque;
    use ecolap::model::{Mode, Track, Vehicle};
    use ecolap::sim::Strategy;
    let dir = std::env::temp_dir().join(format!("ecolap-fuzz-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let e = |r: Result<(), ecolap::model::ModelError>| r.map_err(|e| e.to_string());
    let mut total = 0;
    let mut run = |reader: &str, name: &str, valid: &str, read: &Reader<'_>| {
        let (a, b) = fuzz(reader, name, valid, read);
        total += a + b;
    };
    // A short track (the fuzz loop parses it thousands of times).
    let track: String = asset("tracks/assen_eco.csv")
        .lines()
        .take(220)
        .collect::<Vec<_>>()
        .join("\n");
    let track = track.replace("# closed: true", "# closed: false");
    run("track CSV", "t.csv", &track, &|n, b| {
        e(Track::from_csv(n, &text(n, b)?).map(|_| ()))
    });
    run(
        "vehicle TOML",
        "v.toml",
        &asset("assets/vehicles/szemission.toml"),
        &|n, b| e(Vehicle::from_toml(n, &text(n, b)?).map(|_| ())),
    );
    run(
        "motor map CSV",
        "m.csv",
        &asset("assets/powertrain/motor_map.csv"),
        &|n, b| e(LossMap::from_csv(n, &text(n, b)?, Mode::Motor).map(|_| ())),
    );
    run(
        "envelope CSV",
        "env.csv",
        &asset("assets/powertrain/envelope.csv"),
        &|n, b| e(Envelope::from_csv(n, &text(n, b)?).map(|_| ())),
    );
    run(
        "torque JSON",
        "tq.json",
        &asset("assets/powertrain/braking_torque.json"),
        &|n, b| e(BrakingTorque::from_json(n, &text(n, b)?).map(|_| ())),
    );
    let z: Vec<String> = (0..232)
        .map(|k| if k < 4 { "1".into() } else { "0".into() })
        .collect();
    let strategy = format!("{{\"z\": [{}]}}", z.join(","));
    run("strategy JSON", "z.json", &strategy, &|n, b| {
        e(Strategy::from_json(n, &text(n, b)?).map(|_| ()))
    });
    let log: String = asset("assets/logs/example_lap.csv")
        .lines()
        .take(80)
        .collect::<Vec<_>>()
        .join("\n");
    run("log CSV", "log.csv", &log, &|n, b| {
        e(Log::parse(n, &text(n, b)?).map(|_| ()))
    });
    let coast = (0..60)
        .map(|k| format!("{},{:.3}", k as f64 * 0.5, 8.0 - 0.03 * k as f64))
        .collect::<Vec<_>>()
        .join("\n");
    let coast = format!("time_s,speed_mps\n{coast}\n");
    run("coast-down CSV", "cd.csv", &coast, &|n, b| {
        e(read_coastdown(n, &text(n, b)?).map(|_| ()))
    });
    let bench = (0..40)
        .map(|k| {
            format!(
                "{},{},{}",
                50 + 5 * k,
                if k % 2 == 0 { 20 } else { -15 },
                300 + 7 * k
            )
        })
        .collect::<Vec<_>>()
        .join("\n");
    let bench = format!("speed_rpm,torque_nm,electric_power_w\n{bench}\n");
    run("bench CSV", "bench.csv", &bench, &|n, b| {
        e(read_bench(n, &text(n, b)?).map(|_| ()))
    });
    // Readers that take a path: the bytes go through a file.
    let scenario = "schema_version = 1\nname = \"fuzz\"\ntrack = \"assen_eco\"\n[limits]\nlap_time_max_s = 342.0\n\
                    [race]\nlaps = 2\nstops_m = [1200.0]\n[drivability]\ntime_margin_s = 3.0\n[weather]\nwind_speed_mps = 2.0\n";
    let d = dir.clone();
    run("scenario TOML", "scenario.toml", scenario, &move |n, b| {
        let p = scratch(&d, n, b);
        ecolap::io::scenario_file::load(&p)
            .map(|_| ())
            .map_err(|e| e.to_string())
    });
    let gpx_points: String = (0..60)
        .map(|k| {
            let a = k as f64 / 60.0 * std::f64::consts::TAU;
            format!(
                r#"<trkpt lat="{:.7}" lon="{:.7}"><ele>13</ele></trkpt>"#,
                52.96 + 0.0009 * a.sin(),
                6.52 + 0.0015 * a.cos()
            )
        })
        .collect();
    let gpx = format!(
        "{}{gpx_points}</trkseg></trk></gpx>",
        r#"<?xml version="1.0"?><gpx version="1.1" creator="t" "#.to_string()
            + r#"xmlns="http://www.topografix.com/GPX/1/1"><trk><trkseg>"#
    );
    let d = dir.clone();
    run("GPX", "walk.gpx", &gpx, &move |n, b| {
        let p = scratch(&d, n, b);
        import(&p, "walk", &ImportOptions::default())
            .map(|_| ())
            .map_err(|e| e.to_string())
    });
    let comp = (0..=60)
        .map(|k| format!("{},{},{},{},0,0", k * 5, 12.0, 231_000 + 5 * k, 553_000))
        .collect::<Vec<_>>()
        .join("\n");
    let comp = format!("Distance from Lap Line (m),Elevation (m),UTMX,UTMY,LongX,LatY\n{comp}\n");
    let d = dir.clone();
    run("competition CSV", "comp.csv", &comp, &move |n, b| {
        let p = scratch(&d, n, b);
        import(&p, "comp", &ImportOptions::default())
            .map(|_| ())
            .map_err(|e| e.to_string())
    });
    println!("{total} cases in all");
    let _ = std::fs::remove_dir_all(&dir);
}
