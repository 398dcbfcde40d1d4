//! Time traces of a run: one sample per integration step, for plots and CSV.

use serde::Serialize;

use crate::model::Mode;

/// One sample of a run.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct TracePoint {
    pub t_s: f64,
    pub s_m: f64,
    pub speed_mps: f64,
    /// Wheel torque, Nm (signed: negative = braking).
    pub torque_nm: f64,
    /// Wheel speed, rpm.
    pub wheel_speed_rpm: f64,
    /// Mechanical power at the wheel, W (signed).
    pub mech_power_w: f64,
    /// Battery power, W: positive drawn, negative recovered.
    pub electric_power_w: f64,
    /// Powertrain loss, W.
    pub loss_w: f64,
    /// Net electric energy drawn so far, J (drive minus recovered).
    pub energy_j: f64,
    /// Work done by the friction (hydraulic) brake so far, J.
    pub friction_brake_j: f64,
    /// Powertrain losses so far while motoring and while generating, J.
    pub motor_loss_j: f64,
    pub generator_loss_j: f64,
    pub mode: Mode,
}

/// Writes a trace as CSV.
pub fn write_csv<W: std::io::Write>(trace: &[TracePoint], out: W) -> csv::Result<()> {
    let mut w = csv::Writer::from_writer(out);
    for p in trace {
        w.serialize(p)?;
    }
    w.flush()?;
    Ok(())
}
