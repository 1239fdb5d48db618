//! Kernels of the blocked warm start ([`super::super::solver`]): the starting working set's
//! normals are reduced four at a time and J is formed by blocks of four reflections, instead
//! of one member and one reflection at a time; and the deferred start's kernels for one
//! vector (its reflections in turn, a member's reflection with its dependency test).
//!
//! Reflections use the layout of the deferred start: reflection k of a row-major matrix `V`
//! with row stride `ld` is `H_k = I - tau_k v_k v_k'` with `v_k = e_k + V[k][k+1..len]` (zero
//! before k).

#[cfg(all(feature = "std", target_arch = "x86_64"))]
use super::Fused;
#[cfg(all(feature = "std", target_arch = "x86_64"))]
use super::fused;
use super::{Arith, Plain};

dispatch! {
    /// y = L^-1 y in place for four vectors y stored interleaved (`G[4 t + l]` is entry t of
    /// vector l, `G` 4 n long), with L' in `U` ([`super::cholesky`]): every operation acts on
    /// the four at once, the pivots four at a time, the rest of the vectors updated by eight
    /// pivots per pass (leading entries zero in all four are skipped).
    fn forward_solve_four / forward_solve_four_fused(U: &[f64], n: usize, G: &mut [f64]) = forward_solve_four_in;
}

/// Rows j..j+4 of U from column j on (four columns of L from row j).
#[inline(always)]
fn four_rows(U: &[f64], n: usize, j: usize) -> [&[f64]; 4] {
    // Written out: `core::array::from_fn` became a call per four rows.
    let row = |k: usize| &U[(j + k) * n + j..(j + k + 1) * n];
    [row(0), row(1), row(2), row(3)]
}

/// Solves the four pivots `g` (G's entries j..j+4, 16 long) with the leading 4 x 4 block of
/// `u` ([`four_rows`] at j) and returns them by pivot.
#[inline(always)]
fn solve_pivots<M: Arith>(u: [&[f64]; 4], g: &mut [f64]) -> [[f64; 4]; 4] {
    let (Some(d0), Some(d1), Some(d2), Some(d3)) = (
        u[0].first_chunk::<4>(),
        u[1].first_chunk::<4>(),
        u[2].first_chunk::<4>(),
        u[3].first_chunk::<4>(),
    ) else {
        unreachable!("four pivots");
    };
    let lane = |k: usize| [g[4 * k], g[4 * k + 1], g[4 * k + 2], g[4 * k + 3]];
    let (mut p0, mut p1, mut p2, mut p3) = (lane(0), lane(1), lane(2), lane(3));
    for l in 0..4 {
        p0[l] *= d0[0];
    }
    for l in 0..4 {
        p1[l] = M::madd(-d0[1], p0[l], p1[l]) * d1[1];
    }
    for l in 0..4 {
        p2[l] = M::madd(-d1[2], p1[l], M::madd(-d0[2], p0[l], p2[l])) * d2[2];
    }
    for l in 0..4 {
        p3[l] = M::madd(
            -d2[3],
            p2[l],
            M::madd(-d1[3], p1[l], M::madd(-d0[3], p0[l], p3[l])),
        ) * d3[3];
    }
    g[..4].copy_from_slice(&p0);
    g[4..8].copy_from_slice(&p1);
    g[8..12].copy_from_slice(&p2);
    g[12..16].copy_from_slice(&p3);
    [p0, p1, p2, p3]
}

/// g - c'p for one entry g of the four vectors (four lanes), c the entry's four coefficients
/// of the pivots p.
#[inline(always)]
fn sub_pivots<M: Arith>(g: [f64; 4], c: [f64; 4], p: &[[f64; 4]; 4]) -> [f64; 4] {
    core::array::from_fn(|l| M::sub4(g[l], c, [p[0][l], p[1][l], p[2][l], p[3][l]]))
}

