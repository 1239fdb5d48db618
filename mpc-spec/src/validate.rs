//! Parsing with paths, and validation of a parsed spec: every problem at once, each with
//! its JSON path.

use std::collections::HashMap;

use crate::{Actuator, Cost, FieldError, Hardness, Spec, SpecError, TaskWeights};

/// Largest horizon accepted: the generated solver is unrolled at fixed size and the dense
/// condensed QP has (joints x steps)^2 Hessian entries, so longer horizons are a typo or a
/// job for a sparse solver, not for this generator.
pub const MAX_STEPS: usize = 200;

/// Upper bound on the unknown fields collected by [`Spec::from_json`] before it gives up.
const MAX_UNKNOWN_FIELDS: usize = 256;

impl Spec {
    /// Parses JSON (shape and types only); the error names the JSON path of the first
    /// problem (bad JSON, wrong type, unknown or missing field).
    pub fn parse(json: &str) -> Result<Spec, SpecError> {
        // serde accepts a struct written as an array of its values; for a spec that only
        // produces confusing errors, so an array is refused up front.
        let trimmed = json.trim_start();
        if trimmed.starts_with('[') {
            let before = &json[..json.len() - trimmed.len()];
            let line = before.matches('\n').count() + 1;
            let column = before.len() - before.rfind('\n').map_or(0, |i| i + 1) + 1;
            return Err(SpecError::Parse {
                path: ".".to_string(),
                message: "a spec must be a JSON object, got an array".to_string(),
                line,
                column,
            });
        }
        let de = &mut serde_json::Deserializer::from_str(json);
        serde_path_to_error::deserialize(de).map_err(|e| {
            // serde_path_to_error says `?` where no field was entered yet (e.g. at EOF).
            let path = match e.path().to_string() {
                p if p == "?" => ".".to_string(),
                p => p,
            };
            let inner = e.into_inner();
            let (line, column) = (inner.line(), inner.column());
            let message = inner.to_string();
            let location = format!(" at line {line} column {column}");
            SpecError::Parse {
                path,
                message: message
                    .strip_suffix(&location)
                    .unwrap_or(&message)
                    .to_string(),
                line,
                column,
            }
        })
    }

    /// Parses and validates. Unknown fields do not hide the other problems: when the only
    /// shape errors are unknown fields, every one of them is reported together with every
    /// validation error of the rest, as [`SpecError::Invalid`].
    pub fn from_json(json: &str) -> Result<Spec, SpecError> {
        let first = match Spec::parse(json) {
            Ok(spec) => return spec.validate().map(|()| spec).map_err(SpecError::Invalid),
            Err(e) => e,
        };
        if !matches!(&first, SpecError::Parse { message, .. } if is_unknown_field(message)) {
            return Err(first);
        }
        let Ok(mut value) = serde_json::from_str::<serde_json::Value>(json) else {
            return Err(first);
        };
        let mut errors = Vec::new();
        for _ in 0..MAX_UNKNOWN_FIELDS {
            match serde_path_to_error::deserialize::<_, Spec>(&value) {
                Ok(spec) => {
                    if let Err(more) = spec.validate() {
                        errors.extend(more);
                    }
                    break;
                }
                Err(e) => {
                    let message = e.inner().to_string();
                    let error = FieldError::new(e.path().to_string(), message.clone());
                    let removed = is_unknown_field(&message) && remove_field(&mut value, e.path());
                    errors.push(error);
                    if !removed {
                        break;
                    }
                }
            }
        }
        Err(SpecError::Invalid(errors))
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

    /// Checks every value; returns all problems, each with its JSON path, in the order of
    /// the spec's fields. A value that other checks depend on (`wrench_dim`, `base_dofs`,
    /// a contact's joint list) is reported once, not again through its consequences.
    pub fn validate(&self) -> Result<(), Vec<FieldError>> {
        let mut c = Checker::default();
        c.name(self);
        c.horizon(self);
        let (wrench_ok, base_ok) = c.dims(self);
        c.joints(self);
        c.contacts(self, wrench_ok);
        c.cost(&self.cost, base_ok.then_some(self.base_dofs));
        c.constraints(self);
        if c.errors.is_empty() {
            Ok(())
        } else {
            Err(c.errors)
        }
    }
}

fn is_unknown_field(message: &str) -> bool {
    message.starts_with("unknown field `")
}

/// Removes the object key that `path` ends in; false when the path leads elsewhere.
fn remove_field(value: &mut serde_json::Value, path: &serde_path_to_error::Path) -> bool {
    use serde_path_to_error::Segment;
    let segments: Vec<&Segment> = path.iter().collect();
    let Some((Segment::Map { key }, parents)) = segments.split_last() else {
        return false;
    };
    let mut at = value;
    for segment in parents {
        let next = match segment {
            Segment::Seq { index } => at.get_mut(*index),
            Segment::Map { key } => at.get_mut(key.as_str()),
            Segment::Enum { .. } | Segment::Unknown => None,
        };
        match next {
            Some(v) => at = v,
            None => return false,
        }
    }
    at.as_object_mut()
        .is_some_and(|object| object.remove(key.as_str()).is_some())
}

/// Formats a number for a message: plain for ordinary magnitudes, exponent otherwise, so a
/// `1e-300` does not print three hundred zeros.
fn num(x: f64) -> String {
    let a = x.abs();
    if x == 0.0 || (1e-4..1e15).contains(&a) || !x.is_finite() {
        format!("{x}")
    } else {
        format!("{x:e}")
    }
}

/// Rust keywords (strict and reserved, 2024 edition): the spec name becomes a module name.
const KEYWORDS: &[&str] = &[
    "as", "async", "await", "break", "const", "continue", "crate", "dyn", "else", "enum", "extern",
    "false", "fn", "for", "gen", "if", "impl", "in", "let", "loop", "match", "mod", "move", "mut",
    "pub", "ref", "return", "self", "static", "struct", "super", "trait", "true", "type", "unsafe",
    "use", "where", "while", "abstract", "become", "box", "do", "final", "macro", "override",
    "priv", "try", "typeof", "unsized", "virtual", "yield",
];

#[derive(Default)]
struct Checker {
    errors: Vec<FieldError>,
}

impl Checker {
    fn err(&mut self, path: impl Into<String>, message: impl Into<String>) {
        self.errors.push(FieldError::new(path, message));
    }

