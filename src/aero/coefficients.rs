//! Steady section coefficient models behind one trait: the thin airfoil (for verification), the
//! Dickinson, Lehmann & Sane (1999) Robofly fits (the default for flapping wings), and a user
//! table. All are defined for every angle of attack in (−180°, 180°] and are continuous there, so
//! Newton iterations crossing stroke reversal (α through 0° and ±90°) see no jump.

use std::f64::consts::PI;

/// Coefficients at one angle of attack, with their derivatives with respect to α (radians).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Coefficients {
    /// Lift coefficient C_L (force normal to the effective flow).
    pub lift: f64,
    /// Drag coefficient C_D (force along the effective flow).
    pub drag: f64,
    /// Pitching moment about the quarter chord, nose-up positive.
    pub moment: f64,
    /// dC_L/dα, per radian.
    pub dlift: f64,
    /// dC_D/dα, per radian.
    pub ddrag: f64,
    /// dC_M/dα, per radian.
    pub dmoment: f64,
}

/// A steady section coefficient model: C_L, C_D and C_M (about the quarter chord) as functions
/// of the angle of attack, with their derivatives.
pub trait CoefficientModel: Send + Sync + std::fmt::Debug {
    /// Coefficients at angle of attack `alpha` (radians, any value; wrapped to (−π, π]).
    fn coefficients(&self, alpha: f64) -> Coefficients;

    /// C_L and dC_L/dα alone (the circulation wake forcing needs no more); models whose drag costs
    /// as much as their lift override it.
    fn lift(&self, alpha: f64) -> (f64, f64) {
        let c = self.coefficients(alpha);
        (c.lift, c.dlift)
    }
}

/// Wraps an angle to (−π, π].
pub fn wrap(alpha: f64) -> f64 {
    // The angles of attack come from atan2, already in range; skip the division for them.
    if alpha > -PI && alpha <= PI {
        return alpha;
    }
    let a = alpha.rem_euclid(2.0 * PI);
    if a > PI {
        a - 2.0 * PI
    } else {
        a
    }
}

/// Thin-airfoil lift extended to all angles as C_L = π sin 2α (= 2πα to O(α³)), no drag, no moment
/// about the quarter chord. With lift normal to the effective flow this reproduces the linear
/// circulatory lift 2πρb·u·w exactly (V² sin α cos α = u w).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ThinAirfoil;

impl CoefficientModel for ThinAirfoil {
    fn coefficients(&self, alpha: f64) -> Coefficients {
        Coefficients {
            lift: PI * (2.0 * alpha).sin(),
            dlift: 2.0 * PI * (2.0 * alpha).cos(),
            ..Coefficients::default()
        }
    }
}

/// Dickinson et al. (1999) fits, α in degrees on [0°, 90°]:
/// C_L = 0.225 + 1.58 sin(2.13α − 7.20°), C_D = 1.92 − 1.55 cos(2.04α − 9.82°).
/// Extended as a symmetric flat plate: C_L odd in α and C_L(180° − α) = −C_L(α), C_D even with
/// C_D(180° − α) = C_D(α). The fit's C_L(0°) = 0.027 and C_L(90°) = 0.10 would make the odd
/// extension jump, so C_L is blended linearly to zero over ±3° around 0° and 90°.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Dickinson;

const BLEND_DEG: f64 = 3.0;

/// Fit value and its derivative per radian of θ (the argument is 2.13 θ − 7.20° with θ in radians
/// scaled by 2.13, so d/dθ brings the factor 2.13).
fn dickinson_lift(theta_deg: f64) -> (f64, f64) {
    let (sin, cos) = (2.13 * theta_deg - 7.20).to_radians().sin_cos();
    (0.225 + 1.58 * sin, 1.58 * cos * 2.13)
}

fn dickinson_drag(theta_deg: f64) -> (f64, f64) {
    let (sin, cos) = (2.04 * theta_deg - 9.82).to_radians().sin_cos();
    (1.92 - 1.55 * cos, 1.55 * sin * 2.04)
}

