//! The braking run (paper Eq. 4–11): from v_start to v_end on a flat straight with a
//! braking-torque function of speed.
//!
//! On a flat road the speed falls monotonically, so the run is integrated over
//! speed rather than time: dt = m·dv / D(v), ds = v·dt, with the decelerating force
//! D = F_brake + F_res. Every quantity is then a plain integral over v, computed with
//! composite Simpson on a fixed speed grid (`STEPS` intervals), so a run costs a few
//! hundred map lookups and no step-size control. Simpson integrates m·v exactly, so
//! the energy balance ½m(v₀²−v₁²) = W_brake + W_res closes to rounding.
//!
//! The nodes are fixed by the manoeuvre, so [`BrakingQuadrature`] computes once
//! what does not depend on the torque function (wheel speed, envelope, where the
//! speed sits on the generator map and on the 13 torque nodes, resistance): a run
//! for 13 node torques is then a few multiply-adds and a lookup in the generator
//! map's column at that speed per node: the same result as [`integrate_braking`]
//! to rounding (the bilinear lookup is split into its two linear steps, x first).

use serde::Serialize;

use super::trace::TracePoint;
use crate::model::scenario::{BRAKE_NODE_STEP_KMH, BRAKE_NODES, BrakingTorque};
use crate::model::{Powertrain, Scenario, Vehicle};
use crate::units::{kmh_to_mps, radps_to_rpm};

/// Speed intervals of the quadrature (0.5 km/h each for 30 → 3 km/h).
pub const STEPS: usize = 54;

/// Start and end of the braking manoeuvre.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct BrakingSetup {
    pub start_speed_mps: f64,
    pub end_speed_mps: f64,
}

impl BrakingSetup {
    /// The paper's manoeuvre: 30 km/h down to the hydraulic hand-over speed.
    pub fn paper(scenario: &Scenario) -> Self {
        Self {
            start_speed_mps: kmh_to_mps(30.0),
            end_speed_mps: scenario.vehicle.brake_handover_speed_mps(),
        }
    }
}

/// What a braking run produced.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct BrakingSummary {
    /// Electric energy returned to the battery (Eq. 11), J, positive when recovered.
    pub recovered_energy_j: f64,
    /// Mechanical work done by the braking torque, J (≥ 0).
    pub braking_work_j: f64,
    /// Work done against the driving resistance, J.
    pub resistance_work_j: f64,
    /// Kinetic energy given up, J.
    pub kinetic_energy_j: f64,
    /// recovered / braking work (0..1 for a sensible function).
    pub recovery_efficiency: f64,
    pub braking_distance_m: f64,
    pub braking_time_s: f64,
    /// False when the car would never reach the end speed (no decelerating force at
    /// some speed); the other fields are then meaningless.
    pub stops: bool,
}

/// Integrand values at one speed: derivatives with respect to speed.
struct Rates {
    dt: f64,
    ds: f64,
    de_rec: f64,
    dw_brake: f64,
    dw_res: f64,
}

/// Runs the braking manoeuvre with the scenario's vehicle, powertrain and torque
/// function. With `trace`, one point per speed node is recorded.
pub fn simulate_braking(
    scenario: &Scenario,
    setup: BrakingSetup,
    trace: Option<&mut Vec<TracePoint>>,
) -> BrakingSummary {
    let torque = &scenario.braking_torque;
    integrate_braking(
        &scenario.vehicle,
        &scenario.powertrain,
        setup,
        |v| torque.torque_nm(v),
        trace,
    )
}

/// The braking run for a torque function given apart from a scenario.
pub fn simulate_braking_with(
    vehicle: &Vehicle,
    powertrain: &Powertrain,
    torque: &BrakingTorque,
    setup: BrakingSetup,
) -> BrakingSummary {
    integrate_braking(vehicle, powertrain, setup, |v| torque.torque_nm(v), None)
}

