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
//!
//! Time stepping works in A's real modal coordinates, A = W B W⁻¹ with B block diagonal (1×1
//! blocks for real eigenvalues, 2×2 for complex pairs; A's spectrum is complex from N = 3 on). With
//! μ = W ν the equations decouple into
//!
//! ```text
//! B ν̇ + (u/b)(ν + W⁻¹A⁻¹c w) = 0,   λ0 = ½ (Wᵀb)ᵀν + ½ (bᵀA⁻¹c) w,
//! ```
//!
//! so an implicit step solves 1×1 and 2×2 systems instead of factorising the dense N×N
//! (rA + (u/b)I) at every station and Newton iteration.

use faer::Mat;
use nalgebra::{DMatrix, DVector};
use std::fmt;

/// Largest supported number of states: beyond 10 the matrix A is too ill-conditioned
/// (cond(A) ≈ 5e7 at N = 10).
pub const MAX_STATES: usize = 10;

/// A requested number of states outside 1 ..= [`MAX_STATES`] (the number asked for).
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
    /// A = D + d bᵀ + c dᵀ + ½ c bᵀ (N×N), the matrix of the state equation.
    pub a: DMatrix<f64>,
    /// b: the weights of the induced inflow λ0 = ½ bᵀλ.
    pub b: DVector<f64>,
    /// c: the forcing vector, c_n = 2/n.
    pub c: DVector<f64>,
    /// A⁻¹c.
    pub a_inv_c: DVector<f64>,
    /// ½ bᵀA⁻¹c (→ ½ as N grows; the instantaneous share of λ0 in w).
    pub direct: f64,
    /// A in real modal coordinates.
    pub modal: ModalForm,
}

/// One diagonal block of B: 1×1 `[σ]` when ω = 0, else 2×2 `[[σ, ω], [−ω, σ]]` for σ ± iω.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ModalBlock {
    /// Index of the block's first modal coordinate.
    pub start: usize,
    /// Real part σ of the eigenvalue (positive).
    pub sigma: f64,
    /// Imaginary part ω of the eigenvalue (0 for a 1×1 block, positive otherwise).
    pub omega: f64,
}

/// A = W B W⁻¹ with B real block diagonal, and the model's vectors in those coordinates.
#[derive(Debug, Clone, PartialEq)]
pub struct ModalForm {
    /// The diagonal blocks of B, in coordinate order.
    pub blocks: Vec<ModalBlock>,
    /// W (columns: real eigenvectors, or real and imaginary parts of complex ones).
    pub w: DMatrix<f64>,
    /// ½ Wᵀb: the state part of λ0 is outputᵀν.
    pub output: DVector<f64>,
    /// W⁻¹A⁻¹c: the forcing of the modal states per unit w.
    pub forcing: DVector<f64>,
}

impl ModalForm {
    fn new(a: &DMatrix<f64>, b: &DVector<f64>, a_inv_c: &DVector<f64>) -> Option<Self> {
        let n = a.nrows();
        let eigen = Mat::<f64>::from_fn(n, n, |i, j| a[(i, j)]).eigen().ok()?;
        let (u, s) = (eigen.U(), eigen.S().column_vector());
        let mut w = DMatrix::zeros(n, n);
        let mut blocks = Vec::new();
        let mut used = vec![false; n];
        let mut start = 0;
        // Eigenvalues come in exact conjugate pairs from a real matrix only up to round-off: a
        // value counts as real when its imaginary part is at round-off level of the spectrum.
        let scale = (0..n).map(|k| s[k].norm()).fold(0.0, f64::max);
        for k in 0..n {
            if used[k] {
                continue;
            }
            let lam = s[k];
            if lam.im.abs() <= 1e-12 * scale {
                used[k] = true;
                // A real eigenvector up to a complex phase: rotate it onto its largest entry.
                let (big, _) = (0..n).fold((0, 0.0), |(bi, bv), i| {
                    let v = u[(i, k)].norm();
                    if v > bv {
                        (i, v)
                    } else {
                        (bi, bv)
                    }
                });
                let phase = u[(big, k)].conj() / u[(big, k)].norm();
                for i in 0..n {
                    w[(i, start)] = (u[(i, k)] * phase).re;
                }
                blocks.push(ModalBlock {
                    start,
                    sigma: lam.re,
                    omega: 0.0,
                });
                start += 1;
            } else {
                // Take the member with ω > 0 and mark its conjugate as used.
                let partner = (k + 1..n).filter(|&j| !used[j]).min_by(|&i, &j| {
                    let d = |m: usize| (s[m] - lam.conj()).norm();
                    d(i).total_cmp(&d(j))
                })?;
                used[k] = true;
                used[partner] = true;
                let pick = if lam.im > 0.0 { k } else { partner };
                let (sigma, omega) = (s[pick].re, s[pick].im);
                // A(p + iq) = (σ + iω)(p + iq) gives A[p q] = [p q][[σ, ω], [−ω, σ]].
                for i in 0..n {
                    w[(i, start)] = u[(i, pick)].re;
                    w[(i, start + 1)] = u[(i, pick)].im;
                }
                blocks.push(ModalBlock {
                    start,
                    sigma,
                    omega,
                });
                start += 2;
            }
        }
        let lu = w.clone().lu();
        let forcing = lu.solve(a_inv_c)?;
        let output = w.transpose() * b * 0.5;
        Some(Self {
            blocks,
            w,
            output,
            forcing,
        })
    }

