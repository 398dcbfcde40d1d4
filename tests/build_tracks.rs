//! The built-in tracks are reproducible: building from the committed centreline in
//! tracks/source/ gives tracks/assen_gp.csv and tracks/assen_eco.csv byte for byte.

// The example's `main` (and anything only it uses) is dead code here.
#[allow(dead_code)]
#[path = "../examples/build_tracks.rs"]
mod build_tracks;

use build_tracks::{SOURCE_CENTERLINE, TRACKS_DIR, crate_path};

/// `None` when the texts are equal, otherwise where they first differ (1-based line).
fn first_difference(committed: &str, built: &str) -> Option<String> {
    if committed == built {
        return None;
    }
    // split_inclusive keeps the line endings, so CRLF or a missing final newline shows.
    let mut c = committed.split_inclusive('\n');
    let mut b = built.split_inclusive('\n');
    for line in 1.. {
        match (c.next(), b.next()) {
            (Some(x), Some(y)) if x == y => continue,
            (x, y) => {
                return Some(format!(
                    "first difference at line {line}:\n  committed: {}\n  built:     {}",
                    x.map_or("<end of file>".to_string(), |s| format!("{s:?}")),
                    y.map_or("<end of file>".to_string(), |s| format!("{s:?}")),
                ));
            }
        }
    }
    unreachable!()
}

#[test]
fn committed_tracks_are_rebuilt_byte_identically_from_tracks_source() {
    let built = build_tracks::build_tracks(&crate_path(SOURCE_CENTERLINE))
        .expect("building the tracks from tracks/source");
    let names: Vec<&str> = built.iter().map(|(f, _)| f.as_str()).collect();
    assert_eq!(names, ["assen_gp.csv", "assen_eco.csv"]);

    let mut failures = vec![];
    for (file, text) in &built {
        let path = crate_path(TRACKS_DIR).join(file);
        let committed = std::fs::read_to_string(&path)
            .unwrap_or_else(|e| panic!("reading {}: {e}", path.display()));
        if let Some(diff) = first_difference(&committed, text) {
            failures.push(format!("{TRACKS_DIR}/{file}: {diff}"));
        }
    }
    assert!(
        failures.is_empty(),
        "the committed tracks differ from what examples/build_tracks.rs builds from \
         tracks/source (rebuild with `cargo run --release --no-default-features --example \
         build_tracks` if the change is intended):\n{}",
        failures.join("\n")
    );
}

#[test]
fn first_difference_names_the_line() {
    assert_eq!(first_difference("a\nb\n", "a\nb\n"), None);
    let d = first_difference("a\nb\nc\n", "a\nB\nc\n").unwrap();
    assert!(
        d.contains("line 2") && d.contains("\"b\\n\"") && d.contains("\"B\\n\""),
        "{d}"
    );
    let d = first_difference("a\n", "a\nb\n").unwrap();
    assert!(d.contains("line 2") && d.contains("<end of file>"), "{d}");
    let d = first_difference("a\r\n", "a\n").unwrap();
    assert!(d.contains("line 1"), "{d}");
}
