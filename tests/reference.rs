//! docs/reference.md against the readers: every field the vehicle and scenario
//! readers take is documented there, and every documented field is read.

use std::collections::{BTreeMap, BTreeSet};

use ecolap::model::Scenario;
use ecolap::model::vehicle_file::{MotorFile, PowertrainFile, ResistanceFile, VehicleFile};

/// The fields the page lists, by table ("" for a file's top level), under the
/// `## {section}` heading: the backticked first cell of each table row.
fn documented(section: &str) -> BTreeMap<String, BTreeSet<String>> {
    let text = std::fs::read_to_string("docs/reference.md").unwrap();
    let start = text
        .find(&format!("## {section}"))
        .unwrap_or_else(|| panic!("no section {section}"));
    let body = &text[start + 3..];
    let body = &body[..body.find("\n## ").unwrap_or(body.len())];
    let mut out: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    let mut table = None;
    for line in body.lines() {
        if let Some(h) = line.strip_prefix("### ") {
            table = Some(if h.starts_with("Top level") {
                String::new()
            } else {
                match (h.find("`["), h.find("]`")) {
                    (Some(a), Some(b)) => h[a + 2..b].to_string(),
                    _ => "(prose)".to_string(),
                }
            });
        } else if let (Some(t), Some(cell)) = (&table, line.strip_prefix("| `")) {
            let field = &cell[..cell.find('`').unwrap()];
            out.entry(t.clone()).or_default().insert(field.to_string());
        }
    }
    out
}

/// The keys of a TOML document, by table ("" for the top level); the tables
/// themselves count as top-level keys.
fn keys(text: &str) -> BTreeMap<String, BTreeSet<String>> {
    let v: toml::Table = toml::from_str(text).unwrap();
    let mut out: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    for (k, x) in &v {
        out.entry(String::new()).or_default().insert(k.clone());
        if let toml::Value::Table(t) = x {
            for k2 in t.keys() {
                out.entry(k.clone()).or_default().insert(k2.clone());
            }
        }
    }
    out
}

/// A vehicle file with every field the reader takes (the struct literal names
/// them all, so a new field fails to compile here until it is listed).
fn every_vehicle_field() -> VehicleFile {
    let x = Some(1.0);
    VehicleFile {
        name: Some("all".into()),
        mass_kg: x,
        wheel_radius_m: x,
        gear_ratio: x,
        gear_efficiency: x,
        drag_coefficient: x,
        frontal_area_m2: x,
        nominal_voltage_v: x,
        brake_handover_speed_kmh: x,
        hydraulic_decel_mps2: x,
        drive_efficiency_scale: x,
        resistance: Some(ResistanceFile {
            a_n: x,
            rolling_coefficient: x,
            b_n_per_mps: x,
            c_n_per_mps2: x,
            drag_area_m2: x,
            drag_coefficient: x,
            frontal_area_m2: x,
            cornering_stiffness_n_per_rad: x,
            ratio: x,
        }),
        motor: Some(MotorFile {
            torque_constant_nm_per_a: x,
            terminal_resistance_ohm: x,
            no_load_current_a: x,
            supply_voltage_v: x,
            max_current_a: x,
            controller_efficiency: x,
        }),
        powertrain: Some(PowertrainFile {
            constant_efficiency: x,
            max_drive_torque_nm: x,
            max_brake_torque_nm: x,
            max_speed_kmh: x,
        }),
    }
}

#[test]
fn every_vehicle_field_is_documented_and_every_documented_one_is_read() {
    let mut read = keys(&toml::to_string(&every_vehicle_field()).unwrap());
    // The tables are headings of their own on the page.
    for t in ["resistance", "motor", "powertrain"] {
        read.get_mut("").unwrap().remove(t);
    }
    let docs = documented("The vehicle file");
    assert_eq!(
        docs.get("").unwrap(),
        read.get("").unwrap(),
        "top-level fields"
    );
    for t in ["resistance", "motor", "powertrain"] {
        assert_eq!(docs.get(t), read.get(t), "[{t}]");
    }
}

#[test]
fn every_scenario_field_is_documented_and_every_documented_one_is_read() {
    let dir = std::env::temp_dir().join(format!("ecolap-reference-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let docs = documented("The scenario file");
    // What a save writes is documented (the inline vehicle is the vehicle file's).
    let mut s = Scenario::default_embedded();
    s.race.time_max_s = Some(400.0);
    s.drivability.max_pulses_per_lap = Some(9);
    let saved = dir.join("saved.toml");
    ecolap::io::scenario_file::save(
        &saved,
        "all",
        &s,
        "assen_eco",
        Some(&vec![ecolap::model::Action::Drive; s.segment_count()]),
        Some(&ecolap::io::log_csv::ColumnMap::parse("time=1,distance_m=2").unwrap()),
    )
    .unwrap();
    let written = keys(&std::fs::read_to_string(&saved).unwrap());
    for (table, fields) in &written {
        if table == "vehicle_inline" {
            continue;
        }
        let listed = docs.get(table).cloned().unwrap_or_default();
        let tables: BTreeSet<String> = ["limits", "race", "drivability", "weather", "logger"]
            .iter()
            .map(|t| t.to_string())
            .collect();
        for f in fields {
            assert!(
                listed.contains(f) || (table.is_empty() && tables.contains(f)),
                "[{table}] {f} is written but not documented"
            );
        }
    }
    // Every documented field is known to the reader (a wrong value may be
    // refused, an unknown field is refused as unknown).
    for (table, fields) in &docs {
        for f in fields {
            let text = if table.is_empty() {
                format!("schema_version = 1\n{f} = 1\n")
            } else {
                format!("schema_version = 1\n[{table}]\n{f} = 1\n")
            };
            let p = dir.join("one.toml");
            std::fs::write(&p, text).unwrap();
            if let Err(e) = ecolap::io::scenario_file::load(&p) {
                let e = e.to_string();
                assert!(!e.contains("unknown field"), "[{table}] {f}: {e}");
            }
        }
    }
}
