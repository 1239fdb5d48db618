//! AVX2+FMA copies (through [`dispatch!`]) of vector kernels of the active-set iteration that
//! the solver otherwise runs in the baseline arithmetic: the H^-1 length of a row from L^-T,
//! the row values of pricing (a list of rows per call), d = J'n, combinations of rows of J, the back substitution with
//! R, the Householder update of J (an add), the Givens rotation of two rows (a drop) and the
//! working set's KKT solve. Save the back substitution (two columns per pass, reciprocals of
//! the diagonal) and d = J'n by the nonzero blocks of a sparse row, the plain copies do the
//! same operations in the same order as the baseline kernels they replaced ([`super::dot`],
//! [`super::axpy`]): bit for bit the same results without AVX2+FMA. Zero blocks of four of a
//! row are skipped in the H^-1 length, which changes no bit.

#[cfg(all(feature = "std", target_arch = "x86_64"))]
use super::Fused;
#[cfg(all(feature = "std", target_arch = "x86_64"))]
use super::fused;
use super::{Arith, Plain};

dispatch! {
    /// |L^-1 a|^2 for a row a (at most n long), with L^-T in `Li` (n x n row-major: row k is
    /// column k of L^-1, zero before k): y = sum_k a_k Li[k][k..] into `y` (n long), four rows
    /// of Li per pass over y.
    fn lower_row_norm / lower_row_norm_fused(Li: &[f64], n: usize, a: &[f64], y: &mut [f64]) -> f64 = lower_row_norm_in;
}

#[inline(always)]
fn lower_row_norm_in<M: Arith>(Li: &[f64], n: usize, a: &[f64], y: &mut [f64]) -> f64 {
    let y = &mut y[..n];
    y.fill(0.0);
    let quads = a.len() / 4;
    for b in 0..quads {
        let k = 4 * b;
        let c = [a[k], a[k + 1], a[k + 2], a[k + 3]];
        if c == [0.0; 4] {
            continue;
        }
        let len = n - k;
        let col = |t: usize| &Li[(k + t) * n + k..(k + t) * n + k + len];
        let (c0, c1, c2, c3) = (col(0), col(1), col(2), col(3));
        let o = &mut y[k..k + len];
        for t in 0..len {
            o[t] = M::add4(o[t], c, [c0[t], c1[t], c2[t], c3[t]]);
        }
    }
    for (k, &ak) in a.iter().enumerate().skip(4 * quads) {
        if ak == 0.0 {
            continue;
        }
        M::axpy(ak, &Li[k * n + k..(k + 1) * n], &mut y[k..]);
    }
    M::dot(y, y)
}

dispatch! {
    /// |L^-1 P a|^2 for a row a (at most n long) with P the reversal of the n coordinates (the
    /// factor of the reversed Hessian, whose triangular solves run on P a), L^-T in `Li` as in
    /// [`lower_row_norm`]: y = sum_k a_k Li[n-1-k][n-1-k..] into `y` (n long). A row supported
    /// on its first s entries costs s^2/2, against about n s for [`lower_row_norm`].
    fn reversed_row_norm / reversed_row_norm_fused(Li: &[f64], n: usize, a: &[f64], y: &mut [f64]) -> f64 = reversed_row_norm_in;
}

#[inline(always)]
fn reversed_row_norm_in<M: Arith>(Li: &[f64], n: usize, a: &[f64], y: &mut [f64]) -> f64 {
    let a = &a[..a.len().min(n)];
    let lo = n - a.len();
    let y = &mut y[lo..n];
    y.fill(0.0);
    let quads = a.len() / 4;
    for b in 0..quads {
        let k = 4 * b;
        let c = [a[k], a[k + 1], a[k + 2], a[k + 3]];
        if c == [0.0; 4] {
            continue;
        }
        // Rows n-1-k .. n-4-k of Li from column j = n-4-k (zero before each row's diagonal).
        let j = n - 4 - k;
        let row = |p: usize| &Li[(n - 1 - k - p) * n + j..(n - k - p) * n];
        let (r0, r1, r2, r3) = (row(0), row(1), row(2), row(3));
        let o = &mut y[j - lo..];
        for t in 0..o.len() {
            o[t] = M::add4(o[t], c, [r0[t], r1[t], r2[t], r3[t]]);
        }
    }
    for (k, &ak) in a.iter().enumerate().skip(4 * quads) {
        if ak == 0.0 {
            continue;
        }
        let j = n - 1 - k;
        M::axpy(ak, &Li[j * n + j..(j + 1) * n], &mut y[j - lo..]);
    }
    M::dot(y, y)
}