/// The quadrature behind every braking run: `torque_at(speed_mps)` gives the torque
/// reference (Nm, ≤ 0), evaluated at the Simpson nodes v₀ − k·h/2 only.
pub fn integrate_braking(
    vehicle: &Vehicle,
    pt: &Powertrain,
    setup: BrakingSetup,
    torque_at: impl Fn(f64) -> f64,
    mut trace: Option<&mut Vec<TracePoint>>,
) -> BrakingSummary {
    let mass_kg = vehicle.mass_kg;
    let r = vehicle.wheel_radius_m;
    let (v0, v1) = (setup.start_speed_mps, setup.end_speed_mps);
    let mut stops = v0 > v1;
    let point = |v: f64| {
        let omega = v / r;
        pt.operate(omega, torque_at(v))
    };
    let mut rates = |v: f64| -> Rates {
        let op = point(v);
        let brake_n = (-op.torque_nm / r).max(0.0);
        let res_n = vehicle.resistance.straight_force_n(v);
        let decel_n = brake_n + res_n;
        if decel_n <= 1e-9 {
            stops = false;
            return Rates {
                dt: 0.0,
                ds: 0.0,
                de_rec: 0.0,
                dw_brake: 0.0,
                dw_res: 0.0,
            };
        }
        let k = mass_kg / decel_n; // dt/dv
        Rates {
            dt: k,
            ds: k * v,
            de_rec: -k * op.electric_power_w,
            dw_brake: k * brake_n * v,
            dw_res: k * res_n * v,
        }
    };
    let h = (v0 - v1) / STEPS as f64; // speed decrement per interval
    let (mut t, mut s, mut e_rec, mut w_b, mut w_r) = (0.0, 0.0, 0.0, 0.0, 0.0);
    let mut prev = rates(v0);
    let record = |trace: &mut Option<&mut Vec<TracePoint>>, v: f64, t: f64, s: f64, e_rec: f64| {
        if let Some(tr) = trace.as_deref_mut() {
            let op = point(v);
            tr.push(TracePoint {
                t_s: t,
                s_m: s,
                speed_mps: v,
                torque_nm: op.torque_nm,
                wheel_speed_rpm: radps_to_rpm(v / r),
                mech_power_w: op.mech_power_w,
                electric_power_w: op.electric_power_w,
                loss_w: op.loss_w,
                energy_j: -e_rec,
                friction_brake_j: 0.0,
                motor_loss_j: 0.0,
                generator_loss_j: 0.0,
                mode: op.mode,
            });
        }
    };
    record(&mut trace, v0, 0.0, 0.0, 0.0);
    for k in 0..STEPS {
        let va = v0 - h * k as f64;
        let vb = v0 - h * (k + 1) as f64;
        let mid = rates(0.5 * (va + vb));
        let end = rates(vb);
        let w = h / 6.0;
        t += w * (prev.dt + 4.0 * mid.dt + end.dt);
        s += w * (prev.ds + 4.0 * mid.ds + end.ds);
        e_rec += w * (prev.de_rec + 4.0 * mid.de_rec + end.de_rec);
        w_b += w * (prev.dw_brake + 4.0 * mid.dw_brake + end.dw_brake);
        w_r += w * (prev.dw_res + 4.0 * mid.dw_res + end.dw_res);
        prev = end;
        record(&mut trace, vb, t, s, e_rec);
    }
    BrakingSummary::from_integrals(mass_kg, (v0, v1), stops, [t, s, e_rec, w_b, w_r])
}

impl BrakingSummary {
    /// The summary of a braking run from `v0` to `v1` (m/s) from its five
    /// integrals: time, distance, recovered energy, braking work and resistance
    /// work.
    fn from_integrals(
        mass_kg: f64,
        (v0, v1): (f64, f64),
        stops: bool,
        [t, s, e_rec, w_b, w_r]: [f64; 5],
    ) -> Self {
        let kinetic_energy_j = 0.5 * mass_kg * (v0 * v0 - v1 * v1);
        // The work integrals are quadratures of the same motion: they close on the
        // kinetic energy to the quadrature's accuracy (1e-3 by far) when it stops.
        debug_assert!(
            !stops || (w_b + w_r - kinetic_energy_j).abs() <= 1e-3 * kinetic_energy_j.abs() + 1e-6,
            "the braking run's energy balance does not close: {} J of work for {kinetic_energy_j} J",
            w_b + w_r
        );
        Self {
            recovered_energy_j: e_rec,
            braking_work_j: w_b,
            resistance_work_j: w_r,
            kinetic_energy_j,
            recovery_efficiency: if w_b > 0.0 { e_rec / w_b } else { 0.0 },
            braking_distance_m: s,
            braking_time_s: t,
            stops,
        }
    }
}

