//! Where the kernel's data and workspace live: fixed-size arrays or run-time-size vectors.

/// The problem data, filled in place each solve (H, A row-major; H symmetric, only its lower
/// triangle is read).
#[derive(Debug)]
pub struct QpData<'a> {
    /// n x n, row-major.
    pub H: &'a mut [f64],
    pub f: &'a mut [f64],
    pub lb: &'a mut [f64],
    pub ub: &'a mut [f64],
    /// m x n, row-major.
    pub A: &'a mut [f64],
    pub l: &'a mut [f64],
    pub u: &'a mut [f64],
    /// Penalty of each row: [`super::HARD`] (the default) for a hard row, a finite value > 0
    /// for a soft row `l_i <= a_i'x - s_i <= u_i` whose free slack costs `rho_i/2 s_i^2`.
    pub rho: &'a mut [f64],
    /// Support of each row: row i of A is `A[i][..row_len[i]]` followed by zeros (entries
    /// beyond are not read; n, the default, for a dense row; values above n count as n).
    /// Block-lower-triangular rows of a condensed MPC touch only the first stages' inputs.
    pub row_len: &'a mut [usize],
}

/// Read-only view of the problem data.
#[derive(Debug, Clone, Copy)]
pub struct QpDataRef<'a> {
    pub H: &'a [f64],
    pub f: &'a [f64],
    pub lb: &'a [f64],
    pub ub: &'a [f64],
    pub A: &'a [f64],
    pub l: &'a [f64],
    pub u: &'a [f64],
    pub rho: &'a [f64],
    pub row_len: &'a [usize],
}

/// The kernel's workspace (lengths, with W the working dimension capacity: Jt, R W*W; Li, Hf N*N;
/// x, d, z, r, uact, act_id, act_side, warm_id, warm_side, coord_row W; zb, feff, xprev,
/// bstate, hbound, dscale n; rnorm, rinv, rthr, rthr_h, y, rstate, slot, sl, due, hrow, hlow,
/// fold m; blk 4*W). Li holds L' (with 1/L_jj on the diagonal) while H is factored and while a
/// warm start is built without J, then L^-T (the transpose of L^-1); hrow the inverse H^-1
/// lengths of the rows (NaN until needed); Hf the Hessian with folded soft rows; blk the scratch
/// of the blocked reflections that form J.
#[derive(Debug)]
pub struct Work<'a> {
    pub(crate) Jt: &'a mut [f64],
    pub(crate) R: &'a mut [f64],
    pub(crate) Li: &'a mut [f64],
    pub(crate) Hf: &'a mut [f64],
    pub(crate) fold: &'a mut [usize],
    pub(crate) x: &'a mut [f64],
    pub(crate) d: &'a mut [f64],
    pub(crate) z: &'a mut [f64],
    pub(crate) r: &'a mut [f64],
    pub(crate) uact: &'a mut [f64],
    pub(crate) zb: &'a mut [f64],
    pub(crate) feff: &'a mut [f64],
    pub(crate) xprev: &'a mut [f64],
    pub(crate) act_id: &'a mut [usize],
    pub(crate) act_side: &'a mut [i8],
    pub(crate) warm_id: &'a mut [usize],
    pub(crate) warm_side: &'a mut [i8],
    pub(crate) bstate: &'a mut [i8],
    pub(crate) rnorm: &'a mut [f64],
    pub(crate) rthr: &'a mut [f64],
    pub(crate) y: &'a mut [f64],
    pub(crate) rstate: &'a mut [i8],
    pub(crate) slot: &'a mut [usize],
    pub(crate) coord_row: &'a mut [usize],
    pub(crate) sl: &'a mut [f64],
    pub(crate) due: &'a mut [usize],
    pub(crate) hbound: &'a mut [f64],
    pub(crate) hrow: &'a mut [f64],
    pub(crate) rthr_h: &'a mut [f64],
    pub(crate) rinv: &'a mut [f64],
    pub(crate) hlow: &'a mut [f64],
    pub(crate) dscale: &'a mut [f64],
    pub(crate) blk: &'a mut [f64],
}

