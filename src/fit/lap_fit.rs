//! Recalibration from a logged run: the road load A + B·v + C·v² fitted to its
//! coasting phases and the drive's efficiency scale to its drive phases, each with
//! standard errors, for a vehicle file the simulator reads (`ecolap fit lap`).
//!
//! Phases are told apart by the logged electric power against the model's full
//! drive power at the logged speed: driving draws more than half of it, coasting
//! less than [`COAST_POWER_SHARE`] of it either way; [`PHASE_EDGE_S`] is cut from
//! both ends of every phase (the action changed somewhere between two samples).
//! Below [`MIN_SPEED_MPS`] the friction brake may act, so slower samples are not
//! used.
//!
//! **Coasting** (energy along each trajectory): from the start of a coasting phase
//! to every sample k in it, the kinetic energy plus the climb and the cornering
//! drag (the model's, at the vehicle's cornering stiffness) falls by the road
//! load's work: ½m·v_k² + m·g·(h_k − h_0) + ∫F_corner ds = E₀ − A·S_k − B·V_k −
//! C·W_k, with S = ∫ds, V = ∫v ds, W = ∫v² ds and ds = v·dt. The integrals are of
//! the logged speed, so its noise averages out in them; it stays in ½m·v_k²,
//! independent from sample to sample, so every sample is an equation (weighted by
//! 1/v, as that noise grows with v) and every phase has its own E₀. Linear least
//! squares (nalgebra) gives A, B, C and their standard errors from the residual
//! variance and (XᵀX)⁻¹. A phase whose residual is over 3 times the fit's (a touch
//! of the friction brake) is dropped once and the fit repeated.
//!
//! **Driving**: every drive in ecolap is at full torque, so the logged power is the
//! model's at the logged speed ÷ the scale; least squares through the origin gives
//! 1/scale and its standard error.
//!
//! A narrow speed range cannot separate A, B and C: the coasting must span at
//! least [`MIN_SPEED_SPAN_KMH`].

use nalgebra::{DMatrix, DVector};

use super::least_squares;
use serde::Serialize;

use crate::io::log_csv::{Log, PowerColumn};
use crate::model::{Mode, Scenario, Vehicle};
use crate::units::GRAVITY_MPS2;

/// Below this share of the full drive power (either way) a sample is coasting.
pub const COAST_POWER_SHARE: f64 = 0.1;
/// Cut from both ends of every phase, s.
pub const PHASE_EDGE_S: f64 = 1.0;
/// Samples slower than this are not used (the friction brake takes over at 3 km/h), m/s.
pub const MIN_SPEED_MPS: f64 = 1.5;
/// The drive's efficiency is fitted only where its full torque changes by less
/// than [`FLAT_SHARE`] over ±[`FLAT_DV_MPS`] of speed.
pub const FLAT_DV_MPS: f64 = 0.5 / 3.6;
pub const FLAT_SHARE: f64 = 0.03;
/// The fewest coasting samples A, B and C are fitted on.
pub const MIN_COAST_SAMPLES: usize = 50;
/// The narrowest coasting speed range A, B and C are fitted on, km/h.
pub const MIN_SPEED_SPAN_KMH: f64 = 8.0;

/// The fitted parameters.
#[derive(Debug, Clone, Serialize)]
pub struct LapFit {
    pub file: String,
    pub mass_kg: f64,
    pub a_n: f64,
    pub b_n_per_mps: f64,
    pub c_n_per_mps2: f64,
    pub a_stderr_n: f64,
    pub b_stderr_n_per_mps: f64,
    pub c_stderr_n_per_mps2: f64,
    /// RMS residual of the coasting trajectories' kinetic energy, J.
    pub residual_rms_j: f64,
    pub coast_phases: usize,
    pub coast_samples: usize,
    /// Coasting phases dropped as not following a road load (RMS residual over 3
    /// times the whole fit's).
    pub coast_outliers: usize,
    pub coast_time_s: f64,
    /// The speeds the coasting covers, km/h.
    pub coast_speed_min_kmh: f64,
    pub coast_speed_max_kmh: f64,
    pub drive_efficiency_scale: f64,
    pub drive_efficiency_stderr: f64,
    pub drive_samples: usize,
    /// The vehicle's cornering stiffness the fit assumed, N/rad.
    pub cornering_stiffness_n_per_rad: f64,
}

