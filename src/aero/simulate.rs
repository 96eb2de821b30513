//! A rigid 2D section driven through prescribed pitch and plunge in a uniform freestream, with the
//! Peters states integrated by the trapezoidal rule (second order, A-stable): the engine behind
//! `flapsweep section` and the verification of the aerodynamics against Theodorsen and Wagner.

use serde::Serialize;

use crate::aero::coefficients::CoefficientModel;
use crate::aero::peters::PetersInflow;
use crate::aero::section::{loads, wake_speed, SectionData, SectionMotion};
use crate::solver::functions::{smooth_ramp, Table};

/// A prescribed scalar history with its first two derivatives.
#[derive(Debug, Clone, PartialEq)]
pub enum Signal {
    /// 0 at all times.
    Zero,
    /// offset + amplitude·sin(2πft + phase).
    Sinusoid {
        /// Amplitude (rad for the pitch, length for the plunge).
        amplitude: f64,
        /// Frequency f, Hz.
        frequency_hz: f64,
        /// Phase, rad.
        phase_rad: f64,
        /// Mean value.
        offset: f64,
    },
    /// 0 before `at_s`, `amplitude` after; with `rise_s` > 0 the change follows the C² ramp.
    Step {
        /// Value after the change.
        amplitude: f64,
        /// Start of the change, s.
        at_s: f64,
        /// Duration of the change, s (≤ 0: a jump).
        rise_s: f64,
    },
    /// rate·(t − start_s) after `start_s`, 0 before (a plunge ramp is a step in angle of attack).
    Ramp {
        /// Rate of change, per second.
        rate: f64,
        /// Start time, s.
        start_s: f64,
    },
    /// Piecewise linear.
    Table(Table),
}

impl Signal {
    /// (value, rate, acceleration) at t; impulses at kinks are not represented.
    pub fn evaluate(&self, t: f64) -> (f64, f64, f64) {
        match self {
            Signal::Zero => (0.0, 0.0, 0.0),
            Signal::Sinusoid {
                amplitude,
                frequency_hz,
                phase_rad,
                offset,
            } => {
                let w = std::f64::consts::TAU * frequency_hz;
                let arg = w * t + phase_rad;
                (
                    offset + amplitude * arg.sin(),
                    amplitude * w * arg.cos(),
                    -amplitude * w * w * arg.sin(),
                )
            }
            Signal::Step {
                amplitude,
                at_s,
                rise_s,
            } => {
                if t < *at_s {
                    (0.0, 0.0, 0.0)
                } else if *rise_s <= 0.0 || t >= at_s + rise_s {
                    (*amplitude, 0.0, 0.0)
                } else {
                    let x = (t - at_s) / rise_s;
                    let ds = 30.0 * x * x * (1.0 - x) * (1.0 - x) / rise_s;
                    let dds = 60.0 * x * (1.0 - x) * (1.0 - 2.0 * x) / (rise_s * rise_s);
                    (amplitude * smooth_ramp(x), amplitude * ds, amplitude * dds)
                }
            }
            Signal::Ramp { rate, start_s } => {
                if t < *start_s {
                    (0.0, 0.0, 0.0)
                } else {
                    (rate * (t - start_s), *rate, 0.0)
                }
            }
            Signal::Table(tab) => {
                let h = 1e-7 * (1.0 + t.abs());
                let v = tab.value(t);
                let rate = (tab.value(t + h) - tab.value(t - h)) / (2.0 * h);
                (v, rate, 0.0)
            }
        }
    }
}

/// A rigid section run.
#[derive(Debug, Clone)]
pub struct SectionCase {
    /// Semichord, air density and wake forcing.
    pub data: SectionData,
    /// Freestream speed U, along +x.
    pub freestream: f64,
    /// Pitch axis in semichords aft of midchord (Theodorsen's a).
    pub pivot: f64,
    /// Number N of Peters states.
    pub inflow_states: usize,
    /// End time, s.
    pub t_end: f64,
    /// Time step, s (trapezoidal rule).
    pub dt: f64,
    /// Nose-up pitch angle θ(t), radians.
    pub pitch: Signal,
    /// Plunge h(t), positive downward (Theodorsen's convention).
    pub plunge: Signal,
    /// Lower bound of the wake convection speed (default 5 % of the freestream).
    pub wake_speed_floor: f64,
}