/// The folding of any α onto the fit's [0°, 90°]: φ in degrees and σ = ±1, which is both the sign
/// C_L takes (odd in α, odd about 90°) and dφ/dα.
fn dickinson_fold(alpha: f64) -> (f64, f64) {
    let a = wrap(alpha).to_degrees();
    let sign = if a < 0.0 { -1.0 } else { 1.0 };
    let theta = a.abs();
    // Reflect about 90°: θ′ = 180° − θ, lift sign flipped.
    let (phi, reflect) = if theta > 90.0 {
        (180.0 - theta, -1.0)
    } else {
        (theta, 1.0)
    };
    // dφ/dθ = reflect, dθ/dα = sign.
    (phi, sign * reflect)
}

/// Blended C_L and its slope per radian of φ.
fn dickinson_blended_lift(phi: f64) -> (f64, f64) {
    // Blend slopes are per degree; everything returned is per radian.
    let per_rad = 180.0 / PI;
    if phi < BLEND_DEG {
        let (v, _) = dickinson_lift(BLEND_DEG);
        (v * phi / BLEND_DEG, v / BLEND_DEG * per_rad)
    } else if phi > 90.0 - BLEND_DEG {
        // Linear to zero at 90°, from the fit's value at 87°.
        let (v, _) = dickinson_lift(90.0 - BLEND_DEG);
        (v * (90.0 - phi) / BLEND_DEG, -v / BLEND_DEG * per_rad)
    } else {
        dickinson_lift(phi)
    }
}

impl CoefficientModel for Dickinson {
    fn coefficients(&self, alpha: f64) -> Coefficients {
        let (phi, sigma) = dickinson_fold(alpha);
        let (cd, dcd) = dickinson_drag(phi);
        let (cl, dcl) = dickinson_blended_lift(phi);
        Coefficients {
            lift: sigma * cl,
            drag: cd,
            moment: 0.0,
            dlift: sigma * dcl * sigma,
            ddrag: dcd * sigma,
            dmoment: 0.0,
        }
    }

    fn lift(&self, alpha: f64) -> (f64, f64) {
        let (phi, sigma) = dickinson_fold(alpha);
        let (cl, dcl) = dickinson_blended_lift(phi);
        (sigma * cl, sigma * dcl * sigma)
    }
}

/// A user table of (α°, C_L, C_D, C_M) rows with strictly increasing α, linearly interpolated;
/// beyond its ends the end rows hold (a table spanning −180°…180° is therefore periodic if its end
/// rows agree).
#[derive(Debug, Clone, PartialEq)]
pub struct TableModel {
    alpha: Vec<f64>,
    rows: Vec<[f64; 3]>,
}

impl TableModel {
    /// Rows are [α in degrees, C_L, C_D, C_M about c/4].
    pub fn new(rows: &[[f64; 4]]) -> Result<Self, String> {
        if rows.len() < 2 {
            return Err("a coefficient table needs at least two rows".into());
        }
        if rows.iter().flatten().any(|v| !v.is_finite()) {
            return Err("coefficient table entries must be finite".into());
        }
        for w in rows.windows(2) {
            if w[1][0].partial_cmp(&w[0][0]) != Some(std::cmp::Ordering::Greater) {
                return Err(format!(
                    "coefficient table angles must increase strictly, but {}° is followed by {}°",
                    w[0][0], w[1][0]
                ));
            }
        }
        Ok(Self {
            alpha: rows.iter().map(|r| r[0].to_radians()).collect(),
            rows: rows.iter().map(|r| [r[1], r[2], r[3]]).collect(),
        })
    }
}

