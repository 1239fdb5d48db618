//! The Goldfarb-Idnani dual active-set iteration over a [`Storage`].
//!
//! Invariant between working-set changes: x minimizes the objective subject to the working
//! constraints held as equalities, with multipliers `uact >= 0` on working inequalities.
//! Constraints are written `s * c'x >= s * b` with `s = +1` for a lower side (`b = lo`) and
//! `s = -1` for an upper side (`b = hi`); `J'N = [R; 0]` with `J = L^-T Q` (`Jt` holds J'
//! row-major, so rows of Jt are the columns of J) and R upper triangular, stored by columns.
//!
//! The space is the augmented one of soft rows (see [`super`]): coordinates `0..n` are x,
//! coordinates `n..nw` the slacks brought in so far (`slot[i]` is row i's coordinate,
//! `coord_row` the inverse). Jt and R have row stride W (the capacity); only the leading
//! `nw` columns of Jt and entries of x, d, z are live.

use super::linalg::{
    Factor, axpy, back_solve, back_substitute, block_reflect, bounds_violated, cholesky_checked,
    cholesky_inverse, combine_rows, dot, dot4, forward_solve, forward_solve_four, householder_rows,
    invert_factor, lanes_to_columns, lower_finite, lower_row_norm, member_reflection, reflect_four,
    reflect_range, reversed_row_norm, rotate, row_norms, row_products, row_squares, row_values,
    rows_times, rows_violated, scaled_square, sides_scan, two_rows, violates, working_set_solve,
};
use super::storage::{QpData, QpDataRef, Storage, Work};
use super::{
    Active, Constraint, HARD, INFINITY, InputError, RowProducts, Settings, SetupError, Side, Status,
};

/// `slot[i]` of a row without a slack coordinate.
const NONE: usize = usize::MAX;

/// Rows kept from one pricing pass to be priced first by the next ([`Kernel::most_violated`]).
const CANDIDATES: usize = 16;

/// A candidate (or bound) violated by at least this fraction of the last full pass's largest
/// violation enters without a full pass ([`Kernel::most_violated`]). On the qp bench's
/// problems 0.3 beat 0.5 by 3..6 % in cold solves (a few more working-set changes at n 60 and
/// 90, fewer full passes); 0.2 and 0.1 took markedly more changes.
const PARTIAL: f64 = 0.3;

/// Rows priced per call of [`Kernel::price_rows`] in a full pass.
const PRICE_CHUNK: usize = 64;

/// The most violated rows of a pass, by decreasing violation.
struct Top {
    id: [usize; CANDIDATES],
    viol: [f64; CANDIDATES],
    len: usize,
}

impl Top {
    fn new() -> Self {
        Top {
            id: [0; CANDIDATES],
            viol: [0.0; CANDIDATES],
            len: 0,
        }
    }

    fn insert(&mut self, i: usize, viol: f64) {
        if self.len == CANDIDATES && viol <= self.viol[CANDIDATES - 1] {
            return;
        }
        let mut k = self.len.min(CANDIDATES - 1);
        while k > 0 && self.viol[k - 1] < viol {
            self.id[k] = self.id[k - 1];
            self.viol[k] = self.viol[k - 1];
            k -= 1;
        }
        self.id[k] = i;
        self.viol[k] = viol;
        self.len = (self.len + 1).min(CANDIDATES);
    }
}

/// A round of [`Kernel::drop_negative_multipliers`] drops every inequality member whose
/// multiplier is at most this fraction of the most negative one (all negative ones at once
/// overshoot: at the bench's shift 0.05 the warm solve then needed 37 instead of 15
/// iterations to add wrongly dropped members back).
const DROP_FRACTION: f64 = 0.5;

/// Working-set changes a warm start may take beyond 1.5 times the cost estimate of a cold
/// start before the solve restarts cold.
const WARM_BUDGET: usize = 10;

/// A soft row is only folded into the Hessian while rho_i |a_i|^2 stays below this multiple of
/// the largest diagonal entry of H: the slack a'x - b of a folded row is a difference, whose
/// rounding rho amplifies (folding the C-Runner's rows, at 3e3..5e3, moved plans up to 8e-6
/// along flat directions of the cost; the humanoid's warm members are at 0.2..3e3, those up
/// to 1e3 are folded: at the former limit 1e2 the dozen between 1e2 and 1e3 per tick each
/// cost a slack coordinate and a Householder update of J).
const FOLD_LIMIT: f64 = 1e3;

/// Folded solves from a corrected warm list (when the wrong rows cannot be unfolded in place,
/// [`Kernel::unfold_wrong`]) before the warm start falls back to slack coordinates for every
/// soft member.
const REFOLDS: usize = 2;

/// A folded row is only unfolded in place ([`Kernel::unfold_row`]) while 1 - rho a'Hf^-1 a,
/// the ratio of the determinants of the Hessian without and with the row, stays above this:
/// below, taking the row out of the inverse factor would lose too many digits, and the solve
/// is repeated from a new factorization instead.
const UNFOLD_GAP: f64 = 1e-10;

/// The dense QP solver over a storage `S` (see the module docs of [`super`]).
#[derive(Debug)]
pub struct QpSolver<S: Storage> {
    storage: S,
    settings: Settings,
    n: usize,
    m: usize,
    /// Capacity of the working dimension (n plus the slacks one solve may bring in).
    cap: usize,
    /// Working-set size.
    q: usize,
    /// Working dimension at the end of the last solve.
    nw: usize,
    iterations: usize,
    /// Working-set changes of the last cold start (the warm budget's estimate).
    cold_iterations: Option<usize>,
    restarted: bool,
    /// Folded rows the last solve unfolded in place.
    unfolded: usize,
    /// The last solve built its warm working set four members at a time.
    blocked: bool,
    /// The caller wrote |a_i|^2 of every row through [`Self::data_and_row_squares_mut`] for
    /// the next solve; any other access to the data clears it.
    given_squares: bool,
    /// The last solve left rows of A unwritten ([`RowProducts::unwritten_rows`]).
    unwritten: bool,
    status: Status,
    objective: f64,
}

impl<S: Storage> QpSolver<S> {
    /// Checks the storage's buffer lengths once; afterwards no operation allocates or can
    /// index out of bounds.
    pub fn new(mut storage: S, settings: Settings) -> Result<Self, SetupError> {
        let (n, m, cap) = (storage.n(), storage.m(), storage.w());
        if cap < n {
            return Err(SetupError::Capacity {
                capacity: cap,
                variables: n,
            });
        }
        {
            let (data, w) = storage.parts();
            let checks: [(&'static str, usize, usize); 42] = [
                ("H", data.H.len(), n * n),
                ("f", data.f.len(), n),
                ("lb", data.lb.len(), n),
                ("ub", data.ub.len(), n),
                ("A", data.A.len(), m * n),
                ("l", data.l.len(), m),
                ("u", data.u.len(), m),
                ("rho", data.rho.len(), m),
                ("row_len", data.row_len.len(), m),
                ("Jt", w.Jt.len(), cap * cap),
                ("R", w.R.len(), cap * cap),
                ("Li", w.Li.len(), n * n),
                ("Hf", w.Hf.len(), n * n),
                ("fold", w.fold.len(), m),
                ("x", w.x.len(), cap),
                ("d", w.d.len(), cap),
                ("z", w.z.len(), cap),
                ("r", w.r.len(), cap),
                ("uact", w.uact.len(), cap),
                ("zb", w.zb.len(), n),
                ("feff", w.feff.len(), n),
                ("xprev", w.xprev.len(), n),
                ("act_id", w.act_id.len(), cap),
                ("act_side", w.act_side.len(), cap),
                ("warm_id", w.warm_id.len(), cap),
                ("warm_side", w.warm_side.len(), cap),
                ("bstate", w.bstate.len(), n),
                ("rnorm", w.rnorm.len(), m),
                ("rthr", w.rthr.len(), m),
                ("y", w.y.len(), m),
                ("rstate", w.rstate.len(), m),
                ("slot", w.slot.len(), m),
                ("coord_row", w.coord_row.len(), cap),
                ("sl", w.sl.len(), m),
                ("due", w.due.len(), m),
                ("hbound", w.hbound.len(), n),
                ("hrow", w.hrow.len(), m),
                ("rthr_h", w.rthr_h.len(), m),
                ("rinv", w.rinv.len(), m),
                ("hlow", w.hlow.len(), m),
                ("dscale", w.dscale.len(), n),
                ("blk", w.blk.len(), 4 * cap),
            ];
            for (name, got, expected) in checks {
                if got != expected {
                    return Err(SetupError::Length {
                        name,
                        got,
                        expected,
                    });
                }
            }
        }
        Ok(QpSolver {
            storage,
            settings,
            n,
            m,
            cap,
            q: 0,
            nw: n,
            iterations: 0,
            cold_iterations: None,
            restarted: false,
            unfolded: 0,
            blocked: false,
            given_squares: false,
            unwritten: false,
            status: Status::Unsolved,
            objective: f64::NAN,
        })
    }

    /// Number of variables.
    pub fn n(&self) -> usize {
        self.n
    }
    /// Number of rows of A.
    pub fn m(&self) -> usize {
        self.m
    }
    /// Capacity of the working dimension (n plus the soft-row slacks one solve may use).
    pub fn capacity(&self) -> usize {
        self.cap
    }
    /// Working dimension at the end of the last solve: n plus the slack coordinates then in
    /// use (coordinates of soft rows that left the working set are only released when the
    /// capacity is reached).
    pub fn working_dimension(&self) -> usize {
        self.nw
    }
    pub fn settings(&self) -> &Settings {
        &self.settings
    }
    pub fn settings_mut(&mut self) -> &mut Settings {
        &mut self.settings
    }

    /// The problem data, to fill in place before [`Self::solve`].
    pub fn data_mut(&mut self) -> QpData<'_> {
        self.given_squares = false;
        self.storage.parts().0
    }

    /// The problem data and m slots for the squared row lengths |a_i|^2 (over the row's
    /// support, without a soft row's slack), to fill in place before the next solve, which
    /// then takes those instead of computing them from A: for a caller that knows them at
    /// less cost (rows with constant entries, rows that are a multiple of a known one). Every
    /// slot must be written with |a_i|^2 of the row as loaded (to rounding): a slot is not
    /// checked against A and keeps no value from an earlier solve. Only the next solve uses
    /// them; [`Self::data_mut`] or [`Self::load`] in between reverts to computing them.
    pub fn data_and_row_squares_mut(&mut self) -> (QpData<'_>, &mut [f64]) {
        self.given_squares = true;
        let (data, w) = self.storage.parts();
        (data, w.rnorm)
    }
    pub fn data(&self) -> QpDataRef<'_> {
        self.storage.data()
    }

    /// Copies dense row-major data in (checking lengths), every row hard and dense: a
    /// convenience for tests and files.
    pub fn load(
        &mut self,
        H: &[f64],
        f: &[f64],
        lb: &[f64],
        ub: &[f64],
        A: &[f64],
        l: &[f64],
        u: &[f64],
    ) -> Result<(), SetupError> {
        let (n, m) = (self.n, self.m);
        for (name, got, expected) in [
            ("H", H.len(), n * n),
            ("f", f.len(), n),
            ("lb", lb.len(), n),
            ("ub", ub.len(), n),
            ("A", A.len(), m * n),
            ("l", l.len(), m),
            ("u", u.len(), m),
        ] {
            if got != expected {
                return Err(SetupError::Length {
                    name,
                    got,
                    expected,
                });
            }
        }
        let d = self.data_mut();
        d.H.copy_from_slice(H);
        d.f.copy_from_slice(f);
        d.lb.copy_from_slice(lb);
        d.ub.copy_from_slice(ub);
        d.A.copy_from_slice(A);
        d.l.copy_from_slice(l);
        d.u.copy_from_slice(u);
        d.rho.fill(HARD);
        d.row_len.fill(n);
        Ok(())
    }

    /// [`Self::load`] with row penalties `rho` ([`HARD`] or a finite value > 0 per row).
    #[allow(clippy::too_many_arguments)]
    pub fn load_soft(
        &mut self,
        H: &[f64],
        f: &[f64],
        lb: &[f64],
        ub: &[f64],
        A: &[f64],
        l: &[f64],
        u: &[f64],
        rho: &[f64],
    ) -> Result<(), SetupError> {
        if rho.len() != self.m {
            return Err(SetupError::Length {
                name: "rho",
                got: rho.len(),
                expected: self.m,
            });
        }
        self.load(H, f, lb, ub, A, l, u)?;
        self.data_mut().rho.copy_from_slice(rho);
        Ok(())
    }

    /// Status of the last solve.
    pub fn status(&self) -> Status {
        self.status
    }
    /// Steps of the dual active-set loop in the last solve (adds, drops, dual steps; rebuilding
    /// a warm working set and dropping its negative multipliers are not counted).
    pub fn iterations(&self) -> usize {
        self.iterations
    }
    /// Working-set changes of the most recent cold start (a [`Self::solve`] or a warm start
    /// that restarted cold): the estimate that bounds the repair of a warm start.
    pub fn cold_iterations(&self) -> Option<usize> {
        self.cold_iterations
    }
    /// Folded warm members (module docs of [`super`]) whose multiplier ended with the wrong
    /// sign and that the last solve gave their slack coordinate in place, without a new
    /// factorization.
    pub fn unfolded_in_place(&self) -> usize {
        self.unfolded
    }
    /// The last solve built its warm working set without J, four members at a time, and
    /// formed J (if it was needed) by blocks of four reflections: the path of a warm start
    /// that folded no soft row and whose members fit the capacity with their slack
    /// coordinates.
    pub fn warm_blocked(&self) -> bool {
        self.blocked
    }
    /// The last [`Self::solve_warm`] abandoned its working set and restarted cold.
    pub fn warm_restarted(&self) -> bool {
        self.restarted
    }
    /// 1/2 x'Hx + f'x + sum rho_i/2 s_i^2 at [`Self::x`], [`Self::slacks`] (NaN before a
    /// solve or after invalid input).
    pub fn objective(&self) -> f64 {
        self.objective
    }
    /// The last iterate (the solution if solved): the n variables.
    pub fn x(&self) -> &[f64] {
        &self.storage.work().x[..self.n]
    }
    /// The slack of every row at the last iterate: s_i of a soft row, 0 for a hard one.
    pub fn slacks(&self) -> &[f64] {
        self.storage.work().sl
    }
    /// Row multipliers y (sign convention in the module docs of [`super`]; `y_i = rho_i s_i`
    /// for a soft row).
    pub fn row_duals(&self) -> &[f64] {
        self.storage.work().y
    }
    /// Bound multipliers z (sign convention in the module docs of [`super`]).
    pub fn bound_duals(&self) -> &[f64] {
        self.storage.work().zb
    }
    /// The row lengths the last solve priced with: |a_i| of a hard row, |[a_i; -1]| of a
    /// soft one (computed from A, or from [`Self::data_and_row_squares_mut`]'s squares).
    pub fn row_norms(&self) -> &[f64] {
        self.storage.work().rnorm
    }

    /// The working set of the last solve: where [`Self::solve_warm`] starts next time.
    pub fn working_set(&self) -> impl Iterator<Item = Active> + '_ {
        let w = self.storage.work();
        let n = self.n;
        w.act_id[..self.q]
            .iter()
            .zip(&w.act_side[..self.q])
            .map(move |(&c, &s)| Active {
                constraint: if c < n {
                    Constraint::Bound(c)
                } else {
                    Constraint::Row(c - n)
                },
                side: if s > 0 { Side::Lower } else { Side::Upper },
            })
    }

    /// Replaces the stored working set (the start of the next [`Self::solve_warm`]). Entries
    /// with out-of-range indices, duplicates and entries beyond the capacity are skipped;
    /// returns how many were kept. Whether they can be used is decided by the solve.
    pub fn set_working_set(&mut self, set: &[Active]) -> usize {
        let (n, m) = (self.n, self.m);
        let cap = self.cap;
        let (_, w) = self.storage.parts();
        let mut q = 0;
        for a in set {
            if q >= cap {
                break;
            }
            let id = match a.constraint {
                Constraint::Bound(i) if i < n => i,
                Constraint::Row(i) if i < m => n + i,
                _ => continue,
            };
            if w.act_id[..q].contains(&id) {
                continue;
            }
            w.act_id[q] = id;
            w.act_side[q] = if a.side == Side::Lower { 1 } else { -1 };
            q += 1;
        }
        self.q = q;
        q
    }

    /// Cold start: from the unconstrained minimum (plus equalities).
    pub fn solve(&mut self) -> Status {
        self.q = 0;
        self.run(false, None)
    }

    /// Warm start from the stored working set (the previous solve's, or
    /// [`Self::set_working_set`]'s). Members that are dependent, refer to an infinite side or
    /// have negative multipliers are dropped first. A set that loses more than half its
    /// usable members that way, or whose repair takes more than 1.5 times the last cold
    /// start's iterations plus 10, is abandoned for a cold start ([`Self::warm_restarted`];
    /// the iterations of both phases count). Soft members are first folded into the Hessian
    /// (module docs of [`super`]).
    pub fn solve_warm(&mut self) -> Status {
        self.run(true, None)
    }

    /// [`Self::solve_warm`] with the row products a_i'x of the warm start's violation check
    /// (every row at the warm set's x) computed by `rows` instead of by a pass over A: for a
    /// caller whose rows have a structure that makes A x cheaper than reading A (Toeplitz rows
    /// of a condensed MPC, rows that are multiples of others). `rows` must give the products
    /// of the rows as loaded for this solve, to rounding ([`RowProducts`]); the iteration, if
    /// the warm set is not optimal, prices rows from A as always.
    ///
    /// Rows the caller left unstored ([`RowProducts::unwritten_rows`]) are written into A by
    /// [`RowProducts::write_row`] before the solve reads them: only the warm members' if the
    /// warm set is accepted, every row once the iteration or a pass over A needs them. A
    /// reader of [`Self::data`]'s A has the rest written by [`Self::write_unwritten_rows`]
    /// first. A later [`Self::solve`] or [`Self::solve_warm`] takes A as stored.
    pub fn solve_warm_with_rows(&mut self, rows: &dyn RowProducts) -> Status {
        self.run(true, Some(rows))
    }

    /// Writes the rows the last [`Self::solve_warm_with_rows`] left unwritten
    /// ([`RowProducts::unwritten_rows`]) from `rows`, the same source: afterwards
    /// [`Self::data`] holds the full A of that solve.
    pub fn write_unwritten_rows(&mut self, rows: &dyn RowProducts) {
        if !self.unwritten {
            return;
        }
        let data = self.storage.parts().0;
        rows.write_rows(data.A, self.n, data.row_len);
        self.unwritten = false;
    }

    fn run(&mut self, warm: bool, rows: Option<&dyn RowProducts>) -> Status {
        let (n, m, cap) = (self.n, self.m, self.cap);
        let q_warm = if warm { self.q } else { 0 };
        let (data, w) = self.storage.parts();
        let unwritten = rows.is_some_and(|r| r.unwritten_rows());
        let mut k = Kernel {
            n,
            m,
            cap,
            nw: n,
            q: 0,
            iter: 0,
            limit: self.settings.max_iter,
            cold_est: self.cold_iterations,
            equalities: 0,
            usable: 0,
            nfold: 0,
            unfolded: 0,
            blocked: false,
            given_squares: self.given_squares,
            li_stale: false,
            restarted: false,
            deferred: false,
            rev: false,
            linear_ready: false,
            nrefl: 0,
            nrot: 0,
            equality_free: false,
            hessian_checked: false,
            lengths_stale: true,
            path: 0.0,
            hpath: 0.0,
            prox: 0.0,
            s: &self.settings,
            H: data.H,
            f: data.f,
            lb: data.lb,
            ub: data.ub,
            A: data.A,
            l: data.l,
            u: data.u,
            rho: data.rho,
            row_len: data.row_len,
            rows,
            unwritten,
            w,
            cand: [0; CANDIDATES],
            ncand: 0,
            full_best: f64::INFINITY,
            hlam: f64::INFINITY,
            deferred_quad: f64::NAN,
            products: false,
        };
        let status = k.solve(q_warm);
        self.q = k.q;
        self.nw = k.nw;
        self.iterations = k.iter;
        self.cold_iterations = k.cold_est;
        self.restarted = k.restarted;
        self.unfolded = k.unfolded;
        self.blocked = k.blocked;
        self.unwritten = k.unwritten;
        self.given_squares = false;
        self.objective = match status {
            Status::InvalidInput(_) | Status::NotConvex | Status::NumericalError => f64::NAN,
            _ => k.objective(),
        };
        self.status = status;
        status
    }
}

