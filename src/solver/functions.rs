//! Scalar functions of time: load time histories and prescribed joint motions, with the smooth
//! ramp-up that lets a run start without a shock.

use crate::solver::error::ModelError;

/// A time history that scales a load (dimensionless factor).
#[derive(Debug, Clone, PartialEq)]
pub enum TimeFunction {
    /// 1 at all times.
    Constant,
    /// Linear rise from 0 at t = 0 to 1 at t = duration, then 1.
    Ramp {
        /// Rise time, s (≤ 0: 1 from the start).
        duration_s: f64,
    },
    /// 0 before `at_s`, 1 from `at_s` on.
    Step {
        /// Switch time, s.
        at_s: f64,
    },
    /// offset + amplitude·sin(2πft + phase).
    Sinusoid {
        /// Amplitude of the factor.
        amplitude: f64,
        /// Frequency f, Hz.
        frequency_hz: f64,
        /// Phase, rad.
        phase_rad: f64,
        /// Mean value of the factor.
        offset: f64,
    },
    /// Piecewise-linear through (t, value) points; constant beyond the ends.
    Table(Table),
}

impl TimeFunction {
    /// The factor at time `t`, s.
    pub fn value(&self, t: f64) -> f64 {
        match self {
            TimeFunction::Constant => 1.0,
            TimeFunction::Ramp { duration_s } => {
                if *duration_s <= 0.0 {
                    1.0
                } else {
                    (t / duration_s).clamp(0.0, 1.0)
                }
            }
            TimeFunction::Step { at_s } => {
                if t >= *at_s {
                    1.0
                } else {
                    0.0
                }
            }
            TimeFunction::Sinusoid {
                amplitude,
                frequency_hz,
                phase_rad,
                offset,
            } => offset + amplitude * (std::f64::consts::TAU * frequency_hz * t + phase_rad).sin(),
            TimeFunction::Table(tab) => tab.value(t),
        }
    }
}

/// Piecewise-linear table with strictly increasing abscissae (checked at construction).
#[derive(Debug, Clone, PartialEq)]
pub struct Table {
    t: Vec<f64>,
    y: Vec<f64>,
}

impl Table {
    /// A table through `points`, rows [t, value]; `what` names it in errors. Fails if the table is
    /// empty, its abscissae do not increase strictly or an entry is not finite.
    pub fn new(points: &[[f64; 2]], what: &str) -> Result<Self, ModelError> {
        if points.is_empty() {
            return Err(ModelError::invalid(
                what,
                "a table needs at least one point",
            ));
        }
        for w in points.windows(2) {
            if w[1][0].partial_cmp(&w[0][0]) != Some(std::cmp::Ordering::Greater) {
                return Err(ModelError::invalid(
                    what,
                    format!(
                        "table abscissae must increase strictly, but {} is followed by {}",
                        w[0][0], w[1][0]
                    ),
                ));
            }
        }
        if points
            .iter()
            .any(|p| !p[0].is_finite() || !p[1].is_finite())
        {
            return Err(ModelError::invalid(
                what,
                "table entries must be finite numbers",
            ));
        }
        Ok(Self {
            t: points.iter().map(|p| p[0]).collect(),
            y: points.iter().map(|p| p[1]).collect(),
        })
    }

    /// The value at `t`, interpolated linearly; the end values beyond the ends.
    pub fn value(&self, t: f64) -> f64 {
        let n = self.t.len();
        if t <= self.t[0] {
            return self.y[0];
        }
        if t >= self.t[n - 1] {
            return self.y[n - 1];
        }
        let i = self.t.partition_point(|&ti| ti <= t) - 1;
        let f = (t - self.t[i]) / (self.t[i + 1] - self.t[i]);
        self.y[i] + f * (self.y[i + 1] - self.y[i])
    }
}

/// Smooth ramp factor s(x) = 6x⁵ − 15x⁴ + 10x³ on [0, 1]: s, s′ and s″ vanish at 0 and s′, s″ at 1,
/// so a ramped motion starts from rest with zero acceleration.
pub fn smooth_ramp(x: f64) -> f64 {
    let x = x.clamp(0.0, 1.0);
    x * x * x * (10.0 + x * (-15.0 + 6.0 * x))
}