/// Entry e of the four vectors as one value.
#[inline(always)]
fn entry(g: &[f64], e: usize) -> [f64; 4] {
    [g[4 * e], g[4 * e + 1], g[4 * e + 2], g[4 * e + 3]]
}

#[inline(always)]
fn forward_solve_four_in<M: Arith>(U: &[f64], n: usize, G: &mut [f64]) {
    let G = &mut G[..4 * n];
    let mut j = G.iter().position(|v| *v != 0.0).map_or(n, |p| p / 4);
    // Eight pivots per pass over the rest: each entry takes the update of the first four,
    // then of the next four (the operations of two passes of four, in their order, with the
    // entry loaded and stored once). Slices whose lengths the loops can see, with one bounds
    // check per four entries: with none, LLVM's loop vectorizer takes the loop and transposes
    // the lanes (a third more instructions); with one per entry (indices), they were four of
    // thirteen instructions per entry.
    while j + 8 <= n {
        // All rows cut to one length, so that a step's bounds checks are one comparison.
        let m = n - j;
        let (ua, ub) = (four_rows(U, n, j), four_rows(U, n, j + 4));
        let ua = [&ua[0][..m], &ua[1][..m], &ua[2][..m], &ua[3][..m]];
        let ub = [
            &ub[0][..m - 4],
            &ub[1][..m - 4],
            &ub[2][..m - 4],
            &ub[3][..m - 4],
        ];
        let (pivots, rest) = G[4 * j..].split_at_mut(32);
        let (ga, gb) = pivots.split_at_mut(16);
        let pa = solve_pivots::<M>(ua, ga);
        for e in 0..4 {
            let c = [ua[0][4 + e], ua[1][4 + e], ua[2][4 + e], ua[3][4 + e]];
            let v = sub_pivots::<M>(entry(gb, e), c, &pa);
            gb[4 * e..4 * e + 4].copy_from_slice(&v);
        }
        let pb = solve_pivots::<M>(ub, gb);
        // Entry j + 8 + i is column 8 + i of ua, 4 + i of ub.
        let mut rows = rest.chunks_exact_mut(16);
        let mut t = 8;
        for g in &mut rows {
            let a = [
                &ua[0][t..t + 4],
                &ua[1][t..t + 4],
                &ua[2][t..t + 4],
                &ua[3][t..t + 4],
            ];
            let b = [
                &ub[0][t - 4..t],
                &ub[1][t - 4..t],
                &ub[2][t - 4..t],
                &ub[3][t - 4..t],
            ];
            for e in 0..4 {
                let v = sub_pivots::<M>(entry(g, e), [a[0][e], a[1][e], a[2][e], a[3][e]], &pa);
                let v = sub_pivots::<M>(v, [b[0][e], b[1][e], b[2][e], b[3][e]], &pb);
                g[4 * e..4 * e + 4].copy_from_slice(&v);
            }
            t += 4;
        }
        for g in rows.into_remainder().chunks_exact_mut(4) {
            let v = sub_pivots::<M>(entry(g, 0), [ua[0][t], ua[1][t], ua[2][t], ua[3][t]], &pa);
            let s = t - 4;
            let v = sub_pivots::<M>(v, [ub[0][s], ub[1][s], ub[2][s], ub[3][s]], &pb);
            g.copy_from_slice(&v);
            t += 1;
        }
        j += 8;
    }
    if j + 4 <= n {
        let u = four_rows(U, n, j);
        let (pivots, rest) = G[4 * j..].split_at_mut(16);
        let p = solve_pivots::<M>(u, pivots);
        for (e, g) in rest.chunks_exact_mut(4).enumerate() {
            let t = 4 + e;
            let v = sub_pivots::<M>(entry(g, 0), [u[0][t], u[1][t], u[2][t], u[3][t]], &p);
            g.copy_from_slice(&v);
        }
        j += 4;
    }
    for i in j..n {
        let row = &U[i * n..(i + 1) * n];
        let mut p = [G[4 * i], G[4 * i + 1], G[4 * i + 2], G[4 * i + 3]];
        for l in 0..4 {
            p[l] *= row[i];
        }
        G[4 * i..4 * i + 4].copy_from_slice(&p);
        for (g, &a) in G[4 * (i + 1)..].chunks_exact_mut(4).zip(&row[i + 1..]) {
            for l in 0..4 {
                g[l] = M::madd(-a, p[l], g[l]);
            }
        }
    }
}

