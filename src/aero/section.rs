//! The 2D section model: given the section's motion relative to the air and its inflow states,
//! the aerodynamic force at the quarter chord and the moment about it, with their derivatives.
//!
//! Circulatory part (the hybrid of docs/physics.md §6): the 3/4-chord normal velocity w₃/₄ is corrected
//! by the Peters induced inflow λ0; the coefficient model is evaluated at α = atan2(w₃/₄ − λ0, u0)
//! with V² = u0² + (w₃/₄ − λ0)², lift normal and drag along that effective flow, acting at c/4.
//! Non-circulatory part (apparent mass, Peters 2008): πρb² ẇ0 normal to the chord at midchord and
//! the moment −½πρb²u0w1 − ⅛πρb³ẇ1 about midchord, with w0 the midchord normal velocity and
//! w1 = bθ̇. The pitch-rate circulation (Sane–Dickinson's rotational lift) is already in w₃/₄ and
//! the added mass in ẇ0, so neither is added again.
//!
//! Axes: t along the chord from leading to trailing edge, n the upper normal. Velocities are those
//! of the air relative to the section: u0 > 0 when the leading edge leads, w > 0 when the air comes
//! from below (raising α). Angles and moments are nose-up positive.

use std::f64::consts::PI;

use crate::aero::coefficients::CoefficientModel;
use crate::aero::peters::PetersInflow;

/// The section's relative motion (per unit span).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct SectionMotion {
    /// Chordwise air speed.
    pub u0: f64,
    /// Normal air velocity at the quarter chord.
    pub w_qc: f64,
    /// Nose-up pitch rate θ̇.
    pub rate: f64,
    /// d/dt of the midchord normal velocity.
    pub w0_dot: f64,
    /// Nose-up pitch acceleration θ̈.
    pub rate_dot: f64,
}

/// Index of u0 among the motion inputs of the derivative arrays (`SectionLoads::d_motion`).
pub const U0: usize = 0;
/// Index of w_qc among the motion inputs.
pub const W_QC: usize = 1;
/// Index of the pitch rate among the motion inputs.
pub const RATE: usize = 2;
/// Index of the midchord normal acceleration among the motion inputs.
pub const W0_DOT: usize = 3;
/// Index of the pitch acceleration among the motion inputs.
pub const RATE_DOT: usize = 4;

/// Loads of a section and their derivatives with respect to the motion inputs (U0 … RATE_DOT) and
/// the inflow states μ.
#[derive(Debug, Clone, PartialEq)]
pub struct SectionLoads {
    /// Chordwise force at the quarter chord, towards the trailing edge, per unit span.
    pub force_t: f64,
    /// Normal force at the quarter chord, along the upper normal, per unit span.
    pub force_n: f64,
    /// Moment about the quarter chord, nose-up.
    pub moment: f64,
    /// Induced inflow λ0, a normal velocity: the effective normal velocity is w₃/₄ − λ0.
    pub lambda0: f64,
    /// Effective angle of attack (radians).
    pub alpha: f64,
    /// ∂(force_t, force_n, moment)/∂(u0, w_qc, rate, w0_dot, rate_dot).
    pub d_motion: [[f64; 5]; 3],
    /// ∂(force_t, force_n, moment)/∂λ0 (the states enter only through λ0 = ½bᵀμ + D w_f).
    pub d_lambda0: [f64; 3],
    /// The wake forcing velocity w_f and its derivatives by u0 and w₃/₄ (`WakeForcing::velocity`).
    pub forcing: (f64, f64, f64),
}

/// What drives the Peters wake states (docs/aero.md, "Wake forcing").
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[cfg_attr(feature = "service", derive(utoipa::ToSchema))]
#[serde(rename_all = "snake_case")]
pub enum WakeForcing {
    /// Peters' linear theory: the 3/4-chord normal velocity w₃/₄, i.e. the bound circulation of a
    /// thin airfoil, Γ = 2πb w₃/₄, at any angle.
    #[default]
    Kinematic,
    /// The bound circulation the coefficient model actually produces, from Kutta–Joukowski:
    /// Γ = L/(ρV) = bV C_L(α_qs) with α_qs = atan2(w₃/₄, u0) and V² = u0² + w₃/₄², fed to the
    /// states as w_f = Γ/(2πb) = V C_L(α_qs)/(2π). Equal to w₃/₄ for a thin airfoil at small
    /// angles; far below it at the post-stall angles of flapping wings, where the linear forcing
    /// would shed a wake for a circulation the section does not have.
    Circulation,
}

