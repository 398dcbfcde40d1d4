//! Tracks: the centreline samples (distance, position, elevation, heading,
//! curvature, grade, width) and the queries on them. Tracks are data, not code: the
//! file format is read in [`crate::io::track_csv`], the built-in tracks are embedded
//! by [`crate::io::embedded`], and the files in tracks/ are made by
//! `examples/build_tracks.rs` from tracks/source/.

use serde::Serialize;

use super::geo::Georef;

/// Largest allowed spacing between samples, m.
pub const MAX_SPACING_M: f64 = 1.0 + 1e-6;

/// Fewest samples a track may have.
pub const MIN_POINTS: usize = 10;

/// One sample of the centreline.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct TrackPoint {
    /// Distance from the start line along the centreline, m.
    pub s_m: f64,
    /// East, m (local frame).
    pub x_m: f64,
    /// North, m (local frame).
    pub y_m: f64,
    /// Elevation, m.
    pub elevation_m: f64,
    /// Direction of travel, rad, counter-clockwise from east.
    pub heading_rad: f64,
    /// Signed curvature, 1/m, positive = left turn.
    pub curvature_1pm: f64,
    /// dh/ds, dimensionless.
    pub grade: f64,
    /// Road width, m.
    pub width_m: f64,
}

/// A validated track.
#[derive(Debug, Clone, PartialEq)]
pub struct Track {
    pub name: String,
    /// Closed loop: the last sample repeats the first at s = length.
    pub closed: bool,
    /// Free-text provenance from the file's metadata.
    pub source: String,
    pub points: Vec<TrackPoint>,
    /// Where the local frame sits on the Earth, with every sample's latitude and
    /// longitude (built-in and GPX-imported tracks; `None` for local-only data).
    pub geo: Option<Georef>,
}

impl Track {
    /// Length along the centreline, m.
    pub fn length_m(&self) -> f64 {
        self.points[self.points.len() - 1].s_m
    }

    /// Lowest and highest elevation, m.
    pub fn elevation_range_m(&self) -> (f64, f64) {
        self.points
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| {
                (lo.min(p.elevation_m), hi.max(p.elevation_m))
            })
    }

    /// WGS84 latitude and longitude, deg, at distance `s_m` (interpolated between
    /// samples; `None` on a track without a geographic reference).
    pub fn lat_lon_at(&self, s_m: f64) -> Option<(f64, f64)> {
        let geo = self.geo.as_ref()?;
        let p = self.sample_at(s_m);
        let i = self
            .points
            .partition_point(|q| q.s_m <= p.s_m)
            .clamp(1, self.points.len() - 1);
        let (a, b) = (self.points[i - 1].s_m, self.points[i].s_m);
        let f = ((p.s_m - a) / (b - a)).clamp(0.0, 1.0);
        let (la, lb) = (geo.lat_lon_deg[i - 1], geo.lat_lon_deg[i]);
        Some((la.0 + (lb.0 - la.0) * f, la.1 + (lb.1 - la.1) * f))
    }

    /// The centreline sample interpolated at distance `s_m` (wrapped on closed tracks,
    /// clamped on open ones).
    pub fn sample_at(&self, s_m: f64) -> TrackPoint {
        let len = self.length_m();
        let s = if self.closed {
            s_m.rem_euclid(len)
        } else {
            s_m.clamp(0.0, len)
        };
        let i = self
            .points
            .partition_point(|p| p.s_m <= s)
            .clamp(1, self.points.len() - 1);
        let (a, b) = (self.points[i - 1], self.points[i]);
        let f = ((s - a.s_m) / (b.s_m - a.s_m)).clamp(0.0, 1.0);
        let lerp = |x: f64, y: f64| x + (y - x) * f;
        let mut dh = b.heading_rad - a.heading_rad;
        dh = (dh + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU) - std::f64::consts::PI;
        TrackPoint {
            s_m: s,
            x_m: lerp(a.x_m, b.x_m),
            y_m: lerp(a.y_m, b.y_m),
            elevation_m: lerp(a.elevation_m, b.elevation_m),
            heading_rad: a.heading_rad + dh * f,
            curvature_1pm: lerp(a.curvature_1pm, b.curvature_1pm),
            grade: lerp(a.grade, b.grade),
            width_m: lerp(a.width_m, b.width_m),
        }
    }
}