/// Simpson nodes of a run: v₀, then each interval's midpoint and end.
const NODES: usize = 2 * STEPS + 1;
/// Lanes of the braking-only path's sums (independent accumulators, so the adds
/// overlap and vectorise); the node arrays are padded to a multiple of it.
const LANES: usize = 4;
/// Length of the node arrays: `NODES` rounded up to `LANES`. The padding nodes
/// weigh nothing, have no torque and a unit resistance, so they add 0 to every sum.
const PADDED: usize = NODES.div_ceil(LANES) * LANES;
/// 2⁵²: adding it to a non-negative f64 below 2⁵¹ rounds it to an integer.
const TWO_POW_52: f64 = 4_503_599_627_370_496.0;

/// What [`integrate_braking`] evaluates at one Simpson node that does not depend on
/// the torque function.
#[derive(Debug, Clone, Copy)]
struct Node {
    speed_mps: f64,
    omega_radps: f64,
    max_brake_nm: f64,
    /// Where ω sits on the motor map's speed axis.
    motor_x: (usize, f64),
    /// Where this node's column of the generator map (its losses over |torque| at
    /// this ω, interpolated in speed once) starts in `cells`.
    column: usize,
    /// Where the speed sits on the 13 torque nodes.
    torque_node: (usize, f64),
    resistance_n: f64,
    /// The node's Simpson weight (h/6 × 1, 4 or 2) times the mass, kg·m/s.
    weight_kg: f64,
}

/// The nodes' torque-independent quantities as fixed-length arrays (struct of
/// arrays), for the braking-only path of [`BrakingQuadrature::run`]: each pass
/// over them is a loop LLVM can unroll and vectorise without bounds checks.
#[derive(Debug, Clone)]
struct NodeArrays {
    /// Runs of consecutive nodes between the same two torque nodes (the speed
    /// falls node by node): (lower torque node, first node, end node).
    segments: Vec<(usize, usize, usize)>,
    /// Where each node's speed sits between its segment's two torque nodes.
    torque_fraction: [f64; PADDED],
    max_brake_nm: [f64; PADDED],
    omega_radps: [f64; PADDED],
    /// Start of each node's generator-map column in `cells` (an integer < 2³¹).
    column: [f64; PADDED],
    speed_mps: [f64; PADDED],
    resistance_n: [f64; PADDED],
    /// Resistance × speed, W.
    resistance_power_w: [f64; PADDED],
    weight_kg: [f64; PADDED],
}

/// Each node's operating point in [`BrakingQuadrature::run_braking`].
struct Points {
    reference_nm: [f64; PADDED],
    /// The braking torque's magnitude after the envelope, Nm.
    torque_abs_nm: [f64; PADDED],
    /// The generator-map cell (index in `cells`, an integer) and the fraction
    /// along it.
    cell: [f64; PADDED],
    fraction: [f64; PADDED],
}

/// The braking-only path's working arrays, one set per thread ([`SCRATCH`]).
struct Scratch {
    points: Points,
    base_loss_w: [f64; PADDED],
    q: [f64; PADDED],
    electric_power_w: [f64; PADDED],
    brake_power_w: [f64; PADDED],
}

impl Scratch {
    /// All zero (the reference torque's padding nodes, which no segment writes,
    /// stay so).
    fn new() -> Box<Self> {
        Box::new(Self {
            points: Points {
                reference_nm: [0.0; PADDED],
                torque_abs_nm: [0.0; PADDED],
                cell: [0.0; PADDED],
                fraction: [0.0; PADDED],
            },
            base_loss_w: [0.0; PADDED],
            q: [0.0; PADDED],
            electric_power_w: [0.0; PADDED],
            brake_power_w: [0.0; PADDED],
        })
    }
}

thread_local! {
    /// This thread's [`Scratch`].
    static SCRATCH: std::cell::RefCell<Box<Scratch>> = std::cell::RefCell::new(Scratch::new());
}

