//! The JSON input files: a braking-torque function (`torque_nm`, what
//! `optimize braking --save` writes) and a strategy (`z`, what
//! `optimize strategy --save` writes).

use serde::Deserialize;

use super::input::{parse_json, read_text};
use crate::model::ModelError;
use crate::model::scenario::BrakingTorque;
use crate::sim::{Action, Strategy};

impl BrakingTorque {
    /// Reads a torque file: JSON with a `torque_nm` array (what `optimize braking --save` writes).
    pub fn from_json(source_name: &str, text: &str) -> Result<Self, ModelError> {
        #[derive(Deserialize)]
        struct File {
            torque_nm: Vec<f64>,
        }
        let file: File = parse_json(source_name, text)?;
        Self::new(&file.torque_nm)
            .map_err(|e| ModelError::invalid(source_name, "torque_nm", e.to_string()))
    }

    /// Reads a torque file from disk.
    pub fn load(path: &std::path::Path) -> Result<Self, ModelError> {
        let text = read_text(path)?;
        Self::from_json(&path.display().to_string(), &text)
    }
}

impl Strategy {
    /// Reads a strategy file: JSON with a `z` array (what `optimize strategy --save` writes).
    pub fn from_json(source_name: &str, text: &str) -> Result<Self, ModelError> {
        #[derive(Deserialize)]
        struct File {
            z: Vec<f64>,
        }
        let file: File = parse_json(source_name, text)?;
        let z = Action::list_from_values(&file.z).map_err(|b| {
            ModelError::invalid(
                source_name,
                format!("field z, element {}", b.index),
                b.to_string(),
            )
        })?;
        Self::new(z).map_err(|e| ModelError::invalid(source_name, "field z", e.to_string()))
    }

    /// Reads a strategy file from disk.
    pub fn load(path: &std::path::Path) -> Result<Self, ModelError> {
        let text = read_text(path)?;
        Self::from_json(&path.display().to_string(), &text)
    }
}
