//! Centreline geometry for building tracks: resampling a polyline at a fixed
//! spacing, and heading, curvature and grade from the samples. Used by the track
//! builder (examples/build_tracks.rs) and by track import.

use super::track::TrackPoint;

/// A raw centreline vertex, before resampling.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Vertex {
    pub x_m: f64,
    pub y_m: f64,
    pub elevation_m: f64,
    pub width_m: f64,
}

/// Resamples a polyline at (at most) `spacing_m` along its 2D arc length; the
/// spacing is adjusted so that the samples split the length into equal steps. The
/// first and the last vertex are kept.
pub fn resample(vertices: &[Vertex], spacing_m: f64) -> Vec<Vertex> {
    let mut cum = vec![0.0];
    for w in vertices.windows(2) {
        let d = (w[1].x_m - w[0].x_m).hypot(w[1].y_m - w[0].y_m);
        cum.push(cum[cum.len() - 1] + d);
    }
    let total = cum[cum.len() - 1];
    let n = (total / spacing_m).ceil().max(1.0) as usize;
    let mut out = Vec::with_capacity(n + 1);
    let mut j = 0;
    for k in 0..=n {
        let s = total * k as f64 / n as f64;
        while j + 2 < cum.len() && cum[j + 1] < s {
            j += 1;
        }
        let seg = cum[j + 1] - cum[j];
        let f = if seg > 0.0 {
            ((s - cum[j]) / seg).clamp(0.0, 1.0)
        } else {
            0.0
        };
        let (a, b) = (vertices[j], vertices[j + 1]);
        out.push(Vertex {
            x_m: a.x_m + (b.x_m - a.x_m) * f,
            y_m: a.y_m + (b.y_m - a.y_m) * f,
            elevation_m: a.elevation_m + (b.elevation_m - a.elevation_m) * f,
            width_m: a.width_m + (b.width_m - a.width_m) * f,
        });
    }
    out
}

/// Centred moving average over `half_window` samples each side; on a closed loop
/// the window wraps (the last sample must repeat the first), on an open one it shrinks
/// at the ends.
pub fn smooth(values: &[f64], half_window: usize, closed: bool) -> Vec<f64> {
    let n = values.len();
    if half_window == 0 || n < 3 {
        return values.to_vec();
    }
    let m = if closed { n - 1 } else { n }; // distinct samples
    (0..n)
        .map(|i| {
            let (mut sum, mut count) = (0.0, 0.0);
            for d in -(half_window as isize)..=(half_window as isize) {
                let k = i as isize + d;
                let idx = if closed {
                    Some(k.rem_euclid(m as isize) as usize)
                } else if k >= 0 && (k as usize) < n {
                    Some(k as usize)
                } else {
                    None
                };
                if let Some(idx) = idx {
                    sum += values[idx];
                    count += 1.0;
                }
            }
            sum / count
        })
        .collect()
}

/// Builds track samples from resampled vertices: s from the 2D chords, heading from
/// the chords (unwrapped), curvature = d(heading)/ds smoothed over
/// ±`curvature_half_window` samples, grade = dh/ds by central differences.
pub fn track_points(
    vertices: &[Vertex],
    closed: bool,
    curvature_half_window: usize,
) -> Vec<TrackPoint> {
    let n = vertices.len();
    let mut s = vec![0.0; n];
    for i in 1..n {
        s[i] = s[i - 1]
            + (vertices[i].x_m - vertices[i - 1].x_m).hypot(vertices[i].y_m - vertices[i - 1].y_m);
    }
    // Heading at each sample from the neighbouring chords.
    let chord_heading = |i: usize| {
        let (a, b) = (vertices[i], vertices[i + 1]);
        (b.y_m - a.y_m).atan2(b.x_m - a.x_m)
    };
    let mut heading = vec![0.0; n];
    for (i, h) in heading.iter_mut().enumerate() {
        let (prev, next) = if i == 0 {
            (
                if closed {
                    chord_heading(n - 2)
                } else {
                    chord_heading(0)
                },
                chord_heading(0),
            )
        } else if i == n - 1 {
            (
                chord_heading(n - 2),
                if closed {
                    chord_heading(0)
                } else {
                    chord_heading(n - 2)
                },
            )
        } else {
            (chord_heading(i - 1), chord_heading(i))
        };
        *h = prev + wrap_pi(next - prev) / 2.0;
    }
    for i in 1..n {
        heading[i] = heading[i - 1] + wrap_pi(heading[i] - heading[i - 1]);
    }
    let neighbours = |i: usize| {
        if i == 0 {
            (0, 1)
        } else if i == n - 1 {
            (n - 2, n - 1)
        } else {
            (i - 1, i + 1)
        }
    };
    let mut raw_curv: Vec<f64> = (0..n)
        .map(|i| {
            let (a, b) = neighbours(i);
            (heading[b] - heading[a]) / (s[b] - s[a])
        })
        .collect();
    if closed {
        // The wrapped ends: use the chords around the start line.
        let k = (wrap_pi(chord_heading(0) - chord_heading(n - 2)))
            / ((s[1] - s[0]) + (s[n - 1] - s[n - 2]))
            * 2.0;
        raw_curv[0] = k;
        raw_curv[n - 1] = k;
    }
    let curvature = smooth(&raw_curv, curvature_half_window, closed);
    let elevation: Vec<f64> = vertices.iter().map(|v| v.elevation_m).collect();
    (0..n)
        .map(|i| {
            let (a, b) = neighbours(i);
            TrackPoint {
                s_m: s[i],
                x_m: vertices[i].x_m,
                y_m: vertices[i].y_m,
                elevation_m: elevation[i],
                heading_rad: heading[i],
                curvature_1pm: curvature[i],
                grade: (elevation[b] - elevation[a]) / (s[b] - s[a]),
                width_m: vertices[i].width_m,
            }
        })
        .collect()
}