impl NodeArrays {
    fn new(nodes: &[Node]) -> Box<Self> {
        // Every quadrature fills the same nodes, so the per-thread scratch's
        // padding is never written by one and read stale by another.
        debug_assert_eq!(nodes.len(), NODES);
        let mut a = Box::new(Self {
            segments: Vec::new(),
            torque_fraction: [0.0; PADDED],
            max_brake_nm: [0.0; PADDED],
            omega_radps: [0.0; PADDED],
            column: [0.0; PADDED],
            speed_mps: [0.0; PADDED],
            resistance_n: [1.0; PADDED],
            resistance_power_w: [0.0; PADDED],
            weight_kg: [0.0; PADDED],
        });
        for (k, n) in nodes.iter().enumerate() {
            let (i, f) = n.torque_node;
            match a.segments.last_mut() {
                Some((last, _, end)) if *last == i => *end = k + 1,
                _ => a.segments.push((i, k, k + 1)),
            }
            a.torque_fraction[k] = f;
            a.max_brake_nm[k] = n.max_brake_nm;
            a.omega_radps[k] = n.omega_radps;
            a.column[k] = n.column as f64;
            a.speed_mps[k] = n.speed_mps;
            a.resistance_n[k] = n.resistance_n;
            a.resistance_power_w[k] = n.resistance_n * n.speed_mps;
            a.weight_kg[k] = n.weight_kg;
        }
        a
    }
}

/// The braking run's quadrature for one vehicle, powertrain and manoeuvre, with
/// every node's torque-independent quantities computed once.
#[derive(Debug, Clone)]
pub struct BrakingQuadrature<'a> {
    powertrain: &'a Powertrain,
    mass_kg: f64,
    inv_r: f64,
    setup: BrakingSetup,
    /// v₀, then each interval's midpoint and end.
    nodes: Vec<Node>,
    /// The same nodes as arrays.
    arrays: Box<NodeArrays>,
    /// The generator map's columns at the nodes' wheel speeds, cell by cell along
    /// |torque|: (loss at the cell's first node, W; rise to its next node, W).
    cells: Vec<[f64; 2]>,
    /// The generator map's |torque| axis: first node, 1 / step when uniform, nodes.
    y0_nm: f64,
    y_inv_step: Option<f64>,
    ny: usize,
    /// `y_inv_step` where the braking-only path applies (also needs an envelope
    /// with no negative braking torque at the nodes, and cell indices that fit i32).
    braking_inv_step: Option<f64>,
}

impl<'a> BrakingQuadrature<'a> {
    pub fn new(vehicle: &Vehicle, powertrain: &'a Powertrain, setup: BrakingSetup) -> Self {
        let r = vehicle.wheel_radius_m;
        let (v0, v1) = (setup.start_speed_mps, setup.end_speed_mps);
        let h = (v0 - v1) / STEPS as f64;
        let generator = powertrain.generator.grid();
        let ny = generator.y_axis().nodes().len();
        let mut cells = Vec::new();
        let w = h / 6.0;
        let mut node = |v: f64, weight: f64| {
            let omega = v / r;
            let (ix, fx) = generator.x_axis().locate(omega);
            let column = cells.len();
            let loss_w = |iy: usize| {
                let (a, b) = (generator.node(ix, iy), generator.node(ix + 1, iy));
                a + (b - a) * fx
            };
            cells.extend((0..ny - 1).map(|iy| [loss_w(iy), loss_w(iy + 1) - loss_w(iy)]));
            let x = (v * 3.6 / BRAKE_NODE_STEP_KMH).clamp(0.0, (BRAKE_NODES - 1) as f64);
            let i = (x as usize).min(BRAKE_NODES - 2);
            Node {
                speed_mps: v,
                omega_radps: omega,
                max_brake_nm: powertrain.max_brake_torque_nm(omega),
                column,
                motor_x: powertrain.motor.grid().x_axis().locate(omega),
                torque_node: (i, x - i as f64),
                resistance_n: vehicle.resistance.straight_force_n(v),
                weight_kg: weight * w * vehicle.mass_kg,
            }
        };
        let mut nodes = vec![node(v0, 1.0)];
        for k in 0..STEPS {
            let va = v0 - h * k as f64;
            let vb = v0 - h * (k + 1) as f64;
            nodes.push(node(0.5 * (va + vb), 4.0));
            nodes.push(node(vb, if k + 1 == STEPS { 1.0 } else { 2.0 }));
        }
        let y_inv_step = uniform_inv_step(generator.y_axis().nodes());
        let envelope_brakes = nodes.iter().all(|n| n.max_brake_nm >= 0.0);
        let fast_ok = envelope_brakes && cells.len() <= i32::MAX as usize;
        Self {
            powertrain,
            mass_kg: vehicle.mass_kg,
            inv_r: 1.0 / r,
            setup,
            arrays: NodeArrays::new(&nodes),
            nodes,
            cells,
            y0_nm: generator.y_axis().min(),
            y_inv_step,
            ny,
            braking_inv_step: y_inv_step.filter(|_| fast_ok),
        }
    }

