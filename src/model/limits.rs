//! The rules of one lap (paper Eq. 20–25): time limit, distance tolerance, the
//! strategy's resolution, the braking zone and the start drive-off.

use serde::{Deserialize, Serialize};

/// Race rules for one lap (paper Eq. 20–25).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Limits {
    /// Maximum lap time, s.
    pub lap_time_max_s: f64,
    /// The lap may end this much short of its length, m.
    pub distance_tolerance_m: f64,
    /// Strategy resolution: one decision per this many metres.
    pub segment_m: f64,
    /// Braking is allowed only in this last stretch of the lap, m.
    pub brake_zone_m: f64,
    /// The first segments that must drive (z = 1).
    pub start_drive_segments: usize,
}

impl Default for Limits {
    fn default() -> Self {
        Self {
            lap_time_max_s: 342.0,
            distance_tolerance_m: 3.0,
            segment_m: 10.0,
            brake_zone_m: 70.0,
            start_drive_segments: 4,
        }
    }
}
