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
