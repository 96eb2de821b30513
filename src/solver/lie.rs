//! Rotation and rigid-motion algebra: SO(3) and SE(3) exponential/logarithm maps, their right tangent
//! operators, and the derivative of the SE(3) inverse tangent needed by the beam's consistent tangent.
//!
//! Conventions (used everywhere in the solver):
//! - A rotation R maps body (section) components to global components; it is stored as a unit
//!   quaternion, so no parameterisation singularity exists at any angle.
//! - Increments are right-trivialised: `R ← R · exp(δθ~)`, with δθ in body components.
//! - An SE(3) twist is ordered (translation u, rotation ψ); `hat(u, ψ) = [[ψ~, u], [0, 0]]` and
//!   `ad(u, ψ) = [[ψ~, u~], [0, ψ~]]`.
//! - The right tangent T(d) satisfies `exp(d)⁻¹ · δexp(d) = hat(T(d) δd)`, i.e.
//!   T(d) = Σ (−ad_d)ᵏ/(k+1)!, and T⁻¹(d) = I + ½ ad_d + a(θ²) ad_d² + b(θ²) ad_d⁴ exactly, because the
//!   minimal polynomial of ad_d has degree 5 (eigenvalues 0, ±iθ, the latter with Jordan blocks).
//!   The scalar functions a, b follow from the Bernoulli series of (x/2)coth(x/2); see
//!   `inverse_tangent_coefficients`.

use nalgebra::{Matrix3, Matrix6, UnitQuaternion, Vector3, Vector6};

/// Skew-symmetric matrix ṽ with ṽ w = v × w.
#[inline]
pub fn skew(v: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -v.z, v.y, v.z, 0.0, -v.x, -v.y, v.x, 0.0)
}

/// Rotation for the rotation vector ψ. Below θ = 1 from the power series of cos(θ/2) and
/// sin(θ/2)/θ in θ² (no root, no division, no trigonometric call: the air stations and beam nodes
/// turn by far less than a radian per element or step); above it nalgebra's closed form.
#[inline]
pub fn so3_exp(psi: &Vector3<f64>) -> UnitQuaternion<f64> {
    let s = psi.norm_squared();
    if s < SERIES_ANGLE * SERIES_ANGLE {
        half_angle_quaternion(psi, s)
    } else {
        UnitQuaternion::from_scaled_axis(*psi)
    }
}

/// Terms of the power series in s = θ² used below θ = 1 (`SERIES_ANGLE`): the k-th is
/// (−1)ᵏ pre/(scaleᵏ (2k + first)!), and the tenth is below 1e-18 of the first there.
const fn trig_series(first: u64, scale: f64, pre: f64) -> [f64; 10] {
    let mut out = [0.0; 10];
    let mut k = 0;
    while k < 10 {
        let mut factorial = 1.0;
        let mut i = 2;
        while i <= 2 * k as u64 + first {
            factorial *= i as f64;
            i += 1;
        }
        let mut power = 1.0;
        let mut j = 0;
        while j < k {
            power *= scale;
            j += 1;
        }
        let sign = if k % 2 == 0 { 1.0 } else { -1.0 };
        out[k] = sign * pre / (power * factorial);
        k += 1;
    }
    out
}

/// cos(θ/2) = Σ (−1)ᵏ sᵏ/(4ᵏ(2k)!).
const COS_HALF: [f64; 10] = trig_series(0, 4.0, 1.0);
/// sin(θ/2)/θ = Σ (−1)ᵏ sᵏ/(2·4ᵏ(2k+1)!).
const SINC_HALF: [f64; 10] = trig_series(1, 4.0, 0.5);
/// (1 − cos θ)/θ² = Σ (−1)ᵏ sᵏ/(2k+2)!.
const VERSINE_OVER_S: [f64; 10] = trig_series(2, 1.0, 1.0);
/// (θ − sin θ)/θ³ = Σ (−1)ᵏ sᵏ/(2k+3)!.
const SINE_DEFECT_OVER_S: [f64; 10] = trig_series(3, 1.0, 1.0);

