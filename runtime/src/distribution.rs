//! The instantaneous force distribution of the balancer (eq. 11): the contact wrenches W_C
//! that best produce the task wrench W_T under the contact constraints (eq. 3).
//!
//! With S = [J_C,1,u^T ... J_C,n_c,u^T; I] (the map of docs/formulation.md, so that
//! S W_C = [sum_i J_C,i,u^T W_C,i; W_C]) and the diagonal weights g = diag(G^T G),
//!
//! ```text
//! minimize 1/2 (S W_C - W_T)' diag(g) (S W_C - W_T) + eps/2 |W_C|^2
//! subject to the rows of eq. 3 for every contact in balancing mode,
//! ```
//!
//! i.e. the QP `1/2 x'Hx + f'x` with H = S' diag(g) S + eps I and f = -S' diag(g) W_T.
//! g holds `com_weight` on the n_b base rows and, on the rows of contact i,
//! `interaction_weight` if it is in interaction mode and 0 if it is balancing (as in
//! docs/formulation.md). **eps** (`regularization`, > 0) makes H positive definite: the
//! base rows constrain only n_b of the w n_c wrench entries, and eps picks the
//! smallest-norm wrenches among those that produce W_T equally well. Its effect on the
//! produced base wrench is of relative size eps / (weight * sigma_min(S)^2).
//!
//! Contact wrenches are those the ground exerts on the foot, expressed in the axes of the
//! contact (sole) frame, moments about its origin: planar (f_x, f_z, m_y), spatial
//! (f_x, f_y, f_z, m_x, m_y, m_z). The rows of eq. 3 are exactly those of
//! docs/formulation.md ("Constraints", item 3). A contact in interaction mode keeps its rows
//! with infinite sides, so the QP has a fixed size ([`VecStorage`] allocated once in
//! [`ForceDistribution::new`]; [`ForceDistribution::solve`] allocates nothing).

use crate::mpc::ContactMode;
use crate::qp::{INFINITY, QpSolver, Settings, SetupError, Status, VecStorage};

/// Wrench constraints of one contact (eq. 3), in the contact frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactLimits {
    /// Coulomb friction coefficient mu (> 0).
    pub friction: f64,
    /// Normal force bounds f_min <= f_z <= f_max, N.
    pub normal_force_min: f64,
    pub normal_force_max: f64,
    /// Sole extent from the frame origin along x: back to the heel, forward to the toe (>= 0).
    pub heel: f64,
    pub toe: f64,
    /// Half width of the sole along y (spatial contacts only; ignored when planar).
    pub side: f64,
}

/// Sizes and weights of the distribution.
#[derive(Debug, Clone, PartialEq)]
pub struct DistributionConfig {
    /// n_b: 3 planar, 6 spatial.
    pub base_dofs: usize,
    /// w: 3 planar (f_x, f_z, m_y), 6 spatial.
    pub wrench_dim: usize,
    /// One entry per contact.
    pub contacts: Vec<ContactLimits>,
    /// Quadratic weights of the base rows (n_b entries, >= 0).
    pub com_weight: Vec<f64>,
    /// Quadratic weight of every wrench entry of an interaction-mode contact (>= 0).
    pub interaction_weight: f64,
    /// eps > 0 (see the module docs).
    pub regularization: f64,
    /// Iteration cap of the QP kernel (a bound on the work of one tick).
    pub max_iter: usize,
}

/// Rows of eq. 3 per contact.
pub const fn rows_per_contact(wrench_dim: usize) -> usize {
    if wrench_dim == 3 { 5 } else { 9 }
}