dispatch! {
    /// Copies the first `g` lanes of the interleaved `G` (entry t of lane r at 4 t + r, as
    /// [`forward_solve_four`] leaves them) into the columns q..q + g of `R` (row stride
    /// `ld`), entries 0..nw: a group of four as one 4 x 4 transpose per four entries (in the
    /// AVX2 copy four loads, the shuffles and four stores) instead of a strided gather per
    /// column.
    fn lanes_to_columns / lanes_to_columns_fused(G: &[f64], g: usize, R: &mut [f64], ld: usize, q: usize, nw: usize) = lanes_to_columns_in;
}

#[inline(always)]
fn lanes_to_columns_in<M: Arith>(
    G: &[f64],
    g: usize,
    R: &mut [f64],
    ld: usize,
    q: usize,
    nw: usize,
) {
    let G = &G[..4 * nw];
    if g == 4 {
        let (c0, rest) = R[q * ld..].split_at_mut(ld);
        let (c1, rest) = rest.split_at_mut(ld);
        let (c2, c3) = rest.split_at_mut(ld);
        let cols = c0[..nw].iter_mut().zip(&mut c1[..nw]).zip(&mut c2[..nw]);
        for ((((a, b), c), d), gt) in cols.zip(&mut c3[..nw]).zip(G.chunks_exact(4)) {
            *a = gt[0];
            *b = gt[1];
            *c = gt[2];
            *d = gt[3];
        }
        return;
    }
    for r in 0..g {
        let col = &mut R[(q + r) * ld..(q + r) * ld + nw];
        for (cv, gt) in col.iter_mut().zip(G.chunks_exact(4)) {
            *cv = gt[r];
        }
    }
}

dispatch! {
    /// Applies the reflections H_k of `V` (module docs; weights `tau`) for k in from..to to one
    /// vector g in turn (g = H_k g), or from the last back with `backward`: the forward pass
    /// leaves H_{to-1} .. H_from g, the backward one H_from .. H_{to-1} g. v_k is zero from
    /// `ends[k]` on (g.len() for k beyond `ends`). Each is s = tau_k (g_k + v_k'g[k+1..]),
    /// g_k -= s, g[k+1..] -= s v_k: in the plain copy the operations of [`super::dot`] and
    /// [`super::axpy`] (bit for bit the one-at-a-time reflections it replaced), in the fused
    /// one four-wide fused multiply-adds (the plain copy's two-wide loops were six
    /// instructions per entry, a third of a warm C-Runner tick's start).
    fn reflect_range / reflect_range_fused(V: &[f64], ld: usize, from: usize, to: usize, tau: &[f64], ends: &[usize], g: &mut [f64], backward: bool) = reflect_range_in;
}

#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn reflect_range_in<M: Arith>(
    V: &[f64],
    ld: usize,
    from: usize,
    to: usize,
    tau: &[f64],
    ends: &[usize],
    g: &mut [f64],
    backward: bool,
) {
    // A loop per direction around an always-inlined step: a closure would be compiled
    // apart from the fused copy, without its target features (a call of the software fma).
    if backward {
        for k in (from..to).rev() {
            reflect_one_in::<M>(V, ld, k, tau[k], ends, g);
        }
    } else {
        for k in from..to {
            reflect_one_in::<M>(V, ld, k, tau[k], ends, g);
        }
    }
}

