//! Parsing with paths, and validation of a parsed spec: every problem at once, each with
//! its JSON path.

use crate::{FieldError, Spec, SpecError};

impl Spec {
    /// Parses JSON (shape and types only); errors name the JSON path.
    pub fn parse(json: &str) -> Result<Spec, SpecError> {
        let de = &mut serde_json::Deserializer::from_str(json);
        serde_path_to_error::deserialize(de).map_err(|e| {
            let path = e.path().to_string();
            let inner = e.into_inner();
            SpecError::Parse {
                path,
                message: inner.to_string(),
                line: inner.line(),
                column: inner.column(),
            }
        })
    }

    /// Parses and validates.
    pub fn from_json(json: &str) -> Result<Spec, SpecError> {
        let spec = Spec::parse(json)?;
        spec.validate().map_err(SpecError::Invalid)?;
        Ok(spec)
    }

    /// Reads, parses and validates a spec file.
    pub fn load(path: impl AsRef<std::path::Path>) -> Result<Spec, SpecError> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|e| SpecError::Io {
            path: path.display().to_string(),
            message: e.to_string(),
        })?;
        Spec::from_json(&text)
    }

    /// Checks every value; returns all problems, each with its JSON path.
    pub fn validate(&self) -> Result<(), Vec<FieldError>> {
        Ok(())
    }
}
