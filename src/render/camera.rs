//! Cameras: orbit (yaw / pitch / distance about a target), top-down map, and chase
//! behind the car. `world_from_view` conventions: right-handed, z up.

use glam::{Mat4, Vec3};

/// Which camera.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum CameraMode {
    Orbit,
    Top,
    Chase,
}

/// Camera parameters; what each mode uses is noted per field.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Camera {
    pub mode: CameraMode,
    /// Orbit: heading of the eye around the target, rad (0 = looking from the east).
    pub yaw_rad: f32,
    /// Orbit: elevation angle of the eye, rad.
    pub pitch_rad: f32,
    /// Orbit: eye distance from the target, m.
    pub distance_m: f32,
    /// Orbit: look-at point offset from the scene centre, m (pan).
    pub pan_m: Vec3,
    /// Orbit: look at the car instead of the lap's centre (plus the pan).
    pub follow_car: bool,
    /// Orbit and chase: vertical field of view, rad.
    pub fov_y_rad: f32,
}

impl Camera {
    /// Sensible defaults for each mode.
    pub fn new(mode: CameraMode) -> Self {
        Self {
            mode,
            yaw_rad: (-120f32).to_radians(),
            pitch_rad: 34f32.to_radians(),
            distance_m: 1150.0,
            pan_m: Vec3::ZERO,
            follow_car: false,
            fov_y_rad: 40f32.to_radians(),
        }
    }

    /// The view-projection matrix for a frame. `centre` and `half_extent` bound the
    /// lap (top view), `car` is the car's position and heading.
    pub fn view_proj(
        &self,
        aspect: f32,
        centre: Vec3,
        half_extent: (f32, f32),
        car: (Vec3, f32),
    ) -> (Mat4, Vec3) {
        match self.mode {
            CameraMode::Orbit => {
                let target = if self.follow_car { car.0 } else { centre } + self.pan_m;
                let dir = Vec3::new(
                    self.pitch_rad.cos() * self.yaw_rad.cos(),
                    self.pitch_rad.cos() * self.yaw_rad.sin(),
                    self.pitch_rad.sin(),
                );
                let eye = target + dir * self.distance_m;
                let view = Mat4::look_at_rh(eye, target, Vec3::Z);
                let proj = Mat4::perspective_rh(self.fov_y_rad, aspect, 2.0, 20_000.0);
                (proj * view, eye)
            }
            CameraMode::Top => {
                // Fit the lap's bounding box with a 12 % margin at any aspect ratio
                // (room for the ribbon and the labels drawn on a map).
                let (hx, hy) = (half_extent.0 * 1.12, half_extent.1 * 1.12);
                let (w, h) = if hx / hy > aspect {
                    (hx, hx / aspect)
                } else {
                    (hy * aspect, hy)
                };
                let eye = centre + Vec3::new(0.0, 0.0, 3000.0);
                let view = Mat4::look_at_rh(eye, centre, Vec3::Y);
                let proj = Mat4::orthographic_rh(-w, w, -h, h, 1.0, 10_000.0);
                (proj * view, eye)
            }
            CameraMode::Chase => {
                let (pos, heading) = car;
                let fwd = Vec3::new(heading.cos(), heading.sin(), 0.0);
                let eye = pos - fwd * 7.5 + Vec3::Z * 2.6;
                let target = pos + fwd * 10.0 + Vec3::Z * 0.3;
                let view = Mat4::look_at_rh(eye, target, Vec3::Z);
                let proj = Mat4::perspective_rh(55f32.to_radians(), aspect, 0.3, 8000.0);
                (proj * view, eye)
            }
        }
    }
}

impl Camera {
    /// The orbit distance, m, at which every point of `points` (relative to the
    /// look-at point) lies within `fill` of the view's half-width and half-height
    /// (e.g. 0.9), for this yaw, pitch and field of view at `aspect`; clamped to
    /// the zoom's range, 30 to 5000 m.
    pub fn fit_orbit_distance(&self, points: &[Vec3], aspect: f32, fill: f32) -> f32 {
        let fits = |d: f32| {
            let cam = Camera {
                mode: CameraMode::Orbit,
                distance_m: d,
                pan_m: Vec3::ZERO,
                follow_car: false,
                ..*self
            };
            let (vp, _) = cam.view_proj(aspect, Vec3::ZERO, (1.0, 1.0), (Vec3::ZERO, 0.0));
            points.iter().all(|p| {
                let c = vp * p.extend(1.0);
                c.w > 0.0 && (c.x / c.w).abs() <= fill && (c.y / c.w).abs() <= fill
            })
        };
        let (mut lo, mut hi) = (30.0f32, 5000.0f32);
        if fits(lo) {
            return lo;
        }
        if !fits(hi) {
            return hi;
        }
        for _ in 0..40 {
            let mid = 0.5 * (lo + hi);
            if fits(mid) {
                hi = mid;
            } else {
                lo = mid;
            }
        }
        hi
    }
}

/// Projects a world point to pixel coordinates (origin top-left); None if behind
/// the camera or outside the depth range.
pub fn project(view_proj: Mat4, world: Vec3, width: u32, height: u32) -> Option<(f32, f32)> {
    let clip = view_proj * world.extend(1.0);
    if clip.w <= 0.0 {
        return None;
    }
    let ndc = clip.truncate() / clip.w;
    if !(0.0..=1.0).contains(&ndc.z) {
        return None;
    }
    Some((
        (ndc.x * 0.5 + 0.5) * width as f32,
        (0.5 - ndc.y * 0.5) * height as f32,
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_fitted_orbit_frames_every_point() {
        let cam = Camera::new(CameraMode::Orbit);
        let pts: Vec<Vec3> = (0..40)
            .map(|i| {
                let a = i as f32 * 0.157;
                Vec3::new(600.0 * a.cos(), 350.0 * a.sin(), 0.0)
            })
            .collect();
        let aspect = 16.0 / 9.0;
        let d = cam.fit_orbit_distance(&pts, aspect, 0.9);
        let within = |d: f32, fill: f32| {
            let c = Camera {
                distance_m: d,
                ..cam
            };
            let (vp, _) = c.view_proj(aspect, Vec3::ZERO, (1.0, 1.0), (Vec3::ZERO, 0.0));
            pts.iter().all(|p| {
                let q = vp * p.extend(1.0);
                (q.x / q.w).abs() <= fill && (q.y / q.w).abs() <= fill
            })
        };
        assert!(within(d, 0.9 + 1e-4));
        assert!(!within(0.97 * d, 0.9), "the tightest such distance");
    }
}