dispatch! {
    /// |Da|^2 = sum_k (a_k d_k)^2 for a row a and a scaling d at least as long (the lower
    /// bound on a row's H^-1 length in pricing); four accumulators, summed as
    /// (s0 + s2) + (s1 + s3), then the tail.
    fn scaled_square / scaled_square_fused(a: &[f64], d: &[f64]) -> f64 = scaled_square_in;
}

#[inline(always)]
fn scaled_square_in<M: Arith>(a: &[f64], d: &[f64]) -> f64 {
    let d = &d[..a.len()];
    let mut acc = [0.0f64; 4];
    let (ac, dc) = (a.chunks_exact(4), d.chunks_exact(4));
    let (ar, dr) = (ac.remainder(), dc.remainder());
    for (x, y) in ac.zip(dc) {
        for k in 0..4 {
            let v = x[k] * y[k];
            acc[k] = M::madd(v, v, acc[k]);
        }
    }
    let mut ss = (acc[0] + acc[2]) + (acc[1] + acc[3]);
    for (x, y) in ar.iter().zip(dr) {
        let v = x * y;
        ss = M::madd(v, v, ss);
    }
    ss
}

dispatch! {
    /// The dot products of four rows with x (each row at least as long as x), sharing the
    /// loads of x: two lanes per row in the plain copy, four in the fused one.
    fn dot4 / dot4_fused(r: [&[f64]; 4], x: &[f64]) -> [f64; 4] = dot4_in;
}

#[inline(always)]
fn dot4_in<M: Arith>(r: [&[f64]; 4], x: &[f64]) -> [f64; 4] {
    if M::WIDE {
        dot4_lanes::<M, 4>(r, x)
    } else {
        dot4_lanes::<M, 2>(r, x)
    }
}

/// [`dot4`] with L (even) accumulators per row, summed as (s0 + s_h) + (s1 + s_h+1) + ..
/// (h = L/2), the tail after them.
#[inline(always)]
pub(super) fn dot4_lanes<M: Arith, const L: usize>(r: [&[f64]; 4], x: &[f64]) -> [f64; 4] {
    let len = x.len();
    let [r0, r1, r2, r3] = r.map(|v| &v[..len]);
    let mut s = [[0.0f64; L]; 4];
    let chunks = r0
        .chunks_exact(L)
        .zip(r1.chunks_exact(L))
        .zip(r2.chunks_exact(L))
        .zip(r3.chunks_exact(L))
        .zip(x.chunks_exact(L));
    for ((((a, b), c), d), xv) in chunks {
        for l in 0..L {
            s[0][l] = M::madd(a[l], xv[l], s[0][l]);
            s[1][l] = M::madd(b[l], xv[l], s[1][l]);
            s[2][l] = M::madd(c[l], xv[l], s[2][l]);
            s[3][l] = M::madd(d[l], xv[l], s[3][l]);
        }
    }
    let h = L / 2;
    // An optimization barrier, not a benchmark trick: written as `s.map(..)` the sum was
    // outlined as a baseline-x86 function called once per four rows (14 % of an n 24 cold
    // solve); inlined without the barrier, LLVM interleaved it with the loop above, which
    // made n 60 and 120 cold solves 2-3 % slower. Same sums in the same order either way.
    let s = core::hint::black_box(s);
    let mut out = [0.0f64; 4];
    for r in 0..4 {
        let mut t = s[r][0] + s[r][h];
        for i in 1..h {
            t += s[r][i] + s[r][i + h];
        }
        out[r] = t;
    }
    for k in len - len % L..len {
        let xk = x[k];
        out[0] = M::madd(r0[k], xk, out[0]);
        out[1] = M::madd(r1[k], xk, out[1]);
        out[2] = M::madd(r2[k], xk, out[2]);
        out[3] = M::madd(r3[k], xk, out[3]);
    }
    out
}

/// a_r'x[..a_r.len()] for four rows a_r of any lengths up to x's: their common prefix in
/// one pass ([`dot4`]), then each row's tail.
#[inline(always)]
fn quad_values_in<M: Arith>(rows: [&[f64]; 4], x: &[f64]) -> [f64; 4] {
    let common = rows.iter().map(|r| r.len()).min().unwrap_or(0);
    let mut v = dot4_in::<M>(rows, &x[..common]);
    for (vk, r) in v.iter_mut().zip(rows) {
        *vk += M::dot(&r[common..], &x[common..r.len()]);
    }
    v
}