/// Why a log could not be fitted.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum LapFitError {
    #[error(
        "{file}: the log has no race distance: match its GPS on the track first (place_on_track)"
    )]
    NoDistance { file: String },
    #[error(
        "{file}: {found} coasting sample(s) found, at least {needed} needed to fit A, B and C: \
         coast longer (power within {share:.0} % of the full drive's of zero, above \
         {min_kmh:.1} km/h)",
        share = COAST_POWER_SHARE * 100.0,
        min_kmh = MIN_SPEED_MPS * 3.6
    )]
    TooLittleCoasting {
        file: String,
        found: usize,
        needed: usize,
    },
    #[error(
        "{file}: the coasting covers only {from_kmh:.1}–{to_kmh:.1} km/h, too narrow to tell A, \
         B and C apart (at least {MIN_SPEED_SPAN_KMH} km/h): coast from near top speed down to \
         walking pace"
    )]
    NarrowSpeedRange {
        file: String,
        from_kmh: f64,
        to_kmh: f64,
    },
    #[error("{file}: no drive phase found to fit the drive's efficiency on")]
    NoDriving { file: String },
    #[error("{file}: the fitted {what} is {value:.4}, outside what the model accepts: {why}")]
    OutOfDomain {
        file: String,
        what: &'static str,
        value: f64,
        why: String,
    },
}

#[derive(Clone, Copy, PartialEq)]
enum Phase {
    Drive,
    Coast,
    Other,
}

/// The electric power at every sample, W: as logged, or the slope of the
/// cumulative energy (central differences).
fn power_w(log: &Log) -> Vec<f64> {
    let s = &log.samples;
    if log.power != PowerColumn::Energy && s.iter().all(|p| p.power_w.is_some()) {
        return s.iter().map(|p| p.power_w.unwrap_or(0.0)).collect();
    }
    let e = log.cumulative_energy_j();
    (0..s.len())
        .map(|k| {
            let (a, b) = (k.saturating_sub(1), (k + 1).min(s.len() - 1));
            if s[b].t_s > s[a].t_s {
                (e[b] - e[a]) / (s[b].t_s - s[a].t_s)
            } else {
                0.0
            }
        })
        .collect()
}

/// The model's full-torque drive power at `speed_mps` (the map as it is), W.
fn full_drive_power_w(s: &Scenario, speed_mps: f64) -> f64 {
    let omega = s.vehicle.wheel_speed_radps(speed_mps);
    let pt = &s.powertrain;
    pt.point(Mode::Motor, omega, pt.max_drive_torque_nm(omega))
        .electric_power_w
}

/// Index ranges [a, b] of runs of one phase, with the edges cut.
fn runs(t: &[f64], phase: &[Phase], want: Phase) -> Vec<(usize, usize)> {
    let mut out = Vec::new();
    let mut k = 0;
    while k < phase.len() {
        if phase[k] != want {
            k += 1;
            continue;
        }
        let start = k;
        while k < phase.len() && phase[k] == want {
            k += 1;
        }
        let (t0, t1) = (t[start] + PHASE_EDGE_S, t[k - 1] - PHASE_EDGE_S);
        let a = start + t[start..k].partition_point(|&x| x < t0);
        let b = start + t[start..k].partition_point(|&x| x <= t1);
        if b > a + 1 {
            out.push((a, b - 1));
        }
    }
    out
}

/// One coasting sample as a row of the energy balance.
struct CoastRow {
    /// Which coasting phase it belongs to.
    phase: usize,
    /// ∫v dt, ∫v² dt, ∫v³ dt since the phase began (m, m²/s, m³/s²).
    integrals: [f64; 3],
    /// ½m·v² + climb + cornering work since the phase began, J.
    energy_j: f64,
    speed_mps: f64,
}

