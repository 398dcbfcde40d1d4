//! What the driver does: a strategy, one [`Action`] per strategy segment of the
//! race, and how the brake acts ([`BrakeMode`]). A strategy's values are private:
//! every one is built through [`Strategy::new`] or [`Strategy::from_z`], which check
//! them.

use serde::{Deserialize, Serialize};

pub use crate::model::Action;
use crate::model::ModelError;

/// How z = −1 brakes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Hash)]
#[serde(rename_all = "lowercase")]
pub enum BrakeMode {
    /// Generator mode with the scenario's braking-torque function.
    Regenerative,
    /// Friction brake at the vehicle's constant deceleration, nothing recovered
    /// (the paper's reference model).
    Hydraulic,
}

impl BrakeMode {
    /// Regenerative when `regen` is on, else the hydraulic reference.
    pub fn with_regen(regen: bool) -> Self {
        if regen {
            BrakeMode::Regenerative
        } else {
            BrakeMode::Hydraulic
        }
    }
}

/// A driving strategy: one action per `segment_m` metres of the race.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct Strategy {
    z: Vec<Action>,
}

impl Strategy {
    /// A strategy of at least one action.
    pub fn new(z: Vec<Action>) -> Result<Self, ModelError> {
        if z.is_empty() {
            return Err(ModelError::parameter(
                "strategy",
                "expected at least one value",
            ));
        }
        Ok(Self { z })
    }

    /// A strategy from the paper's values (−1 brake, 0 coast, 1 drive).
    pub fn from_z(values: &[i8]) -> Result<Self, ModelError> {
        let z = Action::list_from_values(values)
            .map_err(|b| ModelError::parameter("strategy", format!("z[{}]: {b}", b.index)))?;
        Self::new(z)
    }

    /// The same action over `n` segments.
    pub fn uniform(action: Action, n: usize) -> Self {
        Self {
            z: vec![action; n.max(1)],
        }
    }

    /// The actions, one per segment.
    pub fn actions(&self) -> &[Action] {
        &self.z
    }

    pub fn into_actions(self) -> Vec<Action> {
        self.z
    }

    /// Number of segments.
    pub fn len(&self) -> usize {
        self.z.len()
    }

    /// Never true: a strategy has at least one action.
    pub fn is_empty(&self) -> bool {
        self.z.is_empty()
    }
}
