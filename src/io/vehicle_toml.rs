//! The vehicle file (TOML, `assets/vehicles/*.toml`): one table of fields, each
//! carrying its unit in its name; unknown fields are refused, and every missing or
//! invalid field is named at once.

use crate::model::vehicle_file::VehicleFile;
use crate::model::{ModelError, Vehicle};

impl Vehicle {
    /// Parses and validates a vehicle TOML; `source_name` is used in messages.
    pub fn from_toml(source_name: &str, text: &str) -> Result<Self, ModelError> {
        let file: VehicleFile = toml::from_str(text).map_err(|e| {
            ModelError::invalid(source_name, "TOML", e.to_string().trim_end().to_string())
        })?;
        file.resolve()
            .map_err(|problems| match problems.as_slice() {
                [one] => ModelError::invalid(source_name, one.field.clone(), one.message.clone()),
                _ => ModelError::Fields {
                    source_name: source_name.to_string(),
                    problems,
                },
            })
    }
}