/// The coasting phases as rows, with their time and speed range.
struct Coasting {
    rows: Vec<CoastRow>,
    phases: usize,
    time_s: f64,
    speed_lo_mps: f64,
    speed_hi_mps: f64,
}

/// The road load fitted to the coasting rows.
struct RoadLoad {
    /// A (N), B (N/(m/s)), C (N/(m/s)²).
    beta: [f64; 3],
    stderr: [f64; 3],
    residual_rms_j: f64,
    samples: usize,
    outliers: usize,
}

/// The drive's efficiency scale: logged power = model power ÷ scale.
struct DriveScale {
    scale: f64,
    stderr: f64,
    samples: usize,
}

/// Fits the road load and the drive's efficiency to `log` (whose samples carry the
/// race distance) on the scenario's track, car and powertrain.
pub fn fit_lap(log: &Log, s: &Scenario) -> Result<LapFit, LapFitError> {
    let file = log.source.clone();
    let smp = &log.samples;
    if smp.iter().any(|p| p.distance_m.is_none()) {
        return Err(LapFitError::NoDistance { file });
    }
    let t: Vec<f64> = smp.iter().map(|p| p.t_s).collect();
    let v: Vec<f64> = smp.iter().map(|p| p.speed_mps).collect();
    let d: Vec<f64> = smp.iter().map(|p| p.distance_m.unwrap_or(0.0)).collect();
    let p = power_w(log);
    let phase = classify(s, &v, &p);
    let coast = coast_rows(s, &t, &v, &d, &runs(&t, &phase, Phase::Coast));
    let (v_lo, v_hi) = (coast.speed_lo_mps, coast.speed_hi_mps);
    if coast.rows.len() < MIN_COAST_SAMPLES {
        return Err(LapFitError::TooLittleCoasting {
            file,
            found: coast.rows.len(),
            needed: MIN_COAST_SAMPLES,
        });
    }
    if 3.6 * (v_hi - v_lo) < MIN_SPEED_SPAN_KMH {
        return Err(LapFitError::NarrowSpeedRange {
            file,
            from_kmh: 3.6 * v_lo,
            to_kmh: 3.6 * v_hi,
        });
    }
    let road = fit_road_load(&coast).ok_or_else(|| LapFitError::NarrowSpeedRange {
        file: file.clone(),
        from_kmh: 3.6 * v_lo,
        to_kmh: 3.6 * v_hi,
    })?;
    let drive = fit_drive_scale(s, &v, &p, &runs(&t, &phase, Phase::Drive))
        .ok_or_else(|| LapFitError::NoDriving { file: file.clone() })?;
    let res = &s.vehicle.resistance;
    Ok(LapFit {
        file,
        mass_kg: s.vehicle.mass_kg,
        a_n: road.beta[0],
        b_n_per_mps: road.beta[1],
        c_n_per_mps2: road.beta[2],
        a_stderr_n: road.stderr[0],
        b_stderr_n_per_mps: road.stderr[1],
        c_stderr_n_per_mps2: road.stderr[2],
        residual_rms_j: road.residual_rms_j,
        coast_phases: coast.phases - road.outliers,
        coast_samples: road.samples,
        coast_outliers: road.outliers,
        coast_time_s: coast.time_s,
        coast_speed_min_kmh: 3.6 * v_lo,
        coast_speed_max_kmh: 3.6 * v_hi,
        drive_efficiency_scale: drive.scale,
        drive_efficiency_stderr: drive.stderr,
        drive_samples: drive.samples,
        cornering_stiffness_n_per_rad: res.cornering_stiffness_n_per_rad / res.ratio.max(1e-12),
    })
}

/// Each sample's phase from its logged power against the model's full drive.
fn classify(s: &Scenario, v: &[f64], p: &[f64]) -> Vec<Phase> {
    (0..v.len())
        .map(|k| {
            let full = full_drive_power_w(s, v[k]);
            if v[k] < MIN_SPEED_MPS {
                Phase::Other
            } else if p[k] > 0.5 * full {
                Phase::Drive
            } else if p[k].abs() < COAST_POWER_SHARE * full {
                Phase::Coast
            } else {
                Phase::Other
            }
        })
        .collect()
}