    fn positive(&mut self, path: impl Into<String>, x: f64) {
        if !(x.is_finite() && x > 0.0) {
            self.err(path, format!("must be a finite number > 0, got {}", num(x)));
        }
    }

    fn nonnegative(&mut self, path: impl Into<String>, x: f64) {
        if !(x.is_finite() && x >= 0.0) {
            self.err(
                path,
                format!("must be a finite number >= 0, got {}", num(x)),
            );
        }
    }

    fn name(&mut self, spec: &Spec) {
        let name = spec.name.as_str();
        let snake = name
            .bytes()
            .all(|b| b.is_ascii_lowercase() || b.is_ascii_digit() || b == b'_');
        if name.is_empty() {
            self.err(
                "name",
                "must not be empty: it names the generated module (a snake_case Rust identifier)",
            );
        } else if !snake || !name.as_bytes()[0].is_ascii_lowercase() {
            self.err(
                "name",
                format!(
                    "must be a snake_case Rust identifier (a lowercase letter, then lowercase \
                     letters, digits or '_'): it names the generated module, got {name:?}"
                ),
            );
        } else if KEYWORDS.contains(&name) {
            self.err(
                "name",
                format!("must not be a Rust keyword: it names the generated module, got {name:?}"),
            );
        }
    }

    fn horizon(&mut self, spec: &Spec) {
        let steps = spec.horizon.steps;
        if steps == 0 {
            self.err(
                "horizon.steps",
                "must be >= 1: the MPC needs at least one prediction interval, got 0",
            );
        } else if steps > MAX_STEPS {
            self.err(
                "horizon.steps",
                format!(
                    "must be <= {MAX_STEPS}: the solver is unrolled at fixed size and the \
                     condensed QP grows with (joints x steps)^2; lengthen dt instead, got {steps}"
                ),
            );
        }
        self.positive("horizon.dt", spec.horizon.dt);
    }

    /// Checks `wrench_dim` and `base_dofs`; returns whether each is usable for the length
    /// checks of contacts and of weight vectors.
    fn dims(&mut self, spec: &Spec) -> (bool, bool) {
        let w = spec.wrench_dim;
        let b = spec.base_dofs;
        let w_ok = w == 3 || w == 6;
        if !w_ok {
            self.err(
                "wrench_dim",
                format!("must be 3 (planar: fx, fz, my) or 6 (spatial), got {w}"),
            );
        }
        if w_ok && b != w {
            let kind = if w == 3 { "planar" } else { "spatial" };
            self.err(
                "base_dofs",
                format!(
                    "must be {w} when wrench_dim is {w} (a {kind} robot has {w} base \
                     coordinates), got {b}"
                ),
            );
            return (true, false);
        }
        let b_ok = b == 3 || b == 6;
        if !b_ok {
            self.err(
                "base_dofs",
                format!("must be 3 (planar) or 6 (spatial), got {b}"),
            );
        }
        (w_ok, b_ok)
    }

