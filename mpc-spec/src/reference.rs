//! The sparse reference QP (docs/formulation.md, "The two QPs"): the motor states are
//! variables, v = [Theta_1..Theta_N; tau_0..tau_N-1; s], and the dynamics are equality
//! constraints. No prediction matrix and no condensing: it checks those of the others.

pub mod clarabel_qp;

use nalgebra::{DMatrix, DVector};

use crate::formulation::{Formulation, SolveStatus, StageMap};
use crate::params::TickParams;
use crate::{FieldError, Hardness, Spec};
use clarabel_qp::SparseQp;

/// The assembled reference problem: minimize 1/2 v'Pv + q'v + c subject to the dynamics
/// (equalities) and the rows and bounds (inequalities A_in v <= b_in).
#[derive(Debug, Clone)]
pub struct ReferenceQp {
    pub n: usize,
    pub N: usize,
    pub n_slacks: usize,
    pub qp: SparseQp,
    /// The constant of the full objective J.
    pub c: f64,
    Theta_0: DVector<f64>,
    /// Solver units: v = scale .* v_solver (see [`ReferenceQp::solve`]).
    scale: Vec<f64>,
}

/// Result of solving the reference.
#[derive(Debug, Clone, PartialEq)]
pub struct ReferenceSolution {
    pub status: SolveStatus,
    /// [tau_0; ...; tau_N-1].
    pub plan: DVector<f64>,
    /// Slacks of the soft rows, in row order.
    pub slacks: DVector<f64>,
    /// Theta_0 (measured) .. Theta_N (the solver's state variables).
    pub states: Vec<DVector<f64>>,
    /// The full objective J with its constant.
    pub objective: f64,
    pub iterations: u32,
    /// Whether the interior-point iterate was replaced by the exact active-set solution.
    pub polished: bool,
}

impl ReferenceQp {
    fn theta_col(&self, k: usize) -> usize {
        (k - 1) * 2 * self.n
    }

    fn tau_col(&self, j: usize) -> usize {
        self.N * 2 * self.n + j * self.n
    }

    /// Number of variables.
    pub fn n_vars(&self) -> usize {
        self.N * 3 * self.n + self.n_slacks
    }