impl CoefficientModel for TableModel {
    fn coefficients(&self, alpha: f64) -> Coefficients {
        let a = wrap(alpha);
        let n = self.alpha.len();
        let pack = |v: [f64; 3], d: [f64; 3]| Coefficients {
            lift: v[0],
            drag: v[1],
            moment: v[2],
            dlift: d[0],
            ddrag: d[1],
            dmoment: d[2],
        };
        if a <= self.alpha[0] {
            return pack(self.rows[0], [0.0; 3]);
        }
        if a >= self.alpha[n - 1] {
            return pack(self.rows[n - 1], [0.0; 3]);
        }
        let i = self.alpha.partition_point(|&x| x <= a) - 1;
        let span = self.alpha[i + 1] - self.alpha[i];
        let f = (a - self.alpha[i]) / span;
        let (lo, hi) = (self.rows[i], self.rows[i + 1]);
        pack(
            std::array::from_fn(|k| lo[k] + f * (hi[k] - lo[k])),
            std::array::from_fn(|k| (hi[k] - lo[k]) / span),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// docs/physics.md §3 sanity values: α = 0°: C_D = 0.39; α = 45°: C_L = 1.80, C_D = 1.70.
    #[test]
    fn dickinson_sanity_values() {
        let c45 = Dickinson.coefficients(45f64.to_radians());
        assert!(
            (c45.lift - 1.80).abs() < 0.01 && (c45.drag - 1.70).abs() < 0.01,
            "{c45:?}"
        );
        assert!((Dickinson.coefficients(0.0).drag - 0.39).abs() < 0.01);
        // Flat-plate symmetry.
        let m = Dickinson.coefficients(-45f64.to_radians());
        assert!((m.lift + c45.lift).abs() < 1e-12 && (m.drag - c45.drag).abs() < 1e-12);
        let r = Dickinson.coefficients(135f64.to_radians());
        assert!((r.lift + c45.lift).abs() < 1e-12 && (r.drag - c45.drag).abs() < 1e-12);
    }

    /// Continuity everywhere (no jump above 1e-3 between angles 1e-6 rad apart) and derivatives that
    /// match central differences away from the blend kinks.
    #[test]
    fn models_are_continuous_with_consistent_derivatives() {
        let table = TableModel::new(&[
            [-180.0, 0.0, 0.1, 0.0],
            [0.0, 0.0, 0.1, 0.0],
            [20.0, 1.2, 0.2, -0.05],
            [180.0, 0.0, 0.1, 0.0],
        ])
        .unwrap();
        let models: [&dyn CoefficientModel; 3] = [&ThinAirfoil, &Dickinson, &table];
        for m in models {
            for i in -1799..1800 {
                let a = (i as f64 * 0.1 + 0.05).to_radians();
                let (lo, hi) = (m.coefficients(a - 1e-6), m.coefficients(a + 1e-6));
                assert!(
                    (hi.lift - lo.lift).abs() < 1e-3 && (hi.drag - lo.drag).abs() < 1e-3,
                    "{m:?} jump at {a}"
                );
                let c = m.coefficients(a);
                let fd = (hi.lift - lo.lift) / 2e-6;
                assert!(
                    (fd - c.dlift).abs() < 1e-4 * (1.0 + c.dlift.abs()),
                    "{m:?} dC_L at {}°: {fd} vs {}",
                    a.to_degrees(),
                    c.dlift
                );
                let fd = (hi.drag - lo.drag) / 2e-6;
                assert!(
                    (fd - c.ddrag).abs() < 1e-4 * (1.0 + c.ddrag.abs()),
                    "{m:?} dC_D at {}°",
                    a.to_degrees()
                );
            }
        }
    }

    /// Dickinson's own `lift` (the other models use the trait's default, which is `coefficients`)
    /// gives the C_L and slope of its `coefficients`, bit for bit, at every angle in 0.1° steps
    /// over two turns, through both blends and the reflections.
    #[test]
    fn dickinson_lift_alone_is_its_coefficients_lift() {
        for i in -3600..=3600 {
            let a = (i as f64 * 0.1).to_radians();
            let c = Dickinson.coefficients(a);
            assert_eq!(Dickinson.lift(a), (c.lift, c.dlift), "at {a}");
        }
    }

    #[test]
    fn thin_airfoil_is_two_pi_alpha_for_small_angles() {
        let a = 1e-3;
        assert!((ThinAirfoil.coefficients(a).lift - 2.0 * PI * a).abs() < 1e-8);
    }
}