/// Read-only results kept in the workspace.
#[derive(Debug, Clone, Copy)]
pub struct WorkRef<'a> {
    pub(crate) x: &'a [f64],
    pub(crate) zb: &'a [f64],
    pub(crate) y: &'a [f64],
    pub(crate) act_id: &'a [usize],
    pub(crate) act_side: &'a [i8],
    pub(crate) sl: &'a [f64],
    pub(crate) rnorm: &'a [f64],
}

mod sealed {
    pub trait Sealed {}
}

/// Backing store of a [`super::QpSolver`]: implemented by [`ArrayStorage`] and
/// `VecStorage` only. The solver checks all lengths once at construction.
pub trait Storage: sealed::Sealed {
    /// Number of variables.
    fn n(&self) -> usize;
    /// Number of rows of A.
    fn m(&self) -> usize;
    /// Capacity of the working dimension: n plus the soft-row slacks a solve may bring in.
    fn w(&self) -> usize;
    /// Data and workspace, borrowed separately.
    fn parts(&mut self) -> (QpData<'_>, Work<'_>);
    /// Read-only data.
    fn data(&self) -> QpDataRef<'_>;
    #[doc(hidden)]
    fn work(&self) -> WorkRef<'_>;
}

macro_rules! parts_impl {
    ($flat:ident) => {
        fn parts(&mut self) -> (QpData<'_>, Work<'_>) {
            (
                QpData {
                    H: $flat!(mut self.H),
                    f: &mut self.f[..],
                    lb: &mut self.lb[..],
                    ub: &mut self.ub[..],
                    A: $flat!(mut self.A),
                    l: &mut self.l[..],
                    u: &mut self.u[..],
                    rho: &mut self.rho[..],
                    row_len: &mut self.row_len[..],
                },
                Work {
                    Jt: $flat!(mut self.Jt),
                    R: $flat!(mut self.R),
                    Li: $flat!(mut self.Li),
                    Hf: $flat!(mut self.Hf),
                    fold: &mut self.fold[..],
                    x: &mut self.x[..],
                    d: &mut self.d[..],
                    z: &mut self.z[..],
                    r: &mut self.r[..],
                    uact: &mut self.uact[..],
                    zb: &mut self.zb[..],
                    feff: &mut self.feff[..],
                    xprev: &mut self.xprev[..],
                    act_id: &mut self.act_id[..],
                    act_side: &mut self.act_side[..],
                    warm_id: &mut self.warm_id[..],
                    warm_side: &mut self.warm_side[..],
                    bstate: &mut self.bstate[..],
                    rnorm: &mut self.rnorm[..],
                    rthr: &mut self.rthr[..],
                    y: &mut self.y[..],
                    rstate: &mut self.rstate[..],
                    slot: &mut self.slot[..],
                    coord_row: &mut self.coord_row[..],
                    sl: &mut self.sl[..],
                    due: &mut self.due[..],
                    hbound: &mut self.hbound[..],
                    hrow: &mut self.hrow[..],
                    rthr_h: &mut self.rthr_h[..],
                    rinv: &mut self.rinv[..],
                    hlow: &mut self.hlow[..],
                    dscale: &mut self.dscale[..],
                    blk: $flat!(mut self.blk),
                },
            )
        }
        fn data(&self) -> QpDataRef<'_> {
            QpDataRef {
                H: $flat!(self.H),
                f: &self.f[..],
                lb: &self.lb[..],
                ub: &self.ub[..],
                A: $flat!(self.A),
                l: &self.l[..],
                u: &self.u[..],
                rho: &self.rho[..],
                row_len: &self.row_len[..],
            }
        }
        fn work(&self) -> WorkRef<'_> {
            WorkRef {
                x: &self.x[..],
                zb: &self.zb[..],
                y: &self.y[..],
                act_id: &self.act_id[..],
                act_side: &self.act_side[..],
                sl: &self.sl[..],
                rnorm: &self.rnorm[..],
            }
        }
    };
}

macro_rules! flat_array {
    (mut $e:expr) => {
        $e.as_flattened_mut()
    };
    ($e:expr) => {
        $e.as_flattened()
    };
}