    /// Assembles the problem stage by stage.
    pub fn build(spec: &Spec, params: &TickParams) -> Result<ReferenceQp, Vec<FieldError>> {
        let f = Formulation::new(spec, params)?;
        let (n, N) = (f.n(), f.N());
        let n_slacks = f.n_slacks();
        let mut r = ReferenceQp {
            n,
            N,
            n_slacks,
            qp: SparseQp::default(),
            c: 0.0,
            Theta_0: params.Theta_0(),
            scale: Vec::new(),
        };
        let nv = r.n_vars();
        r.qp.n = nv;
        r.qp.q = vec![0.0; nv];

        // Dynamics, k = 0..N-1: Theta_k+1 - A_d Theta_k - B_d tau_k = E_d Q_k.
        let d = &f.disc;
        for k in 0..N {
            let mut rhs = &d.E_d * params.Q(k);
            if k == 0 {
                rhs += &d.A_d * &r.Theta_0;
            }
            let row0 = r.qp.b_eq.len();
            for i in 0..2 * n {
                r.qp.A_eq.push((row0 + i, r.theta_col(k + 1) + i, 1.0));
                for j in 0..2 * n {
                    if k > 0 {
                        r.qp.A_eq
                            .push((row0 + i, r.theta_col(k) + j, -d.A_d[(i, j)]));
                    }
                }
                for j in 0..n {
                    r.qp.A_eq.push((row0 + i, r.tau_col(k) + j, -d.B_d[(i, j)]));
                }
                r.qp.b_eq.push(rhs[i]);
            }
        }

        let mut s = N * 3 * n;
        for k in 1..=N {
            let stage = f.stage(k);
            for res in &stage.residuals {
                let (cols, L, c) = r.local(&res.map, k, params);
                let W = DMatrix::from_diagonal(&res.weight);
                let Hl = L.transpose() * &W * &L;
                let gl = L.transpose() * (&W * &c);
                for (a, &ca) in cols.iter().enumerate() {
                    r.qp.q[ca] += gl[a];
                    for (b, &cb) in cols.iter().enumerate() {
                        if ca <= cb {
                            r.qp.P.push((ca, cb, Hl[(a, b)]));
                        }
                    }
                }
                r.c += 0.5 * c.dot(&(&W * &c));
            }
            for block in &stage.rows {
                let (cols, L, c) = r.local(&block.map, k, params);
                for row in 0..block.map.rows() {
                    let (lo, hi) = (block.lower[row] - c[row], block.upper[row] - c[row]);
                    let slack = match block.hardness {
                        Hardness::Hard => None,
                        Hardness::Soft => Some(s),
                    };
                    // a'v - s <= u - c  and  -a'v - s <= c - l.
                    for (sign, rhs) in [(1.0, hi), (-1.0, -lo)] {
                        if !rhs.is_finite() {
                            continue;
                        }
                        let ri = r.qp.b_in.len();
                        for (a, &ca) in cols.iter().enumerate() {
                            r.qp.A_in.push((ri, ca, sign * L[(row, a)]));
                        }
                        if let Some(sj) = slack {
                            r.qp.A_in.push((ri, sj, -1.0));
                        }
                        r.qp.b_in.push(rhs);
                    }
                    if slack.is_some() {
                        s += 1;
                    }
                }
            }
        }
        let rho = spec.constraints.soft_weight;
        for j in N * 3 * n..nv {
            r.qp.P.push((j, j, rho));
        }
        // Bounds on the plan (eq. 7): always hard.
        for j in 0..N {
            for (i, joint) in spec.joints.iter().enumerate() {
                for sign in [1.0, -1.0] {
                    let ri = r.qp.b_in.len();
                    r.qp.A_in.push((ri, r.tau_col(j) + i, sign));
                    r.qp.b_in.push(joint.motor_torque_max);
                }
            }
        }
        // Each state in units of its response to one interval of unit torque (the rows of
        // B_d): the task terms weigh the states ~1e8 times more than the inputs, and in these
        // units the KKT system of the states-as-variables form is ~1e6 times better
        // conditioned. Inputs and slacks keep their units.
        let mut scale = vec![1.0; nv];
        for k in 1..=N {
            for i in 0..2 * n {
                let b = d.B_d.row(i).abs().max();
                if b > 0.0 && b.is_finite() {
                    scale[r.theta_col(k) + i] = b;
                }
            }
        }
        r.scale = scale;
        Ok(r)
    }

    /// The problem in solver units v = scale .* v_solver.
    fn scaled(&self) -> SparseQp {
        let s = &self.scale;
        SparseQp {
            n: self.qp.n,
            P: self
                .qp
                .P
                .iter()
                .map(|&(i, j, v)| (i, j, v * s[i] * s[j]))
                .collect(),
            q: self.qp.q.iter().zip(s).map(|(q, s)| q * s).collect(),
            A_eq: self
                .qp
                .A_eq
                .iter()
                .map(|&(r, c, v)| (r, c, v * s[c]))
                .collect(),
            b_eq: self.qp.b_eq.clone(),
            A_in: self
                .qp
                .A_in
                .iter()
                .map(|&(r, c, v)| (r, c, v * s[c]))
                .collect(),
            b_in: self.qp.b_in.clone(),
        }
    }

    /// A stage map in the stage's own variables: (global columns, local matrix, constant);
    /// tau_-1 is folded into the constant.
    fn local(
        &self,
        map: &StageMap,
        k: usize,
        params: &TickParams,
    ) -> (Vec<usize>, DMatrix<f64>, DVector<f64>) {
        let n = self.n;
        let mut cols: Vec<usize> = (0..2 * n).map(|i| self.theta_col(k) + i).collect();
        cols.extend((0..n).map(|i| self.tau_col(k - 1) + i));
        let mut c = map.c.clone();
        let rows = map.rows();
        let L = if k >= 2 {
            cols.extend((0..n).map(|i| self.tau_col(k - 2) + i));
            let mut L = DMatrix::zeros(rows, 4 * n);
            L.view_mut((0, 0), (rows, 2 * n)).copy_from(&map.Theta);
            L.view_mut((0, 2 * n), (rows, n)).copy_from(&map.tau1);
            L.view_mut((0, 3 * n), (rows, n)).copy_from(&map.tau2);
            L
        } else {
            c += &map.tau2 * &params.tau_prev;
            let mut L = DMatrix::zeros(rows, 3 * n);
            L.view_mut((0, 0), (rows, 2 * n)).copy_from(&map.Theta);
            L.view_mut((0, 2 * n), (rows, n)).copy_from(&map.tau1);
            L
        };
        (cols, L, c)
    }

