//! Generates the surrogate powertrain maps in assets/powertrain/ (the SZEVAL2 bench
//! measurement is not public). See assets/powertrain/README.md for the model, the
//! assumptions and the calibration against the paper's Table 2.
//!
//! Loss at the wheel, the same law for both modes (W, with ω the wheel speed in
//! rad/s and M the torque magnitude in Nm):
//!   P_loss = P_standby + k_sw·M + k_cu·M² + k_fe1·ω + k_fe2·ω²
//! (controller standby; switching ∝ current ∝ torque; copper ∝ current²; iron,
//! bearing and belt losses growing with speed).
//!
//! Run: `cargo run --release --no-default-features --example gen_powertrain`

use std::fmt::Write as _;

/// The surrogate's parameters (the calibrated values; see the README).
pub struct Params {
    pub standby_w: f64,
    pub switching_w_per_nm: f64,
    pub copper_w_per_nm2: f64,
    pub iron_w_per_radps: f64,
    pub iron_w_per_radps2: f64,
    /// Generator envelope: constant-power limit, W.
    pub brake_power_limit_w: f64,
    /// Generator envelope: torque limit at low speed, Nm.
    pub brake_torque_limit_nm: f64,
}

pub const PARAMS: Params = Params {
    standby_w: 10.0,
    switching_w_per_nm: 0.32,
    copper_w_per_nm2: 0.092,
    iron_w_per_radps: 0.0,
    iron_w_per_radps2: 0.008,
    brake_power_limit_w: 562.5,
    brake_torque_limit_nm: 45.0,
};

/// Drive envelope: 40 Nm (Table 1) up to the fade start, falling to zero just above
/// 302 rpm so that the top speed on the flat is 30 km/h.
const DRIVE_TORQUE_NM: f64 = 40.0;
const DRIVE_FADE_START_RPM: f64 = 280.0;
const DRIVE_FADE_END_RPM: f64 = 304.0;

fn loss_w(p: &Params, omega: f64, torque_abs_nm: f64) -> f64 {
    p.standby_w
        + p.switching_w_per_nm * torque_abs_nm
        + p.copper_w_per_nm2 * torque_abs_nm * torque_abs_nm
        + p.iron_w_per_radps * omega
        + p.iron_w_per_radps2 * omega * omega
}

fn map_csv(p: &Params, generator: bool) -> String {
    let mut out = String::new();
    let mode = if generator {
        "generator (braking, torque ≤ 0)"
    } else {
        "motor (driving, torque ≥ 0)"
    };
    writeln!(out, "# ecolap powertrain map, {mode}; surrogate from examples/gen_powertrain.rs (assets/powertrain/README.md)").unwrap();
    writeln!(
        out,
        "# wheel-side speed and torque; efficiency empty where undefined (no \
        power flow, or losses exceed braking power)"
    )
    .unwrap();
    writeln!(out, "speed_rpm,torque_nm,power_loss_w,efficiency").unwrap();
    for i in 0..=33 {
        let rpm = i as f64 * 10.0;
        let omega = rpm * std::f64::consts::PI / 30.0;
        for j in 0..=18 {
            let m = j as f64 * 2.5;
            let loss = loss_w(p, omega, m);
            let mech = m * omega;
            let eff = if generator {
                (mech - loss) / mech
            } else {
                mech / (mech + loss)
            };
            let eff = if mech > 0.0 && eff > 0.0 {
                format!("{eff:.5}")
            } else {
                String::new()
            };
            let torque = if generator && m > 0.0 { -m } else { m };
            writeln!(out, "{rpm:.1},{torque:.2},{loss:.4},{eff}").unwrap();
        }
    }
    out
}

fn envelope_csv(p: &Params) -> String {
    let mut out = String::new();
    writeln!(out, "# ecolap torque envelope at the wheel; drive from Table 1 (40 Nm, 302 rpm), braking assumed (README)").unwrap();
    writeln!(out, "speed_rpm,max_drive_torque_nm,max_brake_torque_nm").unwrap();
    for i in 0..=66 {
        let rpm = i as f64 * 5.0;
        let omega = rpm * std::f64::consts::PI / 30.0;
        let drive = if rpm <= DRIVE_FADE_START_RPM {
            DRIVE_TORQUE_NM
        } else {
            (DRIVE_TORQUE_NM * (DRIVE_FADE_END_RPM - rpm)
                / (DRIVE_FADE_END_RPM - DRIVE_FADE_START_RPM))
                .max(0.0)
        };
        let brake = if omega > 0.0 {
            (p.brake_power_limit_w / omega).min(p.brake_torque_limit_nm)
        } else {
            p.brake_torque_limit_nm
        };
        writeln!(out, "{rpm:.1},{drive:.4},{:.4}", -brake).unwrap();
    }
    out
}

fn write(path: &str, text: &str) -> std::io::Result<()> {
    let tmp = format!("{path}.tmp");
    std::fs::write(&tmp, text)?;
    std::fs::rename(&tmp, path)
}

fn main() -> std::io::Result<()> {
    write("assets/powertrain/motor_map.csv", &map_csv(&PARAMS, false))?;
    write(
        "assets/powertrain/generator_map.csv",
        &map_csv(&PARAMS, true),
    )?;
    write("assets/powertrain/envelope.csv", &envelope_csv(&PARAMS))?;
    println!("wrote assets/powertrain/{{motor_map,generator_map,envelope}}.csv");
    Ok(())
}
