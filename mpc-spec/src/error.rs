//! Errors of parsing and validating a spec.

use std::fmt;

/// One problem with one field of a spec: where (the JSON path) and why.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct FieldError {
    /// JSON path of the offending field, e.g. `joints[2].motor_inertia`.
    pub path: String,
    /// What is wrong, e.g. `must be a finite number > 0, got -1`.
    pub message: String,
}

impl FieldError {
    pub fn new(path: impl Into<String>, message: impl Into<String>) -> Self {
        Self {
            path: path.into(),
            message: message.into(),
        }
    }
}

impl fmt::Display for FieldError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}: {}", self.path, self.message)
    }
}

/// Why a spec could not be used.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SpecError {
    /// The file is not JSON of the spec's shape (bad JSON, wrong type, unknown or missing
    /// field). `path` is the JSON path where the parser stopped.
    #[error("{path}: {message} (line {line}, column {column})")]
    Parse {
        path: String,
        message: String,
        line: usize,
        column: usize,
    },
    /// The JSON has the right shape but values are wrong; every problem is listed.
    #[error("{}", display_all(.0))]
    Invalid(Vec<FieldError>),
    /// The spec file could not be read.
    #[error("cannot read {path}: {message}")]
    Io { path: String, message: String },
}

fn display_all(errors: &[FieldError]) -> String {
    errors
        .iter()
        .map(ToString::to_string)
        .collect::<Vec<_>>()
        .join("\n")
}

impl SpecError {
    /// Every problem as (path, message), one per line when displayed.
    pub fn field_errors(&self) -> Vec<FieldError> {
        match self {
            SpecError::Parse {
                path,
                message,
                line,
                column,
            } => {
                vec![FieldError::new(
                    path.clone(),
                    format!("{message} (line {line}, column {column})"),
                )]
            }
            SpecError::Invalid(errors) => errors.clone(),
            SpecError::Io { path, message } => vec![FieldError::new(path.clone(), message.clone())],
        }
    }
}