/// Borrowed state of one solve.
struct Kernel<'a> {
    n: usize,
    m: usize,
    /// Capacity of the working dimension, also the row stride of Jt and R.
    cap: usize,
    /// Working dimension: n plus the slack coordinates brought in so far.
    nw: usize,
    q: usize,
    iter: usize,
    /// Iteration cap of the current phase (a warm phase has a budget below max_iter).
    limit: usize,
    /// Estimated working-set changes of a cold start (the last cold run's).
    cold_est: Option<usize>,
    /// Members of the starting working set that are equalities.
    equalities: usize,
    /// Warm members with a usable side and normal.
    usable: usize,
    /// Soft warm members folded into the Hessian (`fold[..nfold]`, see [`Kernel::fold_warm`]).
    nfold: usize,
    /// Folded rows given their slack coordinate in place during this solve
    /// ([`Kernel::unfold_wrong`]).
    unfolded: usize,
    /// A start of this solve was built by [`Kernel::add_blocked`].
    blocked: bool,
    /// rnorm holds the caller's |a_i|^2 ([`QpSolver::data_and_row_squares_mut`]).
    given_squares: bool,
    /// Li no longer is the inverse factor of the Hessian in use (a row was unfolded in place):
    /// [`Kernel::hnorm_row_inv`] reads J instead.
    li_stale: bool,
    /// The warm start was abandoned for a cold one.
    restarted: bool,
    /// The starting working set is being built without J ([`Self::add_deferred`]): Li holds
    /// L' (of the reversed Hessian with `rev`), R's columns hold the Householder vectors
    /// below their diagonal and z their weights.
    deferred: bool,
    /// Li holds the factor of the reversed Hessian P H P = L L' (P reverses x's coordinates):
    /// J0 = P L^-T P = U^-T with U = P L P upper triangular, H = U U'. A row supported on its
    /// first s entries (the condensed MPC rows, [`QpData::row_len`]) then has J0'a = U^-1 a
    /// supported there too, and with the members ordered by that support
    /// ([`Kernel::sort_warm`]) each reflection of the deferred start ends near its member's
    /// support ([`Kernel::set_reflection_end`]): the start's solves, reflections and the forming of
    /// J touch a fraction of the entries. Set for deferred starts only.
    rev: bool,
    /// The blocked start left J'f in blk[..nw] ([`Self::add_blocked`]: the linear term in a
    /// free lane of its last group), for [`Self::deferred_solve`].
    linear_ready: bool,
    /// Reflections of the deferred start's J (the members it was built with, H_0 ..
    /// H_{nrefl-1}); the drops since ([`Self::drop_deferred`]) follow as `nrot` Givens
    /// rotations: J = J0 H_0 .. H_{nrefl-1} G_0 .. G_{nrot-1}, G_r acting on the columns
    /// (j, j + 1) of J with j = `due[r]` and (c, s) = (`rinv[r]`, `hlow[r]`) (pricing's
    /// scratch, which [`Self::iterate`] sets before any pricing).
    nrefl: usize,
    nrot: usize,
    /// No bound or row is an equality (lo = hi), found by [`Kernel::validate`]: the scans for
    /// equalities of the start are skipped.
    equality_free: bool,
    /// H's lower triangle was found finite ([`Kernel::check_hessian`]).
    hessian_checked: bool,
    /// The cached H^-1 lengths (hbound, hrow) are of an earlier factorization: reset by the
    /// next [`Kernel::iterate`], the only reader (a start accepted without iterating skips
    /// the reset).
    lengths_stale: bool,
    /// Length of the path x has travelled (sum of step norms in the augmented space): a row
    /// whose distance to its sides at its last evaluation exceeds the path since then (times
    /// its augmented norm) cannot be violated. `rthr[i]` is the path length from which row i
    /// may be violated (+inf while it is in the working set or can never be violated).
    path: f64,
    /// The same path length in the H metric (a step t z adds t |d2|), against which a row
    /// whose H^-1 length is known has the second threshold `rthr_h` (-inf while unknown).
    hpath: f64,
    /// The proximal weight in use (0: plain solve with f; else the linear term is feff).
    prox: f64,
    s: &'a Settings,
    H: &'a [f64],
    f: &'a [f64],
    lb: &'a [f64],
    ub: &'a [f64],
    /// With `unwritten`, the caller's rows are written on demand ([`Kernel::write_member_rows`],
    /// [`Kernel::write_all_rows`]).
    A: &'a mut [f64],
    l: &'a [f64],
    u: &'a [f64],
    rho: &'a [f64],
    row_len: &'a [usize],
    /// The caller's row products for [`Kernel::violation_free`]
    /// ([`QpSolver::solve_warm_with_rows`]); None: from A.
    rows: Option<&'a dyn RowProducts>,
    /// Rows of A are still to be written by `rows` ([`RowProducts::unwritten_rows`]).
    unwritten: bool,
    w: Work<'a>,
    /// Rows most violated at the last pricing pass (`cand[..ncand]`).
    cand: [usize; CANDIDATES],
    ncand: usize,
    /// The largest violation found by the last full pricing pass.
    full_best: f64,
    /// Bound on the largest eigenvalue of the scaled Hessian ([`Kernel::prepare_pricing`]).
    hlam: f64,
    /// x'H_aug x of the solution when the solve ended with an accepted deferred start (the
    /// square of J0^-1 x from [`Kernel::deferred_solve`], with x the same solve's; NaN
    /// otherwise): [`Kernel::objective`] then needs no pass over H.
    deferred_quad: f64,
    /// y holds a_i'x of every row (over its support, without the slack) at the current x,
    /// from A ([`Kernel::violation_free`]): the first full pricing pass after a rejected
    /// deferred start reads them instead of a second pass over A.
    products: bool,
}

/// A sum of squares below 1e38 bounds every entry below 1e19 (finite in the sense of
/// [`INFINITY`]); false for NaN.
#[inline]
fn entries_below_1e19(sum_sq: f64) -> bool {
    sum_sq < 1e38
}

#[inline]
fn finite(v: f64) -> bool {
    v.abs() < INFINITY
}

/// Every entry is finite in the sense of [`INFINITY`] (false for NaN): one pass without
/// early exit, which vectorizes.
#[inline]
fn all_finite(v: &[f64]) -> bool {
    v.iter().fold(true, |ok, x| ok & (x.abs() < INFINITY))
}

/// y[..n] = J0'y on x's coordinates ([`Kernel::rev`]): L^-1 y, or P L^-1 P y.
fn j0t_solve(Li: &[f64], n: usize, rev: bool, y: &mut [f64]) {
    if rev {
        y[..n].reverse();
        forward_solve(Li, n, y);
        y[..n].reverse();
    } else {
        forward_solve(Li, n, y);
    }
}

/// y[..n] = J0 y on x's coordinates ([`Kernel::rev`]): L^-T y, or P L^-T P y.
fn j0_solve(Li: &[f64], n: usize, rev: bool, y: &mut [f64]) {
    if rev {
        y[..n].reverse();
        back_solve(Li, n, y);
        y[..n].reverse();
    } else {
        back_solve(Li, n, y);
    }
}

/// Reverses the order of the first n entries of four interleaved vectors (`G[4 t + l]`).
fn reverse_four(G: &mut [f64], n: usize) {
    let (lo, hi) = G[..4 * n].split_at_mut(4 * (n / 2));
    let hi = &mut hi[4 * (n % 2)..];
    for (a, b) in lo.chunks_exact_mut(4).zip(hi.chunks_exact_mut(4).rev()) {
        a.swap_with_slice(b);
    }
}

/// sqrt(a^2 + b^2) of a Givens rotation: the plain formula while the sum of squares is
/// far from overflow and underflow, else [`libm::hypot`] (several times slower).
#[inline]
fn givens_norm(a: f64, b: f64) -> f64 {
    let ss = a * a + b * b;
    if ss > 1e-280 && ss < 1e280 {
        libm::sqrt(ss)
    } else {
        libm::hypot(a, b)
    }
}

/// The rotations of a deferred start's drops ([`Kernel::nrot`]: indices, cosines, sines)
/// applied in turn to g (g = G' g, the J' direction), or with `transpose` their transposes in
/// reverse order (g = G g, the J direction).
fn rotate_entries(rot: (&[usize], &[f64], &[f64]), g: &mut [f64], transpose: bool) {
    let (idx, c, s) = rot;
    let apply = |r: usize, g: &mut [f64]| {
        let (j, cs, sn) = (idx[r], c[r], s[r]);
        if sn != 0.0 && j + 1 < g.len() {
            let (x, y) = (g[j], g[j + 1]);
            if transpose {
                g[j] = cs * x - sn * y;
                g[j + 1] = cs * y + sn * x;
            } else {
                g[j] = cs * x + sn * y;
                g[j + 1] = cs * y - sn * x;
            }
        }
    };
    if transpose {
        for r in (0..idx.len()).rev() {
            apply(r, g);
        }
    } else {
        for r in 0..idx.len() {
            apply(r, g);
        }
    }
}

/// The reflection that adds a member whose d = J'n is in `col` (the working dimension long)
/// at position q: `col[q]` becomes alpha = -sign(d_q) |d[q..]| (R's diagonal entry) and
/// `col[q+1..]` the reflection vector below its leading 1 (the layout of
/// [`Kernel::add_deferred`]); returns its weight tau (0 if d[q+1..] is zero).
fn householder_column(col: &mut [f64], q: usize) -> f64 {
    let x0 = col[q];
    let tail_sq = dot(&col[q + 1..], &col[q + 1..]);
    if tail_sq > 0.0 {
        let norm = libm::sqrt(x0 * x0 + tail_sq);
        let alpha = if x0 > 0.0 { -norm } else { norm };
        let v0 = x0 - alpha;
        col[q] = alpha;
        for cv in &mut col[q + 1..] {
            *cv /= v0;
        }
        2.0 * v0 * v0 / (v0 * v0 + tail_sq)
    } else {
        col[q + 1..].fill(0.0);
        0.0
    }
}

