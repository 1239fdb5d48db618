//! A QP in triplet form solved with clarabel: minimize 1/2 x'Px + q'x subject to
//! A_eq x = b_eq (ZeroCone) and A_in x <= b_in (NonnegativeCone on b_in - A_in x).
//!
//! The interior-point solution is then polished: with the active set read off the
//! complementarity pairs, the equality-constrained QP on that set is solved (clarabel with
//! near-zero regularization, then Newton corrections on the exact KKT residual) and kept if
//! it is primal and dual feasible. The plans of these problems are
//! weakly determined in some directions (the Hessian's smallest eigenvalues are the small
//! regularization weights), so the interior-point iterate alone is accurate in the
//! objective but not to 1e-6 in the plan.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT,
};

use crate::formulation::SolveStatus;

/// Sparse entries (row, column, value); repeated entries are summed.
pub type Triplets = Vec<(usize, usize, f64)>;

/// The problem; `P` holds the upper triangle only (clarabel's convention).
#[derive(Debug, Clone, Default)]
pub struct SparseQp {
    pub n: usize,
    pub P: Triplets,
    pub q: Vec<f64>,
    pub A_eq: Triplets,
    pub b_eq: Vec<f64>,
    pub A_in: Triplets,
    pub b_in: Vec<f64>,
}

/// What clarabel returned.
#[derive(Debug, Clone, PartialEq)]
pub struct ClarabelResult {
    pub status: SolveStatus,
    pub x: Vec<f64>,
    pub iterations: u32,
    /// Whether the active-set polish replaced the interior-point iterate.
    pub polished: bool,
}

fn csc(m: usize, n: usize, t: &[(usize, usize, f64)]) -> CscMatrix<f64> {
    let t: Vec<_> = t.iter().filter(|e| e.2 != 0.0).collect();
    CscMatrix::new_from_triplets(
        m,
        n,
        t.iter().map(|e| e.0).collect(),
        t.iter().map(|e| e.1).collect(),
        t.iter().map(|e| e.2).collect(),
    )
}

/// Bound on the Newton corrections of an equality-constrained solve.
const REFINE_ROUNDS: usize = 3;

/// Bound on the working-set changes of the polish.
const POLISH_ROUNDS: usize = 60;

/// How one clarabel solve is set up.
#[derive(Debug, Clone, Copy)]
struct IpmOptions {
    /// For the equality-only solves of the polish: near-zero static regularization and more
    /// iterative refinement (the flat directions of the plan need it).
    exact: bool,
    /// Gap and feasibility tolerance.
    tol: f64,
    equilibrate: bool,
}

impl IpmOptions {
    const TIGHT: Self = Self {
        exact: false,
        tol: 1e-10,
        equilibrate: true,
    };
    /// clarabel's default tolerances, for a tight solve that stalled.
    const DEFAULT_TOL: Self = Self {
        tol: 1e-8,
        ..Self::TIGHT
    };
    const EXACT: Self = Self {
        exact: true,
        ..Self::TIGHT
    };
}

/// The raw interior-point result.
struct Ipm {
    status: SolverStatus,
    x: Vec<f64>,
    /// Cone slacks and duals of the inequality rows (after the equality rows).
    s: Vec<f64>,
    z: Vec<f64>,
    /// Duals of the equality rows.
    y: Vec<f64>,
    iterations: u32,
}

impl SparseQp {
    fn check(&self) -> Result<(), String> {
        let n = self.n;
        let (m_eq, m_in) = (self.b_eq.len(), self.b_in.len());
        let in_range = |t: &Triplets, rows: usize| t.iter().all(|e| e.0 < rows && e.1 < n);
        if self.q.len() != n
            || !in_range(&self.P, n)
            || self.P.iter().any(|e| e.0 > e.1)
            || !in_range(&self.A_eq, m_eq)
            || !in_range(&self.A_in, m_in)
        {
            return Err("inconsistent QP dimensions".into());
        }
        let finite = |v: &[f64]| v.iter().all(|x| x.is_finite());
        let finite_t = |t: &Triplets| t.iter().all(|e| e.2.is_finite());
        if !(finite(&self.q)
            && finite(&self.b_eq)
            && finite(&self.b_in)
            && finite_t(&self.P)
            && finite_t(&self.A_eq)
            && finite_t(&self.A_in))
        {
            return Err("non-finite QP data".into());
        }
        Ok(())
    }

