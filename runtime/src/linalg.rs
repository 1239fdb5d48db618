//! Small fixed-size dense kernels used by generated solvers (in place, no allocation).

/// Cholesky factorization A = L L' in place (lower triangle holds L, the strict upper
/// triangle is left as it was). Returns false when A is not numerically positive definite.
pub fn cholesky_in_place<const N: usize>(A: &mut [[f64; N]; N]) -> bool {
    for j in 0..N {
        let mut d = A[j][j];
        for k in 0..j {
            d -= A[j][k] * A[j][k];
        }
        if d.is_nan() || d <= 0.0 || d.is_infinite() {
            return false;
        }
        let d = libm::sqrt(d);
        A[j][j] = d;
        for i in j + 1..N {
            let mut s = A[i][j];
            for k in 0..j {
                s -= A[i][k] * A[j][k];
            }
            A[i][j] = s / d;
        }
    }
    true
}

/// Solves L L' x = b in place with the factor of [`cholesky_in_place`].
pub fn cholesky_solve<const N: usize>(L: &[[f64; N]; N], b: &mut [f64; N]) {
    for i in 0..N {
        let mut s = b[i];
        for k in 0..i {
            s -= L[i][k] * b[k];
        }
        b[i] = s / L[i][i];
    }
    for i in (0..N).rev() {
        let mut s = b[i];
        for k in i + 1..N {
            s -= L[k][i] * b[k];
        }
        b[i] = s / L[i][i];
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn solves_a_positive_definite_system() {
        let A = [[4.0, 2.0, 0.4], [2.0, 5.0, 1.0], [0.4, 1.0, 3.0]];
        let mut L = A;
        assert!(cholesky_in_place(&mut L));
        let b = [1.0, -2.0, 0.5];
        let mut x = b;
        cholesky_solve(&L, &mut x);
        for r in 0..3 {
            let ax: f64 = (0..3).map(|c| A[r][c] * x[c]).sum();
            assert!((ax - b[r]).abs() < 1e-14, "row {r}: {ax} vs {}", b[r]);
        }
    }

    #[test]
    fn rejects_indefinite_and_nan() {
        let mut A = [[1.0, 2.0], [2.0, 1.0]];
        assert!(!cholesky_in_place(&mut A));
        let mut B = [[f64::NAN, 0.0], [0.0, 1.0]];
        assert!(!cholesky_in_place(&mut B));
    }
}
