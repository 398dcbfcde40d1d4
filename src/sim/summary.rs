//! What a lap (or race) run comes to: how it ended, the stops it made, and its
//! summary ([`LapSummary`]). The stepper fills them in; the lap run, the rules
//! and every report read them.

use serde::Serialize;

/// How the run ended.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(rename_all = "snake_case", tag = "kind")]
pub enum LapEnd {
    /// Reached the finish line.
    Finished,
    /// Brought to a stop in the braking zone (hydraulic brake below the hand-over speed).
    Stopped,
    /// Speed fell to zero outside the braking zone (e.g. coasting up a climb).
    Stalled { s_m: f64 },
}

/// What happened at a mandatory stop line.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(rename_all = "snake_case", tag = "kind")]
pub enum StopOutcome {
    /// The car came to rest at race distance `at_m`.
    Made { at_m: f64 },
    /// The car crossed the line at `speed_mps` without stopping.
    Missed { speed_mps: f64 },
}

/// One mandatory stop of the race (index in race order, from 0) and its outcome.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct StopRecord {
    pub index: usize,
    pub outcome: StopOutcome,
}

/// What a lap run produced.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LapSummary {
    /// Net electric energy (Eq. 18): drive − recovered, J.
    pub energy_j: f64,
    /// Electric energy drawn while driving, J.
    pub drive_energy_j: f64,
    /// Electric energy returned while braking, J.
    pub recovered_energy_j: f64,
    pub lap_time_s: f64,
    pub distance_m: f64,
    pub final_speed_mps: f64,
    /// Where braking (z = −1) first acts, m; None if never.
    pub brake_start_m: Option<f64>,
    /// Speed there, m/s.
    pub brake_start_speed_mps: Option<f64>,
    pub end: LapEnd,
    /// Mandatory stops where the car came to rest (wherever it stopped).
    pub stops_made: u32,
    /// Mandatory stop lines the car crossed without stopping.
    pub stops_missed: u32,
    /// Sum over the stops made of the distance outside the stop box, m.
    pub stop_position_error_m: f64,
    /// Sum over the missed stops of the speed at the line, km/h.
    pub stop_missed_speed_kmh: f64,
    /// Each mandatory stop reached, in race order: made (where) or missed (how fast).
    pub stops: Vec<StopRecord>,
    /// Work terms for the energy balance, J.
    pub traction_work_j: f64,
    pub resistance_work_j: f64,
    pub hydraulic_work_j: f64,
    pub potential_energy_change_j: f64,
}

impl LapSummary {
    /// How far the run's mechanical energy balance is from closing, J: the
    /// traction's work less the road load's, the friction brake's and the climb's,
    /// against the kinetic energy at the end (from rest). The integrator keeps it
    /// to rounding; `simulate_lap` asserts it in debug builds.
    pub fn energy_balance_residual_j(&self, mass_kg: f64) -> f64 {
        let kinetic_j = 0.5 * mass_kg * self.final_speed_mps * self.final_speed_mps;
        self.traction_work_j
            - self.resistance_work_j
            - self.hydraulic_work_j
            - self.potential_energy_change_j
            - kinetic_j
    }
}

/// The residual [`LapSummary::energy_balance_residual_j`] may have, J, for a run
/// whose traction did `work_j`.
pub fn energy_balance_tolerance_j(work_j: f64) -> f64 {
    1.0 + 1e-6 * work_j.abs()
}