    /// Cell and fraction of |torque| on the generator map's axis (as `Axis::locate`).
    #[inline(always)]
    fn locate_y(&self, pt: &Powertrain, y: f64) -> (usize, f64) {
        let Some(inv) = self.y_inv_step else {
            return pt.generator.grid().y_axis().locate(y);
        };
        if y <= self.y0_nm || y.is_nan() {
            return (0, 0.0);
        }
        let t = (y - self.y0_nm) * inv;
        let i = (t as usize).min(self.ny - 2);
        (i, (t - i as f64).clamp(0.0, 1.0))
    }

    /// The braking run for the 13 node torques (Nm): as [`integrate_braking`] with
    /// [`BrakingTorque::eval_nodes`] (to rounding: each node's Simpson weight is
    /// folded into its rates, so the sums run node by node), without a trace.
    ///
    /// Torques that all brake (finite, ≤ 0) on a generator map with a uniform
    /// |torque| axis and an envelope that brakes, the optimiser's case, take a branch-free path over the node
    /// arrays; anything else the node-by-node one.
    pub fn run(&self, torque_nm: &[f64; BRAKE_NODES]) -> BrakingSummary {
        match self.braking_inv_step {
            Some(inv_step) if torque_nm.iter().all(|t| t.is_finite() && *t <= 0.0) => {
                // The scratch is taken out here, so that the AVX2 build's body
                // is the kernel itself (a closure inside it would be compiled
                // without AVX2).
                SCRATCH.with_borrow_mut(|scratch| {
                    #[cfg(target_arch = "x86_64")]
                    if std::arch::is_x86_feature_detected!("avx2") {
                        // SAFETY: the CPU has AVX2, checked just above (the check
                        // is cached by std). The code is the same; only the vector
                        // width changes, and no sum is reordered (explicit lanes),
                        // so the result is the same to the bit.
                        return unsafe { self.run_braking_avx2(torque_nm, inv_step, scratch) };
                    }
                    self.run_braking::<false>(torque_nm, inv_step, scratch)
                })
            }
            _ => self.run_general(torque_nm),
        }
    }

    /// [`BrakingQuadrature::run`] node by node, for any torques and map.
    fn run_general(&self, torque_nm: &[f64; BRAKE_NODES]) -> BrakingSummary {
        let pt = self.powertrain;
        let mut stops = true;
        let (mut t, mut s, mut e_rec, mut w_b, mut w_r) = (0.0, 0.0, 0.0, 0.0, 0.0);
        for n in &self.nodes {
            let (i, f) = n.torque_node;
            let reference = torque_nm[i] + (torque_nm[i + 1] - torque_nm[i]) * f;
            let (torque, loss_w) = if reference < 0.0 {
                let t = reference.max(-n.max_brake_nm);
                let (iy, fy) = self.locate_y(pt, -t);
                let [loss_w, rise_w] = self.cells[n.column + iy];
                (t, loss_w + rise_w * fy)
            } else if reference > 0.0 {
                let t = reference.min(pt.max_drive_torque_nm(n.omega_radps));
                (t, pt.motor.grid().eval_located(n.motor_x, t))
            } else {
                (0.0, 0.0)
            };
            let electric_power_w = torque * n.omega_radps + loss_w;
            let brake_n = (-torque * self.inv_r).max(0.0);
            let decel_n = brake_n + n.resistance_n;
            if decel_n <= 1e-9 {
                stops = false;
                continue;
            }
            // Simpson weight × dt/dv.
            let q = n.weight_kg / decel_n;
            let v = n.speed_mps;
            t += q;
            s += q * v;
            e_rec -= q * electric_power_w;
            w_b += q * brake_n * v;
            w_r += q * n.resistance_n * v;
        }
        self.summary(stops, [t, s, e_rec, w_b, w_r])
    }

