//! Every command the README and the docs show runs as written: each indented
//! `ecolap …` or `cargo run --release -- …` line is run through the binary, in
//! document order, in a scratch folder (the files a command assumes the user has,
//! a plan or a GPX walk, are made first, as a user would), and must succeed
//! without a panic and write the files it names. Long optimisations run a short
//! variant (fewer generations or runs), listed below; a command synopsis (with
//! `[…]`, `|` or `…`) is syntax, not a command, and is skipped, as is
//! `cargo run --release` alone, which opens the app (tests/app.rs drives it).
#![cfg(feature = "gui")]

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;

/// The documents whose commands are run.
const DOCUMENTS: [&str; 3] = ["README.md", "docs/cli.md", "docs/robustness.md"];

/// Short variants: a command containing the first text gets the second appended.
const SHORTER: [(&str, &str); 5] = [
    ("optimize strategy --compare", " --generations 4"),
    ("optimize strategy --laps 7", " --generations 3"),
    ("--on-time-probability", " --risk-runs 300"),
    (
        "robustness --expected",
        " --search-runs 100 --search-rounds 3 --runs 1000",
    ),
    ("sensitivity", " --attempts 1"),
];

fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// The document's commands: indented lines of `ecolap …` or `cargo run
/// --release -- …`, their comments cut, as arguments to the binary.
fn commands(text: &str) -> Vec<(String, Vec<String>)> {
    let mut out = Vec::new();
    for line in text.lines() {
        if !line.starts_with("    ") {
            continue;
        }
        let line = line.trim();
        let command = line.split(" # ").next().unwrap_or(line).trim();
        let args = if let Some(rest) = command.strip_prefix("cargo run --release -- ") {
            rest
        } else if let Some(rest) = command.strip_prefix("ecolap ") {
            rest
        } else {
            // Not an ecolap command: `cargo run --release` alone opens the app
            // (tests/app.rs drives it), `$EDITOR` is the user's, the rest is file
            // contents.
            continue;
        };
        // A synopsis, not a command.
        if ["[", "|", "…"].iter().any(|c| args.contains(c)) {
            continue;
        }
        let mut args = args.to_string();
        for (when, extra) in SHORTER {
            if args.contains(when) {
                args.push_str(extra);
            }
        }
        out.push((
            command.to_string(),
            args.split_whitespace().map(str::to_string).collect(),
        ));
    }
    out
}

/// A GPX walk of a 200 m-radius circle near Assen (1257 m), as a phone logs it.
fn walk_gpx(path: &Path) {
    let mut gpx = String::from(
        "<?xml version=\"1.0\"?>\n<gpx version=\"1.1\" creator=\"test\"><trk><trkseg>\n",
    );
    let (lat0, lon0) = (52.96_f64, 6.52_f64);
    for k in 0..=250 {
        let a = std::f64::consts::TAU * k as f64 / 250.0;
        let (dn, de) = (200.0 * a.sin(), 200.0 * a.cos());
        let lat = lat0 + dn / 111_320.0;
        let lon = lon0 + de / (111_320.0 * lat0.to_radians().cos());
        gpx.push_str(&format!(
            "<trkpt lat=\"{lat:.7}\" lon=\"{lon:.7}\"><ele>{:.2}</ele></trkpt>\n",
            12.0 + 0.5 * a.sin()
        ));
    }
    gpx.push_str("</trkseg></trk></gpx>\n");
    std::fs::write(path, gpx).unwrap();
}

/// The files the documents assume a user has, made in `dir`.
fn prepare(dir: &Path, readme: &str) {
    let bin = env!("CARGO_BIN_EXE_ecolap");
    let run = |args: &[&str]| {
        let out = Command::new(bin)
            .args(args)
            .current_dir(dir)
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{args:?}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
    };
    run(&[
        "optimize",
        "strategy",
        "--method",
        "dp",
        "--save",
        "plan.json",
    ]);
    run(&[
        "optimize",
        "strategy",
        "--method",
        "dp",
        "--laps",
        "7",
        "--stops-m",
        "1200",
        "--save",
        "race.json",
    ]);
    walk_gpx(&dir.join("walk.gpx"));
    // The README's own scenario for the team's car and circuit, as it shows it.
    let start = readme
        .find("then a scenario, `team/home.toml`:")
        .expect("the README's scenario");
    let toml: Vec<&str> = readme[start..]
        .lines()
        .skip(2)
        .take_while(|l| l.starts_with("    "))
        .map(|l| &l[4..])
        .collect();
    std::fs::create_dir_all(dir.join("team")).unwrap();
    std::fs::write(dir.join("team/home.toml"), toml.join("\n") + "\n").unwrap();
    // The logs the documents read, where they say they are.
    std::fs::create_dir_all(dir.join("assets/logs")).unwrap();
    for f in ["example_lap.csv", "example_lap_gps.csv", "example_race.csv"] {
        std::fs::copy(
            repo().join("assets/logs").join(f),
            dir.join("assets/logs").join(f),
        )
        .unwrap();
    }
}

/// The files a command says it writes (`--out`, `--plot`, `--save`).
fn outputs(args: &[String]) -> Vec<String> {
    args.windows(2)
        .filter(|w| ["--out", "--plot", "--save"].contains(&w[0].as_str()))
        .map(|w| w[1].clone())
        .collect()
}

#[test]
#[ignore = "slow tier: .ci/run runs it with --ignored"]
fn every_command_in_the_readme_and_the_docs_runs_as_written() {
    let readme = std::fs::read_to_string(repo().join("README.md")).unwrap();
    let mut ran = 0;
    let dir = common::tmp_dir("docs-commands");
    prepare(&dir, &readme);
    for doc in DOCUMENTS {
        let text = std::fs::read_to_string(repo().join(doc)).unwrap();
        for (line, args) in commands(&text) {
            let out = Command::new(env!("CARGO_BIN_EXE_ecolap"))
                .args(&args)
                .current_dir(&dir)
                .env("XDG_RUNTIME_DIR", std::env::temp_dir())
                .output()
                .unwrap();
            let err = String::from_utf8_lossy(&out.stderr);
            assert!(out.status.success(), "{doc}: `{line}` failed: {err}");
            assert!(!err.contains("panicked"), "{doc}: `{line}` panicked: {err}");
            for f in outputs(&args) {
                assert!(dir.join(&f).exists(), "{doc}: `{line}` did not write {f}");
            }
            ran += 1;
        }
    }
    assert!(ran >= 30, "the documents' commands were found: {ran}");
}

#[test]
fn a_synopsis_and_a_comment_are_not_commands() {
    let text = "    ecolap robustness [--runs N]\n    ecolap optimize braking   # 4151.5 J\n    cargo run --release\nnot indented: ecolap x\n";
    let found = commands(text);
    assert_eq!(found.len(), 1);
    assert_eq!(found[0].1, ["optimize", "braking"]);
}
