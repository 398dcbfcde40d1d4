//! A lap plan as a driver says it: "drive off to 24 km/h", "pulse 24–28 km/h from
//! 430 to 1940 m", "coast from 1940 m", "brake at 2290 m at 16 km/h", "stop at the
//! 1200 m line". The plan's action runs ([`super::drivable::runs`]) are grouped:
//! the drive-off zone is one instruction; drive runs separated by coasts shorter
//! than [`LONG_COAST_M`] are one pulse stretch (a single drive run is a plain
//! "drive"); a longer coast is its own; the braking zone's first brake is one; and
//! every mandatory stop is one. Speeds are read off the lap's trace.

use serde::Serialize;

use super::drivable::runs;
use super::trace::TracePoint;
use crate::model::{Action, SegmentRule};
use crate::units::mps_to_kmh;

/// A coast at least this long is an instruction of its own, m; shorter ones are the
/// glides of a pulse stretch.
pub const LONG_COAST_M: f64 = 200.0;

/// What the driver does.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Kind {
    /// Drive from rest (the drive-off after the start or a stop).
    DriveOff,
    /// Drive and coast between two speeds.
    Pulse,
    /// One drive.
    Drive,
    /// Coast.
    Coast,
    /// Brake (the regenerative brake of the braking zone).
    Brake,
    /// Come to rest before a stop line.
    Stop,
}

/// One instruction over a stretch of the lap.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Instruction {
    pub kind: Kind,
    /// Lap distance where it starts and ends, m.
    pub from_m: f64,
    pub to_m: f64,
    /// Speed when it starts and when it ends, km/h.
    pub from_kmh: f64,
    pub to_kmh: f64,
    /// For a pulse stretch: the speed each drive starts from (lowest) and ends at
    /// (highest), km/h, and the number of drives.
    pub low_kmh: f64,
    pub high_kmh: f64,
    pub drives: usize,
}

impl Instruction {
    /// The instruction in a driver's words.
    pub fn text(&self) -> String {
        match self.kind {
            Kind::DriveOff => format!("drive off to {:.0} km/h", self.to_kmh),
            Kind::Pulse => format!(
                "pulse {:.0}–{:.0} km/h from {:.0} to {:.0} m ({} pulses)",
                self.low_kmh, self.high_kmh, self.from_m, self.to_m, self.drives
            ),
            Kind::Drive => format!(
                "drive to {:.0} km/h from {:.0} to {:.0} m",
                self.to_kmh, self.from_m, self.to_m
            ),
            Kind::Coast => format!("coast from {:.0} m", self.from_m),
            Kind::Brake => format!("brake at {:.0} m at {:.0} km/h", self.from_m, self.from_kmh),
            Kind::Stop => format!("stop at the {:.0} m line", self.to_m),
        }
    }
}

/// The speed at lap distance `s_m` on `trace`, km/h (the last sample at or before it).
fn speed_kmh(trace: &[TracePoint], s_m: f64) -> f64 {
    let i = trace.partition_point(|p| p.s_m <= s_m + 1e-9);
    mps_to_kmh(trace[i.saturating_sub(1).min(trace.len().saturating_sub(1))].speed_mps)
}

/// The instructions of one lap: `z` and `rules` of the lap's segments, its trace
/// (distances from the lap line), the stop lines within the lap (m).
pub fn instructions(
    z: &[Action],
    rules: &[SegmentRule],
    trace: &[TracePoint],
    segment_m: f64,
    stops_m: &[f64],
) -> Vec<Instruction> {
    if trace.is_empty() {
        return Vec::new();
    }
    let end_m = trace.last().map_or(0.0, |p| p.s_m);
    let v = |s: f64| speed_kmh(trace, s);
    let one = |kind, from_m: f64, to_m: f64| Instruction {
        kind,
        from_m,
        to_m,
        from_kmh: v(from_m),
        to_kmh: v(to_m),
        low_kmh: v(from_m),
        high_kmh: v(to_m),
        drives: usize::from(matches!(kind, Kind::DriveOff | Kind::Drive | Kind::Pulse)),
    };
    let mut out: Vec<Instruction> = Vec::new();
    let all = runs(rules, z);
    let mut i = 0;
    while i < all.len() {
        let r = all[i];
        let from_m = r.first_segment as f64 * segment_m;
        if from_m > end_m {
            break; // the car is at rest
        }
        let to_m = ((r.last_segment + 1) as f64 * segment_m).min(end_m);
        let zone_drive = rules[r.first_segment] == SegmentRule::Drive;
        match r.action {
            Action::Drive if zone_drive => out.push(one(Kind::DriveOff, from_m, to_m)),
            Action::Brake => out.push(one(Kind::Brake, from_m, to_m)),
            Action::Coast => {
                // A coast inside a braking zone continues the coast before it.
                let continues = out.last().is_some_and(|l| l.kind == Kind::Coast);
                if continues {
                    if let Some(l) = out.last_mut() {
                        l.to_m = to_m;
                        l.to_kmh = v(to_m);
                    }
                } else if to_m - from_m >= LONG_COAST_M || !next_is_drive(&all, i, rules) {
                    out.push(one(Kind::Coast, from_m, to_m));
                } else {
                    // A short glide between drives belongs to the pulse stretch
                    // before it, if there is one; else it is a coast of its own.
                    match out.last_mut() {
                        Some(l) if matches!(l.kind, Kind::Pulse | Kind::Drive) => {
                            l.to_m = to_m;
                        }
                        _ => out.push(one(Kind::Coast, from_m, to_m)),
                    }
                }
            }
            Action::Drive => {
                let start_kmh = v(from_m);
                let end_kmh = v(to_m);
                // Joins the pulse stretch before it when only a short glide lies between.
                let joins = out.last().is_some_and(|l| {
                    matches!(l.kind, Kind::Pulse | Kind::Drive) && (l.to_m - from_m).abs() < 1e-6
                });
                match out.last_mut() {
                    Some(l) if joins => {
                        l.kind = Kind::Pulse;
                        l.to_m = to_m;
                        l.to_kmh = end_kmh;
                        l.low_kmh = l.low_kmh.min(start_kmh);
                        l.high_kmh = l.high_kmh.max(end_kmh);
                        l.drives += 1;
                    }
                    _ => out.push(one(Kind::Drive, from_m, to_m)),
                }
            }
        }
        i += 1;
    }
    for &d in stops_m {
        let at = out.partition_point(|c| c.from_m < d);
        out.insert(
            at,
            Instruction {
                kind: Kind::Stop,
                from_m: d,
                to_m: d,
                from_kmh: 0.0,
                to_kmh: 0.0,
                low_kmh: 0.0,
                high_kmh: 0.0,
                drives: 0,
            },
        );
    }
    out
}

