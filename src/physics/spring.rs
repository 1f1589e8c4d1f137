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
    let (d, length) = difference(xi, xj);
    let scale = stiffness * (length / rest_length - 1.0) / length;
    d.map(|da| scale * da)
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
}