impl Kernel<'_> {
    fn constraint(&self, c: usize) -> Constraint {
        if c < self.n {
            Constraint::Bound(c)
        } else {
            Constraint::Row(c - self.n)
        }
    }

    /// Inlined: the start's member scans ([`Self::next_member`], [`Self::blockable`]) ask
    /// for it a few times per member, where the call cost more than the two loads.
    #[inline(always)]
    fn sides(&self, c: usize) -> (f64, f64) {
        if c < self.n {
            (self.lb[c], self.ub[c])
        } else {
            (self.l[c - self.n], self.u[c - self.n])
        }
    }

    fn is_equality(&self, c: usize) -> bool {
        let (lo, hi) = self.sides(c);
        lo == hi
    }

    /// Row i is soft (validated: rho is a number > 0).
    fn soft(&self, i: usize) -> bool {
        self.rho[i] < INFINITY
    }

    /// The side value b of `s c'x >= s b` times s.
    fn rhs(&self, c: usize, side: i8) -> f64 {
        let (lo, hi) = self.sides(c);
        if side > 0 { lo } else { -hi }
    }

    /// Has the caller's source write row i ([`RowProducts::write_row`]: a row it stores
    /// itself is left as it is).
    fn write_row(&mut self, i: usize) {
        if let Some(rows) = self.rows {
            let n = self.n;
            rows.write_row(i, &mut self.A[i * n..i * n + self.row_len[i].min(n)]);
        }
    }

    /// Writes the unwritten rows among the warm members `warm_id[..q_warm]`: the only rows a
    /// start reads until it is rejected ([`Self::start`]). A start after a rejected one
    /// finds every row written.
    fn write_member_rows(&mut self, q_warm: usize) {
        if !self.unwritten {
            return;
        }
        let n = self.n;
        for k in 0..q_warm {
            let c = self.w.warm_id[k];
            if c >= n && c < n + self.m {
                self.write_row(c - n);
            }
        }
    }

    /// Writes every unwritten row: before a pass over A, the iteration, or anything else
    /// that may read rows beyond the warm members.
    fn write_all_rows(&mut self) {
        if let Some(rows) = self.rows
            && self.unwritten
        {
            rows.write_rows(self.A, self.n, self.row_len);
            self.unwritten = false;
        }
    }

    /// The support of row i of A (the entries beyond are zero, [`QpData::row_len`]).
    fn row(&self, i: usize) -> &[f64] {
        let n = self.n;
        &self.A[i * n..i * n + self.row_len[i].min(n)]
    }

    /// a_i'x - s_i (s_i = 0 while row i has no coordinate).
    fn row_value(&self, i: usize) -> f64 {
        let row = self.row(i);
        let v = dot(row, &self.w.x[..row.len()]);
        let t = self.w.slot[i];
        if t == NONE { v } else { v - self.w.x[t] }
    }

    /// s c'x - s b (>= 0 when satisfied).
    fn slack(&self, c: usize, side: i8) -> f64 {
        let v = if c < self.n {
            self.w.x[c]
        } else {
            self.row_value(c - self.n)
        };
        f64::from(side) * v - self.rhs(c, side)
    }

    fn set_state(&mut self, c: usize, v: i8) {
        if c < self.n {
            self.w.bstate[c] = v;
        } else {
            let i = c - self.n;
            self.w.rstate[i] = v;
            self.w.rthr[i] = if v != 0 {
                f64::INFINITY
            } else {
                f64::NEG_INFINITY
            };
        }
    }

    /// Restarts the path: every inactive row that can be violated is due for evaluation.
    fn reset_path(&mut self) {
        self.path = 0.0;
        self.hpath = 0.0;
        self.ncand = 0;
        self.full_best = f64::INFINITY;
        self.w.rthr_h.fill(f64::NEG_INFINITY);
        for i in 0..self.m {
            let (lo, hi) = (self.l[i], self.u[i]);
            let never = self.w.rnorm[i] == 0.0 || (!finite(lo) && !finite(hi));
            self.w.rthr[i] = if never || self.w.rstate[i] != 0 {
                f64::INFINITY
            } else {
                f64::NEG_INFINITY
            };
        }
    }

    fn state(&self, c: usize) -> i8 {
        if c < self.n {
            self.w.bstate[c]
        } else {
            self.w.rstate[c - self.n]
        }
    }

    /// Gives soft row i its slack coordinate if it has none: H_aug gains rho_i on a new
    /// diagonal entry, so J gains the column e_t / sqrt(rho_i), appended as an inactive one
    /// (the working normals have no component there, J'N = [R; 0] is unchanged). At
    /// capacity, the coordinate of a soft row outside the working set is released first;
    /// false if there is none.
    fn ensure_slot(&mut self, i: usize) -> bool {
        if self.w.slot[i] != NONE {
            return true;
        }
        if self.nw >= self.cap && !self.release_slot() {
            return false;
        }
        let (t, ld) = (self.nw, self.cap);
        if t >= ld {
            return false;
        }
        for j in 0..t {
            self.w.Jt[j * ld + t] = 0.0;
        }
        let row = &mut self.w.Jt[t * ld..t * ld + t + 1];
        row.fill(0.0);
        row[t] = 1.0 / libm::sqrt(self.rho[i]);
        self.w.x[t] = 0.0;
        self.w.slot[i] = t;
        self.w.coord_row[t] = i;
        self.nw = t + 1;
        true
    }

    /// Removes the slack coordinate t of a soft row outside the working set. Row t of J (g)
    /// vanishes on the active columns (N = H_aug J1 R has a zero row t) and its slack is 0
    /// (y = rho s = 0 off the working set), so rotations of the inactive columns gather g
    /// into the last column, which then is e_t / sqrt(rho) and leaves with coordinate t; the
    /// last coordinate moves into t. False if no coordinate can be released.
    fn release_slot(&mut self) -> bool {
        let (n, nw, ld, q) = (self.n, self.nw, self.cap, self.q);
        let Some(t) = (n..nw).find(|&t| self.w.rstate[self.w.coord_row[t]] == 0) else {
            return false;
        };
        if q + 1 > nw {
            return false;
        }
        let last = nw - 1;
        for j in q..last {
            let (ga, gb) = (self.w.Jt[j * ld + t], self.w.Jt[(j + 1) * ld + t]);
            if ga == 0.0 {
                continue;
            }
            let h = libm::hypot(ga, gb);
            let (cs, sn) = (gb / h, -ga / h);
            let (r0, r1) = two_rows(self.w.Jt, ld, j);
            rotate(cs, sn, &mut r0[..nw], &mut r1[..nw]);
            self.w.Jt[j * ld + t] = 0.0;
        }
        let row = self.w.coord_row[t];
        self.w.slot[row] = NONE;
        if t != last {
            for j in 0..last {
                self.w.Jt[j * ld + t] = self.w.Jt[j * ld + last];
            }
            self.w.x[t] = self.w.x[last];
            let moved = self.w.coord_row[last];
            self.w.slot[moved] = t;
            self.w.coord_row[t] = moved;
        }
        self.w.x[last] = 0.0;
        self.nw = last;
        true
    }

    /// The first non-finite entry of H's lower triangle or of f, by row (H's row i before
    /// f_i), as its input error.
    fn hessian_or_linear_error(&self) -> Option<Status> {
        let n = self.n;
        for i in 0..n {
            let row = &self.H[i * n..i * n + i + 1];
            if let Some(j) = row.iter().position(|v| !finite(*v)) {
                return Some(Status::InvalidInput(InputError::NonFiniteHessian {
                    row: i,
                    col: j,
                }));
            }
            if !finite(self.f[i]) {
                return Some(Status::InvalidInput(InputError::NonFiniteLinear(i)));
            }
        }
        None
    }

    /// H's lower triangle is finite ([`Self::validate`] leaves it to the factorization of
    /// [`Self::start`], which reads every entry, or to this pass before any other use).
    fn check_hessian(&mut self) -> Result<(), Status> {
        if !self.hessian_checked && !lower_finite(self.H, self.n) {
            self.w.x.fill(0.0);
            return Err(self
                .hessian_or_linear_error()
                .unwrap_or(Status::NumericalError));
        }
        self.hessian_checked = true;
        Ok(())
    }

    /// Validates data and computes row norms (of the augmented normal [a_i; -1] for a soft
    /// row); returns an infeasible zero hard row if any. Each check is one branch-free pass
    /// ([`sides_scan`], [`row_norms`]) and only a failed one looks for its culprit, in the
    /// order of the per-entry checks (H and f by row, the sides, then rows). H is only
    /// scanned here when something else is wrong (its error comes first); else
    /// [`Self::start`]'s factorization checks it ([`Self::check_hessian`]).
    fn validate(&mut self) -> Result<Option<Active>, Status> {
        if !all_finite(self.f)
            && let Some(st) = self.hessian_or_linear_error()
        {
            return Err(st);
        }
        self.validate_sides_and_rows()
            .map_err(|st| self.hessian_or_linear_error().unwrap_or(st))
    }

    /// The side and row checks of [`Self::validate`].
    fn validate_sides_and_rows(&mut self) -> Result<Option<Active>, Status> {
        let n = self.n;
        let (bounds_ok, bound_eq) = sides_scan(self.lb, self.ub);
        let (rows_ok, row_eq) = sides_scan(self.l, self.u);
        self.equality_free = !(bound_eq || row_eq);
        if !(bounds_ok && rows_ok) {
            for c in 0..n + self.m {
                let (lo, hi) = self.sides(c);
                if lo.is_nan() || hi.is_nan() {
                    return Err(Status::InvalidInput(InputError::NanBound(
                        self.constraint(c),
                    )));
                }
                if lo > hi || lo >= INFINITY || hi <= -INFINITY {
                    return Err(Status::InvalidInput(InputError::CrossedBounds(
                        self.constraint(c),
                    )));
                }
            }
        }
        // |a_i|^2 of every row into rnorm first (one kernel call, unless the caller gave
        // them), then their lengths in place if every penalty and square passes.
        if !self.given_squares {
            self.write_all_rows();
            row_squares(self.A, n, self.row_len, self.w.rnorm);
        }
        match row_norms(self.w.rnorm, self.rho) {
            Some(false) => Ok(None),
            Some(true) => Ok(self.zero_row()),
            None => self.validate_rows(),
        }
    }

    /// The first zero hard row (length 0 in rnorm) whose sides exclude 0, if any.
    fn zero_row(&self) -> Option<Active> {
        let tol = self.s.primal_tol;
        (0..self.m).find_map(|i| {
            if self.w.rnorm[i] != 0.0 {
                None
            } else if self.l[i] > tol {
                Some(Active {
                    constraint: Constraint::Row(i),
                    side: Side::Lower,
                })
            } else if self.u[i] < -tol {
                Some(Active {
                    constraint: Constraint::Row(i),
                    side: Side::Upper,
                })
            } else {
                None
            }
        })
    }

    /// [`Self::validate`]'s row checks one row at a time, with |a_i|^2 in rnorm: when a
    /// penalty is not a number > 0 or a square is not below 1e38 (an entry may be beyond
    /// 1e19), the first such row is found and its culprit, if any, reported.
    fn validate_rows(&mut self) -> Result<Option<Active>, Status> {
        self.write_all_rows();
        for i in 0..self.m {
            let rho = self.rho[i];
            if rho.is_nan() || rho <= 0.0 {
                return Err(Status::InvalidInput(InputError::InvalidPenalty(i)));
            }
            let row = self.row(i);
            let ss = self.w.rnorm[i];
            // Else (also for NaN) look for the culprit.
            if !entries_below_1e19(ss)
                && let Some(j) = row.iter().position(|v| !finite(*v))
            {
                return Err(Status::InvalidInput(InputError::NonFiniteRow {
                    row: i,
                    col: j,
                }));
            }
            let soft = rho < INFINITY;
            let nrm = libm::sqrt(ss + if soft { 1.0 } else { 0.0 });
            self.w.rnorm[i] = nrm;
        }
        Ok(self.zero_row())
    }

    fn solve(&mut self, q_warm: usize) -> Status {
        let n = self.n;
        // The warm list survives in warm_*; the working set is rebuilt from scratch.
        self.w.warm_id[..q_warm].copy_from_slice(&self.w.act_id[..q_warm]);
        self.w.warm_side[..q_warm].copy_from_slice(&self.w.act_side[..q_warm]);
        // y, zb and sl are written by finish_duals, which every solve that gets past the
        // factorization runs; a solve that ends before leaves them zero.
        let zero_row = match self.validate() {
            Ok(z) => z,
            Err(st) => {
                self.w.x.fill(0.0);
                self.clear_duals();
                return st;
            }
        };
        // First with the soft warm members folded into the Hessian. If the solve ends with
        // some of their multipliers of the wrong sign, those are unfolded in place and the
        // iteration goes on; if that is not possible, again from its working set without
        // those (a few times), else with every member a constraint. A warm set small enough
        // for the deferred start ([`Self::start`], at most n/4 members) is not folded: that
        // start costs a triangular solve per member and no inverse factor, where one folded
        // row makes the start factor the folded Hessian with its inverse and add the other
        // members through J.
        let mut fold = q_warm > 0 && 4 * q_warm > n && zero_row.is_none();
        let (mut q_warm, mut refolds) = (q_warm, 0);
        let mut resumed = None;
        let mut status = loop {
            let st = match resumed.take() {
                Some(st) => st,
                None => match self.phases(q_warm, fold, zero_row) {
                    Ok(st) => st,
                    Err(st) if self.nfold == 0 => {
                        if !matches!(
                            st,
                            Status::PrimalInfeasible { .. } | Status::CapacityExceeded
                        ) {
                            self.clear_duals();
                        }
                        return st;
                    }
                    Err(_) => Status::NumericalError,
                },
            };
            if self.nfold == 0 {
                break st;
            }
            let solved = st == Status::Solved;
            if solved {
                self.refine();
            }
            let kept = solved && self.keep_folded();
            if kept {
                break st;
            }
            // The wrong rows get their slack coordinate in the current factorization and the
            // iteration goes on from there (each pass unfolds at least one row).
            if solved && self.q + self.nfold <= self.cap && self.unfold_wrong() {
                let st = self.resume();
                if st != Status::MaxIterations {
                    resumed = Some(st);
                    continue;
                }
                // Over the warm budget: the unfolded path from the warm list.
                fold = false;
                continue;
            }
            if solved && refolds < REFOLDS && self.q + self.nfold <= self.cap {
                refolds += 1;
                q_warm = self.refold_list();
            } else {
                fold = false;
            }
        };
        while self.prox > 0.0 && status == Status::Solved {
            // Proximal point: stop when x no longer moves, else recentre at x.
            let (mut dx, mut xn) = (0.0f64, 0.0f64);
            for (a, b) in self.w.x[..n].iter().zip(self.w.xprev.iter()) {
                dx = dx.max((a - b).abs());
                xn = xn.max(a.abs());
            }
            if dx <= self.s.primal_tol * (1.0 + xn) {
                break;
            }
            if self.iter >= self.s.max_iter {
                status = Status::MaxIterations;
                break;
            }
            self.iter += 1;
            self.w.xprev.copy_from_slice(&self.w.x[..n]);
            for ((fe, f), x) in self.w.feff.iter_mut().zip(self.f).zip(self.w.xprev.iter()) {
                *fe = f - self.prox * x;
            }
            // The factorization of the working set does not depend on f: only x and the
            // multipliers change.
            self.equality_solve();
            while let Some(k) = self.most_negative_multiplier(0.0) {
                self.drop_constraint(k);
                self.equality_solve();
            }
            status = self.iterate();
        }
        // Valid data can still overflow on a hopelessly conditioned problem: never report a
        // non-finite iterate as a solution.
        if status == Status::Solved && !self.w.x[..self.nw].iter().all(|v| v.is_finite()) {
            status = Status::NumericalError;
        }
        self.finish_duals();
        status
    }

    /// Factorization, starting working set and the iteration (a warm phase with its budget,
    /// then cold if it fails). Err: a status that ends the solve before iterating.
    fn phases(
        &mut self,
        q_warm: usize,
        fold: bool,
        zero_row: Option<Active>,
    ) -> Result<Status, Status> {
        let n = self.n;
        let accepted = self.start(q_warm, fold)?;
        if let Some(a) = zero_row {
            self.finish_duals();
            return Err(Status::PrimalInfeasible { blocking: a });
        }
        // A warm set far from the solution can cost more working-set changes than a cold
        // start (each wrong member is dropped again, degenerate repairs can stall). If fewer
        // than half of its usable members survive the multiplier check, or the repair takes
        // more changes than 1.5 times a cold start's estimate ([`QpSolver::cold_iterations`]
        // of the last cold run, else 2 (n + members)) plus 10, the solve restarts cold.
        let status = if accepted {
            Status::Solved
        } else if q_warm > 0 {
            let kept = self.q - self.equalities + self.nfold;
            let mut st = Status::MaxIterations;
            if 2 * kept >= self.usable {
                let est = self.cold_est.unwrap_or(2 * (n + self.q));
                self.limit = self.s.max_iter.min(est + est / 2 + WARM_BUDGET);
                st = self.iterate();
                self.limit = self.s.max_iter;
            }
            if st == Status::MaxIterations && self.iter < self.s.max_iter {
                self.restarted = true;
                self.start(0, false)?;
                let before = self.iter;
                let st = self.iterate();
                self.cold_est = Some(self.iter - before);
                st
            } else {
                st
            }
        } else {
            let st = self.iterate();
            self.cold_est = Some(self.iter);
            st
        };
        Ok(status)
    }

    /// Factorizes H and builds the starting working set (equalities, then the usable
    /// members of warm_id[..q_warm]), with x and multipliers of that set and negative
    /// multipliers dropped. With `fold`, the soft warm members are folded into the Hessian
    /// instead ([`Self::fold_warm`]) unless the folded Hessian does not factorize.
    ///
    /// Without folded rows a warm set is first built without J ([`Self::add_deferred`]), from
    /// the factor of the reversed Hessian with its members ordered by support
    /// ([`Self::rev`]), and its negative multipliers are dropped in the rounds of
    /// [`Self::drop_negative_multipliers`], still without J ([`Self::drop_round_deferred`]:
    /// R is retriangulated, the rotations are recorded for J). If then no constraint is
    /// violated and the set keeps enough of its members, it is the solution (returns true:
    /// J, L^-1 and the iteration are not needed, which is what a tick without a working-set
    /// change, or with only members leaving, costs); else J is formed ([`Self::materialize`])
    /// and the solve goes on as from any start. (The qp bench's n 24 warm solve, 24 members
    /// of which 5 leave in 3 rounds: 18.4..19.2 us with J formed before the drops, 13.5..13.7
    /// us without.)
    fn start(&mut self, q_warm: usize, fold: bool) -> Result<bool, Status> {
        let n = self.n;
        self.q = 0;
        self.nw = n;
        self.deferred_quad = f64::NAN;
        self.products = false;
        self.w.slot.fill(NONE);
        self.w.bstate.fill(0);
        self.w.rstate.fill(0);
        self.w.uact.fill(0.0);
        self.lengths_stale = true;
        self.prox = 0.0;
        self.nfold = 0;
        self.li_stale = false;
        self.deferred = false;
        self.rev = false;
        self.linear_ready = false;
        self.nrefl = 0;
        self.nrot = 0;
        // Rows the caller writes on demand: the members' now, the others once the start is
        // rejected. Equalities join every start, and a start that folds a soft member
        // (`fold`: tried for a warm set above n/4) always goes on to the iteration, whose
        // pricing reads every row: then all at once.
        let m = self.m;
        let may_fold = fold
            && self.w.warm_id[..q_warm]
                .iter()
                .any(|&c| c >= n && c < n + m && self.rho[c - n] < INFINITY);
        if self.equality_free && !may_fold {
            self.write_member_rows(q_warm);
        } else {
            self.write_all_rows();
        }
        let (ld, tol) = (self.cap, self.s.pivot_tol);
        let mut factor = Factor::Singular;
        if fold {
            self.check_hessian()?;
        }
        let folded = fold && self.fold_warm(q_warm);
        let nb = self.factor_bounds_first(q_warm);
        if nb > 0 {
            factor = Factor::Ok;
        } else if folded {
            factor = cholesky_inverse(self.w.Hf, 0.0, n, ld, self.w.Jt, self.w.Li, self.w.d, tol);
            if factor != Factor::Ok {
                // H alone then decides convexity and the proximal fallback.
                for k in 0..self.nfold {
                    let i = self.w.fold[k];
                    self.set_state(n + i, 0);
                }
                self.nfold = 0;
            }
        }
        let mut blocked = false;
        if self.nfold == 0 && nb == 0 {
            // Deferring pays for small warm sets even one member at a time: each member then
            // costs a triangular solve and the reflections before it (about q nw) instead of
            // passes over J (about 3 (nw - q) nw). When every member fits the capacity with
            // its slack coordinate the set is built four members at a time and J by blocks of
            // reflections ([`Self::add_blocked`]), which pays for sets of any size. A deferred
            // start factors the reversed Hessian ([`Self::rev`]; R is scratch until the
            // members' columns), else (or if that fails) H as it is.
            let blockable = q_warm > 0 && self.blockable(q_warm);
            let defer = blockable || (q_warm > 0 && 4 * q_warm <= n);
            if defer && self.reversal_pays(q_warm) {
                // Hr[i][j] = H[n-1-j][n-1-i] (lower triangles).
                let Hr = &mut self.w.R[..n * n];
                for a in 0..n {
                    for (b, &h) in self.H[a * n..a * n + a + 1].iter().enumerate() {
                        Hr[(n - 1 - b) * n + n - 1 - a] = h;
                    }
                }
                let finite;
                (factor, finite) = cholesky_checked(Hr, 0.0, n, self.w.Li, tol);
                self.rev = factor == Factor::Ok;
                self.hessian_checked |= self.rev && finite;
            }
            if !self.rev {
                let finite;
                (factor, finite) = cholesky_checked(self.H, 0.0, n, self.w.Li, tol);
                self.hessian_checked |= factor == Factor::Ok && finite;
            }
            // A failed pivot left entries unread: the pass over H then decides.
            self.check_hessian()?;
            if factor == Factor::Ok && defer {
                blocked = blockable;
                self.deferred = true;
            }
            if self.rev {
                self.sort_warm(q_warm);
            }
            if factor == Factor::Ok && !self.deferred {
                invert_factor(self.w.Li, n, ld, self.w.Jt, self.w.d);
            }
        }
        if factor == Factor::Singular && self.nfold == 0 && self.s.prox > 0.0 {
            self.check_hessian()?;
            self.prox = self.s.prox;
            self.w.xprev.fill(0.0);
            self.w.feff.copy_from_slice(self.f);
            factor = cholesky_inverse(
                self.H, self.prox, n, ld, self.w.Jt, self.w.Li, self.w.d, tol,
            );
        }
        match factor {
            // Permuted, J is not triangular: Li stays scratch and hnorm_row_inv reads J.
            Factor::Ok if nb > 0 => self.li_stale = true,
            Factor::Ok if self.deferred => {}
            // invert_factor left L^-T (the transpose of Jt = L^-1) in Li for
            // Self::hnorm_row_inv.
            Factor::Ok => {}
            Factor::NotConvex => {
                self.w.x.fill(0.0);
                return Err(Status::NotConvex);
            }
            Factor::Singular => {
                self.w.x.fill(0.0);
                return Err(Status::NumericalError);
            }
        }
        if blocked {
            self.blocked = true;
            self.add_blocked(q_warm);
        } else {
            self.add_members(q_warm, nb)?;
        }
        if self.deferred {
            self.deferred_solve();
            // Negative multipliers leave without J while their rotations fit the store; x
            // once, after the last round.
            while self.drop_round_deferred() {
                self.deferred_multipliers();
            }
            self.deferred_x();
            let kept = self.q - self.equalities;
            if 2 * kept >= self.usable
                && self.most_negative_multiplier(0.0).is_none()
                && self.violation_free()
            {
                return Ok(true);
            }
            self.deferred_quad = f64::NAN;
            self.materialize();
        } else {
            self.equality_solve();
        }
        self.write_all_rows();
        self.drop_negative_multipliers();
        Ok(false)
    }

    /// The starting working set one member at a time: equalities first, then the usable
    /// warm members (dependent ones are skipped); Err if an equality's slack coordinate would
    /// exceed the capacity.
    fn add_members(&mut self, q_warm: usize, nb: usize) -> Result<(), Status> {
        let (n, m) = (self.n, self.m);
        let scan = if self.equality_free { 0 } else { n + m };
        for c in 0..scan {
            if self.is_equality(c) && (c < n || self.w.rnorm[c - n] > 0.0) && !self.add_member(c, 1)
            {
                self.materialize();
                self.equality_solve();
                self.finish_duals();
                return Err(Status::CapacityExceeded);
            }
        }
        self.equalities = self.q - nb;
        self.usable = self.nfold + nb;
        for k in 0..q_warm {
            let (c, side) = (self.w.warm_id[k], self.w.warm_side[k]);
            if c >= n + m || self.state(c) != 0 || self.is_equality(c) {
                continue;
            }
            let (lo, hi) = self.sides(c);
            let usable = if side > 0 { finite(lo) } else { finite(hi) };
            if usable && (c < n || self.w.rnorm[c - n] > 0.0) {
                self.usable += 1;
                // Out of capacity, a warm member is only a hint: skip it.
                self.add_member(c, if side > 0 { 1 } else { -1 });
            }
        }
        Ok(())
    }

    /// [`Self::add_forced`], without J while the start is deferred (forming J first if the
    /// member needs a coordinate beyond the capacity).
    fn add_member(&mut self, c: usize, side: i8) -> bool {
        if self.deferred && self.add_deferred(c, side) {
            return true;
        }
        self.materialize();
        self.add_forced(c, side)
    }

    /// [`Self::add_forced`] with J kept as J0 H_0 .. H_{q-1}: J0 = blockdiag(L^-T, the
    /// slacks' 1/sqrt(rho)) and H_k = I - tau_k v_k v_k' the reflection that added member k
    /// (v_k = e_k + R[k][k+1..nw] below the diagonal of R's column k, tau_k = z[k]). d = J'n
    /// is L^-1 a and the reflections in turn (no pass over J); the same d, dependency test and
    /// R column as [`Self::add_forced`]. False (nothing done) if a new slack coordinate would
    /// exceed the capacity.
    fn add_deferred(&mut self, c: usize, side: i8) -> bool {
        let (n, ld) = (self.n, self.cap);
        if c >= n && !self.deferred_slot(c - n) {
            return false;
        }
        let (q, nw) = (self.q, self.nw);
        if q >= nw {
            return true;
        }
        let s = f64::from(side);
        let d = &mut self.w.d[..nw];
        d.fill(0.0);
        if c < n {
            d[c] = s;
        } else {
            let i = c - n;
            let row = &self.A[i * n..i * n + self.row_len[i].min(n)];
            for (dj, a) in d.iter_mut().zip(row) {
                *dj = s * a;
            }
        }
        j0t_solve(self.w.Li, n, self.rev, d);
        if c >= n {
            let t = self.w.slot[c - n];
            if t != NONE {
                d[t] = -s / libm::sqrt(self.rho[c - n]);
            }
        }
        reflect_range(self.w.R, ld, 0, q, self.w.z, self.w.fold, d, false);
        let dn: f64 = d.iter().map(|v| v * v).sum();
        let zn: f64 = d[q..].iter().map(|v| v * v).sum();
        if zn > self.s.dependency_tol * dn {
            let col = &mut self.w.R[q * ld..q * ld + nw];
            col.copy_from_slice(d);
            self.w.z[q] = householder_column(col, q);
            self.set_reflection_end(q);
            self.push_member(c, side, 0.0);
        }
        true
    }

    /// Records where the reflection of member k of a deferred start ends (v_k is zero from
    /// there; from R's column k) in `fold`, unused while no row is folded (a deferred start
    /// has none); a reflection beyond fold's length ends at nw.
    fn set_reflection_end(&mut self, k: usize) {
        let (ld, nw) = (self.cap, self.nw);
        if k < self.w.fold.len() && k < nw {
            let tail = &self.w.R[k * ld + k + 1..k * ld + nw];
            self.w.fold[k] = k + 1 + tail.iter().rposition(|v| *v != 0.0).map_or(0, |p| p + 1);
        }
    }

    /// Where each warm member's J0'n_c would end with the reversed factor ([`Self::rev`]),
    /// into `fold[..q_warm]` (free until the start's reflections,
    /// [`Self::set_reflection_end`]): a bound c at c + 1, a hard row after its last nonzero
    /// entry, soft rows (their slack coordinate lies beyond x) past n. True if the reversal
    /// pays: the multiply-adds it saves, estimated as sum (n - s)(n + s) / 2 (the triangular
    /// solve) + (n - s) q (the member's reflection on the later ones) over the members'
    /// ends s, are at least 2 n^2 (the reversed copy of H costs a few instructions per entry
    /// of its triangle). A few members, or rows without zeros at their ends, keep H as it
    /// is. False if the list is longer than fold.
    fn reversal_pays(&mut self, q_warm: usize) -> bool {
        let (n, m) = (self.n, self.m);
        if q_warm > self.w.fold.len() {
            return false;
        }
        let mut saved = 0.0;
        for k in 0..q_warm {
            let c = self.w.warm_id[k];
            let end = if c < n {
                c + 1
            } else if c < n + m {
                let i = c - n;
                if self.soft(i) {
                    n + 1
                } else {
                    let row = &self.A[i * n..i * n + self.row_len[i].min(n)];
                    row.iter().rposition(|v| *v != 0.0).map_or(0, |p| p + 1)
                }
            } else {
                n + 2
            };
            self.w.fold[k] = end;
            if end <= n {
                let (gap, s) = ((n - end) as f64, end as f64);
                saved += gap * (0.5 * (n as f64 + s) + q_warm as f64);
            }
        }
        saved >= 2.0 * (n * n) as f64
    }

    /// Orders the warm list by the ends of [`Self::reversal_pays`] (in `fold`), for the
    /// reversed factor ([`Self::rev`]): members that end early come first and their
    /// reflections stay short. A stable insertion sort: the next tick's list, this one's
    /// working set, is nearly sorted.
    fn sort_warm(&mut self, q_warm: usize) {
        let w = &mut self.w;
        for k in 1..q_warm {
            let (c, side, key) = (w.warm_id[k], w.warm_side[k], w.fold[k]);
            let mut j = k;
            while j > 0 && w.fold[j - 1] > key {
                w.warm_id[j] = w.warm_id[j - 1];
                w.warm_side[j] = w.warm_side[j - 1];
                w.fold[j] = w.fold[j - 1];
                j -= 1;
            }
            w.warm_id[j] = c;
            w.warm_side[j] = side;
            w.fold[j] = key;
        }
    }

    /// Gives soft row i its slack coordinate during a deferred start if it has none (a
    /// hard row needs none): the new coordinate t is the last, and the reflections so far
    /// leave it alone (zero at t). False if it would exceed the capacity.
    fn deferred_slot(&mut self, i: usize) -> bool {
        if !self.soft(i) || self.w.slot[i] != NONE {
            return true;
        }
        let (t, ld) = (self.nw, self.cap);
        if t >= ld {
            return false;
        }
        for k in 0..self.q {
            self.w.R[k * ld + t] = 0.0;
        }
        self.w.x[t] = 0.0;
        self.w.slot[i] = t;
        self.w.coord_row[t] = i;
        self.nw = t + 1;
        true
    }

    /// Every member of the starting working set fits the capacity with its slack coordinate
    /// (n, plus one coordinate per soft equality and per other soft warm entry, is at most
    /// the capacity; bounds and hard rows need none): the condition of [`Self::add_blocked`],
    /// under which no member is skipped for want of a coordinate.
    fn blockable(&self, q_warm: usize) -> bool {
        let (n, m) = (self.n, self.m);
        let soft = |i: usize| self.soft(i) && self.w.rnorm[i] > 0.0;
        let eq_rows = if self.equality_free { 0 } else { m };
        let soft_eq = (0..eq_rows)
            .filter(|&i| self.l[i] == self.u[i] && soft(i))
            .count();
        let soft_warm = self.w.warm_id[..q_warm]
            .iter()
            .filter(|&&c| c >= n && c < n + m && soft(c - n) && !self.is_equality(c))
            .count();
        n + soft_eq + soft_warm <= self.cap
    }

    /// The next member of the starting working set from the cursor (next constraint to test
    /// for an equality, next warm entry): the equalities, then the usable warm members as in
    /// [`Self::add_members`] (counted in `usable`). `taken` are members about to be added.
    fn next_member(
        &mut self,
        cursor: &mut (usize, usize),
        q_warm: usize,
        taken: &[(usize, i8)],
    ) -> Option<(usize, i8)> {
        let (n, m) = (self.n, self.m);
        if self.equality_free {
            cursor.0 = n + m;
        }
        while cursor.0 < n + m {
            let c = cursor.0;
            cursor.0 += 1;
            if self.is_equality(c) && (c < n || self.w.rnorm[c - n] > 0.0) {
                return Some((c, 1));
            }
        }
        while cursor.1 < q_warm {
            let (c, side) = (self.w.warm_id[cursor.1], self.w.warm_side[cursor.1]);
            cursor.1 += 1;
            if c >= n + m
                || self.state(c) != 0
                || self.is_equality(c)
                || taken.iter().any(|t| t.0 == c)
            {
                continue;
            }
            let (lo, hi) = self.sides(c);
            let usable = if side > 0 { finite(lo) } else { finite(hi) };
            if usable && (c < n || self.w.rnorm[c - n] > 0.0) {
                self.usable += 1;
                return Some((c, if side > 0 { 1 } else { -1 }));
            }
        }
        None
    }

    /// [`Self::add_members`] for a deferred start whose members fit the capacity
    /// ([`Self::blockable`]), four members at a time: their normals s J0'n_c (L^-1 a, and
    /// -1/sqrt(rho) at a soft member's new coordinate) go into R's columns q..q+4 (one
    /// blocked triangular solve for the four), the reflections of the members
    /// before them are applied to the four together ([`reflect_four`]), then each in turn
    /// gets the reflections of the group's earlier members ([`reflect_range`]), the dependency
    /// test of [`Self::add_forced`] and its reflection ([`member_reflection`], one pass for
    /// the test's sums and the norm): the same working set, R column and layout as
    /// [`Self::add_deferred`] member by member (up to rounding), in fewer passes over the data.
    fn add_blocked(&mut self, q_warm: usize) {
        let (n, ld) = (self.n, self.cap);
        self.usable = 0;
        let mut cursor = (0, 0);
        let mut more = true;
        while more {
            let q = self.q;
            let mut group = [(0usize, 0i8); 4];
            let mut g = 0;
            while g < 4 {
                let Some((c, side)) = self.next_member(&mut cursor, q_warm, &group[..g]) else {
                    more = false;
                    break;
                };
                // A soft member brings its coordinate (within the capacity: [`Self::blockable`]);
                // a hard one beyond the working dimension is only counted.
                if (c >= n && !self.deferred_slot(c - n)) || q + g >= self.nw {
                    continue;
                }
                group[g] = (c, side);
                g += 1;
            }
            if g == 0 {
                break;
            }
            let nw = self.nw;
            // The group's normals s J0'n_c interleaved in blk (a missing member is zero and
            // stays so): L^-1 and the reflections so far applied to all four at once; a soft
            // member's slack entry -s / sqrt(rho) at its coordinate, which no reflection so far
            // touches.
            // With the reversed factor the x part is written reversed (P n_c) for the solve.
            let G = &mut self.w.blk[..4 * nw];
            G.fill(0.0);
            let rev = self.rev;
            for (r, &(c, side)) in group[..g].iter().enumerate() {
                let s = f64::from(side);
                if c < n {
                    G[4 * if rev { n - 1 - c } else { c } + r] = s;
                } else {
                    let i = c - n;
                    let row = &self.A[i * n..i * n + self.row_len[i].min(n)];
                    let x = G[..4 * n].chunks_exact_mut(4);
                    if rev {
                        for (gt, a) in x.rev().zip(row) {
                            gt[r] = s * a;
                        }
                    } else {
                        for (gt, a) in x.zip(row) {
                            gt[r] = s * a;
                        }
                    }
                }
            }
            // J0'f of deferred_solve rides in a free lane of the last group, with its
            // reflections so far (the group's own come after it): one forward solve fewer and
            // the first groups' reflections four vectors at a time. Only where the members'
            // leading zeros are few: the dense f makes the solve start at its first row.
            let lane_f = if !more && g < 4 {
                let first = G[..4 * n]
                    .iter()
                    .position(|v| *v != 0.0)
                    .map_or(n, |p| p / 4);
                (8 * first <= n).then_some(g)
            } else {
                None
            };
            if let Some(l) = lane_f {
                let x = G[..4 * n].chunks_exact_mut(4);
                if rev {
                    for (gt, fv) in x.rev().zip(self.f) {
                        gt[l] = *fv;
                    }
                } else {
                    for (gt, fv) in x.zip(self.f) {
                        gt[l] = *fv;
                    }
                }
            }
            forward_solve_four(self.w.Li, n, G);
            if rev {
                reverse_four(G, n);
            }
            for (r, &(c, side)) in group[..g].iter().enumerate() {
                if c >= n && self.w.slot[c - n] != NONE {
                    let t = self.w.slot[c - n];
                    G[4 * t + r] = -f64::from(side) / libm::sqrt(self.rho[c - n]);
                }
            }
            let ends = &self.w.fold[..q.min(self.w.fold.len())];
            reflect_four(self.w.R, ld, q, &self.w.z[..q], ends, G, nw);
            lanes_to_columns(G, g, self.w.R, ld, q, nw);
            for (r, &(c, side)) in group[..g].iter().enumerate() {
                let p = self.q;
                if q + r != p {
                    self.w
                        .R
                        .copy_within((q + r) * ld..(q + r) * ld + nw, p * ld);
                }
                let (head, tail) = self.w.R.split_at_mut(p * ld);
                let col = &mut tail[..nw];
                reflect_range(head, ld, q, p, self.w.z, self.w.fold, col, false);
                if let Some(tau) = member_reflection(col, p, self.s.dependency_tol) {
                    self.w.z[p] = tau;
                    self.set_reflection_end(p);
                    self.push_member(c, side, 0.0);
                }
            }
            if let Some(l) = lane_f {
                // The lane into blk[..nw] (entry t from 4 t + l >= t: in place, forward), then
                // the group's reflections.
                let blk = &mut self.w.blk[..4 * nw];
                for t in 0..nw {
                    blk[t] = blk[4 * t + l];
                }
                let h = &mut self.w.blk[..nw];
                reflect_range(self.w.R, ld, q, self.q, self.w.z, self.w.fold, h, false);
                self.linear_ready = true;
            }
        }
        let q = self.q;
        self.equalities = (0..q)
            .filter(|&k| self.is_equality(self.w.act_id[k]))
            .count();
    }

    /// [`Self::equality_solve`] for a deferred start up to the multipliers: J' f = Q' J0' f
    /// by the reflections and a triangular solve with L (unless the blocked start formed it,
    /// [`Self::linear_ready`]), kept in blk[..nw] with R^-T b in blk[nw..nw + q] (the drops
    /// rotate both, [`Self::drop_deferred`]), and the multipliers
    /// ([`Self::deferred_multipliers`]). x ([`Self::deferred_x`], a pass as long as the one
    /// for J'f) waits for the drop rounds.
    fn deferred_solve(&mut self) {
        let (n, nw, ld, q) = (self.n, self.nw, self.cap, self.q);
        for k in 0..q {
            self.w.d[k] = self.rhs(self.w.act_id[k], self.w.act_side[k]);
        }
        let (R, Li, tau) = (&*self.w.R, &*self.w.Li, &*self.w.z);
        let (h, t) = self.w.blk[..nw + q].split_at_mut(nw);
        // h = J' f (slacks have no linear term), unless the blocked start formed it.
        if !self.linear_ready {
            h[..n].copy_from_slice(&self.f[..n]);
            h[n..].fill(0.0);
            j0t_solve(Li, n, self.rev, h);
            reflect_range(R, ld, 0, q, tau, self.w.fold, h, false);
        }
        // t = R^-T b.
        let b = &self.w.d[..q];
        for k in 0..q {
            let col = &R[k * ld..k * ld + k + 1];
            t[k] = (b[k] - dot(&col[..k], &t[..k])) / col[k];
        }
        self.deferred_multipliers();
    }

    /// The multipliers of a deferred start, R^-1 (R^-T b + J1' f) from blk
    /// ([`Self::deferred_solve`]).
    fn deferred_multipliers(&mut self) {
        let (nw, ld, q) = (self.nw, self.cap, self.q);
        let (h, t) = self.w.blk[..nw + q].split_at(nw);
        for ((r, a), b) in self.w.r[..q].iter_mut().zip(&t[..q]).zip(&h[..q]) {
            *r = a + b;
        }
        back_substitute(self.w.R, ld, q, self.w.r);
        self.w.uact[..q].copy_from_slice(&self.w.r[..q]);
    }

    /// x of a deferred start from blk ([`Self::deferred_solve`]): x = J0 Q G y with
    /// y = (R^-T b, -J2' f), by the rotations and reflections backward and a triangular solve
    /// with L'.
    fn deferred_x(&mut self) {
        self.products = false;
        let (n, nw, ld, q, nrefl) = (self.n, self.nw, self.cap, self.q, self.nrefl.max(self.q));
        let (R, Li, tau) = (&*self.w.R, &*self.w.Li, &*self.w.z);
        let nrot = self.nrot;
        let rot = (
            &self.w.due[..nrot],
            &self.w.rinv[..nrot],
            &self.w.hlow[..nrot],
        );
        let (h, t) = self.w.blk[..nw + q].split_at(nw);
        let g = &mut self.w.x[..nw];
        g[..q].copy_from_slice(&t[..q]);
        for (v, hv) in g[q..].iter_mut().zip(&h[q..]) {
            *v = -hv;
        }
        rotate_entries(rot, g, true);
        reflect_range(R, ld, 0, nrefl, tau, self.w.fold, g, true);
        // g = J0^-1 x: [L'x; sqrt(rho) s] (U'x with the reversed factor), whose square is
        // x'H_aug x.
        let quad = dot(g, g);
        j0_solve(Li, n, self.rev, g);
        for t in n..nw {
            g[t] /= libm::sqrt(self.rho[self.w.coord_row[t]]);
        }
        self.deferred_quad = quad;
    }

    /// No inactive bound or row is violated at x (the tests of [`Self::most_violated`]) and
    /// x is finite: branch-free passes over the bounds and the rows ([`bounds_violated`],
    /// [`rows_violated`]), then the rows with a slack coordinate (their value is a'x - s).
    fn violation_free(&mut self) -> bool {
        let (n, nw, tol) = (self.n, self.nw, self.s.primal_tol);
        let x = &self.w.x[..nw];
        if !x.iter().fold(true, |ok, v| ok & v.is_finite())
            || bounds_violated(&x[..n], self.lb, self.ub, self.w.bstate, tol)
        {
            return false;
        }
        // a_i'x of every row into y (written only by finish_duals later): the caller's
        // products if it gave them, else one pass over A.
        match self.rows {
            Some(rows) => rows.row_products(&self.w.x[..n], self.w.y),
            None => {
                row_products(self.A, n, self.row_len, &self.w.x[..n], self.w.y);
                self.products = true;
            }
        }
        let w = &self.w;
        if rows_violated(w.y, w.rnorm, self.l, self.u, w.rstate, w.slot, tol) {
            return false;
        }
        !w.coord_row[n..nw].iter().enumerate().any(|(k, &i)| {
            let nrm = w.rnorm[i];
            w.rstate[i] == 0
                && nrm != 0.0
                && violates(w.y[i] - w.x[n + k], nrm, self.l[i], self.u[i], tol)
        })
    }

    /// Forms J = J0 H_0 .. H_{q-1} and L^-T (in Li) of a deferred start: from here on the
    /// solve runs as from an explicit start. With the reversed factor ([`Self::rev`]) J0' is
    /// L^-1 turned by half a turn, and each block of reflections touches only the rows of J'
    /// up to its reflections' ends.
    ///
    /// Iterating on the implicit J instead does not pay: a pass of L and the stored
    /// reflections and rotations (d = J'n, or z = J2 d2 backward) costs 1/26 of forming J
    /// at n 120 (101 reflections; 1/30 with the reflections four at a time, 1/75 for the
    /// solve with L alone) and 1/17 at n 60 on the qp bench (2026-12-21), where an
    /// iteration needs two passes and a drop a third: 57 and 35 passes for the 24 and 16
    /// iterations after those starts. Forming only J2 and taking d1 through R
    /// (R^-T N'H^-1 n) loses too: J2 is nw - q backward passes, each drop one more, each
    /// iteration two solves with L, and d1 so squares the conditioning of R.
    fn materialize(&mut self) {
        if !self.deferred {
            return;
        }
        self.deferred = false;
        let (n, nw, ld, q) = (self.n, self.nw, self.cap, self.nrefl.max(self.q));
        // L^-1 into Jt, L^-T into Li (for Self::hnorm_row_inv).
        invert_factor(self.w.Li, n, ld, self.w.Jt, self.w.d);
        let Jt = &mut *self.w.Jt;
        if self.rev {
            // J0' = P L^-1 P: Jt's leading n x n block turned by half a turn.
            for i in 0..n / 2 {
                let (top, bottom) = Jt.split_at_mut((n - 1 - i) * ld);
                let (a, b) = (&mut top[i * ld..i * ld + n], &mut bottom[..n]);
                for (x, y) in a.iter_mut().zip(b.iter_mut().rev()) {
                    core::mem::swap(x, y);
                }
            }
            if n % 2 == 1 {
                let mid = n / 2;
                Jt[mid * ld..mid * ld + n].reverse();
            }
        }
        for j in 0..n {
            Jt[j * ld + n..j * ld + nw].fill(0.0);
        }
        for t in n..nw {
            let row = &mut Jt[t * ld..t * ld + nw];
            row.fill(0.0);
            row[t] = 1.0 / libm::sqrt(self.rho[self.w.coord_row[t]]);
        }
        // Rows k.. of Jt (columns of J) times H_k .. H_{k+3}, four reflections per pass.
        // Rows of the block past its reflections' ends ([`Self::set_reflection_end`]) stay.
        let mut k = 0;
        while k < q {
            let b = (q - k).min(4);
            let end = (k..k + b).fold(k + b, |e, r| {
                e.max(self.w.fold.get(r).map_or(nw, |&v| v.min(nw)))
            });
            let tau = &self.w.z[k..k + b];
            block_reflect(self.w.R, ld, k, b, tau, Jt, nw, end, self.w.blk);
            k += b;
        }
        // Then the drops' rotations, as [`Self::drop_rotating`] applies them to the rows of Jt.
        for r in 0..self.nrot {
            let (j, cs, sn) = (self.w.due[r], self.w.rinv[r], self.w.hlow[r]);
            if sn != 0.0 && j + 1 < nw {
                let (r0, r1) = two_rows(Jt, ld, j);
                rotate(cs, sn, &mut r0[..nw], &mut r1[..nw]);
            }
        }
        self.nrot = 0;
        self.nrefl = 0;
    }

    /// One round of [`Self::drop_negative_multipliers`] on a deferred start, without J: each
    /// member leaves by [`Self::drop_deferred`]. False (nothing done) if no multiplier is
    /// negative or the round's rotations would not fit the store (m of them; the caller then
    /// forms J and drops as from any start).
    fn drop_round_deferred(&mut self) -> bool {
        let Some(worst) = self.most_negative_multiplier(0.0) else {
            return false;
        };
        let cut = DROP_FRACTION * self.w.uact[worst];
        let drops = |k: usize| self.w.uact[k] <= cut && !self.is_equality(self.w.act_id[k]);
        // Member k leaves a set of qq members with qq - 1 - k rotations (last first).
        let (mut qq, mut need) = (self.q, 0);
        for k in (0..self.q).rev() {
            if drops(k) {
                need += qq - 1 - k;
                qq -= 1;
            }
        }
        if qq == self.q || self.nrot + need > self.w.due.len() {
            return false;
        }
        for k in (0..self.q).rev() {
            if self.w.uact[k] <= cut && !self.is_equality(self.w.act_id[k]) {
                self.drop_deferred(k);
            }
        }
        true
    }

    /// [`Self::drop_constraint`] on a deferred start: R loses column k and the rotations that
    /// make it triangular again are recorded (the store must hold q - 1 - k more) instead of
    /// applied to J, and applied to J'f and R^-T b in blk ([`Self::deferred_solve`]: for the
    /// remaining set they are the first q - 1 entries of the rotated ones). R's columns keep
    /// the reflection vectors below their diagonal: column j becomes column j + 1's entries
    /// 0..=j, its entry j + 1 (the subdiagonal until rotated away) waits in d; the same R,
    /// in the same operations, as [`Self::drop_rotating`].
    fn drop_deferred(&mut self, k: usize) {
        let (ld, nw, q, r0) = (self.cap, self.nw, self.q, self.nrot);
        if k >= q || r0 + (q - 1 - k) > self.w.due.len() {
            return;
        }
        let c = self.w.act_id[k];
        self.set_state(c, 0);
        for j in k..q - 1 {
            self.w.act_id[j] = self.w.act_id[j + 1];
            self.w.act_side[j] = self.w.act_side[j + 1];
            self.w.uact[j] = self.w.uact[j + 1];
            self.w.d[j] = self.w.R[(j + 1) * ld + j + 1];
            self.w
                .R
                .copy_within((j + 1) * ld..(j + 1) * ld + j + 1, j * ld);
        }
        let (h, t) = self.w.blk[..nw + q].split_at_mut(nw);
        for j in k..q - 1 {
            let (a, b) = (self.w.R[j * ld + j], self.w.d[j]);
            let r = r0 + (j - k);
            self.w.due[r] = j;
            if b == 0.0 {
                self.w.rinv[r] = 1.0;
                self.w.hlow[r] = 0.0;
                continue;
            }
            let hy = givens_norm(a, b);
            let (cs, sn) = (a / hy, b / hy);
            self.w.rinv[r] = cs;
            self.w.hlow[r] = sn;
            self.w.R[j * ld + j] = hy;
            for col in j + 1..q - 1 {
                let (x, y) = (self.w.R[col * ld + j], self.w.R[col * ld + j + 1]);
                self.w.R[col * ld + j] = cs * x + sn * y;
                self.w.R[col * ld + j + 1] = cs * y - sn * x;
            }
            for v in [&mut *h, &mut *t] {
                let (x, y) = (v[j], v[j + 1]);
                v[j] = cs * x + sn * y;
                v[j + 1] = cs * y - sn * x;
            }
        }
        self.nrot = r0 + (q - 1 - k);
        self.q = q - 1;
        self.w.uact[q - 1] = 0.0;
    }

    /// Factorizes the folded Hessian Hf (only when rows were folded: a warm start without
    /// folded rows keeps its path as it was) with the usable bound
    /// members of the warm list last, in reverse order, and the rows of the inverse factor
    /// reversed: J'e_b of the k-th of them then is zero beyond entry k, so they form the
    /// first k columns of J'N = [R; 0] as they are (no Householder update per member, the
    /// O(n^2) cost of each). The permutation lives in coord_row[..n] (unused: coordinates
    /// below n are x), the permuted matrix in R. Returns how many bounds entered the working
    /// set (0: none, or the permuted matrix did not factorize and nothing changed).
    fn factor_bounds_first(&mut self, q_warm: usize) -> usize {
        let (n, ld, tol) = (self.n, self.cap, self.s.pivot_tol);
        if self.nfold == 0 {
            return 0;
        }
        let mut nb = 0;
        for k in 0..q_warm {
            let (c, side) = (self.w.warm_id[k], self.w.warm_side[k]);
            if c >= n || self.w.bstate[c] != 0 || self.lb[c] == self.ub[c] {
                continue;
            }
            let side: i8 = if side > 0 { 1 } else { -1 };
            if !finite(if side > 0 { self.lb[c] } else { self.ub[c] }) {
                continue;
            }
            self.w.bstate[c] = side;
            self.w.act_id[nb] = c;
            self.w.act_side[nb] = side;
            nb += 1;
        }
        if nb == 0 {
            return 0;
        }
        let perm = &mut self.w.coord_row[..n];
        let mut p = 0;
        for (j, &st) in self.w.bstate.iter().enumerate() {
            if st == 0 {
                perm[p] = j;
                p += 1;
            }
        }
        for k in 0..nb {
            perm[n - 1 - k] = self.w.act_id[k];
        }
        let M: &[f64] = self.w.Hf;
        let S = &mut self.w.R[..n * n];
        for i in 0..n {
            let pi = perm[i];
            for (j, v) in S[i * n..i * n + i + 1].iter_mut().enumerate() {
                let pj = perm[j];
                *v = if pi >= pj {
                    M[pi * n + pj]
                } else {
                    M[pj * n + pi]
                };
            }
        }
        // The permuted inverse factor into Li (row stride n), Jt as the factorization's scratch.
        let factor = cholesky_inverse(S, 0.0, n, n, self.w.Li, self.w.Jt, self.w.d, tol);
        if factor != Factor::Ok {
            for k in 0..nb {
                self.w.bstate[self.w.act_id[k]] = 0;
            }
            return 0;
        }
        // Row r of Jt := row n - 1 - r of the permuted inverse factor, columns un-permuted
        // (that row is zero beyond its diagonal entry).
        for r in 0..n {
            let len = n - r;
            let src = &self.w.Li[(n - 1 - r) * n..(n - 1 - r) * n + len];
            let row = &mut self.w.Jt[r * ld..r * ld + n];
            for (&pc, &v) in perm[..len].iter().zip(src) {
                row[pc] = v;
            }
            for &pc in &perm[len..] {
                row[pc] = 0.0;
            }
        }
        for k in 0..nb {
            let (b, s) = (self.w.act_id[k], f64::from(self.w.act_side[k]));
            for r in 0..=k {
                self.w.R[k * ld + r] = s * self.w.Jt[r * ld + b];
            }
            self.w.uact[k] = 0.0;
        }
        self.q = nb;
        nb
    }

    /// Folds the usable soft members of the warm list into the Hessian: a soft row held at
    /// its side b with its free slack s = a'x - b adds rho/2 (a'x - b)^2 to the objective,
    /// so Hf = H + sum rho a a' and feff = f - sum rho b a. The folded rows need neither a
    /// slack coordinate nor a factor update; their multipliers u = -rho s (a'x - b) are
    /// checked when the solve ends ([`Self::keep_folded`]). Returns whether any was folded.
    fn fold_warm(&mut self, q_warm: usize) -> bool {
        let (n, m) = (self.n, self.m);
        let hmax = (0..n).fold(0.0f64, |a, i| a.max(self.H[i * n + i]));
        for k in 0..q_warm {
            let (c, side) = (self.w.warm_id[k], self.w.warm_side[k]);
            if c < n || c >= n + m {
                continue;
            }
            let i = c - n;
            if !self.soft(i) || self.w.rstate[i] != 0 || self.is_equality(c) {
                continue;
            }
            let side: i8 = if side > 0 { 1 } else { -1 };
            let b = if side > 0 { self.l[i] } else { self.u[i] };
            // rnorm of a soft row includes the slack's 1.
            let ss = self.w.rnorm[i] * self.w.rnorm[i] - 1.0;
            let rho = self.rho[i];
            let conditioned = rho * ss <= FOLD_LIMIT * hmax;
            if !finite(b) || ss <= 0.0 || !conditioned {
                continue;
            }
            if self.nfold == 0 {
                for r in 0..n {
                    let span = r * n..r * n + r + 1;
                    self.w.Hf[span.clone()].copy_from_slice(&self.H[span]);
                }
                self.w.feff.copy_from_slice(self.f);
            }
            let a = &self.A[i * n..i * n + self.row_len[i].min(n)];
            axpy(-rho * b, a, &mut self.w.feff[..a.len()]);
            self.set_state(c, side);
            self.w.fold[self.nfold] = i;
            self.nfold += 1;
        }
        // Hf += sum rho a a' (lower triangle), four rows per pass over Hf on their common
        // support, each row's remaining support alone.
        let mut k = 0;
        while k < self.nfold {
            let take = (self.nfold - k).min(4);
            let mut idx = [self.w.fold[k]; 4];
            idx[..take].copy_from_slice(&self.w.fold[k..k + take]);
            let rows = idx.map(|i| &self.A[i * n..i * n + self.row_len[i].min(n)]);
            let rho = idx.map(|i| self.rho[i]);
            let common = if take == 4 {
                rows.iter().map(|r| r.len()).min().unwrap_or(0)
            } else {
                0
            };
            let [a0, a1, a2, a3] = rows.map(|r| &r[..common]);
            for j in 0..common {
                let c = [
                    rho[0] * a0[j],
                    rho[1] * a1[j],
                    rho[2] * a2[j],
                    rho[3] * a3[j],
                ];
                if c == [0.0; 4] {
                    continue;
                }
                let out = &mut self.w.Hf[j * n..j * n + j + 1];
                let (b0, b1, b2, b3) = (&a0[..=j], &a1[..=j], &a2[..=j], &a3[..=j]);
                for t in 0..=j {
                    out[t] += (c[0] * b0[t] + c[1] * b1[t]) + (c[2] * b2[t] + c[3] * b3[t]);
                }
            }
            for r in 0..take {
                let a = rows[r];
                for j in common..a.len() {
                    let aj = a[j];
                    if aj != 0.0 {
                        axpy(rho[r] * aj, &a[..=j], &mut self.w.Hf[j * n..j * n + j + 1]);
                    }
                }
            }
            k += take;
        }
        self.nfold > 0
    }

    /// Accepts a solve with folded rows: each folded row's multiplier u = -rho (slack of its
    /// side) must be >= -tol (as in the final check of [`Self::iterate`]); the folded rows
    /// then join the working set after the factored members (for the duals and the next warm
    /// start). False if a sign is wrong (the multipliers stay in uact[q..q + nfold] for
    /// [`Self::refold_list`]) or the members exceed the capacity.
    fn keep_folded(&mut self) -> bool {
        let (n, q, nf) = (self.n, self.q, self.nfold);
        if q + nf > self.cap {
            return false;
        }
        let mut umax = self.max_multiplier();
        for k in 0..nf {
            let i = self.w.fold[k];
            let side = self.w.rstate[i];
            let u = -self.rho[i] * self.slack(n + i, side);
            self.w.uact[q + k] = u;
            self.w.act_id[q + k] = n + i;
            self.w.act_side[q + k] = side;
            umax = umax.max(u.abs());
        }
        let tol = self.s.dual_tol * umax.max(1.0);
        if self.w.uact[q..q + nf]
            .iter()
            .any(|&u| u < -tol || u.is_nan())
        {
            return false;
        }
        self.q = q + nf;
        true
    }

    /// The next warm list after a folded solve that [`Self::keep_folded`] rejected: its
    /// factored working set and the folded rows whose multipliers have the right sign.
    fn refold_list(&mut self) -> usize {
        let (q, nf) = (self.q, self.nfold);
        let mut k = 0;
        for j in 0..q + nf {
            if j < q || self.w.uact[j] >= 0.0 {
                self.w.warm_id[k] = self.w.act_id[j];
                self.w.warm_side[k] = self.w.act_side[j];
                k += 1;
            }
        }
        k
    }

    /// After a folded solve that [`Self::keep_folded`] rejected: every folded row whose
    /// multiplier is below -tol leaves the Hessian and gets its slack coordinate in the
    /// current factorization ([`Self::unfold_row`]), off the working set. False (nothing
    /// changed that [`Self::start`] does not rebuild) if a multiplier is NaN, no row is
    /// wrong, or a row cannot be unfolded in place (capacity, conditioning).
    fn unfold_wrong(&mut self) -> bool {
        let (n, q, nf) = (self.n, self.q, self.nfold);
        let folded = &self.w.uact[q..q + nf];
        if folded.iter().any(|u| u.is_nan()) {
            return false;
        }
        let umax = self.w.uact[..q + nf]
            .iter()
            .fold(0.0f64, |a, v| a.max(v.abs()));
        let tol = self.s.dual_tol * umax.max(1.0);
        if !folded.iter().any(|&u| u < -tol) {
            return false;
        }
        for k in 0..nf {
            if self.w.uact[q + k] < -tol && !self.unfold_row(self.w.fold[k]) {
                return false;
            }
        }
        // The unfolded rows leave Hf and feff; the others stay in fold[..].
        let mut kept = 0;
        for k in 0..nf {
            let i = self.w.fold[k];
            if self.w.uact[q + k] >= -tol {
                self.w.fold[kept] = i;
                kept += 1;
                continue;
            }
            let b = if self.w.act_side[q + k] > 0 {
                self.l[i]
            } else {
                self.u[i]
            };
            let rho = self.rho[i];
            let a = &self.A[i * n..i * n + self.row_len[i].min(n)];
            for (j, &aj) in a.iter().enumerate() {
                if aj != 0.0 {
                    axpy(-rho * aj, &a[..=j], &mut self.w.Hf[j * n..j * n + j + 1]);
                }
            }
            axpy(rho * b, a, &mut self.w.feff[..a.len()]);
            self.unfolded += 1;
        }
        self.nfold = kept;
        // The Hessian changed: the cached H^-1 lengths and Li are stale.
        self.lengths_stale = true;
        self.li_stale = true;
        true
    }

    /// Takes folded row i (slot NONE, in no working position) out of the Hessian in place:
    /// with H_c = H' + rho a a' the current Hessian and J J' = H_c^-1, d = J'a, the space
    /// gains the slack coordinate s = a'x - e of the row (e its constraint value, held at 0
    /// while folded). In (x, e) the Hessian is [[H_c, -rho a], [-rho a', rho]], whose inverse
    /// factor is [[J, c], [0, 1/delta]] with c = rho J d / delta, delta^2 = rho (1 - rho |d|^2);
    /// mapped to (x, s) the old columns of J gain d_j at s and the new column is
    /// [c; rho |d|^2 / delta - 1/delta]. The working normals (no component at s) then have
    /// J'N = [R; g'] with g = rho/delta R'd[..q]: rotations of the new column into the
    /// active ones zero g and keep R triangular. O(nw^2) instead of a new factorization.
    /// False if out of capacity or 1 - rho |d|^2 is too small to take the row out accurately.
    fn unfold_row(&mut self, i: usize) -> bool {
        let (n, q, ld) = (self.n, self.q, self.cap);
        if self.w.slot[i] != NONE || (self.nw >= self.cap && !self.release_slot()) {
            return false;
        }
        let (nw, t) = (self.nw, self.nw);
        if t >= ld {
            return false;
        }
        let dn = self.normal_in_j(n + i, 1);
        let rho = self.rho[i];
        let gap = 1.0 - rho * dn;
        if gap.is_nan() || gap <= UNFOLD_GAP {
            return false;
        }
        let delta = libm::sqrt(rho * gap);
        let cs = rho / delta;
        combine_rows(self.w.Jt, ld, 0, &self.w.d[..nw], &mut self.w.z[..nw]);
        for k in 0..q {
            let col = &self.w.R[k * ld..k * ld + k + 1];
            self.w.r[k] = cs * dot(col, &self.w.d[..=k]);
        }
        for j in 0..nw {
            self.w.Jt[j * ld + t] = self.w.d[j];
        }
        {
            let row = &mut self.w.Jt[t * ld..t * ld + t + 1];
            for (o, zk) in row.iter_mut().zip(self.w.z[..nw].iter()) {
                *o = cs * zk;
            }
            row[t] = -gap / delta;
        }
        for k in 0..q {
            let (a, b) = (self.w.R[k * ld + k], self.w.r[k]);
            if b == 0.0 {
                continue;
            }
            let h = libm::hypot(a, b);
            let (c, s) = (a / h, b / h);
            self.w.R[k * ld + k] = h;
            self.w.r[k] = 0.0;
            for col in k + 1..q {
                let (x, y) = (self.w.R[col * ld + k], self.w.r[col]);
                self.w.R[col * ld + k] = c * x + s * y;
                self.w.r[col] = c * y - s * x;
            }
            let (head, tail) = self.w.Jt.split_at_mut(t * ld);
            rotate(c, s, &mut head[k * ld..k * ld + t + 1], &mut tail[..t + 1]);
        }
        self.w.slot[i] = t;
        self.w.coord_row[t] = i;
        self.w.x[t] = 0.0;
        self.nw = t + 1;
        self.set_state(n + i, 0);
        true
    }

    /// Goes on after [`Self::unfold_wrong`]: x and multipliers of the working set (negative
    /// ones dropped), then the iteration within the warm budget of [`Self::phases`].
    fn resume(&mut self) -> Status {
        self.equality_solve();
        while let Some(k) = self.most_negative_multiplier(0.0) {
            self.drop_constraint(k);
            self.equality_solve();
        }
        let est = self.cold_est.unwrap_or(2 * (self.n + self.q));
        self.limit = self.s.max_iter.min(est + est / 2 + WARM_BUDGET);
        let st = self.iterate();
        self.limit = self.s.max_iter;
        st
    }

    /// The main loop: add the most violated constraint until none is violated. Every caller
    /// enters with x and the multipliers of a direct solve of the working set (an equality
    /// solve, or the deferred start's) and no negative multiplier: if no constraint is
    /// violated at the first pass, there is no drift to shed and x is the solution.
    fn iterate(&mut self) -> Status {
        let n = self.n;
        // x comes from a solve of the working set, not from incremental updates.
        let mut refined = true;
        if self.lengths_stale {
            self.w.hbound.fill(f64::NAN);
            self.w.hrow.fill(f64::NAN);
            self.lengths_stale = false;
        }
        self.reset_path();
        self.prepare_pricing();
        loop {
            let found = self.most_violated();
            // Only the first pass may read violation_free's products: x moves from here.
            self.products = false;
            if let Some((usize::MAX, _)) = found {
                return Status::NumericalError;
            }
            let Some((p, side)) = found else {
                if refined {
                    return Status::Solved;
                }
                // Recompute x and multipliers from the working set to shed the drift of the
                // incremental updates, then check once more.
                self.equality_solve_tracked();
                let tol = self.s.dual_tol * self.max_multiplier().max(1.0);
                if let Some(k) = self.most_negative_multiplier(tol) {
                    if self.iter >= self.limit {
                        return Status::MaxIterations;
                    }
                    self.iter += 1;
                    self.drop_constraint(k);
                    self.equality_solve_tracked();
                    continue;
                }
                refined = true;
                continue;
            };
            refined = false;
            if p >= n && self.soft(p - n) && !self.ensure_slot(p - n) {
                return Status::CapacityExceeded;
            }
            let (nw, ld) = (self.nw, self.cap);
            let mut u_p = 0.0;
            // d = J'n_p, z = J2 d2 (the primal direction) and |d|^2, |d2|^2; after a drop
            // they are updated, not recomputed ([`Self::drop_rotating`]).
            let dn = self.normal_in_j(p, side);
            let mut zn = self.primal_direction();
            loop {
                if self.iter >= self.limit {
                    return Status::MaxIterations;
                }
                self.iter += 1;
                let q = self.q;
                // r = R^-1 d1 (the dual direction).
                self.back_substitute_d();
                let rmax = self.w.r[..q].iter().fold(0.0f64, |a, v| a.max(v.abs()));
                let rtol = self.s.dual_tol * rmax.max(1.0);
                let mut t1 = f64::INFINITY;
                let mut kdrop = usize::MAX;
                for j in 0..q {
                    let rj = self.w.r[j];
                    if rj > rtol && !self.is_equality(self.w.act_id[j]) {
                        let t = self.w.uact[j].max(0.0) / rj;
                        if t < t1 {
                            t1 = t;
                            kdrop = j;
                        }
                    }
                }
                let dependent = zn.is_nan() || zn <= self.s.dependency_tol * dn;
                let t2 = if dependent {
                    f64::INFINITY
                } else {
                    (-self.slack(p, side)).max(0.0) / zn
                };
                if dependent && kdrop == usize::MAX {
                    return Status::PrimalInfeasible {
                        blocking: Active {
                            constraint: self.constraint(p),
                            side: if side > 0 { Side::Lower } else { Side::Upper },
                        },
                    };
                }
                let t = t1.min(t2);
                if t.is_nan() {
                    return Status::NumericalError;
                }
                if !dependent {
                    let z = &self.w.z[..nw];
                    axpy(t, z, &mut self.w.x[..nw]);
                    self.path += t * libm::sqrt(dot(z, z));
                    self.hpath += t * libm::sqrt(zn);
                }
                for j in 0..q {
                    self.w.uact[j] -= t * self.w.r[j];
                }
                u_p += t;
                if !dependent && t2 <= t1 {
                    // Full step: p joins the working set (d is still J'n_p).
                    self.add_with_d(p, side, u_p);
                    break;
                }
                self.w.uact[kdrop] = 0.0;
                self.drop_rotating(kdrop, true);
                // J2 gained the column q - 1 (rows q.. of Jt and entries q.. of d are
                // untouched by the rotations).
                let dq = self.w.d[q - 1];
                axpy(
                    dq,
                    &self.w.Jt[(q - 1) * ld..(q - 1) * ld + nw],
                    &mut self.w.z[..nw],
                );
                zn += dq * dq;
            }
        }
    }

    /// The most violated inactive constraint and the side to enforce; `usize::MAX` if x or a
    /// row value is not finite (overflow). A constraint counts as violated by the tolerance
    /// of [`Settings::primal_tol`]; among those, the largest violation in the H^-1 metric
    /// (divided by `sqrt(c'H^-1 c)`, the scale of the dual step) is taken, as in DAQP: it
    /// needs markedly fewer working-set changes than the Euclidean measure.
    ///
    /// Partial pricing: the bounds and the [`CANDIDATES`] rows most violated at the last
    /// full pass are priced first; if the best of them is violated by at least [`PARTIAL`]
    /// times that pass's largest violation it enters, else all rows are priced (rows the
    /// path thresholds exclude are skipped). None, optimality, only ever comes from a full
    /// pass.
    fn most_violated(&mut self) -> Option<(usize, i8)> {
        let n = self.n;
        let tol = self.s.primal_tol;
        let mut best = 0.0;
        let mut arg = None;
        for i in 0..n {
            if self.w.bstate[i] != 0 {
                continue;
            }
            let (v, lo, hi) = (self.w.x[i], self.lb[i], self.ub[i]);
            if !v.is_finite() {
                return Some((usize::MAX, 0));
            }
            if finite(lo) && lo - v > tol * lo.abs().max(1.0) {
                let viol = (lo - v) / self.hnorm_bound(i);
                if viol > best {
                    best = viol;
                    arg = Some((i, 1));
                }
            }
            if finite(hi) && v - hi > tol * hi.abs().max(1.0) {
                let viol = (v - hi) / self.hnorm_bound(i);
                if viol > best {
                    best = viol;
                    arg = Some((i, -1));
                }
            }
        }
        if !(self.path.is_finite() && self.hpath.is_finite()) {
            self.reset_path();
        }
        let (path, hpath) = (self.path, self.hpath);
        let mut top = Top::new();
        // The rows most violated at the last full pass first. Their best violation b (or a
        // bound's) also bounds the full pass: a row whose H-metric margin plus the H path
        // since then is at most b cannot beat it.
        let mut cand = [0usize; CANDIDATES];
        let mut nc = 0;
        for &i in &self.cand[..self.ncand] {
            if self.w.rstate[i] == 0 && self.w.rthr[i] <= path {
                cand[nc] = i;
                nc += 1;
            }
        }
        if !self.price_rows(&cand[..nc], &mut best, &mut arg, &mut top) {
            return Some((usize::MAX, 0));
        }
        if best > 0.0 && best >= PARTIAL * self.full_best {
            // Partial pricing: a candidate (or bound) still violated by a good part of the
            // last full pass's best enters without a pass over all rows; the other
            // candidates stay.
            let entering = arg.map_or(usize::MAX, |a| a.0);
            let mut k = 0;
            for &i in &cand[..nc] {
                if n + i != entering {
                    self.cand[k] = i;
                    k += 1;
                }
            }
            self.ncand = k;
            return arg;
        }
        // Rows that may be violated by both bounds (the thresholds are never NaN: set from
        // finite values only), then their values, four rows per pass over x. The candidates
        // just priced are left out (their thresholds set aside meanwhile).
        let mut saved = [0.0f64; CANDIDATES];
        for (sv, &i) in saved.iter_mut().zip(&cand[..nc]) {
            *sv = self.w.rthr[i];
            self.w.rthr[i] = f64::INFINITY;
        }
        let lim = hpath - best;
        // Branch-free compaction (nd <= i: the slot written is always in range).
        let mut nd = 0;
        let due = &mut *self.w.due;
        for (i, (&t, &th)) in self.w.rthr.iter().zip(self.w.rthr_h.iter()).enumerate() {
            due[nd] = i;
            nd += usize::from((t <= path) & (th <= lim));
        }
        for (&sv, &i) in saved.iter().zip(&cand[..nc]) {
            self.w.rthr[i] = sv;
        }
        let mut k = 0;
        while k < nd {
            let take = (nd - k).min(PRICE_CHUNK);
            let mut idx = [0usize; PRICE_CHUNK];
            idx[..take].copy_from_slice(&self.w.due[k..k + take]);
            if !self.price_rows(&idx[..take], &mut best, &mut arg, &mut top) {
                return Some((usize::MAX, 0));
            }
            k += take;
        }
        self.cand[..top.len].copy_from_slice(&top.id[..top.len]);
        self.ncand = top.len;
        self.full_best = best;
        arg
    }

    /// Evaluates rows `idx` (four per pass over x): their thresholds, the best violation in
    /// the H^-1 metric (`best`, `arg`) and the list of the most violated (`top`). False if a
    /// row value is not finite.
    fn price_rows(
        &mut self,
        idx: &[usize],
        best: &mut f64,
        arg: &mut Option<(usize, i8)>,
        top: &mut Top,
    ) -> bool {
        let n = self.n;
        let tol = self.s.primal_tol;
        let (path, hpath) = (self.path, self.hpath);
        for chunk in idx.chunks(PRICE_CHUNK) {
            // a_i'x of the chunk's rows in one kernel call (four rows per pass over x).
            let mut vals = [0.0f64; PRICE_CHUNK];
            if self.products {
                for (v, &i) in vals.iter_mut().zip(chunk) {
                    *v = self.w.y[i];
                }
            } else {
                row_values(self.A, n, self.row_len, chunk, &self.w.x[..n], &mut vals);
            }
            for (&i, &ax) in chunk.iter().zip(&vals) {
                let t = self.w.slot[i];
                let v = if t == NONE { ax } else { ax - self.w.x[t] };
                if !v.is_finite() {
                    return false;
                }
                let (nrm, lo, hi) = (self.w.rnorm[i], self.l[i], self.u[i]);
                let mut margin = f64::INFINITY;
                // (Violation, side): at most one side is violated as lo <= hi.
                let mut viol = (0.0, 0);
                if finite(lo) {
                    margin = v - lo;
                    if lo - v > tol * nrm.max(lo.abs()) {
                        viol = (lo - v, 1);
                    }
                }
                if finite(hi) {
                    margin = margin.min(hi - v);
                    if v - hi > tol * nrm.max(hi.abs()) {
                        viol = (v - hi, -1);
                    }
                }
                if viol.1 != 0 && self.may_beat(i, viol.0, *best) {
                    let scaled = viol.0 * self.hnorm_row_inv(i);
                    top.insert(i, scaled);
                    if scaled > *best {
                        *best = scaled;
                        *arg = Some((n + i, viol.1));
                    }
                }
                self.w.rthr[i] = path + margin * self.w.rinv[i];
                let hinv = self.w.hrow[i];
                if !hinv.is_nan() {
                    self.w.rthr_h[i] = hpath + margin * hinv;
                }
            }
        }
        true
    }

    /// Whether row i, violated by e, may be more violated in the H^-1 metric than `best`:
    /// true if its H^-1 length is known (cached), else if e over a lower bound of that length
    /// exceeds best, so that rows that cannot win need no length. With D = diag(H)^-1/2 (of
    /// the factored Hessian), a'H^-1 a = (Da)'(DHD)^-1 (Da) >= |Da|^2 / lambda_max(DHD)
    /// ([`Self::prepare_pricing`]; the slack adds 1/rho): unchanged by a change of units of
    /// x, as the choice of the entering row is. The bound is cached per iteration phase.
    fn may_beat(&mut self, i: usize, e: f64, best: f64) -> bool {
        if !self.w.hrow[i].is_nan() || best <= 0.0 {
            return true;
        }
        let mut low = self.w.hlow[i];
        if low.is_nan() {
            let n = self.n;
            let row = &self.A[i * n..i * n + self.row_len[i].min(n)];
            let ss = scaled_square(row, self.w.dscale);
            let slack = if self.soft(i) { 1.0 / self.rho[i] } else { 0.0 };
            low = libm::sqrt(ss / self.hlam + slack);
            self.w.hlow[i] = low;
        }
        e > best * low
    }

    /// Per iteration phase: 1/|a_i| (rinv), the scaling D = diag(H)^-1/2 (dscale) of the
    /// factored Hessian (H or the folded Hf, plus the proximal weight) and a bound on the
    /// largest eigenvalue of DHD (hlam, from Gershgorin's row sums of its lower triangle;
    /// infinite, no row skipped, if the diagonal is not positive) for [`Self::may_beat`].
    fn prepare_pricing(&mut self) {
        let n = self.n;
        for (ri, &nrm) in self.w.rinv.iter_mut().zip(self.w.rnorm.iter()) {
            *ri = if nrm > 0.0 { 1.0 / nrm } else { 0.0 };
        }
        self.w.hlow.fill(f64::NAN);
        let H: &[f64] = if self.nfold > 0 { self.w.Hf } else { self.H };
        let (dg, acc) = (&mut *self.w.dscale, &mut self.w.r[..n]);
        for (j, dj) in dg.iter_mut().enumerate() {
            *dj = 1.0 / libm::sqrt(H[j * n + j] + self.prox);
        }
        if !dg.iter().all(|v| v.is_finite() && *v > 0.0) {
            dg.fill(0.0);
            self.hlam = f64::INFINITY;
            return;
        }
        acc.fill(0.0);
        for i in 0..n {
            let row = &H[i * n..i * n + i];
            let di = dg[i];
            let mut s = 0.0;
            for ((aj, &h), &dj) in acc.iter_mut().zip(row).zip(dg.iter()) {
                let v = h.abs() * di * dj;
                *aj += v;
                s += v;
            }
            acc[i] += s + 1.0;
        }
        let g = acc.iter().fold(0.0f64, |a, &v| a.max(v));
        // Rounding of the sums: a slightly larger bound only weakens the test.
        self.hlam = if g.is_finite() {
            g * (1.0 + 1e-12)
        } else {
            f64::INFINITY
        };
    }

    /// sqrt(e_j'H^-1 e_j) = |J'e_j| (J J' = H^-1 whatever the working set), cached per solve.
    fn hnorm_bound(&mut self, j: usize) -> f64 {
        let h = self.w.hbound[j];
        if !h.is_nan() {
            return h;
        }
        let (nw, ld) = (self.nw, self.cap);
        let ss: f64 = (0..nw)
            .map(|r| self.w.Jt[r * ld + j] * self.w.Jt[r * ld + j])
            .sum();
        let h = libm::sqrt(ss).max(f64::MIN_POSITIVE);
        self.w.hbound[j] = h;
        h
    }

    /// 1 / sqrt(a_i'H^-1 a_i + 1/rho_i) (the inverse H_aug^-1 length of the augmented normal;
    /// no 1/rho for a hard row) from L^-T, cached per solve in hrow.
    fn hnorm_row_inv(&mut self, i: usize) -> f64 {
        let hinv = self.w.hrow[i];
        if !hinv.is_nan() {
            return hinv;
        }
        if self.li_stale {
            // |J'[a; 0]|^2 = a'(H_aug^-1)_xx a over the working dimension.
            let row = self.row(i);
            let (nw, ld) = (self.nw, self.cap);
            let Jt = &*self.w.Jt;
            let jr = |j: usize| &Jt[j * ld..j * ld + row.len()];
            let quads = nw / 4;
            let mut ss = 0.0;
            for b in 0..quads {
                let j = 4 * b;
                let v = dot4([jr(j), jr(j + 1), jr(j + 2), jr(j + 3)], row);
                ss += v.iter().map(|t| t * t).sum::<f64>();
            }
            for j in 4 * quads..nw {
                let v = dot(jr(j), row);
                ss += v * v;
            }
            if self.soft(i) {
                ss += 1.0 / self.rho[i];
            }
            let hinv = 1.0 / libm::sqrt(ss).max(f64::MIN_POSITIVE);
            self.w.hrow[i] = hinv;
            return hinv;
        }
        // |L^-1 a|^2 with L^-1 a = sum_k a_k (column k of L^-1), over the support of a
        // (|L^-1 P a|^2 with the reversed factor).
        let n = self.n;
        let row = &self.A[i * n..i * n + self.row_len[i].min(n)];
        let mut ss = if self.rev {
            reversed_row_norm(self.w.Li, n, row, &mut self.w.r[..n])
        } else {
            lower_row_norm(self.w.Li, n, row, &mut self.w.r[..n])
        };
        if self.soft(i) {
            ss += 1.0 / self.rho[i];
        }
        let hinv = 1.0 / libm::sqrt(ss).max(f64::MIN_POSITIVE);
        self.w.hrow[i] = hinv;
        hinv
    }

    /// d = J' (s c) for constraint c (a soft row's normal is [a_i; -1 at its coordinate],
    /// which must exist); returns |d|^2 = s^2 c'H^-1 c.
    fn normal_in_j(&mut self, c: usize, side: i8) -> f64 {
        let (n, nw, ld) = (self.n, self.nw, self.cap);
        let s = f64::from(side);
        let d = &mut self.w.d[..nw];
        if c < n {
            for (j, dj) in d.iter_mut().enumerate() {
                *dj = s * self.w.Jt[j * ld + c];
            }
        } else {
            let (i, A) = (c - n, &*self.A);
            let row = &A[i * n..i * n + self.row_len[i].min(n)];
            let t = self.w.slot[i];
            let Jt = &*self.w.Jt;
            rows_times(Jt, ld, row, d);
            for (j, dj) in d.iter_mut().enumerate() {
                let v = if t != NONE { *dj - Jt[j * ld + t] } else { *dj };
                *dj = s * v;
            }
        }
        d.iter().map(|v| v * v).sum()
    }

    /// z = J2 d2 (the primal direction of d = J'n, using columns q.. of J); returns |d2|^2.
    fn primal_direction(&mut self) -> f64 {
        let (q, nw, ld) = (self.q, self.nw, self.cap);
        combine_rows(self.w.Jt, ld, q, &self.w.d[q..nw], &mut self.w.z[..nw]);
        self.w.d[q..nw].iter().map(|v| v * v).sum()
    }

    /// r[..q] = R^-1 d[..q] (column-oriented back substitution).
    fn back_substitute_d(&mut self) {
        let (ld, q) = (self.cap, self.q);
        self.w.r[..q].copy_from_slice(&self.w.d[..q]);
        back_substitute(self.w.R, ld, q, self.w.r);
    }

    /// Adds c if its normal is independent of the working set (multiplier 0), giving a soft
    /// row its coordinate first; false if that exceeded the capacity.
    fn add_forced(&mut self, c: usize, side: i8) -> bool {
        if c >= self.n && self.soft(c - self.n) && !self.ensure_slot(c - self.n) {
            return false;
        }
        if self.q >= self.nw {
            return true;
        }
        let dn = self.normal_in_j(c, side);
        let zn = self.primal_direction();
        if zn > self.s.dependency_tol * dn {
            self.add_with_d(c, side, 0.0);
        }
        true
    }

    /// Appends c using d = J'n_c and z = J2 d2 ([`Self::primal_direction`]): a Householder
    /// reflection of rows q.. of Jt maps d[q..] to (alpha, 0, ..), and R gains the column
    /// d[..=q]. Overwrites z.
    fn add_with_d(&mut self, c: usize, side: i8, mult: f64) {
        let (nw, ld, q) = (self.nw, self.cap, self.q);
        if q >= nw {
            return;
        }
        let tail: f64 = self.w.d[q + 1..nw].iter().map(|v| v * v).sum();
        if tail > 0.0 {
            let x0 = self.w.d[q];
            let norm = libm::sqrt(x0 * x0 + tail);
            let alpha = if x0 > 0.0 { -norm } else { norm };
            // v = d[q..] - alpha e1 (kept in d[q..]), tau = 2 / v'v.
            let v0 = x0 - alpha;
            self.w.d[q] = v0;
            let tau = 2.0 / (v0 * v0 + tail);
            // w = Jt[q..]' v = z + (v0 - x0) Jt[q] = z - alpha Jt[q], then the rows.
            let (d, w) = (&self.w.d[q..nw], &mut self.w.z[..nw]);
            householder_rows(self.w.Jt, ld, q, d, alpha, tau, w);
            self.w.d[q] = alpha;
        }
        self.w.R[q * ld..q * ld + q + 1].copy_from_slice(&self.w.d[..q + 1]);
        self.push_member(c, side, mult);
    }

    /// Records c (on `side`, multiplier `mult`) as the next member of the working set, whose
    /// column of R the caller has written.
    fn push_member(&mut self, c: usize, side: i8, mult: f64) {
        let q = self.q;
        self.w.act_id[q] = c;
        self.w.act_side[q] = side;
        self.w.uact[q] = mult;
        self.q = q + 1;
        if self.deferred {
            self.nrefl = q + 1;
        }
        self.set_state(c, side);
    }

    /// Drops the negative multipliers of the starting working set: per round the most
    /// negative one and every other at most [`DROP_FRACTION`] times it (last first: the
    /// earlier positions stay), then one equality solve, until none is negative. Each round
    /// leaves x the minimizer on the remaining set, so the dual active-set invariant holds
    /// at the end as after dropping the most negative one per equality solve, in fewer
    /// solves (q rounds at most: each drops at least one member).
    fn drop_negative_multipliers(&mut self) {
        while let Some(worst) = self.most_negative_multiplier(0.0) {
            let cut = DROP_FRACTION * self.w.uact[worst];
            let mut dropped = false;
            for k in (0..self.q).rev() {
                if self.w.uact[k] <= cut && !self.is_equality(self.w.act_id[k]) {
                    self.drop_constraint(k);
                    dropped = true;
                }
            }
            if !dropped {
                return;
            }
            self.equality_solve();
        }
    }

    /// Removes working member k and restores the triangular R by rotations.
    fn drop_constraint(&mut self, k: usize) {
        self.drop_rotating(k, false);
    }

    /// [`Self::drop_constraint`]; with `with_d` the rotations of the rows of Jt are applied
    /// to d as well, which then stays J'n for the same normal n.
    fn drop_rotating(&mut self, k: usize, with_d: bool) {
        let (nw, ld, q) = (self.nw, self.cap, self.q);
        if k >= q {
            return;
        }
        let c = self.w.act_id[k];
        self.set_state(c, 0);
        for j in k..q - 1 {
            self.w.act_id[j] = self.w.act_id[j + 1];
            self.w.act_side[j] = self.w.act_side[j + 1];
            self.w.uact[j] = self.w.uact[j + 1];
            self.w
                .R
                .copy_within((j + 1) * ld..(j + 1) * ld + j + 2, j * ld);
        }
        // Column j now has a subdiagonal entry at row j + 1.
        for j in k..q - 1 {
            let (a, b) = (self.w.R[j * ld + j], self.w.R[j * ld + j + 1]);
            if b == 0.0 {
                continue;
            }
            let h = libm::hypot(a, b);
            let (cs, sn) = (a / h, b / h);
            self.w.R[j * ld + j] = h;
            self.w.R[j * ld + j + 1] = 0.0;
            for col in j + 1..q - 1 {
                let (x, y) = (self.w.R[col * ld + j], self.w.R[col * ld + j + 1]);
                self.w.R[col * ld + j] = cs * x + sn * y;
                self.w.R[col * ld + j + 1] = cs * y - sn * x;
            }
            let (r0, r1) = two_rows(self.w.Jt, ld, j);
            rotate(cs, sn, &mut r0[..nw], &mut r1[..nw]);
            if with_d {
                let (x, y) = (self.w.d[j], self.w.d[j + 1]);
                self.w.d[j] = cs * x + sn * y;
                self.w.d[j + 1] = cs * y - sn * x;
            }
        }
        self.q = q - 1;
        self.w.uact[q - 1] = 0.0;
    }

    /// x and the multipliers of the working set held as equalities:
    /// x = J1 R^-T b - J2 J2' f, uact = R^-1 (R^-T b + J1' f) (slacks have no linear term).
    fn equality_solve(&mut self) {
        self.products = false;
        let (n, nw, ld, q) = (self.n, self.nw, self.cap, self.q);
        let f: &[f64] = if self.prox > 0.0 || self.nfold > 0 {
            self.w.feff
        } else {
            self.f
        };
        for k in 0..q {
            self.w.d[k] = self.rhs(self.w.act_id[k], self.w.act_side[k]);
        }
        let (Jt, R, d, x) = (&*self.w.Jt, &*self.w.R, &mut *self.w.d, &mut *self.w.x);
        working_set_solve(Jt, R, ld, q, &f[..n], d, &mut x[..nw]);
        self.back_substitute_d();
        self.w.uact[..q].copy_from_slice(&self.w.r[..q]);
    }

    /// One step of iterative refinement of x and the multipliers from the residuals of the
    /// working set's KKT system, g = H_aug x + f_aug - N u and c = N'x - b (the folded
    /// Hessian H + sum rho a a' is much worse conditioned than H, and J carries the rounding
    /// of every update): the correction solves the same system with (f, b) = (g, -c),
    /// dx = -J1 R^-T c - J2 J2' g, du = R^-1 (-R^-T c + J1' g).
    fn refine(&mut self) {
        self.products = false;
        let (n, nw, ld, q) = (self.n, self.nw, self.cap, self.q);
        let f: &[f64] = if self.nfold > 0 { self.w.feff } else { self.f };
        let H: &[f64] = if self.nfold > 0 { self.w.Hf } else { self.H };
        // g into z: H x + f from the lower triangle, the slacks' rho s, minus N u.
        let (x, g) = (&*self.w.x, &mut *self.w.z);
        for i in 0..n {
            g[i] = f[i] + dot(&H[i * n..i * n + i + 1], &x[..=i]);
        }
        for i in 0..n {
            let (xi, row) = (x[i], &H[i * n..i * n + i]);
            axpy(xi, row, &mut g[..i]);
        }
        for t in n..nw {
            g[t] = self.rho[self.w.coord_row[t]] * x[t];
        }
        for k in 0..q {
            let (c, s) = (self.w.act_id[k], f64::from(self.w.act_side[k]));
            let su = s * self.w.uact[k];
            if c < n {
                g[c] -= su;
            } else {
                let i = c - n;
                let row = &self.A[i * n..i * n + self.row_len[i].min(n)];
                axpy(-su, row, &mut g[..row.len()]);
                let t = self.w.slot[i];
                if t != NONE {
                    g[t] += su;
                }
            }
        }
        if !g[..nw].iter().all(|v| v.is_finite()) {
            return;
        }
        for k in 0..q {
            self.w.d[k] = -self.slack(self.w.act_id[k], self.w.act_side[k]);
        }
        let (Jt, R, d, g, dx) = (
            &*self.w.Jt,
            &*self.w.R,
            &mut *self.w.d,
            &*self.w.z,
            &mut *self.w.r,
        );
        working_set_solve(Jt, R, ld, q, &g[..nw], d, &mut dx[..nw]);
        let dx_ok = self.w.r[..nw].iter().all(|v| v.is_finite());
        if !dx_ok {
            return;
        }
        axpy(1.0, &self.w.r[..nw], &mut self.w.x[..nw]);
        self.back_substitute_d();
        for k in 0..q {
            self.w.uact[k] += self.w.r[k];
        }
    }

    /// [`Self::equality_solve`], adding the jump of x to the path.
    fn equality_solve_tracked(&mut self) {
        let nw = self.nw;
        self.w.z[..nw].copy_from_slice(&self.w.x[..nw]);
        self.equality_solve();
        let jump: f64 = self.w.x[..nw]
            .iter()
            .zip(self.w.z[..nw].iter())
            .map(|(a, b)| (a - b) * (a - b))
            .sum();
        self.path += libm::sqrt(jump);
        // The jump in the H_aug metric, from the lower triangle of H (z becomes the jump).
        let (n, prox) = (self.n, self.prox);
        for (zj, xj) in self.w.z[..nw].iter_mut().zip(self.w.x[..nw].iter()) {
            *zj = xj - *zj;
        }
        let z = &*self.w.z;
        let H: &[f64] = if self.nfold > 0 { self.w.Hf } else { self.H };
        let mut hj = 0.0;
        for i in 0..n {
            let row = &H[i * n..i * n + i];
            hj += z[i] * (2.0 * dot(row, &z[..i]) + (H[i * n + i] + prox) * z[i]);
        }
        for t in n..nw {
            hj += self.rho[self.w.coord_row[t]] * z[t] * z[t];
        }
        self.hpath += libm::sqrt(hj.max(0.0));
    }

    fn max_multiplier(&self) -> f64 {
        self.w.uact[..self.q]
            .iter()
            .fold(0.0f64, |a, v| a.max(v.abs()))
    }

    /// Index of the most negative inequality multiplier below -tol.
    fn most_negative_multiplier(&self, tol: f64) -> Option<usize> {
        let mut best = -tol;
        let mut arg = None;
        for k in 0..self.q {
            let u = self.w.uact[k];
            if u < best && !self.is_equality(self.w.act_id[k]) {
                best = u;
                arg = Some(k);
            }
        }
        arg
    }

    /// Zero multipliers and slacks: the duals of a solve that ended before
    /// [`Self::finish_duals`] (invalid input, a failed factorization).
    fn clear_duals(&mut self) {
        self.w.y.fill(0.0);
        self.w.zb.fill(0.0);
        self.w.sl.fill(0.0);
    }

    /// Multipliers in the module's sign convention (y = -s u) and the slacks per row.
    fn finish_duals(&mut self) {
        let n = self.n;
        self.w.y.fill(0.0);
        self.w.zb.fill(0.0);
        for k in 0..self.q {
            let c = self.w.act_id[k];
            let v = -f64::from(self.w.act_side[k]) * self.w.uact[k];
            if c < n {
                self.w.zb[c] = v;
            } else {
                self.w.y[c - n] = v;
            }
        }
        // The rows with a slack coordinate are those of coord_row[n..nw] (slot[i] = t exactly
        // when coord_row[t] = i).
        self.w.sl.fill(0.0);
        for t in n..self.nw {
            self.w.sl[self.w.coord_row[t]] = self.w.x[t];
        }
        for &i in &self.w.fold[..self.nfold] {
            self.w.sl[i] = self.w.y[i] / self.rho[i];
        }
    }

    /// 1/2 x'Hx + f'x + sum rho_i/2 s_i^2 from the lower triangle of H.
    fn objective(&self) -> f64 {
        let n = self.n;
        let x = &*self.w.x;
        if !self.deferred_quad.is_nan() {
            return 0.5 * self.deferred_quad + dot(self.f, &x[..n]);
        }
        let mut v = 0.0;
        for i in 0..n {
            let row = &self.H[i * n..i * n + i];
            v += x[i] * (dot(row, &x[..i]) + 0.5 * self.H[i * n + i] * x[i] + self.f[i]);
        }
        for t in n..self.nw {
            v += 0.5 * self.rho[self.w.coord_row[t]] * x[t] * x[t];
        }
        for &i in &self.w.fold[..self.nfold] {
            v += 0.5 * self.rho[i] * self.w.sl[i] * self.w.sl[i];
        }
        v
    }
}