    /// [`BrakingQuadrature::run_braking`] compiled for AVX2 (4 f64 per vector
    /// instead of 2), chosen at run time where the CPU has it.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn run_braking_avx2(
        &self,
        torque_nm: &[f64; BRAKE_NODES],
        inv_step: f64,
        scratch: &mut Scratch,
    ) -> BrakingSummary {
        self.run_braking::<true>(torque_nm, inv_step, scratch)
    }

    /// [`BrakingQuadrature::run`] for braking torques (finite, ≤ 0) and a uniform
    /// |torque| axis (1 / step `inv_step`), in passes over the node arrays: the
    /// clamped torque and where it sits on the generator map, its loss, then the
    /// rates and their sums (in `LANES` partial sums). Works in `scratch`
    /// (every array written before it is read, but for the reference torque's
    /// padding, which stays 0): zeroing fresh arrays each run cost a sixth of it.
    /// `WIDE` only where the CPU has AVX2 (the map lookups then four at a time).
    #[inline(always)]
    fn run_braking<const WIDE: bool>(
        &self,
        torque_nm: &[f64; BRAKE_NODES],
        inv_step: f64,
        scratch: &mut Scratch,
    ) -> BrakingSummary {
        let a = &*self.arrays;
        let Scratch {
            points: p,
            base_loss_w,
            q,
            electric_power_w,
            brake_power_w,
        } = scratch;
        self.operating_points(torque_nm, inv_step, p);
        lookups::<WIDE>(&self.cells, p, base_loss_w);
        // Rates: Simpson weight × dt/dv, 0 where nothing decelerates (the select
        // on the divisor keeps the division unconditional, so it packs), and the
        // integrands it multiplies.
        let mut never_stops = false;
        for k in 0..PADDED {
            let brake_n = p.torque_abs_nm[k] * self.inv_r;
            let decel_n = brake_n + a.resistance_n[k];
            never_stops |= decel_n <= 1e-9;
            q[k] = a.weight_kg[k]
                / if decel_n > 1e-9 {
                    decel_n
                } else {
                    f64::INFINITY
                };
            // No loss where the reference does not brake (`Mode::Coast`).
            let loss_w = if p.reference_nm[k] < 0.0 {
                base_loss_w[k]
            } else {
                0.0
            };
            electric_power_w[k] = loss_w - p.torque_abs_nm[k] * a.omega_radps[k];
            brake_power_w[k] = brake_n * a.speed_mps[k];
        }
        let sums = [
            lane_sum(q),
            dot(q, &a.speed_mps),
            -dot(q, electric_power_w),
            dot(q, brake_power_w),
            dot(q, &a.resistance_power_w),
        ];
        self.summary(!never_stops, sums)
    }

    /// Pass 1 of [`BrakingQuadrature::run_braking`]: each node's reference torque,
    /// clamped to the envelope, and where its magnitude sits on the node's column
    /// of the generator map (as `locate_y`, in packed f64 throughout; selects
    /// rather than `min`/`max`, as there is no NaN here).
    #[inline(always)]
    fn operating_points(&self, torque_nm: &[f64; BRAKE_NODES], inv_step: f64, p: &mut Points) {
        let a = &*self.arrays;
        // As `BrakingTorque::eval_nodes`, segment by segment; 0 on the padding.
        for &(i, start, end) in &a.segments {
            let (lo, d) = (torque_nm[i], torque_nm[i + 1] - torque_nm[i]);
            let fractions = &a.torque_fraction[start..end];
            for (r, f) in p.reference_nm[start..end].iter_mut().zip(fractions) {
                *r = lo + d * f;
            }
        }
        let last_cell = (self.ny - 2) as f64;
        for k in 0..PADDED {
            let (r, m) = (-p.reference_nm[k], a.max_brake_nm[k]);
            let y = if r > m { m } else { r };
            // t ≤ 0 gives cell 0 at fraction 0, t ≥ ny − 1 the last cell at 1.
            let t = (y - self.y0_nm) * inv_step;
            let t = if t > 0.0 { t } else { 0.0 };
            let c = if t < last_cell { t } else { last_cell };
            // ⌊c⌋: adding 2⁵² rounds to an integer (0 ≤ c < 2³¹ here).
            let nearest = (c + TWO_POW_52) - TWO_POW_52;
            let i = if nearest > c { nearest - 1.0 } else { nearest };
            let f = t - i;
            p.torque_abs_nm[k] = y;
            p.fraction[k] = if f < 1.0 { f } else { 1.0 };
            p.cell[k] = a.column[k] + i;
        }
    }

    /// The summary from the five sums: time, distance, recovered energy, braking
    /// work and resistance work.
    fn summary(&self, stops: bool, sums: [f64; 5]) -> BrakingSummary {
        let (v0, v1) = (self.setup.start_speed_mps, self.setup.end_speed_mps);
        BrakingSummary::from_integrals(self.mass_kg, (v0, v1), stops && v0 > v1, sums)
    }
}