/// Σ c_k sᵏ by Estrin's scheme: the pairs and powers are independent, so the longest dependency
/// chain is five operations (s², s⁴, s⁸, then two multiply-adds) instead of Horner's nine.
#[inline]
fn series_sum(c: &[f64; 10], s: f64) -> f64 {
    let s2 = s * s;
    let s4 = s2 * s2;
    let s8 = s4 * s4;
    let low = (c[0] + c[1] * s) + s2 * (c[2] + c[3] * s);
    let mid = (c[4] + c[5] * s) + s2 * (c[6] + c[7] * s);
    low + s4 * mid + s8 * (c[8] + c[9] * s)
}

/// exp(ψ) from the half-angle series, s = |ψ|² < 1.
#[inline]
fn half_angle_quaternion(psi: &Vector3<f64>, s: f64) -> UnitQuaternion<f64> {
    let v = psi * series_sum(&SINC_HALF, s);
    UnitQuaternion::new_unchecked(nalgebra::Quaternion::new(
        series_sum(&COS_HALF, s),
        v.x,
        v.y,
        v.z,
    ))
}

/// Rotation vector of R with angle in [0, π].
#[inline]
pub fn so3_log(r: &UnitQuaternion<f64>) -> Vector3<f64> {
    r.scaled_axis()
}

/// Bernoulli-series coefficients c_k of (θ/2)cot(θ/2) − 1 = Σ_{k≥1} c_k θ^{2k}, c_k = (−1)ᵏ B_{2k}/(2k)!.
const COT_SERIES: [f64; 10] = [
    -1.0 / 12.0,
    -1.0 / 720.0,
    -1.0 / 30240.0,
    -1.0 / 1209600.0,
    -1.0 / 47900160.0,
    -691.0 / 1307674368000.0,
    -1.0 / 74724249600.0,
    -3617.0 / 10670622842880000.0,
    -43867.0 / 5109094217170944000.0,
    -174611.0 / 802857662698291200000.0,
];

/// Below this rotation angle the series are used (their terms fall like (θ/2π)^{2k}, so ten terms reach
/// round-off for θ < 1); above it the closed forms, which lose at most a few digits there.
const SERIES_ANGLE: f64 = 1.0;

/// Coefficients of the exact inverse tangent T⁻¹(d) = I + ½ad + a ad² + b ad⁴ as functions of s = θ²,
/// with their derivatives: returns (a, b, da/ds, db/ds).
///
/// With F(θ) = (θ/2)cot(θ/2) − 1 and G = −F′: a = −(θG + 4F)/(2θ²), b = −(θG + 2F)/(2θ⁴),
/// da/ds = −N/(4θ⁴), db/ds = −N/(4θ⁶), N = θ²G′ − 5θG − 8F. In series form
/// a = Σ (k−2) c_k s^{k−1}, b = Σ_{k≥2} (k−1) c_k s^{k−2}.
pub fn inverse_tangent_coefficients(s: f64) -> (f64, f64, f64, f64) {
    if s < SERIES_ANGLE * SERIES_ANGLE {
        let (mut a, mut b, mut da, mut db) = (0.0, 0.0, 0.0, 0.0);
        for (i, &c) in COT_SERIES.iter().enumerate().rev() {
            let k = (i + 1) as f64;
            // Horner in s for each sum; terms are indexed so that c_k multiplies s^{k-1} (a) etc.
            a = a * s + (k - 2.0) * c;
            if i >= 1 {
                b = b * s + (k - 1.0) * c;
            }
            if i >= 1 {
                da = da * s + (k - 2.0) * (k - 1.0) * c;
            }
            if i >= 2 {
                db = db * s + (k - 1.0) * (k - 2.0) * c;
            }
        }
        (a, b, da, db)
    } else {
        let t = s.sqrt();
        let half = 0.5 * t;
        let (sh, ch) = half.sin_cos();
        let cot = ch / sh;
        let f = half * cot - 1.0;
        let g = t / (4.0 * sh * sh) - 0.5 * cot;
        let gp = 1.0 / (2.0 * sh * sh) - t * ch / (4.0 * sh * sh * sh);
        let n = s * gp - 5.0 * t * g - 8.0 * f;
        let a = -(t * g + 4.0 * f) / (2.0 * s);
        let b = -(t * g + 2.0 * f) / (2.0 * s * s);
        (a, b, -n / (4.0 * s * s), -n / (4.0 * s * s * s))
    }
}