    fn ipm(&self, o: IpmOptions) -> Result<Ipm, String> {
        let IpmOptions {
            exact,
            tol,
            equilibrate,
        } = o;
        let n = self.n;
        let (m_eq, m_in) = (self.b_eq.len(), self.b_in.len());
        let P = csc(n, n, &self.P);
        let mut A = self.A_eq.clone();
        A.extend(self.A_in.iter().map(|&(r, c, v)| (r + m_eq, c, v)));
        let A = csc(m_eq + m_in, n, &A);
        let b: Vec<f64> = self.b_eq.iter().chain(&self.b_in).copied().collect();
        let mut cones = Vec::new();
        if m_eq > 0 {
            cones.push(SupportedConeT::ZeroConeT(m_eq));
        }
        if m_in > 0 {
            cones.push(SupportedConeT::NonnegativeConeT(m_in));
        }
        let settings = DefaultSettingsBuilder::default()
            .verbose(false)
            .equilibrate_enable(equilibrate)
            .max_iter(200)
            .tol_gap_abs(tol)
            .tol_gap_rel(tol)
            .tol_feas(tol)
            .static_regularization_constant(if exact { 1e-14 } else { 1e-8 })
            .iterative_refinement_max_iter(if exact { 50 } else { 10 })
            .iterative_refinement_reltol(if exact { 1e-15 } else { 1e-13 })
            .iterative_refinement_abstol(if exact { 1e-15 } else { 1e-12 })
            .iterative_refinement_stop_ratio(if exact { 1.0 } else { 5.0 })
            .build()
            .map_err(|e| format!("clarabel settings: {e}"))?;
        let mut solver = DefaultSolver::new(&P, &self.q, &A, &b, &cones, settings)
            .map_err(|e| format!("clarabel setup: {e}"))?;
        solver.solve();
        let sol = &solver.solution;
        Ok(Ipm {
            status: sol.status,
            x: sol.x.clone(),
            s: sol.s[m_eq..].to_vec(),
            z: sol.z[m_eq..].to_vec(),
            y: sol.z[..m_eq].to_vec(),
            iterations: sol.iterations,
        })
    }

    /// x and the equality multipliers y of an equality-only QP, with `refine` improved by Newton steps on
    /// the KKT residual (P x + q + A' y, A x - b): the interior-point solve alone carries
    /// the conditioning error of the flat directions into x.
    fn solve_equality(&self, refine: bool) -> Option<(Vec<f64>, Vec<f64>)> {
        let res = self.ipm(IpmOptions::EXACT).ok()?;
        if res.status != SolverStatus::Solved {
            return None;
        }
        let (mut x, mut y) = (res.x, res.y);
        let mut last = f64::INFINITY;
        for _ in 0..if refine { REFINE_ROUNDS } else { 0 } {
            let (rd, rp) = self.kkt_residual(&x, &y);
            let size = rd.iter().chain(&rp).fold(0.0f64, |m, v| m.max(v.abs()));
            if size == 0.0 || size >= 0.5 * last {
                break;
            }
            last = size;
            let step = SparseQp {
                q: rd,
                b_eq: rp.iter().map(|v| -v).collect(),
                ..self.clone()
            };
            let Ok(d) = step.ipm(IpmOptions::EXACT) else {
                break;
            };
            if d.status != SolverStatus::Solved {
                break;
            }
            let (xn, yn): (Vec<f64>, Vec<f64>) = (
                x.iter().zip(&d.x).map(|(a, b)| a + b).collect(),
                y.iter().zip(&d.y).map(|(a, b)| a + b).collect(),
            );
            let (rdn, rpn) = self.kkt_residual(&xn, &yn);
            if rdn.iter().chain(&rpn).fold(0.0f64, |m, v| m.max(v.abs())) >= size {
                break;
            }
            (x, y) = (xn, yn);
        }
        Some((x, y))
    }

    /// (P x + q + A_eq' y, A_eq x - b_eq) with P from its upper triangle.
    fn kkt_residual(&self, x: &[f64], y: &[f64]) -> (Vec<f64>, Vec<f64>) {
        let mut rd = self.q.clone();
        for &(i, j, v) in &self.P {
            rd[i] += v * x[j];
            if i != j {
                rd[j] += v * x[i];
            }
        }
        let mut rp: Vec<f64> = self.b_eq.iter().map(|b| -b).collect();
        for &(r, c, v) in &self.A_eq {
            rd[c] += v * y[r];
            rp[r] += v * x[c];
        }
        (rd, rp)
    }

    /// Solves with tight tolerances (1e-10 on gap and feasibility), verbose off, then
    /// polishes.
    pub fn solve(&self) -> ClarabelResult {
        if let Err(e) = self.check() {
            return failed(&e);
        }
        let mut ipm = match self.ipm(IpmOptions::TIGHT) {
            Ok(r) => r,
            Err(e) => return failed(&e),
        };
        if !matches!(
            ipm.status,
            SolverStatus::Solved
                | SolverStatus::PrimalInfeasible
                | SolverStatus::AlmostPrimalInfeasible
        ) {
            // Stalled at the tight tolerances: clarabel's defaults, then the polish.
            if let Ok(loose) = self.ipm(IpmOptions::DEFAULT_TOL)
                && (loose.status == SolverStatus::Solved
                    || ipm.status != SolverStatus::AlmostSolved)
            {
                ipm = loose;
            }
        }
        if matches!(
            ipm.status,
            SolverStatus::InsufficientProgress | SolverStatus::MaxIterations
        ) {
            // Still stalled: no equilibration (it can amplify the 1e10 spread of the
            // weights), then the polish decides.
            if let Ok(plain) = self.ipm(IpmOptions {
                equilibrate: false,
                ..IpmOptions::DEFAULT_TOL
            }) && plain.status != ipm.status
            {
                ipm = plain;
            }
        }
        let status = match ipm.status {
            SolverStatus::Solved => SolveStatus::Solved,
            SolverStatus::AlmostSolved => SolveStatus::AlmostSolved,
            SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible => {
                SolveStatus::Infeasible
            }
            other => SolveStatus::Failed(format!("clarabel: {other:?}")),
        };
        let mut x = ipm.x.clone();
        let mut polished = false;
        let mut status = status;
        let stalled = matches!(
            ipm.status,
            SolverStatus::InsufficientProgress | SolverStatus::MaxIterations
        );
        if (status.is_solved() || stalled)
            && let Some(p) = self.polish(&ipm.s, &ipm.z)
        {
            // The polished point satisfies the KKT conditions (primal and dual feasible on
            // its working set): a certificate of optimality, even when the interior-point
            // iterate only reached the reduced tolerances or stalled near the optimum.
            x = p;
            polished = true;
            status = SolveStatus::Solved;
        }
        ClarabelResult {
            status,
            x,
            iterations: ipm.iterations,
            polished,
        }
    }

