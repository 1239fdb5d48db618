//! Dense kernels of the QP solver on row-major slices (lengths checked by the caller).

/// Dot product with four accumulators (vectorizes).
#[inline]
pub(crate) fn dot(a: &[f64], b: &[f64]) -> f64 {
    let mut s = [0.0f64; 4];
    let ca = a.chunks_exact(4);
    let cb = b.chunks_exact(4);
    let (ra, rb) = (ca.remainder(), cb.remainder());
    for (x, y) in ca.zip(cb) {
        s[0] += x[0] * y[0];
        s[1] += x[1] * y[1];
        s[2] += x[2] * y[2];
        s[3] += x[3] * y[3];
    }
    let mut t = (s[0] + s[2]) + (s[1] + s[3]);
    for (x, y) in ra.iter().zip(rb) {
        t += x * y;
    }
    t
}

/// y += alpha x.
#[inline]
pub(crate) fn axpy(alpha: f64, x: &[f64], y: &mut [f64]) {
    for (yi, xi) in y.iter_mut().zip(x) {
        *yi += alpha * xi;
    }
}

/// Rows j and j+1 of an n-column row-major matrix, mutably.
#[inline]
pub(crate) fn two_rows(mat: &mut [f64], n: usize, j: usize) -> (&mut [f64], &mut [f64]) {
    let (a, b) = mat[j * n..(j + 2) * n].split_at_mut(n);
    (a, b)
}

/// The arithmetic of the dense kernels: [`Plain`] multiplies and adds (the baseline x86-64
/// target has no FMA), [`Fused`] (std on x86-64) uses fused multiply-adds and is only
/// instantiated inside `#[target_feature(enable = "avx2,fma")]` copies of the kernels, which
/// [`dispatch!`] selects when the CPU has both (results differ by rounding only).
trait Arith {
    /// The register tiles of [`cholesky`] are twelve and eight columns wide, those of
    /// [`invert_factor`] eight (else four: two-lane vectors have half the registers' worth of
    /// accumulators).
    const WIDE: bool;
    /// a b + c (fused in [`Fused`]).
    fn madd(a: f64, b: f64, c: f64) -> f64;
    /// y += alpha x.
    fn axpy(alpha: f64, x: &[f64], y: &mut [f64]);
    /// a'b.
    fn dot(a: &[f64], b: &[f64]) -> f64;
    /// o - c'v.
    fn sub4(o: f64, c: [f64; 4], v: [f64; 4]) -> f64;
    /// o + c'v.
    fn add4(o: f64, c: [f64; 4], v: [f64; 4]) -> f64;
    /// The square root (libm's `sqrtsd` is a legacy SSE instruction: amid AVX code it stalls).
    fn sqrt(x: f64) -> f64;
    /// [`solve_tile`] of four rows and C = 4, 8 or 12 columns in vector registers, true if
    /// this arithmetic has such a kernel (else nothing is done). `d` is the factored diagonal
    /// block (d[4 q + r] = U[k+q][k+r]).
    ///
    /// # Safety
    ///
    /// H and U have at least n * n entries, k + 4 <= n and j + C <= n.
    #[inline(always)]
    #[allow(unsafe_code)]
    unsafe fn solve_tile4<const C: usize>(
        _H: &[f64],
        _U: &mut [f64],
        _n: usize,
        _k: usize,
        _j: usize,
        _d: &[f64; 16],
        _bad: &mut bool,
    ) -> bool {
        false
    }
    /// x[r][c] = h[c][r] - a[r][c]: a 4 x 4 block of four rows of H read transposed, minus a
    /// register tile, and `bad` set if some entry of the block is beyond
    /// [`crate::qp::INFINITY`] ([`any_beyond`]).
    #[inline(always)]
    fn sub_transposed(h: [&[f64; 4]; 4], a: [[f64; 4]; 4], bad: &mut bool) -> [[f64; 4]; 4] {
        for row in h {
            *bad |= any_beyond(row);
        }
        core::array::from_fn(|r| core::array::from_fn(|c| h[c][r] - a[r][c]))
    }
}

/// Separate multiplies and adds, in the order of the plain kernels ([`dot`], [`axpy`]).
struct Plain;

impl Arith for Plain {
    const WIDE: bool = false;
    #[inline(always)]
    fn madd(a: f64, b: f64, c: f64) -> f64 {
        a * b + c
    }
    #[inline(always)]
    fn axpy(alpha: f64, x: &[f64], y: &mut [f64]) {
        axpy(alpha, x, y);
    }
    #[inline(always)]
    fn dot(a: &[f64], b: &[f64]) -> f64 {
        dot(a, b)
    }
    #[inline(always)]
    fn sub4(o: f64, c: [f64; 4], v: [f64; 4]) -> f64 {
        o - ((c[0] * v[0] + c[1] * v[1]) + (c[2] * v[2] + c[3] * v[3]))
    }
    #[inline(always)]
    fn add4(o: f64, c: [f64; 4], v: [f64; 4]) -> f64 {
        o + ((c[0] * v[0] + c[1] * v[1]) + (c[2] * v[2] + c[3] * v[3]))
    }
    #[inline(always)]
    fn sqrt(x: f64) -> f64 {
        libm::sqrt(x)
    }
}

/// Fused multiply-adds (four-wide loops for AVX2; eight accumulators in dot products).
#[cfg(all(feature = "std", target_arch = "x86_64"))]
struct Fused;

#[cfg(all(feature = "std", target_arch = "x86_64"))]
impl Arith for Fused {
    const WIDE: bool = true;
    #[inline(always)]
    fn madd(a: f64, b: f64, c: f64) -> f64 {
        a.mul_add(b, c)
    }
    #[inline(always)]
    fn axpy(alpha: f64, x: &[f64], y: &mut [f64]) {
        for (yi, xi) in y.iter_mut().zip(x) {
            *yi = alpha.mul_add(*xi, *yi);
        }
    }
    #[inline(always)]
    fn dot(a: &[f64], b: &[f64]) -> f64 {
        let mut s = [0.0f64; 8];
        let ca = a.chunks_exact(8);
        let cb = b.chunks_exact(8);
        let (ra, rb) = (ca.remainder(), cb.remainder());
        for (x, y) in ca.zip(cb) {
            for k in 0..8 {
                s[k] = x[k].mul_add(y[k], s[k]);
            }
        }
        let mut t = ((s[0] + s[4]) + (s[1] + s[5])) + ((s[2] + s[6]) + (s[3] + s[7]));
        for (x, y) in ra.iter().zip(rb) {
            t = x.mul_add(*y, t);
        }
        t
    }
    #[inline(always)]
    fn sub4(o: f64, c: [f64; 4], v: [f64; 4]) -> f64 {
        (-c[3]).mul_add(
            v[3],
            (-c[2]).mul_add(v[2], (-c[1]).mul_add(v[1], (-c[0]).mul_add(v[0], o))),
        )
    }
    #[inline(always)]
    fn add4(o: f64, c: [f64; 4], v: [f64; 4]) -> f64 {
        c[3].mul_add(
            v[3],
            c[2].mul_add(v[2], c[1].mul_add(v[1], c[0].mul_add(v[0], o))),
        )
    }
    #[inline(always)]
    fn sqrt(x: f64) -> f64 {
        x.sqrt()
    }
    #[inline(always)]
    #[allow(unsafe_code)]
    unsafe fn solve_tile4<const C: usize>(
        H: &[f64],
        U: &mut [f64],
        n: usize,
        k: usize,
        j: usize,
        d: &[f64; 16],
        bad: &mut bool,
    ) -> bool {
        use core::arch::x86_64::{
            __m256d, _mm256_fmadd_pd, _mm256_loadu_pd, _mm256_movemask_pd, _mm256_mul_pd,
            _mm256_or_pd, _mm256_set1_pd, _mm256_setzero_pd, _mm256_storeu_pd, _mm256_sub_pd,
        };
        if !C.is_multiple_of(4) || C > 12 {
            return false;
        }
        let (h, u) = (H.as_ptr(), U.as_mut_ptr());
        // SAFETY: `Fused` is only instantiated inside the `avx2,fma` copies of the kernels,
        // which `dispatch!` runs only on CPUs with both. The reads of H are of rows
        // j..j+C < n, columns k..k+4 <= n; those of U of rows ..k, columns k..k+4 and
        // j..j+C; the writes of rows k..k+4 <= n, columns j..j+C <= n: all below n * n
        // (the caller's contract). Raw pointers, not slices: the bounds checks of the
        // slices' rows are a fifth of the tile (LLVM does not see that they are the same
        // check).
        unsafe {
            // H's block transposed, x[r][b] = H[j + 4b..][k + r], read before the products
            // while the registers are free; the check's lanes collected in one mask.
            let mut beyond = _mm256_setzero_pd();
            let mut x = [[_mm256_setzero_pd(); 3]; 4];
            for b in 0..C / 4 {
                let r: [__m256d; 4] =
                    core::array::from_fn(|i| _mm256_loadu_pd(h.add((j + 4 * b + i) * n + k)));
                for v in r {
                    beyond = _mm256_or_pd(beyond, beyond_infinity(v));
                }
                for (xr, t) in x.iter_mut().zip(transpose4(r)) {
                    xr[b] = t;
                }
            }
            *bad |= _mm256_movemask_pd(beyond) != 0;
            // On the stack across the loop (else the register allocator spills accumulators
            // inside it).
            let mut x = core::hint::black_box(x);
            // The products of rows ..k (the generic tile: its loop keeps the accumulators in
            // registers, one written with intrinsics spills one of them).
            let acc = tile::<Self, 4, C>(U, n, k, U, n, j, 0, k);
            let acc: [[__m256d; 3]; 4] = core::array::from_fn(|r| {
                core::array::from_fn(|b| {
                    if b < C / 4 {
                        _mm256_loadu_pd(acc[r][4 * b..].as_ptr())
                    } else {
                        _mm256_setzero_pd()
                    }
                })
            });
            // Minus the products, then the substitution of [`solve_tile`] (same order).
            for r in 0..4 {
                for b in 0..C / 4 {
                    x[r][b] = _mm256_sub_pd(x[r][b], acc[r][b]);
                }
                for q in 0..r {
                    let m = _mm256_set1_pd(-d[4 * q + r]);
                    for b in 0..C / 4 {
                        x[r][b] = _mm256_fmadd_pd(m, x[q][b], x[r][b]);
                    }
                }
                let s = _mm256_set1_pd(d[4 * r + r]);
                for b in 0..C / 4 {
                    x[r][b] = _mm256_mul_pd(x[r][b], s);
                    _mm256_storeu_pd(u.add((k + r) * n + j + 4 * b), x[r][b]);
                }
            }
        }
        true
    }
    #[inline(always)]
    #[allow(unsafe_code)]
    fn sub_transposed(h: [&[f64; 4]; 4], a: [[f64; 4]; 4], bad: &mut bool) -> [[f64; 4]; 4] {
        use core::arch::x86_64::{
            _mm256_loadu_pd, _mm256_movemask_pd, _mm256_or_pd, _mm256_storeu_pd, _mm256_sub_pd,
        };
        let mut x = [[0.0f64; 4]; 4];
        // SAFETY: `Fused` is only instantiated inside the `avx2,fma` copies of the kernels,
        // which `dispatch!` runs only on CPUs with both (the intrinsics need AVX); the loads
        // and stores are of whole arrays of four. Intrinsics are the only way: from the safe
        // form above LLVM emits four scalar loads and stores per column (a sixth of the
        // factorization at n = 60) and packs the sixteen comparisons of the check to bytes.
        unsafe {
            let r = h.map(|h| _mm256_loadu_pd(h.as_ptr()));
            let m = _mm256_or_pd(
                _mm256_or_pd(beyond_infinity(r[0]), beyond_infinity(r[1])),
                _mm256_or_pd(beyond_infinity(r[2]), beyond_infinity(r[3])),
            );
            *bad |= _mm256_movemask_pd(m) != 0;
            for (xr, (c, a)) in x.iter_mut().zip(transpose4(r).into_iter().zip(a)) {
                let v = _mm256_sub_pd(c, _mm256_loadu_pd(a.as_ptr()));
                _mm256_storeu_pd(xr.as_mut_ptr(), v);
            }
        }
        x
    }
}