/// α(θ) = (1 − (θ/2)cot(θ/2))/θ², the ψ~² coefficient of the SO(3) inverse tangent, as a function
/// of s = θ².
#[inline]
pub fn so3_alpha(s: f64) -> f64 {
    let (a, b, _, _) = inverse_tangent_coefficients(s);
    a - b * s
}

/// SO(3) right tangent T(ψ) = I − (1−cosθ)/θ² ψ~ + (θ−sinθ)/θ³ ψ~².
pub fn so3_tangent(psi: &Vector3<f64>) -> Matrix3<f64> {
    so3_exp_and_tangent(psi).1
}

/// exp(ψ) and T(ψ) together: below θ = 1 from power series in θ² (as `so3_exp`), above it from
/// one sine and cosine of θ/2: 1 − cos θ = 2 sin²(θ/2) and sin θ = 2 sin(θ/2) cos(θ/2).
pub fn so3_exp_and_tangent(psi: &Vector3<f64>) -> (UnitQuaternion<f64>, Matrix3<f64>) {
    let (q, c1, c2) = so3_exp_and_tangent_coefficients(psi);
    let k = skew(psi);
    (q, Matrix3::identity() - c1 * k + c2 * k * k)
}

/// exp(ψ) and the coefficients of T(ψ) = I − c1 ψ~ + c2 ψ~²: c1 = (1 − cos θ)/θ² and
/// c2 = (θ − sin θ)/θ³, for callers that combine T with other polynomials in ψ~.
pub fn so3_exp_and_tangent_coefficients(psi: &Vector3<f64>) -> (UnitQuaternion<f64>, f64, f64) {
    let s = psi.norm_squared();
    if s < SERIES_ANGLE * SERIES_ANGLE {
        return (
            half_angle_quaternion(psi, s),
            series_sum(&VERSINE_OVER_S, s),
            series_sum(&SINE_DEFECT_OVER_S, s),
        );
    }
    let t = s.sqrt();
    let (sh, ch) = (0.5 * t).sin_cos();
    let v = psi * (sh / t);
    (
        UnitQuaternion::new_unchecked(nalgebra::Quaternion::new(ch, v.x, v.y, v.z)),
        2.0 * sh * sh / s,
        (t - 2.0 * sh * ch) / (s * t),
    )
}

/// SO(3) inverse right tangent T⁻¹(ψ) = I + ½ψ~ + α ψ~².
pub fn so3_tangent_inv(psi: &Vector3<f64>) -> Matrix3<f64> {
    let k = skew(psi);
    Matrix3::identity() + 0.5 * k + so3_alpha(psi.norm_squared()) * k * k
}

/// The SE(3) ad operator for the twist d = (u, ψ).
#[inline]
pub fn se3_ad(d: &Vector6<f64>) -> Matrix6<f64> {
    let u = d.fixed_rows::<3>(0).into_owned();
    let psi = d.fixed_rows::<3>(3).into_owned();
    let mut m = Matrix6::zeros();
    let ps = skew(&psi);
    m.fixed_view_mut::<3, 3>(0, 0).copy_from(&ps);
    m.fixed_view_mut::<3, 3>(0, 3).copy_from(&skew(&u));
    m.fixed_view_mut::<3, 3>(3, 3).copy_from(&ps);
    m
}