/// ∫₀ˣ s(ξ) dξ = x⁶ − 3x⁵ + 2.5x⁴ for x ≤ 1, and ½ + (x − 1) beyond.
fn smooth_ramp_integral(x: f64) -> f64 {
    if x <= 0.0 {
        0.0
    } else if x >= 1.0 {
        0.5 + (x - 1.0)
    } else {
        x * x * x * x * (2.5 + x * (-3.0 + x))
    }
}

/// A prescribed relative angle φ(t) in radians.
#[derive(Debug, Clone, PartialEq)]
pub struct Motion {
    /// How the angle varies before the ramp is applied.
    pub kind: MotionKind,
    /// Duration of the smooth ramp-up; 0 for none.
    pub ramp_s: f64,
}

/// The shape of a prescribed angle φ(t), radians.
#[derive(Debug, Clone, PartialEq)]
pub enum MotionKind {
    /// φ = ω t (with a ramp, the rate ω is reached smoothly).
    Rate {
        /// Angular rate ω, rad/s.
        rate_rad_s: f64,
    },
    /// φ = offset + amplitude·sin(2πft + phase) (with a ramp, the whole angle is faded in).
    Sinusoid {
        /// Amplitude, rad.
        amplitude_rad: f64,
        /// Frequency f, Hz.
        frequency_hz: f64,
        /// Phase, rad.
        phase_rad: f64,
        /// Mean angle, rad.
        offset_rad: f64,
    },
    /// φ(t) piecewise linear, faded in by the ramp.
    Table(Table),
}

impl Motion {
    /// The prescribed angle φ(t), rad, with the ramp applied.
    pub fn angle(&self, t: f64) -> f64 {
        let ramp = self.ramp_s;
        match &self.kind {
            MotionKind::Rate { rate_rad_s } => {
                if ramp > 0.0 {
                    rate_rad_s * ramp * smooth_ramp_integral(t / ramp)
                } else {
                    rate_rad_s * t
                }
            }
            MotionKind::Sinusoid {
                amplitude_rad,
                frequency_hz,
                phase_rad,
                offset_rad,
            } => {
                let raw = offset_rad
                    + amplitude_rad * (std::f64::consts::TAU * frequency_hz * t + phase_rad).sin();
                raw * self.fade(t)
            }
            MotionKind::Table(tab) => tab.value(t) * self.fade(t),
        }
    }

    fn fade(&self, t: f64) -> f64 {
        if self.ramp_s > 0.0 {
            smooth_ramp(t / self.ramp_s)
        } else {
            1.0
        }
    }

    /// dφ/dt and d²φ/dt² by central differences (used only for initial conditions and outputs).
    pub fn rate_and_acceleration(&self, t: f64) -> (f64, f64) {
        let h = 1e-5 * (1.0 + t.abs());
        let (p, c, m) = (self.angle(t + h), self.angle(t), self.angle(t - h));
        ((p - m) / (2.0 * h), (p - 2.0 * c + m) / (h * h))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ramp_is_smooth_and_reaches_rate() {
        let m = Motion {
            kind: MotionKind::Rate { rate_rad_s: 6.0 },
            ramp_s: 1.0,
        };
        let (w0, a0) = m.rate_and_acceleration(1e-3);
        assert!(w0.abs() < 1e-6 && a0.abs() < 1e-3);
        let (w, a) = m.rate_and_acceleration(2.0);
        assert!((w - 6.0).abs() < 1e-6 && a.abs() < 1e-3);
        // Past the ramp the angle lags the unramped one by ω·T/2 (the ramp integral is ½).
        assert!((m.angle(3.0) - (6.0 * 3.0 - 3.0)).abs() < 1e-12);
    }

    #[test]
    fn table_interpolates_and_rejects_unsorted() {
        let t = Table::new(&[[0.0, 0.0], [1.0, 2.0], [3.0, 2.0]], "x").unwrap();
        assert_eq!(t.value(0.5), 1.0);
        assert_eq!(t.value(10.0), 2.0);
        assert!(Table::new(&[[0.0, 0.0], [0.0, 1.0]], "x").is_err());
    }
}