/// Fixed-size storage for N variables, M rows and a working dimension of capacity W >= N
/// (N plus the number of soft-row slacks one solve may bring in; W = N for hard rows only):
/// plain arrays, no heap. Large (about 8 (3 N^2 + 2 W^2 + N M + 14 M + 5 N + 14 W) bytes): keep it in
/// a `Box`, a static or a long-lived struct.
#[derive(Debug, Clone)]
pub struct ArrayStorage<const N: usize, const M: usize, const W: usize = N> {
    H: [[f64; N]; N],
    f: [f64; N],
    lb: [f64; N],
    ub: [f64; N],
    A: [[f64; N]; M],
    l: [f64; M],
    u: [f64; M],
    rho: [f64; M],
    row_len: [usize; M],
    Jt: [[f64; W]; W],
    R: [[f64; W]; W],
    Li: [[f64; N]; N],
    Hf: [[f64; N]; N],
    fold: [usize; M],
    x: [f64; W],
    d: [f64; W],
    z: [f64; W],
    r: [f64; W],
    uact: [f64; W],
    zb: [f64; N],
    feff: [f64; N],
    xprev: [f64; N],
    act_id: [usize; W],
    act_side: [i8; W],
    warm_id: [usize; W],
    warm_side: [i8; W],
    bstate: [i8; N],
    rnorm: [f64; M],
    rthr: [f64; M],
    y: [f64; M],
    rstate: [i8; M],
    slot: [usize; M],
    coord_row: [usize; W],
    sl: [f64; M],
    due: [usize; M],
    hbound: [f64; N],
    hrow: [f64; M],
    rthr_h: [f64; M],
    rinv: [f64; M],
    hlow: [f64; M],
    dscale: [f64; N],
    blk: [[f64; W]; 4],
}

impl<const N: usize, const M: usize, const W: usize> ArrayStorage<N, M, W> {
    /// Zero data with all bounds infinite and all rows hard.
    pub const fn new() -> Self {
        ArrayStorage {
            H: [[0.0; N]; N],
            f: [0.0; N],
            lb: [f64::NEG_INFINITY; N],
            ub: [f64::INFINITY; N],
            A: [[0.0; N]; M],
            l: [f64::NEG_INFINITY; M],
            u: [f64::INFINITY; M],
            rho: [super::HARD; M],
            row_len: [N; M],
            Jt: [[0.0; W]; W],
            R: [[0.0; W]; W],
            Li: [[0.0; N]; N],
            Hf: [[0.0; N]; N],
            fold: [0; M],
            x: [0.0; W],
            d: [0.0; W],
            z: [0.0; W],
            r: [0.0; W],
            uact: [0.0; W],
            zb: [0.0; N],
            feff: [0.0; N],
            xprev: [0.0; N],
            act_id: [0; W],
            act_side: [0; W],
            warm_id: [0; W],
            warm_side: [0; W],
            bstate: [0; N],
            rnorm: [0.0; M],
            rthr: [0.0; M],
            y: [0.0; M],
            rstate: [0; M],
            slot: [usize::MAX; M],
            coord_row: [0; W],
            sl: [0.0; M],
            due: [0; M],
            hbound: [0.0; N],
            hrow: [0.0; M],
            rthr_h: [0.0; M],
            rinv: [0.0; M],
            hlow: [0.0; M],
            dscale: [0.0; N],
            blk: [[0.0; W]; 4],
        }
    }
}

impl<const N: usize, const M: usize, const W: usize> Default for ArrayStorage<N, M, W> {
    fn default() -> Self {
        Self::new()
    }
}

impl<const N: usize, const M: usize, const W: usize> sealed::Sealed for ArrayStorage<N, M, W> {}

impl<const N: usize, const M: usize, const W: usize> Storage for ArrayStorage<N, M, W> {
    fn n(&self) -> usize {
        N
    }
    fn m(&self) -> usize {
        M
    }
    fn w(&self) -> usize {
        W
    }
    parts_impl!(flat_array);
}

#[cfg(feature = "std")]
pub use vec_storage::VecStorage;

#[cfg(feature = "std")]
mod vec_storage {
    use super::*;
    use std::vec::Vec;

    macro_rules! flat_vec {
        (mut $e:expr) => {
            &mut $e[..]
        };
        ($e:expr) => {
            &$e[..]
        };
    }