/// Wraps an angle to (−π, π].
pub fn wrap_pi(angle_rad: f64) -> f64 {
    use std::f64::consts::{PI, TAU};
    let a = (angle_rad + PI).rem_euclid(TAU) - PI;
    if a <= -PI { a + TAU } else { a }
}

/// Whether two non-adjacent segments of the polyline cross or touch (a
/// self-intersection: an end point on another segment counts); returns the
/// indices of the first such pair.
pub fn self_intersection(points: &[(f64, f64)], closed: bool) -> Option<(usize, usize)> {
    let n = points.len();
    if n < 4 {
        return None;
    }
    let segs = n - 1;
    let cross = |o: (f64, f64), a: (f64, f64), b: (f64, f64)| {
        (a.0 - o.0) * (b.1 - o.1) - (a.1 - o.1) * (b.0 - o.0)
    };
    for i in 0..segs {
        let (p1, p2) = (points[i], points[i + 1]);
        // Bounding-box prefilter keeps this O(n²) loop cheap enough for a few thousand samples.
        for j in (i + 2)..segs {
            if closed && i == 0 && j == segs - 1 {
                continue; // the closing neighbours share the start point
            }
            let (q1, q2) = (points[j], points[j + 1]);
            if p1.0.max(p2.0) < q1.0.min(q2.0)
                || q1.0.max(q2.0) < p1.0.min(p2.0)
                || p1.1.max(p2.1) < q1.1.min(q2.1)
                || q1.1.max(q2.1) < p1.1.min(p2.1)
            {
                continue;
            }
            let (d1, d2) = (cross(q1, q2, p1), cross(q1, q2, p2));
            let (d3, d4) = (cross(p1, p2, q1), cross(p1, p2, q2));
            // A proper crossing, or an end point on the other segment (a touch:
            // the road would run into itself there). The bounding boxes overlap,
            // so a collinear end point lies within the other segment's extent
            // only if `within` says so.
            let within = |o: (f64, f64), a: (f64, f64), b: (f64, f64)| {
                o.0 >= a.0.min(b.0)
                    && o.0 <= a.0.max(b.0)
                    && o.1 >= a.1.min(b.1)
                    && o.1 <= a.1.max(b.1)
            };
            let proper = d1 * d2 < 0.0 && d3 * d4 < 0.0;
            let touch = (d1 == 0.0 && within(p1, q1, q2))
                || (d2 == 0.0 && within(p2, q1, q2))
                || (d3 == 0.0 && within(q1, p1, p2))
                || (d4 == 0.0 && within(q2, p1, p2));
            if proper || touch {
                return Some((i, j));
            }
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    fn circle(radius_m: f64, n: usize) -> Vec<Vertex> {
        (0..=n)
            .map(|k| {
                let a = std::f64::consts::TAU * k as f64 / n as f64;
                Vertex {
                    x_m: radius_m * a.cos(),
                    y_m: radius_m * a.sin(),
                    elevation_m: 0.0,
                    width_m: 10.0,
                }
            })
            .collect()
    }

    #[test]
    fn circle_has_constant_curvature_and_no_crossing() {
        let v = resample(&circle(50.0, 3600), 1.0);
        let pts = track_points(&v, true, 2);
        let len = pts.last().unwrap().s_m;
        assert!(
            (len - std::f64::consts::TAU * 50.0).abs() < 0.1,
            "length {len}"
        );
        for p in &pts {
            assert!(
                (p.curvature_1pm - 0.02).abs() < 2e-4,
                "curvature {}",
                p.curvature_1pm
            );
        }
        let xy: Vec<_> = pts.iter().map(|p| (p.x_m, p.y_m)).collect();
        assert_eq!(self_intersection(&xy, true), None);
        assert!(
            v.windows(2)
                .all(|w| (w[1].x_m - w[0].x_m).hypot(w[1].y_m - w[0].y_m) <= 1.0)
        );
    }

    /// Independent answer: an open track of a 100 m flat straight and then a
    /// quarter circle of 50 m radius climbing at 2 %: its last sample lies on the
    /// arc, so its grade is 0.02 (a one-sided difference at the end) and its
    /// curvature near 1/50 m.
    #[test]
    fn an_open_track_ends_with_the_curvature_and_grade_of_its_last_stretch() {
        let mut v: Vec<Vertex> = (0..100)
            .map(|k| Vertex {
                x_m: f64::from(k) - 100.0,
                y_m: 0.0,
                elevation_m: 0.0,
                width_m: 10.0,
            })
            .collect();
        for k in 0..=90 {
            let a = std::f64::consts::FRAC_PI_2 * f64::from(k) / 90.0;
            v.push(Vertex {
                x_m: 50.0 * a.sin(),
                y_m: 50.0 - 50.0 * a.cos(),
                elevation_m: 0.02 * 50.0 * a,
                width_m: 10.0,
            });
        }
        let pts = track_points(&resample(&v, 1.0), false, 2);
        let last = pts.last().unwrap();
        // (The curvature's end is one-sided: half a chord's turn at the last
        // sample, averaged over the smoothing window.)
        assert!(
            last.curvature_1pm > 0.01 && last.curvature_1pm < 0.021,
            "{}",
            last.curvature_1pm
        );
        assert!((last.grade - 0.02).abs() < 1e-3, "{}", last.grade);
        let first = pts[0];
        assert!(first.curvature_1pm.abs() < 1e-9 && first.grade.abs() < 1e-9);
    }

    /// Independent answer, by hand: a path that dips to touch its first segment at
    /// one point and leaves again touches itself, and so does one with any end
    /// point of a segment on another; one that stops 1 mm short, that runs on
    /// along the same line without overlapping, or whose segment's line alone
    /// meets another segment, does not.
    #[test]
    fn a_path_that_touches_itself_at_a_point_intersects() {
        let dip = |y_m: f64| vec![(0.0, 0.0), (10.0, 0.0), (10.0, 8.0), (5.0, y_m), (0.0, 8.0)];
        assert_eq!(self_intersection(&dip(0.0), false), Some((0, 2)));
        assert_eq!(self_intersection(&dip(0.001), false), None);
        assert_eq!(self_intersection(&dip(-1.0), false), Some((0, 2)));
        // Through the line at a vertex: down to it and on below it.
        let through = [
            (0.0, 0.0),
            (10.0, 0.0),
            (10.0, 8.0),
            (5.0, 0.0),
            (5.0, -5.0),
        ];
        assert_eq!(self_intersection(&through, false), Some((0, 2)));
        // Collinear, end to end with a gap: no overlap.
        let line = [(0.0, 0.0), (1.0, 0.0), (2.0, 0.0), (5.0, 0.0), (6.0, 0.0)];
        assert_eq!(self_intersection(&line, false), None);
        // An end point on the first segment's line but past its end, with the
        // boxes overlapping: no touch.
        let beyond = [
            (0.0, 0.0),
            (10.0, 0.0),
            (13.0, -2.0),
            (12.0, 0.0),
            (8.0, 5.0),
        ];
        assert_eq!(self_intersection(&beyond, false), None);
        // The last segment's line cuts the first segment, but it stops short of it:
        // one of the two straddles is not a crossing.
        let short = [
            (0.0, 0.0),
            (10.0, 10.0),
            (12.0, 4.0),
            (10.0, 0.0),
            (7.0, 2.0),
        ];
        assert_eq!(self_intersection(&short, false), None);
        // And the other way: the first segment's line cuts the last segment
        // beyond the first segment's end.
        let past_end = [(0.0, 0.0), (3.0, 3.0), (2.0, 5.0), (5.0, 1.0)];
        assert_eq!(self_intersection(&past_end, false), None);
        // Each end point of either segment on the other, alone: the first
        // segment's start, its end, the later segment's start (the path doubled
        // back along itself), its end (as in the dip).
        let start_on = [
            (0.0, 0.0),
            (10.0, 0.0),
            (10.0, 5.0),
            (0.0, 5.0),
            (0.0, -5.0),
        ];
        assert_eq!(self_intersection(&start_on, false), Some((0, 3)));
        let end_on = [
            (0.0, 0.0),
            (10.0, 0.0),
            (14.0, 3.0),
            (10.0, 6.0),
            (10.0, -6.0),
        ];
        assert_eq!(self_intersection(&end_on, false), Some((0, 3)));
        let doubled = [(0.0, 0.0), (10.0, 0.0), (5.0, 0.0), (5.0, 5.0)];
        assert_eq!(self_intersection(&doubled, false), Some((0, 2)));
        let back = [(0.0, 0.0), (4.0, 0.0), (4.0, 1.0), (3.0, 0.0), (2.0, 0.0)];
        assert_eq!(self_intersection(&back, false), Some((0, 2)));
    }

    #[test]
    fn figure_eight_crosses() {
        let pts: Vec<(f64, f64)> = (0..=200)
            .map(|k| {
                let t = std::f64::consts::TAU * k as f64 / 200.0 + 0.013;
                (t.sin() * 100.0, (2.0 * t).sin() * 50.0)
            })
            .collect();
        assert!(self_intersection(&pts, true).is_some());
    }
}