/// All ones in the lanes of v beyond [`crate::qp::INFINITY`], |v| >= INFINITY or NaN (not
/// less than, unordered): [`below_infinity`] on four lanes.
#[cfg(all(feature = "std", target_arch = "x86_64"))]
#[inline(always)]
#[allow(unsafe_code)]
fn beyond_infinity(v: core::arch::x86_64::__m256d) -> core::arch::x86_64::__m256d {
    use core::arch::x86_64::{
        _CMP_NLT_UQ, _mm256_and_pd, _mm256_castsi256_pd, _mm256_cmp_pd, _mm256_set1_epi64x,
        _mm256_set1_pd,
    };
    // SAFETY: only inlined into the `avx2,fma` copies of the kernels (see `Fused`).
    unsafe {
        let abs = _mm256_and_pd(v, _mm256_castsi256_pd(_mm256_set1_epi64x(i64::MAX)));
        _mm256_cmp_pd::<_CMP_NLT_UQ>(abs, _mm256_set1_pd(crate::qp::INFINITY))
    }
}

/// The rows of a 4 x 4 block transposed (its columns).
#[cfg(all(feature = "std", target_arch = "x86_64"))]
#[inline(always)]
#[allow(unsafe_code)]
fn transpose4(r: [core::arch::x86_64::__m256d; 4]) -> [core::arch::x86_64::__m256d; 4] {
    use core::arch::x86_64::{_mm256_permute2f128_pd, _mm256_unpackhi_pd, _mm256_unpacklo_pd};
    // SAFETY: only inlined into the `avx2,fma` copies of the kernels (see `Fused`).
    unsafe {
        // (r0[0] r1[0] r0[2] r1[2]), (r0[1] r1[1] r0[3] r1[3]) and the same of r2, r3.
        let t0 = _mm256_unpacklo_pd(r[0], r[1]);
        let t1 = _mm256_unpackhi_pd(r[0], r[1]);
        let t2 = _mm256_unpacklo_pd(r[2], r[3]);
        let t3 = _mm256_unpackhi_pd(r[2], r[3]);
        [
            _mm256_permute2f128_pd::<0x20>(t0, t2),
            _mm256_permute2f128_pd::<0x20>(t1, t3),
            _mm256_permute2f128_pd::<0x31>(t0, t2),
            _mm256_permute2f128_pd::<0x31>(t1, t3),
        ]
    }
}

/// The CPU has AVX2 and FMA (detected once by std, then a cached load).
#[cfg(all(feature = "std", target_arch = "x86_64"))]
#[inline]
fn fused() -> bool {
    std::is_x86_feature_detected!("avx2") && std::is_x86_feature_detected!("fma")
}

