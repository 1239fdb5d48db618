//! Dense QP kernel: a dual active-set method of the Goldfarb-Idnani family.
//!
//! Solves
//!
//! ```text
//! minimize 1/2 x'Hx + f'x   subject to   lb <= x <= ub,   l <= Ax <= u
//! ```
//!
//! with H symmetric positive definite (only its lower triangle is read), A dense row-major.
//! A side with |v| >= 1e20 is infinite; `l = u` (or `lb = ub`) is an equality, which stays in
//! the working set. Per solve: one Cholesky factorization H = LL', then J = L^-T; the active
//! normals N are kept as J'N = [R; 0] (R upper triangular), updated by a Householder
//! reflection (add) or Givens rotations (drop) in O(n^2) per working-set change. Bounds use
//! their unit normals (a row of J) instead of dense rows. A linearly dependent new normal
//! makes a pure dual ("partial") step that drops a constraint, or proves infeasibility. The
//! entering constraint is the most violated one in the H^-1 metric (violation divided by
//! sqrt(c'H^-1 c), as in DAQP), which makes the iterations independent of the units of x; a
//! row is only re-evaluated once the path x has travelled since its last evaluation could
//! have reached a side, and between full passes over the rows only the few most violated
//! at the last one are priced (partial pricing; optimality is always checked by a full
//! pass). A warm start that goes badly restarts cold ([`QpSolver::solve_warm`]).
//!
//! # Soft rows
//!
//! Row i with a finite penalty `rho_i > 0` (in [`QpData::rho`]; [`HARD`] otherwise) is soft:
//! it gets a free slack `s_i` costing `rho_i/2 s_i^2` and reads `l_i <= a_i'x - s_i <= u_i`.
//! The slacks are not variables of the data: the kernel works in the augmented space
//! (x, s) with `H_aug = blockdiag(H, diag(rho))` and brings the coordinate of `s_i` in only
//! when row i first enters the working set during a solve (J gains the entry
//! `1/sqrt(rho_i)` on a new inactive column; the row's normal is `[a_i; -1]`). The working
//! dimension n + (slacks in use) is bounded by the storage's capacity W: at capacity the
//! coordinate of a soft row that has left the working set is released (its slack is 0);
//! a solve that needs more than W - n soft rows in the working set at once stops with
//! [`Status::CapacityExceeded`]. A soft row's normal is never dependent on the others, so
//! soft rows never make a problem infeasible.
//!
//! A warm start of more than n/4 members folds its soft inequality members into the Hessian
//! instead: row i held at its side b with its free slack adds `rho_i/2 (a_i'x - b)^2` to the
//! objective, so the solve runs on `H + sum rho_i a_i a_i'` with neither slack coordinates
//! nor factor updates for them. It is accepted if every folded row's multiplier `-rho_i (a_i'x - b)` (times the
//! side's sign) ends with the right sign; else the wrong ones leave the Hessian in place: each
//! gets its slack coordinate inside the current factorization (an O(n^2) update of J, no new
//! factorization) and the iteration goes on from there, until every row still folded has the
//! right sign. Only if that update would be inaccurate (the row dominates the Hessian along
//! its normal) is the solve repeated without the wrong ones (twice at most), then with slack
//! coordinates for all. With rows folded, the warm bound members are factored last (a
//! permuted factorization in which they need no update of J either).
//!
//! A warm start without folded rows builds its working set without J first: a member's
//! `J'n` is `L^-1 n` and the Householder reflections of the members before it (no pass over
//! J). Negative multipliers are then dropped without J as well (R is retriangulated by Givens
//! rotations, which are recorded, and J'f and R^-T b rotated with it). If then no constraint
//! is violated, that is the solution and neither J nor L^-1 is formed: a tick without a
//! working-set change (or with members only leaving) costs the factorization, a triangular
//! solve per member and one pass over the rows (or the caller's row products,
//! [`QpSolver::solve_warm_with_rows`], for rows whose structure makes A x cheaper than reading
//! A). Else J is formed from the reflections and the rotations and the solve goes on as from
//! any start. The members are reduced four
//! at a time (a soft member's slack coordinate joins with it) and J is formed by blocks of
//! four reflections, at any size of the set ([`QpSolver::warm_blocked`]), when every member
//! fits the capacity with its slack coordinate; else the set is built member by member,
//! without J only below n/4 members. A warm set of at most n/4 members is not folded (the
//! deferred start is cheaper than factoring a folded Hessian with its inverse).
//!
//! # Arithmetic
//!
//! With the `std` feature on x86-64 the dense kernels (factorization, inverse factor,
//! triangular solves, row products) and the vector kernels of the iteration (pricing's row
//! values, J'n, combinations of rows of J, the back substitution with R, the Householder and
//! Givens updates, the working set's KKT solve) run in AVX2+FMA copies when the CPU has both
//! (detected at run time); their results differ from the baseline kernels' by rounding only.
//!
//! # Multipliers (sign convention)
//!
//! With row multipliers `y` and bound multipliers `z` the KKT conditions are
//!
//! ```text
//! Hx + f + A'y + z = 0,
//! y_i < 0 only if a_i'x = l_i,  y_i > 0 only if a_i'x = u_i  (same for z_j with lb_j, ub_j),
//! ```
//!
//! i.e. a positive multiplier pushes against an upper side, a negative one against a lower
//! side (the OSQP / qpsolvers convention). For a soft row stationarity in `s_i` gives
//! `y_i = rho_i s_i`.
//!
//! # Storage
//!
//! One implementation runs at fixed sizes ([`ArrayStorage`], arrays whose sizes are const
//! generics: what generated code instantiates) and at run-time sizes ([`VecStorage`], std
//! only). The problem data lives in the storage and is filled in place through
//! [`QpSolver::data_mut`]; nothing allocates after construction.
//!
//! ```
//! use mpc_runtime::qp::{ArrayStorage, QpSolver, Settings, Status};
//! // minimize 1/2 |x|^2 - x0 - x1  s.t.  x0 + x1 <= 1,  x0 <= 0.25
//! let mut qp = QpSolver::new(ArrayStorage::<2, 1>::new(), Settings::default()).unwrap();
//! let d = qp.data_mut();
//! d.H.copy_from_slice(&[1.0, 0.0, 0.0, 1.0]);
//! d.f.copy_from_slice(&[-1.0, -1.0]);
//! d.ub[0] = 0.25;
//! d.A.copy_from_slice(&[1.0, 1.0]);
//! d.u[0] = 1.0;
//! assert_eq!(qp.solve(), Status::Solved);
//! assert!((qp.x()[0] - 0.25).abs() < 1e-12 && (qp.x()[1] - 0.75).abs() < 1e-12);
//! // Next tick: change the data in place and start from this tick's working set.
//! qp.data_mut().f[1] = -0.5;
//! assert_eq!(qp.solve_warm(), Status::Solved);
//! assert!((qp.x()[1] - 0.5).abs() < 1e-12);
//! ```

