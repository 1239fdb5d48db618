//! The dense condensed QP (docs/formulation.md, "The two QPs"): the dynamics substituted
//! with explicit prediction matrices,
//!
//! ```text
//! Theta_k = A_d^k Theta_0 + sum_{j<k} A_d^(k-1-j) (B_d tau_j + E_d Q_j),
//! ```
//!
//! so that in x = [tau_0; ...; tau_N-1; s] the problem is minimize 1/2 x'Hx + f'x + c
//! subject to l <= A x <= u and lb <= x <= ub. This is the problem the generated solvers
//! solve at fixed size.

use nalgebra::{DMatrix, DVector};

use crate::exchange::{INFINITY_THRESHOLD, QpFile};
use crate::formulation::{Formulation, SolveStatus, StageMap};
#[cfg(feature = "reference")]
use crate::reference::clarabel_qp::{SparseQp, Triplets};
use crate::{FieldError, Hardness, Spec};

use crate::params::TickParams;

/// minimize 1/2 x'Hx + f'x + c s.t. l <= A x <= u, lb <= x <= ub; x = [plan; slacks].
#[derive(Debug, Clone, PartialEq)]
pub struct CondensedQp {
    /// Length of the plan, N n.
    pub n_plan: usize,
    /// Number of slacks (soft rows).
    pub n_slacks: usize,
    pub H: DMatrix<f64>,
    pub f: DVector<f64>,
    /// The constant of the full objective J.
    pub c: f64,
    pub A: DMatrix<f64>,
    pub l: DVector<f64>,
    pub u: DVector<f64>,
    pub lb: DVector<f64>,
    pub ub: DVector<f64>,
}

/// A solution of the condensed QP.
#[derive(Debug, Clone, PartialEq)]
pub struct CondensedSolution {
    pub status: SolveStatus,
    pub x: DVector<f64>,
    /// The full objective J (with its constant).
    pub objective: f64,
    pub iterations: u32,
    /// Whether the interior-point iterate was replaced by the exact active-set solution.
    pub polished: bool,
}

/// Theta_k = T[k] x + t[k], k = 0..N: the prediction matrices.
struct Prediction {
    T: Vec<DMatrix<f64>>,
    t: Vec<DVector<f64>>,
}

fn predict(f: &Formulation, nx: usize) -> Prediction {
    let (n, N) = (f.n(), f.N());
    let d = &f.disc;
    let mut Apow = vec![DMatrix::identity(2 * n, 2 * n)];
    for k in 1..=N {
        Apow.push(&d.A_d * &Apow[k - 1]);
    }
    let Theta_0 = f.params.Theta_0();
    let mut T = Vec::new();
    let mut t = Vec::new();
    for k in 0..=N {
        let mut Tk = DMatrix::zeros(2 * n, nx);
        let mut tk = &Apow[k] * &Theta_0;
        for j in 0..k {
            Tk.view_mut((0, j * n), (2 * n, n))
                .copy_from(&(&Apow[k - 1 - j] * &d.B_d));
            tk += &Apow[k - 1 - j] * &d.E_d * f.params.Q(j);
        }
        T.push(Tk);
        t.push(tk);
    }
    Prediction { T, t }
}

/// A stage map (of Theta_k, tau_k-1, tau_k-2) as M x + m.
fn in_x(
    map: &StageMap,
    k: usize,
    pred: &Prediction,
    f: &Formulation,
) -> (DMatrix<f64>, DVector<f64>) {
    let n = f.n();
    let mut M = &map.Theta * &pred.T[k];
    let mut m = &map.Theta * &pred.t[k] + &map.c;
    let mut add_tau = |coef: &DMatrix<f64>, j: isize| {
        if j < 0 {
            m += coef * &f.params.tau_prev;
        } else {
            let mut block = M.view_mut((0, j as usize * n), (coef.nrows(), n));
            block += coef;
        }
    };
    add_tau(&map.tau1, k as isize - 1);
    add_tau(&map.tau2, k as isize - 2);
    (M, m)
}