/// g = H_k g for [`reflect_range`].
#[inline(always)]
fn reflect_one_in<M: Arith>(
    V: &[f64],
    ld: usize,
    k: usize,
    tk: f64,
    ends: &[usize],
    g: &mut [f64],
) {
    if tk == 0.0 {
        return;
    }
    let end = ends.get(k).map_or(g.len(), |&e| e.min(g.len()));
    let v = &V[k * ld + k + 1..k * ld + end];
    let g = &mut g[..end];
    let s = tk * (g[k] + lane_dot::<M>(v, &g[k + 1..]));
    g[k] -= s;
    M::axpy(-s, v, &mut g[k + 1..]);
}

/// a'b for [`reflect_range`]: in the plain copy the operations of [`super::dot`] (four
/// accumulators summed as (s0 + s2) + (s1 + s3), then the tail), in the fused one two rows
/// of four accumulators, each a four-wide fused multiply-add per eight entries (the fused
/// [`Arith::dot`] became two-wide shuffles here, 2.6 instructions per entry; one row of
/// four, two-wide operations).
#[inline(always)]
fn lane_dot<M: Arith>(a: &[f64], b: &[f64]) -> f64 {
    let b = &b[..a.len()];
    if M::WIDE {
        let (mut lo, mut hi) = ([0.0f64; 4], [0.0f64; 4]);
        let (ca, cb) = (a.chunks_exact(8), b.chunks_exact(8));
        let (ra, rb) = (ca.remainder(), cb.remainder());
        for (x, y) in ca.zip(cb) {
            for l in 0..4 {
                lo[l] = M::madd(x[l], y[l], lo[l]);
            }
            for l in 0..4 {
                hi[l] = M::madd(x[4 + l], y[4 + l], hi[l]);
            }
        }
        let mut t = ((lo[0] + hi[0]) + (lo[2] + hi[2])) + ((lo[1] + hi[1]) + (lo[3] + hi[3]));
        for (x, y) in ra.iter().zip(rb) {
            t = M::madd(*x, *y, t);
        }
        return t;
    }
    let mut acc = [0.0f64; 4];
    let (ca, cb) = (a.chunks_exact(4), b.chunks_exact(4));
    let (ra, rb) = (ca.remainder(), cb.remainder());
    for (x, y) in ca.zip(cb) {
        for l in 0..4 {
            acc[l] = M::madd(x[l], y[l], acc[l]);
        }
    }
    let mut t = (acc[0] + acc[2]) + (acc[1] + acc[3]);
    for (x, y) in ra.iter().zip(rb) {
        t = M::madd(*x, *y, t);
    }
    t
}

dispatch! {
    /// The reflection that adds a member of a deferred start whose d = J'n is in `col` (the
    /// working dimension long) at position q (< col.len()), if d[q..] is not negligible:
    /// |d[q..]|^2 > tol |d|^2 (the dependency test), else None and `col` as it was. Then
    /// `col[q]` becomes alpha = -sign(d_q) |d[q..]| (R's diagonal entry) and `col[q+1..]` the
    /// reflection vector below its leading 1 (the layout of the module docs); returns its
    /// weight tau (0 if d[q+1..] is zero). One pass for the sums of squares before and after
    /// q (the test's two sums and the reflection's norm were three passes of the baseline
    /// arithmetic, a tenth of a warm C-Runner tick's start).
    fn member_reflection / member_reflection_fused(col: &mut [f64], q: usize, tol: f64) -> Option<f64> = member_reflection_in;
}

#[inline(always)]
fn member_reflection_in<M: Arith>(col: &mut [f64], q: usize, tol: f64) -> Option<f64> {
    let (head, rest) = col.split_at_mut(q);
    let (x0, tail) = rest.split_first_mut()?;
    let head_sq = lane_dot::<M>(head, head);
    let tail_sq = lane_dot::<M>(tail, tail);
    let zn = M::madd(*x0, *x0, tail_sq);
    // Independent only if the test holds (false for NaN).
    let independent = zn > tol * (head_sq + zn);
    if !independent {
        return None;
    }
    if tail_sq > 0.0 {
        let norm = M::sqrt(zn);
        let alpha = if *x0 > 0.0 { -norm } else { norm };
        let v0 = *x0 - alpha;
        *x0 = alpha;
        for cv in tail.iter_mut() {
            *cv /= v0;
        }
        Some(2.0 * v0 * v0 / M::madd(v0, v0, tail_sq))
    } else {
        tail.fill(0.0);
        Some(0.0)
    }
}

