//! One spring's energy, gradient and Hessian.
//!
//! A spring joins nodes `i` and `j` with stiffness `k` (N) and rest length `l` (m).
//! With `d = xᵢ − xⱼ`, current length `L = |d|`, unit vector `u = d / L` and strain
//! `ε = L / l − 1`:
//!
//! ```text
//! E      = ½ k l ε²                                  (J)
//! ∂E/∂xᵢ = k ε u              = −∂E/∂xⱼ             (N)
//! H      = ∂²E/∂xᵢ² = (k / l) [u uᵀ + (1 − l/L)(I − u uᵀ)]   (N/m)
//! ```
//!
//! The full `2D × 2D` Hessian of one spring is `[[H, −H], [−H, H]]`.
//!
//! Every path computes the force as `(k/l)(1 − l/L) d`, the same value as `k ε u`
//! (`k ε / L = (k/l)(1 − l/L)`, the axial stiffness times the Hessian's geometric
//! factor), with one division fewer than `k (L/l − 1)/L` when `k/l` is stored per
//! spring ([`gradient_with_axial`], the gather kernel of [`super::gather`]): one square
//! root and one division a spring. Both forms lose the same to cancellation near the
//! rest length, half an ulp of `l/L` or `L/l` against `|ε|` (relative error up to
//! ≈ 1.1e-16/|ε|); the test `force_scale_is_as_accurate_as_the_strain_form` measures both.
//!
//! The first term of `H` is the axial stiffness and is always positive semidefinite;
//! the second is the geometric (transverse) stiffness, which is negative for a
//! compressed spring (`L < l`). [`HessianMode::Projected`] clamps the factor
//! `1 − l/L` at zero, which makes each spring's Hessian positive semidefinite and
//! therefore the Newton matrix `M / (c Δt²) + H` positive definite ("projected Newton").
//! For stretched springs, which are the common case under gravity, the projected and
//! the exact Hessian are identical.
//!
//! A spring of zero current length has no direction: the gradient and Hessian are then
//! not defined and come out as NaN, which the Newton solver reports as a non-finite
//! residual.

/// Which Hessian [`hessian_block`] computes.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Default)]
pub enum HessianMode {
    /// The exact second derivative, indefinite for a compressed spring.
    Exact,
    /// The geometric factor `1 − l/L` clamped at zero: positive semidefinite.
    #[default]
    Projected,
}

/// `d = xᵢ − xⱼ` and its length `L`.
#[inline(always)]
fn difference<const D: usize>(xi: &[f64; D], xj: &[f64; D]) -> ([f64; D], f64) {
    let mut d = [0.0; D];
    let mut length_squared = 0.0;
    for a in 0..D {
        d[a] = xi[a] - xj[a];
        length_squared += d[a] * d[a];
    }
    (d, length_squared.sqrt())
}

/// Strain `ε = L / l − 1` of a spring of rest length `rest_length` between `xi` and `xj`.
#[inline]
pub fn strain<const D: usize>(rest_length: f64, xi: &[f64; D], xj: &[f64; D]) -> f64 {
    let (_, length) = difference(xi, xj);
    length / rest_length - 1.0
}

/// `√length_squared / rest_length` for each of four springs, the square roots and the
/// divisions in packed SSE2 pairs where the build targets it (LLVM keeps them scalar):
/// they round exactly as the scalar `sqrt` and `/`, so the same bits as
/// `length_squared.sqrt() / rest_length` lane by lane.
#[inline(always)]
pub fn lengths_over(length_squared: &[f64; 4], rest_length: &[f64; 4]) -> [f64; 4] {
    #[cfg(all(target_arch = "x86_64", target_feature = "sse2"))]
    // SAFETY: the function only needs SSE2, which this build targets (the cfg above).
    unsafe {
        lengths_over_sse2(length_squared, rest_length)
    }
    #[cfg(not(all(target_arch = "x86_64", target_feature = "sse2")))]
    std::array::from_fn(|lane| length_squared[lane].sqrt() / rest_length[lane])
}

#[cfg(all(target_arch = "x86_64", target_feature = "sse2"))]
#[target_feature(enable = "sse2")]
#[inline]
fn lengths_over_sse2(length_squared: &[f64; 4], rest_length: &[f64; 4]) -> [f64; 4] {
    use std::arch::x86_64::{_mm_cvtsd_f64, _mm_div_pd, _mm_set_pd, _mm_sqrt_pd, _mm_unpackhi_pd};
    let pair = |a: usize| {
        let length = _mm_sqrt_pd(_mm_set_pd(length_squared[a + 1], length_squared[a]));
        let ratio = _mm_div_pd(length, _mm_set_pd(rest_length[a + 1], rest_length[a]));
        [
            _mm_cvtsd_f64(ratio),
            _mm_cvtsd_f64(_mm_unpackhi_pd(ratio, ratio)),
        ]
    };
    let ([r0, r1], [r2, r3]) = (pair(0), pair(2));
    [r0, r1, r2, r3]
}

/// Elastic energy `E = ½ k l ε²` in J.
#[inline]
pub fn energy<const D: usize>(
    stiffness: f64,
    rest_length: f64,
    xi: &[f64; D],
    xj: &[f64; D],
) -> f64 {
    let eps = strain(rest_length, xi, xj);
    0.5 * stiffness * rest_length * eps * eps
}

/// Gradient `∂E/∂xᵢ = k ε u` in N; the gradient with respect to `xⱼ` is its negative.
#[inline]
pub fn gradient<const D: usize>(
    stiffness: f64,
    rest_length: f64,
    xi: &[f64; D],
    xj: &[f64; D],
) -> [f64; D] {
    gradient_with_axial(stiffness / rest_length, rest_length, xi, xj)
}

