//! A scenario: vehicle + powertrain + track + braking-torque function + race limits.
//! The default one (SZEmission at the Assen Eco-Marathon lap) is embedded in the
//! binary, so ecolap runs with no files around it.

use super::drivability::Drivability;
use super::error::ModelError;
use super::interp::Curve;
use super::limits::Limits;
use super::powertrain::Powertrain;
use super::race::{Race, RestLine, SegmentRule};
use super::track::Track;
use super::vehicle::Vehicle;
use super::weather::Weather;
use crate::units::kmh_to_mps;

/// Number of nodes of the braking-torque function (paper Eq. 13–15).
pub const BRAKE_NODES: usize = 13;
/// Spacing of the braking-torque nodes, km/h (0, 2.5, …, 30).
pub const BRAKE_NODE_STEP_KMH: f64 = 2.5;

/// Speeds of the braking-torque nodes, km/h.
pub fn brake_node_speeds_kmh() -> [f64; BRAKE_NODES] {
    std::array::from_fn(|i| i as f64 * BRAKE_NODE_STEP_KMH)
}

/// The regenerative braking-torque function: 13 torques (Nm, ≤ 0) at 0..30 km/h,
/// linearly interpolated in speed.
#[derive(Debug, Clone, PartialEq)]
pub struct BrakingTorque {
    curve: Curve,
}

impl BrakingTorque {
    /// Validates 13 finite, non-positive torques (Nm).
    pub fn new(torque_nm: &[f64]) -> Result<Self, ModelError> {
        if torque_nm.len() != BRAKE_NODES {
            return Err(ModelError::parameter(
                "braking torque",
                format!(
                    "expected {BRAKE_NODES} values (one per 2.5 km/h from 0 to 30 km/h), found {}",
                    torque_nm.len()
                ),
            ));
        }
        for (i, &t) in torque_nm.iter().enumerate() {
            if !t.is_finite() || t > 0.0 {
                return Err(ModelError::parameter(
                    "braking torque",
                    format!(
                        "value {} (at {} km/h) must be a finite braking torque ≤ 0 Nm, found {t}",
                        i + 1,
                        i as f64 * BRAKE_NODE_STEP_KMH
                    ),
                ));
            }
        }
        let speeds: Vec<f64> = brake_node_speeds_kmh()
            .iter()
            .map(|&v| kmh_to_mps(v))
            .collect();
        Ok(Self {
            curve: Curve::new(speeds, torque_nm.to_vec())
                .expect("nodes are increasing and values finite"),
        })
    }

    /// The torque at `speed_mps`, Nm (≤ 0).
    #[inline]
    pub fn torque_nm(&self, speed_mps: f64) -> f64 {
        self.curve.eval(speed_mps)
    }

    /// Interpolates 13 node values (Nm) at `speed_mps` without building a function:
    /// the same result as [`BrakingTorque::torque_nm`], for hot loops.
    #[inline]
    pub fn eval_nodes(values_nm: &[f64; BRAKE_NODES], speed_mps: f64) -> f64 {
        let x = (speed_mps * 3.6 / BRAKE_NODE_STEP_KMH).clamp(0.0, (BRAKE_NODES - 1) as f64);
        let i = (x as usize).min(BRAKE_NODES - 2);
        let f = x - i as f64;
        values_nm[i] + (values_nm[i + 1] - values_nm[i]) * f
    }

    /// The 13 node values, Nm.
    pub fn values_nm(&self) -> &[f64] {
        self.curve.ys()
    }
}

/// Where a scenario's powertrain maps come from.
#[derive(Debug, Clone, PartialEq)]
pub enum PowertrainOrigin {
    /// The embedded SZEmission surrogate (assets/powertrain).
    Surrogate,
    /// Measured maps from a folder (`powertrain_dir`, `--powertrain-dir`).
    Maps { dir: String },
    /// The vehicle's own `[motor]` or `[powertrain]` table.
    Vehicle,
}

