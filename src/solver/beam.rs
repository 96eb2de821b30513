//! The geometrically exact two-node beam element interpolated on SE(3).
//!
//! Between its nodes the element's frames follow the helicoidal motion H(s) = H_A exp(s d / L) with
//! d = log(H_A⁻¹ H_B), so its strains (Reissner's Γ = Rᵀx′ and K = axial(RᵀR′)) are constant and equal
//! to d/L. Constant-strain states (pure bending into a circle, helices) are therefore represented
//! exactly for any mesh, the interpolation is objective and path independent (it depends only on
//! the current nodal frames), and rotations of any size are handled because the nodal rotations are
//! quaternions and only the element-relative rotation (well below π) goes through a logarithm.
//!
//! Internal forces follow from the strain energy L/2 (ε−ε₀)ᵀC(ε−ε₀) (+ L·U_w, the trapeze terms of
//! wide sections, `WagnerTerms`): f = Pᵀσ with P = [−T⁻¹(−d), T⁻¹(d)] and
//! σ = C(ε−ε₀) + ∂U_w/∂ε + μ C ε̇ (stiffness-proportional damping). The tangent is exact:
//! PᵀC_tP/L + [Z(−d,σ); Z(d,σ)] P with C_t = C + ∂²U_w/∂ε², plus the rotation of the global-frame
//! force components.

use nalgebra::{Matrix3, Matrix6, SMatrix, UnitQuaternion, Vector3, Vector6};

use crate::solver::lie::{se3_relative_log, skew, Se3InverseTangent};
use crate::solver::model::BeamElement;

/// A 12×12 matrix over the unknowns of an element's two nodes (node A's six first).
pub type Matrix12 = SMatrix<f64, 12, 12>;
type Matrix6x12 = SMatrix<f64, 6, 12>;

/// Nodal state seen by an element.
pub struct NodeView<'a> {
    /// Position, global.
    pub x: &'a Vector3<f64>,
    /// Rotation, section frame to global.
    pub r: &'a UnitQuaternion<f64>,
    /// (ẋ global, Ω body).
    pub v: &'a Vector6<f64>,
}

/// Internal forces of an element and their derivatives ([`evaluate`]).
pub struct BeamOutput {
    /// Internal forces at A and B: (global force, body moment).
    pub force: [Vector6<f64>; 2],
    /// ∂force/∂(x, θ) (12×12, node A first; zero unless `evaluate` was asked for the tangent).
    pub stiffness: Matrix12,
    /// ∂force/∂(ẋ, Ω) (12×12, node A first; zero without damping or without the tangent).
    pub damping: Matrix12,
}

/// Strains ε = d/L of the element in its current configuration.
pub fn strains(e: &BeamElement, a: &NodeView, b: &NodeView) -> Vector6<f64> {
    se3_relative_log(a.x, a.r, b.x, b.r) / e.length
}

/// Strain energy of the element in its current configuration:
/// L [½(ε − ε₀)ᵀC(ε − ε₀) + U_w], U_w the trapeze terms where the section has them.
pub fn strain_energy(e: &BeamElement, a: &NodeView, b: &NodeView) -> f64 {
    let de = strains(e, a, b) - e.reference_strain;
    let wagner = e.wagner.map_or(0.0, |w| w.energy(&de));
    e.length * (0.5 * (de.transpose() * e.stiffness * de)[0] + wagner)
}