dispatch! {
    /// Applies the reflections H_0 .. H_{nref-1} of `V` (module docs; weights `tau`) in turn
    /// to four vectors stored interleaved (as in [`forward_solve_four`], `G` 4 len long):
    /// g = H_k g, the four at once. v_k is zero from `ends[k]` on (len for k beyond `ends`):
    /// H_k only touches entries k..ends[k].
    fn reflect_four / reflect_four_fused(V: &[f64], ld: usize, nref: usize, tau: &[f64], ends: &[usize], G: &mut [f64], len: usize) = reflect_four_in;
}

#[inline(always)]
fn reflect_four_in<M: Arith>(
    V: &[f64],
    ld: usize,
    nref: usize,
    tau: &[f64],
    ends: &[usize],
    G: &mut [f64],
    len: usize,
) {
    let G = &mut G[..4 * len];
    for k in 0..nref.min(len) {
        let tk = tau[k];
        if tk == 0.0 {
            continue;
        }
        let end = ends.get(k).map_or(len, |&e| e.clamp(k + 1, len));
        let v = &V[k * ld + k + 1..k * ld + end];
        let (head, tail) = G[..4 * end].split_at_mut(4 * (k + 1));
        let gk = &mut head[4 * k..];
        // s = g_k + v'g[k+1..] per vector, four partial sums over t.
        let (mut a0, mut a1, mut a2, mut a3) = ([0.0f64; 4], [0.0f64; 4], [0.0f64; 4], [0.0f64; 4]);
        let blocks = tail.chunks_exact(16).zip(v.chunks_exact(4));
        for (g, w) in blocks {
            for l in 0..4 {
                a0[l] = M::madd(w[0], g[l], a0[l]);
            }
            for l in 0..4 {
                a1[l] = M::madd(w[1], g[4 + l], a1[l]);
            }
            for l in 0..4 {
                a2[l] = M::madd(w[2], g[8 + l], a2[l]);
            }
            for l in 0..4 {
                a3[l] = M::madd(w[3], g[12 + l], a3[l]);
            }
        }
        let done = 4 * (v.len() / 4);
        for (g, &w) in tail[4 * done..].chunks_exact(4).zip(&v[done..]) {
            for l in 0..4 {
                a0[l] = M::madd(w, g[l], a0[l]);
            }
        }
        let mut c = [0.0f64; 4];
        for l in 0..4 {
            c[l] = tk * (gk[l] + ((a0[l] + a1[l]) + (a2[l] + a3[l])));
            gk[l] -= c[l];
        }
        // Four entries per step: a group of 16 is too wide for the loop vectorizer, which
        // would otherwise transpose the lanes; each entry is one four-lane operation.
        let mut blocks = tail.chunks_exact_mut(16);
        for (g, w) in (&mut blocks).zip(v.chunks_exact(4)) {
            for l in 0..4 {
                g[l] = M::madd(-w[0], c[l], g[l]);
            }
            for l in 0..4 {
                g[4 + l] = M::madd(-w[1], c[l], g[4 + l]);
            }
            for l in 0..4 {
                g[8 + l] = M::madd(-w[2], c[l], g[8 + l]);
            }
            for l in 0..4 {
                g[12 + l] = M::madd(-w[3], c[l], g[12 + l]);
            }
        }
        let rest = blocks.into_remainder();
        for (g, &w) in rest.chunks_exact_mut(4).zip(&v[done..]) {
            for l in 0..4 {
                g[l] = M::madd(-w, c[l], g[l]);
            }
        }
    }
}