impl WakeForcing {
    /// The forcing velocity w_f and its derivatives with respect to u0 and w₃/₄.
    pub fn velocity(self, model: &dyn CoefficientModel, u0: f64, w34: f64) -> (f64, f64, f64) {
        match self {
            WakeForcing::Kinematic => (w34, 0.0, 1.0),
            WakeForcing::Circulation => {
                // Velocities are far from overflow, so the plain root (hypot guards against
                // overflow at several times the cost).
                let v = (u0 * u0 + w34 * w34).sqrt();
                if v == 0.0 {
                    return (0.0, 0.0, 0.0);
                }
                let (cl, dcl) = model.lift(w34.atan2(u0));
                let k = 0.5 / PI;
                (
                    k * v * cl,
                    k * (u0 * cl - w34 * dcl) / v,
                    k * (w34 * cl + u0 * dcl) / v,
                )
            }
        }
    }
}

/// Physical data of a section.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SectionData {
    /// Semichord b.
    pub semichord: f64,
    /// Air density ρ.
    pub air_density: f64,
    /// What drives the inflow states.
    pub wake_forcing: WakeForcing,
}

/// The loads' values alone: what a residual without its Jacobian needs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SectionValues {
    /// Chordwise force at the quarter chord, towards the trailing edge, per unit span.
    pub force_t: f64,
    /// Normal force at the quarter chord, along the upper normal, per unit span.
    pub force_n: f64,
    /// Moment about the quarter chord, nose-up, per unit span.
    pub moment: f64,
    /// Induced inflow λ0.
    pub lambda0: f64,
    /// Effective angle of attack atan2(w₃/₄ − λ0, u0), rad.
    pub alpha: f64,
    /// The wake forcing velocity w_f.
    pub forcing: f64,
}

/// What the values and the derivatives share: the effective flow, the coefficients there and the
/// loads' values.
struct Circulation {
    forcing: (f64, f64, f64),
    we: f64,
    v2: f64,
    v: f64,
    c: crate::aero::coefficients::Coefficients,
    values: SectionValues,
}

#[inline(always)]
fn circulation(
    data: &SectionData,
    inflow: &PetersInflow,
    model: &dyn CoefficientModel,
    m: &SectionMotion,
    induced: f64,
) -> Circulation {
    let b = data.semichord;
    let rho = data.air_density;
    let w34 = m.w_qc + b * m.rate;
    let forcing = data.wake_forcing.velocity(model, m.u0, w34);
    let lambda0 = inflow.lambda0(induced, forcing.0);
    let we = w34 - lambda0;
    let v2 = m.u0 * m.u0 + we * we;
    let v = v2.sqrt();
    let alpha = we.atan2(m.u0);
    let c = model.coefficients(alpha);
    // Circulatory force ρbV (C_L (−we, u0) + C_D (u0, we)) and moment 2ρb²V²C_M.
    let ft = rho * b * v * (-c.lift * we + c.drag * m.u0);
    let fn_ = rho * b * v * (c.lift * m.u0 + c.drag * we);
    let mc = 2.0 * rho * b * b * v2 * c.moment;
    // Non-circulatory terms, moved to the quarter chord.
    let l_nc = PI * rho * b * b * m.w0_dot;
    let w1 = b * m.rate;
    let m_nc_mid =
        -0.5 * PI * rho * b * b * m.u0 * w1 - 0.125 * PI * rho * b * b * b * (b * m.rate_dot);
    Circulation {
        forcing,
        we,
        v2,
        v,
        c,
        values: SectionValues {
            force_t: ft,
            force_n: fn_ + l_nc,
            moment: mc - 0.5 * b * l_nc + m_nc_mid,
            lambda0,
            alpha,
            forcing: forcing.0,
        },
    }
}

/// The section's loads for motion `m` and the inflow states' part of λ0, `induced` = ½bᵀμ
/// (`PetersInflow::modal.induced` of the modal states), without their derivatives.
pub fn load_values(
    data: &SectionData,
    inflow: &PetersInflow,
    model: &dyn CoefficientModel,
    m: &SectionMotion,
    induced: f64,
) -> SectionValues {
    circulation(data, inflow, model, m, induced).values
}

