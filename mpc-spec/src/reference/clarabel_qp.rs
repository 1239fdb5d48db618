//! A QP in triplet form solved with clarabel: minimize 1/2 x'Px + q'x subject to
//! A_eq x = b_eq (ZeroCone) and A_in x <= b_in (NonnegativeCone on b_in - A_in x).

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

impl SparseQp {
    /// Solves with tight tolerances (1e-10 on gap and feasibility), verbose off.
    pub fn solve(&self) -> ClarabelResult {
        let n = self.n;
        let (m_eq, m_in) = (self.b_eq.len(), self.b_in.len());
        let in_range = |t: &Triplets, rows: usize| t.iter().all(|e| e.0 < rows && e.1 < n);
        if self.q.len() != n
            || !in_range(&self.P, n)
            || self.P.iter().any(|e| e.0 > e.1)
            || !in_range(&self.A_eq, m_eq)
            || !in_range(&self.A_in, m_in)
        {
            return failed("inconsistent QP dimensions");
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
            return failed("non-finite QP data");
        }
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
        let settings = match DefaultSettingsBuilder::default()
            .verbose(false)
            .max_iter(200)
            .tol_gap_abs(1e-10)
            .tol_gap_rel(1e-10)
            .tol_feas(1e-10)
            .tol_ktratio(1e-8)
            .build()
        {
            Ok(s) => s,
            Err(e) => return failed(&format!("clarabel settings: {e}")),
        };
        let mut solver = match DefaultSolver::new(&P, &self.q, &A, &b, &cones, settings) {
            Ok(s) => s,
            Err(e) => return failed(&format!("clarabel setup: {e}")),
        };
        solver.solve();
        let sol = &solver.solution;
        let status = match sol.status {
            SolverStatus::Solved => SolveStatus::Solved,
            SolverStatus::AlmostSolved => SolveStatus::AlmostSolved,
            SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible => {
                SolveStatus::Infeasible
            }
            other => SolveStatus::Failed(format!("clarabel: {other:?}")),
        };
        ClarabelResult {
            status,
            x: sol.x.clone(),
            iterations: sol.iterations,
        }
    }
}

fn failed(msg: &str) -> ClarabelResult {
    ClarabelResult {
        status: SolveStatus::Failed(msg.to_string()),
        x: Vec::new(),
        iterations: 0,
    }
}
