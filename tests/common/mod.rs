//! Shared helpers for the integration tests: decks are read from configs/decks/.
#![allow(dead_code)]

use flapsweep::deck::{Deck, ModelDeck};
use flapsweep::run::{run_deck, RunOutput};

pub fn deck_text(name: &str) -> String {
    let path = format!("{}/configs/decks/{name}", env!("CARGO_MANIFEST_DIR"));
    std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("cannot read {path}: {e}"))
}

pub fn deck(name: &str) -> Deck {
    Deck::parse(&deck_text(name)).unwrap_or_else(|e| panic!("{name}: {e}"))
}

pub fn build(deck: &Deck) -> ModelDeck {
    deck.build().unwrap_or_else(|e| panic!("{e}"))
}

pub fn run(deck: &Deck) -> RunOutput {
    run_deck(&build(deck), Vec::new(), &mut |_| {}).unwrap_or_else(|e| panic!("{e}"))
}

pub fn last(v: &[[f64; 3]]) -> [f64; 3] {
    *v.last().expect("at least one recorded step")
}

/// A uniform Reissner rod with a constant reference curvature, clamped at s = 0 and loaded by a dead
/// tip force: n(s) = F, m′ = −x′ × F, x′ = RΓ, R′ = RK~ with Γ = e1 + C_Γ⁻¹Rᵀn and
/// K = K0 + C_K⁻¹Rᵀm, integrated by RK4 and shot on the root moment until m(L) = 0. An independent
/// reference for the finite elements (no shared code).
pub struct Rod {
    pub length: f64,
    pub root_frame: nalgebra::Matrix3<f64>,
    /// Material-frame reference curvature (twist, bending 2, bending 3).
    pub reference_curvature: nalgebra::Vector3<f64>,
    /// EA, GA2, GA3, GJ, EI2, EI3.
    pub stiffness: [f64; 6],
}

impl Rod {
    pub fn tip_position(&self, force: nalgebra::Vector3<f64>) -> nalgebra::Vector3<f64> {
        use nalgebra::{Matrix3, Vector3};
        let skew = |v: Vector3<f64>| Matrix3::new(0.0, -v.z, v.y, v.z, 0.0, -v.x, -v.y, v.x, 0.0);
        let k = self.stiffness;
        let shoot = |m0: Vector3<f64>| -> (Vector3<f64>, Vector3<f64>) {
            let n = 2000;
            let h = self.length / n as f64;
            let rhs = |r: &Matrix3<f64>, m: &Vector3<f64>| {
                let nb = r.transpose() * force;
                let gamma = Vector3::new(1.0 + nb.x / k[0], nb.y / k[1], nb.z / k[2]);
                let mb = r.transpose() * m;
                let kappa =
                    self.reference_curvature + Vector3::new(mb.x / k[3], mb.y / k[4], mb.z / k[5]);
                let xp = r * gamma;
                (xp, r * skew(kappa), -xp.cross(&force))
            };
            let (mut x, mut r, mut m) = (Vector3::zeros(), self.root_frame, m0);
            for _ in 0..n {
                let (a1, b1, c1) = rhs(&r, &m);
                let (a2, b2, c2) = rhs(&(r + 0.5 * h * b1), &(m + 0.5 * h * c1));
                let (a3, b3, c3) = rhs(&(r + 0.5 * h * b2), &(m + 0.5 * h * c2));
                let (a4, b4, c4) = rhs(&(r + h * b3), &(m + h * c3));
                x += h / 6.0 * (a1 + 2.0 * a2 + 2.0 * a3 + a4);
                r += h / 6.0 * (b1 + 2.0 * b2 + 2.0 * b3 + b4);
                m += h / 6.0 * (c1 + 2.0 * c2 + 2.0 * c3 + c4);
                // Project back onto the rotations (polar decomposition via SVD).
                let svd = r.svd(true, true);
                r = svd.u.expect("u") * svd.v_t.expect("v_t");
            }
            (x, m)
        };
        let scale = force.norm() * self.length;
        let mut m0 = Vector3::zeros();
        for _ in 0..40 {
            let (_, end) = shoot(m0);
            if end.norm() < 1e-12 * scale {
                break;
            }
            let mut jac = Matrix3::zeros();
            for j in 0..3 {
                let mut d = Vector3::zeros();
                d[j] = 1e-6 * scale;
                jac.set_column(j, &((shoot(m0 + d).1 - end) / d[j]));
            }
            m0 -= jac.lu().solve(&end).expect("regular shooting Jacobian");
        }
        shoot(m0).0
    }
}
