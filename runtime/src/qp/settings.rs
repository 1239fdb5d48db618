//! Solver settings and their builder.

use super::SetupError;

/// Tolerances and the iteration cap of the kernel.
///
/// Build with [`SettingsBuilder`] (validated) or take [`Settings::default`]:
///
/// ```
/// use mpc_runtime::qp::SettingsBuilder;
/// let s = SettingsBuilder::default().max_iter(200).primal_tol(1e-8).build().unwrap();
/// assert_eq!(s.max_iter, 200);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Settings {
    /// Hard cap on working-set changes (each add, drop or dual step counts one).
    pub max_iter: usize,
    /// A constraint counts as violated if its violation, divided by the row's Euclidean norm,
    /// exceeds `primal_tol * max(1, |side| / norm)`.
    pub primal_tol: f64,
    /// Multipliers of inequalities below `-dual_tol` (relative to the largest one) are
    /// dropped in the final refinement; ratio-test entries below it are ignored.
    pub dual_tol: f64,
    /// A new normal is linearly dependent on the working normals if the squared length of
    /// its part outside their span (in the H^-1 metric) is below `dependency_tol` times its
    /// squared length.
    pub dependency_tol: f64,
    /// Cholesky pivots below `pivot_tol * H_jj` mean a singular (or, if clearly negative, an
    /// indefinite) H.
    pub pivot_tol: f64,
    /// Proximal regularization for a singular (positive semidefinite) H: if > 0 and H is
    /// numerically singular, proximal-point iterations
    /// `x+ = argmin f(x) + prox/2 |x - x_k|^2` (each warm-started, one factorization of
    /// H + prox I) run until x moves less than `primal_tol (1 + |x|)`. 0 (the default)
    /// reports a singular H as `NumericalError` instead. Try 1e-6 times the scale of H.
    pub prox: f64,
}

impl Default for Settings {
    fn default() -> Self {
        Settings {
            max_iter: 10_000,
            primal_tol: 1e-9,
            dual_tol: 1e-12,
            dependency_tol: 1e-14,
            pivot_tol: 1e-14,
            prox: 0.0,
        }
    }
}

/// Builder of [`Settings`]; every field starts at its default.
#[derive(Debug, Clone, Copy, Default)]
pub struct SettingsBuilder {
    settings: Settings,
}

impl SettingsBuilder {
    pub fn max_iter(mut self, v: usize) -> Self {
        self.settings.max_iter = v;
        self
    }
    pub fn primal_tol(mut self, v: f64) -> Self {
        self.settings.primal_tol = v;
        self
    }
    pub fn dual_tol(mut self, v: f64) -> Self {
        self.settings.dual_tol = v;
        self
    }
    pub fn dependency_tol(mut self, v: f64) -> Self {
        self.settings.dependency_tol = v;
        self
    }
    pub fn pivot_tol(mut self, v: f64) -> Self {
        self.settings.pivot_tol = v;
        self
    }

    pub fn prox(mut self, v: f64) -> Self {
        self.settings.prox = v;
        self
    }

    /// Checks every tolerance is a finite number in (0, 1) and prox a finite number >= 0.
    pub fn build(self) -> Result<Settings, SetupError> {
        let s = self.settings;
        for (name, v) in [
            ("primal_tol", s.primal_tol),
            ("dual_tol", s.dual_tol),
            ("dependency_tol", s.dependency_tol),
            ("pivot_tol", s.pivot_tol),
        ] {
            if !(v > 0.0 && v < 1.0) {
                return Err(SetupError::Setting {
                    name,
                    message: "must be a number in (0, 1)",
                });
            }
        }
        if !(s.prox >= 0.0 && s.prox.is_finite()) {
            return Err(SetupError::Setting {
                name: "prox",
                message: "must be a finite number >= 0",
            });
        }
        Ok(s)
    }
}
