//! The dense QP exchange format (qpsolvers convention, DESIGN.md "Dense QP exchange format").
//!
//! `{"P": [[..]], "q": [..], "G": [[..]], "h": [..], "A": [[..]], "b": [..], "lb": [..],
//! "ub": [..]}` means: minimize 1/2 x'Px + q'x subject to Gx <= h, Ax = b, lb <= x <= ub.
//! Matrices are dense and row-major; absent or null parts are empty; |v| >= 1e20 means
//! unbounded. An instance may carry a reference `"solution"` and free-form `"name"`/`"meta"`.

use serde::{Deserialize, Deserializer, Serialize};

/// Magnitude from which a bound counts as infinite.
pub const INFINITY_THRESHOLD: f64 = 1e20;

/// Why an exchange file could not be used.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ExchangeError {
    /// Not JSON of the format's shape; `path` is where the parser stopped.
    #[error("{path}: {message} (line {line}, column {column})")]
    Parse {
        path: String,
        message: String,
        line: usize,
        column: usize,
    },
    /// Well-formed JSON with inconsistent dimensions or values, e.g. `G[3]: has 5 entries,
    /// expected 7`.
    #[error("{field}: {message}")]
    Invalid { field: String, message: String },
}

fn invalid(field: impl Into<String>, message: impl Into<String>) -> ExchangeError {
    ExchangeError::Invalid {
        field: field.into(),
        message: message.into(),
    }
}

/// A reference solution carried by an instance.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct QpSolution {
    pub x: Vec<f64>,
    /// NaN (written as null) when there is no optimum.
    #[serde(deserialize_with = "null_as_nan")]
    pub objective: f64,
    /// "solved", "infeasible", ... (the kernel's status names).
    pub status: String,
}

/// One dense QP instance: minimize 1/2 x'Px + q'x s.t. Gx <= h, Ax = b, lb <= x <= ub.
#[allow(non_snake_case)]
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct QpFile {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub name: Option<String>,
    #[serde(default, deserialize_with = "null_as_empty")]
    pub P: Vec<Vec<f64>>,
    #[serde(
        default,
        deserialize_with = "null_as_empty",
        serialize_with = "ser_vec"
    )]
    pub q: Vec<f64>,
    #[serde(default, deserialize_with = "null_as_empty")]
    pub G: Vec<Vec<f64>>,
    #[serde(
        default,
        deserialize_with = "null_as_empty",
        serialize_with = "ser_vec"
    )]
    pub h: Vec<f64>,
    #[serde(default, deserialize_with = "null_as_empty")]
    pub A: Vec<Vec<f64>>,
    #[serde(
        default,
        deserialize_with = "null_as_empty",
        serialize_with = "ser_vec"
    )]
    pub b: Vec<f64>,
    #[serde(
        default,
        deserialize_with = "null_as_empty",
        serialize_with = "ser_vec"
    )]
    pub lb: Vec<f64>,
    #[serde(
        default,
        deserialize_with = "null_as_empty",
        serialize_with = "ser_vec"
    )]
    pub ub: Vec<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub solution: Option<QpSolution>,
    /// Free-form provenance (generator, seed, ...).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub meta: Option<serde_json::Value>,
}

fn null_as_empty<'de, D, T>(d: D) -> Result<Vec<T>, D::Error>
where
    D: Deserializer<'de>,
    T: Deserialize<'de>,
{
    Option::<Vec<T>>::deserialize(d).map(Option::unwrap_or_default)
}

fn null_as_nan<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    Option::<f64>::deserialize(d).map(|v| v.unwrap_or(f64::NAN))
}

/// Writes infinite entries as +-1e20 (JSON has no infinity; the format reads them back as
/// unbounded).
fn ser_vec<S: serde::Serializer>(v: &[f64], s: S) -> Result<S::Ok, S::Error> {
    use serde::ser::SerializeSeq;
    let mut seq = s.serialize_seq(Some(v.len()))?;
    for &x in v {
        let x = if x == f64::INFINITY {
            INFINITY_THRESHOLD
        } else if x == f64::NEG_INFINITY {
            -INFINITY_THRESHOLD
        } else {
            x
        };
        seq.serialize_element(&x)?;
    }
    seq.end()
}

/// The kernel's problem form: minimize 1/2 x'Hx + f'x s.t. lb <= x <= ub, l <= Ax <= u, with
/// H (n x n) and A (m x n) row-major; infinite sides are `f64::INFINITY` with sign.
#[allow(non_snake_case)]
#[derive(Debug, Clone, PartialEq)]
pub struct DenseQp {
    pub n: usize,
    pub m: usize,
    pub H: Vec<f64>,
    pub f: Vec<f64>,
    pub lb: Vec<f64>,
    pub ub: Vec<f64>,
    pub A: Vec<f64>,
    pub l: Vec<f64>,
    pub u: Vec<f64>,
}

fn normalize_bound(v: f64) -> f64 {
    if v >= INFINITY_THRESHOLD {
        f64::INFINITY
    } else if v <= -INFINITY_THRESHOLD {
        f64::NEG_INFINITY
    } else {
        v
    }
}