    /// y ← B x.
    pub fn apply(&self, x: &[f64], y: &mut [f64]) {
        for blk in &self.blocks {
            let k = blk.start;
            if blk.omega == 0.0 {
                y[k] = blk.sigma * x[k];
            } else {
                y[k] = blk.sigma * x[k] + blk.omega * x[k + 1];
                y[k + 1] = -blk.omega * x[k] + blk.sigma * x[k + 1];
            }
        }
    }

    /// x ← (rB + sI)⁻¹ x. Regular whenever s > 0 (A's eigenvalues have positive real parts) or
    /// r > 0 with s ≥ 0.
    pub fn solve_shifted(&self, r: f64, s: f64, x: &mut [f64]) {
        self.solve_shifted_all(r, s, [x]);
    }

    /// `solve_shifted` for several right-hand sides with the same shift: each block's reciprocal
    /// is formed once for all of them (their count a constant, so the loop over them unrolls).
    pub fn solve_shifted_all<const K: usize>(&self, r: f64, s: f64, mut xs: [&mut [f64]; K]) {
        for blk in &self.blocks {
            let k = blk.start;
            let d = r * blk.sigma + s;
            if blk.omega == 0.0 {
                let inv = 1.0 / d;
                for x in xs.iter_mut() {
                    x[k] *= inv;
                }
            } else {
                let o = r * blk.omega;
                let inv = 1.0 / (d * d + o * o);
                let (dd, oo) = (d * inv, o * inv);
                for x in xs.iter_mut() {
                    let (p, q) = (x[k], x[k + 1]);
                    x[k] = dd * p - oo * q;
                    x[k + 1] = oo * p + dd * q;
                }
            }
        }
    }

    /// The state part of λ0, outputᵀν.
    pub fn induced(&self, nu: &[f64]) -> f64 {
        self.output.iter().zip(nu).map(|(o, v)| o * v).sum()
    }
}

fn factorial(n: usize) -> f64 {
    (1..=n).map(|k| k as f64).product()
}

impl PetersInflow {
    /// The model with `n` states; fails unless 1 ≤ n ≤ [`MAX_STATES`].
    pub fn new(n: usize) -> Result<Self, InvalidStateCount> {
        if n == 0 || n > MAX_STATES {
            return Err(InvalidStateCount(n));
        }
        let mut b = DVector::zeros(n);
        for i in 1..n {
            let sign = if (i - 1).is_multiple_of(2) { 1.0 } else { -1.0 };
            b[i - 1] = sign * factorial(n + i - 1) / (factorial(n - i - 1) * factorial(i).powi(2));
        }
        b[n - 1] = if (n + 1).is_multiple_of(2) { 1.0 } else { -1.0 };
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
        let modal = ModalForm::new(&a, &b, &a_inv_c)
            .expect("Peters' A is diagonalisable for 1 ≤ N ≤ 10 (distinct eigenvalues)");
        Ok(Self {
            a,
            b,
            c,
            a_inv_c,
            direct,
            modal,
        })
    }

    /// Number of states N.
    pub fn len(&self) -> usize {
        self.b.len()
    }

    /// Whether N = 0 (never for a model built by [`PetersInflow::new`]).
    pub fn is_empty(&self) -> bool {
        self.b.is_empty()
    }

    /// Induced inflow λ0 from the state part ½bᵀμ (or outputᵀν) and the 3/4-chord normal
    /// velocity w.
    pub fn lambda0(&self, induced: f64, w: f64) -> f64 {
        induced + self.direct * w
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

    /// Coefficients and limits listed in docs/physics.md §4: N = 4 gives b = [12, −30, 20, −1] and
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

    /// The modal form reproduces A = W B W⁻¹ and A⁻¹c for every N, to round-off amplified by
    /// cond(W): relative tolerance 1e-9.
    #[test]
    fn modal_form_reconstructs_the_model() {
        for n in 1..=MAX_STATES {
            let p = PetersInflow::new(n).unwrap();
            let m = &p.modal;
            let mut bw = DMatrix::zeros(n, n);
            for j in 0..n {
                // Column j of B is B e_j; A W = W B is checked column by column.
                let mut e = vec![0.0; n];
                e[j] = 1.0;
                let mut out = vec![0.0; n];
                m.apply(&e, &mut out);
                bw.set_column(j, &(&m.w * DVector::from_vec(out)));
            }
            let aw = &p.a * &m.w;
            let err = (&aw - &bw).norm() / aw.norm();
            assert!(err < 1e-9, "N = {n}: ‖AW − WB‖/‖AW‖ = {err:e}");
            let back = &m.w * &m.forcing;
            assert!(
                (&back - &p.a_inv_c).norm() < 1e-9 * p.a_inv_c.norm(),
                "N = {n}"
            );
            assert!(
                m.blocks.iter().all(|b| b.sigma > 0.0),
                "N = {n}: stable wake modes"
            );
            // (rB + sI)⁻¹ against a dense solve of W⁻¹(rA + sI)W.
            let (r, s) = (3.7, 0.9);
            let x: Vec<f64> = (0..n).map(|i| (i as f64 + 0.3).cos()).collect();
            let mut y = x.clone();
            m.solve_shifted(r, s, &mut y);
            let mut back = vec![0.0; n];
            m.apply(&y, &mut back);
            for i in 0..n {
                let lhs = r * back[i] + s * y[i];
                assert!((lhs - x[i]).abs() < 1e-12 * (1.0 + x[i].abs()), "N = {n}");
            }
        }
    }
}