    /// v = [Theta_1..Theta_N; plan; slacks] from states Theta_0..Theta_N.
    pub fn variables(
        &self,
        states: &[DVector<f64>],
        plan: &DVector<f64>,
        slacks: &DVector<f64>,
    ) -> DVector<f64> {
        let it = states[1..]
            .iter()
            .flat_map(|t| t.iter())
            .chain(plan.iter())
            .chain(slacks.iter())
            .copied();
        DVector::from_iterator(self.n_vars(), it)
    }

    /// 1/2 v'Pv + q'v + c: the full objective J (P holds the upper triangle).
    pub fn cost(&self, v: &DVector<f64>) -> f64 {
        let mut quad = 0.0;
        for &(i, j, p) in &self.qp.P {
            let w = if i == j { 0.5 } else { 1.0 };
            quad += w * p * v[i] * v[j];
        }
        let lin: f64 = self.qp.q.iter().zip(v.iter()).map(|(a, b)| a * b).sum();
        quad + lin + self.c
    }

    /// Largest violation of the dynamics (|A_eq v - b_eq|) and of the inequalities
    /// (max(0, A_in v - b_in)).
    pub fn violations(&self, v: &DVector<f64>) -> (f64, f64) {
        let apply = |t: &[(usize, usize, f64)], m: usize| {
            let mut y = vec![0.0; m];
            for &(r, c, a) in t {
                y[r] += a * v[c];
            }
            y
        };
        let eq = apply(&self.qp.A_eq, self.qp.b_eq.len());
        let ineq = apply(&self.qp.A_in, self.qp.b_in.len());
        let e = eq
            .iter()
            .zip(&self.qp.b_eq)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        let i = ineq
            .iter()
            .zip(&self.qp.b_in)
            .map(|(a, b)| a - b)
            .fold(0.0, f64::max);
        (e, i)
    }

    /// Solves with clarabel.
    pub fn solve(&self) -> ReferenceSolution {
        // Scaled units first; if that does not end in an exactly polished point, the
        // physical units (either may be the better conditioned one for a given instance).
        let mut res = self.scaled().solve();
        let mut scale = self.scale.clone();
        if !res.polished {
            let plain = self.qp.solve();
            if plain.polished || (plain.status.is_solved() && !res.status.is_solved()) {
                res = plain;
                scale = vec![1.0; self.scale.len()];
            }
        }
        let (n, N) = (self.n, self.N);
        let nv = self.n_vars();
        let v = if res.x.len() == nv {
            DVector::from_iterator(nv, res.x.iter().zip(&scale).map(|(x, s)| x * s))
        } else {
            DVector::zeros(nv)
        };
        let mut states = vec![self.Theta_0.clone()];
        for k in 1..=N {
            states.push(v.rows(self.theta_col(k), 2 * n).into_owned());
        }
        let objective = if res.status.is_solved() {
            self.cost(&v)
        } else {
            f64::NAN
        };
        ReferenceSolution {
            status: res.status,
            plan: v.rows(self.tau_col(0), N * n).into_owned(),
            slacks: v.rows(N * 3 * n, self.n_slacks).into_owned(),
            states,
            objective,
            iterations: res.iterations,
            polished: res.polished,
        }
    }
}

/// Builds and solves the reference; invalid input is a `Failed` status naming every problem.
pub fn solve(spec: &Spec, params: &TickParams) -> ReferenceSolution {
    match ReferenceQp::build(spec, params) {
        Ok(r) => r.solve(),
        Err(errors) => ReferenceSolution {
            status: SolveStatus::Failed(
                errors
                    .iter()
                    .map(ToString::to_string)
                    .collect::<Vec<_>>()
                    .join("; "),
            ),
            plan: DVector::zeros(0),
            slacks: DVector::zeros(0),
            states: Vec::new(),
            objective: f64::NAN,
            iterations: 0,
            polished: false,
        },
    }
}
