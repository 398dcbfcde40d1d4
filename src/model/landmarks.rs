//! Landmarks a driver knows a lap by: the turns of the circuit, found from the
//! centreline's curvature and numbered from the start line (T1, T2, …); a place
//! between two turns is named by the turn before it ("after T3"). The briefing
//! names every instruction by them and numbers the turns on its map.
//!
//! A turn is where the curvature, averaged over [`SMOOTHING_M`] either side, bends
//! tighter than [`TURN_RADIUS_M`]; bends closer than [`MERGE_GAP_M`] are one turn
//! (a chicane), and bends shorter than [`MIN_TURN_M`] are kinks, not turns. These are
//! choices, not data: tracks/README.md writes them down.

use super::track::Track;

/// Half-width of the curvature's moving average, m.
pub const SMOOTHING_M: f64 = 15.0;
/// A bend tighter than this radius is a turn, m.
pub const TURN_RADIUS_M: f64 = 120.0;
/// Bends closer than this are one turn, m.
pub const MERGE_GAP_M: f64 = 40.0;
/// Bends shorter than this are not turns, m.
pub const MIN_TURN_M: f64 = 15.0;

/// A turn of the circuit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Turn {
    /// 1-based, from the start line.
    pub number: usize,
    pub from_m: f64,
    pub to_m: f64,
    /// Where it bends tightest, m, and its radius there, m.
    pub apex_m: f64,
    pub radius_m: f64,
    /// Whether it turns left.
    pub left: bool,
}

/// The turns of `track`, in order.
pub fn turns(track: &Track) -> Vec<Turn> {
    let pts = &track.points;
    if pts.len() < 2 {
        return Vec::new();
    }
    // Prefix sums of curvature × ds give the moving average in O(n).
    let mut acc = vec![0.0; pts.len()];
    for i in 1..pts.len() {
        let ds = pts[i].s_m - pts[i - 1].s_m;
        acc[i] = acc[i - 1] + 0.5 * (pts[i].curvature_1pm + pts[i - 1].curvature_1pm) * ds;
    }
    let at = |s: f64| {
        let i = pts.partition_point(|p| p.s_m < s).min(pts.len() - 1);
        acc[i]
    };
    let smoothed: Vec<f64> = pts
        .iter()
        .map(|p| {
            let (a, b) = (
                (p.s_m - SMOOTHING_M).max(0.0),
                (p.s_m + SMOOTHING_M).min(pts[pts.len() - 1].s_m),
            );
            if b > a {
                (at(b) - at(a)) / (b - a)
            } else {
                0.0
            }
        })
        .collect();
    let mut bends: Vec<(usize, usize)> = Vec::new();
    let mut start = None;
    for (i, k) in smoothed.iter().enumerate() {
        let tight = k.abs() > 1.0 / TURN_RADIUS_M;
        match (tight, start) {
            (true, None) => start = Some(i),
            (false, Some(a)) => {
                bends.push((a, i - 1));
                start = None;
            }
            _ => {}
        }
    }
    if let Some(a) = start {
        bends.push((a, pts.len() - 1));
    }
    // Merge close bends of the same hand or not (a chicane is one landmark).
    let mut merged: Vec<(usize, usize)> = Vec::new();
    for b in bends {
        match merged.last_mut() {
            Some(m) if pts[b.0].s_m - pts[m.1].s_m < MERGE_GAP_M => m.1 = b.1,
            _ => merged.push(b),
        }
    }
    merged
        .into_iter()
        .filter(|(a, b)| pts[*b].s_m - pts[*a].s_m >= MIN_TURN_M)
        .enumerate()
        .map(|(n, (a, b))| {
            let apex = (a..=b)
                .max_by(|&i, &j| smoothed[i].abs().total_cmp(&smoothed[j].abs()))
                .unwrap_or(a);
            Turn {
                number: n + 1,
                from_m: pts[a].s_m,
                to_m: pts[b].s_m,
                apex_m: pts[apex].s_m,
                radius_m: 1.0 / smoothed[apex].abs().max(1e-9),
                left: smoothed[apex] > 0.0,
            }
        })
        .collect()
}

