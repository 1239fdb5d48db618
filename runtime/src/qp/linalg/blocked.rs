//! Kernels of the blocked warm start ([`super::super::solver`]): the starting working set's
//! normals are reduced four at a time and J is formed by blocks of four reflections, instead
//! of one member and one reflection at a time.
//!
//! Reflections use the layout of the deferred start: reflection k of a row-major matrix `V`
//! with row stride `ld` is `H_k = I - tau_k v_k v_k'` with `v_k = e_k + V[k][k+1..len]` (zero
//! before k).

#[cfg(all(feature = "std", target_arch = "x86_64"))]
use super::Fused;
#[cfg(all(feature = "std", target_arch = "x86_64"))]
use super::fused;
use super::{Arith, Plain};

/// A multiply-add `a b + c` in the arithmetic of [`Arith`] (fused in the AVX2+FMA copies).
trait MulAdd: Arith {
    fn mul_add(a: f64, b: f64, c: f64) -> f64;
}

impl MulAdd for Plain {
    #[inline(always)]
    fn mul_add(a: f64, b: f64, c: f64) -> f64 {
        a * b + c
    }
}

#[cfg(all(feature = "std", target_arch = "x86_64"))]
impl MulAdd for Fused {
    #[inline(always)]
    fn mul_add(a: f64, b: f64, c: f64) -> f64 {
        a.mul_add(b, c)
    }
}

dispatch! {
    /// y = L^-1 y in place for the first `rows` rows of `Y` (row stride `ld`, each `n` long),
    /// with L' in `U` ([`super::cholesky`]): the pivots four at a time, then one pass over the
    /// rest of y per four pivots (the leading zeros of each y are skipped).
    fn forward_solve_rows / forward_solve_rows_fused(U: &[f64], n: usize, Y: &mut [f64], ld: usize, rows: usize) = forward_solve_rows_in;
}

#[inline(always)]
fn forward_solve_rows_in<M: MulAdd>(U: &[f64], n: usize, Y: &mut [f64], ld: usize, rows: usize) {
    for r in 0..rows {
        let y = &mut Y[r * ld..r * ld + n];
        let mut j = y.iter().position(|v| *v != 0.0).unwrap_or(n);
        while j < n {
            let jb = (n - j).min(4);
            // The pivots j..j + jb and their updates among themselves.
            for i in j..j + jb {
                let row = &U[i * n..(i + 1) * n];
                let yi = y[i] * row[i];
                y[i] = yi;
                for t in i + 1..j + jb {
                    y[t] = M::mul_add(-yi, row[t], y[t]);
                }
            }
            let lo = j + jb;
            if jb == 4 && lo < n {
                let len = n - lo;
                let u = |p: usize| &U[(j + p) * n + lo..(j + p) * n + lo + len];
                let (a, b, e, d) = (u(0), u(1), u(2), u(3));
                let c = [y[j], y[j + 1], y[j + 2], y[j + 3]];
                let o = &mut y[lo..lo + len];
                for t in 0..len {
                    o[t] = M::sub4(o[t], c, [a[t], b[t], e[t], d[t]]);
                }
            }
            j = lo;
        }
    }
}

dispatch! {
    /// Applies the reflections H_0 .. H_{nref-1} of `V` (module docs; weights `tau`) in turn
    /// to each of the first `rows` rows of `G` (row stride `ld`, each `len` long): g = H_k g.
    /// Four rows share each pass over v_k.
    fn reflect_rows / reflect_rows_fused(V: &[f64], ld: usize, nref: usize, tau: &[f64], G: &mut [f64], rows: usize, len: usize) = reflect_rows_in;
}