/// Everything one simulation needs.
#[derive(Debug, Clone, PartialEq)]
pub struct Scenario {
    pub vehicle: Vehicle,
    pub powertrain: Powertrain,
    pub track: Track,
    pub braking_torque: BrakingTorque,
    pub limits: Limits,
    /// Laps, mandatory stops and the race-time limit (default: one lap, no stops).
    pub race: Race,
    /// The team's drivability choices for plans (time margin, minimum action).
    pub drivability: Drivability,
    /// The wind and the air (default: calm, 20 °C, 101 325 Pa).
    pub weather: Weather,
    /// Where the powertrain maps come from.
    pub powertrain_origin: PowertrainOrigin,
}

impl Scenario {
    /// Takes a vehicle whole: a vehicle with its own drive (`[motor]` or
    /// `[powertrain]`) brings its maps, one without keeps the scenario's; its
    /// derived road-load terms are worked out in the scenario's air.
    pub fn set_vehicle(&mut self, vehicle: Vehicle) -> Result<(), ModelError> {
        if let Some(pt) = vehicle.drive_powertrain() {
            self.powertrain = pt?;
            self.powertrain_origin = PowertrainOrigin::Vehicle;
        }
        self.vehicle = vehicle;
        self.refresh_road_load();
        Ok(())
    }

    /// Works the derived road-load terms out again for the vehicle's mass and the
    /// weather's air (after either changed).
    pub fn refresh_road_load(&mut self) {
        let rho = self.weather.air_density_kg_per_m3();
        self.vehicle = self.vehicle.clone().in_air(rho);
    }

    /// The car's top speed on a flat straight, m/s: where the drive envelope's
    /// force meets the road load (scanned in 0.01 m/s steps up to 60 m/s).
    pub fn top_speed_flat_mps(&self) -> f64 {
        let v = &self.vehicle;
        let mut top = 0.0;
        for i in 1..=6000 {
            let speed = 0.01 * i as f64;
            let force = self
                .powertrain
                .max_drive_torque_nm(v.wheel_speed_radps(speed))
                / v.wheel_radius_m;
            if force <= v.resistance.straight_force_n(speed) {
                break;
            }
            top = speed;
        }
        top
    }

    /// What the powertrain is, in a line.
    pub fn powertrain_description(&self) -> String {
        match (&self.powertrain_origin, &self.vehicle.drive) {
            (PowertrainOrigin::Vehicle, Some(d)) => d.describe(),
            (PowertrainOrigin::Maps { dir }, _) => format!("measured maps from {dir}"),
            _ => "the embedded SZEmission surrogate maps (assets/powertrain)".into(),
        }
    }

    /// Strategy decisions per lap, n = ⌊length / segment⌋ + 1 (paper Eq. 21–22:
    /// 232 for 2312 m).
    pub fn segments_per_lap(&self) -> usize {
        (self.track.length_m() / self.limits.segment_m).floor() as usize + 1
    }

    /// Strategy decisions of the whole race: laps × [`Scenario::segments_per_lap`].
    pub fn segment_count(&self) -> usize {
        self.race.laps * self.segments_per_lap()
    }

    /// Race distance, m.
    pub fn race_length_m(&self) -> f64 {
        self.race.laps as f64 * self.track.length_m()
    }

    /// Race-time limit, s: the race's own, else laps × the lap-time limit.
    pub fn race_time_max_s(&self) -> f64 {
        self.race
            .time_max_s
            .unwrap_or(self.race.laps as f64 * self.limits.lap_time_max_s)
    }

    /// The time a plan may take, s: the race-time limit less the drivability
    /// margin (never below zero).
    pub fn plan_time_max_s(&self) -> f64 {
        (self.race_time_max_s() - self.drivability.time_margin_s).max(0.0)
    }

    /// The scenario an optimiser plans on: the race-time limit is the plan's
    /// ([`Scenario::plan_time_max_s`]), so the rules' one penalty keeps the margin;
    /// the minimum action and pulse cap stay for the optimiser to keep.
    pub fn planning(&self) -> Scenario {
        let mut s = self.clone();
        s.race.time_max_s = Some(self.plan_time_max_s());
        s.drivability.time_margin_s = 0.0;
        s
    }

    /// The same scenario with no drivability constraint (the paper's problem), for
    /// the price of drivability.
    pub fn unconstrained(&self) -> Scenario {
        Scenario {
            drivability: Drivability::NONE,
            ..self.clone()
        }
    }

