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
        let d = sqrt(d);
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

/// The correctly rounded square root: LLVM's (VEX-encoded inside [`with_simd`]'s AVX2
/// copy) where there is std, else libm's, whose x86-64 `sqrtsd` is a legacy SSE instruction
/// that stalls amid AVX code (the same bits either way).
#[inline(always)]
fn sqrt(x: f64) -> f64 {
    #[cfg(feature = "std")]
    {
        x.sqrt()
    }
    #[cfg(not(feature = "std"))]
    {
        libm::sqrt(x)
    }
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

/// [`with_simd`] runs its AVX2 copy (unless [`set_simd`] turned it off).
#[cfg(all(feature = "std", target_arch = "x86_64"))]
static SIMD_ON: core::sync::atomic::AtomicBool = core::sync::atomic::AtomicBool::new(true);

/// Turns [`with_simd`]'s AVX2 copy off (false) or back on for the whole process: for A/B runs
/// of the two copies and for the test that holds them to the same bits. Nothing else changes:
/// the QP kernel picks its own AVX2+FMA kernels as before.
pub fn set_simd(on: bool) {
    #[cfg(all(feature = "std", target_arch = "x86_64"))]
    SIMD_ON.store(on, core::sync::atomic::Ordering::Relaxed);
    #[cfg(not(all(feature = "std", target_arch = "x86_64")))]
    let _ = on;
}

/// Runs `body` in a copy compiled for AVX2 and FMA when the CPU has them (detected once by
/// std), else as it is: a generated solver's per-tick code is straight-line arithmetic over
/// short joint-indexed arrays, which the baseline x86-64 target vectorizes two lanes wide.
/// `body` must be inlined into the copy to take its features (`#[inline(always)]` on what it
/// calls); without std or off x86-64 it simply runs.
#[inline(always)]
#[allow(unsafe_code)]
pub fn with_simd<R>(body: impl FnOnce() -> R) -> R {
    #[cfg(all(feature = "std", target_arch = "x86_64"))]
    if SIMD_ON.load(core::sync::atomic::Ordering::Relaxed)
        && std::is_x86_feature_detected!("avx2")
        && std::is_x86_feature_detected!("fma")
    {
        #[target_feature(enable = "avx2,fma")]
        fn fused<R>(body: impl FnOnce() -> R) -> R {
            body()
        }
        // SAFETY: the CPU supports AVX2 and FMA, the target features of `fused` (checked
        // just above).
        return unsafe { fused(body) };
    }
    body()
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

    #[test]
    fn with_simd_runs_the_body_once_and_returns_its_value() {
        let A = [[4.0, 2.0, 0.4], [2.0, 5.0, 1.0], [0.4, 1.0, 3.0]];
        let mut runs = 0;
        let mut L = A;
        let ok = with_simd(|| {
            runs += 1;
            cholesky_in_place(&mut L)
        });
        let mut plain = A;
        assert!(ok && cholesky_in_place(&mut plain));
        assert_eq!(runs, 1);
        // The body's factor reached L. (This closure is not inlined into the AVX2 copy; the
        // copy is held to the baseline bits on the generated solvers by
        // tests/tests/generated_simd.rs.)
        for r in 0..3 {
            for c in 0..=r {
                assert_eq!(L[r][c].to_bits(), plain[r][c].to_bits(), "L[{r}][{c}]");
            }
        }
    }
}