#[inline(always)]
fn reflect_rows_in<M: MulAdd>(
    V: &[f64],
    ld: usize,
    nref: usize,
    tau: &[f64],
    G: &mut [f64],
    rows: usize,
    len: usize,
) {
    let mut r = 0;
    while r + 4 <= rows {
        let block = &mut G[r * ld..];
        let (g0, rest) = block.split_at_mut(ld);
        let (g1, rest) = rest.split_at_mut(ld);
        let (g2, g3) = rest.split_at_mut(ld);
        let mut g = [
            &mut g0[..len],
            &mut g1[..len],
            &mut g2[..len],
            &mut g3[..len],
        ];
        for k in 0..nref.min(len) {
            let tk = tau[k];
            if tk == 0.0 {
                continue;
            }
            let v = &V[k * ld + k + 1..k * ld + len];
            let s = dot_four::<M>(
                v,
                [
                    &g[0][k + 1..],
                    &g[1][k + 1..],
                    &g[2][k + 1..],
                    &g[3][k + 1..],
                ],
            );
            let mut c = [0.0; 4];
            for p in 0..4 {
                c[p] = tk * (g[p][k] + s[p]);
                g[p][k] -= c[p];
            }
            let [y0, y1, y2, y3] = &mut g;
            let m = v.len();
            let (y0, y1, y2, y3) = (
                &mut y0[k + 1..k + 1 + m],
                &mut y1[k + 1..k + 1 + m],
                &mut y2[k + 1..k + 1 + m],
                &mut y3[k + 1..k + 1 + m],
            );
            for t in 0..m {
                let vt = v[t];
                y0[t] = M::mul_add(-c[0], vt, y0[t]);
                y1[t] = M::mul_add(-c[1], vt, y1[t]);
                y2[t] = M::mul_add(-c[2], vt, y2[t]);
                y3[t] = M::mul_add(-c[3], vt, y3[t]);
            }
        }
        r += 4;
    }
    for r in r..rows {
        let g = &mut G[r * ld..r * ld + len];
        for k in 0..nref.min(len) {
            let tk = tau[k];
            if tk == 0.0 {
                continue;
            }
            let v = &V[k * ld + k + 1..k * ld + len];
            let c = tk * (g[k] + M::dot(v, &g[k + 1..]));
            g[k] -= c;
            M::axpy(-c, v, &mut g[k + 1..]);
        }
    }
}

/// v'g_p for four rows g_p at least as long as v (four lanes per row).
#[inline(always)]
fn dot_four<M: MulAdd>(v: &[f64], g: [&[f64]; 4]) -> [f64; 4] {
    let m = v.len();
    let [a, b, c, d] = g.map(|x| &x[..m]);
    let mut s = [[0.0f64; 4]; 4];
    let quads = m / 4;
    for q in 0..quads {
        let o = 4 * q;
        let (vv, aa, bb, cc, dd) = (
            &v[o..o + 4],
            &a[o..o + 4],
            &b[o..o + 4],
            &c[o..o + 4],
            &d[o..o + 4],
        );
        for l in 0..4 {
            s[0][l] = M::mul_add(vv[l], aa[l], s[0][l]);
            s[1][l] = M::mul_add(vv[l], bb[l], s[1][l]);
            s[2][l] = M::mul_add(vv[l], cc[l], s[2][l]);
            s[3][l] = M::mul_add(vv[l], dd[l], s[3][l]);
        }
    }
    let mut out = s.map(|x| (x[0] + x[2]) + (x[1] + x[3]));
    for t in 4 * quads..m {
        out[0] = M::mul_add(v[t], a[t], out[0]);
        out[1] = M::mul_add(v[t], b[t], out[1]);
        out[2] = M::mul_add(v[t], c[t], out[2]);
        out[3] = M::mul_add(v[t], d[t], out[3]);
    }
    out
}

dispatch! {
    /// Applies the reflections H_k0 .. H_{k0+b-1} of `V` (module docs; weights tau[..b], b <= 4)
    /// in turn to the rows k0..len of the row-major `Mt` (row stride `ld`, rows `len` long): as
    /// one block, rows_new = (I - Y T' Y') rows with Y = [v_k0 .. v_{k0+b-1}] and T the
    /// upper triangular factor of H_k0 .. H_{k0+b-1} = I - Y T Y', so every row of Mt is read
    /// twice and written once per four reflections. `W` (4 len) is scratch.
    fn block_reflect / block_reflect_fused(V: &[f64], ld: usize, k0: usize, b: usize, tau: &[f64], Mt: &mut [f64], len: usize, W: &mut [f64]) = block_reflect_in;
}