/// A kernel `$name` running the generic body `$body` with [`Plain`] arithmetic, or with
/// [`Fused`] arithmetic in an AVX2+FMA copy `$fused` when [`fused`] holds.
macro_rules! dispatch {
    ($(#[$doc:meta])* fn $name:ident / $fused:ident ($($arg:ident: $ty:ty),* $(,)?) $(-> $ret:ty)? = $body:ident;) => {
        $(#[$doc])*
        #[allow(unsafe_code)]
        pub(crate) fn $name($($arg: $ty),*) $(-> $ret)? {
            #[cfg(all(feature = "std", target_arch = "x86_64"))]
            if fused() {
                // SAFETY: the CPU supports AVX2 and FMA, the target features of `$fused`
                // (checked just above).
                return unsafe { $fused($($arg),*) };
            }
            $body::<Plain>($($arg),*)
        }

        #[cfg(all(feature = "std", target_arch = "x86_64"))]
        #[target_feature(enable = "avx2,fma")]
        fn $fused($($arg: $ty),*) $(-> $ret)? {
            $body::<Fused>($($arg),*)
        }
    };
}

/// A pivot below -NEGATIVE_PIVOT times the largest diagonal entry means H is indefinite.
const NEGATIVE_PIVOT: f64 = 1e-8;

/// Outcome of the factorization.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Factor {
    Ok,
    NotConvex,
    Singular,
}

/// L^-1 of H + shift I = LL' into `out` (row-major with row stride `ld >= n`, lower
/// triangle; columns i+1..n of row i zeroed) and L^-T into `U` (n x n, zero below the
/// diagonal; it holds L' on the way: [`invert_factor`]), reading the lower triangle of H;
/// `tmp` has length n.
pub(crate) fn cholesky_inverse(
    H: &[f64],
    shift: f64,
    n: usize,
    ld: usize,
    out: &mut [f64],
    U: &mut [f64],
    tmp: &mut [f64],
    pivot_tol: f64,
) -> Factor {
    let factor = cholesky(H, shift, n, U, pivot_tol);
    if factor == Factor::Ok {
        invert_factor(U, n, ld, out, tmp);
    }
    factor
}

/// H + shift I = LL': L' into `U` (n x n row-major upper triangle, with the reciprocals
/// 1/L_jj on its diagonal: the solves multiply; below the diagonal U is neither written nor
/// read), reading the lower triangle of H.
pub(crate) fn cholesky(H: &[f64], shift: f64, n: usize, U: &mut [f64], pivot_tol: f64) -> Factor {
    cholesky_checked(H, shift, n, U, pivot_tol).0
}

dispatch! {
    /// [`cholesky`], and whether every entry of H it read is finite in the sense of
    /// [`crate::qp::INFINITY`] (false for NaN): with [`Factor::Ok`], every entry of H's lower
    /// triangle was read once, so the solver needs no separate pass to validate H (after a
    /// failed pivot the entries beyond it were not read).
    fn cholesky_checked / cholesky_checked_fused(H: &[f64], shift: f64, n: usize, U: &mut [f64], pivot_tol: f64) -> (Factor, bool) = cholesky_in;
}

/// Some entry of the block is not finite in the sense of [`crate::qp::INFINITY`] (NaN
/// included): the check of [`cholesky_checked`], branch-free.
#[inline(always)]
fn any_beyond<const L: usize>(h: &[f64; L]) -> bool {
    h.iter().fold(false, |bad, &v| bad | !below_infinity(v))
}

/// |v| < [`crate::qp::INFINITY`] (false for NaN).
#[inline(always)]
fn below_infinity(v: f64) -> bool {
    v.abs() < crate::qp::INFINITY
}

dispatch! {
    /// L^-1 into `out` (row-major with row stride `ld >= n`, lower triangle; columns i+1..n
    /// of row i zeroed) from L' in `U` ([`cholesky`]), and L^-T into `U` (n x n row-major,
    /// zero below the diagonal: the transpose of out's rows); `tmp` (length n) is not used.
    fn invert_factor / invert_factor_fused(U: &mut [f64], n: usize, ld: usize, out: &mut [f64], tmp: &mut [f64]) = invert_factor_in;
}

dispatch! {
    /// y = L^-1 y in place, with L' in `U` (n x n, [`cholesky`]); the leading zeros of y are
    /// skipped.
    fn forward_solve / forward_solve_fused(U: &[f64], n: usize, y: &mut [f64]) = forward_solve_in;
}

dispatch! {
    /// y = L^-T y in place, with L' in `U` (n x n, [`cholesky`]).
    fn back_solve / back_solve_fused(U: &[f64], n: usize, y: &mut [f64]) = back_solve_in;
}

/// Rows per block of [`cholesky`] and [`invert_factor`] (the rows of their register tiles;
/// six measured no better at n = 180 and worse at n = 60).
const BLOCK: usize = 4;

/// `$f::<M, R>(args)` with the const R = `$kb` (1 ..= [`BLOCK`]).
macro_rules! by_rows {
    ($kb:expr, $f:ident::<$M:ident>($($a:expr),*)) => {
        match $kb {
            4 => $f::<$M, 4>($($a),*),
            3 => $f::<$M, 3>($($a),*),
            2 => $f::<$M, 2>($($a),*),
            _ => $f::<$M, 1>($($a),*),
        }
    };
}

/// acc[r][c] = sum_t A[t][ai + r] B[t][bj + c] over t in t0..t1, for row-major A and B with
/// row strides lda and ldb: the register tile of [`cholesky`] and [`invert_factor`] (R rows
/// times C columns of accumulators; each step loads C entries of B and broadcasts R of A).
#[inline(always)]
fn tile<M: Arith, const R: usize, const C: usize>(
    A: &[f64],
    lda: usize,
    ai: usize,
    B: &[f64],
    ldb: usize,
    bj: usize,
    t0: usize,
    t1: usize,
) -> [[f64; C]; R] {
    let mut acc = [[0.0f64; C]; R];
    // Whole rows (exact chunks): the column ranges' bounds checks are loop-invariant.
    let rows_a = A[t0 * lda..t1 * lda].chunks_exact(lda);
    let rows_b = B[t0 * ldb..t1 * ldb].chunks_exact(ldb);
    for (ra, rb) in rows_a.zip(rows_b) {
        let a = &ra[ai..ai + R];
        let b = &rb[bj..bj + C];
        for r in 0..R {
            for c in 0..C {
                acc[r][c] = M::madd(a[r], b[c], acc[r][c]);
            }
        }
    }
    acc
}

/// x[r][c] = H[j + c][k + r] - acc[r][c] for c in from..C: the lower triangle of H read
/// transposed, minus a tile (4 x 4 blocks by [`Arith::sub_transposed`], the rest one entry
/// at a time).
#[inline(always)]
fn sub_block<M: Arith, const R: usize, const C: usize>(
    H: &[f64],
    n: usize,
    k: usize,
    j: usize,
    acc: &[[f64; C]; R],
    x: &mut [[f64; C]; R],
    from: usize,
    bad: &mut bool,
) {
    let mut c = from;
    if R == 4 {
        // Rows j.. of H from column k: one bounds check for the tile, the rows' checks
        // are the same loop-invariant one.
        let rows = &H[j * n..(j + C) * n];
        while c + 4 <= C {
            let h: [&[f64; 4]; 4] = core::array::from_fn(|i| {
                let row = &rows[(c + i) * n..(c + i + 1) * n];
                row[k..k + 4].try_into().unwrap_or(&[0.0; 4])
            });
            let a: [[f64; 4]; 4] =
                core::array::from_fn(|r| core::array::from_fn(|i| acc[r][c + i]));
            let v = M::sub_transposed(h, a, bad);
            for r in 0..4 {
                x[r][c..c + 4].copy_from_slice(&v[r]);
            }
            c += 4;
        }
    }
    while c < C {
        let h = &H[(j + c) * n + k..(j + c) * n + k + R];
        for r in 0..R {
            x[r][c] = h[r] - acc[r][c];
            *bad |= !below_infinity(h[r]);
        }
        c += 1;
    }
}

/// Rows k..k+R of U, columns j..j+C, final: minus the tile of rows ..k, then the
/// substitution with the factored diagonal block `d` (d[q][r] = U[k+q][k+r], 1/L on its
/// diagonal) while the tile is in registers (each entry is loaded and stored once).
#[inline(always)]
fn solve_tile<M: Arith, const R: usize, const C: usize>(
    H: &[f64],
    U: &mut [f64],
    n: usize,
    k: usize,
    j: usize,
    d: &[[f64; R]; R],
    bad: &mut bool,
) {
    if let Ok(d4) = <&[f64; 16]>::try_from(d.as_flattened()) {
        // SAFETY: the lengths are checked by `cholesky_in`, k + R <= n and j + C <= n by
        // its loops, and R = 4 (d has 16 entries).
        #[allow(unsafe_code)]
        if unsafe { M::solve_tile4::<C>(H, U, n, k, j, d4, bad) } {
            return;
        }
    }
    let acc = tile::<M, R, C>(U, n, k, U, n, j, 0, k);
    let mut x = [[0.0f64; C]; R];
    sub_block::<M, R, C>(H, n, k, j, &acc, &mut x, 0, bad);
    for r in 0..R {
        for q in 0..r {
            for c in 0..C {
                x[r][c] = M::madd(-d[q][r], x[q][c], x[r][c]);
            }
        }
        for c in 0..C {
            x[r][c] *= d[r][r];
        }
    }
    for (r, xr) in x.iter().enumerate() {
        U[(k + r) * n + j..(k + r) * n + j + C].copy_from_slice(xr);
    }
}

/// Rows k..k+rows of U, columns from..n, final, one entry at a time (the same operations in
/// the same order as [`solve_tile`]): after a pivot failure in row k+rows of the block, so
/// that the rows before the failing one are the factor's.
#[inline(never)]
fn solve_columns<M: Arith, const R: usize>(
    H: &[f64],
    U: &mut [f64],
    n: usize,
    k: usize,
    rows: usize,
    from: usize,
    d: &[[f64; R]; R],
) {
    for j in from..n {
        for r in 0..rows.min(R) {
            let mut acc = 0.0;
            for t in 0..k {
                acc = M::madd(U[t * n + k + r], U[t * n + j], acc);
            }
            let mut x = H[j * n + k + r] - acc;
            for (q, dq) in d.iter().enumerate().take(r) {
                x = M::madd(-dq[r], U[(k + q) * n + j], x);
            }
            U[(k + r) * n + j] = x * d[r][r];
        }
    }
}

/// Rows k..k+R of U, columns k..k+C (C >= R: the diagonal block and the first C - R columns
/// right of it), final: minus the tile of rows ..k (one tile of C columns: the diagonal
/// block alone would be a few serial chains of fused multiply-adds), then factored in
/// registers row by row (pivots in order: a failure is found at its column, and the rows
/// before it are completed to n by [`solve_columns`]). The factored diagonal block.
#[inline(always)]
fn factor_head<M: Arith, const R: usize, const C: usize>(
    H: &[f64],
    shift: f64,
    U: &mut [f64],
    n: usize,
    k: usize,
    pivot_tol: f64,
    bad: &mut bool,
) -> Result<[[f64; R]; R], Factor> {
    let acc = tile::<M, R, C>(U, n, k, U, n, k, 0, k);
    // The entries below the diagonal are not needed, which leaves LLVM a ragged set of
    // lanes it vectorizes badly (scalar multiply-adds and shuffles in the loop); kept (in a
    // register or the stack), they vectorize as the other tiles do.
    let acc = core::hint::black_box(acc);
    let mut x = [[0.0f64; C]; R];
    for c in 0..R {
        let h = &H[(k + c) * n + k..(k + c) * n + k + c + 1];
        for r in 0..=c {
            let v = if r == c { h[r] + shift } else { h[r] };
            x[r][c] = v - acc[r][c];
            *bad |= !below_infinity(h[r]);
        }
    }
    sub_block::<M, R, C>(H, n, k, k, &acc, &mut x, R, bad);
    let mut d = [[0.0f64; R]; R];
    // One pivot at a time (R <= BLOCK = 4), each row with a constant index (the loops over
    // its columns unrolled, the block in registers: with the pivot a loop variable LLVM
    // keeps the block on the stack and loops over it).
    pivot::<M, R, C, 0>(H, shift, U, n, k, pivot_tol, &mut x, &mut d)?;
    pivot::<M, R, C, 1>(H, shift, U, n, k, pivot_tol, &mut x, &mut d)?;
    pivot::<M, R, C, 2>(H, shift, U, n, k, pivot_tol, &mut x, &mut d)?;
    pivot::<M, R, C, 3>(H, shift, U, n, k, pivot_tol, &mut x, &mut d)?;
    for (r, xr) in x.iter().enumerate() {
        U[(k + r) * n + k + r..(k + r) * n + k + C].copy_from_slice(&xr[r..]);
    }
    Ok(d)
}

/// Row P of the block of [`factor_head`] (nothing if P >= R): minus the rows above it times
/// their entries in column P, then the pivot s = x[P][P] tested and the row scaled by
/// 1/sqrt(s) (which is left on the diagonal); on a pivot failure the rows before P are
/// stored and completed ([`pivot_failure`]).
#[inline(always)]
fn pivot<M: Arith, const R: usize, const C: usize, const P: usize>(
    H: &[f64],
    shift: f64,
    U: &mut [f64],
    n: usize,
    k: usize,
    pivot_tol: f64,
    x: &mut [[f64; C]; R],
    d: &mut [[f64; R]; R],
) -> Result<(), Factor> {
    if P >= R {
        return Ok(());
    }
    let (above, rest) = x.split_at_mut(P);
    let xp = &mut rest[0];
    for xq in above.iter() {
        let a = -xq[P];
        for c in P..C {
            xp[c] = M::madd(a, xq[c], xp[c]);
        }
    }
    let hii = H[(k + P) * n + k + P] + shift;
    let s = xp[P];
    if s <= pivot_tol * hii.abs() || s.is_nan() {
        return Err(pivot_failure::<M, R, C>(H, shift, U, n, k, P, s, hii, x, d));
    }
    // sqrt(s) / s: the square root and the division run side by side, not one after the
    // other (both are long, and every later pivot waits on this one); a subnormal s
    // (1/s = inf) takes the serial form.
    let inv = M::sqrt(s) * (1.0 / s);
    let inv = if inv.is_finite() {
        inv
    } else {
        1.0 / M::sqrt(s)
    };
    xp[P] = inv;
    for v in &mut xp[P + 1..] {
        *v *= inv;
    }
    d[P][P..].copy_from_slice(&xp[P..R]);
    Ok(())
}

/// The outcome of a pivot failure in row p of the block of [`factor_head`] (pivot s, H's
/// diagonal entry plus the shift hii), with the rows before it stored and completed to n by
/// [`solve_columns`] (they are the factor's).
#[cold]
#[inline(never)]
fn pivot_failure<M: Arith, const R: usize, const C: usize>(
    H: &[f64],
    shift: f64,
    U: &mut [f64],
    n: usize,
    k: usize,
    p: usize,
    s: f64,
    hii: f64,
    x: &[[f64; C]; R],
    d: &[[f64; R]; R],
) -> Factor {
    for (r, xr) in x.iter().enumerate().take(p) {
        U[(k + r) * n + k + r..(k + r) * n + k + C].copy_from_slice(&xr[r..]);
    }
    solve_columns::<M, R>(H, U, n, k, p, k + C, d);
    let scale = (0..n).fold(0.0f64, |a, i| a.max(H[i * n + i].abs() + shift));
    // Rounding leaves pivots of a semidefinite H at about -n eps |H|: only a clearly
    // negative pivot proves indefiniteness.
    if s < -NEGATIVE_PIVOT * scale || hii < 0.0 {
        Factor::NotConvex
    } else {
        Factor::Singular
    }
}

/// Rows k..k+R of U (R = the block's rows), final: the lower triangle of H transposed (plus
/// the shift on the diagonal) minus the updates of rows ..k, the first tile with the
/// diagonal block factored ([`factor_head`]), then tiles of C = 12 and 8 (4) columns, then
/// single columns, each updated and solved with the diagonal block at once.
#[inline(always)]
fn factor_rows<M: Arith, const R: usize>(
    H: &[f64],
    shift: f64,
    U: &mut [f64],
    n: usize,
    k: usize,
    pivot_tol: f64,
    bad: &mut bool,
) -> Factor {
    // The first tile: 12, 8 or 4 columns (R in the last block when fewer than 4 are left).
    let cols = n - k;
    let head = if M::WIDE && cols >= 12 {
        (
            12,
            factor_head::<M, R, 12>(H, shift, U, n, k, pivot_tol, bad),
        )
    } else if M::WIDE && cols >= 8 {
        (8, factor_head::<M, R, 8>(H, shift, U, n, k, pivot_tol, bad))
    } else if cols >= 4 {
        (4, factor_head::<M, R, 4>(H, shift, U, n, k, pivot_tol, bad))
    } else {
        (R, factor_head::<M, R, R>(H, shift, U, n, k, pivot_tol, bad))
    };
    let (mut j, d) = match head {
        (c, Ok(d)) => (k + c, d),
        (_, Err(f)) => return f,
    };
    if M::WIDE {
        while j + 12 <= n {
            solve_tile::<M, R, 12>(H, U, n, k, j, &d, bad);
            j += 12;
        }
        while j + 8 <= n {
            solve_tile::<M, R, 8>(H, U, n, k, j, &d, bad);
            j += 8;
        }
    }
    while j + 4 <= n {
        solve_tile::<M, R, 4>(H, U, n, k, j, &d, bad);
        j += 4;
    }
    while j < n {
        solve_tile::<M, R, 1>(H, U, n, k, j, &d, bad);
        j += 1;
    }
    Factor::Ok
}

/// The body of [`cholesky`].
#[inline(always)]
fn cholesky_in<M: Arith>(
    H: &[f64],
    shift: f64,
    n: usize,
    U: &mut [f64],
    pivot_tol: f64,
) -> (Factor, bool) {
    // Left-looking Cholesky by blocks of rows of U = L' (row-major upper triangle; below
    // its diagonal U is neither written nor read): rows K = k..k+kb are set to
    // H[k..][K]' - U[..k][K]' U[..k][k..] in register tiles that run over the whole depth k
    // (an entry is loaded and stored once for all the rows above it, not once per panel),
    // the diagonal block is factored, and each tile is solved with it before it is stored.
    // The contract of the vector kernels ([`Arith::solve_tile4`]). The solver's storage
    // always holds n x n: shorter slices are a caller's bug, reported as a failed pivot
    // rather than a panic on the per-tick path.
    if !n
        .checked_mul(n)
        .is_some_and(|nn| nn <= H.len() && nn <= U.len())
    {
        debug_assert!(false, "cholesky: H or U shorter than n x n");
        return (Factor::Singular, false);
    }
    let mut k = 0;
    let mut bad = false;
    while k < n {
        let kb = (n - k).min(BLOCK);
        let f = by_rows!(kb, factor_rows::<M>(H, shift, U, n, k, pivot_tol, &mut bad));
        if f != Factor::Ok {
            return (f, !bad);
        }
        k += kb;
    }
    (Factor::Ok, !bad)
}

/// Rows i0..i0+R of L^-1 into `out` (rows ..i0 done) from L' in U: T = L[I][..i0]
/// L^-1[..i0][..i0] in register tiles of C columns (L^-1[k][j..] is zero for k < j: the tile
/// of columns j.. runs over k in j..i0), then X = -L_II^-1 T by substitution over the R rows,
/// the diagonal block L_II^-1 and the zeros right of it.
#[inline(always)]
fn invert_rows<M: Arith, const R: usize>(
    U: &mut [f64],
    n: usize,
    ld: usize,
    out: &mut [f64],
    i0: usize,
) {
    let (done, rows) = out.split_at_mut(i0 * ld);
    invert_rows_of::<M, R>(U, n, ld, done, rows, i0);
    // U becomes L^-T: columns i0..i0+R of rows ..i0+R (rows I of L, no longer needed) :=
    // rows I of L^-1 transposed, and rows I of U are zeroed below the diagonal (contiguous
    // stores; U's rows below I are not written).
    for j in 0..i0 {
        let dst = &mut U[j * n + i0..j * n + i0 + R];
        for (r, v) in dst.iter_mut().enumerate() {
            *v = rows[r * ld + j];
        }
    }
    for r in 0..R {
        let j = i0 + r;
        let row = &mut U[j * n..j * n + i0 + R];
        row[..j].fill(0.0);
        for t in r..R {
            row[i0 + t] = rows[t * ld + j];
        }
    }
}

/// Rows i0..i0+R of L^-1 (see [`invert_rows`]) into `rows`, the rows before them in `done`.
#[inline(always)]
fn invert_rows_of<M: Arith, const R: usize>(
    U: &[f64],
    n: usize,
    ld: usize,
    done: &[f64],
    rows: &mut [f64],
    i0: usize,
) {
    let mut j = 0;
    if M::WIDE {
        while j + 8 <= i0 {
            invert_tile::<M, R, 8>(U, n, ld, done, rows, i0, j);
            j += 8;
        }
    }
    while j + 4 <= i0 {
        invert_tile::<M, R, 4>(U, n, ld, done, rows, i0, j);
        j += 4;
    }
    while j < i0 {
        invert_tile::<M, R, 1>(U, n, ld, done, rows, i0, j);
        j += 1;
    }
    for r in 0..R {
        // L[i0 + r][i0 + s] = U[i0 + s][i0 + r]; U's diagonal holds 1/L[i][i].
        let inv = U[(i0 + r) * n + i0 + r];
        let (above, rest) = rows.split_at_mut(r * ld);
        let row = &mut rest[..n];
        // T is zero in the diagonal block (L^-1[k][i0..] = 0 for k < i0).
        row[i0..i0 + r].fill(0.0);
        for s in 0..r {
            let lrs = U[(i0 + s) * n + i0 + r];
            M::axpy(lrs, &above[s * ld..s * ld + i0 + r], &mut row[..i0 + r]);
        }
        for v in &mut row[..i0 + r] {
            *v *= -inv;
        }
        row[i0 + r] = inv;
        row[i0 + r + 1..].fill(0.0);
    }
}

/// Columns j..j+C of T in rows i0..i0+R of `rows` (see [`invert_rows`]).
#[inline(always)]
fn invert_tile<M: Arith, const R: usize, const C: usize>(
    U: &[f64],
    n: usize,
    ld: usize,
    done: &[f64],
    rows: &mut [f64],
    i0: usize,
    j: usize,
) {
    let acc = tile::<M, R, C>(U, n, i0, done, ld, j, j, i0);
    for (r, a) in acc.iter().enumerate() {
        rows[r * ld + j..r * ld + j + C].copy_from_slice(a);
    }
}

/// The body of [`invert_factor`].
#[inline(always)]
fn invert_factor_in<M: Arith>(
    U: &mut [f64],
    n: usize,
    ld: usize,
    out: &mut [f64],
    _tmp: &mut [f64],
) {
    // Blocks of rows of L^-1, top down: L^-1[I][..i0] = -L_II^-1 L[I][..i0] L^-1[..i0][..i0]
    // with L[I][k] = U[k][I] (contiguous entries of U's row k).
    let mut i0 = 0;
    while i0 < n {
        let kb = (n - i0).min(BLOCK);
        by_rows!(kb, invert_rows::<M>(U, n, ld, out, i0));
        i0 += kb;
    }
}

#[cfg(any(test, feature = "bench-kernels"))]
mod previous;

#[cfg(any(test, feature = "bench-kernels"))]
use previous::{
    cholesky_in as previous_cholesky_in, invert_factor_in as previous_invert_factor_in,
};

#[cfg(any(test, feature = "bench-kernels"))]
dispatch! {
    /// The previous [`cholesky`] (see [`previous`]).
    fn previous_cholesky / previous_cholesky_fused(H: &[f64], shift: f64, n: usize, U: &mut [f64], pivot_tol: f64) -> Factor = previous_cholesky_in;
}

#[cfg(any(test, feature = "bench-kernels"))]
dispatch! {
    /// The previous [`invert_factor`] (see [`previous`]).
    fn previous_invert_factor / previous_invert_factor_fused(U: &mut [f64], n: usize, ld: usize, out: &mut [f64], tmp: &mut [f64]) = previous_invert_factor_in;
}

/// Entry points of the kernel bench (`benches/linalg.rs`, feature `bench-kernels`): the
/// factorization and inverse factor, current and previous, dispatched or plain.
#[cfg(feature = "bench-kernels")]
pub mod bench {
    use super::{Factor, Plain, previous};

    /// Which kernel runs.
    #[derive(Debug, Clone, Copy, PartialEq, Eq)]
    pub enum Kernel {
        /// The current kernel, AVX2+FMA copy where the CPU has them.
        Dispatched,
        /// The current kernel, baseline x86-64 arithmetic.
        Plain,
        /// The replaced kernel, AVX2+FMA copy where the CPU has them.
        PreviousDispatched,
        /// The replaced kernel, baseline arithmetic.
        PreviousPlain,
    }

    /// H = LL' (lower triangle of H read): L' into `U` (n x n); true if H is positive
    /// definite.
    pub fn cholesky(H: &[f64], n: usize, U: &mut [f64], kernel: Kernel) -> bool {
        let f = match kernel {
            Kernel::Dispatched => super::cholesky(H, 0.0, n, U, 1e-14),
            Kernel::Plain => super::cholesky_in::<Plain>(H, 0.0, n, U, 1e-14).0,
            Kernel::PreviousDispatched => super::previous_cholesky(H, 0.0, n, U, 1e-14),
            Kernel::PreviousPlain => previous::cholesky_in::<Plain>(H, 0.0, n, U, 1e-14),
        };
        f == Factor::Ok
    }

    /// L^-1 into `out` (row stride ld) and L^-T into U from the factor of [`cholesky`] in U:
    /// the previous kernels wrote only L^-1 and the solver transposed it into U, which is
    /// done here for them.
    pub fn invert_factor(
        U: &mut [f64],
        n: usize,
        ld: usize,
        out: &mut [f64],
        tmp: &mut [f64],
        kernel: Kernel,
    ) {
        match kernel {
            Kernel::Dispatched => super::invert_factor(U, n, ld, out, tmp),
            Kernel::Plain => super::invert_factor_in::<Plain>(U, n, ld, out, tmp),
            Kernel::PreviousDispatched | Kernel::PreviousPlain => {
                if kernel == Kernel::PreviousDispatched {
                    super::previous_invert_factor(U, n, ld, out, tmp);
                } else {
                    previous::invert_factor_in::<Plain>(U, n, ld, out, tmp);
                }
                for k in 0..n {
                    for j in 0..n {
                        U[k * n + j] = out[j * ld + k];
                    }
                }
            }
        }
    }
}

/// The body of [`forward_solve`].
#[inline(always)]
fn forward_solve_in<M: Arith>(U: &[f64], n: usize, y: &mut [f64]) {
    let first = y[..n].iter().position(|v| *v != 0.0).unwrap_or(n);
    // Four pivots at a time (the 4 x 4 triangle), then one pass over the rest of y for the
    // four (each entry loaded and stored once, not four times); every entry sees the same
    // operations in the same order as with one pivot at a time.
    let mut j = first;
    while j + 4 <= n {
        let row = |r: usize| &U[(j + r) * n..(j + r + 1) * n];
        let (u0, u1, u2, u3) = (row(0), row(1), row(2), row(3));
        let p0 = y[j] * u0[j];
        let p1 = M::madd(-p0, u0[j + 1], y[j + 1]) * u1[j + 1];
        let p2 = M::madd(-p1, u1[j + 2], M::madd(-p0, u0[j + 2], y[j + 2])) * u2[j + 2];
        let p3 = M::madd(
            -p2,
            u2[j + 3],
            M::madd(-p1, u1[j + 3], M::madd(-p0, u0[j + 3], y[j + 3])),
        ) * u3[j + 3];
        y[j..j + 4].copy_from_slice(&[p0, p1, p2, p3]);
        let lo = j + 4;
        let rest = y[lo..n]
            .iter_mut()
            .zip(&u0[lo..])
            .zip(&u1[lo..])
            .zip(&u2[lo..])
            .zip(&u3[lo..]);
        for ((((v, &a), &b), &c), &d) in rest {
            *v = M::madd(
                -p3,
                d,
                M::madd(-p2, c, M::madd(-p1, b, M::madd(-p0, a, *v))),
            );
        }
        j = lo;
    }
    for j in j..n {
        let row = &U[j * n..(j + 1) * n];
        let yj = y[j] * row[j];
        y[j] = yj;
        if yj != 0.0 {
            M::axpy(-yj, &row[j + 1..n], &mut y[j + 1..n]);
        }
    }
}

/// The body of [`back_solve`].
#[inline(always)]
fn back_solve_in<M: Arith>(U: &[f64], n: usize, y: &mut [f64]) {
    // Four rows at a time from the bottom: their products with the solved tail y[j..] are
    // independent ([`vector::dot4_lanes`], sixteen sums), then the 4 x 4 triangle. One dot
    // product per row waits on the latency of the one below it (the solve was bound by
    // that chain at n = 60).
    let mut j = n;
    while j >= 4 {
        let j0 = j - 4;
        let row = |r: usize| &U[(j0 + r) * n..(j0 + r + 1) * n];
        let (u0, u1, u2, u3) = (row(0), row(1), row(2), row(3));
        let s = if M::WIDE {
            vector::dot4_lanes::<M, 4>([&u0[j..], &u1[j..], &u2[j..], &u3[j..]], &y[j..n])
        } else {
            vector::dot4_lanes::<M, 2>([&u0[j..], &u1[j..], &u2[j..], &u3[j..]], &y[j..n])
        };
        let y3 = (y[j0 + 3] - s[3]) * u3[j0 + 3];
        let y2 = (y[j0 + 2] - M::madd(u2[j0 + 3], y3, s[2])) * u2[j0 + 2];
        let y1 = (y[j0 + 1] - M::madd(u1[j0 + 2], y2, M::madd(u1[j0 + 3], y3, s[1]))) * u1[j0 + 1];
        let t0 = M::madd(
            u0[j0 + 1],
            y1,
            M::madd(u0[j0 + 2], y2, M::madd(u0[j0 + 3], y3, s[0])),
        );
        let y0 = (y[j0] - t0) * u0[j0];
        y[j0..j].copy_from_slice(&[y0, y1, y2, y3]);
        j = j0;
    }
    for j in (0..j).rev() {
        let row = &U[j * n..(j + 1) * n];
        y[j] = (y[j] - M::dot(&row[j + 1..n], &y[j + 1..n])) * row[j];
    }
}

dispatch! {
    /// out[i] = a_i'x for the rows a_i = A[i][..row_len[i]] of a row-major matrix with n
    /// columns (x at least as long as the rows; lengths above n count as n).
    fn row_products / row_products_fused(A: &[f64], n: usize, row_len: &[usize], x: &[f64], out: &mut [f64]) = row_products_in;
}

#[inline(always)]
fn row_products_in<M: Arith>(A: &[f64], n: usize, row_len: &[usize], x: &[f64], out: &mut [f64]) {
    row_dots::<M, false>(A, n, row_len, x, out);
}

dispatch! {
    /// out[i] = |a_i|^2 for the rows of [`row_products`].
    fn row_squares / row_squares_fused(A: &[f64], n: usize, row_len: &[usize], out: &mut [f64]) = row_squares_in;
}

#[inline(always)]
fn row_squares_in<M: Arith>(A: &[f64], n: usize, row_len: &[usize], out: &mut [f64]) {
    row_dots::<M, true>(A, n, row_len, &[], out);
}

/// a_i'x (or |a_i|^2 with `SQUARES`, x unused) for the rows of [`row_products`], four rows
/// at a time: over their common support four lanes per row, sixteen independent sums (one
/// dot product per row would wait on the latency of its own sum, and the C-Runner's rows are
/// short), then each row's remaining entries.
#[inline(always)]
fn row_dots<M: Arith, const SQUARES: bool>(
    A: &[f64],
    n: usize,
    row_len: &[usize],
    x: &[f64],
    out: &mut [f64],
) {
    let m = out.len().min(row_len.len());
    let row = |i: usize| &A[i * n..i * n + row_len[i].min(n)];
    let mut i = 0;
    while i + 4 <= m {
        let rows = [row(i), row(i + 1), row(i + 2), row(i + 3)];
        let common = rows.iter().map(|r| r.len()).min().unwrap_or(0) / 4 * 4;
        let (mut s0, mut s1, mut s2, mut s3) = ([0.0f64; 4], [0.0f64; 4], [0.0f64; 4], [0.0f64; 4]);
        let xs = if SQUARES { rows[0] } else { x };
        let quads = rows[0][..common]
            .chunks_exact(4)
            .zip(rows[1][..common].chunks_exact(4))
            .zip(rows[2][..common].chunks_exact(4))
            .zip(rows[3][..common].chunks_exact(4))
            .zip(xs[..common].chunks_exact(4));
        // Each row one four-lane operation (a loop over the rows would be vectorized across
        // them, transposing the lanes).
        for ((((a0, a1), a2), a3), xv) in quads {
            let x0 = if SQUARES { a0 } else { xv };
            for l in 0..4 {
                s0[l] = M::madd(a0[l], x0[l], s0[l]);
            }
            let x1 = if SQUARES { a1 } else { xv };
            for l in 0..4 {
                s1[l] = M::madd(a1[l], x1[l], s1[l]);
            }
            let x2 = if SQUARES { a2 } else { xv };
            for l in 0..4 {
                s2[l] = M::madd(a2[l], x2[l], s2[l]);
            }
            let x3 = if SQUARES { a3 } else { xv };
            for l in 0..4 {
                s3[l] = M::madd(a3[l], x3[l], s3[l]);
            }
        }
        let acc = [s0, s1, s2, s3];
        for ((o, a), r) in out[i..i + 4].iter_mut().zip(&acc).zip(&rows) {
            let mut t = (a[0] + a[2]) + (a[1] + a[3]);
            for (k, &v) in r.iter().enumerate().skip(common) {
                t = M::madd(v, if SQUARES { v } else { x[k] }, t);
            }
            *o = t;
        }
        i += 4;
    }
    for (k, o) in out[..m].iter_mut().enumerate().skip(i) {
        let r = row(k);
        *o = if SQUARES {
            M::dot(r, r)
        } else {
            M::dot(r, &x[..r.len()])
        };
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn inverse_factor_times_h_is_identity() {
        // H = [4 2 0; 2 5 1; 0 1 3]: Linv H Linv' = I.
        let H = [4.0, 2.0, 0.0, 2.0, 5.0, 1.0, 0.0, 1.0, 3.0];
        let mut Li = [0.0; 9];
        let mut tmp = [0.0; 3];
        assert_eq!(
            cholesky_inverse(&H, 0.0, 3, 3, &mut Li, &mut [0.0; 9], &mut tmp, 1e-14),
            Factor::Ok
        );
        assert_inverse_factor(&Li, &H, 3, 3, 1e-14, "");
        let indefinite = [1.0, 2.0, 2.0, 1.0];
        assert_eq!(
            cholesky_inverse(
                &indefinite,
                0.0,
                2,
                2,
                &mut Li[..4],
                &mut [0.0; 4],
                &mut tmp,
                1e-14
            ),
            Factor::NotConvex
        );
        let singular = [1.0, 1.0, 1.0, 1.0];
        assert_eq!(
            cholesky_inverse(
                &singular,
                0.0,
                2,
                2,
                &mut Li[..4],
                &mut [0.0; 4],
                &mut tmp,
                1e-14
            ),
            Factor::Singular
        );
    }

    #[test]
    fn panels_of_four_and_a_remainder_give_the_inverse_factor() {
        // n = 11 (panels 4, 4, 3) with row stride 13: Linv H Linv' = I, zeros above the
        // diagonal.
        let (n, ld) = (11, 13);
        let mut B = [0.0; 121];
        for (k, v) in B.iter_mut().enumerate() {
            *v = libm::sin(1.0 + 0.37 * k as f64);
        }
        let mut H = [0.0; 121];
        for i in 0..n {
            for j in 0..n {
                H[i * n + j] = (0..n).map(|k| B[i * n + k] * B[j * n + k]).sum::<f64>();
            }
            H[i * n + i] += 0.5;
        }
        let mut Li = [7.0; 13 * 11];
        let (mut U, mut tmp) = ([0.0; 121], [0.0; 11]);
        assert_eq!(
            cholesky_inverse(&H, 0.0, n, ld, &mut Li, &mut U, &mut tmp, 1e-14),
            Factor::Ok
        );
        for i in 0..n {
            assert!(Li[i * ld + i + 1..i * ld + n].iter().all(|v| *v == 0.0));
        }
        assert_inverse_factor(&Li, &H, n, ld, 1e-10, "");
    }

    /// Li H Li' = I to `tol` (Li n x n with row stride ld, H n x n).
    fn assert_inverse_factor(Li: &[f64], H: &[f64], n: usize, ld: usize, tol: f64, what: &str) {
        for i in 0..n {
            for j in 0..n {
                let mut s = 0.0;
                for k in 0..n {
                    for l in 0..n {
                        s += Li[i * ld + k] * H[k * n + l] * Li[j * ld + l];
                    }
                }
                let e = if i == j { 1.0 } else { 0.0 };
                assert!((s - e).abs() < tol, "{what} {i} {j} {s}");
            }
        }
    }

    /// An SPD matrix of size n with a spread of magnitudes (B B' + 0.5 I).
    fn spd(n: usize) -> std::vec::Vec<f64> {
        let B: std::vec::Vec<f64> = (0..n * n)
            .map(|k| libm::sin(1.0 + 0.37 * k as f64))
            .collect();
        let mut H = std::vec![0.0; n * n];
        for i in 0..n {
            for j in 0..n {
                H[i * n + j] = (0..n).map(|k| B[i * n + k] * B[j * n + k]).sum::<f64>();
            }
            H[i * n + i] += 0.5;
        }
        H
    }

    /// The plain kernels (the only ones of a build without std or off x86-64) and the
    /// dispatched ones (AVX2+FMA copies where the CPU has them) both solve H x = b by the
    /// factor's two triangular solves and give L^-1 with L^-1 H L^-T = I, and agree to
    /// rounding.
    #[test]
    fn plain_and_dispatched_kernels_solve_and_invert() {
        let (n, ld) = (23, 29);
        let H = spd(n);
        let b: std::vec::Vec<f64> = (0..n).map(|k| libm::cos(0.3 * k as f64)).collect();
        let mut results = std::vec::Vec::new();
        for plain in [true, false] {
            let (mut U, mut Li, mut tmp) = (
                std::vec![0.0; n * n],
                std::vec![0.0; ld * n],
                std::vec![0.0; n],
            );
            let factor = if plain {
                cholesky_in::<Plain>(&H, 0.0, n, &mut U, 1e-14).0
            } else {
                cholesky(&H, 0.0, n, &mut U, 1e-14)
            };
            assert_eq!(factor, Factor::Ok);
            let mut x = b.clone();
            if plain {
                forward_solve_in::<Plain>(&U, n, &mut x);
                back_solve_in::<Plain>(&U, n, &mut x);
            } else {
                forward_solve(&U, n, &mut x);
                back_solve(&U, n, &mut x);
            }
            for i in 0..n {
                let hx: f64 = (0..n).map(|j| H[i * n + j] * x[j]).sum();
                assert!((hx - b[i]).abs() < 1e-10, "{plain} {i} {hx} {}", b[i]);
            }
            if plain {
                invert_factor_in::<Plain>(&mut U, n, ld, &mut Li, &mut tmp);
            } else {
                invert_factor(&mut U, n, ld, &mut Li, &mut tmp);
            }
            let what = if plain { "plain" } else { "dispatched" };
            assert_inverse_factor(&Li, &H, n, ld, 1e-10, what);
            results.push((x, Li));
        }
        let ((x0, L0), (x1, L1)) = (&results[0], &results[1]);
        for (a, b) in x0.iter().zip(x1).chain(L0.iter().zip(L1)) {
            assert!((a - b).abs() <= 1e-12 * (1.0 + a.abs()), "{a} {b}");
        }
    }

    /// Which kernels a test runs: the plain bodies (the only ones of a build without std or
    /// off x86-64) and the dispatched ones (AVX2+FMA copies where the CPU has them).
    const KERNELS: [bool; 2] = [true, false];

    /// Row products and squares, four rows at a time, of rows of mixed lengths (common
    /// supports of 0, 1, 3, 4 and 13 entries, a group of four with a remainder, lengths above
    /// n cut to n, a zero-length row, row counts off the group size), both kernels, against
    /// the plain sums: within the rounding bound 2 len eps sum |a_k x_k|.
    #[test]
    fn row_products_and_squares_match_plain_sums() {
        let n = 13;
        let lens = [13usize, 4, 7, 20, 0, 3, 9, 1, 13, 13, 13, 13, 5, 12, 2];
        for m in [1usize, 3, 4, 7, 8, lens.len()] {
            let row_len = &lens[..m];
            let A: std::vec::Vec<f64> = (0..m * n)
                .map(|k| libm::sin(0.7 * k as f64 + 0.2) * 10f64.powi((k % 5) as i32 - 2))
                .collect();
            let x: std::vec::Vec<f64> = (0..n).map(|k| libm::cos(1.3 * k as f64) - 0.4).collect();
            for plain in KERNELS {
                let (mut prod, mut sq) = (std::vec![f64::NAN; m], std::vec![f64::NAN; m]);
                if plain {
                    row_products_in::<Plain>(&A, n, row_len, &x, &mut prod);
                    row_squares_in::<Plain>(&A, n, row_len, &mut sq);
                } else {
                    row_products(&A, n, row_len, &x, &mut prod);
                    row_squares(&A, n, row_len, &mut sq);
                }
                for i in 0..m {
                    let len = row_len[i].min(n);
                    let a = &A[i * n..i * n + len];
                    let exact: f64 = a.iter().zip(&x).map(|(a, x)| a * x).sum();
                    let mag: f64 = a.iter().zip(&x).map(|(a, x)| (a * x).abs()).sum();
                    let bound = 2.0 * (len as f64 + 1.0) * f64::EPSILON * mag;
                    assert!(
                        (prod[i] - exact).abs() <= bound,
                        "{plain} m={m} row {i}: {} vs {exact}",
                        prod[i]
                    );
                    let exact: f64 = a.iter().map(|a| a * a).sum();
                    let bound = 2.0 * (len as f64 + 1.0) * f64::EPSILON * exact;
                    assert!(
                        (sq[i] - exact).abs() <= bound,
                        "{plain} m={m} row {i}: {} vs {exact}",
                        sq[i]
                    );
                }
            }
        }
    }

    fn factor_with(plain: bool, H: &[f64], shift: f64, n: usize, U: &mut [f64]) -> Factor {
        if plain {
            cholesky_in::<Plain>(H, shift, n, U, 1e-14).0
        } else {
            cholesky(H, shift, n, U, 1e-14)
        }
    }

    /// The finiteness flag of [`cholesky_checked`]: every lower entry of a diagonally dominant
    /// H (n = 1..=14: every tile shape of both copies) replaced in turn by a value at or beyond
    /// INFINITY (or NaN) is reported, factored or not; a diagonal entry of 1e21 (or an
    /// off-diagonal one of 2e20 next to such diagonals) still factors, and is reported.
    /// Untouched, the flag holds.
    #[test]
    fn the_factorization_reports_entries_beyond_infinity() {
        for n in 1..=14 {
            let mut H = std::vec![f64::NAN; n * n];
            for i in 0..n {
                for j in 0..i {
                    H[i * n + j] = 0.1 / (1 + i + j) as f64;
                }
                H[i * n + i] = 2.0 + i as f64;
            }
            let mut U = std::vec![0.0; n * n];
            for plain in [false, true] {
                let run = |H: &[f64], U: &mut [f64]| {
                    if plain {
                        cholesky_in::<Plain>(H, 0.0, n, U, 1e-14)
                    } else {
                        cholesky_checked(H, 0.0, n, U, 1e-14)
                    }
                };
                assert_eq!(run(&H, &mut U), (Factor::Ok, true), "n {n}");
                for i in 0..n {
                    for j in 0..=i {
                        for v in [f64::NAN, f64::INFINITY, -1e20, 1e21] {
                            let mut G = H.clone();
                            G[i * n + j] = v;
                            // The entry is read before any pivot it spoils (pivots before
                            // row i do not involve it): reported whether or not H factors.
                            let (f, finite) = run(&G, &mut U);
                            assert!(!finite, "n {n} ({i}, {j}) = {v}: {f:?} reported finite");
                        }
                        // Large but positive definite: factors, and is reported.
                        let mut G = H.clone();
                        G[i * n + i] = 1e21;
                        G[j * n + j] = 1e21;
                        G[i * n + j] = if i == j { 1e21 } else { 2e20 };
                        assert_eq!(run(&G, &mut U), (Factor::Ok, false), "n {n} ({i}, {j})");
                    }
                }
            }
        }
    }

    fn invert_with(plain: bool, U: &mut [f64], n: usize, ld: usize, out: &mut [f64]) {
        let mut tmp = std::vec![0.0; n];
        if plain {
            invert_factor_in::<Plain>(U, n, ld, out, &mut tmp);
        } else {
            invert_factor(U, n, ld, out, &mut tmp);
        }
    }

    /// L (n x n, row-major) from the factor in U (L' above the diagonal, 1/L_jj on it).
    fn factor_of(U: &[f64], n: usize) -> std::vec::Vec<f64> {
        let mut L = std::vec![0.0; n * n];
        for i in 0..n {
            for j in 0..i {
                L[i * n + j] = U[j * n + i];
            }
            L[i * n + i] = 1.0 / U[i * n + i];
        }
        L
    }

    /// Both kernels at sizes on and off the block size (four rows, a last block of one, two or
    /// three; first and later tiles of twelve, eight, four and one columns) and the MPCs'
    /// sizes, with the row stride of the inverse above n: the rounding
    /// error bounds of a backward stable factorization and triangular inverse hold entry by
    /// entry, |LL' - H - shift I| <= 2 (n + 1) eps |L||L'| and |L^-1 L - I| <= 2 (n + 1) eps
    /// |L^-1||L| (a wrong block or tile is off by far more); the factorization does not
    /// write U below its diagonal nor read H above it, the inverse leaves L^-T in U (exactly the transpose of
    /// L^-1), L^-1 is zero above its diagonal and its row padding is not written; the
    /// result agrees with the previous kernels (another order of the same sums).
    #[test]
    fn blocked_factor_and_inverse_meet_the_rounding_bounds() {
        let eps = f64::EPSILON;
        for (n, shift) in [
            (1, 0.0),
            (3, 0.0),
            (5, 0.25),
            (17, 0.0),
            (30, 0.0),
            (61, 0.0),
            (180, 0.0),
            (183, 0.25),
        ] {
            let ld = n + 3;
            let H = spd(n);
            let bound = 2.0 * (n + 1) as f64 * eps;
            for plain in KERNELS {
                let what = if plain { "plain" } else { "dispatched" };
                let mut U = std::vec![7.0; n * n];
                assert_eq!(
                    factor_with(plain, &H, shift, n, &mut U),
                    Factor::Ok,
                    "{what} {n}"
                );
                for i in 0..n {
                    assert!(
                        U[i * n..i * n + i].iter().all(|v| *v == 7.0),
                        "{what} {n} {i}"
                    );
                }
                // Only H's lower triangle is read: NaN above it changes nothing.
                let mut Hl = H.clone();
                for i in 0..n {
                    Hl[i * n + i + 1..(i + 1) * n].fill(f64::NAN);
                }
                let mut Ul = std::vec![7.0; n * n];
                assert_eq!(factor_with(plain, &Hl, shift, n, &mut Ul), Factor::Ok);
                assert!(
                    U.iter().zip(&Ul).all(|(a, b)| a == b),
                    "{what} {n}: upper H"
                );
                let L = factor_of(&U, n);
                for i in 0..n {
                    for j in 0..=i {
                        let (mut s, mut abs) = (0.0, 0.0);
                        for k in 0..=j {
                            s += L[i * n + k] * L[j * n + k];
                            abs += (L[i * n + k] * L[j * n + k]).abs();
                        }
                        let h = H[i * n + j] + if i == j { shift } else { 0.0 };
                        assert!(
                            (s - h).abs() <= bound * abs,
                            "{what} {n} LL' {i} {j} {s} {h}"
                        );
                    }
                }
                let factor = U.clone();
                let mut X = std::vec![7.0; n * ld];
                invert_with(plain, &mut U, n, ld, &mut X);
                for k in 0..n {
                    for j in 0..n {
                        assert_eq!(U[k * n + j], X[j * ld + k], "{what} {n}: L^-T {k} {j}");
                    }
                }
                for i in 0..n {
                    assert!(X[i * ld + i + 1..i * ld + n].iter().all(|v| *v == 0.0));
                    assert!(X[i * ld + n..(i + 1) * ld].iter().all(|v| *v == 7.0));
                    for j in 0..=i {
                        let (mut s, mut abs) = (0.0, 0.0);
                        for k in j..=i {
                            s += X[i * ld + k] * L[k * n + j];
                            abs += (X[i * ld + k] * L[k * n + j]).abs();
                        }
                        let e = if i == j { 1.0 } else { 0.0 };
                        assert!((s - e).abs() <= bound * abs, "{what} {n} XL {i} {j} {s}");
                    }
                }
                if n <= 61 {
                    let mut Hs = H.clone();
                    for i in 0..n {
                        Hs[i * n + i] += shift;
                    }
                    assert_inverse_factor(&X, &Hs, n, ld, 1e-9 * n as f64, what);
                }
                // The previous kernels on the same H.
                let mut Up = std::vec![0.0; n * n];
                let f = if plain {
                    previous::cholesky_in::<Plain>(&H, shift, n, &mut Up, 1e-14)
                } else {
                    previous_cholesky(&H, shift, n, &mut Up, 1e-14)
                };
                assert_eq!(f, Factor::Ok);
                let umax = factor.iter().fold(0.0f64, |a, v| a.max(v.abs()));
                for i in 0..n {
                    for j in i..n {
                        let (a, b) = (factor[i * n + j], Up[i * n + j]);
                        assert!(
                            (a - b).abs() <= 1e-11 * umax,
                            "{what} {n} U {i} {j} {a} {b}"
                        );
                    }
                }
                let mut Xp = std::vec![0.0; n * ld];
                let mut tmp = std::vec![0.0; n];
                if plain {
                    previous::invert_factor_in::<Plain>(&mut Up, n, ld, &mut Xp, &mut tmp);
                } else {
                    previous_invert_factor(&mut Up, n, ld, &mut Xp, &mut tmp);
                }
                let xmax = X[..n * ld]
                    .iter()
                    .take(n * ld)
                    .fold(0.0f64, |a, v| a.max(v.abs()));
                for i in 0..n {
                    for j in 0..=i {
                        let (a, b) = (X[i * ld + j], Xp[i * ld + j]);
                        assert!(
                            (a - b).abs() <= 1e-11 * xmax,
                            "{what} {n} X {i} {j} {a} {b}"
                        );
                    }
                }
            }
        }
    }

    /// H = B D B' with B unit lower triangular: the factorization's pivots are the d_j. With
    /// d_c = -1e-10 (within rounding of a semidefinite pivot: Singular) or d_c = -0.01
    /// (clearly negative, H_cc > 0: NotConvex) the first such column decides the outcome
    /// (a failure of the other kind in the last column does not), and the rows before it
    /// are the exact factor (B_jp sqrt(d_p), 1/sqrt(d_p) on the diagonal); a negative
    /// diagonal entry of H means NotConvex.
    #[test]
    fn pivot_failures_are_found_at_their_column() {
        let cases: &[(usize, &[usize])] = &[
            (5, &[1, 3, 4]),
            (17, &[2, 4, 7, 8, 16]),
            (30, &[13, 29]),
            (61, &[5, 30, 57, 60]),
            (183, &[100, 181, 182]),
        ];
        for &(n, columns) in cases {
            for &c in columns {
                // Small entries (B well conditioned), B_c,c-1 = B_n-1,n-2 = 1 (H_cc > 0).
                let b = |i: usize, j: usize| -> f64 {
                    if j == i {
                        1.0
                    } else if j > i {
                        0.0
                    } else if j + 1 == i && (i == c || i == n - 1) {
                        1.0
                    } else {
                        0.3 * libm::sin(0.7 + 1.3 * (i * n + j) as f64) / libm::sqrt(n as f64)
                    }
                };
                for other_later in [false, true] {
                    for (dc, expect) in [(-1e-10, Factor::Singular), (-0.01, Factor::NotConvex)] {
                        let mut d: std::vec::Vec<f64> =
                            (0..n).map(|k| 1.0 + 0.5 * libm::cos(k as f64)).collect();
                        d[c] = dc;
                        if other_later && c + 1 < n {
                            d[n - 1] = if expect == Factor::Singular {
                                -0.01
                            } else {
                                -1e-10
                            };
                        }
                        let mut H = std::vec![0.0; n * n];
                        for i in 0..n {
                            for j in 0..n {
                                H[i * n + j] = (0..n).map(|k| b(i, k) * d[k] * b(j, k)).sum();
                            }
                        }
                        assert!(H[c * n + c] > 0.1);
                        for plain in KERNELS {
                            let mut U = std::vec![0.0; n * n];
                            let f = factor_with(plain, &H, 0.0, n, &mut U);
                            assert_eq!(f, expect, "{plain} n {n} column {c} {other_later}");
                            for p in 0..c {
                                let sd = libm::sqrt(d[p]);
                                let u = &U[p * n..(p + 1) * n];
                                assert!((u[p] * sd - 1.0).abs() < 1e-12, "{plain} {n} {c} {p}");
                                for j in p + 1..n {
                                    let e = b(j, p) * sd;
                                    assert!((u[j] - e).abs() < 1e-12, "{plain} {n} {c} {p} {j}");
                                }
                            }
                        }
                    }
                }
            }
        }
        // A negative diagonal entry proves indefiniteness whatever the pivot.
        let mut H = spd(9);
        H[6 * 9 + 6] = -1e-300;
        for plain in KERNELS {
            assert_eq!(
                factor_with(plain, &H, 0.0, 9, &mut [0.0; 81]),
                Factor::NotConvex
            );
        }
    }

    /// A subnormal pivot (1/s overflows, so sqrt(s) * (1/s) does too) still gives the
    /// reciprocal root 1/sqrt(s) on U's diagonal and a factor that solves H x = b.
    #[test]
    fn subnormal_pivots_give_finite_reciprocal_roots() {
        let n = 6;
        let mut H = std::vec![0.0; n * n];
        for i in 0..n {
            H[i * n + i] = if i % 2 == 0 { 1e-310 } else { 4.0 };
        }
        for plain in KERNELS {
            let mut U = std::vec![0.0; n * n];
            assert_eq!(
                factor_with(plain, &H, 0.0, n, &mut U),
                Factor::Ok,
                "{plain}"
            );
            for i in 0..n {
                let want = 1.0 / libm::sqrt(H[i * n + i]);
                let got = U[i * n + i];
                assert!(
                    got.is_finite() && (got / want - 1.0).abs() < 1e-15,
                    "{plain} {i}"
                );
            }
        }
    }
}

// The blocked warm start's kernels (a separate file, after the dispatch! macro they use).
mod blocked;
pub(crate) use blocked::{
    block_reflect, forward_solve_four, lanes_to_columns, member_reflection, reflect_four,
    reflect_range,
};

// The branch-free scans of validation and of the violation check (a separate file, as above).
mod checks;
pub(crate) use checks::{
    bounds_violated, lower_finite, row_norms, rows_violated, sides_scan, violates,
};

// Fused copies of the iteration's vector kernels (a separate file, as above).
mod vector;
pub(crate) use vector::{
    back_substitute, combine_rows, dot4, householder_rows, lower_row_norm, reversed_row_norm,
    rotate, row_values, rows_times, scaled_square, working_set_solve,
};