impl CondensedQp {
    /// Condenses the formulation of one tick.
    pub fn build(spec: &Spec, params: &TickParams) -> Result<CondensedQp, Vec<FieldError>> {
        let f = Formulation::new(spec, params)?;
        let (n, N) = (f.n(), f.N());
        let n_plan = N * n;
        let n_slacks = f.n_slacks();
        let nx = n_plan + n_slacks;
        let pred = predict(&f, nx);
        let mut H = DMatrix::zeros(nx, nx);
        let mut g = DVector::zeros(nx);
        let mut c = 0.0;
        let mut rows: Vec<(DVector<f64>, f64, f64)> = Vec::new();
        let mut s = n_plan;
        for k in 1..=N {
            let stage = f.stage(k);
            for res in &stage.residuals {
                let (M, m) = in_x(&res.map, k, &pred, &f);
                let W = DMatrix::from_diagonal(&res.weight);
                let WM = &W * &M;
                H += M.transpose() * &WM;
                g += WM.transpose() * &m;
                c += 0.5 * m.dot(&(&W * &m));
            }
            for block in &stage.rows {
                let (M, m) = in_x(&block.map, k, &pred, &f);
                for r in 0..block.map.rows() {
                    let a = M.row(r).transpose();
                    let (lo, hi) = (block.lower[r] - m[r], block.upper[r] - m[r]);
                    match block.hardness {
                        Hardness::Hard => rows.push((a, lo, hi)),
                        Hardness::Soft => {
                            // l - s <= a'x + m <= u + s, one finite side per row.
                            if lo.is_finite() {
                                let mut a1 = a.clone();
                                a1[s] = 1.0;
                                rows.push((a1, lo, f64::INFINITY));
                            }
                            if hi.is_finite() {
                                let mut a2 = a.clone();
                                a2[s] = -1.0;
                                rows.push((a2, f64::NEG_INFINITY, hi));
                            }
                            s += 1;
                        }
                    }
                }
            }
        }
        let rho = spec.constraints.soft_weight;
        for j in n_plan..nx {
            H[(j, j)] += rho;
        }
        let H = (&H + H.transpose()) * 0.5;
        let A = DMatrix::from_fn(rows.len(), nx, |r, j| rows[r].0[j]);
        let l = DVector::from_iterator(rows.len(), rows.iter().map(|r| r.1));
        let u = DVector::from_iterator(rows.len(), rows.iter().map(|r| r.2));
        let mut lb = DVector::from_element(nx, f64::NEG_INFINITY);
        let mut ub = DVector::from_element(nx, f64::INFINITY);
        for j in 0..N {
            for (i, joint) in spec.joints.iter().enumerate() {
                lb[j * n + i] = -joint.motor_torque_max;
                ub[j * n + i] = joint.motor_torque_max;
            }
        }
        Ok(CondensedQp {
            n_plan,
            n_slacks,
            H,
            f: g,
            c,
            A,
            l,
            u,
            lb,
            ub,
        })
    }

    /// 1/2 x'Hx + f'x + c: the full objective J.
    pub fn objective(&self, x: &DVector<f64>) -> f64 {
        0.5 * x.dot(&(&self.H * x)) + self.f.dot(x) + self.c
    }

    /// The exchange format: P = H, q = f, G/h from the finite sides of each row (u: a'x <=
    /// u; l: -a'x <= -l), lb/ub with +-1e20 for infinite. The constant c is not part of it.
    pub fn to_exchange(&self) -> QpFile {
        let rows = |M: &DMatrix<f64>| -> Vec<Vec<f64>> {
            (0..M.nrows())
                .map(|r| M.row(r).iter().copied().collect())
                .collect()
        };
        let mut G = Vec::new();
        let mut h = Vec::new();
        for r in 0..self.A.nrows() {
            let a: Vec<f64> = self.A.row(r).iter().copied().collect();
            if self.u[r].is_finite() {
                G.push(a.clone());
                h.push(self.u[r]);
            }
            if self.l[r].is_finite() {
                G.push(a.iter().map(|v| -v).collect());
                h.push(-self.l[r]);
            }
        }
        let clamp = |v: f64| v.clamp(-INFINITY_THRESHOLD, INFINITY_THRESHOLD);
        QpFile {
            P: rows(&self.H),
            q: self.f.iter().copied().collect(),
            G,
            h,
            lb: self.lb.iter().map(|&v| clamp(v)).collect(),
            ub: self.ub.iter().map(|&v| clamp(v)).collect(),
            ..QpFile::default()
        }
    }

    /// Solves with clarabel (dense data as sparse, structural zeros dropped).
    #[cfg(feature = "reference")]
    pub fn solve_clarabel(&self) -> CondensedSolution {
        let nx = self.H.nrows();
        let mut qp = SparseQp {
            n: nx,
            q: self.f.iter().copied().collect(),
            ..SparseQp::default()
        };
        for j in 0..nx {
            for i in 0..=j {
                qp.P.push((i, j, self.H[(i, j)]));
            }
        }
        let push_row = |A_in: &mut Triplets, b: &mut Vec<f64>, a: Vec<(usize, f64)>, rhs| {
            let r = b.len();
            A_in.extend(a.into_iter().map(|(j, v)| (r, j, v)));
            b.push(rhs);
        };
        let (mut A_in, mut b_in) = (Vec::new(), Vec::new());
        for r in 0..self.A.nrows() {
            let a: Vec<(usize, f64)> = self.A.row(r).iter().copied().enumerate().collect();
            if self.u[r].is_finite() {
                push_row(&mut A_in, &mut b_in, a.clone(), self.u[r]);
            }
            if self.l[r].is_finite() {
                let neg = a.iter().map(|&(j, v)| (j, -v)).collect();
                push_row(&mut A_in, &mut b_in, neg, -self.l[r]);
            }
        }
        for j in 0..nx {
            if self.ub[j].is_finite() {
                push_row(&mut A_in, &mut b_in, vec![(j, 1.0)], self.ub[j]);
            }
            if self.lb[j].is_finite() {
                push_row(&mut A_in, &mut b_in, vec![(j, -1.0)], -self.lb[j]);
            }
        }
        qp.A_in = A_in;
        qp.b_in = b_in;
        let res = qp.solve();
        let x = if res.x.len() == nx {
            DVector::from_vec(res.x)
        } else {
            DVector::zeros(nx)
        };
        let objective = if res.status.is_solved() {
            self.objective(&x)
        } else {
            f64::NAN
        };
        CondensedSolution {
            status: res.status,
            objective,
            x,
            iterations: res.iterations,
            polished: res.polished,
        }
    }
}