/// One trajectory per coasting phase: the speed integrals and the energy terms.
fn coast_rows(s: &Scenario, t: &[f64], v: &[f64], d: &[f64], coast: &[(usize, usize)]) -> Coasting {
    let m = s.vehicle.mass_kg;
    let res = &s.vehicle.resistance;
    let h = |x: f64| s.track.sample_at(x).elevation_m;
    let mut out = Coasting {
        rows: Vec::new(),
        phases: coast.len(),
        time_s: 0.0,
        speed_lo_mps: f64::INFINITY,
        speed_hi_mps: 0.0,
    };
    for (j, &(a, b)) in coast.iter().enumerate() {
        out.time_s += t[b] - t[a];
        let (mut big_s, mut big_v, mut big_w, mut corner_j) = (0.0, 0.0, 0.0, 0.0);
        for k in a..=b {
            if k > a {
                let dt = t[k] - t[k - 1];
                let (v0, v1) = (v[k - 1], v[k]);
                big_s += 0.5 * (v0 + v1) * dt;
                big_v += 0.5 * (v0 * v0 + v1 * v1) * dt;
                big_w += 0.5 * (v0.powi(3) + v1.powi(3)) * dt;
                let kappa = s.track.sample_at(0.5 * (d[k - 1] + d[k])).curvature_1pm;
                let vm = 0.5 * (v0 + v1);
                corner_j += res.cornering_coeff(kappa, m) * vm.powi(5) * dt;
            }
            out.rows.push(CoastRow {
                phase: j,
                integrals: [big_s, big_v, big_w],
                energy_j: 0.5 * m * v[k] * v[k] + m * GRAVITY_MPS2 * (h(d[k]) - h(d[a])) + corner_j,
                speed_mps: v[k],
            });
            out.speed_lo_mps = out.speed_lo_mps.min(v[k]);
            out.speed_hi_mps = out.speed_hi_mps.max(v[k]);
        }
    }
    out
}

/// ½m·v² + climb + cornering = E₀ (per phase) − A·S − B·V − C·W, by weighted least
/// squares; the speed's noise is in ½m·v², with a spread ∝ v, so each row is
/// weighted by 1/v. A phase that does not follow the road load (a touch of the
/// brake, a gust) is dropped once. `None` where the system is singular.
fn fit_road_load(coast: &Coasting) -> Option<RoadLoad> {
    let weight = |r: &CoastRow| 1.0 / r.speed_mps.max(MIN_SPEED_MPS);
    let solve = |keep: &[bool]| {
        let used: Vec<&CoastRow> = coast.rows.iter().filter(|r| keep[r.phase]).collect();
        let phases: Vec<usize> = (0..coast.phases).filter(|&j| keep[j]).collect();
        let col = |j: usize| 3 + phases.iter().position(|&p| p == j).unwrap_or(0);
        let x = DMatrix::from_fn(used.len(), 3 + phases.len(), |i, c| {
            let r = used[i];
            if c < 3 {
                -r.integrals[c] * weight(r)
            } else if c == col(r.phase) {
                weight(r)
            } else {
                0.0
            }
        });
        let y = DVector::from_fn(used.len(), |i, _| {
            used[i].energy_j / used[i].speed_mps.max(MIN_SPEED_MPS)
        });
        least_squares(&x, &y).map(|(beta, se, r)| {
            // Residuals back in joules, with their phase.
            let res_j: Vec<(usize, f64)> = used
                .iter()
                .zip(r.iter())
                .map(|(u, e)| (u.phase, e * u.speed_mps.max(MIN_SPEED_MPS)))
                .collect();
            (beta, se, res_j)
        })
    };
    let rms = |r: &[(usize, f64)], j: Option<usize>| {
        let e: Vec<f64> = r
            .iter()
            .filter(|x| j.is_none_or(|j| x.0 == j))
            .map(|x| x.1)
            .collect();
        (e.iter().map(|x| x * x).sum::<f64>() / e.len().max(1) as f64).sqrt()
    };
    let mut keep = vec![true; coast.phases];
    let (_, _, r) = solve(&keep)?;
    let all = rms(&r, None);
    for (j, k) in keep.iter_mut().enumerate() {
        *k = rms(&r, Some(j)) <= 3.0 * all;
    }
    let outliers = keep.iter().filter(|k| !**k).count();
    let (beta, se, r) = solve(&keep)?;
    Some(RoadLoad {
        beta: [beta[0], beta[1], beta[2]],
        stderr: [se[0], se[1], se[2]],
        residual_rms_j: rms(&r, None),
        samples: r.len(),
        outliers,
    })
}

