//! AVX2+FMA copies (through [`dispatch!`]) of vector kernels of the active-set iteration that
//! the solver otherwise runs in the baseline arithmetic: the H^-1 length of a row from L^-T.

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
        let len = n - k;
        let col = |t: usize| &Li[(k + t) * n + k..(k + t) * n + k + len];
        let (c0, c1, c2, c3) = (col(0), col(1), col(2), col(3));
        let o = &mut y[k..k + len];
        for t in 0..len {
            o[t] = M::add4(o[t], c, [c0[t], c1[t], c2[t], c3[t]]);
        }
    }
    for (k, &ak) in a.iter().enumerate().skip(4 * quads) {
        M::axpy(ak, &Li[k * n + k..(k + 1) * n], &mut y[k..]);
    }
    M::dot(y, y)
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
                lower_row_norm_in::<Plain>(&Li, n, &a, &mut tmp)
            } else {
                lower_row_norm(&Li, n, &a, &mut tmp)
            };
            assert!((got - want).abs() <= 1e-12 * want, "{got} {want}");
        }
    }
}