/// Relative rigid motion of frame B seen from frame A as an SE(3) twist: d = log(H_A⁻¹ H_B).
pub fn se3_relative_log(
    xa: &Vector3<f64>,
    ra: &UnitQuaternion<f64>,
    xb: &Vector3<f64>,
    rb: &UnitQuaternion<f64>,
) -> Vector6<f64> {
    let rel = ra.inverse() * rb;
    let psi = so3_log(&rel);
    let local = ra.inverse_transform_vector(&(xb - xa));
    // Translation part: u = J⁻¹(ψ) x with J(ψ) = T(−ψ)ᵀ... = T(−ψ); J⁻¹ = I − ½ψ~ + αψ~².
    let k = skew(&psi);
    let jinv = Matrix3::identity() - 0.5 * k + so3_alpha(psi.norm_squared()) * k * k;
    let u = jinv * local;
    Vector6::new(u.x, u.y, u.z, psi.x, psi.y, psi.z)
}

/// Everything the beam element needs about the inverse tangent at d, computed once:
/// T⁻¹(±d) = E ± O, with E = I + a ad² + b ad⁴ (even part) and O = ½ ad (odd part).
pub struct Se3InverseTangent {
    /// ad_dᵀ.
    pub ad_t: Matrix6<f64>,
    /// E = I + a ad_d² + b ad_d⁴, the even part of T⁻¹(±d).
    pub even: Matrix6<f64>,
    /// O = ½ ad_d, the odd part of T⁻¹(±d).
    pub odd: Matrix6<f64>,
    a: f64,
    b: f64,
    da: f64,
    db: f64,
    psi: Vector3<f64>,
}

impl Se3InverseTangent {
    /// The parts of T⁻¹ for the twist d = (u, ψ).
    pub fn new(d: &Vector6<f64>) -> Self {
        let ad = se3_ad(d);
        let psi = d.fixed_rows::<3>(3).into_owned();
        let (a, b, da, db) = inverse_tangent_coefficients(psi.norm_squared());
        let ad2 = ad * ad;
        let even = Matrix6::identity() + a * ad2 + b * ad2 * ad2;
        Self {
            ad_t: ad.transpose(),
            even,
            odd: 0.5 * ad,
            a,
            b,
            da,
            db,
            psi,
        }
    }

    /// T⁻¹(d).
    pub fn plus(&self) -> Matrix6<f64> {
        self.even + self.odd
    }

    /// T⁻¹(−d).
    pub fn minus(&self) -> Matrix6<f64> {
        self.even - self.odd
    }

    /// Z(±d, σ) = ∂/∂e [T⁻¹(e)ᵀ σ] at e = ±d, returned as (even part, odd part):
    /// Z(d,σ) = even + odd and Z(−d,σ) = even − odd.
    pub fn stress_derivative(&self, sigma: &Vector6<f64>) -> (Matrix6<f64>, Matrix6<f64>) {
        let at = &self.ad_t;
        let v1 = at * sigma;
        let v2 = at * v1;
        let v3 = at * v2;
        let v4 = at * v3;
        let l0 = lambda(sigma);
        // d(Aᵏσ)·δ = Σ_j Aʲ Λ(A^{k−1−j} σ) δ, evaluated in Horner form.
        let d2 = at * l0 + lambda(&v1);
        let d4 = at * (at * d2 + lambda(&v2)) + lambda(&v3);
        let mut odd = self.a * d2 + self.b * d4;
        let coef = self.da * v2 + self.db * v4;
        let grad = 2.0 * self.psi;
        for c in 0..3 {
            for r in 0..6 {
                odd[(r, 3 + c)] += coef[r] * grad[c];
            }
        }
        (0.5 * l0, odd)
    }
}