/// Where `s_m` (within the lap) is, in a driver's words: "T3" (in it), "after T3",
/// "before T1" (on the way to the first turn); "straight" on a track with no turn.
pub fn place(turns: &[Turn], s_m: f64) -> String {
    if let Some(t) = turns.iter().find(|t| (t.from_m..=t.to_m).contains(&s_m)) {
        return format!("T{}", t.number);
    }
    match turns.iter().rev().find(|t| t.to_m < s_m) {
        Some(t) => format!("after T{}", t.number),
        None => turns
            .first()
            .map_or("straight".into(), |t| format!("before T{}", t.number)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::track::TrackPoint;

    /// An open track sampled every metre: straight to 200 m, an arc of signed
    /// curvature `k_1pm` to 300 m, straight to 500 m. Only the curvature matters here.
    fn arc_track(k_1pm: f64) -> Track {
        let points = (0..=500)
            .map(|i| {
                let s_m = f64::from(i);
                TrackPoint {
                    s_m,
                    x_m: s_m,
                    y_m: 0.0,
                    elevation_m: 0.0,
                    heading_rad: 0.0,
                    curvature_1pm: if (200.0..=300.0).contains(&s_m) {
                        k_1pm
                    } else {
                        0.0
                    },
                    grade: 0.0,
                    width_m: 10.0,
                }
            })
            .collect();
        Track {
            name: "arc".into(),
            closed: false,
            source: String::new(),
            points,
            geo: None,
        }
    }

    /// Independent answer. The trapezoidal integral puts the arc's curvature step
    /// half a sample outside its end points, at 199.5 and 300.5 m. The moving average
    /// over ±S of a step of height k is k × overlap / 2S, so it exceeds 1/R where the
    /// overlap exceeds 2S/(kR): 10 m for a 40 m arc. The turn runs from the first
    /// sample past 199.5 − S + 10 = 194.5 m to the last before 300.5 + S − 10 =
    /// 305.5 m, and its middle is the full curvature.
    #[test]
    fn an_arc_is_one_turn_where_its_moving_average_crosses_the_threshold() {
        for (k_1pm, left) in [(1.0 / 40.0, true), (-1.0 / 40.0, false)] {
            let found = turns(&arc_track(k_1pm));
            assert_eq!(found.len(), 1, "{found:?}");
            let t = found[0];
            let overlap_m = 2.0 * SMOOTHING_M / (k_1pm.abs() * TURN_RADIUS_M);
            let (from_m, to_m) = (
                199.5 - SMOOTHING_M + overlap_m,
                300.5 + SMOOTHING_M - overlap_m,
            );
            assert!(
                t.from_m > from_m && t.from_m <= from_m + 1.0,
                "{t:?} from {from_m}"
            );
            assert!(t.to_m < to_m && t.to_m >= to_m - 1.0, "{t:?} to {to_m}");
            assert!((200.0..=300.0).contains(&t.apex_m), "{t:?}");
            assert!((t.radius_m - 40.0).abs() < 1e-9, "{t:?}");
            assert_eq!((t.number, t.left), (1, left));
            assert_eq!(place(&found, 250.0), "T1");
            assert_eq!(place(&found, 100.0), "before T1");
            assert_eq!(place(&found, 400.0), "after T1");
        }
        // A gentler arc than the threshold is no turn; the place is then the straight.
        let none = turns(&arc_track(1.0 / 200.0));
        assert!(none.is_empty(), "{none:?}");
        assert_eq!(place(&none, 250.0), "straight");
    }

    #[test]
    fn assen_has_its_turns_numbered_in_order() {
        let t = Track::default_track();
        let found = turns(&t);
        assert!(
            (4..=20).contains(&found.len()),
            "{} turns: {found:?}",
            found.len()
        );
        for w in found.windows(2) {
            assert!(w[0].to_m + MERGE_GAP_M <= w[1].from_m);
            assert_eq!(w[0].number + 1, w[1].number);
        }
        assert!(found.iter().all(|t| t.radius_m < TURN_RADIUS_M));
        let first = found[0];
        assert_eq!(place(&found, first.apex_m), "T1");
        assert_eq!(place(&found, first.to_m + 1.0).as_str(), "after T1");
        assert_eq!(
            place(&found, 0.0),
            if first.from_m > 0.0 {
                "before T1"
            } else {
                "T1"
            }
        );
    }
}