    fn joints(&mut self, spec: &Spec) {
        if spec.joints.is_empty() {
            self.err("joints", "must list at least one joint");
        }
        let mut seen: HashMap<&str, usize> = HashMap::new();
        for (i, j) in spec.joints.iter().enumerate() {
            let p = format!("joints[{i}]");
            if j.name.is_empty() {
                self.err(format!("{p}.name"), "must not be empty");
            } else if j.name.chars().any(|c| c.is_whitespace() || c.is_control()) {
                self.err(
                    format!("{p}.name"),
                    format!("must not contain whitespace, got {:?}", j.name),
                );
            } else if let Some(first) = seen.get(j.name.as_str()) {
                self.err(
                    format!("{p}.name"),
                    format!(
                        "duplicate joint name {:?} (also joints[{first}].name)",
                        j.name
                    ),
                );
            } else {
                seen.insert(&j.name, i);
            }
            self.positive(format!("{p}.motor_inertia"), j.motor_inertia);
            self.positive(format!("{p}.stiffness"), j.stiffness);
            match j.actuator {
                Actuator::SeriesElastic => {
                    if j.damping != 0.0 {
                        self.err(
                            format!("{p}.damping"),
                            format!(
                                "must be 0 for a series_elastic joint (D = 0, eq. 17); use \
                                 \"visco_elastic\" for a damped joint, got {}",
                                num(j.damping)
                            ),
                        );
                    }
                }
                Actuator::ViscoElastic => {
                    if !(j.damping.is_finite() && j.damping > 0.0) {
                        self.err(
                            format!("{p}.damping"),
                            format!(
                                "must be a finite number > 0 for a visco_elastic joint \
                                 (D > 0, eq. 12); use \"series_elastic\" for D = 0, got {}",
                                num(j.damping)
                            ),
                        );
                    }
                }
            }
            self.positive(format!("{p}.motor_torque_max"), j.motor_torque_max);
            self.positive(format!("{p}.motor_velocity_max"), j.motor_velocity_max);
            self.positive(format!("{p}.spring_torque_max"), j.spring_torque_max);
        }
    }

