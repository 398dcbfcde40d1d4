//! `ecolap vehicle new|check`: a commented template to start from, and the car as
//! ecolap resolves it (road load, envelope, efficiencies), with every problem of a
//! file named at once.

use anyhow::Context;
use serde::Serialize;

use super::args::{VehicleCheckArgs, VehicleClass, VehicleNewArgs};
use super::{print_json, write_atomic};
use ecolap::model::{Mode, Powertrain, Scenario, Vehicle};
use ecolap::units::{kmh_to_mps, mps_to_kmh};

/// The templates `vehicle new` writes.
pub const PROTOTYPE_TEMPLATE: &str = include_str!("../../assets/vehicles/template_prototype.toml");
pub const URBAN_CONCEPT_TEMPLATE: &str =
    include_str!("../../assets/vehicles/template_urban_concept.toml");

pub fn new(args: VehicleNewArgs) -> anyhow::Result<()> {
    let text = match args.class {
        VehicleClass::Prototype => PROTOTYPE_TEMPLATE,
        VehicleClass::UrbanConcept => URBAN_CONCEPT_TEMPLATE,
    };
    if args.out.exists() && !args.force {
        anyhow::bail!(
            "--out: {} exists; give --force to replace it",
            args.out.display()
        );
    }
    if let Some(dir) = args.out.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir)
            .with_context(|| format!("--out: cannot create folder {}", dir.display()))?;
    }
    write_atomic(&args.out, text.as_bytes())?;
    println!(
        "wrote {} (a {} template); edit it, then `ecolap vehicle check {}`",
        args.out.display(),
        match args.class {
            VehicleClass::Prototype => "Prototype",
            VehicleClass::UrbanConcept => "Urban Concept",
        },
        args.out.display()
    );
    Ok(())
}

/// The drive envelope at one speed.
#[derive(Serialize)]
struct EnvelopePoint {
    speed_kmh: f64,
    max_drive_torque_nm: f64,
    max_drive_force_n: f64,
    max_brake_torque_nm: f64,
    road_load_n: f64,
}

/// What `vehicle check` reports.
#[derive(Serialize)]
struct Check {
    file: String,
    name: String,
    mass_kg: f64,
    wheel_radius_m: f64,
    a_n: f64,
    a_source: String,
    b_n_per_mps: f64,
    c_n_per_mps2: f64,
    c_source: String,
    air_density_kg_per_m3: f64,
    cornering_stiffness_n_per_rad: f64,
    resistance_ratio: f64,
    powertrain: String,
    envelope: Vec<EnvelopePoint>,
    peak_drive_efficiency: f64,
    peak_regen_efficiency: f64,
    top_speed_flat_kmh: f64,
}

pub fn check(args: VehicleCheckArgs) -> anyhow::Result<()> {
    let name = args.file.display().to_string();
    let text =
        std::fs::read_to_string(&args.file).with_context(|| format!("{name}: cannot read file"))?;
    let vehicle = Vehicle::from_toml(&name, &text)?;
    let mut s = Scenario::default_embedded();
    s.set_vehicle(vehicle)?;
    let c = report(&name, &s);
    if args.output.json {
        return print_json(&c);
    }
    println!("{}: {} — every field is valid", c.file, c.name);
    println!(
        "  mass {:.1} kg, wheel radius {:.3} m",
        c.mass_kg, c.wheel_radius_m
    );
    println!(
        "  road load F = A + B·v + C·v²: A = {:.3} N ({}), B = {:.4} N/(m/s), C = {:.5} N/(m/s)² ({}), ratio {}",
        c.a_n, c.a_source, c.b_n_per_mps, c.c_n_per_mps2, c.c_source, c.resistance_ratio
    );
    println!("  powertrain: {}", c.powertrain);
    println!("  speed km/h   drive Nm   drive N   regen Nm   road load N");
    for p in &c.envelope {
        println!(
            "  {:>10.0} {:>10.2} {:>9.1} {:>10.2} {:>13.2}",
            p.speed_kmh,
            p.max_drive_torque_nm,
            p.max_drive_force_n,
            p.max_brake_torque_nm,
            p.road_load_n
        );
    }
    println!(
        "  peak efficiency: driving {:.1} %, regenerating {:.1} %; top speed on the flat {:.1} km/h",
        100.0 * c.peak_drive_efficiency,
        100.0 * c.peak_regen_efficiency,
        c.top_speed_flat_kmh
    );
    Ok(())
}

fn report(file: &str, s: &Scenario) -> Check {
    let v = &s.vehicle;
    let r = &v.resistance;
    let a_source = match r.rolling_coefficient {
        Some(crr) => format!("Crr {crr} × m·g"),
        None => "measured".into(),
    };
    let c_source = match r.drag {
        Some(d) => format!(
            "½·ρ·Cd·A with Cd·A {:.4} m², ρ {:.4} kg/m³",
            d.area_m2(),
            r.air_density_kg_per_m3
        ),
        None => "measured".into(),
    };
    let pt = &s.powertrain;
    let envelope = [5.0, 10.0, 20.0, 30.0, 40.0]
        .iter()
        .map(|&kmh| {
            let w = v.wheel_speed_radps(kmh_to_mps(kmh));
            let drive = pt.max_drive_torque_nm(w);
            EnvelopePoint {
                speed_kmh: kmh,
                max_drive_torque_nm: drive,
                max_drive_force_n: drive / v.wheel_radius_m,
                max_brake_torque_nm: pt.max_brake_torque_nm(w),
                road_load_n: r.straight_force_n(kmh_to_mps(kmh)),
            }
        })
        .collect();
    let (drive_eta, regen_eta) = peak_efficiencies(pt);
    Check {
        file: file.to_string(),
        name: v.name.clone(),
        mass_kg: v.mass_kg,
        wheel_radius_m: v.wheel_radius_m,
        a_n: r.a_n,
        a_source,
        b_n_per_mps: r.b_n_per_mps,
        c_n_per_mps2: r.c_n_per_mps2,
        c_source,
        air_density_kg_per_m3: r.air_density_kg_per_m3,
        cornering_stiffness_n_per_rad: r.cornering_stiffness_n_per_rad,
        resistance_ratio: r.ratio,
        powertrain: s.powertrain_description(),
        envelope,
        peak_drive_efficiency: drive_eta,
        peak_regen_efficiency: regen_eta,
        top_speed_flat_kmh: mps_to_kmh(s.top_speed_flat_mps()),
    }
}

/// The best efficiency on the map's nodes inside the envelope: driving
/// M·ω / P_el, regenerating −P_el / (M·ω).
pub fn peak_efficiencies(pt: &Powertrain) -> (f64, f64) {
    let grid = pt.motor.grid();
    let (mut drive, mut regen) = (0.0_f64, 0.0_f64);
    for &w in grid.x_axis().nodes().iter().filter(|&&w| w > 0.0) {
        for &m in grid.y_axis().nodes().iter().filter(|&&m| m > 0.0) {
            if m <= pt.max_drive_torque_nm(w) + 1e-9 {
                let op = pt.point(Mode::Motor, w, m);
                drive = drive.max(op.mech_power_w / op.electric_power_w);
            }
            if m <= pt.max_brake_torque_nm(w) + 1e-9 {
                let op = pt.point(Mode::Generator, w, -m);
                regen = regen.max(-op.electric_power_w / -op.mech_power_w);
            }
        }
    }
    (drive, regen)
}
