//! Errors for everything that reads user input into the model: every message names
//! the source (file or field), the place (line, column) and what was expected.

use std::path::PathBuf;

/// An error while loading or validating model data.
#[derive(Debug, thiserror::Error)]
pub enum ModelError {
    /// The file could not be read at all.
    #[error("{path}: cannot read file: {source}")]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// A value in a file is wrong: `place` says where (line and column, or field).
    #[error("{source_name}: {place}: {message}")]
    Invalid {
        source_name: String,
        place: String,
        message: String,
    },
    /// Several fields of one file are missing or wrong: each line names one.
    #[error("{source_name}: {}", super::vehicle_file::ProblemList(problems))]
    Fields {
        source_name: String,
        problems: Vec<super::vehicle_file::FieldProblem>,
    },
    /// A value given on the command line or through the API is out of its domain.
    #[error("{field}: {message}")]
    Parameter { field: String, message: String },
    /// A track name that is neither built in nor a readable file.
    #[error("unknown track '{name}': expected one of {known} or a path to a track CSV file")]
    UnknownTrack { name: String, known: String },
}

impl ModelError {
    /// Shorthand for [`ModelError::Invalid`].
    pub fn invalid(
        source_name: &str,
        place: impl Into<String>,
        message: impl Into<String>,
    ) -> Self {
        Self::Invalid {
            source_name: source_name.to_string(),
            place: place.into(),
            message: message.into(),
        }
    }

    /// Shorthand for [`ModelError::Parameter`].
    pub fn parameter(field: &str, message: impl Into<String>) -> Self {
        Self::Parameter {
            field: field.to_string(),
            message: message.into(),
        }
    }
}

/// Checks that a value is finite, naming the field otherwise.
pub fn require_finite(source_name: &str, place: &str, value: f64) -> Result<f64, ModelError> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(ModelError::invalid(
            source_name,
            place,
            format!("expected a finite number, found {value}"),
        ))
    }
}

/// Checks that a value is finite and > 0.
pub fn require_positive(source_name: &str, place: &str, value: f64) -> Result<f64, ModelError> {
    let value = require_finite(source_name, place, value)?;
    if value > 0.0 {
        Ok(value)
    } else {
        Err(ModelError::invalid(
            source_name,
            place,
            format!("expected a positive number, found {value}"),
        ))
    }
}

/// Checks that a value is finite and ≥ 0.
pub fn require_non_negative(source_name: &str, place: &str, value: f64) -> Result<f64, ModelError> {
    let value = require_finite(source_name, place, value)?;
    if value >= 0.0 {
        Ok(value)
    } else {
        Err(ModelError::invalid(
            source_name,
            place,
            format!("expected a number ≥ 0, found {value}"),
        ))
    }
}
