//! Unit conversions at the edges (files, UI, CLI). Everything inside is SI:
//! m, s, kg, N, Nm, rad/s, W, J. Convert here and nowhere else.

/// Standard gravity in m/s².
pub const GRAVITY_MPS2: f64 = 9.81;

/// km/h → m/s.
#[inline]
pub fn kmh_to_mps(speed_kmh: f64) -> f64 {
    speed_kmh / 3.6
}

/// m/s → km/h.
#[inline]
pub fn mps_to_kmh(speed_mps: f64) -> f64 {
    speed_mps * 3.6
}

/// rpm → rad/s.
#[inline]
pub fn rpm_to_radps(speed_rpm: f64) -> f64 {
    speed_rpm * std::f64::consts::PI / 30.0
}

/// rad/s → rpm.
#[inline]
pub fn radps_to_rpm(speed_radps: f64) -> f64 {
    speed_radps * 30.0 / std::f64::consts::PI
}

/// J → kWh.
#[inline]
pub fn j_to_kwh(energy_j: f64) -> f64 {
    energy_j / 3.6e6
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trips() {
        assert!((mps_to_kmh(kmh_to_mps(30.0)) - 30.0).abs() < 1e-12);
        assert!((radps_to_rpm(rpm_to_radps(302.0)) - 302.0).abs() < 1e-12);
        assert!((kmh_to_mps(36.0) - 10.0).abs() < 1e-12);
        assert!((rpm_to_radps(30.0) - std::f64::consts::PI).abs() < 1e-12);
    }
}