/// The section's loads for motion `m` and the inflow states' part of λ0, `induced` = ½bᵀμ
/// (`PetersInflow::modal.induced` of the modal states), with their derivatives.
pub fn loads(
    data: &SectionData,
    inflow: &PetersInflow,
    model: &dyn CoefficientModel,
    m: &SectionMotion,
    induced: f64,
) -> SectionLoads {
    let b = data.semichord;
    let rho = data.air_density;
    let Circulation {
        forcing,
        we,
        v2,
        v,
        c,
        values,
    } = circulation(data, inflow, model, m, induced);
    // Derivatives with respect to u0 and we.
    let (vu, vw) = if v > 0.0 {
        (m.u0 / v, we / v)
    } else {
        (0.0, 0.0)
    };
    let (au, aw) = if v2 > 0.0 {
        (-we / v2, m.u0 / v2)
    } else {
        (0.0, 0.0)
    };
    let dft_du = rho
        * b
        * (vu * (-c.lift * we + c.drag * m.u0)
            + v * (-c.dlift * au * we + c.ddrag * au * m.u0 + c.drag));
    let dft_dw = rho
        * b
        * (vw * (-c.lift * we + c.drag * m.u0)
            + v * (-c.dlift * aw * we - c.lift + c.ddrag * aw * m.u0));
    let dfn_du = rho
        * b
        * (vu * (c.lift * m.u0 + c.drag * we)
            + v * (c.dlift * au * m.u0 + c.lift + c.ddrag * au * we));
    let dfn_dw = rho
        * b
        * (vw * (c.lift * m.u0 + c.drag * we)
            + v * (c.dlift * aw * m.u0 + c.ddrag * aw * we + c.drag));
    let dmc_du = 2.0 * rho * b * b * (2.0 * m.u0 * c.moment + v2 * c.dmoment * au);
    let dmc_dw = 2.0 * rho * b * b * (2.0 * we * c.moment + v2 * c.dmoment * aw);
    // we = w34 − D w_f(u0, w34) − ½bᵀμ, w34 = w_qc + b·rate.
    let dwe_du0 = -inflow.direct * forcing.1;
    let dwe_dw34 = 1.0 - inflow.direct * forcing.2;
    let w1 = b * m.rate;
    let mut d = [[0.0; 5]; 3];
    let circ = [(dft_du, dft_dw), (dfn_du, dfn_dw), (dmc_du, dmc_dw)];
    for (row, (du, dw)) in circ.iter().enumerate() {
        d[row][U0] = du + dw * dwe_du0;
        d[row][W_QC] = dw * dwe_dw34;
        d[row][RATE] = dw * dwe_dw34 * b;
    }
    d[1][W0_DOT] = PI * rho * b * b;
    d[2][W0_DOT] = -0.5 * b * PI * rho * b * b;
    d[2][U0] += -0.5 * PI * rho * b * b * w1;
    d[2][RATE] += -0.5 * PI * rho * b * b * b * m.u0;
    d[2][RATE_DOT] = -0.125 * PI * rho * b.powi(4);
    SectionLoads {
        force_t: values.force_t,
        force_n: values.force_n,
        moment: values.moment,
        lambda0: values.lambda0,
        alpha: values.alpha,
        d_motion: d,
        d_lambda0: [-circ[0].1, -circ[1].1, -circ[2].1],
        forcing,
    }
}