dispatch! {
    /// out[k] = a_i'x for the rows i = idx[k] (at most out.len() of them) of a row-major
    /// matrix with n columns whose row i is `A[i n..i n + row_len[i].min(n)]`, four rows at a
    /// time ([`quad_values_in`]) in one call for the whole list (a call per four rows cost 3..5 %
    /// of a solve).
    fn row_values / row_values_fused(A: &[f64], n: usize, row_len: &[usize], idx: &[usize], x: &[f64], out: &mut [f64]) = row_values_in;
}

#[inline(always)]
fn row_values_in<M: Arith>(
    A: &[f64],
    n: usize,
    row_len: &[usize],
    idx: &[usize],
    x: &[f64],
    out: &mut [f64],
) {
    let row = |i: usize| &A[i * n..i * n + row_len[i].min(n)];
    for (group, o) in idx.chunks(4).zip(out.chunks_mut(4)) {
        let g = |k: usize| group[k.min(group.len() - 1)];
        let rows = [row(g(0)), row(g(1)), row(g(2)), row(g(3))];
        let v = quad_values_in::<M>(rows, x);
        // Copies of fixed lengths: one of a run-time length (1..4), even as a loop, became a
        // call of memcpy (3 % of the n 24 cold solve).
        match o.len().min(group.len()) {
            4 => o[..4].copy_from_slice(&v),
            3 => o[..3].copy_from_slice(&v[..3]),
            2 => o[..2].copy_from_slice(&v[..2]),
            _ => o[0] = v[0],
        }
    }
}

dispatch! {
    /// d[j] = M[j][..a.len()]'a for j < d.len(), for the rows of a row-major matrix with row
    /// stride ld (four rows per pass over a): J'n from the rows of Jt.
    fn rows_times / rows_times_fused(mat: &[f64], ld: usize, a: &[f64], d: &mut [f64]) = rows_times_in;
}

/// Nonzero blocks of four a row may have for [`rows_times`] to take them one by one.
const SPARSE_QUADS: usize = 64;

#[inline(always)]
fn rows_times_in<M: Arith>(mat: &[f64], ld: usize, a: &[f64], d: &mut [f64]) {
    let len = a.len();
    // A row with at most half of its blocks of four nonzero (the explicit slack columns of an
    // exchange file, rows of a sparse model) reads only those blocks of each row of mat.
    let quads = len / 4;
    let mut nz = [0usize; SPARSE_QUADS];
    let mut nnz = 0;
    for (b, c) in a.chunks_exact(4).enumerate() {
        if c != [0.0; 4] {
            if nnz == SPARSE_QUADS {
                nnz = quads;
                break;
            }
            nz[nnz] = 4 * b;
            nnz += 1;
        }
    }
    if 2 * nnz <= quads {
        // Four rows of mat at a time: four independent sums.
        let tail = 4 * quads;
        let quad = |r: &[f64], k: usize| [r[k], r[k + 1], r[k + 2], r[k + 3]];
        for (b, o) in d.chunks_mut(4).enumerate() {
            let j = 4 * b;
            let r = |t: usize| &mat[(j + t.min(o.len() - 1)) * ld..][..len];
            let rows = [r(0), r(1), r(2), r(3)];
            let mut s = [0.0f64; 4];
            for &k in &nz[..nnz] {
                let c = quad(a, k);
                for (st, row) in s.iter_mut().zip(rows) {
                    *st = M::add4(*st, c, quad(row, k));
                }
            }
            for (ot, (st, row)) in o.iter_mut().zip(s.iter().zip(rows)) {
                *ot = st + M::dot(&row[tail..], &a[tail..]);
            }
        }
        return;
    }
    let row = |j: usize| &mat[j * ld..j * ld + len];
    let quads = d.len() / 4;
    for b in 0..quads {
        let j = 4 * b;
        let v = dot4_in::<M>([row(j), row(j + 1), row(j + 2), row(j + 3)], a);
        d[j..j + 4].copy_from_slice(&v);
    }
    for (j, dj) in d.iter_mut().enumerate().skip(4 * quads) {
        *dj = M::dot(row(j), a);
    }
}

dispatch! {
    /// out = sum_j coef[j] mat_row(first + j)[..out.len()] for the rows of a row-major matrix
    /// with row stride ld (four rows per pass over out; four zero coefficients skip their rows:
    /// a sparse normal leaves d = J'n zero on the rows of J it does not touch).
    fn combine_rows / combine_rows_fused(mat: &[f64], ld: usize, first: usize, coef: &[f64], out: &mut [f64]) = combine_rows_in;
}