/// The drive's efficiency scale from the driving phases, only where the full torque
/// is flat (not where it falls off towards top speed): the logged speed's noise
/// would bias the scale there. `None` with fewer than two such samples.
fn fit_drive_scale(
    s: &Scenario,
    v: &[f64],
    p: &[f64],
    drive_runs: &[(usize, usize)],
) -> Option<DriveScale> {
    let torque = |v: f64| {
        s.powertrain
            .max_drive_torque_nm(s.vehicle.wheel_speed_radps(v.max(0.0)))
    };
    let flat =
        |v: f64| (torque(v + FLAT_DV_MPS) - torque(v - FLAT_DV_MPS)).abs() < FLAT_SHARE * torque(v);
    let drive: Vec<usize> = drive_runs
        .iter()
        .flat_map(|&(a, b)| a..=b)
        .filter(|&k| flat(v[k]))
        .collect();
    let (mut spp, mut sqq) = (0.0, 0.0);
    for &k in &drive {
        let q = full_drive_power_w(s, v[k]);
        spp += p[k] * q;
        sqq += q * q;
    }
    let n_drive = drive.len();
    if n_drive < 2 || sqq <= 0.0 {
        return None;
    }
    let inv_scale = spp / sqq;
    let ss: f64 = drive
        .iter()
        .map(|&k| (p[k] - inv_scale * full_drive_power_w(s, v[k])).powi(2))
        .sum();
    let inv_se = (ss / (n_drive as f64 - 1.0) / sqq).sqrt();
    let scale = 1.0 / inv_scale;
    Some(DriveScale {
        scale,
        stderr: inv_se * scale * scale,
        samples: n_drive,
    })
}

impl LapFit {
    /// `base` with the fitted road load (ratio 1, the cornering drag kept), drive
    /// efficiency and mass, validated.
    pub fn vehicle(&self, base: &Vehicle) -> Result<Vehicle, LapFitError> {
        let mut v = base.clone();
        v.mass_kg = self.mass_kg;
        v.resistance.a_n = self.a_n;
        v.resistance.b_n_per_mps = self.b_n_per_mps;
        v.resistance.c_n_per_mps2 = self.c_n_per_mps2;
        v.resistance.cornering_stiffness_n_per_rad = self.cornering_stiffness_n_per_rad;
        v.resistance.ratio = 1.0;
        // Fitted terms are measured: they no longer follow the mass or the air.
        v.resistance.rolling_coefficient = None;
        v.resistance.drag = None;
        v.drive_efficiency_scale = self.drive_efficiency_scale;
        for (what, value) in [
            ("A (a_n)", self.a_n),
            ("B (b_n_per_mps)", self.b_n_per_mps),
            ("C (c_n_per_mps2)", self.c_n_per_mps2),
        ] {
            if !(value.is_finite() && value >= 0.0) {
                return Err(LapFitError::OutOfDomain {
                    file: self.file.clone(),
                    what,
                    value,
                    why: "a road-load coefficient must be ≥ 0; the coasting may be too short or \
                          too narrow in speed, or the brake was used while coasting"
                        .into(),
                });
            }
        }
        v.validate(&self.file)
            .map_err(|e| LapFitError::OutOfDomain {
                file: self.file.clone(),
                what: "drive efficiency scale",
                value: self.drive_efficiency_scale,
                why: e.to_string(),
            })?;
        Ok(v)
    }
}