/// Wake convection speed in the inflow equations: the local relative speed √(u0² + w₃/₄²), floored
/// so that the states stay damped when the section stops at stroke reversal. Returns the speed and
/// its derivatives with respect to u0 and w₃/₄.
pub fn wake_speed(u0: f64, w34: f64, floor: f64) -> (f64, f64, f64) {
    let v = (u0 * u0 + w34 * w34).sqrt();
    if v > floor && v > 0.0 {
        (v, u0 / v, w34 / v)
    } else {
        (floor, 0.0, 0.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::aero::coefficients::{Dickinson, ThinAirfoil};

    /// The derivatives reported by `loads` match central differences of the loads.
    #[test]
    fn load_derivatives_match_finite_differences() {
        let inflow = PetersInflow::new(6).unwrap();
        let induced = 0.37;
        let models: [&dyn CoefficientModel; 2] = [&ThinAirfoil, &Dickinson];
        for (model, wake_forcing) in models
            .into_iter()
            .flat_map(|m| [(m, WakeForcing::Kinematic), (m, WakeForcing::Circulation)])
        {
            let data = SectionData {
                semichord: 0.015,
                air_density: 1.225,
                wake_forcing,
            };
            for m in [
                SectionMotion {
                    u0: 3.0,
                    w_qc: 1.2,
                    rate: 20.0,
                    w0_dot: 40.0,
                    rate_dot: 500.0,
                },
                SectionMotion {
                    u0: -0.7,
                    w_qc: 2.5,
                    rate: -35.0,
                    w0_dot: -10.0,
                    rate_dot: 100.0,
                },
            ] {
                let base = loads(&data, &inflow, model, &m, induced);
                let value = |l: &SectionLoads| [l.force_t, l.force_n, l.moment];
                for k in 0..5 {
                    let h = 1e-6 * (1.0 + [m.u0, m.w_qc, m.rate, m.w0_dot, m.rate_dot][k].abs());
                    let shift = |s: f64| {
                        let mut p = m;
                        match k {
                            U0 => p.u0 += s,
                            W_QC => p.w_qc += s,
                            RATE => p.rate += s,
                            W0_DOT => p.w0_dot += s,
                            _ => p.rate_dot += s,
                        }
                        value(&loads(&data, &inflow, model, &p, induced))
                    };
                    let (p, q) = (shift(h), shift(-h));
                    for row in 0..3 {
                        let fd = (p[row] - q[row]) / (2.0 * h);
                        let scale = 1e-6 * (1.0 + fd.abs());
                        assert!(
                            (fd - base.d_motion[row][k]).abs() < scale,
                            "{model:?} {wake_forcing:?} row {row} input {k}: {fd} vs {}",
                            base.d_motion[row][k]
                        );
                    }
                }
                let h = 1e-7;
                let (p, q) = (
                    value(&loads(&data, &inflow, model, &m, induced + h)),
                    value(&loads(&data, &inflow, model, &m, induced - h)),
                );
                for row in 0..3 {
                    // The states enter through λ0 = induced + D w₃/₄ only.
                    let fd = (p[row] - q[row]) / (2.0 * h);
                    let exact = base.d_lambda0[row];
                    assert!(
                        (fd - exact).abs() < 1e-5 * (1.0 + fd.abs()),
                        "row {row}: {fd} vs {exact}"
                    );
                }
            }
        }
    }

    /// The circulation forcing is Kutta–Joukowski's Γ/(2πb): for the thin airfoil
    /// (C_L = π sin 2α) it is u0 w/V exactly, which tends to w₃/₄ at small angles (relative error
    /// α², here 1e-6 at α = 1e-3), and its derivatives match central differences to 1e-7.
    #[test]
    fn circulation_forcing_is_the_bound_circulation() {
        let (u0, w) = (2.0, 2e-3);
        let (wf, _, _) = WakeForcing::Circulation.velocity(&ThinAirfoil, u0, w);
        assert!((wf - u0 * w / u0.hypot(w)).abs() < 1e-15);
        assert!((wf / w - 1.0).abs() < 2e-6, "{wf} vs {w}");
        // At 55° with Dickinson's C_L ≈ 1.7, the linear forcing overstates Γ about threefold.
        let (u0, w) = (1.0, 55f64.to_radians().tan());
        let (wf, _, _) = WakeForcing::Circulation.velocity(&Dickinson, u0, w);
        assert!(w / wf > 2.5 && w / wf < 3.5, "{w} / {wf}");
        for model in [&ThinAirfoil as &dyn CoefficientModel, &Dickinson] {
            for (u0, w) in [(3.0, 1.2), (-0.7, 2.5), (0.4, -3.0)] {
                let (_, du, dw) = WakeForcing::Circulation.velocity(model, u0, w);
                let h = 1e-6;
                let f = |u: f64, v: f64| WakeForcing::Circulation.velocity(model, u, v).0;
                let fd_u = (f(u0 + h, w) - f(u0 - h, w)) / (2.0 * h);
                let fd_w = (f(u0, w + h) - f(u0, w - h)) / (2.0 * h);
                assert!(
                    (fd_u - du).abs() < 1e-7 * (1.0 + du.abs()),
                    "{fd_u} vs {du}"
                );
                assert!(
                    (fd_w - dw).abs() < 1e-7 * (1.0 + dw.abs()),
                    "{fd_w} vs {dw}"
                );
            }
        }
    }
}