#[inline(always)]
fn combine_rows_in<M: Arith>(mat: &[f64], ld: usize, first: usize, coef: &[f64], out: &mut [f64]) {
    let len = out.len();
    out.fill(0.0);
    let row = |j: usize| &mat[(first + j) * ld..(first + j) * ld + len];
    let quads = coef.len() / 4;
    for b in 0..quads {
        let j = 4 * b;
        let c = [coef[j], coef[j + 1], coef[j + 2], coef[j + 3]];
        if c == [0.0; 4] {
            continue;
        }
        let rows = out
            .iter_mut()
            .zip(row(j))
            .zip(row(j + 1))
            .zip(row(j + 2))
            .zip(row(j + 3));
        for ((((o, a), b), e), d) in rows {
            *o = M::add4(*o, c, [*a, *b, *e, *d]);
        }
    }
    for j in 4 * quads..coef.len() {
        let cj = coef[j];
        if cj != 0.0 {
            M::axpy(cj, row(j), out);
        }
    }
}

dispatch! {
    /// r[..q] = R^-1 r[..q] for R upper triangular stored by columns with stride ld (column k
    /// is `R[k ld..k ld + k + 1]`): column-oriented back substitution, two columns per pass.
    fn back_substitute / back_substitute_fused(R: &[f64], ld: usize, q: usize, r: &mut [f64]) = back_substitute_in;
}

#[inline(always)]
fn back_substitute_in<M: Arith>(R: &[f64], ld: usize, q: usize, r: &mut [f64]) {
    // The reciprocals do not depend on r: the divisions leave the chain from one column to
    // the next, which bounds the kernel at the sizes of the working sets; two columns per
    // pass over the entries above them.
    let mut k = q;
    while k >= 2 {
        let (a, b) = (k - 1, k - 2);
        let (ca, cb) = (&R[a * ld..a * ld + a + 1], &R[b * ld..b * ld + b + 1]);
        let (ia, ib) = (1.0 / ca[a], 1.0 / cb[b]);
        let ra = r[a] * ia;
        let rb = M::madd(-ra, ca[b], r[b]) * ib;
        r[a] = ra;
        r[b] = rb;
        let head = &mut r[..b];
        for ((o, &x), &y) in head.iter_mut().zip(&ca[..b]).zip(&cb[..b]) {
            *o = M::madd(-rb, y, M::madd(-ra, x, *o));
        }
        k = b;
    }
    if k == 1 {
        r[0] *= 1.0 / R[0];
    }
}

dispatch! {
    /// The Householder update of rows q..q + v.len() of a row-major matrix with row stride ld
    /// (columns ..w.len()): with w = z on entry (z = sum_k v_k row q + k, save v_0 read as
    /// v_0 - alpha), w += -alpha row q, then row q + k -= tau v_k w.
    fn householder_rows / householder_rows_fused(mat: &mut [f64], ld: usize, q: usize, v: &[f64], alpha: f64, tau: f64, w: &mut [f64]) = householder_rows_in;
}

#[inline(always)]
fn householder_rows_in<M: Arith>(
    mat: &mut [f64],
    ld: usize,
    q: usize,
    v: &[f64],
    alpha: f64,
    tau: f64,
    w: &mut [f64],
) {
    let len = w.len();
    M::axpy(-alpha, &mat[q * ld..q * ld + len], w);
    for (k, &vk) in v.iter().enumerate() {
        if vk != 0.0 {
            let j = q + k;
            M::axpy(-tau * vk, w, &mut mat[j * ld..j * ld + len]);
        }
    }
}

dispatch! {
    /// Applies the rotation [c s; -s c] to the pair (a, b) elementwise.
    fn rotate / rotate_fused(c: f64, s: f64, a: &mut [f64], b: &mut [f64]) = rotate_in;
}

#[inline(always)]
fn rotate_in<M: Arith>(c: f64, s: f64, a: &mut [f64], b: &mut [f64]) {
    for (ai, bi) in a.iter_mut().zip(b.iter_mut()) {
        let (x, y) = (*ai, *bi);
        *ai = M::madd(c, x, s * y);
        *bi = M::madd(c, y, -(s * x));
    }
}

dispatch! {
    /// The working-set KKT solve of the solver's equality solve and refinement: with
    /// `d[..q] = b` on entry (the working sides), leaves `d[..q] = R^-T b + J1' lin` for the
    /// multipliers' back substitution and writes `out = J1 R^-T b - J2 J2' lin` (x, or a
    /// correction of x); Jt holds J' row-major and R the columns of R, both with row stride
    /// ld; `lin` is the linear term over its own length, `out` nw long (d at least).
    fn working_set_solve / working_set_solve_fused(Jt: &[f64], R: &[f64], ld: usize, q: usize, lin: &[f64], d: &mut [f64], out: &mut [f64]) = working_set_solve_in;
}