impl QpFile {
    /// Parses and validates (see [`QpFile::validate`]).
    pub fn from_json(text: &str) -> Result<QpFile, ExchangeError> {
        let de = &mut serde_json::Deserializer::from_str(text);
        let file: QpFile = serde_path_to_error::deserialize(de).map_err(|e| {
            let path = e.path().to_string();
            let inner = e.into_inner();
            ExchangeError::Parse {
                path,
                message: inner.to_string(),
                line: inner.line(),
                column: inner.column(),
            }
        })?;
        file.validate()?;
        Ok(file)
    }

    /// Pretty JSON of the instance (the writer of `mpc-codegen export`).
    pub fn to_json_pretty(&self) -> String {
        // Serialization of plain vectors and strings cannot fail; non-finite numbers are
        // written as null by serde_json.
        serde_json::to_string_pretty(self).unwrap_or_default()
    }

    /// Number of variables (the length of q).
    pub fn n(&self) -> usize {
        self.q.len()
    }

    /// Checks dimensions and values; the error names the first offending field.
    pub fn validate(&self) -> Result<(), ExchangeError> {
        let n = self.q.len();
        if self.P.len() != n {
            return Err(invalid(
                "P",
                format!("has {} rows, expected {n} (the length of q)", self.P.len()),
            ));
        }
        check_matrix("P", &self.P, n)?;
        for i in 0..n {
            for j in 0..i {
                let (a, b) = (self.P[i][j], self.P[j][i]);
                if (a - b).abs() > 1e-9 * (1.0 + a.abs().max(b.abs())) {
                    return Err(invalid(
                        format!("P[{i}][{j}]"),
                        format!("P is not symmetric: {a} vs P[{j}][{i}] = {b}"),
                    ));
                }
            }
        }
        check_finite("q", &self.q)?;
        check_matrix("G", &self.G, n)?;
        if self.h.len() != self.G.len() {
            return Err(invalid(
                "h",
                format!(
                    "has {} entries, expected {} (the rows of G)",
                    self.h.len(),
                    self.G.len()
                ),
            ));
        }
        for (i, &v) in self.h.iter().enumerate() {
            if v.is_nan() || v <= -INFINITY_THRESHOLD {
                return Err(invalid(
                    format!("h[{i}]"),
                    format!("must be a number > -1e20, got {v}"),
                ));
            }
        }
        check_matrix("A", &self.A, n)?;
        if self.b.len() != self.A.len() {
            return Err(invalid(
                "b",
                format!(
                    "has {} entries, expected {} (the rows of A)",
                    self.b.len(),
                    self.A.len()
                ),
            ));
        }
        for (i, &v) in self.b.iter().enumerate() {
            if !v.is_finite() || v.abs() >= INFINITY_THRESHOLD {
                return Err(invalid(
                    format!("b[{i}]"),
                    format!("must be finite, got {v}"),
                ));
            }
        }
        for (name, v, forbidden) in [("lb", &self.lb, 1.0), ("ub", &self.ub, -1.0)] {
            if !v.is_empty() && v.len() != n {
                return Err(invalid(
                    name,
                    format!("has {} entries, expected {n} (or none)", v.len()),
                ));
            }
            for (i, &x) in v.iter().enumerate() {
                if x.is_nan() || x * forbidden >= INFINITY_THRESHOLD {
                    return Err(invalid(
                        format!("{name}[{i}]"),
                        format!("must be a number, not {x}"),
                    ));
                }
            }
        }
        if let Some(s) = &self.solution
            && !s.x.is_empty()
            && s.x.len() != n
        {
            return Err(invalid(
                "solution.x",
                format!("has {} entries, expected {n}", s.x.len()),
            ));
        }
        Ok(())
    }

    /// The kernel's form: G rows become -inf <= Gx <= h, A rows b <= Ax <= b (after the G
    /// rows); absent bounds are infinite. Call on a validated file.
    pub fn to_dense(&self) -> DenseQp {
        let n = self.n();
        let m = self.G.len() + self.A.len();
        let mut H = Vec::with_capacity(n * n);
        for row in &self.P {
            H.extend_from_slice(row);
        }
        let mut A = Vec::with_capacity(m * n);
        let mut l = Vec::with_capacity(m);
        let mut u = Vec::with_capacity(m);
        for (row, &h) in self.G.iter().zip(&self.h) {
            A.extend_from_slice(row);
            l.push(f64::NEG_INFINITY);
            u.push(normalize_bound(h));
        }
        for (row, &b) in self.A.iter().zip(&self.b) {
            A.extend_from_slice(row);
            l.push(b);
            u.push(b);
        }
        let bound = |v: &Vec<f64>, default: f64| {
            if v.is_empty() {
                vec![default; n]
            } else {
                v.iter().map(|&x| normalize_bound(x)).collect()
            }
        };
        DenseQp {
            n,
            m,
            H,
            f: self.q.clone(),
            lb: bound(&self.lb, f64::NEG_INFINITY),
            ub: bound(&self.ub, f64::INFINITY),
            A,
            l,
            u,
        }
    }