/// Λ(v) with ad_δᵀ v = Λ(v) δ: [[0, v₁~], [v₁~, v₂~]].
#[inline]
fn lambda(v: &Vector6<f64>) -> Matrix6<f64> {
    let v1 = skew(&v.fixed_rows::<3>(0).into_owned());
    let v2 = skew(&v.fixed_rows::<3>(3).into_owned());
    let mut m = Matrix6::zeros();
    m.fixed_view_mut::<3, 3>(0, 3).copy_from(&v1);
    m.fixed_view_mut::<3, 3>(3, 0).copy_from(&v1);
    m.fixed_view_mut::<3, 3>(3, 3).copy_from(&v2);
    m
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The fused map and `so3_exp` equal nalgebra's closed-form exponential (2e-16 per quaternion
    /// component, one rounding) and the tangent the closed form (1 − cos θ)/θ², (θ − sin θ)/θ³
    /// evaluated directly (its Taylor series below θ = 5e-3, where the direct form cancels), to
    /// 1e-13, on both sides of the series switch at θ = 1 and at θ = 0.
    #[test]
    fn fused_exponential_and_tangent_match_their_definitions() {
        for scale in [
            0.0, 1e-9, 1e-3, 9e-3, 1.1e-2, 0.3, 0.999_999, 1.0, 1.000_001, 3.0,
        ] {
            let psi = Vector3::new(0.3, -0.5, 0.8).normalize() * scale;
            let (q, t) = so3_exp_and_tangent(&psi);
            let reference = UnitQuaternion::from_scaled_axis(psi);
            for (name, q) in [("fused", q), ("alone", so3_exp(&psi))] {
                let q = q.into_inner();
                // Unit to round-off, and the same rotation component by component.
                assert!((q.norm() - 1.0).abs() < 2e-16, "{name} {scale}");
                assert!(
                    (q.coords - reference.coords).amax() < 2e-16,
                    "{name} {scale}: {}",
                    (q.coords - reference.coords).amax()
                );
            }
            let th = scale;
            let k = skew(&psi);
            let t2 = th * th;
            let (c1, c2) = if th > 5e-3 {
                ((1.0 - th.cos()) / t2, (th - th.sin()) / (t2 * th))
            } else {
                (
                    0.5 - t2 / 24.0 + t2 * t2 / 720.0,
                    1.0 / 6.0 - t2 / 120.0 + t2 * t2 / 5040.0,
                )
            };
            let exact = Matrix3::identity() - c1 * k + c2 * k * k;
            assert!(
                (t - exact).norm() < 1e-13,
                "{scale}: {}",
                (t - exact).norm()
            );
        }
    }

    /// SE(3) exponential: the frame reached from the identity along the twist d = (u, ψ),
    /// returned as (translation, rotation).
    fn se3_exp(d: &Vector6<f64>) -> (Vector3<f64>, UnitQuaternion<f64>) {
        let u = d.fixed_rows::<3>(0).into_owned();
        let psi = d.fixed_rows::<3>(3).into_owned();
        // J(ψ) = T(−ψ).
        (so3_tangent(&(-psi)) * u, so3_exp(&psi))
    }

    fn series_tangent(d: &Vector6<f64>) -> Matrix6<f64> {
        // T(d) = Σ (−ad)^k/(k+1)!, summed until round-off.
        let m = -se3_ad(d);
        let mut term = Matrix6::identity();
        let mut sum = Matrix6::identity();
        for k in 1..60 {
            term = term * m / (k as f64 + 1.0);
            sum += term;
        }
        sum
    }

    fn sample_twists() -> Vec<Vector6<f64>> {
        vec![
            Vector6::new(0.3, -0.2, 0.5, 1e-7, -2e-7, 3e-8),
            Vector6::new(1.0, 0.4, -0.7, 0.2, 0.1, -0.3),
            Vector6::new(-0.5, 2.0, 0.1, 0.9, -0.6, 0.4),
            Vector6::new(0.2, 0.3, 0.4, 2.0, 1.0, -1.5),
            Vector6::new(0.0, 0.0, 0.0, 0.0, 0.0, 3.0),
        ]
    }

    /// T⁻¹ from the degree-4 closed form inverts the defining power series of T to round-off.
    #[test]
    fn inverse_tangent_inverts_series() {
        for d in sample_twists() {
            let ti = Se3InverseTangent::new(&d).plus();
            let err = (ti * series_tangent(&d) - Matrix6::identity()).norm();
            assert!(err < 1e-12, "d={d:?} err={err}");
            let tim = Se3InverseTangent::new(&d).minus();
            let err = (tim * series_tangent(&(-d)) - Matrix6::identity()).norm();
            assert!(err < 1e-12, "d={d:?} err={err}");
        }
    }

    /// Series and closed-form branches agree where they meet (continuity of a, b and derivatives).
    #[test]
    fn coefficient_branches_agree() {
        let s = SERIES_ANGLE * SERIES_ANGLE;
        let lo = inverse_tangent_coefficients(s * (1.0 - 1e-12));
        let hi = inverse_tangent_coefficients(s * (1.0 + 1e-12));
        assert!((lo.0 - hi.0).abs() < 1e-13);
        assert!((lo.1 - hi.1).abs() < 1e-13);
        assert!((lo.2 - hi.2).abs() < 1e-12);
        assert!((lo.3 - hi.3).abs() < 1e-12);
        // Known limits: a(0) = B₂/2! = 1/12, b(0) = B₄/4! = −1/720.
        let z = inverse_tangent_coefficients(0.0);
        assert!((z.0 - 1.0 / 12.0).abs() < 1e-16 && (z.1 + 1.0 / 720.0).abs() < 1e-16);
    }

    /// exp and log are inverse, and the variation δd = T⁻¹(d)(δh_B) holds (finite differences).
    #[test]
    fn log_exp_and_variation() {
        for d in sample_twists() {
            let (x, r) = se3_exp(&d);
            let back = se3_relative_log(&Vector3::zeros(), &UnitQuaternion::identity(), &x, &r);
            assert!((back - d).norm() < 1e-12, "{back:?} vs {d:?}");
            let ti = Se3InverseTangent::new(&d).plus();
            for i in 0..6 {
                let h = 1e-6;
                let mut e = Vector6::zeros();
                e[i] = h;
                // Perturb frame B on the right: H_B exp(e).
                let (xe, re) = se3_exp(&e);
                let xb = x + r * xe;
                let rb = r * re;
                let dp = se3_relative_log(&Vector3::zeros(), &UnitQuaternion::identity(), &xb, &rb);
                e[i] = -h;
                let (xe, re) = se3_exp(&e);
                let dm = se3_relative_log(
                    &Vector3::zeros(),
                    &UnitQuaternion::identity(),
                    &(x + r * xe),
                    &(r * re),
                );
                let fd = (dp - dm) / (2.0 * h);
                let col = ti.column(i);
                assert!((fd - col).norm() < 1e-8, "col {i}: {fd:?} vs {col:?}");
            }
        }
    }

    /// Z(d, σ) is the derivative of T⁻¹(d)ᵀσ (central differences, tolerance 1e-7 absolute).
    #[test]
    fn stress_derivative_matches_finite_differences() {
        let sigma = Vector6::new(1.3, -0.4, 0.8, 0.5, -1.1, 0.7);
        for d in sample_twists() {
            let t = Se3InverseTangent::new(&d);
            let (ev, od) = t.stress_derivative(&sigma);
            for (sign, z) in [(1.0, ev + od), (-1.0, ev - od)] {
                for i in 0..6 {
                    let h = 1e-6;
                    let mut e = Vector6::zeros();
                    e[i] = h;
                    let f =
                        |dd: Vector6<f64>| Se3InverseTangent::new(&dd).plus().transpose() * sigma;
                    let fd = (f(sign * d + e) - f(sign * d - e)) / (2.0 * h);
                    assert!((fd - z.column(i)).norm() < 1e-7, "sign {sign} col {i}");
                }
            }
        }
    }

    #[test]
    fn so3_tangents_are_inverse() {
        for psi in [
            Vector3::new(1e-5, 2e-5, -1e-5),
            Vector3::new(0.4, -1.2, 2.0),
        ] {
            let e = (so3_tangent(&psi) * so3_tangent_inv(&psi) - Matrix3::identity()).norm();
            assert!(e < 1e-13);
        }
    }
}
