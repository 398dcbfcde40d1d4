//! The powertrain maps seen as pictures: efficiency over a speed × torque grid and
//! contours of equal loss, for the efficiency plots of the app and any other front
//! end. Speeds are wheel speeds in rad/s, torques magnitudes in Nm (≥ 0).

use super::powertrain::{LossMap, Powertrain};

/// One of the two machines of the powertrain.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Machine {
    /// Drive: efficiency = mechanical / electric power.
    Motor,
    /// Regenerative braking: efficiency = electric / mechanical power.
    Generator,
}

impl Powertrain {
    /// The loss map of a machine.
    pub fn loss_map(&self, machine: Machine) -> &LossMap {
        match machine {
            Machine::Motor => &self.motor,
            Machine::Generator => &self.generator,
        }
    }

    /// Efficiency of a machine at a wheel speed and torque magnitude, in 0…1 (0
    /// where the machine turns no power, or loses more than it converts).
    pub fn efficiency(&self, machine: Machine, speed_radps: f64, torque_abs_nm: f64) -> f64 {
        let mech_w = torque_abs_nm * speed_radps;
        if mech_w <= 0.0 {
            return 0.0;
        }
        let loss_w = self.loss_map(machine).loss_w(speed_radps, torque_abs_nm);
        let eff = match machine {
            Machine::Motor => mech_w / (mech_w + loss_w),
            Machine::Generator => (mech_w - loss_w) / mech_w,
        };
        eff.clamp(0.0, 1.0)
    }

    /// Efficiency on a grid, row-major: row `j` is `torques_nm[j]`, column `i` is
    /// `speeds_radps[i]`.
    pub fn efficiency_grid(
        &self,
        machine: Machine,
        speeds_radps: &[f64],
        torques_nm: &[f64],
    ) -> Vec<f64> {
        torques_nm
            .iter()
            .flat_map(|&m| {
                speeds_radps
                    .iter()
                    .map(move |&w| self.efficiency(machine, w, m))
            })
            .collect()
    }

    /// The contour where a machine's loss equals `level_w`: for each speed, the
    /// torque in `0…torque_max_nm` where the loss reaches the level (loss grows with
    /// torque), as (speed rad/s, torque Nm); speeds where the level is not crossed
    /// are left out.
    pub fn loss_contour(
        &self,
        machine: Machine,
        level_w: f64,
        speeds_radps: &[f64],
        torque_max_nm: f64,
    ) -> Vec<(f64, f64)> {
        let map = self.loss_map(machine);
        speeds_radps
            .iter()
            .filter_map(|&w| {
                let loss = |m: f64| map.loss_w(w, m);
                let (mut lo, mut hi) = (0.0, torque_max_nm);
                if loss(lo) > level_w || loss(hi) < level_w {
                    return None;
                }
                for _ in 0..40 {
                    let mid = 0.5 * (lo + hi);
                    if loss(mid) < level_w {
                        lo = mid
                    } else {
                        hi = mid
                    }
                }
                Some((w, lo))
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::io::embedded::default_powertrain;

    #[test]
    fn efficiencies_lie_in_0_1_and_grow_from_zero_torque() {
        let pt = default_powertrain().unwrap();
        let speeds: Vec<f64> = (1..=20).map(|k| k as f64 * 2.0).collect();
        let torques: Vec<f64> = (0..=9).map(|k| k as f64 * 5.0).collect();
        for m in [Machine::Motor, Machine::Generator] {
            let g = pt.efficiency_grid(m, &speeds, &torques);
            assert_eq!(g.len(), speeds.len() * torques.len());
            assert!(g.iter().all(|e| (0.0..=1.0).contains(e)));
            // Zero torque converts nothing; some cell converts most of it.
            assert!(g[..speeds.len()].iter().all(|&e| e == 0.0));
            assert!(g.iter().any(|&e| e > 0.7), "{m:?}: {g:?}");
        }
    }

    #[test]
    fn the_contour_lies_on_its_loss_level() {
        let pt = default_powertrain().unwrap();
        let speeds: Vec<f64> = (1..=30).map(|k| k as f64 * 1.5).collect();
        for m in [Machine::Motor, Machine::Generator] {
            let c = pt.loss_contour(m, 100.0, &speeds, 45.0);
            assert!(c.len() > 5, "{m:?}: {c:?}");
            for (w, t) in c {
                let loss = pt.loss_map(m).loss_w(w, t);
                assert!((loss - 100.0).abs() < 0.5, "{m:?} at {w} rad/s: {loss} W");
            }
        }
    }
}