#[inline(always)]
fn block_reflect_in<M: MulAdd>(
    V: &[f64],
    ld: usize,
    k0: usize,
    b: usize,
    tau: &[f64],
    Mt: &mut [f64],
    len: usize,
    W: &mut [f64],
) {
    let b = b.min(4).min(len.saturating_sub(k0));
    if b == 0 {
        return;
    }
    // T: T[i][i] = tau_i, T[..i][i] = -tau_i T[..i][..i] (Y[:, ..i]' v_i).
    let mut T = [[0.0f64; 4]; 4];
    for i in 0..b {
        let ki = k0 + i;
        let vi = &V[ki * ld + ki + 1..ki * ld + len];
        let mut y = [0.0f64; 4];
        for (l, yl) in y.iter_mut().enumerate().take(i) {
            let kl = k0 + l;
            let vl = &V[kl * ld..kl * ld + len];
            // v_l'v_i = v_l[ki] (v_i[ki] = 1) + the tails.
            *yl = vl[ki] + M::dot(&vl[ki + 1..], vi);
        }
        for l in 0..i {
            let mut s = 0.0;
            for p in l..i {
                s += T[l][p] * y[p];
            }
            T[l][i] = -tau[i] * s;
        }
        T[i][i] = tau[i];
    }
    // Coefficient of row j in v_{k0+i}.
    let coef = |j: usize| -> [f64; 4] {
        let mut c = [0.0f64; 4];
        for (i, ci) in c.iter_mut().enumerate().take(b) {
            let k = k0 + i;
            *ci = if j == k {
                1.0
            } else if j > k {
                V[k * ld + j]
            } else {
                0.0
            };
        }
        c
    };
    let W = &mut W[..4 * len];
    W.fill(0.0);
    {
        let (w01, w23) = W.split_at_mut(2 * len);
        let (w0, w1) = w01.split_at_mut(len);
        let (w2, w3) = w23.split_at_mut(len);
        // W = Y' rows, four rows of Mt per pass, two rows of W at a time.
        let mut j = k0;
        while j + 4 <= len {
            let c = [coef(j), coef(j + 1), coef(j + 2), coef(j + 3)];
            let ci = |i: usize| [c[0][i], c[1][i], c[2][i], c[3][i]];
            let m = |p: usize| &Mt[(j + p) * ld..(j + p) * ld + len];
            let (m0, m1, m2, m3) = (m(0), m(1), m(2), m(3));
            for (wa, wb, ca, cb) in [
                (&mut *w0, &mut *w1, ci(0), ci(1)),
                (&mut *w2, &mut *w3, ci(2), ci(3)),
            ] {
                let (wa, wb) = (&mut wa[..len], &mut wb[..len]);
                for t in 0..len {
                    let mv = [m0[t], m1[t], m2[t], m3[t]];
                    wa[t] = M::add4(wa[t], ca, mv);
                    wb[t] = M::add4(wb[t], cb, mv);
                }
            }
            j += 4;
        }
        while j < len {
            let c = coef(j);
            let mj = &Mt[j * ld..j * ld + len];
            for (w, &cv) in [&mut *w0, &mut *w1, &mut *w2, &mut *w3].into_iter().zip(&c) {
                if cv != 0.0 {
                    M::axpy(cv, mj, w);
                }
            }
            j += 1;
        }
        // W = T' W, column by column.
        for t in 0..len {
            let v = [w0[t], w1[t], w2[t], w3[t]];
            w0[t] = T[0][0] * v[0];
            w1[t] = T[0][1] * v[0] + T[1][1] * v[1];
            w2[t] = (T[0][2] * v[0] + T[1][2] * v[1]) + T[2][2] * v[2];
            w3[t] = (T[0][3] * v[0] + T[1][3] * v[1]) + (T[2][3] * v[2] + T[3][3] * v[3]);
        }
    }
    // rows -= Y W, two rows of Mt per pass over W.
    let (w01, w23) = W.split_at(2 * len);
    let (w0, w1) = w01.split_at(len);
    let (w2, w3) = w23.split_at(len);
    let mut j = k0;
    while j < len {
        if j + 1 < len {
            let (c0, c1) = (coef(j), coef(j + 1));
            let (r0, r1) = Mt[j * ld..(j + 1) * ld + len].split_at_mut(ld);
            let (r0, r1) = (&mut r0[..len], &mut r1[..len]);
            for t in 0..len {
                let wv = [w0[t], w1[t], w2[t], w3[t]];
                r0[t] = M::sub4(r0[t], c0, wv);
                r1[t] = M::sub4(r1[t], c1, wv);
            }
            j += 2;
            continue;
        }
        let c0 = coef(j);
        let r0 = &mut Mt[j * ld..j * ld + len];
        for t in 0..len {
            r0[t] = M::sub4(r0[t], c0, [w0[t], w1[t], w2[t], w3[t]]);
        }
        j += 1;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::qp::linalg::{Factor, cholesky, forward_solve};

    fn spd(n: usize) -> std::vec::Vec<f64> {
        let mut H = std::vec![0.0; n * n];
        for i in 0..n {
            for j in 0..n {
                let v = ((i * 7 + j * 3) % 11) as f64 / 11.0 - 0.5;
                H[i * n + j] += v;
                H[j * n + i] += v;
            }
            H[i * n + i] += n as f64;
        }
        H
    }

    /// Reflections of 9-long vectors in the deferred layout (rows of V, stride ld).
    fn reflections(
        ld: usize,
        len: usize,
        count: usize,
    ) -> (std::vec::Vec<f64>, std::vec::Vec<f64>) {
        let mut V = std::vec![0.0; count * ld];
        let mut tau = std::vec![0.0; count];
        for k in 0..count {
            let mut ss = 1.0;
            for j in k + 1..len {
                let v = (((k * 5 + j * 13) % 17) as f64 / 17.0 - 0.5) * 0.8;
                V[k * ld + j] = v;
                ss += v * v;
            }
            tau[k] = if k == 2 { 0.0 } else { 2.0 / ss };
        }
        (V, tau)
    }

    fn reflect_one(V: &[f64], ld: usize, k: usize, tau: f64, g: &mut [f64]) {
        let len = g.len();
        let mut s = g[k];
        for j in k + 1..len {
            s += V[k * ld + j] * g[j];
        }
        s *= tau;
        g[k] -= s;
        for j in k + 1..len {
            g[j] -= s * V[k * ld + j];
        }
    }

    /// Every kernel against the one-at-a-time arithmetic, in the plain and dispatched copies,
    /// with row counts and lengths that leave remainders of the blocks of four.
    #[test]
    fn blocked_kernels_match_one_at_a_time() {
        let (n, ld) = (11, 13);
        let H = spd(n);
        let mut U = std::vec![0.0; n * n];
        assert_eq!(cholesky(&H, 0.0, n, &mut U, 1e-14), Factor::Ok);
        for plain in [true, false] {
            for rows in [1, 4, 6] {
                let mut Y = std::vec![0.0; rows * ld];
                for r in 0..rows {
                    for j in r.min(3)..n {
                        Y[r * ld + j] = ((r * 3 + j * 7) % 5) as f64 - 2.0;
                    }
                }
                let mut want = Y.clone();
                for r in 0..rows {
                    forward_solve(&U, n, &mut want[r * ld..r * ld + n]);
                }
                if plain {
                    forward_solve_rows_in::<Plain>(&U, n, &mut Y, ld, rows);
                } else {
                    forward_solve_rows(&U, n, &mut Y, ld, rows);
                }
                for (a, b) in Y.iter().zip(&want) {
                    assert!((a - b).abs() <= 1e-13 * (1.0 + b.abs()), "{a} {b}");
                }
            }
            let (len, count) = (9, 7);
            let (V, tau) = reflections(ld, len, count);
            for rows in [3, 4, 5] {
                let mut G = std::vec![0.0; rows * ld];
                for (i, g) in G.iter_mut().enumerate() {
                    *g = ((i * 11) % 7) as f64 - 3.0;
                }
                let mut want = G.clone();
                for r in 0..rows {
                    for k in 0..count {
                        reflect_one(&V, ld, k, tau[k], &mut want[r * ld..r * ld + len]);
                    }
                }
                if plain {
                    reflect_rows_in::<Plain>(&V, ld, count, &tau, &mut G, rows, len);
                } else {
                    reflect_rows(&V, ld, count, &tau, &mut G, rows, len);
                }
                for (a, b) in G.iter().zip(&want) {
                    assert!((a - b).abs() <= 1e-13 * (1.0 + b.abs()), "{a} {b}");
                }
            }
            // Blocks of 4 and 3 reflections (one with tau = 0) on the rows of a 9 x 9 matrix.
            let mut Mt = std::vec![0.0; len * ld];
            for (i, v) in Mt.iter_mut().enumerate() {
                *v = ((i * 5) % 9) as f64 - 4.0;
            }
            let mut want = Mt.clone();
            for k in 0..count {
                // Rows k.. of Mt times H_k: w = rows' v, row_j -= tau v_j w.
                let mut w = std::vec![0.0; len];
                for j in k..len {
                    let vj = if j == k { 1.0 } else { V[k * ld + j] };
                    for t in 0..len {
                        w[t] += vj * want[j * ld + t];
                    }
                }
                for j in k..len {
                    let vj = if j == k { 1.0 } else { V[k * ld + j] };
                    for t in 0..len {
                        want[j * ld + t] -= tau[k] * vj * w[t];
                    }
                }
            }
            let mut W = std::vec![0.0; 4 * len];
            for k0 in [0, 4] {
                let b = (count - k0).min(4);
                if plain {
                    block_reflect_in::<Plain>(&V, ld, k0, b, &tau[k0..], &mut Mt, len, &mut W);
                } else {
                    block_reflect(&V, ld, k0, b, &tau[k0..], &mut Mt, len, &mut W);
                }
            }
            for (a, b) in Mt.iter().zip(&want) {
                assert!((a - b).abs() <= 1e-12 * (1.0 + b.abs()), "{a} {b}");
            }
        }
    }
}
