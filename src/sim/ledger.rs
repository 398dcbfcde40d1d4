//! Where the energy goes: a run's electric energy split into what it was spent
//! on, from its trace (one point per integration step) and the track.
//!
//! The drive energy drawn from the battery goes into the road load (aerodynamic
//! drag C·v², rolling resistance A + B·v, cornering drag), the net climb, the
//! motor's losses, the friction brake, the kinetic energy the car still has at the
//! line, and into the generator, which loses part of it and returns the rest
//! (recovered). So the eight loss terms sum to the net lap energy, and with the
//! recovered energy to the drive energy. Each term is computed on its own:
//!
//! - road load: each step's force at its mean speed √((v₀² + v₁²)/2) (the speed of
//!   the midpoint rule on ½v²) times its distance, split into its parts (the
//!   aerodynamic one on the air speed, with the wind against the heading);
//! - climb: m·g·Δh from the track's elevation;
//! - losses and friction brake: as the simulator booked them (the powertrain loss
//!   at each step's midpoint over its time; the hydraulic brake's work), from the
//!   trace;
//! - kinetic: ½m·v² at the end.
//!
//! The sum closes on the simulator's net energy within 0.1 % (`tests/physics.rs`):
//! the battery is booked the traction force's work plus the loss, so what is left
//! is the road load and the climb computed here against the simulator's own
//! mechanical balance (step-mean speed against the midpoint rule).

use serde::Serialize;

use crate::model::Scenario;
use crate::sim::{LapSummary, TracePoint};
use crate::units::GRAVITY_MPS2;

/// The energy terms of a run (or a part of it), J.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct Ledger {
    pub aerodynamic_j: f64,
    /// The A and B terms.
    pub rolling_j: f64,
    pub cornering_j: f64,
    /// m·g·(h_end − h_start): negative downhill.
    pub grade_j: f64,
    pub motor_loss_j: f64,
    pub generator_loss_j: f64,
    pub friction_brake_j: f64,
    /// Kinetic energy at the end of the run (or the change over a part of it).
    pub kinetic_j: f64,
    /// Returned to the battery.
    pub recovered_j: f64,
}

impl Ledger {
    /// The eight loss terms: what the net electric energy was spent on, J.
    pub fn net_j(&self) -> f64 {
        self.aerodynamic_j
            + self.rolling_j
            + self.cornering_j
            + self.grade_j
            + self.motor_loss_j
            + self.generator_loss_j
            + self.friction_brake_j
            + self.kinetic_j
    }