#[inline(always)]
fn working_set_solve_in<M: Arith>(
    Jt: &[f64],
    R: &[f64],
    ld: usize,
    q: usize,
    lin: &[f64],
    d: &mut [f64],
    out: &mut [f64],
) {
    let (len, nw) = (lin.len(), out.len());
    // d[..q] = R^-T b (forward substitution), d[q..] = -J2' lin.
    for k in 0..q {
        let col = &R[k * ld..k * ld + k + 1];
        d[k] = (d[k] - M::dot(&col[..k], &d[..k])) / col[k];
    }
    for j in q..nw {
        d[j] = -M::dot(&Jt[j * ld..j * ld + len], lin);
    }
    combine_rows_in::<M>(Jt, ld, 0, &d[..nw], out);
    for k in 0..q {
        d[k] += M::dot(&Jt[k * ld..k * ld + len], lin);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Both copies against the plain sums.
    #[test]
    fn row_norm_matches_plain_sums() {
        let n = 11;
        let Li: std::vec::Vec<f64> = (0..n * n)
            .map(|i| {
                if i % n >= i / n {
                    ((i * 7) % 5) as f64 - 2.0
                } else {
                    0.0
                }
            })
            .collect();
        let a: std::vec::Vec<f64> = (0..9).map(|i| ((i * 3) % 4) as f64 - 1.5).collect();
        check_row_norm(&Li, n, &a, "dense");
        // The reversed kernel against lower_row_norm of the reversed row padded to n, at
        // lengths with every remainder of four, with a zero block of four.
        for len in [0, 1, 3, 4, 6, 9, 11] {
            let mut a: std::vec::Vec<f64> = (0..len).map(|i| ((i * 5) % 7) as f64 - 3.0).collect();
            if len >= 8 {
                a[4..8].fill(0.0);
            }
            let mut pa = std::vec![0.0; n];
            for (k, &ak) in a.iter().enumerate() {
                pa[n - 1 - k] = ak;
            }
            let mut tmp = std::vec![1.0; n];
            let want = lower_row_norm_in::<Plain>(&Li, n, &pa, &mut tmp);
            for plain in [true, false] {
                let mut tmp = std::vec![1.0; n];
                let got = if plain {
                    reversed_row_norm_in::<Plain>(&Li, n, &a, &mut tmp)
                } else {
                    reversed_row_norm(&Li, n, &a, &mut tmp)
                };
                assert!(
                    (got - want).abs() <= 1e-12 * want.max(1e-300),
                    "{len} {plain}: {got} {want}"
                );
            }
        }
    }

    /// |a' L^-1|^2 by [`lower_row_norm`] and its plain copy against the plain sum, L^-1 given
    /// as the n x n lower triangle Li.
    fn check_row_norm(Li: &[f64], n: usize, a: &[f64], what: &str) {
        let mut y = std::vec![0.0; n];
        for (k, &ak) in a.iter().enumerate() {
            for (j, yj) in y.iter_mut().enumerate() {
                *yj += ak * Li[k * n + j];
            }
        }
        let want: f64 = y.iter().map(|v| v * v).sum();
        for plain in [true, false] {
            let mut tmp = std::vec![1.0; n];
            let got = if plain {
                lower_row_norm_in::<Plain>(Li, n, a, &mut tmp)
            } else {
                lower_row_norm(Li, n, a, &mut tmp)
            };
            assert!(
                (got - want).abs() <= 1e-12 * want.max(1e-300),
                "{what} {plain}: {got} {want}"
            );
        }
    }

    /// Both copies of the scaled square against the plain sum, at lengths with every
    /// remainder of four (the scaling longer than the row).
    #[test]
    fn scaled_square_matches_plain_sum() {
        for len in 0..14 {
            let a = data(3, len);
            let d = data(5, len + 3);
            let want: f64 = (0..len).map(|k| (a[k] * d[k]) * (a[k] * d[k])).sum();
            let plain = scaled_square_in::<Plain>(&a, &d);
            let got = scaled_square(&a, &d);
            for v in [plain, got] {
                assert!(
                    (v - want).abs() <= 1e-14 * want.max(1.0),
                    "{len}: {v} {want}"
                );
            }
        }
    }

    /// Deterministic entries in [-1.5, 1.5] (distinct per seed and index).
    fn data(seed: usize, len: usize) -> std::vec::Vec<f64> {
        (0..len)
            .map(|k| 1.5 * libm::sin(0.7 + 1.37 * (seed * 1009 + k) as f64))
            .collect()
    }

    /// |got - want| within the rounding bound of a sum of `terms` terms whose magnitudes sum
    /// to `abs` (either order of summation, fused or not): 2 (terms + 1) eps abs.
    fn assert_sum(got: f64, want: f64, abs: f64, terms: usize, what: &str) {
        let bound = 2.0 * (terms + 1) as f64 * f64::EPSILON * abs;
        assert!(
            (got - want).abs() <= bound,
            "{what}: {got} {want} (bound {bound:e})"
        );
    }

    /// Lengths around the two- and four-lane chunks and the MPCs' sizes.
    const LENS: [usize; 12] = [0, 1, 2, 3, 4, 5, 7, 8, 9, 13, 24, 31];

    #[test]
    fn dot4_and_row_values_match_plain_sums() {
        for &len in &LENS {
            let x = data(1, len);
            // Rows longer than x (the rest is not read) for dot4.
            let rows: std::vec::Vec<std::vec::Vec<f64>> =
                (0..4).map(|r| data(2 + r, len + 3)).collect();
            for plain in [true, false] {
                let r4 = [&rows[0][..], &rows[1][..], &rows[2][..], &rows[3][..]];
                let got = if plain {
                    dot4_in::<Plain>(r4, &x)
                } else {
                    dot4(r4, &x)
                };
                for r in 0..4 {
                    let want: f64 = (0..len).map(|k| rows[r][k] * x[k]).sum();
                    let abs: f64 = (0..len).map(|k| (rows[r][k] * x[k]).abs()).sum();
                    assert_sum(got[r], want, abs, len, &std::format!("{plain} {len} {r}"));
                }
            }
        }
        // row_values: lists of 1..9 rows (whole and partial groups of four, repeated rows)
        // of a matrix with n columns whose rows have supports of lengths 0..=n.
        let (n, m) = (13, 11);
        let A = data(6, m * n);
        let row_len: std::vec::Vec<usize> = (0..m)
            .map(|i| (i * 5) % (n + 1) + (i == 3) as usize * 40)
            .collect();
        let x = data(7, n);
        for count in 1..10 {
            let idx: std::vec::Vec<usize> = (0..count).map(|k| (k * 7 + count) % m).collect();
            for plain in [true, false] {
                let mut out = std::vec![7.0; count + 2];
                if plain {
                    row_values_in::<Plain>(&A, n, &row_len, &idx, &x, &mut out);
                } else {
                    row_values(&A, n, &row_len, &idx, &x, &mut out);
                }
                assert_eq!(&out[count..], &[7.0, 7.0]);
                for (k, &i) in idx.iter().enumerate() {
                    let len = row_len[i].min(n);
                    let want: f64 = (0..len).map(|j| A[i * n + j] * x[j]).sum();
                    let abs: f64 = (0..len).map(|j| (A[i * n + j] * x[j]).abs()).sum();
                    assert_sum(out[k], want, abs, len, &std::format!("{plain} {count} {k}"));
                }
            }
        }
    }

    /// d = J'a by [`rows_times`] (or its plain copy) for the first `rows` rows of `mat`,
    /// against plain sums.
    fn check_rows_times(plain: bool, mat: &[f64], ld: usize, a: &[f64], rows: usize, what: &str) {
        let len = a.len();
        let mut d = std::vec![7.0; rows];
        if plain {
            rows_times_in::<Plain>(mat, ld, a, &mut d);
        } else {
            rows_times(mat, ld, a, &mut d);
        }
        for (j, &dj) in d.iter().enumerate() {
            let want: f64 = (0..len).map(|k| mat[j * ld + k] * a[k]).sum();
            let abs: f64 = (0..len).map(|k| (mat[j * ld + k] * a[k]).abs()).sum();
            assert_sum(dj, want, abs, len, what);
        }
    }

    #[test]
    fn rows_times_and_combine_rows_match_plain_sums() {
        let ld = 37;
        let mat = data(3, ld * 12);
        for &len in &LENS {
            let a = data(4, len);
            for rows in [1, 3, 4, 5, 8, 11] {
                for plain in [true, false] {
                    let what = std::format!("{plain} {len} {rows}");
                    check_rows_times(plain, &mat, ld, &a, rows, &what);
                    // out = sum_j coef_j row(first + j), a zero coefficient in the tail.
                    let first = 1;
                    let mut coef = data(5, rows);
                    coef[rows - 1] = if rows % 4 == 3 { 0.0 } else { coef[rows - 1] };
                    let mut out = std::vec![7.0; len];
                    if plain {
                        combine_rows_in::<Plain>(&mat, ld, first, &coef, &mut out);
                    } else {
                        combine_rows(&mat, ld, first, &coef, &mut out);
                    }
                    for (t, &o) in out.iter().enumerate() {
                        let term = |j: usize| coef[j] * mat[(first + j) * ld + t];
                        let want: f64 = (0..rows).map(term).sum();
                        let abs: f64 = (0..rows).map(|j| term(j).abs()).sum();
                        assert_sum(o, want, abs, rows, &what);
                    }
                }
            }
        }
    }

    /// Rows with zero blocks of four (a few nonzero blocks, the first, the last or none, a
    /// nonzero tail, more nonzero blocks than the sparse path takes), coefficients with a zero
    /// block: rows_times, combine_rows and the row norm skip only zeros.
    #[test]
    fn sparse_rows_match_plain_sums() {
        let (ld, rows) = (613, 9);
        let mat = data(8, ld * rows);
        let dense = data(9, ld);
        type Keep = fn(usize) -> bool;
        let keeps: [(usize, Keep); 6] = [
            (13, |b| b == 1),
            (18, |b| b == 0 || b == 3),
            (31, |b| b % 3 == 2),
            (40, |_| false),
            (603, |b| b % 2 == 1),
            (613, |b| b == 150),
        ];
        for (len, keep) in keeps {
            // Entries of the kept blocks and of the tail beyond the last whole block, some
            // zeros among them (blocks whose first entry is zero).
            let a: std::vec::Vec<f64> = (0..len)
                .map(|k| {
                    let kept = (keep(k / 4) || k >= len / 4 * 4) && k % 7 != 0;
                    if kept { dense[k] } else { 0.0 }
                })
                .collect();
            for plain in [true, false] {
                check_rows_times(plain, &mat, ld, &a, rows, &std::format!("{plain} {len}"));
            }
            // A combination of the rows with a zero block of coefficients and one whose first
            // and last coefficients are zero.
            let mut coef = data(10, rows);
            coef[..5].fill(0.0);
            coef[7] = 0.0;
            for plain in [true, false] {
                let mut out = std::vec![7.0; len];
                if plain {
                    combine_rows_in::<Plain>(&mat, ld, 0, &coef, &mut out);
                } else {
                    combine_rows(&mat, ld, 0, &coef, &mut out);
                }
                for (t, &o) in out.iter().enumerate() {
                    let term = |j: usize| coef[j] * mat[j * ld + t];
                    let want: f64 = (0..rows).map(term).sum();
                    let abs: f64 = (0..rows).map(|j| term(j).abs()).sum();
                    assert_sum(o, want, abs, rows, &std::format!("{plain} {len} {t}"));
                }
            }
            // The row norm with a lower triangle (rows of Li from their diagonal on).
            let n = len.min(40) + 3;
            let b = &a[..len.min(n)];
            let Li: std::vec::Vec<f64> = (0..n * n)
                .map(|i| if i % n >= i / n { mat[i] } else { 0.0 })
                .collect();
            check_row_norm(&Li, n, b, &std::format!("{len}"));
        }
    }

    /// R r = b to the rounding bound of the substitution, |R r - b| <= 2 (q + 1) eps |R||r|.
    #[test]
    fn back_substitute_solves_the_triangle() {
        let ld = 19;
        for q in [1, 2, 3, 5, 8, 13, 19] {
            let mut R = data(6, ld * ld);
            for k in 0..q {
                R[k * ld + k] = 2.0 + R[k * ld + k].abs();
            }
            let b = data(7, q);
            for plain in [true, false] {
                let mut r = b.clone();
                r.push(7.0);
                if plain {
                    back_substitute_in::<Plain>(&R, ld, q, &mut r);
                } else {
                    back_substitute(&R, ld, q, &mut r);
                }
                assert_eq!(r[q], 7.0);
                for i in 0..q {
                    let term = |k: usize| R[k * ld + i] * r[k];
                    let got: f64 = (i..q).map(term).sum();
                    let abs: f64 = (i..q).map(|k| term(k).abs()).sum();
                    assert_sum(got, b[i], abs, q, &std::format!("{plain} {q} {i}"));
                }
            }
        }
    }

    #[test]
    fn householder_rows_and_rotate_match_plain_arithmetic() {
        let ld = 33;
        for &len in &LENS[1..] {
            let q = 2;
            for nv in [1, 2, 5] {
                let (alpha, tau) = (-1.25, 0.75);
                let mut v = data(8, nv);
                v[nv - 1] = if nv == 5 { 0.0 } else { v[nv - 1] };
                let z = data(9, len);
                let mat0 = data(10, ld * (q + nv + 1));
                for plain in [true, false] {
                    let what = std::format!("{plain} {len} {nv}");
                    let (mut mat, mut w) = (mat0.clone(), z.clone());
                    if plain {
                        householder_rows_in::<Plain>(&mut mat, ld, q, &v, alpha, tau, &mut w);
                    } else {
                        householder_rows(&mut mat, ld, q, &v, alpha, tau, &mut w);
                    }
                    for t in 0..len {
                        let wt = z[t] - alpha * mat0[q * ld + t];
                        let abs = z[t].abs() + (alpha * mat0[q * ld + t]).abs();
                        assert_sum(w[t], wt, abs, 2, &what);
                        for j in 0..q + nv + 1 {
                            let old = mat0[j * ld + t];
                            let (want, abs) = if j >= q && j < q + nv {
                                let c = tau * v[j - q];
                                (old - c * wt, old.abs() + (c * wt).abs() + c.abs() * abs)
                            } else {
                                (old, 0.0)
                            };
                            assert_sum(mat[j * ld + t], want, abs, 3, &what);
                        }
                    }
                    let (c, s) = (0.6, -0.8);
                    let (a0, b0) = (data(11, len), data(12, len));
                    let (mut a, mut b) = (a0.clone(), b0.clone());
                    if plain {
                        rotate_in::<Plain>(c, s, &mut a, &mut b);
                    } else {
                        rotate(c, s, &mut a, &mut b);
                    }
                    for t in 0..len {
                        let abs = (c * a0[t]).abs()
                            + (s * b0[t]).abs()
                            + (c * b0[t]).abs()
                            + (s * a0[t]).abs();
                        assert_sum(a[t], c * a0[t] + s * b0[t], abs, 2, &what);
                        assert_sum(b[t], c * b0[t] - s * a0[t], abs, 2, &what);
                    }
                }
            }
        }
    }

    /// The working-set solve against its formulas evaluated term by term: t = R^-T b,
    /// d = (t, -J2' lin), out = J d, then d[..q] = t + J1' lin. R has a diagonal of 4 or more
    /// and entries of at most 1.5 (R^-T amplifies rounding by less than 1.4^q), so both
    /// orders of the sums agree to 1e-12 of the magnitudes; a wrong entry is off by O(1).
    #[test]
    fn working_set_solve_matches_its_formulas() {
        let ld = 23;
        for (nw, len, q) in [(5, 5, 0), (5, 5, 2), (9, 7, 4), (13, 13, 5), (23, 21, 11)] {
            let Jt = data(13, ld * ld);
            let mut R = data(14, ld * ld);
            for k in 0..q {
                R[k * ld + k] = 4.0 + R[k * ld + k].abs();
            }
            let (lin, b) = (data(15, len), data(16, q));
            let mut t = b.clone();
            for k in 0..q {
                let s: f64 = (0..k).map(|i| R[k * ld + i] * t[i]).sum();
                t[k] = (t[k] - s) / R[k * ld + k];
            }
            let mut dref = t.clone();
            for j in q..nw {
                dref.push(-(0..len).map(|k| Jt[j * ld + k] * lin[k]).sum::<f64>());
            }
            for plain in [true, false] {
                let what = std::format!("{plain} {nw} {len} {q}");
                let mut d = b.clone();
                d.resize(nw + 2, 7.0);
                let mut out = std::vec![7.0; nw];
                if plain {
                    working_set_solve_in::<Plain>(&Jt, &R, ld, q, &lin, &mut d, &mut out);
                } else {
                    working_set_solve(&Jt, &R, ld, q, &lin, &mut d, &mut out);
                }
                assert_eq!(&d[nw..], &[7.0, 7.0]);
                for k in 0..q {
                    let s: f64 = (0..len).map(|i| Jt[k * ld + i] * lin[i]).sum();
                    let abs: f64 = (0..len).map(|i| (Jt[k * ld + i] * lin[i]).abs()).sum();
                    let want = t[k] + s;
                    let tol = 1e-12 * (1.0 + abs + t[k].abs());
                    assert!((d[k] - want).abs() <= tol, "{what} d {k} {} {want}", d[k]);
                }
                for i in 0..nw {
                    let term = |j: usize| Jt[j * ld + i] * dref[j];
                    let want: f64 = (0..nw).map(term).sum();
                    let abs: f64 = (0..nw).map(|j| term(j).abs()).sum();
                    let tol = 1e-12 * (1.0 + abs);
                    assert!(
                        (out[i] - want).abs() <= tol,
                        "{what} out {i} {} {want}",
                        out[i]
                    );
                }
            }
        }
    }
}
