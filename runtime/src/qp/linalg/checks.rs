//! The per-solve scans of the data and of a start's x ([`super::super::solver`]'s validation
//! and violation check) as branch-free passes, with AVX2 copies (through [`dispatch!`]): in
//! the baseline target the compares run two lanes wide and the square roots one at a time.
//! Only compares, adds and correctly rounded square roots: both copies give the same bits.

#[cfg(all(feature = "std", target_arch = "x86_64"))]
use super::Fused;
#[cfg(all(feature = "std", target_arch = "x86_64"))]
use super::fused;
use super::{Arith, Plain};
use crate::qp::INFINITY;

/// `slot[i]` of a row without a slack coordinate (the solver's `NONE`).
const NO_SLOT: usize = usize::MAX;

/// Every entry of the slice is finite in the sense of [`INFINITY`] (false for NaN), one
/// pass without early exit.
#[inline(always)]
fn all_below(v: &[f64]) -> bool {
    v.iter().fold(true, |ok, x| ok & (x.abs() < INFINITY))
}

dispatch! {
    /// Every entry of the lower triangle of the n x n row-major H is finite in the sense of
    /// [`INFINITY`] (false for NaN; the upper triangle is not read).
    fn lower_finite / lower_finite_fused(H: &[f64], n: usize) -> bool = lower_finite_in;
}

#[inline(always)]
fn lower_finite_in<M: Arith>(H: &[f64], n: usize) -> bool {
    let mut ok = true;
    for (i, row) in H[..n * n].chunks_exact(n).enumerate() {
        ok &= all_below(&row[..=i]);
    }
    ok
}

dispatch! {
    /// The sides lo <= hi of every pair are valid (not NaN, lo < +INFINITY, hi > -INFINITY),
    /// and whether some pair is an equality (lo == hi).
    fn sides_scan / sides_scan_fused(lo: &[f64], hi: &[f64]) -> (bool, bool) = sides_scan_in;
}

#[inline(always)]
fn sides_scan_in<M: Arith>(lo: &[f64], hi: &[f64]) -> (bool, bool) {
    lo.iter().zip(hi).fold((true, false), |(ok, eq), (&l, &h)| {
        (
            ok & (l <= h) & (l < INFINITY) & (h > -INFINITY),
            eq | (l == h),
        )
    })
}

dispatch! {
    /// The lengths of the rows (the augmented [a_i; -1] of a soft row, `rho[i] <
    /// INFINITY`) from their squares |a_i|^2 in `sq`, in place: `sq[i] = sqrt(sq[i] + 1)` for
    /// a soft row, `sqrt(sq[i])` for a hard one. None (nothing written) unless every penalty
    /// is a number > 0 and every square is below 1e38 (entries below 1e19; not NaN); else
    /// whether some length is zero.
    fn row_norms / row_norms_fused(sq: &mut [f64], rho: &[f64]) -> Option<bool> = row_norms_in;
}

#[inline(always)]
fn row_norms_in<M: Arith>(sq: &mut [f64], rho: &[f64]) -> Option<bool> {
    let sq = &mut sq[..rho.len()];
    let valid = sq
        .iter()
        .zip(rho)
        .fold(true, |ok, (&ss, &r)| ok & (r > 0.0) & (ss < 1e38));
    if !valid {
        return None;
    }
    let mut zero = false;
    for (s, &r) in sq.iter_mut().zip(rho) {
        let soft = r < INFINITY;
        let nrm = M::sqrt(*s + if soft { 1.0 } else { 0.0 });
        *s = nrm;
        zero |= nrm == 0.0;
    }
    Some(zero)
}

/// v violates a side that is finite in the sense of [`INFINITY`] by more than `tol` times
/// max(scale, |side|), or v is not finite; false if neither side is finite. The test of
/// the solver's violation check for one bound (scale 1) or row (scale |a_i|).
#[inline(always)]
pub(crate) fn violates(v: f64, scale: f64, lo: f64, hi: f64, tol: f64) -> bool {
    let (flo, fhi) = (lo.abs() < INFINITY, hi.abs() < INFINITY);
    let out = !v.is_finite()
        | (flo & (lo - v > tol * scale.max(lo.abs())))
        | (fhi & (v - hi > tol * scale.max(hi.abs())));
    (flo | fhi) & out
}