    /// Race distance where race segment `k` starts, m.
    pub fn segment_start_m(&self, k: usize) -> f64 {
        let n = self.segments_per_lap();
        (k / n) as f64 * self.track.length_m() + (k % n) as f64 * self.limits.segment_m
    }

    /// The lines where the car must come to rest, in race order: each lap's
    /// mandatory stops, then the finish of the last lap.
    pub fn rest_lines(&self) -> Vec<RestLine> {
        let n = self.segments_per_lap();
        let seg = self.limits.segment_m;
        let length = self.track.length_m();
        let mut lines = Vec::new();
        for lap in 0..self.race.laps {
            for &d in &self.race.stops_m {
                lines.push(RestLine {
                    s_m: lap as f64 * length + d,
                    segment: lap * n + ((d / seg).round() as usize).saturating_sub(1),
                    finish: false,
                });
            }
        }
        lines.push(RestLine {
            s_m: self.race_length_m(),
            segment: self.segment_count() - 1,
            finish: true,
        });
        lines
    }

    /// What each race segment allows (paper Eq. 25 at the start and before every
    /// rest line; see [`crate::model::race`]).
    pub fn segment_rules(&self) -> Vec<SegmentRule> {
        let n = self.segment_count();
        let drive = self.limits.start_drive_segments;
        let zone = self.brake_zone_segments();
        let mut rules = vec![SegmentRule::Free; n];
        for line in self.rest_lines() {
            let first = (line.segment + 1).saturating_sub(zone);
            for r in &mut rules[first..=line.segment] {
                *r = SegmentRule::BrakeZone;
            }
            if !line.finish {
                let end = (line.segment + 1 + drive).min(n);
                for r in &mut rules[line.segment + 1..end] {
                    *r = SegmentRule::Drive;
                }
            }
        }
        // The start comes last, so it wins where a very short track puts the
        // finish's braking zone over it (the paper's order of Eq. 25).
        for r in rules.iter_mut().take(drive) {
            *r = SegmentRule::Drive;
        }
        rules
    }

    /// Segments in the braking zone before each rest line (paper: 7, z_226..z_232).
    pub fn brake_zone_segments(&self) -> usize {
        (self.limits.brake_zone_m / self.limits.segment_m).round() as usize
    }

    /// Index of the first segment of the final braking zone (paper: z_226, index 225).
    pub fn brake_zone_first_segment(&self) -> usize {
        self.segment_count()
            .saturating_sub(self.brake_zone_segments())
    }

    /// Where the final braking zone starts, race distance, m.
    pub fn brake_zone_start_m(&self) -> f64 {
        self.segment_start_m(self.brake_zone_first_segment())
    }

    /// Checks the race rules against the track and limits.
    pub fn validate_race(&self, source: &str) -> Result<(), ModelError> {
        self.race
            .validate(self.track.length_m(), self.track.closed, &self.limits)
            .map_err(|e| ModelError::invalid(source, format!("race.{}", e.field), e.message))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_unconstrained_scenario_differs_only_in_its_drivability() {
        let s = Scenario::default_embedded();
        assert!(s.drivability.constrains(s.limits.segment_m));
        let u = s.unconstrained();
        assert_eq!(u.drivability, Drivability::NONE);
        assert!(!u.drivability.constrains(s.limits.segment_m));
        let back = Scenario {
            drivability: s.drivability,
            ..u
        };
        assert_eq!(back, s);
    }

    #[test]
    fn embedded_default_loads() {
        let s = Scenario::default_embedded();
        assert_eq!(s.vehicle.mass_kg, 164.5);
        assert_eq!(s.braking_torque.values_nm().len(), BRAKE_NODES);
        assert_eq!(s.track.name, "assen_eco");
    }

    #[test]
    fn torque_list_is_validated() {
        assert!(BrakingTorque::new(&[-1.0; 12]).is_err());
        let mut t = [-5.0; 13];
        t[3] = 1.0;
        assert!(BrakingTorque::new(&t).is_err());
        t[3] = f64::NAN;
        assert!(BrakingTorque::new(&t).is_err());
        let ok = BrakingTorque::new(&[-10.0; 13]).unwrap();
        assert_eq!(ok.torque_nm(kmh_to_mps(17.3)), -10.0);
    }
}