/// Each node's generator loss, W: its cell's base plus the rise times the
/// fraction along it. `WIDE` only where the CPU has AVX2: four nodes at a time;
/// otherwise one node at a time. Same sums either way.
#[inline(always)]
fn lookups<const WIDE: bool>(cells: &[[f64; 2]], p: &Points, loss_w: &mut [f64; PADDED]) {
    #[cfg(target_arch = "x86_64")]
    if WIDE {
        // SAFETY: WIDE only where the CPU has AVX2 (the callers' check).
        unsafe { lookups_avx2(cells, p, loss_w) };
        return;
    }
    for ((loss_w, &cell), f) in loss_w.iter_mut().zip(&p.cell).zip(&p.fraction) {
        let [base_w, rise_w] = cells[cell as i32 as usize];
        *loss_w = base_w + rise_w * f;
    }
}

/// [`lookups`] four nodes at a time: the cell indices converted to 32 bits and
/// clamped into `cells` (they lie there already: the clamp only keeps a wrong
/// index from reading outside it), each cell's two values in one load.
///
/// # Safety
/// The CPU has AVX2.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn lookups_avx2(cells: &[[f64; 2]], p: &Points, loss_w: &mut [f64; PADDED]) {
    use std::arch::x86_64::*;
    const { assert!(PADDED.is_multiple_of(4)) };
    if cells.is_empty() {
        loss_w.fill(0.0);
        return;
    }
    // `BrakingQuadrature::new` keeps this path to maps with fewer than 2³¹ cells.
    let last = i32::try_from(cells.len() - 1).unwrap_or(i32::MAX);
    let (lo, hi) = (_mm_setzero_si128(), _mm_set1_epi32(last));
    let base = cells.as_ptr().cast::<f64>();
    for j in (0..PADDED).step_by(4) {
        // SAFETY: j + 4 ≤ PADDED, the arrays' length; every index is clamped to
        // [0, cells.len() − 1], so both values loaded (2·i and 2·i + 1 f64s
        // from the start) lie in `cells`.
        unsafe {
            let cell = _mm256_loadu_pd(p.cell.as_ptr().add(j));
            let i = _mm_min_epi32(_mm_max_epi32(_mm256_cvttpd_epi32(cell), lo), hi);
            // Each cell's (base, rise) pair in one 128-bit load, four pairs
            // transposed into bases and rises (on this machine's AMD cores two
            // AVX2 gathers cost more than the four loads).
            let pair = |k: i32| _mm_loadu_pd(base.add(2 * k as usize));
            let (c0, c1) = (_mm_cvtsi128_si32(i), _mm_extract_epi32::<1>(i));
            let (c2, c3) = (_mm_extract_epi32::<2>(i), _mm_extract_epi32::<3>(i));
            let even = _mm256_insertf128_pd::<1>(_mm256_castpd128_pd256(pair(c0)), pair(c2));
            let odd = _mm256_insertf128_pd::<1>(_mm256_castpd128_pd256(pair(c1)), pair(c3));
            let base_w = _mm256_unpacklo_pd(even, odd);
            let rise_w = _mm256_unpackhi_pd(even, odd);
            let f = _mm256_loadu_pd(p.fraction.as_ptr().add(j));
            let sum = _mm256_add_pd(base_w, _mm256_mul_pd(rise_w, f));
            _mm256_storeu_pd(loss_w.as_mut_ptr().add(j), sum);
        }
    }
}

/// Σ a·b over the node arrays, in `LANES` independent partial sums.
#[inline(always)]
fn dot(a: &[f64; PADDED], b: &[f64; PADDED]) -> f64 {
    let mut lanes = [0.0; LANES];
    for (x, y) in a
        .as_chunks::<LANES>()
        .0
        .iter()
        .zip(b.as_chunks::<LANES>().0)
    {
        for l in 0..LANES {
            lanes[l] += x[l] * y[l];
        }
    }
    lanes.iter().sum()
}