    fn contacts(&mut self, spec: &Spec, wrench_ok: bool) {
        if spec.contacts.is_empty() {
            self.err("contacts", "must list at least one contact");
        }
        let joint_index: HashMap<&str, usize> = spec
            .joints
            .iter()
            .enumerate()
            .rev()
            .map(|(i, j)| (j.name.as_str(), i))
            .collect();
        let mut owner: Vec<Option<usize>> = vec![None; spec.joints.len()];
        let mut names: HashMap<&str, usize> = HashMap::new();
        let w = spec.wrench_dim;
        let mut joint_lists_ok = true;
        for (i, c) in spec.contacts.iter().enumerate() {
            let p = format!("contacts[{i}]");
            if c.name.is_empty() {
                self.err(format!("{p}.name"), "must not be empty");
            } else if c
                .name
                .chars()
                .any(|ch| ch.is_whitespace() || ch.is_control())
            {
                self.err(
                    format!("{p}.name"),
                    format!("must not contain whitespace, got {:?}", c.name),
                );
            } else if let Some(first) = names.get(c.name.as_str()) {
                self.err(
                    format!("{p}.name"),
                    format!(
                        "duplicate contact name {:?} (also contacts[{first}].name)",
                        c.name
                    ),
                );
            } else {
                names.insert(&c.name, i);
            }

            if wrench_ok && c.joints.len() != w {
                joint_lists_ok = false;
                self.err(
                    format!("{p}.joints"),
                    format!(
                        "must list exactly wrench_dim = {w} joints, so that J_C,i,l is square \
                         (eq. 21), got {}",
                        c.joints.len()
                    ),
                );
            }
            let mut here: HashMap<&str, usize> = HashMap::new();
            let errors_before_list = self.errors.len();
            for (k, jn) in c.joints.iter().enumerate() {
                let jp = format!("{p}.joints[{k}]");
                if let Some(first) = here.get(jn.as_str()) {
                    self.err(
                        jp,
                        format!(
                            "joint {jn:?} is listed twice in this contact (also \
                             {p}.joints[{first}])"
                        ),
                    );
                    continue;
                }
                here.insert(jn, k);
                let Some(&ji) = joint_index.get(jn.as_str()) else {
                    self.err(
                        jp,
                        format!("names no joint: there is no joint {jn:?} in `joints`"),
                    );
                    continue;
                };
                match owner[ji] {
                    Some(other) => self.err(
                        jp,
                        format!(
                            "joint {jn:?} already belongs to contacts[{other}] ({:?}); a \
                             joint's torque realizes the wrench of one contact only (eq. 21)",
                            spec.contacts[other].name
                        ),
                    ),
                    None => owner[ji] = Some(i),
                }
            }
            joint_lists_ok &= self.errors.len() == errors_before_list;

            self.positive(format!("{p}.friction"), c.friction);
            self.nonnegative(format!("{p}.cop.heel"), c.cop.heel);
            self.nonnegative(format!("{p}.cop.toe"), c.cop.toe);
            let length = c.cop.heel + c.cop.toe;
            if c.cop.heel.is_finite()
                && c.cop.toe.is_finite()
                && c.cop.heel >= 0.0
                && c.cop.toe >= 0.0
                && length.partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater)
            {
                self.err(
                    format!("{p}.cop"),
                    format!(
                        "heel + toe must be > 0: the centre of pressure needs a sole of \
                         non-zero length, got {}",
                        num(length)
                    ),
                );
            }
            match (w, c.cop.side) {
                (6, None) => self.err(
                    format!("{p}.cop.side"),
                    "is required when wrench_dim is 6: the half width of the sole bounds the \
                     lateral centre of pressure",
                ),
                (6, Some(side)) => self.positive(format!("{p}.cop.side"), side),
                (3, Some(side)) => self.err(
                    format!("{p}.cop.side"),
                    format!(
                        "must be absent when wrench_dim is 3: a planar contact has no lateral \
                         extent, got {}",
                        num(side)
                    ),
                ),
                _ => {}
            }
            self.nonnegative(format!("{p}.normal_force_min"), c.normal_force_min);
            if !c.normal_force_max.is_finite() {
                self.err(
                    format!("{p}.normal_force_max"),
                    format!("must be a finite number, got {}", num(c.normal_force_max)),
                );
            } else if c.normal_force_min.is_finite() && c.normal_force_max < c.normal_force_min {
                self.err(
                    format!("{p}.normal_force_max"),
                    format!(
                        "must be >= normal_force_min ({}), got {}",
                        num(c.normal_force_min),
                        num(c.normal_force_max)
                    ),
                );
            }
        }
        // Eq. 21 stacks J_C,i,l^-T of all contacts into a square map of all joint torques.
        // Checked only when the joint lists are fine, so one typo is reported once.
        if wrench_ok && joint_lists_ok && !spec.contacts.is_empty() {
            for (ji, o) in owner.iter().enumerate() {
                if o.is_none() && joint_index.get(spec.joints[ji].name.as_str()) == Some(&ji) {
                    self.err(
                        format!("joints[{ji}]"),
                        format!(
                            "joint {:?} belongs to no contact: eq. 21 maps every joint torque \
                             to the wrench of exactly one contact",
                            spec.joints[ji].name
                        ),
                    );
                }
            }
        }
    }

    fn weights(&mut self, p: &str, t: &TaskWeights, base_dofs: Option<usize>) {
        if let Some(b) = base_dofs
            && t.com.len() != b
        {
            self.err(
                format!("{p}.com"),
                format!(
                    "must have base_dofs = {b} entries (one weight per base coordinate), got {}",
                    t.com.len()
                ),
            );
        }
        for (k, &x) in t.com.iter().enumerate() {
            self.nonnegative(format!("{p}.com[{k}]"), x);
        }
        self.nonnegative(format!("{p}.interaction"), t.interaction);
    }

    fn cost(&mut self, cost: &Cost, base_dofs: Option<usize>) {
        self.weights("cost.task", &cost.task, base_dofs);
        if let Some(t) = &cost.task_rate {
            self.weights("cost.task_rate", t, base_dofs);
        }
        if let Some(t) = &cost.task_accel {
            self.weights("cost.task_accel", t, base_dofs);
        }
        let r = &cost.regularization;
        if !(r.motor_torque.is_finite() && r.motor_torque > 0.0) {
            self.err(
                "cost.regularization.motor_torque",
                format!(
                    "must be a finite number > 0: it makes the QP Hessian positive definite \
                     (eq. 26), got {}",
                    num(r.motor_torque)
                ),
            );
        }
        self.nonnegative("cost.regularization.motor_torque_rate", r.motor_torque_rate);
        self.nonnegative("cost.regularization.motor_velocity", r.motor_velocity);
        self.nonnegative("cost.jacobian_damping", cost.jacobian_damping);
    }

    fn constraints(&mut self, spec: &Spec) {
        let c = &spec.constraints;
        if c.motor_torque != Hardness::Hard {
            self.err(
                "constraints.motor_torque",
                "must be \"hard\": motor torque saturation is physical (eq. 7), no slack can \
                 exceed it",
            );
        }
        self.positive("constraints.soft_weight", c.soft_weight);
    }
}