/// [`gradient`] of a spring of axial stiffness `axial = stiffness / rest_length` (N/m)
/// and rest length `rest_length` (m), the same bits: for callers that store `k/l`.
#[inline]
pub fn gradient_with_axial<const D: usize>(
    axial: f64,
    rest_length: f64,
    xi: &[f64; D],
    xj: &[f64; D],
) -> [f64; D] {
    let (d, length) = difference(xi, xj);
    let scale = force_scale(axial, rest_length, length);
    d.map(|da| scale * da)
}

/// `k ε / L = (k/l)(1 − l/L)` (N/m), the factor of `d` in the gradient, from the axial
/// stiffness `axial = k/l`, the rest length `l` and the current length `L` (module
/// docs). At `L = 0` it is −∞ (NaN for `k = 0`), so the gradient is NaN.
#[inline(always)]
pub fn force_scale(axial: f64, rest_length: f64, length: f64) -> f64 {
    axial * (1.0 - rest_length / length)
}

/// The `D × D` block `H = ∂²E/∂xᵢ²` in N/m; the spring's full Hessian is
/// `[[H, −H], [−H, H]]`.
#[inline]
pub fn hessian_block<const D: usize>(
    stiffness: f64,
    rest_length: f64,
    xi: &[f64; D],
    xj: &[f64; D],
    mode: HessianMode,
) -> [[f64; D]; D] {
    let (d, length) = difference(xi, xj);
    let u = d.map(|da| da / length);
    let mut geometric = 1.0 - rest_length / length;
    if mode == HessianMode::Projected && geometric < 0.0 {
        geometric = 0.0;
    }
    let axial = stiffness / rest_length;
    let mut h = [[0.0; D]; D];
    for a in 0..D {
        for b in 0..D {
            let identity = if a == b { 1.0 } else { 0.0 };
            let uu = u[a] * u[b];
            h[a][b] = axial * (uu + geometric * (identity - uu));
        }
    }
    h
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn projected_equals_exact_for_a_stretched_spring() {
        let xi = [0.3, -0.2];
        let xj = [1.4, 0.5];
        let rest = 0.5; // shorter than the current length
        let exact = hessian_block(7.0, rest, &xi, &xj, HessianMode::Exact);
        let projected = hessian_block(7.0, rest, &xi, &xj, HessianMode::Projected);
        assert_eq!(exact, projected);
    }

    #[test]
    fn projected_block_of_a_compressed_spring_is_axial_only() {
        // Compressed to half its rest length along x: the exact block has a negative
        // transverse entry, the projected one drops it.
        let xi = [0.0, 0.0];
        let xj = [1.0, 0.0];
        let exact = hessian_block(4.0, 2.0, &xi, &xj, HessianMode::Exact);
        let projected = hessian_block(4.0, 2.0, &xi, &xj, HessianMode::Projected);
        assert_eq!(exact[1][1], 2.0 * (1.0 - 2.0));
        assert_eq!(projected, [[2.0, 0.0], [0.0, 0.0]]);
    }

    /// `a/b` as an unevaluated sum `hi + lo`, `lo` from the exact remainder `a − hi b`
    /// (one fused multiply-add): about 106 bits.
    fn quotient(a: f64, b: f64) -> (f64, f64) {
        let hi = a / b;
        (hi, (-hi).mul_add(b, a) / b)
    }

    /// `k ε / L = k/l − k/L` to about 100 bits for doubles `k`, `l`, `L`: a two-sum of
    /// the leading quotients plus their remainders.
    fn reference_scale(k: f64, l: f64, length: f64) -> f64 {
        let ((a, a_lo), (b, b_lo)) = (quotient(k, l), quotient(k, length));
        let sum = a - b;
        let rounding = (a - (sum + b)) + ((-b) - (sum - a));
        sum + (rounding + (a_lo - b_lo))
    }

    /// The largest relative error of `form(k, l, L)` against [`reference_scale`] over
    /// 10⁵ springs, `k` in 0.1…1000 N, `l` in 0.01…1 m, strains `±10⁻¹²…10` (log-uniform,
    /// a fixed pseudo-random sequence), in units of `f64::EPSILON (1 + 1/|ε|)`: rounding,
    /// and the cancellation near the rest length.
    fn worst_error(form: impl Fn(f64, f64, f64) -> f64) -> f64 {
        let mut seed = 0x9e37_79b9_7f4a_7c15_u64;
        let mut uniform = || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            (seed >> 11) as f64 / (1u64 << 53) as f64
        };
        let mut worst = 0.0_f64;
        for _ in 0..100_000 {
            let k = 10f64.powf(-1.0 + 4.0 * uniform());
            let l = 10f64.powf(-2.0 + 2.0 * uniform());
            let magnitude = 10f64.powf(-12.0 + 13.0 * uniform());
            let strain = if uniform() < 0.5 && magnitude < 0.9 {
                -magnitude
            } else {
                magnitude
            };
            let length = l * (1.0 + strain);
            let exact = reference_scale(k, l, length);
            let error = ((form(k, l, length) - exact) / exact).abs();
            let strain = (length / l - 1.0).abs();
            worst = worst.max(error / (f64::EPSILON * (1.0 + 1.0 / strain)));
        }
        worst
    }

    #[test]
    fn force_scale_is_as_accurate_as_the_strain_form() {
        let strain_form = worst_error(|k, l, length| k * (length / l - 1.0) / length);
        let axial_form = worst_error(|k, l, length| force_scale(k / l, l, length));
        assert!(
            axial_form < 2.0 && axial_form < 1.1 * strain_form,
            "worst relative error in EPSILON (1 + 1/|ε|): (k/l)(1 − l/L) {axial_form}, \
             k (L/l − 1)/L {strain_form}"
        );
    }
}
