//! The verdict on one segment run of the DP: where it leaves the car (going on at
//! a speed, finished, failed, or going on after breaking a stop rule) and the
//! penalty it carries, judged by the rules ([`crate::sim::rules`]). The samples,
//! the table and the roll-outs all judge a run here.

use crate::model::Scenario;
use crate::sim::LapState;
use crate::sim::rules;

/// What any broken rule costs the DP on top of its penalty
/// ([`rules`](crate::sim::rules)), J-equivalent: above any lap energy difference,
/// yet finite, so the value function stays finite and interpolates across the
/// narrow bands of speeds that stop exactly in the 3 m window. Only strategies whose
/// re-run meets the rules are ever reported.
const FAIL_BASE_J: f64 = 2e4;

/// Where a segment run leaves the car.
#[derive(Clone, Copy)]
pub(super) enum Next {
    /// Continues at this speed into the next stage.
    Speed(f64),
    /// The race ended here within the rules.
    Done,
    /// The race ended here against the rules (stall, short stop, too fast at the
    /// line), with a penalty that grows with the violation (J-equivalent).
    Fail(f64),
    /// Continues at this speed after breaking a stop rule (stopped outside the
    /// stop box, or crossed the line), with a penalty on top of the cost to go.
    Penalized { speed_mps: f64, penalty_j: f64 },
}

impl Next {
    /// The penalty it carries, J-equivalent.
    pub fn penalty_j(self) -> f64 {
        match self {
            Next::Speed(_) | Next::Done => 0.0,
            Next::Fail(p) | Next::Penalized { penalty_j: p, .. } => p,
        }
    }

    /// The speed it continues at, if the race goes on.
    pub fn speed_mps(self) -> Option<f64> {
        match self {
            Next::Speed(v) | Next::Penalized { speed_mps: v, .. } => Some(v),
            Next::Done | Next::Fail(_) => None,
        }
    }
}

/// How a segment run from `before` to `after` ended, judged by the rules: `ended`
/// when the run came to rest inside it, `last_segment` when it is the race's last.
pub(super) fn judge(
    scenario: &Scenario,
    before: &LapState,
    after: &LapState,
    ended: bool,
    last_segment: bool,
) -> Next {
    let stop_penalty_j = rules::stop_fault_penalty_j(before, after);
    if stop_penalty_j > 0.0 {
        return if ended || last_segment {
            Next::Fail(FAIL_BASE_J + stop_penalty_j)
        } else {
            Next::Penalized {
                speed_mps: after.speed_mps,
                penalty_j: FAIL_BASE_J + stop_penalty_j,
            }
        };
    }
    if ended || last_segment {
        let penalty_j = rules::finish_penalty_j(scenario, after, ended);
        return if penalty_j > 0.0 {
            Next::Fail(FAIL_BASE_J + penalty_j)
        } else {
            Next::Done
        };
    }
    Next::Speed(after.speed_mps)
}