/// What is wrong with a configuration or a solve.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum DistributionError {
    #[error("invalid distribution configuration: {0}")]
    Config(&'static str),
    #[error("QP setup: {0}")]
    Setup(#[from] SetupError),
    #[error("{what}: has {got} entries, expected {expected}")]
    Length {
        what: &'static str,
        got: usize,
        expected: usize,
    },
    #[error("{what}[{index}] is not finite")]
    NonFinite { what: &'static str, index: usize },
    /// The kernel did not return an optimal solution (infeasible constraints, iteration cap,
    /// numerical trouble); the wrenches of the last successful solve are kept.
    #[error("the force distribution QP was not solved: {}", .0.as_str())]
    NotSolved(Status),
}

/// The eq. 11 QP of fixed size and its solution.
#[derive(Debug)]
pub struct ForceDistribution {
    cfg: DistributionConfig,
    qp: QpSolver<VecStorage>,
    /// S (task_dim x w n_c, row-major), rebuilt from J_C,i,u each solve.
    S: Vec<f64>,
    /// diag(G^T G) of the last solve.
    g: Vec<f64>,
    wrenches: Vec<f64>,
    iterations: usize,
}

impl ForceDistribution {
    pub fn new(cfg: DistributionConfig) -> Result<Self, DistributionError> {
        let (nb, w, nc) = (cfg.base_dofs, cfg.wrench_dim, cfg.contacts.len());
        if !matches!((nb, w), (3, 3) | (6, 6)) {
            return Err(DistributionError::Config(
                "base_dofs and wrench_dim must be both 3 (planar) or both 6 (spatial)",
            ));
        }
        if nc == 0 {
            return Err(DistributionError::Config("at least one contact is needed"));
        }
        if cfg.com_weight.len() != nb {
            return Err(DistributionError::Config(
                "com_weight needs base_dofs entries",
            ));
        }
        let nonneg = |v: f64| v.is_finite() && v >= 0.0;
        if !cfg.com_weight.iter().all(|&v| nonneg(v)) || !nonneg(cfg.interaction_weight) {
            return Err(DistributionError::Config("weights must be finite and >= 0"));
        }
        if !(cfg.regularization.is_finite() && cfg.regularization > 0.0) {
            return Err(DistributionError::Config(
                "regularization must be finite and > 0",
            ));
        }
        for c in &cfg.contacts {
            let ok = c.friction.is_finite()
                && c.friction > 0.0
                && c.normal_force_min.is_finite()
                && c.normal_force_max.is_finite()
                && c.normal_force_min <= c.normal_force_max
                && nonneg(c.heel)
                && nonneg(c.toe)
                && (w == 3 || nonneg(c.side));
            if !ok {
                return Err(DistributionError::Config(
                    "contact limits: friction > 0, f_min <= f_max, heel, toe (and side) >= 0, all finite",
                ));
            }
        }
        let n = w * nc;
        let m = rows_per_contact(w) * nc;
        let settings = Settings {
            max_iter: cfg.max_iter.max(1),
            ..Settings::default()
        };
        let mut qp = QpSolver::new(VecStorage::new(n, m), settings)?;
        fill_constraint_rows(&cfg, qp.data_mut().A);
        let task = nb + n;
        Ok(Self {
            S: vec![0.0; task * n],
            g: vec![0.0; task],
            wrenches: vec![0.0; n],
            iterations: 0,
            cfg,
            qp,
        })
    }

    pub fn config(&self) -> &DistributionConfig {
        &self.cfg
    }

    /// Length of W_T: n_b + w n_c.
    pub fn task_dim(&self) -> usize {
        self.cfg.base_dofs + self.cfg.wrench_dim * self.cfg.contacts.len()
    }

    /// Solves eq. 11. `J_u`: n_c blocks of J_C,i,u (w x n_b, row-major); `W_T`: task wrench;
    /// `modes`: one per contact. On error the previous wrenches are kept.
    pub fn solve(
        &mut self,
        J_u: &[f64],
        W_T: &[f64],
        modes: &[ContactMode],
    ) -> Result<&[f64], DistributionError> {
        let (nb, w, nc) = (
            self.cfg.base_dofs,
            self.cfg.wrench_dim,
            self.cfg.contacts.len(),
        );
        let n = w * nc;
        let task = nb + n;
        check("J_u", J_u, nc * w * nb)?;
        check("W_T", W_T, task)?;
        if modes.len() != nc {
            return Err(DistributionError::Length {
                what: "modes",
                got: modes.len(),
                expected: nc,
            });
        }
        // S and the weights.
        self.S.fill(0.0);
        for i in 0..nc {
            for a in 0..w {
                for r in 0..nb {
                    self.S[r * n + i * w + a] = J_u[i * w * nb + a * nb + r];
                }
                self.S[(nb + i * w + a) * n + i * w + a] = 1.0;
            }
        }
        self.g[..nb].copy_from_slice(&self.cfg.com_weight);
        for (i, mode) in modes.iter().enumerate() {
            let gi = match mode {
                ContactMode::Interaction => self.cfg.interaction_weight,
                ContactMode::Balancing => 0.0,
            };
            self.g[nb + i * w..nb + (i + 1) * w].fill(gi);
        }
        let eps = self.cfg.regularization;
        let rows = rows_per_contact(w);
        let d = self.qp.data_mut();
        for p in 0..n {
            for q in 0..n {
                let mut h = if p == q { eps } else { 0.0 };
                for r in 0..task {
                    h += self.S[r * n + p] * self.g[r] * self.S[r * n + q];
                }
                d.H[p * n + q] = h;
            }
            let mut f = 0.0;
            for r in 0..task {
                f -= self.S[r * n + p] * self.g[r] * W_T[r];
            }
            d.f[p] = f;
        }
        for (i, (c, mode)) in self.cfg.contacts.iter().zip(modes).enumerate() {
            let (l, u) = (
                &mut d.l[i * rows..(i + 1) * rows],
                &mut d.u[i * rows..(i + 1) * rows],
            );
            match mode {
                ContactMode::Balancing => {
                    l.fill(-INFINITY);
                    u.fill(0.0);
                    l[0] = c.normal_force_min;
                    u[0] = c.normal_force_max;
                }
                ContactMode::Interaction => {
                    l.fill(-INFINITY);
                    u.fill(INFINITY);
                }
            }
        }
        let status = self.qp.solve_warm();
        self.iterations = self.qp.iterations();
        if status != Status::Solved {
            return Err(DistributionError::NotSolved(status));
        }
        self.wrenches.copy_from_slice(self.qp.x());
        Ok(&self.wrenches)
    }

    /// W_C = [W_C,1; ...; W_C,n_c] of the last successful solve.
    pub fn wrenches(&self) -> &[f64] {
        &self.wrenches
    }

    /// Kernel iterations of the last solve.
    pub fn iterations(&self) -> usize {
        self.iterations
    }

    /// The QP of the last solve (H, f, rows), e.g. to check it against another solver.
    pub fn qp(&self) -> &QpSolver<VecStorage> {
        &self.qp
    }
}

fn check(what: &'static str, v: &[f64], expected: usize) -> Result<(), DistributionError> {
    if v.len() != expected {
        return Err(DistributionError::Length {
            what,
            got: v.len(),
            expected,
        });
    }
    match v.iter().position(|x| !x.is_finite()) {
        Some(index) => Err(DistributionError::NonFinite { what, index }),
        None => Ok(()),
    }
}

/// Coefficients of the eq. 3 rows (constant; only the sides depend on the mode). Row order
/// and signs as docs/formulation.md; the first row of a contact is its normal force.
fn fill_constraint_rows(cfg: &DistributionConfig, A: &mut [f64]) {
    let w = cfg.wrench_dim;
    let n = w * cfg.contacts.len();
    let rows = rows_per_contact(w);
    A.fill(0.0);
    for (i, c) in cfg.contacts.iter().enumerate() {
        let mut row = |r: usize, entries: &[(usize, f64)]| {
            for &(k, v) in entries {
                A[(i * rows + r) * n + i * w + k] = v;
            }
        };
        let mu = c.friction;
        if w == 3 {
            let (fx, fz, my) = (0, 1, 2);
            row(0, &[(fz, 1.0)]);
            row(1, &[(fx, 1.0), (fz, -mu)]);
            row(2, &[(fx, -1.0), (fz, -mu)]);
            row(3, &[(my, -1.0), (fz, -c.toe)]);
            row(4, &[(my, 1.0), (fz, -c.heel)]);
        } else {
            let (fx, fy, fz, mx, my) = (0, 1, 2, 3, 4);
            let mu = mu / core::f64::consts::SQRT_2;
            row(0, &[(fz, 1.0)]);
            row(1, &[(fx, 1.0), (fz, -mu)]);
            row(2, &[(fx, -1.0), (fz, -mu)]);
            row(3, &[(fy, 1.0), (fz, -mu)]);
            row(4, &[(fy, -1.0), (fz, -mu)]);
            row(5, &[(my, -1.0), (fz, -c.toe)]);
            row(6, &[(my, 1.0), (fz, -c.heel)]);
            row(7, &[(mx, 1.0), (fz, -c.side)]);
            row(8, &[(mx, -1.0), (fz, -c.side)]);
        }
    }
}
