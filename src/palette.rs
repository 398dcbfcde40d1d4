//! The one drive / coast / brake palette (and the stop and car colours) that the
//! renderer, the app's panels and the briefing all draw with, as sRGB bytes. No GPU
//! or UI types here: each front end converts these to its own colour type.

use crate::model::Action;

/// Driving at full torque.
pub const DRIVE_SRGB: [u8; 3] = [41, 199, 77];
/// Coasting.
pub const COAST_SRGB: [u8; 3] = [56, 140, 250];
/// Braking.
pub const BRAKE_SRGB: [u8; 3] = [235, 31, 36];
/// A mandatory stop.
pub const STOP_SRGB: [u8; 3] = [230, 140, 0];

/// The colour of an action.
pub fn action_srgb(action: Action) -> [u8; 3] {
    match action {
        Action::Drive => DRIVE_SRGB,
        Action::Coast => COAST_SRGB,
        Action::Brake => BRAKE_SRGB,
    }
}

/// An sRGB colour as the renderer's 0–1 floats (still sRGB-encoded, as the
/// renderer's colour constants have always been).
pub const fn unit_rgb(c: [u8; 3]) -> [f32; 3] {
    [
        c[0] as f32 / 255.0,
        c[1] as f32 / 255.0,
        c[2] as f32 / 255.0,
    ]
}

/// The efficiency scale's stops, 0 to 1 evenly spaced (Google's Turbo colour map,
/// the one the maps have always been drawn with): dark violet to dark red.
const EFFICIENCY_STOPS_SRGB: [[u8; 3]; 10] = [
    [48, 18, 59],
    [35, 106, 141],
    [30, 160, 140],
    [88, 200, 98],
    [164, 223, 39],
    [228, 223, 14],
    [250, 187, 13],
    [246, 135, 8],
    [213, 68, 2],
    [122, 4, 2],
];

/// The colour of an efficiency (0–1; clamped) on the maps and their colour bars:
/// interpolated between the scale's stops, so a value and the bar agree.
pub fn efficiency_srgb(efficiency: f64) -> [u8; 3] {
    let last = EFFICIENCY_STOPS_SRGB.len() - 1;
    let x = if efficiency.is_finite() {
        efficiency.clamp(0.0, 1.0) * last as f64
    } else {
        0.0
    };
    let i = (x.floor() as usize).min(last - 1);
    let t = x - i as f64;
    let (a, b) = (EFFICIENCY_STOPS_SRGB[i], EFFICIENCY_STOPS_SRGB[i + 1]);
    std::array::from_fn(|k| (a[k] as f64 + t * (b[k] as f64 - a[k] as f64)).round() as u8)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_efficiency_scale_runs_from_its_first_stop_to_its_last_and_clamps() {
        assert_eq!(efficiency_srgb(0.0), EFFICIENCY_STOPS_SRGB[0]);
        assert_eq!(efficiency_srgb(1.0), EFFICIENCY_STOPS_SRGB[9]);
        assert_eq!(efficiency_srgb(-0.5), efficiency_srgb(0.0));
        assert_eq!(efficiency_srgb(7.0), efficiency_srgb(1.0));
        assert_eq!(efficiency_srgb(f64::NAN), efficiency_srgb(0.0));
        // Half way between the second and third stops.
        assert_eq!(efficiency_srgb(1.5 / 9.0), [33, 133, 141]);
    }
}
