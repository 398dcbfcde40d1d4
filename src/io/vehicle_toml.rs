//! The vehicle file (TOML, `assets/vehicles/*.toml`): one table of fields, each
//! carrying its unit in its name; unknown fields are refused.

use crate::model::{ModelError, Vehicle};

impl Vehicle {
    /// Parses and validates a vehicle TOML; `source_name` is used in messages.
    pub fn from_toml(source_name: &str, text: &str) -> Result<Self, ModelError> {
        let vehicle: Vehicle = toml::from_str(text).map_err(|e| {
            ModelError::invalid(source_name, "TOML", e.to_string().trim_end().to_string())
        })?;
        vehicle.validate(source_name)?;
        Ok(vehicle)
    }
}
