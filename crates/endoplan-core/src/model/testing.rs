//! Helpers for the systems' tests: their analytic matrices against finite differences (a
//! system's default problem for its planning tests is `Problem::default_of`, in the method).

use nalgebra::{SMatrix, SVector};

use crate::model::hooks::SpeedHooks;

/// Checks a system's analytic matrices at `samples` of (q, u): A(q, u) against central finite
/// differences of G(q)u (to 1e-8), C(q) against those of k(q) (to 1e-9), and the costate product
/// `a_transpose_mul` against the dense Aᵀx (to 1e-14) — the tests every system runs.
pub(crate) fn assert_derivatives_match<S, const N: usize, const M: usize, const R: usize>(
    sys: &S,
    samples: &[(SVector<f64, N>, SVector<f64, M>)],
) where
    S: SpeedHooks<N, M, R>,
{
    for (i, (q, u)) in samples.iter().enumerate() {
        let fd = fd_jacobian(|x| sys.g(x) * u, q, 1e-6);
        let a = sys.a(q, u);
        assert!((a - fd).abs().max() < 1e-8, "A mismatch at q={q:?}: {a} vs {fd}");
        let fd = fd_jacobian(|x| sys.k(x), q, 1e-6);
        assert!((sys.c(q) - fd).abs().max() < 1e-9, "C mismatch at q={q:?}");
        let x = SMatrix::<f64, N, 3>::from_fn(|r, c| ((r * 3 + c + i) as f64).sin());
        let fast = sys.a_transpose_mul(q, &sys.g(q), u, &x);
        let dense = a.transpose() * x;
        assert!((fast - dense).abs().max() < 1e-14, "{fast} vs {dense}");
    }
}

/// Central finite-difference Jacobian of a vector function, for tests of the analytic matrices.
pub(crate) fn fd_jacobian<const N: usize, const P: usize>(
    f: impl Fn(&SVector<f64, N>) -> SVector<f64, P>,
    x: &SVector<f64, N>,
    h: f64,
) -> SMatrix<f64, P, N> {
    let mut out = SMatrix::<f64, P, N>::zeros();
    for j in 0..N {
        let mut xp = *x;
        let mut xm = *x;
        xp[j] += h;
        xm[j] -= h;
        out.set_column(j, &((f(&xp) - f(&xm)) / (2.0 * h)));
    }
    out
}