dispatch! {
    /// Applies the reflections H_k0 .. H_{k0+b-1} of `V` (module docs; weights tau[..b], b <= 4)
    /// in turn to the rows k0..len of the row-major `Mt` (row stride `ld`, rows `len` long): as
    /// one block, rows_new = (I - Y T' Y') rows with Y = [v_k0 .. v_{k0+b-1}] and T the
    /// upper triangular factor of H_k0 .. H_{k0+b-1} = I - Y T Y', so every row of Mt is read
    /// twice and written once per four reflections. The four v are zero from `end` on (at most
    /// len): rows from there are left alone. `W` (4 len) is scratch.
    fn block_reflect / block_reflect_fused(V: &[f64], ld: usize, k0: usize, b: usize, tau: &[f64], Mt: &mut [f64], len: usize, end: usize, W: &mut [f64]) = block_reflect_in;
}

#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn block_reflect_in<M: Arith>(
    V: &[f64],
    ld: usize,
    k0: usize,
    b: usize,
    tau: &[f64],
    Mt: &mut [f64],
    len: usize,
    end: usize,
    W: &mut [f64],
) {
    let b = b.min(4).min(len.saturating_sub(k0));
    if b == 0 {
        return;
    }
    // Rows from `end` on have zero coefficients in all four reflections.
    let rows = end.clamp(k0 + b, len);
    // T: T[i][i] = tau_i, T[..i][i] = -tau_i T[..i][..i] (Y[:, ..i]' v_i).
    let mut T = [[0.0f64; 4]; 4];
    for i in 0..b {
        let ki = k0 + i;
        let vi = &V[ki * ld + ki + 1..ki * ld + rows];
        let mut y = [0.0f64; 4];
        for (l, yl) in y.iter_mut().enumerate().take(i) {
            let kl = k0 + l;
            let vl = &V[kl * ld..kl * ld + rows];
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
        while j + 4 <= rows {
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
        while j < rows {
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
    while j < rows {
        if j + 1 < rows {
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

    /// Reflections of 9-long vectors in the deferred layout (rows of V, stride ld), v_k zero
    /// from ends[k] on.
    fn reflections(
        ld: usize,
        len: usize,
        count: usize,
        ends: &[usize],
    ) -> (std::vec::Vec<f64>, std::vec::Vec<f64>) {
        let mut V = std::vec![0.0; count * ld];
        let mut tau = std::vec![0.0; count];
        for k in 0..count {
            let mut ss = 1.0;
            for j in k + 1..ends[k].min(len) {
                let v = (((k * 5 + j * 13) % 17) as f64 / 17.0 - 0.5) * 0.8;
                V[k * ld + j] = v;
                ss += v * v;
            }
            tau[k] = if k == 2 { 0.0 } else { 2.0 / ss };
        }
        (V, tau)
    }

    /// Lane l of four interleaved vectors.
    fn lane(G: &[f64], l: usize) -> std::vec::Vec<f64> {
        G.chunks_exact(4).map(|t| t[l]).collect()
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

    /// [`forward_solve_four`] (or its plain copy) of the four interleaved vectors in G against
    /// one [`forward_solve`] per vector.
    fn assert_four_solves(U: &[f64], n: usize, mut G: std::vec::Vec<f64>, plain: bool) {
        let mut want: std::vec::Vec<_> = (0..4).map(|l| lane(&G, l)).collect();
        for w in &mut want {
            forward_solve(U, n, w);
        }
        if plain {
            forward_solve_four_in::<Plain>(U, n, &mut G);
        } else {
            forward_solve_four(U, n, &mut G);
        }
        for (l, w) in want.iter().enumerate() {
            for (a, b) in lane(&G, l).iter().zip(w) {
                assert!(
                    (a - b).abs() <= 1e-13 * (1.0 + b.abs()),
                    "n {n} lane {l}: {a} {b}"
                );
            }
        }
    }

    /// The four-vector solve against one solve per vector at orders that take every path
    /// (passes of eight pivots, one of four, single pivots), with leading zeros.
    #[test]
    fn forward_solve_four_matches_single_solves() {
        for n in [1, 3, 4, 7, 8, 12, 13, 17, 22] {
            let mut H = spd(n);
            for i in 0..n {
                H[i * n + i] += 2.0;
            }
            let mut U = std::vec![0.0; n * n];
            assert_eq!(cholesky(&H, 0.0, n, &mut U, 1e-14), Factor::Ok);
            for plain in [true, false] {
                let mut G = std::vec![0.0; 4 * n];
                for t in n / 3..n {
                    for l in 0..4 {
                        G[4 * t + l] = ((l * 5 + t * 3) % 7) as f64 - 3.0;
                    }
                }
                assert_four_solves(&U, n, G, plain);
            }
        }
    }

    /// Lane r of G lands in column q + r of R (entries 0..nw) for every group size, in both
    /// copies; the rest of R (other columns, entries past nw) stays as it was.
    #[test]
    fn lanes_to_columns_transposes_the_group() {
        let (ld, q) = (11, 2);
        for nw in [0, 1, 3, 4, 5, 9, 11] {
            for g in 1..=4 {
                for plain in [true, false] {
                    let G: std::vec::Vec<f64> = (0..4 * nw).map(|k| k as f64 + 0.5).collect();
                    let mut R = std::vec![-1.0; 7 * ld];
                    if plain {
                        lanes_to_columns_in::<Plain>(&G, g, &mut R, ld, q, nw);
                    } else {
                        lanes_to_columns(&G, g, &mut R, ld, q, nw);
                    }
                    for (k, v) in R.iter().enumerate() {
                        let (c, t) = (k / ld, k % ld);
                        let want = if c >= q && c < q + g && t < nw {
                            G[4 * t + c - q]
                        } else {
                            -1.0
                        };
                        assert_eq!(*v, want, "nw {nw} g {g} column {c} entry {t}");
                    }
                }
            }
        }
    }

    /// The member's reflection maps d[q..] to alpha e_q with |alpha| = |d[q..]| in both
    /// copies; a negligible d[q..] is dependent (col untouched), a zero tail has tau 0.
    #[test]
    fn member_reflection_reflects_the_tail() {
        for plain in [true, false] {
            let run = |col: &mut [f64], q: usize, tol: f64| {
                if plain {
                    member_reflection_in::<Plain>(col, q, tol)
                } else {
                    member_reflection(col, q, tol)
                }
            };
            for (len, q) in [(9, 3), (13, 0), (12, 4), (2, 1)] {
                let d: std::vec::Vec<f64> = (0..len).map(|i| ((i * 7) % 5) as f64 - 1.5).collect();
                let mut col = d.clone();
                let tau = run(&mut col, q, 1e-12).expect("independent");
                let alpha = col[q];
                let norm = d[q..].iter().map(|v| v * v).sum::<f64>().sqrt();
                assert!((alpha.abs() - norm).abs() <= 1e-14 * norm, "{alpha} {norm}");
                assert_eq!(col[..q], d[..q]);
                // (I - tau v v') d[q..] with v = e_q + col[q+1..].
                let v: std::vec::Vec<f64> = core::iter::once(1.0)
                    .chain(col[q + 1..].iter().copied())
                    .collect();
                let s = tau * v.iter().zip(&d[q..]).map(|(a, b)| a * b).sum::<f64>();
                for (k, (vk, dk)) in v.iter().zip(&d[q..]).enumerate() {
                    let want = if k == 0 { alpha } else { 0.0 };
                    assert!((dk - s * vk - want).abs() <= 1e-13 * norm, "{k}");
                }
            }
            let mut col = [3.0, -4.0, 1e-9, 2e-9];
            assert_eq!(run(&mut col, 2, 1e-12), None);
            assert_eq!(col, [3.0, -4.0, 1e-9, 2e-9]);
            let mut col = [1.0, -2.0, 0.0, 0.0];
            assert_eq!(run(&mut col, 1, 1e-12), Some(0.0));
            assert_eq!(col, [1.0, -2.0, 0.0, 0.0]);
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
            // Four vectors interleaved, the last zero (a group of three members), leading zeros.
            let mut G = std::vec![0.0; 4 * n];
            for t in 0..n {
                for l in 0..3 {
                    if t >= l {
                        G[4 * t + l] = ((l * 3 + t * 7) % 5) as f64 - 2.0;
                    }
                }
            }
            assert_four_solves(&U, n, G, plain);
            // Full reflections, then reflections that end early (v_k zero from ends[k]; the
            // first block of four ends at 6): the kernels get V with garbage from the end on,
            // which they must not read.
            let (len, count) = (9, 7);
            for ends in [[len; 7], [2, 4, 5, 6, 8, 9, 9]] {
                let (V, tau) = reflections(ld, len, count, &ends);
                let garbage = |from: &dyn Fn(usize) -> usize| {
                    let mut Vg = V.clone();
                    for k in 0..count {
                        Vg[k * ld + from(k)..k * ld + len].fill(7.0);
                    }
                    Vg
                };
                let Vf = garbage(&|k| ends[k]);
                let block_end = |k: usize| {
                    ends[k / 4 * 4..(k / 4 * 4 + 4).min(count)]
                        .iter()
                        .copied()
                        .max()
                        .unwrap_or(len)
                };
                let Vb = garbage(&block_end);
                let mut G = std::vec![0.0; 4 * len];
                for (i, g) in G.iter_mut().enumerate() {
                    *g = ((i * 11) % 7) as f64 - 3.0;
                }
                let G0 = G.clone();
                let mut want: std::vec::Vec<_> = (0..4).map(|l| lane(&G, l)).collect();
                for w in &mut want {
                    for k in 0..count {
                        reflect_one(&V, ld, k, tau[k], w);
                    }
                }
                if plain {
                    reflect_four_in::<Plain>(&Vf, ld, count, &tau, &ends, &mut G, len);
                } else {
                    reflect_four(&Vf, ld, count, &tau, &ends, &mut G, len);
                }
                for (l, w) in want.iter().enumerate() {
                    for (a, b) in lane(&G, l).iter().zip(w) {
                        assert!((a - b).abs() <= 1e-13 * (1.0 + b.abs()), "{a} {b}");
                    }
                }
                // One vector, forward over a middle range and backward over all.
                let g0 = lane(&G0, 0);
                for (from, to, backward) in [(1, 6, false), (0, count, true)] {
                    let mut want = g0.clone();
                    let ks: std::vec::Vec<usize> = if backward {
                        (from..to).rev().collect()
                    } else {
                        (from..to).collect()
                    };
                    for &k in &ks {
                        reflect_one(&V, ld, k, tau[k], &mut want);
                    }
                    let mut g = g0.clone();
                    if plain {
                        reflect_range_in::<Plain>(&Vf, ld, from, to, &tau, &ends, &mut g, backward);
                    } else {
                        reflect_range(&Vf, ld, from, to, &tau, &ends, &mut g, backward);
                    }
                    for (a, b) in g.iter().zip(&want) {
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
                    let end = block_end(k0);
                    if plain {
                        block_reflect_in::<Plain>(
                            &Vb,
                            ld,
                            k0,
                            b,
                            &tau[k0..],
                            &mut Mt,
                            len,
                            end,
                            &mut W,
                        );
                    } else {
                        block_reflect(&Vb, ld, k0, b, &tau[k0..], &mut Mt, len, end, &mut W);
                    }
                }
                for (a, b) in Mt.iter().zip(&want) {
                    assert!((a - b).abs() <= 1e-12 * (1.0 + b.abs()), "{a} {b}");
                }
            }
        }
    }
}
