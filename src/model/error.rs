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
    #[error("{source_name}: {}", ProblemList(problems))]
    Fields {
        source_name: String,
        problems: Vec<FieldProblem>,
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

/// One thing wrong with a vehicle file: the field (dotted for tables) and why.
#[derive(Debug, Clone, PartialEq)]
pub struct FieldProblem {
    pub field: String,
    pub message: String,
}

impl std::fmt::Display for FieldProblem {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}: {}", self.field, self.message)
    }
}

/// Every problem of a file, one line each: "N problem(s):" then "  - field: why".
#[derive(Debug, Clone, PartialEq)]
pub struct ProblemList<'a>(pub &'a [FieldProblem]);

impl std::fmt::Display for ProblemList<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{} problem(s):", self.0.len())?;
        for p in self.0 {
            write!(f, "\n  - {p}")?;
        }
        Ok(())
    }
}