    /// Active-set polish: start from the rows whose dual exceeds their slack, solve the
    /// equality-constrained QP on the working set, add violated rows and drop rows with
    /// negative multipliers, one change per round, at most [`POLISH_ROUNDS`] rounds. Returns x once it satisfies every row (to
    /// 1e-9 of the row's scale) with multipliers >= 0.
    fn polish(&self, slack: &[f64], dual: &[f64]) -> Option<Vec<f64>> {
        self.polish_with(slack, dual, true, 10)
            .or_else(|| self.polish_with(slack, dual, false, POLISH_ROUNDS))
    }

    fn polish_with(
        &self,
        slack: &[f64],
        dual: &[f64],
        bulk: bool,
        rounds: usize,
    ) -> Option<Vec<f64>> {
        let m_in = self.b_in.len();
        let m_eq = self.b_eq.len();
        let mut row_norm = vec![0.0f64; m_in];
        for &(r, _, v) in &self.A_in {
            row_norm[r] = row_norm[r].max(v.abs());
        }
        let mut active: Vec<bool> = (0..m_in).map(|i| dual[i] > slack[i]).collect();
        // The Newton corrections are paid only once a working set looks final.
        let mut refine = false;
        for _ in 0..rounds {
            let rows: Vec<usize> = (0..m_in).filter(|&i| active[i]).collect();
            let mut index = vec![usize::MAX; m_in];
            for (a, &i) in rows.iter().enumerate() {
                index[i] = m_eq + a;
            }
            let mut eq = SparseQp {
                n: self.n,
                P: self.P.clone(),
                q: self.q.clone(),
                A_eq: self.A_eq.clone(),
                b_eq: self.b_eq.clone(),
                ..SparseQp::default()
            };
            for &(r, c, v) in &self.A_in {
                if index[r] != usize::MAX {
                    eq.A_eq.push((index[r], c, v));
                }
            }
            eq.b_eq.extend(rows.iter().map(|&i| self.b_in[i]));
            let (x, y) = eq.solve_equality(refine)?;
            let xmax = x.iter().fold(1.0f64, |m, v| m.max(v.abs()));
            let mut Ax = vec![0.0; m_in];
            for &(r, c, v) in &self.A_in {
                Ax[r] += v * x[c];
            }
            // Scale of the inequality multipliers (the dynamics' multipliers can be far larger).
            let ymax = y[m_eq..].iter().fold(1.0f64, |m, v| m.max(v.abs()));
            // Bulk: every violated row enters and every negative multiplier leaves. Else one
            // change per round: the most negative multiplier leaves, else the most violated
            // row enters.
            let mut drop: Option<(usize, f64)> = None;
            let mut add: Option<(usize, f64)> = None;
            let mut changes = Vec::new();
            for i in 0..m_in {
                if index[i] == usize::MAX {
                    let scale = 1.0 + self.b_in[i].abs() + row_norm[i] * xmax;
                    let v = (Ax[i] - self.b_in[i]) / scale;
                    if v > 1e-9 {
                        changes.push(i);
                        if add.is_none_or(|(_, w)| v > w) {
                            add = Some((i, v));
                        }
                    }
                } else {
                    let y = y[index[i]] / ymax;
                    if y < -1e-9 {
                        changes.push(i);
                        if drop.is_none_or(|(_, w)| y < w) {
                            drop = Some((i, y));
                        }
                    }
                }
            }
            if changes.is_empty() {
                if refine {
                    return Some(x);
                }
                refine = true;
                continue;
            }
            refine = false;
            if bulk {
                for i in changes {
                    active[i] = !active[i];
                }
            } else if let Some((i, _)) = drop.or(add) {
                active[i] = !active[i];
            }
        }
        None
    }
}

fn failed(msg: &str) -> ClarabelResult {
    ClarabelResult {
        status: SolveStatus::Failed(msg.to_string()),
        x: Vec::new(),
        iterations: 0,
        polished: false,
    }
}