dispatch! {
    /// Some bound i outside the working set (`state[i] == 0`) is violated by x ([`violates`]
    /// with scale 1; whether x is finite is not checked here).
    fn bounds_violated / bounds_violated_fused(x: &[f64], lo: &[f64], hi: &[f64], state: &[i8], tol: f64) -> bool = bounds_violated_in;
}

#[inline(always)]
fn bounds_violated_in<M: Arith>(x: &[f64], lo: &[f64], hi: &[f64], state: &[i8], tol: f64) -> bool {
    let mut bad = false;
    for (((&v, &l), &h), &st) in x.iter().zip(lo).zip(hi).zip(state) {
        bad |= (st == 0) & violates(v, 1.0, l, h, tol);
    }
    bad
}

dispatch! {
    /// Some row i outside the working set (`state[i] == 0`), of nonzero length `nrm[i]` and
    /// without a slack coordinate (`slot[i]` none), whose value `v[i]` violates a side
    /// ([`violates`] with scale `nrm[i]`). Rows with a coordinate are the caller's.
    fn rows_violated / rows_violated_fused(v: &[f64], nrm: &[f64], lo: &[f64], hi: &[f64], state: &[i8], slot: &[usize], tol: f64) -> bool = rows_violated_in;
}

#[inline(always)]
fn rows_violated_in<M: Arith>(
    v: &[f64],
    nrm: &[f64],
    lo: &[f64],
    hi: &[f64],
    state: &[i8],
    slot: &[usize],
    tol: f64,
) -> bool {
    let mut bad = false;
    let rows = v.iter().zip(nrm).zip(lo).zip(hi).zip(state).zip(slot);
    for (((((&v, &s), &l), &h), &st), &t) in rows {
        let live = (st == 0) & (s != 0.0) & (t == NO_SLOT);
        bad |= live & violates(v, s, l, h, tol);
    }
    bad
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The plain body and the dispatched kernels against the per-entry formulas, on data with
    /// every case of each test (NaN, infinities, the INFINITY threshold, equal sides, zero
    /// rows, states and slots), one entry changed at a time.
    #[test]
    fn scans_match_the_per_entry_tests() {
        let specials = [
            0.0,
            -0.0,
            1.0,
            -2.5,
            1e19,
            -1e19,
            INFINITY,
            -INFINITY,
            2e20,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
        ];
        // The lower triangle only: the upper one may hold anything.
        let n = 7;
        let mut H = std::vec![f64::NAN; n * n];
        for i in 0..n {
            for j in 0..=i {
                H[i * n + j] = 0.5 + (i + j) as f64;
            }
        }
        assert!(lower_finite(&H, n) && lower_finite_in::<Plain>(&H, n));
        for i in 0..n {
            for j in 0..=i {
                for &s in &specials {
                    let mut G = H.clone();
                    G[i * n + j] = s;
                    let want = s.abs() < INFINITY;
                    assert_eq!(lower_finite(&G, n), want, "({i}, {j}) = {s}");
                    assert_eq!(lower_finite_in::<Plain>(&G, n), want);
                }
            }
        }
        // Sides, a pair at a time in a list of valid ones.
        for &l in &specials {
            for &h in &specials {
                for at in [0, 3, 8] {
                    let mut lo = std::vec![-1.0; 9];
                    let mut hi = std::vec![1.0; 9];
                    lo[at] = l;
                    hi[at] = h;
                    let want = (l <= h && l < INFINITY && h > -INFINITY, l == h);
                    assert_eq!(sides_scan(&lo, &hi), want, "{l} {h}");
                    assert_eq!(sides_scan_in::<Plain>(&lo, &hi), want);
                }
            }
        }
        // Row lengths: one row's square and penalty varied among valid ones.
        let rhos = [
            1.0,
            1e3,
            INFINITY,
            f64::INFINITY,
            0.0,
            -1.0,
            f64::NAN,
            1e-300,
        ];
        let squares = [0.0, 4.0, 2.0, 1e37, 1e38, f64::INFINITY, f64::NAN, 1e-310];
        for &r in &rhos {
            for &ss in &squares {
                for at in [0, 5, 10] {
                    let mut rho = std::vec![f64::INFINITY; 11];
                    rho[1] = 2.0;
                    let mut sq: std::vec::Vec<f64> = (0..11).map(|i| (i * i) as f64).collect();
                    rho[at] = r;
                    sq[at] = ss;
                    let valid = rho.iter().zip(&sq).all(|(&r, &s)| r > 0.0 && s < 1e38);
                    let want: std::vec::Vec<f64> = sq
                        .iter()
                        .zip(&rho)
                        .map(|(&s, &r)| libm::sqrt(s + if r < INFINITY { 1.0 } else { 0.0 }))
                        .collect();
                    for plain in [false, true] {
                        let mut got = sq.clone();
                        let z = if plain {
                            row_norms_in::<Plain>(&mut got, &rho)
                        } else {
                            row_norms(&mut got, &rho)
                        };
                        if valid {
                            assert_eq!(z, Some(want.contains(&0.0)), "{r} {ss}");
                            let bits = |v: &[f64]| {
                                v.iter().map(|x| x.to_bits()).collect::<std::vec::Vec<_>>()
                            };
                            assert_eq!(bits(&got), bits(&want), "{r} {ss}");
                        } else {
                            assert_eq!(z, None, "{r} {ss}");
                            assert_eq!(
                                got.iter()
                                    .zip(&sq)
                                    .filter(|(a, b)| a.to_bits() != b.to_bits())
                                    .count(),
                                0
                            );
                        }
                    }
                }
            }
        }
        // Violations: the entry at `at` varied (value, sides, scale, state, slot); the
        // others are inside their sides.
        let tol = 1e-9;
        let values = [
            0.0,
            1.0,
            1.5,
            -1.5,
            1.0 + 2e-9,
            -1.0 - 2e-9,
            1e30,
            f64::INFINITY,
            f64::NAN,
        ];
        let sides = [
            (-1.0, 1.0),
            (f64::NEG_INFINITY, 1.0),
            (-1.0, INFINITY),
            (-INFINITY, INFINITY),
            (-2e20, 1.0),
            (1.0, 1.0),
        ];
        for &v in &values {
            for &(l, h) in &sides {
                for &s in &[0.0, 1.0, 3.0, 1e10] {
                    for st in [0i8, 1, -1] {
                        for t in [NO_SLOT, 4] {
                            let at = 6;
                            let mut x = std::vec![0.25; 10];
                            let mut lo = std::vec![-1.0; 10];
                            let mut hi = std::vec![1.0; 10];
                            let mut nrm = std::vec![2.0; 10];
                            let mut state = std::vec![0i8; 10];
                            let mut slot = std::vec![NO_SLOT; 10];
                            x[at] = v;
                            lo[at] = l;
                            hi[at] = h;
                            nrm[at] = s;
                            state[at] = st;
                            slot[at] = t;
                            let (flo, fhi) = (l.abs() < INFINITY, h.abs() < INFINITY);
                            let out = |sc: f64| {
                                !v.is_finite()
                                    || (flo && l - v > tol * sc.max(l.abs()))
                                    || (fhi && v - h > tol * sc.max(h.abs()))
                            };
                            let bound = st == 0 && (flo || fhi) && out(1.0);
                            let row = st == 0 && s != 0.0 && t == NO_SLOT && (flo || fhi) && out(s);
                            assert_eq!(
                                bounds_violated(&x, &lo, &hi, &state, tol),
                                bound,
                                "{v} {l} {h} {st}"
                            );
                            assert_eq!(
                                bounds_violated_in::<Plain>(&x, &lo, &hi, &state, tol),
                                bound
                            );
                            assert_eq!(
                                rows_violated(&x, &nrm, &lo, &hi, &state, &slot, tol),
                                row,
                                "{v} {l} {h} {s} {st} {t}"
                            );
                            assert_eq!(
                                rows_violated_in::<Plain>(&x, &nrm, &lo, &hi, &state, &slot, tol),
                                row
                            );
                        }
                    }
                }
            }
        }
    }
}