/// Σ a over the node arrays, in `LANES` independent partial sums.
#[inline(always)]
fn lane_sum(a: &[f64; PADDED]) -> f64 {
    let mut lanes = [0.0; LANES];
    for x in a.as_chunks::<LANES>().0 {
        for l in 0..LANES {
            lanes[l] += x[l];
        }
    }
    lanes.iter().sum()
}

/// 1 / spacing of `nodes` when they are uniform (within 1e-9 of their span).
fn uniform_inv_step(nodes: &[f64]) -> Option<f64> {
    let n = nodes.len();
    let span = nodes[n - 1] - nodes[0];
    let step = span / (n - 1) as f64;
    nodes
        .iter()
        .enumerate()
        .all(|(i, x)| (x - (nodes[0] + step * i as f64)).abs() <= 1e-9 * span.max(1.0))
        .then_some(1.0 / step)
}

#[cfg(test)]
mod tests {
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    use super::*;

    fn close(a: f64, b: f64) -> bool {
        (a - b).abs() <= 1e-9 * a.abs().max(b.abs()).max(1.0)
    }

    /// `run` (both its paths) against `integrate_braking` on random torque
    /// functions: braking ones with nodes at 0 and beyond the envelope, mixed signs.
    #[test]
    fn quadrature_run_matches_integrate_braking_on_random_torques() {
        let s = Scenario::default_embedded();
        let setup = BrakingSetup::paper(&s);
        let q = BrakingQuadrature::new(&s.vehicle, &s.powertrain, setup);
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        for case in 0..60 {
            let torque: [f64; BRAKE_NODES] = std::array::from_fn(|_| match case % 3 {
                0 => rng.random_range(-60.0..=0.0),
                1 if rng.random::<f64>() < 0.3 => 0.0,
                1 => rng.random_range(-400.0..=0.0),
                _ => rng.random_range(-60.0..=20.0),
            });
            let fast = q.run(&torque);
            let reference = integrate_braking(
                &s.vehicle,
                &s.powertrain,
                setup,
                |v| BrakingTorque::eval_nodes(&torque, v),
                None,
            );
            assert_eq!(fast.stops, reference.stops, "case {case}");
            let pairs = [
                (fast.recovered_energy_j, reference.recovered_energy_j),
                (fast.braking_work_j, reference.braking_work_j),
                (fast.resistance_work_j, reference.resistance_work_j),
                (fast.kinetic_energy_j, reference.kinetic_energy_j),
                (fast.recovery_efficiency, reference.recovery_efficiency),
                (fast.braking_distance_m, reference.braking_distance_m),
                (fast.braking_time_s, reference.braking_time_s),
            ];
            for (i, (a, b)) in pairs.into_iter().enumerate() {
                assert!(close(a, b), "case {case}, field {i}: {a} vs {b}");
            }
        }
    }

    /// The AVX2 build of the braking path gives the plain build's result to the
    /// bit (where the CPU has AVX2; elsewhere there is only the plain one).
    #[cfg(target_arch = "x86_64")]
    #[test]
    fn the_avx2_path_matches_the_plain_one_to_the_bit() {
        if !std::arch::is_x86_feature_detected!("avx2") {
            eprintln!("no AVX2 on this CPU: only the plain path runs here");
            return;
        }
        let s = Scenario::default_embedded();
        let q = BrakingQuadrature::new(&s.vehicle, &s.powertrain, BrakingSetup::paper(&s));
        let inv = q
            .braking_inv_step
            .expect("the default maps take the fast path");
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        for _ in 0..200 {
            let torque: [f64; BRAKE_NODES] =
                std::array::from_fn(|_| rng.random_range(-120.0..=0.0));
            let plain = q.run_braking::<false>(&torque, inv, &mut Scratch::new());
            // SAFETY: AVX2 is present (checked above).
            let wide = unsafe { q.run_braking_avx2(&torque, inv, &mut Scratch::new()) };
            for (a, b) in [
                (plain.recovered_energy_j, wide.recovered_energy_j),
                (plain.braking_work_j, wide.braking_work_j),
                (plain.resistance_work_j, wide.resistance_work_j),
                (plain.braking_distance_m, wide.braking_distance_m),
                (plain.braking_time_s, wide.braking_time_s),
            ] {
                assert_eq!(a.to_bits(), b.to_bits());
            }
        }
    }
}