    /// The terms with their names and units, in the order of [`Ledger`].
    pub fn terms(&self) -> [(&'static str, f64); 9] {
        [
            ("aerodynamic drag", self.aerodynamic_j),
            ("rolling resistance (A, B)", self.rolling_j),
            ("cornering drag", self.cornering_j),
            ("net climb", self.grade_j),
            ("motor losses", self.motor_loss_j),
            ("generator losses", self.generator_loss_j),
            ("friction brake", self.friction_brake_j),
            ("kinetic energy at the end", self.kinetic_j),
            ("recovered", self.recovered_j),
        ]
    }

    fn add(&mut self, o: &Ledger) {
        self.aerodynamic_j += o.aerodynamic_j;
        self.rolling_j += o.rolling_j;
        self.cornering_j += o.cornering_j;
        self.grade_j += o.grade_j;
        self.motor_loss_j += o.motor_loss_j;
        self.generator_loss_j += o.generator_loss_j;
        self.friction_brake_j += o.friction_brake_j;
        self.kinetic_j += o.kinetic_j;
        self.recovered_j += o.recovered_j;
    }
}

/// The terms of the step from trace point `a` to `b`.
fn step(s: &Scenario, a: &TracePoint, b: &TracePoint) -> Ledger {
    let veh = &s.vehicle;
    let res = &veh.resistance;
    let m = veh.mass_kg;
    let ds = (b.s_m - a.s_m).max(0.0);
    let v2 = 0.5 * (a.speed_mps * a.speed_mps + b.speed_mps * b.speed_mps);
    let v = v2.sqrt();
    let mid = s.track.sample_at(0.5 * (a.s_m + b.s_m));
    let h = |x: f64| s.track.sample_at(x).elevation_m;
    let de = b.energy_j - a.energy_j;
    // The air speed along the heading (the ground speed in calm air).
    let air = v + s.weather.headwind_mps(mid.heading_rad);
    Ledger {
        aerodynamic_j: res.ratio * res.c_n_per_mps2 * air * air.abs() * ds,
        rolling_j: res.ratio * (res.a_n + res.b_n_per_mps * v) * ds,
        cornering_j: res.cornering_coeff(mid.curvature_1pm, m) * v2 * v2 * ds,
        grade_j: m * GRAVITY_MPS2 * (h(b.s_m) - h(a.s_m)),
        motor_loss_j: b.motor_loss_j - a.motor_loss_j,
        generator_loss_j: b.generator_loss_j - a.generator_loss_j,
        friction_brake_j: b.friction_brake_j - a.friction_brake_j,
        kinetic_j: 0.5 * m * (b.speed_mps * b.speed_mps - a.speed_mps * a.speed_mps),
        recovered_j: (-de).max(0.0),
    }
}

/// The ledger of the trace points `trace[from..=to]`.
fn span(s: &Scenario, trace: &[TracePoint]) -> Ledger {
    let mut l = Ledger::default();
    for w in trace.windows(2) {
        l.add(&step(s, &w[0], &w[1]));
    }
    l
}

/// The ledger of a whole run from rest.
pub fn ledger(s: &Scenario, trace: &[TracePoint]) -> Ledger {
    span(s, trace)
}

/// The ledger of each lap of a race (laps cut at the first trace point at or
/// after each lap line).
pub fn lap_ledgers(s: &Scenario, trace: &[TracePoint]) -> Vec<Ledger> {
    let length = s.track.length_m();
    (0..s.race.laps.max(1))
        .map(|k| {
            let a = trace.partition_point(|p| p.s_m < k as f64 * length - 1e-9);
            let b = trace
                .partition_point(|p| p.s_m < (k + 1) as f64 * length - 1e-9)
                .min(trace.len() - 1);
            span(s, &trace[a.min(b)..=b])
        })
        .collect()
}

/// One strategy segment's terms, for `simulate lap --ledger-csv`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SegmentLedger {
    pub segment: usize,
    pub from_m: f64,
    pub to_m: f64,
    pub action: i8,
    pub ledger: Ledger,
    /// The net electric energy drawn over the segment, J.
    pub net_electric_j: f64,
}

/// The ledger of every strategy segment of the race (each step counted in the
/// segment its midpoint lies in).
pub fn segment_ledgers(
    s: &Scenario,
    z: &[crate::sim::Action],
    trace: &[TracePoint],
) -> Vec<SegmentLedger> {
    let n = s.segment_count();
    let mut out: Vec<SegmentLedger> = (0..n)
        .map(|k| SegmentLedger {
            segment: k,
            from_m: s.segment_start_m(k),
            to_m: if k + 1 < n {
                s.segment_start_m(k + 1).min(s.race_length_m())
            } else {
                s.race_length_m()
            },
            action: z.get(k).map_or(0, |a| a.z()),
            ledger: Ledger::default(),
            net_electric_j: 0.0,
        })
        .collect();
    for w in trace.windows(2) {
        let mid = 0.5 * (w[0].s_m + w[1].s_m);
        let k = out
            .partition_point(|g| g.to_m <= mid)
            .min(n.saturating_sub(1));
        if let Some(g) = out.get_mut(k) {
            g.ledger.add(&step(s, &w[0], &w[1]));
            g.net_electric_j += w[1].energy_j - w[0].energy_j;
        }
    }
    out
}

/// The segment ledgers as CSV: one row per segment, the terms in J.
pub fn segment_csv(rows: &[SegmentLedger]) -> String {
    let mut out = String::from(
        "segment,from_m,to_m,action,aerodynamic_j,rolling_j,cornering_j,grade_j,motor_loss_j,\
         generator_loss_j,friction_brake_j,kinetic_j,recovered_j,net_electric_j\n",
    );
    for g in rows {
        let l = &g.ledger;
        out.push_str(&format!(
            "{},{:.1},{:.1},{},{:.3},{:.3},{:.3},{:.3},{:.3},{:.3},{:.3},{:.3},{:.3},{:.3}\n",
            g.segment,
            g.from_m,
            g.to_m,
            g.action,
            l.aerodynamic_j,
            l.rolling_j,
            l.cornering_j,
            l.grade_j,
            l.motor_loss_j,
            l.generator_loss_j,
            l.friction_brake_j,
            l.kinetic_j,
            l.recovered_j,
            g.net_electric_j
        ));
    }
    out
}

/// How far a run's ledger is from its net energy, relative (for checks).
pub fn closure(summary: &LapSummary, l: &Ledger) -> f64 {
    (l.net_j() - summary.energy_j).abs() / summary.energy_j.abs().max(1.0)
}