    /// 1/2 x'Px + q'x.
    pub fn objective(&self, x: &[f64]) -> f64 {
        let mut v = 0.0;
        for (i, row) in self.P.iter().enumerate() {
            let px: f64 = row.iter().zip(x).map(|(a, b)| a * b).sum();
            v += x.get(i).copied().unwrap_or(0.0)
                * (0.5 * px + self.q.get(i).copied().unwrap_or(0.0));
        }
        v
    }
}

fn check_matrix(name: &str, rows: &[Vec<f64>], n: usize) -> Result<(), ExchangeError> {
    for (i, row) in rows.iter().enumerate() {
        if row.len() != n {
            return Err(invalid(
                format!("{name}[{i}]"),
                format!("has {} entries, expected {n}", row.len()),
            ));
        }
        check_finite(&format!("{name}[{i}]"), row)?;
    }
    Ok(())
}

fn check_finite(name: &str, v: &[f64]) -> Result<(), ExchangeError> {
    for (j, &x) in v.iter().enumerate() {
        if !x.is_finite() || x.abs() >= INFINITY_THRESHOLD {
            return Err(invalid(
                format!("{name}[{j}]"),
                format!("must be finite, got {x}"),
            ));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_and_dense_form() {
        let text = r#"{"P": [[2, 0], [0, 4]], "q": [1, -1], "G": [[1, 1]], "h": [3],
            "A": [[1, -1]], "b": [0.5], "lb": [-1e20, 0], "ub": null,
            "solution": {"x": [0.1, 0.2], "objective": 1.5, "status": "solved"}}"#;
        let f = QpFile::from_json(text).unwrap();
        let back = QpFile::from_json(&f.to_json_pretty()).unwrap();
        assert_eq!(f, back);
        let d = f.to_dense();
        assert_eq!((d.n, d.m), (2, 2));
        assert_eq!(d.H, vec![2.0, 0.0, 0.0, 4.0]);
        assert_eq!(d.A, vec![1.0, 1.0, 1.0, -1.0]);
        assert_eq!(d.l, vec![f64::NEG_INFINITY, 0.5]);
        assert_eq!(d.u, vec![3.0, 0.5]);
        assert_eq!(d.lb, vec![f64::NEG_INFINITY, 0.0]);
        assert_eq!(d.ub, vec![f64::INFINITY; 2]);
        // 1/2 (2*0.01 + 4*0.04) + 0.1 - 0.2 = 0.09 - 0.1
        assert!((f.objective(&[0.1, 0.2]) - (-0.01)).abs() < 1e-15);
    }

    #[test]
    fn infinite_bounds_and_missing_objective_round_trip() {
        let f = QpFile {
            P: vec![vec![1.0]],
            q: vec![0.0],
            G: vec![vec![1.0]],
            h: vec![f64::INFINITY],
            lb: vec![f64::NEG_INFINITY],
            ub: vec![2.0],
            solution: Some(QpSolution {
                x: vec![],
                objective: f64::NAN,
                status: "infeasible".into(),
            }),
            ..QpFile::default()
        };
        let back = QpFile::from_json(&f.to_json_pretty()).unwrap();
        assert_eq!(back.h, vec![1e20]);
        assert_eq!(back.lb, vec![-1e20]);
        assert!(back.solution.as_ref().unwrap().objective.is_nan());
        let d = back.to_dense();
        assert_eq!((d.u[0], d.lb[0]), (f64::INFINITY, f64::NEG_INFINITY));
    }

    #[test]
    fn errors_name_the_field() {
        let cases = [
            (
                r#"{"P": [[1, 0], [0, 1]], "q": [0, 0], "G": [[1, 2, 3]], "h": [1]}"#,
                "G[0]: has 3 entries, expected 2",
            ),
            (r#"{"P": [[1, 0]], "q": [0, 0]}"#, "P: has 1 rows"),
            (
                r#"{"P": [[1, 0], [0, 1]], "q": [0, 0], "G": [[1, 2]], "h": []}"#,
                "h: has 0 entries",
            ),
            (
                r#"{"P": [[1, 0], [0, 1]], "q": [0, 0], "lb": [0]}"#,
                "lb: has 1 entries",
            ),
            (
                r#"{"P": [[1, 2], [0, 1]], "q": [0, 0]}"#,
                "P[1][0]: P is not symmetric",
            ),
            (
                r#"{"P": [[1, 0], [0, 1]], "q": [0, "x"]}"#,
                "q[1]: invalid type",
            ),
            (
                r#"{"P": [[1, 0], [0, 1]], "q": [0, 1e30]}"#,
                "q[1]: must be finite",
            ),
        ];
        for (text, expected) in cases {
            let err = QpFile::from_json(text).unwrap_err().to_string();
            assert!(
                err.starts_with(expected),
                "{err:?} should start with {expected:?}"
            );
        }
    }
}