/// Internal forces and, if `tangent`, their derivatives.
pub fn evaluate(e: &BeamElement, a: &NodeView, b: &NodeView, tangent: bool) -> BeamOutput {
    let d = se3_relative_log(a.x, a.r, b.x, b.r);
    let inv_len = 1.0 / e.length;
    let it = Se3InverseTangent::new(&d);
    let tp = it.plus();
    let tm = it.minus();
    let mut p = Matrix6x12::zeros();
    p.fixed_view_mut::<6, 6>(0, 0).copy_from(&(-tm));
    p.fixed_view_mut::<6, 6>(0, 6).copy_from(&tp);

    let ra = a.r.to_rotation_matrix().into_inner();
    let rb = b.r.to_rotation_matrix().into_inner();
    let de = d * inv_len - e.reference_strain;
    let mut sigma = e.stiffness * de;
    // The constitutive tangent: C, plus the trapeze terms where the section has them.
    let mut c_t = e.stiffness;
    if let Some(w) = &e.wagner {
        let (extra, tangent) = w.stress_and_tangent(&de);
        sigma += extra;
        c_t += tangent;
    }
    let damped = e.damping_s.iter().any(|&m| m != 0.0);
    // μ C, used for both the damping stress and its tangent.
    let mut mu_c = Matrix6::zeros();
    if damped {
        for r in 0..6 {
            mu_c.set_row(r, &(e.damping_s[r] * e.stiffness.row(r)));
        }
        // Body-frame twists of the nodes: (Rᵀẋ, Ω).
        let twist = |r: &Matrix3<f64>, v: &Vector6<f64>| {
            let lin = r.transpose() * Vector3::new(v[0], v[1], v[2]);
            Vector6::new(lin.x, lin.y, lin.z, v[3], v[4], v[5])
        };
        let mut h = SMatrix::<f64, 12, 1>::zeros();
        h.fixed_rows_mut::<6>(0).copy_from(&twist(&ra, a.v));
        h.fixed_rows_mut::<6>(6).copy_from(&twist(&rb, b.v));
        let strain_rate = (p * h) * inv_len;
        sigma += mu_c * strain_rate;
    }
    let fa = -(tm.transpose() * sigma);
    let fb = tp.transpose() * sigma;
    let to_nodal = |r: &Matrix3<f64>, f: &Vector6<f64>| {
        let g = r * Vector3::new(f[0], f[1], f[2]);
        Vector6::new(g.x, g.y, g.z, f[3], f[4], f[5])
    };
    let force = [to_nodal(&ra, &fa), to_nodal(&rb, &fb)];
    if !tangent {
        return BeamOutput {
            force,
            stiffness: Matrix12::zeros(),
            damping: Matrix12::zeros(),
        };
    }
    let (z_even, z_odd) = it.stress_derivative(&sigma);
    let cp = c_t * p * inv_len;
    let mut k_se3 = p.transpose() * cp;
    let za = (z_even - z_odd) * p;
    let zb = (z_even + z_odd) * p;
    let mut top = k_se3.fixed_view_mut::<6, 12>(0, 0);
    top += za;
    let mut bottom = k_se3.fixed_view_mut::<6, 12>(6, 0);
    bottom += zb;
    // Body twists from nodal increments: δh = diag(Rᵀ, I) δq, per node.
    let mut stiffness = to_nodal_coordinates(&k_se3, &ra, &rb);
    for (n, (r, f)) in [(ra, fa), (rb, fb)].iter().enumerate() {
        let fu = Vector3::new(f[0], f[1], f[2]);
        let extra = -r * skew(&fu);
        let mut block = stiffness.fixed_view_mut::<3, 3>(6 * n, 6 * n + 3);
        block += extra;
    }
    let damping = if damped {
        let g_se3 = p.transpose() * mu_c * p * inv_len;
        to_nodal_coordinates(&g_se3, &ra, &rb)
    } else {
        Matrix12::zeros()
    };
    BeamOutput {
        force,
        stiffness,
        damping,
    }
}