mod linalg;
mod settings;
mod solver;
mod storage;

#[cfg(feature = "bench-kernels")]
#[doc(hidden)]
pub use linalg::bench as kernels;
pub use settings::{Settings, SettingsBuilder};
pub use solver::QpSolver;
#[cfg(feature = "std")]
pub use storage::VecStorage;
pub use storage::{ArrayStorage, QpData, QpDataRef, Storage, Work};

/// Row products a_i'x computed by the caller from the structure of its rows, for
/// [`QpSolver::solve_warm_with_rows`] (a condensed MPC's rows are Toeplitz in the plan, so
/// A x is a short convolution per input where a pass over A reads every stored entry).
pub trait RowProducts {
    /// Writes `out[i] = a_i'x` for every row i of the data as loaded for the solve (over the
    /// row's support, without a soft row's slack), to rounding: x has n entries, out m. The
    /// kernel does not check them against A; a wrong product can make it accept a warm
    /// working set whose x violates that row.
    fn row_products(&self, x: &[f64], out: &mut [f64]);

    /// Whether the caller leaves rows of A unstored for this solve, to be written by
    /// [`Self::write_row`] when the kernel first reads them: a warm start that is accepted
    /// reads only its members' rows, so rows the caller can write cheaply on demand (a
    /// condensed MPC's contact rows, d times a joint torque row) then cost a few row writes
    /// per tick instead of all of them. Default: every row is stored.
    fn unwritten_rows(&self) -> bool {
        false
    }

    /// Writes the support of row i (`row` has its [`QpData::row_len`] entries; the entries
    /// beyond are not read) as it is for this solve if i is a row the caller leaves
    /// unstored, and leaves a stored row as it is. The kernel does not check the row.
    fn write_row(&self, i: usize, row: &mut [f64]) {
        let _ = (i, row);
    }