    /// Run-time-size storage, allocated once by [`VecStorage::new`] or
    /// [`VecStorage::with_capacity`].
    #[derive(Debug, Clone)]
    pub struct VecStorage {
        n: usize,
        m: usize,
        w: usize,
        H: Vec<f64>,
        f: Vec<f64>,
        lb: Vec<f64>,
        ub: Vec<f64>,
        A: Vec<f64>,
        l: Vec<f64>,
        u: Vec<f64>,
        rho: Vec<f64>,
        row_len: Vec<usize>,
        Jt: Vec<f64>,
        R: Vec<f64>,
        Li: Vec<f64>,
        Hf: Vec<f64>,
        fold: Vec<usize>,
        x: Vec<f64>,
        d: Vec<f64>,
        z: Vec<f64>,
        r: Vec<f64>,
        uact: Vec<f64>,
        zb: Vec<f64>,
        feff: Vec<f64>,
        xprev: Vec<f64>,
        act_id: Vec<usize>,
        act_side: Vec<i8>,
        warm_id: Vec<usize>,
        warm_side: Vec<i8>,
        bstate: Vec<i8>,
        rnorm: Vec<f64>,
        rthr: Vec<f64>,
        y: Vec<f64>,
        rstate: Vec<i8>,
        slot: Vec<usize>,
        coord_row: Vec<usize>,
        sl: Vec<f64>,
        due: Vec<usize>,
        hbound: Vec<f64>,
        hrow: Vec<f64>,
        rthr_h: Vec<f64>,
        rinv: Vec<f64>,
        hlow: Vec<f64>,
        dscale: Vec<f64>,
        blk: Vec<f64>,
    }

    impl VecStorage {
        /// Zero data with all bounds infinite and all rows hard, for n variables and m rows
        /// (working dimension capacity n: enough for hard rows only).
        pub fn new(n: usize, m: usize) -> Self {
            Self::with_capacity(n, m, n)
        }

        /// As [`VecStorage::new`] with working dimension capacity w (n plus the soft-row
        /// slacks one solve may bring in; `QpSolver::new` rejects w < n).
        pub fn with_capacity(n: usize, m: usize, w: usize) -> Self {
            VecStorage {
                n,
                m,
                w,
                H: vec![0.0; n * n],
                f: vec![0.0; n],
                lb: vec![f64::NEG_INFINITY; n],
                ub: vec![f64::INFINITY; n],
                A: vec![0.0; m * n],
                l: vec![f64::NEG_INFINITY; m],
                u: vec![f64::INFINITY; m],
                rho: vec![crate::qp::HARD; m],
                row_len: vec![n; m],
                Jt: vec![0.0; w * w],
                R: vec![0.0; w * w],
                Li: vec![0.0; n * n],
                Hf: vec![0.0; n * n],
                fold: vec![0; m],
                x: vec![0.0; w],
                d: vec![0.0; w],
                z: vec![0.0; w],
                r: vec![0.0; w],
                uact: vec![0.0; w],
                zb: vec![0.0; n],
                feff: vec![0.0; n],
                xprev: vec![0.0; n],
                act_id: vec![0; w],
                act_side: vec![0; w],
                warm_id: vec![0; w],
                warm_side: vec![0; w],
                bstate: vec![0; n],
                rnorm: vec![0.0; m],
                rthr: vec![0.0; m],
                y: vec![0.0; m],
                rstate: vec![0; m],
                slot: vec![usize::MAX; m],
                coord_row: vec![0; w],
                sl: vec![0.0; m],
                due: vec![0; m],
                hbound: vec![0.0; n],
                hrow: vec![0.0; m],
                rthr_h: vec![0.0; m],
                rinv: vec![0.0; m],
                hlow: vec![0.0; m],
                dscale: vec![0.0; n],
                blk: vec![0.0; 4 * w],
            }
        }
    }

    impl sealed::Sealed for VecStorage {}

    impl Storage for VecStorage {
        fn n(&self) -> usize {
            self.n
        }
        fn m(&self) -> usize {
            self.m
        }
        fn w(&self) -> usize {
            self.w
        }
        parts_impl!(flat_vec);
    }
}