/// Bᵀ K B with B = diag(R_Aᵀ, I, R_Bᵀ, I).
fn to_nodal_coordinates(k: &Matrix12, ra: &Matrix3<f64>, rb: &Matrix3<f64>) -> Matrix12 {
    let rots = [ra, rb];
    let mut out = *k;
    for i in 0..2 {
        for j in 0..2 {
            let (ri, rj) = (rots[i], rots[j]);
            let (r0, c0) = (6 * i, 6 * j);
            let uu = ri * k.fixed_view::<3, 3>(r0, c0) * rj.transpose();
            let ut = ri * k.fixed_view::<3, 3>(r0, c0 + 3);
            let tu = k.fixed_view::<3, 3>(r0 + 3, c0) * rj.transpose();
            out.fixed_view_mut::<3, 3>(r0, c0).copy_from(&uu);
            out.fixed_view_mut::<3, 3>(r0, c0 + 3).copy_from(&ut);
            out.fixed_view_mut::<3, 3>(r0 + 3, c0).copy_from(&tu);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::solver::lie::so3_exp;

    fn element() -> BeamElement {
        let mut c = Matrix6::from_diagonal(&Vector6::new(1e4, 3e3, 4e3, 200.0, 100.0, 150.0));
        c[(0, 3)] = 50.0;
        c[(3, 0)] = 50.0;
        BeamElement {
            nodes: [0, 1],
            length: 2.0,
            stiffness: c,
            damping_s: Vector6::from_element(0.01),
            reference_strain: Vector6::new(1.0, 0.0, 0.0, 0.1, 0.0, 0.05),
            // Trapeze terms large enough to matter at the test's strains, so the tangent test
            // covers them.
            wagner: Some(crate::solver::model::WagnerTerms {
                b: 300.0,
                b_z: 20.0,
                b_y: -35.0,
                d: 900.0,
            }),
        }
    }

    /// Internal forces of `e` with nodal configuration increments `q` (global δx, right δθ) on
    /// the frames (xa, ra), (xb, rb) and nodal velocities `v`, stacked as a 12-vector.
    fn perturbed_forces(
        e: &BeamElement,
        frames: &[(Vector3<f64>, UnitQuaternion<f64>); 2],
        q: &[f64; 12],
        v: &[Vector6<f64>; 2],
    ) -> SMatrix<f64, 12, 1> {
        let node = |k: usize| {
            let d = &q[6 * k..6 * k + 6];
            (
                frames[k].0 + Vector3::new(d[0], d[1], d[2]),
                frames[k].1 * so3_exp(&Vector3::new(d[3], d[4], d[5])),
            )
        };
        let ((pa, qa), (pb, qb)) = (node(0), node(1));
        let out = evaluate(
            e,
            &NodeView {
                x: &pa,
                r: &qa,
                v: &v[0],
            },
            &NodeView {
                x: &pb,
                r: &qb,
                v: &v[1],
            },
            false,
        );
        let mut f = SMatrix::<f64, 12, 1>::zeros();
        f.fixed_rows_mut::<6>(0).copy_from(&out.force[0]);
        f.fixed_rows_mut::<6>(6).copy_from(&out.force[1]);
        f
    }

    /// The stiffness and damping matrices are the derivatives of the internal forces (central
    /// differences with right rotation increments). The configuration derivative is checked
    /// undamped: the configuration dependence of the damping forces (through P and Rᵀẋ) is left out
    /// of the tangent, as documented. Tolerances 1e-5 (stiffness) and 1e-6 (damping) relative.
    #[test]
    fn tangent_matches_finite_differences() {
        let e = element();
        let frames = [
            (
                Vector3::new(0.1, -0.2, 0.3),
                so3_exp(&Vector3::new(0.3, -0.5, 0.8)),
            ),
            (
                Vector3::new(1.7, 0.9, -0.4),
                so3_exp(&Vector3::new(-0.2, 0.9, 1.1)),
            ),
        ];
        let v = [
            Vector6::new(0.3, -0.1, 0.2, 0.5, -0.4, 0.1),
            Vector6::new(-0.2, 0.4, 0.1, -0.3, 0.2, 0.6),
        ];
        let tangent = |e: &BeamElement| {
            evaluate(
                e,
                &NodeView {
                    x: &frames[0].0,
                    r: &frames[0].1,
                    v: &v[0],
                },
                &NodeView {
                    x: &frames[1].0,
                    r: &frames[1].1,
                    v: &v[1],
                },
                true,
            )
        };
        let h = 1e-6;
        let mut undamped = e.clone();
        undamped.damping_s = Vector6::zeros();
        let exact = tangent(&undamped);
        let scale = exact.stiffness.abs().max();
        for i in 0..12 {
            let (mut qp, mut qm) = ([0.0; 12], [0.0; 12]);
            qp[i] = h;
            qm[i] = -h;
            let fd = (perturbed_forces(&undamped, &frames, &qp, &v)
                - perturbed_forces(&undamped, &frames, &qm, &v))
                / (2.0 * h);
            let err = (fd - exact.stiffness.column(i)).norm();
            assert!(err < 1e-5 * scale, "column {i}: error {err}, scale {scale}");
        }
        // Velocity derivative of the damped element: exact (forces are linear in the velocities).
        let damped = tangent(&e);
        for i in 0..12 {
            let (mut vp, mut vm) = (v, v);
            vp[i / 6][i % 6] += h;
            vm[i / 6][i % 6] -= h;
            let fd = (perturbed_forces(&e, &frames, &[0.0; 12], &vp)
                - perturbed_forces(&e, &frames, &[0.0; 12], &vm))
                / (2.0 * h);
            let err = (fd - damped.damping.column(i)).norm();
            assert!(
                err < 1e-6 * damped.damping.abs().max(),
                "damping column {i}: {err}"
            );
        }
    }

    /// A rigid motion of the whole element changes neither the strains nor the force magnitudes
    /// (objectivity), and the forces balance (zero resultant force and moment).
    #[test]
    fn objective_and_balanced() {
        let mut e = element();
        e.damping_s = Vector6::zeros();
        let xa = Vector3::new(0.0, 0.0, 0.0);
        let ra = so3_exp(&Vector3::new(0.1, 0.2, 0.3));
        let xb = Vector3::new(1.9, 0.3, -0.2);
        let rb = so3_exp(&Vector3::new(0.4, -0.1, 0.7));
        let z = Vector6::zeros();
        let base = strains(
            &e,
            &NodeView {
                x: &xa,
                r: &ra,
                v: &z,
            },
            &NodeView {
                x: &xb,
                r: &rb,
                v: &z,
            },
        );
        let g = so3_exp(&Vector3::new(2.0, -1.0, 0.5));
        let shift = Vector3::new(5.0, -3.0, 2.0);
        let (xa2, xb2) = (g * xa + shift, g * xb + shift);
        let (ra2, rb2) = (g * ra, g * rb);
        let moved = strains(
            &e,
            &NodeView {
                x: &xa2,
                r: &ra2,
                v: &z,
            },
            &NodeView {
                x: &xb2,
                r: &rb2,
                v: &z,
            },
        );
        assert!((base - moved).norm() < 1e-12);
        let out = evaluate(
            &e,
            &NodeView {
                x: &xa,
                r: &ra,
                v: &z,
            },
            &NodeView {
                x: &xb,
                r: &rb,
                v: &z,
            },
            false,
        );
        let fa = Vector3::new(out.force[0][0], out.force[0][1], out.force[0][2]);
        let fb = Vector3::new(out.force[1][0], out.force[1][1], out.force[1][2]);
        assert!((fa + fb).norm() < 1e-9 * fa.norm());
        let ma = ra * Vector3::new(out.force[0][3], out.force[0][4], out.force[0][5]);
        let mb = rb * Vector3::new(out.force[1][3], out.force[1][4], out.force[1][5]);
        let total = ma + mb + xa.cross(&fa) + xb.cross(&fb);
        assert!(total.norm() < 1e-9 * (ma.norm() + fa.norm()));
    }
}
