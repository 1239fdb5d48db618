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

/// The dot products of four rows with x (each row as long as x), sharing the loads of x.
#[inline]
pub(crate) fn dot4(r: [&[f64]; 4], x: &[f64]) -> [f64; 4] {
    let len = x.len();
    let [r0, r1, r2, r3] = r.map(|v| &v[..len]);
    let mut s = [[0.0f64; 2]; 4];
    let pairs = r0
        .chunks_exact(2)
        .zip(r1.chunks_exact(2))
        .zip(r2.chunks_exact(2))
        .zip(r3.chunks_exact(2))
        .zip(x.chunks_exact(2));
    for ((((a, b), c), d), xv) in pairs {
        s[0][0] += a[0] * xv[0];
        s[0][1] += a[1] * xv[1];
        s[1][0] += b[0] * xv[0];
        s[1][1] += b[1] * xv[1];
        s[2][0] += c[0] * xv[0];
        s[2][1] += c[1] * xv[1];
        s[3][0] += d[0] * xv[0];
        s[3][1] += d[1] * xv[1];
    }
    let mut out = s.map(|v| v[0] + v[1]);
    if len % 2 == 1 {
        let k = len - 1;
        let xk = x[k];
        out[0] += r0[k] * xk;
        out[1] += r1[k] * xk;
        out[2] += r2[k] * xk;
        out[3] += r3[k] * xk;
    }
    out
}

/// out = sum_j coef[j] mat_row(first + j)[..out.len()] for the rows of a row-major matrix
/// with row stride ld (four rows per pass over out).
pub(crate) fn combine_rows(mat: &[f64], ld: usize, first: usize, coef: &[f64], out: &mut [f64]) {
    let len = out.len();
    out.fill(0.0);
    let row = |j: usize| &mat[(first + j) * ld..(first + j) * ld + len];
    let quads = coef.len() / 4;
    for b in 0..quads {
        let j = 4 * b;
        let c = [coef[j], coef[j + 1], coef[j + 2], coef[j + 3]];
        let rows = out
            .iter_mut()
            .zip(row(j))
            .zip(row(j + 1))
            .zip(row(j + 2))
            .zip(row(j + 3));
        for ((((o, a), b), e), d) in rows {
            *o += (c[0] * a + c[1] * b) + (c[2] * e + c[3] * d);
        }
    }
    for j in 4 * quads..coef.len() {
        let cj = coef[j];
        if cj != 0.0 {
            axpy(cj, row(j), out);
        }
    }
}

/// y += alpha x.
#[inline]
pub(crate) fn axpy(alpha: f64, x: &[f64], y: &mut [f64]) {
    for (yi, xi) in y.iter_mut().zip(x) {
        *yi += alpha * xi;
    }
}