/// Whether the run after run `i` is a free drive (so run `i` is a glide between drives).
fn next_is_drive(all: &[super::drivable::Run], i: usize, rules: &[SegmentRule]) -> bool {
    all.get(i + 1)
        .is_some_and(|n| n.action == Action::Drive && rules[n.first_segment] == SegmentRule::Free)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::Mode;

    fn trace(length_m: f64) -> Vec<TracePoint> {
        (0..=length_m as usize)
            .map(|s| TracePoint {
                t_s: s as f64,
                s_m: s as f64,
                speed_mps: 6.0 + (s % 50) as f64 / 50.0,
                torque_nm: 0.0,
                wheel_speed_rpm: 0.0,
                mech_power_w: 0.0,
                electric_power_w: 0.0,
                loss_w: 0.0,
                energy_j: 0.0,
                friction_brake_j: 0.0,
                motor_loss_j: 0.0,
                generator_loss_j: 0.0,
                mode: Mode::Motor,
            })
            .collect()
    }

    #[test]
    fn pulses_are_grouped_and_a_long_coast_stands_alone() {
        use SegmentRule::*;
        // drive-off 2, pulses (3 drive / 3 coast) × 3, a 25-segment coast, zone 3.
        let mut rules = vec![Drive, Drive];
        let mut z = vec![Action::Drive; 2];
        for _ in 0..3 {
            rules.extend([Free; 6]);
            z.extend([Action::Coast; 3]);
            z.extend([Action::Drive; 3]);
        }
        rules.extend([Free; 25]);
        z.extend([Action::Coast; 25]);
        rules.extend([BrakeZone; 3]);
        z.extend([Action::Coast, Action::Brake, Action::Brake]);
        let tr = trace(z.len() as f64 * 10.0);
        let ins = instructions(&z, &rules, &tr, 10.0, &[]);
        let kinds: Vec<Kind> = ins.iter().map(|i| i.kind).collect();
        assert_eq!(
            kinds,
            [
                Kind::DriveOff,
                Kind::Coast,
                Kind::Pulse,
                Kind::Coast,
                Kind::Brake
            ],
            "{ins:#?}"
        );
        let pulse = ins[2];
        assert_eq!(pulse.drives, 3);
        assert_eq!((pulse.from_m, pulse.to_m), (50.0, 200.0));
        // The long coast runs into the braking zone's coast.
        assert_eq!((ins[3].from_m, ins[3].to_m), (200.0, 460.0));
        assert_eq!(
            ins[4].text(),
            format!("brake at 460 m at {:.0} km/h", ins[4].from_kmh)
        );

        // Stop lines go in distance order: each where the lap reaches it, before
        // what starts on the line (the coast from 200 m).
        let stops = instructions(&z, &rules, &tr, 10.0, &[200.0, 300.0]);
        let kinds: Vec<Kind> = stops.iter().map(|i| i.kind).collect();
        assert_eq!(
            kinds,
            [
                Kind::DriveOff,
                Kind::Coast,
                Kind::Pulse,
                Kind::Stop,
                Kind::Coast,
                Kind::Stop,
                Kind::Brake
            ],
            "{stops:#?}"
        );
        assert_eq!((stops[3].from_m, stops[5].from_m), (200.0, 300.0));
    }
}
