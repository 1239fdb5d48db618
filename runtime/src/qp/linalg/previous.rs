//! The kernels [`super::cholesky`] and [`super::invert_factor`] replaced (the two-row
//! versions of 2026-12-17), kept for the side-by-side bench (`bench-kernels`) and as a
//! second, differently ordered computation in the tests.

use super::{Arith, Factor, NEGATIVE_PIVOT};

/// The previous body of [`super::cholesky`] (right-looking, panels of four rows, two
/// trailing rows per pass).
#[inline(always)]
pub(super) fn cholesky_in<M: Arith>(
    H: &[f64],
    shift: f64,
    n: usize,
    U: &mut [f64],
    pivot_tol: f64,
) -> Factor {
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

/// The previous body of [`super::invert_factor`] (row by row, two rows per pass; the first
/// two rows of U are scratch).
#[inline(always)]
pub(super) fn invert_factor_in<M: Arith>(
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