/// Applies the rotation [c s; -s c] to the pair (a, b) elementwise.
#[inline]
pub(crate) fn rotate(c: f64, s: f64, a: &mut [f64], b: &mut [f64]) {
    for (ai, bi) in a.iter_mut().zip(b.iter_mut()) {
        let (x, y) = (*ai, *bi);
        *ai = c * x + s * y;
        *bi = c * y - s * x;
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
}

/// Separate multiplies and adds, in the order of the plain kernels ([`dot`], [`axpy`]).
struct Plain;

impl Arith for Plain {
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
/// triangle; columns i+1..n of row i zeroed), reading the lower triangle of H. `U` (n x n)
/// is scratch (it receives L' on the way), `tmp` has length n.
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

dispatch! {
    /// H + shift I = LL': L' into `U` (n x n row-major upper triangle, with the reciprocals
    /// 1/L_jj on its diagonal: the solves multiply; below the diagonal U is neither written
    /// nor read), reading the lower triangle of H.
    fn cholesky / cholesky_fused(H: &[f64], shift: f64, n: usize, U: &mut [f64], pivot_tol: f64) -> Factor = cholesky_in;
}

dispatch! {
    /// L^-1 into `out` (row-major with row stride `ld >= n`, lower triangle; columns i+1..n
    /// of row i zeroed) from L' in `U` ([`cholesky`]), whose first two rows are scratch
    /// afterwards; `tmp` has length n.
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

/// The body of [`cholesky`].
#[inline(always)]
fn cholesky_in<M: Arith>(H: &[f64], shift: f64, n: usize, U: &mut [f64], pivot_tol: f64) -> Factor {
    let scale = (0..n).fold(0.0f64, |a, i| a.max(H[i * n + i].abs() + shift));
    // Right-looking Cholesky on U = L' (row-major upper triangle; below its diagonal U is
    // neither written nor read): every update is a contiguous row operation. Panels of four
    // rows are factored, then update the rows below them in one pass each:
    // U[i][i..] -= sum_t U[k+t][i] U[k+t][i..] (exact-length slices: no bounds checks).
    // U = the lower triangle of H transposed (contiguous reads of H's rows).
    for (j, hrow) in H[..n * n].chunks_exact(n).enumerate() {
        for (k, &v) in hrow[..=j].iter().enumerate() {
            U[k * n + j] = v;
        }
    }
    for k in 0..n {
        U[k * n + k] += shift;
    }
    let mut k = 0;
    while k < n {
        let kb = (n - k).min(4);
        for p in k..k + kb {
            let (above, rest) = U.split_at_mut(p * n);
            let rowp = &mut rest[..n];
            for s in k..p {
                let us = &above[s * n..(s + 1) * n];
                M::axpy(-us[p], &us[p..n], &mut rowp[p..n]);
            }
            let hii = H[p * n + p] + shift;
            let s = rowp[p];
            if s <= pivot_tol * hii.abs() || s.is_nan() {
                // Rounding leaves pivots of a semidefinite H at about -n eps |H|: only a
                // clearly negative pivot proves indefiniteness.
                return if s < -NEGATIVE_PIVOT * scale || hii < 0.0 {
                    Factor::NotConvex
                } else {
                    Factor::Singular
                };
            }
            let inv = 1.0 / M::sqrt(s);
            rowp[p] = inv;
            for v in &mut rowp[p + 1..n] {
                *v *= inv;
            }
        }
        let (done, trail) = U.split_at_mut((k + kb) * n);
        let panel = &done[k * n..];
        let rows = n - (k + kb);
        let mut ii = 0;
        while ii < rows {
            let i = k + kb + ii;
            if kb == 4 && ii + 1 < rows {
                // Rows i and i + 1 share the loads of the panel (same sums as one at a time).
                let col = |j: usize| [panel[j], panel[n + j], panel[2 * n + j], panel[3 * n + j]];
                let (c0, c1) = (col(i), col(i + 1));
                let (r0, r1) = trail[ii * n..(ii + 2) * n].split_at_mut(n);
                r0[i] = M::sub4(r0[i], c0, [c0[0], c0[1], c0[2], c0[3]]);
                let (lo, len) = (i + 1, n - i - 1);
                let (o0, o1) = (&mut r0[lo..n], &mut r1[lo..n]);
                let (a, b) = (&panel[lo..lo + len], &panel[n + lo..n + lo + len]);
                let (e, d) = (
                    &panel[2 * n + lo..2 * n + lo + len],
                    &panel[3 * n + lo..3 * n + lo + len],
                );
                for t in 0..len {
                    o0[t] = M::sub4(o0[t], c0, [a[t], b[t], e[t], d[t]]);
                    o1[t] = M::sub4(o1[t], c1, [a[t], b[t], e[t], d[t]]);
                }
                ii += 2;
                continue;
            }
            let rowi = &mut trail[ii * n..(ii + 1) * n];
            if kb == 4 {
                let c = [panel[i], panel[n + i], panel[2 * n + i], panel[3 * n + i]];
                let len = n - i;
                let o = &mut rowi[i..n];
                let (a, b) = (&panel[i..i + len], &panel[n + i..n + i + len]);
                let (e, d) = (
                    &panel[2 * n + i..2 * n + i + len],
                    &panel[3 * n + i..3 * n + i + len],
                );
                for t in 0..len {
                    o[t] = M::sub4(o[t], c, [a[t], b[t], e[t], d[t]]);
                }
            } else {
                for t in 0..kb {
                    let ut = &panel[t * n..(t + 1) * n];
                    M::axpy(-ut[i], &ut[i..n], &mut rowi[i..n]);
                }
            }
            ii += 1;
        }
        k += kb;
    }
    Factor::Ok
}

/// The body of [`invert_factor`].
#[inline(always)]
fn invert_factor_in<M: Arith>(
    U: &mut [f64],
    n: usize,
    ld: usize,
    out: &mut [f64],
    tmp: &mut [f64],
) {
    // L = U' into out.
    for i in 0..n {
        let row = &mut out[i * ld..i * ld + n];
        for (j, v) in row[..=i].iter_mut().enumerate() {
            *v = U[j * n + i];
        }
        row[i + 1..].fill(0.0);
    }
    // In-place inverse, row by row: Linv[i][..i] = -(sum_k L[i][k] Linv[k][..=k]) / L[i][i].
    // Rows k of Linv are zero beyond k: four rows k0..k0+4 touch t[..k0 + 4] only. Rows i and
    // i + 1 share the passes over rows k < i (U, no longer needed, holds their sums).
    let mut i = 0;
    while i < n {
        if i + 1 < n {
            let (t0, t1) = U[..2 * n].split_at_mut(n);
            let (t0, t1) = (&mut t0[..i], &mut t1[..i + 1]);
            t0.fill(0.0);
            t1.fill(0.0);
            let (done, rest) = out.split_at_mut(i * ld);
            let (row_i, rest) = rest.split_at_mut(ld);
            let row_j = &mut rest[..n];
            let quads = i / 4;
            for b in 0..quads {
                let k = 4 * b;
                let c0 = [row_i[k], row_i[k + 1], row_i[k + 2], row_i[k + 3]];
                let c1 = [row_j[k], row_j[k + 1], row_j[k + 2], row_j[k + 3]];
                let len = k + 4;
                let r = |j: usize| &done[(k + j) * ld..(k + j) * ld + len];
                let (a, bb, e, d) = (r(0), r(1), r(2), r(3));
                let (o0, o1) = (&mut t0[..len], &mut t1[..len]);
                for t in 0..len {
                    o0[t] = M::add4(o0[t], c0, [a[t], bb[t], e[t], d[t]]);
                    o1[t] = M::add4(o1[t], c1, [a[t], bb[t], e[t], d[t]]);
                }
            }
            for k in 4 * quads..i {
                let row = &done[k * ld..k * ld + k + 1];
                if row_i[k] != 0.0 {
                    M::axpy(row_i[k], row, &mut t0[..k + 1]);
                }
                if row_j[k] != 0.0 {
                    M::axpy(row_j[k], row, &mut t1[..k + 1]);
                }
            }
            let inv = row_i[i];
            for (o, v) in row_i[..i].iter_mut().zip(t0.iter()) {
                *o = -inv * v;
            }
            row_i[i] = inv;
            // Row i + 1's last term uses the finished row i.
            let lji = row_j[i];
            if lji != 0.0 {
                M::axpy(lji, &row_i[..=i], t1);
            }
            let inv = row_j[i + 1];
            for (o, v) in row_j[..=i].iter_mut().zip(t1.iter()) {
                *o = -inv * v;
            }
            row_j[i + 1] = inv;
            i += 2;
            continue;
        }
        let t = &mut tmp[..i];
        t.fill(0.0);
        let (done, row_i) = out.split_at_mut(i * ld);
        let quads = i / 4;
        for b in 0..quads {
            let k = 4 * b;
            let c = [row_i[k], row_i[k + 1], row_i[k + 2], row_i[k + 3]];
            let len = k + 4;
            let r = |j: usize| &done[(k + j) * ld..(k + j) * ld + len];
            let rows = t[..len].iter_mut().zip(r(0)).zip(r(1)).zip(r(2)).zip(r(3));
            for ((((o, a), b), e), d) in rows {
                *o = M::add4(*o, c, [*a, *b, *e, *d]);
            }
        }
        for k in 4 * quads..i {
            let lik = row_i[k];
            if lik != 0.0 {
                M::axpy(lik, &done[k * ld..k * ld + k + 1], &mut t[..k + 1]);
            }
        }
        let inv = row_i[i];
        for (o, v) in row_i[..i].iter_mut().zip(t.iter()) {
            *o = -inv * v;
        }
        row_i[i] = inv;
        i += 1;
    }
}

/// The body of [`forward_solve`].
#[inline(always)]
fn forward_solve_in<M: Arith>(U: &[f64], n: usize, y: &mut [f64]) {
    let first = y[..n].iter().position(|v| *v != 0.0).unwrap_or(n);
    for j in first..n {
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
    for j in (0..n).rev() {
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
    for (i, (o, &len)) in out.iter_mut().zip(row_len).enumerate() {
        let len = len.min(n);
        *o = M::dot(&A[i * n..i * n + len], &x[..len]);
    }
}

dispatch! {
    /// out[i] = |a_i|^2 for the rows of [`row_products`].
    fn row_squares / row_squares_fused(A: &[f64], n: usize, row_len: &[usize], out: &mut [f64]) = row_squares_in;
}

#[inline(always)]
fn row_squares_in<M: Arith>(A: &[f64], n: usize, row_len: &[usize], out: &mut [f64]) {
    for (i, (o, &len)) in out.iter_mut().zip(row_len).enumerate() {
        let len = len.min(n);
        let row = &A[i * n..i * n + len];
        *o = M::dot(row, row);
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
                cholesky_in::<Plain>(&H, 0.0, n, &mut U, 1e-14)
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
}

// The blocked warm start's kernels (a separate file, after the dispatch! macro they use).
mod blocked;
pub(crate) use blocked::{block_reflect, forward_solve_four, reflect_four};

// A fused copy of the rows' H^-1 length (a separate file, as above).
mod vector;
pub(crate) use vector::lower_row_norm;
