//! Peters–Karunamoorthy–Cao (1995) finite-state induced inflow for a 2D thin airfoil.
//!
//! States λ ∈ Rᴺ obey A λ̇ + (u/b) λ = c ẇ, with w the normal velocity at 3/4 chord, and the induced
//! inflow is λ0 = ½ bᵀλ. The solver integrates the equivalent form without the forcing derivative:
//! with μ = λ − A⁻¹c w,
//!
//! ```text
//! A μ̇ + (u/b)(μ + A⁻¹c w) = 0,   λ0 = ½ bᵀμ + ½ (bᵀA⁻¹c) w,
//! ```
//!
//! which is exact for any u(t) and lets the forcing enter without being differentiated.

use nalgebra::{DMatrix, DVector};
use std::fmt;

/// Largest supported number of states: beyond 10 the matrix A is too ill-conditioned
/// (cond(A) ≈ 5e7 at N = 10).
pub const MAX_STATES: usize = 10;

#[derive(Debug, Clone, PartialEq)]
pub struct InvalidStateCount(pub usize);

impl fmt::Display for InvalidStateCount {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "Peters inflow needs 1 to {MAX_STATES} states, got {}",
            self.0
        )
    }
}

impl std::error::Error for InvalidStateCount {}

/// The constant matrices of the N-state model.
#[derive(Debug, Clone, PartialEq)]
pub struct PetersInflow {
    pub a: DMatrix<f64>,
    pub b: DVector<f64>,
    pub c: DVector<f64>,
    /// A⁻¹c.
    pub a_inv_c: DVector<f64>,
    /// ½ bᵀA⁻¹c (→ ½ as N grows; the instantaneous share of λ0 in w).
    pub direct: f64,
}

fn factorial(n: usize) -> f64 {
    (1..=n).map(|k| k as f64).product()
}

impl PetersInflow {
    pub fn new(n: usize) -> Result<Self, InvalidStateCount> {
        if n == 0 || n > MAX_STATES {
            return Err(InvalidStateCount(n));
        }
        let mut b = DVector::zeros(n);
        for i in 1..n {
            let sign = if (i - 1) % 2 == 0 { 1.0 } else { -1.0 };
            b[i - 1] = sign * factorial(n + i - 1) / (factorial(n - i - 1) * factorial(i).powi(2));
        }
        b[n - 1] = if (n + 1) % 2 == 0 { 1.0 } else { -1.0 };
        let c = DVector::from_fn(n, |i, _| 2.0 / (i + 1) as f64);
        let mut d = DVector::zeros(n);
        d[0] = 0.5;
        let mut dm = DMatrix::zeros(n, n);
        for row in 0..n {
            let nn = (row + 1) as f64;
            if row >= 1 {
                dm[(row, row - 1)] = 1.0 / (2.0 * nn);
            }
            if row + 1 < n {
                dm[(row, row + 1)] = -1.0 / (2.0 * nn);
            }
        }
        let a = dm + &d * b.transpose() + &c * d.transpose() + 0.5 * &c * b.transpose();
        let a_inv_c = a
            .clone()
            .lu()
            .solve(&c)
            .expect("Peters' A is regular for 1 ≤ N ≤ 10");
        let direct = 0.5 * b.dot(&a_inv_c);
        Ok(Self {
            a,
            b,
            c,
            a_inv_c,
            direct,
        })
    }

    pub fn len(&self) -> usize {
        self.b.len()
    }

    pub fn is_empty(&self) -> bool {
        self.b.is_empty()
    }

    /// Induced inflow λ0 from the transformed states μ and the 3/4-chord normal velocity w.
    pub fn lambda0(&self, mu: &[f64], w: f64) -> f64 {
        0.5 * self.b.iter().zip(mu).map(|(b, m)| b * m).sum::<f64>() + self.direct * w
    }

    /// The model's own frequency response λ0/w = ½ ik bᵀ(I + ikA)⁻¹c at reduced frequency k
    /// (time in units of b/u); Theodorsen's C(k) ≈ 1 − λ0/w. Returns (real, imaginary).
    pub fn frequency_response(&self, k: f64) -> (f64, f64) {
        // Solve (I + ikA) x = ik c with real arithmetic: [I, −kA; kA, I] [xr; xi] = [0; k c].
        let n = self.len();
        let mut m = DMatrix::zeros(2 * n, 2 * n);
        for i in 0..n {
            m[(i, i)] = 1.0;
            m[(n + i, n + i)] = 1.0;
            for j in 0..n {
                m[(i, n + j)] = -k * self.a[(i, j)];
                m[(n + i, j)] = k * self.a[(i, j)];
            }
        }
        let mut rhs = DVector::zeros(2 * n);
        for i in 0..n {
            rhs[n + i] = k * self.c[i];
        }
        let x = m.lu().solve(&rhs).expect("I + ikA is regular for real k");
        let re = 0.5 * (0..n).map(|i| self.b[i] * x[i]).sum::<f64>();
        let im = 0.5 * (0..n).map(|i| self.b[i] * x[n + i]).sum::<f64>();
        (re, im)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Coefficients and limits listed in physics.md §4: N = 4 gives b = [12, −30, 20, −1] and
    /// c = [2, 1, 2/3, ½]; ½bᵀA⁻¹c = 0.487 at N = 4 and 0.49995 at N = 8 (→ C(∞) = ½).
    #[test]
    fn constants_match_the_published_values() {
        let p = PetersInflow::new(4).unwrap();
        assert_eq!(p.b.as_slice(), &[12.0, -30.0, 20.0, -1.0]);
        assert_eq!(p.c.as_slice(), &[2.0, 1.0, 2.0 / 3.0, 0.5]);
        assert!((p.direct - 0.487).abs() < 1e-3, "{}", p.direct);
        let p8 = PetersInflow::new(8).unwrap();
        assert!((p8.direct - 0.49995).abs() < 1e-5, "{}", p8.direct);
        assert!(PetersInflow::new(0).is_err() && PetersInflow::new(11).is_err());
        for n in 1..=MAX_STATES {
            assert!(PetersInflow::new(n).is_ok());
        }
    }
}