/// Time series written by `flapsweep section`.
#[derive(Debug, Clone, Default, Serialize, PartialEq)]
pub struct SectionHistory {
    /// Times, s.
    pub t: Vec<f64>,
    /// Per unit span, normal to the freestream, positive up.
    pub lift: Vec<f64>,
    /// Per unit span, along the freestream (downstream positive).
    pub drag: Vec<f64>,
    /// About the pivot, nose-up positive.
    pub moment: Vec<f64>,
    /// Induced inflow λ0.
    pub lambda0: Vec<f64>,
    /// Effective angle of attack, deg.
    pub alpha_eff_deg: Vec<f64>,
}

/// Relative motion of the rigid section at time t: air at `freestream` along +x, chord
/// t = (cos θ, −sin θ), normal n = (sin θ, cos θ) (x downstream, z up).
fn motion(case: &SectionCase, t: f64) -> (SectionMotion, f64) {
    let (theta, dtheta, ddtheta) = case.pitch.evaluate(t);
    let (_, dh, ddh) = case.plunge.evaluate(t);
    let b = case.data.semichord;
    let a = case.pivot;
    let (s, c) = theta.sin_cos();
    let u = case.freestream;
    // Air velocity relative to the pivot: (U, ḣ) in (x, z); projected on t and n.
    let u0 = u * c - dh * s;
    let w_pivot = u * s + dh * c;
    let w_qc = w_pivot + b * (-0.5 - a) * dtheta;
    let w0_dot = u * c * dtheta + ddh * c - dh * s * dtheta - a * b * ddtheta;
    (
        SectionMotion {
            u0,
            w_qc,
            rate: dtheta,
            w0_dot,
            rate_dot: ddtheta,
        },
        theta,
    )
}

/// Runs the case; `progress(fraction)` is called as it advances.
pub fn run(
    case: &SectionCase,
    model: &dyn CoefficientModel,
    progress: &mut dyn FnMut(f64),
) -> Result<SectionHistory, String> {
    let inflow = PetersInflow::new(case.inflow_states).map_err(|e| e.to_string())?;
    let n = inflow.len();
    let b = case.data.semichord;
    let h = case.dt;
    let steps = (case.t_end / h - 1e-9).ceil().max(0.0) as usize;
    let modal = &inflow.modal;
    // Modal inflow states ν (peters.rs).
    let mut nu = vec![0.0; n];
    let mut b_nu = vec![0.0; n];
    let mut out = SectionHistory::default();
    let record = |out: &mut SectionHistory, t: f64, nu: &[f64]| {
        let (m, theta) = motion(case, t);
        let l = loads(&case.data, &inflow, model, &m, modal.induced(nu));
        // Section axes to (x, z): t = (cos θ, −sin θ), n = (sin θ, cos θ).
        let (s, c) = theta.sin_cos();
        let fx = l.force_t * c + l.force_n * s;
        let fz = -l.force_t * s + l.force_n * c;
        // Moment about the pivot: the c/4 force sits b(−½ − a) aft of it.
        let moment = l.moment + b * (0.5 + case.pivot) * l.force_n;
        out.t.push(t);
        out.lift.push(fz);
        out.drag.push(fx);
        out.moment.push(moment);
        out.lambda0.push(l.lambda0);
        out.alpha_eff_deg.push(l.alpha.to_degrees());
    };
    // Each state equation reads B ν̇ + (u/b)(ν + W⁻¹A⁻¹c w) = 0.
    let drive = |t: f64| -> (f64, f64) {
        let (m, _) = motion(case, t);
        let w34 = m.w_qc + b * m.rate;
        let (u, _, _) = wake_speed(m.u0, w34, case.wake_speed_floor);
        (u / b, case.data.wake_forcing.velocity(model, m.u0, w34).0)
    };
    record(&mut out, 0.0, &nu);
    let (mut k0, mut w0) = drive(0.0);
    for step in 1..=steps {
        let t = step as f64 * h;
        let (k1, w1) = drive(t);
        // Trapezoidal rule: (B/h + ½k₁) ν₁ = (B/h − ½k₀) ν₀ − ½ W⁻¹A⁻¹c (k₁w₁ + k₀w₀).
        modal.apply(&nu, &mut b_nu);
        for i in 0..n {
            nu[i] = b_nu[i] / h - 0.5 * k0 * nu[i] - 0.5 * modal.forcing[i] * (k1 * w1 + k0 * w0);
        }
        modal.solve_shifted(1.0 / h, 0.5 * k1, &mut nu);
        if nu.iter().any(|v| !v.is_finite()) {
            return Err(format!("inflow states became non-finite at t = {t}"));
        }
        record(&mut out, t, &nu);
        (k0, w0) = (k1, w1);
        progress(step as f64 / steps as f64);
    }
    Ok(out)
}