    /// Writes every row the caller leaves unstored into `A` (m rows of n entries, row-major;
    /// row i's support is its first `row_len[i]` entries), as [`Self::write_row`] one row at
    /// a time would: for a caller whose rows share their arithmetic (a condensed MPC's
    /// contact rows repeat one product per lag across the stages), when the iteration needs
    /// them all. Default: [`Self::write_row`] for each row.
    fn write_rows(&self, A: &mut [f64], n: usize, row_len: &[usize]) {
        for (i, (row, &len)) in A.chunks_exact_mut(n.max(1)).zip(row_len).enumerate() {
            self.write_row(i, &mut row[..len.min(n)]);
        }
    }
}

/// Magnitude from which a bound counts as infinite.
pub const INFINITY: f64 = 1e20;

/// The penalty of a hard row (any penalty >= [`INFINITY`] counts as hard).
pub const HARD: f64 = f64::INFINITY;

/// A constraint of the problem: a simple bound on `x[i]` or row `i` of `l <= Ax <= u`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Constraint {
    Bound(usize),
    Row(usize),
}

/// Which side of a two-sided constraint is active (an equality is reported as `Lower`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Side {
    Lower,
    Upper,
}

/// One member of the working set.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Active {
    pub constraint: Constraint,
    pub side: Side,
}

/// What is wrong with the problem data.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum InputError {
    /// `H[row][col]` (lower triangle) is NaN or infinite (|v| >= 1e20 counts as infinite in
    /// H, f and A too).
    NonFiniteHessian { row: usize, col: usize },
    /// `f[i]` is NaN or infinite.
    NonFiniteLinear(usize),
    /// `A[row][col]` is NaN or infinite.
    NonFiniteRow { row: usize, col: usize },
    /// A side of the constraint is NaN.
    NanBound(Constraint),
    /// Lower side above upper side, or an equality at infinity.
    CrossedBounds(Constraint),
    /// `rho[row]` is NaN or <= 0 (a soft row needs a penalty > 0; [`HARD`] for a hard row).
    InvalidPenalty(usize),
}

/// Outcome of a solve.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Status {
    /// No solve has run yet.
    Unsolved,
    /// x is optimal within the tolerances of [`Settings`].
    Solved,
    /// No x satisfies the constraints: `blocking` could not be added to the working set, and
    /// the working set left in the solver ([`QpSolver::working_set`]) with `blocking`
    /// certifies it (blocking's normal is a combination of the working normals with
    /// multipliers of the wrong sign). A zero row with `0` outside `[l, u]` has an empty
    /// certificate.
    PrimalInfeasible { blocking: Active },
    /// The iteration cap was reached; x is the last (dual feasible, primal infeasible) iterate.
    MaxIterations,
    /// H has a clearly negative pivot: the problem is not convex.
    NotConvex,
    /// H is numerically singular (or a factorization lost accuracy).
    NumericalError,
    /// The data contain NaN / infinite entries where not allowed, or crossed bounds.
    InvalidInput(InputError),
    /// More soft rows had to be in the working set at once than the storage's capacity
    /// W - n allows; x is the last iterate. Reported as numerical_error: a sizing problem.
    CapacityExceeded,
}

impl Status {
    /// The exchange-format name: solved, infeasible, max_iterations, numerical_error,
    /// invalid_input (non-convex H and exceeded capacity are reported as numerical_error).
    pub fn as_str(&self) -> &'static str {
        match self {
            Status::Unsolved => "unsolved",
            Status::Solved => "solved",
            Status::PrimalInfeasible { .. } => "infeasible",
            Status::MaxIterations => "max_iterations",
            Status::NotConvex | Status::NumericalError | Status::CapacityExceeded => {
                "numerical_error"
            }
            Status::InvalidInput(_) => "invalid_input",
        }
    }
}

/// Errors of setting up a solver (sizes and settings); solve-time problems are a [`Status`].
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SetupError {
    /// A buffer has the wrong length.
    #[error("{name}: has {got} entries, expected {expected}")]
    Length {
        name: &'static str,
        got: usize,
        expected: usize,
    },
    /// The working dimension capacity is below the number of variables.
    #[error("working dimension capacity {capacity} is below the {variables} variables")]
    Capacity { capacity: usize, variables: usize },
    /// A setting is out of range.
    #[error("setting {name}: {message}")]
    Setting {
        name: &'static str,
        message: &'static str,
    },
}
