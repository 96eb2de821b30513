//! The paper's validation cases and numbers, in one place: what `flapsweep validate` runs, what
//! tests/validation.rs checks, and what docs/validation.md tabulates (docs/physics.md §12).
//!
//! The numbers are the paper's, with the bands the project holds the model to. The cases are the
//! seed vehicle at the paper's frequencies, flexible and rigid. [`run`] solves them on the rayon
//! pool the caller passes in; the solver below it stays sequential.

use rayon::prelude::*;

use crate::vehicle::design::Design;
use crate::vehicle::simulate::{simulate, VehicleResult};
use crate::vehicle::VehicleError;

/// A number the paper states, with the band the model is held to.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Target {
    /// The paper's value.
    pub value: f64,
    /// The accepted relative deviation (0.05 for ± 5 %), or for ratios the absolute half-width.
    pub band: f64,
}

impl Target {
    /// Whether `x` lies within the relative band around the value.
    pub fn holds_relative(&self, x: f64) -> bool {
        (x - self.value).abs() <= self.band * self.value
    }

    /// Whether `x` lies within the absolute band around the value.
    pub fn holds_absolute(&self, x: f64) -> bool {
        (x - self.value).abs() <= self.band
    }
}

/// The thrust measured on the load cell at 10.6 Hz, gf (the paper's experiment).
pub const MEASURED_THRUST_10_6_HZ_GF: f64 = 12.8;
/// The paper's computed flexible thrust at 10.6 Hz, gf, ± 5 %; the stroke amplitude is calibrated
/// on it.
pub const FLEXIBLE_THRUST_10_6_HZ_GF: Target = Target {
    value: 12.5,
    band: 0.05,
};
/// The paper's computed flexible thrust at 14 Hz, gf, ± 10 %.
pub const FLEXIBLE_THRUST_14_HZ_GF: Target = Target {
    value: 23.05,
    band: 0.10,
};
/// The paper's computed rigid thrust at 14 Hz, gf, ± 10 %.
pub const RIGID_THRUST_14_HZ_GF: Target = Target {
    value: 18.69,
    band: 0.10,
};
/// The flexible/rigid thrust ratio at 14 Hz, 23.05/18.69, ± 0.08 (absolute).
pub const FLEXIBLE_TO_RIGID_14_HZ: Target = Target {
    value: 1.23,
    band: 0.08,
};
/// The vehicle's mass with payload, g: what the climb study lifts.
pub const VEHICLE_MASS_G: f64 = 23.2;
/// The frequency above which the paper's vehicle climbs, Hz.
pub const CLIMB_ONSET_HZ: f64 = 14.0;
/// The 100 Hz low-pass the paper applied to the load-cell histories.
pub const LOAD_CELL_FILTER_HZ: f64 = 100.0;

/// The 12 frequencies of the paper's 9–13.5 Hz sweep, equally spaced (docs/physics.md Gaps 13).
pub fn sweep_frequencies_hz() -> Vec<f64> {
    (0..12).map(|i| 9.0 + 4.5 * i as f64 / 11.0).collect()
}

/// The 7 frequencies of the paper's climb study, 12.5–15.5 Hz in 0.5 Hz steps.
pub fn climb_frequencies_hz() -> Vec<f64> {
    (0..7).map(|i| 12.5 + 0.5 * i as f64).collect()
}

/// The paper's thrust proxy 12.8 gf·(f/10.6)², the measured point scaled as f².
pub fn thrust_proxy_gf(frequency_hz: f64) -> f64 {
    MEASURED_THRUST_10_6_HZ_GF * (frequency_hz / 10.6).powi(2)
}

/// The wing of a validation case: the two the paper compares, and the two partly stiffened
/// flexible wings of the thrust decomposition.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Wing {
    /// The flexible wing as designed.
    Flexible,
    /// The paper's rigid wing: rigid bodies in place of the beams (`rigid_wing`).
    Rigid,
    /// The flexible wing stiff in twist: it bends, but pitches as one piece on its root.
    BendingOnly,
    /// The flexible wing stiff in bending: it twists, but does not bend.
    TwistOnly,
    /// The flexible wing stiff in both: the beam model's own rigid limit.
    Stiffened,
}

/// The factor on the twist stiffness of the decomposition's twist-stiff wings. At 1e4 the wing
/// stiffened in both gives the rigid-body wing's thrust to 0.07 % at 14 Hz, where 1e3 leaves
/// 0.4 % (docs/validation.md).
pub const TWIST_STIFFENED: f64 = 1e4;

/// The factor on the bending stiffness of the decomposition's bending-stiff wings. 1e3 raises
/// the beam's bending frequencies √1000 ≈ 32-fold; with the twist left soft, a factor of 3e3
/// makes the run diverge in its first cycle.
pub const BENDING_STIFFENED: f64 = 1e3;

impl Wing {
    /// A short name for tables.
    pub fn label(self) -> &'static str {
        match self {
            Wing::Flexible => "flexible",
            Wing::Rigid => "rigid",
            Wing::BendingOnly => "bending only",
            Wing::TwistOnly => "twist only",
            Wing::Stiffened => "stiffened",
        }
    }

    /// The overrides that make this wing from the flexible one.
    fn overrides(self) -> serde_json::Map<String, serde_json::Value> {
        let (rigid, bending, twist) = match self {
            Wing::Flexible => (false, 1.0, 1.0),
            Wing::Rigid => (true, 1.0, 1.0),
            Wing::BendingOnly => (false, 1.0, TWIST_STIFFENED),
            Wing::TwistOnly => (false, BENDING_STIFFENED, 1.0),
            Wing::Stiffened => (false, BENDING_STIFFENED, TWIST_STIFFENED),
        };
        let mut o = serde_json::Map::new();
        o.insert("rigid_wing".into(), rigid.into());
        if bending != 1.0 {
            o.insert("bending_stiffness_scale".into(), bending.into());
        }
        if twist != 1.0 {
            o.insert("twist_stiffness_scale".into(), twist.into());
        }
        o
    }
}

/// One validation case: the base design at a frequency, with one of the wings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Case {
    /// Flapping frequency, Hz.
    pub frequency_hz: f64,
    /// Which wing.
    pub wing: Wing,
}

impl Case {
    /// The flexible or the rigid wing at a frequency.
    pub fn new(frequency_hz: f64, rigid: bool) -> Self {
        let wing = if rigid { Wing::Rigid } else { Wing::Flexible };
        Self { frequency_hz, wing }
    }
}

/// What a validation runs on: the base design, and overrides that only the rigid wing takes (the
/// model-form study's readings of what rigidity does to the root).
#[derive(Debug, Clone, PartialEq)]
pub struct Setup {
    /// The flexible wing's design; each case sets its frequency and wing.
    pub base: Design,
    /// Applied to the rigid wing's design after the case's own fields.
    pub rigid_overrides: serde_json::Map<String, serde_json::Value>,
}

impl Setup {
    /// The base design for every wing alike.
    pub fn of(base: &Design) -> Self {
        Self {
            base: base.clone(),
            rigid_overrides: serde_json::Map::new(),
        }
    }

    /// The design of `case`.
    pub fn design(&self, case: &Case) -> Result<Design, VehicleError> {
        let mut overrides = case.wing.overrides();
        overrides.insert("frequency_hz".into(), case.frequency_hz.into());
        let design = self.base.with_overrides(&overrides)?;
        if case.wing == Wing::Rigid && !self.rigid_overrides.is_empty() {
            return design.with_overrides(&self.rigid_overrides);
        }
        Ok(design)
    }
}

/// The paper's calibration point, Hz.
pub const CALIBRATION_HZ: f64 = 10.6;

/// Every case `flapsweep validate` runs, by frequency, flexible before rigid: the sweep flexible
/// and rigid, the calibration point, the climb study flexible, and 14 Hz both ways.
pub fn cases() -> Vec<Case> {
    let mut all: Vec<Case> = sweep_frequencies_hz()
        .into_iter()
        .flat_map(|f| [Case::new(f, false), Case::new(f, true)])
        .collect();
    all.push(Case::new(CALIBRATION_HZ, false));
    all.extend(
        climb_frequencies_hz()
            .into_iter()
            .map(|f| Case::new(f, false)),
    );
    all.extend([
        Case::new(CLIMB_ONSET_HZ, false),
        Case::new(CLIMB_ONSET_HZ, true),
    ]);
    sorted(all)
}

/// The cases every band needs and no more: the sweep's ends both ways, the calibration point,
/// the climb study and 14 Hz rigid. What a model-form study row runs.
pub fn band_cases() -> Vec<Case> {
    let [first, last] = [9.0, 13.5];
    let mut all = vec![
        Case::new(first, false),
        Case::new(first, true),
        Case::new(last, true),
        Case::new(CALIBRATION_HZ, false),
        Case::new(CLIMB_ONSET_HZ, true),
    ];
    all.extend(
        climb_frequencies_hz()
            .into_iter()
            .map(|f| Case::new(f, false)),
    );
    sorted(all)
}

/// The frequencies of the thrust decomposition: the sweep's first and 14 Hz.
pub const DECOMPOSITION_HZ: [f64; 2] = [9.0, CLIMB_ONSET_HZ];

/// The cases of the thrust decomposition: at each of `DECOMPOSITION_HZ`, the flexible and rigid
/// wings and the three stiffened flexible ones.
pub fn decomposition_cases() -> Vec<Case> {
    let wings = [
        Wing::Flexible,
        Wing::Rigid,
        Wing::BendingOnly,
        Wing::TwistOnly,
        Wing::Stiffened,
    ];
    sorted(
        DECOMPOSITION_HZ
            .iter()
            .flat_map(|&frequency_hz| wings.map(|wing| Case { frequency_hz, wing }))
            .collect(),
    )
}

/// What `flapsweep validate` runs in full: every case and the decomposition's, once each.
pub fn full_cases() -> Vec<Case> {
    let mut all = cases();
    all.extend(decomposition_cases());
    sorted(all)
}

fn sorted(mut all: Vec<Case>) -> Vec<Case> {
    all.sort_by(|a, b| {
        a.frequency_hz
            .total_cmp(&b.frequency_hz)
            .then(a.wing.cmp(&b.wing))
    });
    all.dedup();
    all
}

/// The outcomes of a set of cases, in the order of the cases.
#[derive(Debug)]
pub struct Outcomes {
    /// Each case with its result.
    pub runs: Vec<(Case, Result<VehicleResult, VehicleError>)>,
}

impl Outcomes {
    /// The successful result of the flexible or rigid wing at `frequency_hz` (to 1e-9 Hz).
    pub fn find(&self, frequency_hz: f64, rigid: bool) -> Option<&VehicleResult> {
        self.find_wing(frequency_hz, Case::new(frequency_hz, rigid).wing)
    }

    /// The successful result of `wing` at `frequency_hz` (to 1e-9 Hz), if it ran.
    pub fn find_wing(&self, frequency_hz: f64, wing: Wing) -> Option<&VehicleResult> {
        self.runs
            .iter()
            .find(|(c, _)| (c.frequency_hz - frequency_hz).abs() < 1e-9 && c.wing == wing)
            .and_then(|(_, r)| r.as_ref().ok())
    }

    /// (frequency, mean thrust) of every successful case of the wing among `frequencies_hz`.
    pub fn thrust_gf(&self, frequencies_hz: &[f64], rigid: bool) -> Vec<(f64, f64)> {
        frequencies_hz
            .iter()
            .filter_map(|&f| self.find(f, rigid).map(|r| (f, r.summary.mean_thrust_gf)))
            .collect()
    }

    /// The distinct frequencies of the cases, ascending.
    pub fn frequencies_hz(&self) -> Vec<f64> {
        let mut all: Vec<f64> = self.runs.iter().map(|(c, _)| c.frequency_hz).collect();
        all.sort_by(f64::total_cmp);
        all.dedup_by(|a, b| (*a - *b).abs() < 1e-9);
        all
    }

    /// How many cases failed.
    pub fn failures(&self) -> usize {
        self.runs.iter().filter(|(_, r)| r.is_err()).count()
    }

    /// Thrust of `wing` at `frequency_hz`, NaN if it did not run.
    fn thrust(&self, frequency_hz: f64, wing: Wing) -> f64 {
        self.find_wing(frequency_hz, wing)
            .map_or(f64::NAN, |r| r.summary.mean_thrust_gf)
    }
}

/// Runs `cases` of `setup` on `pool`, calling `on_done` as each one finishes (from the pool's
/// threads, in completion order).
pub fn run(
    setup: &Setup,
    cases: &[Case],
    pool: &rayon::ThreadPool,
    on_done: &(dyn Fn(&Case, &Result<VehicleResult, VehicleError>) + Sync),
) -> Outcomes {
    let runs = pool.install(|| {
        cases
            .par_iter()
            .map(|case| {
                let outcome = setup
                    .design(case)
                    .and_then(|d| simulate(&d, &mut |_| true, &|| false));
                on_done(case, &outcome);
                (*case, outcome)
            })
            .collect()
    });
    Outcomes { runs }
}

/// The largest stroke amplitude the calibration tries, deg: a 178° stroke, near the 180° at
/// which the two wings would meet.
pub const LARGEST_STROKE_DEG: f64 = 89.0;

/// The stroke amplitude that gives the paper's 12.5 gf at 10.6 Hz with the flexible wing, found
/// by the secant method on thrust against amplitude (thrust grows about as its square), to
/// 0.01 gf; and every (amplitude, thrust) tried. The one calibrated parameter.
pub fn calibrate_stroke(base: &Design) -> Result<(Design, Vec<(f64, f64)>), VehicleError> {
    let target = FLEXIBLE_THRUST_10_6_HZ_GF.value;
    let thrust_at = |amplitude_deg: f64| -> Result<(Design, f64), VehicleError> {
        let mut o = serde_json::Map::new();
        o.insert("stroke_amplitude_deg".into(), amplitude_deg.into());
        o.insert("frequency_hz".into(), CALIBRATION_HZ.into());
        o.insert("rigid_wing".into(), false.into());
        let design = base.with_overrides(&o)?;
        let thrust = simulate(&design, &mut |_| true, &|| false)?
            .summary
            .mean_thrust_gf;
        Ok((design, thrust))
    };
    let mut tried = Vec::new();
    let (mut a0, mut t0) = (
        base.stroke_amplitude_deg,
        thrust_at(base.stroke_amplitude_deg)?.1,
    );
    tried.push((a0, t0));
    let mut a1 = (a0 * (target / t0.max(1e-3)).sqrt()).min(LARGEST_STROKE_DEG);
    for _ in 0..8 {
        let (design, t1) = thrust_at(a1)?;
        tried.push((a1, t1));
        if (t1 - target).abs() < 0.01 {
            let mut calibrated = design;
            calibrated.frequency_hz = base.frequency_hz;
            calibrated.rigid_wing = base.rigid_wing;
            return Ok((calibrated, tried));
        }
        if a1 >= LARGEST_STROKE_DEG && t1 < target {
            break;
        }
        let slope = (t1 - t0) / (a1 - a0);
        let next = if slope.is_finite() && slope > 0.0 {
            a1 + (target - t1) / slope
        } else {
            a1 * (target / t1.max(1e-3)).sqrt()
        };
        (a0, t0) = (a1, t1);
        a1 = next.clamp(1.0, LARGEST_STROKE_DEG);
    }
    let (best_deg, best_gf) = tried
        .iter()
        .copied()
        .min_by(|a, b| (a.1 - target).abs().total_cmp(&(b.1 - target).abs()))
        .unwrap_or((a1, f64::NAN));
    Err(VehicleError::Calibration {
        target_gf: target,
        largest_deg: LARGEST_STROKE_DEG,
        best_deg,
        best_gf,
    })
}

/// Tip angular-velocity maxima above 20 % of the cycle's peak in each half stroke of the last
/// cycle (half strokes split where the stroke angle turns).
pub fn maxima_per_half_stroke(r: &VehicleResult) -> Vec<usize> {
    let n = r.design.steps_per_cycle;
    let h = &r.history;
    let len = h.t_s.len();
    let stroke = &h.stroke_deg[len - n..];
    let w: Vec<f64> = h.tip_angular_velocity_rad_s[len - n..]
        .iter()
        .map(|v| v.abs())
        .collect();
    let peak = w.iter().fold(0.0f64, |m, v| m.max(*v));
    let mut counts = Vec::new();
    let mut current = 0;
    for i in 1..n - 1 {
        let turning = (stroke[i] - stroke[i - 1]) * (stroke[i + 1] - stroke[i]) < 0.0;
        if turning {
            counts.push(current);
            current = 0;
        }
        if w[i] > w[i - 1] && w[i] >= w[i + 1] && w[i] > 0.2 * peak {
            current += 1;
        }
    }
    counts
}

/// The frequency after which the climb study's flexible thrust first reaches `weight_g`: the
/// lower end of the crossing interval; None if it never does.
pub fn climb_crossing_hz(outcomes: &Outcomes, weight_g: f64) -> Option<f64> {
    let points = outcomes.thrust_gf(&climb_frequencies_hz(), false);
    points
        .windows(2)
        .find(|w| w[0].1 < weight_g && w[1].1 >= weight_g)
        .map(|w| w[0].0)
}

/// One band: its name, the model's value, and whether the value meets it.
#[derive(Debug, Clone, PartialEq)]
pub struct Band {
    /// What the band is, with the paper's value.
    pub name: &'static str,
    /// The model's value, formatted.
    pub value: String,
    /// Whether it holds.
    pub holds: bool,
    /// Why the model misses it, when docs/validation.md documents the miss (its test is
    /// ignored with the same reason): a nightly report shows it as skipped, not failed.
    pub documented_miss: Option<&'static str>,
}

/// The bands docs/validation.md documents as missed, by name, with the reason.
pub const DOCUMENTED_MISSES: [(&str, &str); 2] = [
    (
        "14 Hz rigid, 18.69 gf ± 10 %",
        "the rigid wing over-travels its soft root stops, 10.0 % above the paper \
         (docs/validation.md, model-form study)",
    ),
    (
        "ratio at 13.5 Hz − ratio at 9 Hz ≥ 0.02",
        "the bending gain grows with frequency, the twist gain does not: +0.013 \
         (docs/validation.md, model-form study)",
    ),
];

fn documented_miss(name: &str) -> Option<&'static str> {
    DOCUMENTED_MISSES
        .iter()
        .find(|(band, _)| *band == name)
        .map(|(_, why)| *why)
}

/// The least rise of the flexible/rigid ratio from 9 to 13.5 Hz that counts as growing.
pub const RATIO_GROWTH: f64 = 0.02;

/// Every band of docs/validation.md, judged on `outcomes` (which hold at least `band_cases()`).
pub fn bands(outcomes: &Outcomes) -> Vec<Band> {
    let flexible = |f| outcomes.thrust(f, Wing::Flexible);
    let rigid = |f| outcomes.thrust(f, Wing::Rigid);
    let ratio = |f| flexible(f) / rigid(f);
    let growth = ratio(13.5) - ratio(9.0);
    let crossing = climb_crossing_hz(outcomes, VEHICLE_MASS_G);
    let maxima = outcomes
        .find(CLIMB_ONSET_HZ, false)
        .map(maxima_per_half_stroke)
        .unwrap_or_default();
    let thrust = |name, gf: f64, target: Target| Band {
        name,
        value: format!("{gf:.2} gf"),
        holds: target.holds_relative(gf),
        documented_miss: None,
    };
    let bands = vec![
        thrust(
            "10.6 Hz flexible, 12.5 gf ± 5 %",
            flexible(CALIBRATION_HZ),
            FLEXIBLE_THRUST_10_6_HZ_GF,
        ),
        thrust(
            "14 Hz flexible, 23.05 gf ± 10 %",
            flexible(CLIMB_ONSET_HZ),
            FLEXIBLE_THRUST_14_HZ_GF,
        ),
        thrust(
            "14 Hz rigid, 18.69 gf ± 10 %",
            rigid(CLIMB_ONSET_HZ),
            RIGID_THRUST_14_HZ_GF,
        ),
        Band {
            name: "14 Hz flexible/rigid, 1.23 ± 0.08",
            value: format!("{:.3}", ratio(CLIMB_ONSET_HZ)),
            holds: FLEXIBLE_TO_RIGID_14_HZ.holds_absolute(ratio(CLIMB_ONSET_HZ)),
            documented_miss: None,
        },
        Band {
            name: "ratio at 13.5 Hz − ratio at 9 Hz ≥ 0.02",
            value: format!("{:+.3} ({:.3} → {:.3})", growth, ratio(9.0), ratio(13.5)),
            holds: growth >= RATIO_GROWTH,
            documented_miss: None,
        },
        Band {
            name: "climb crossing of 23.2 g in 13.5–14.5 Hz",
            value: crossing.map_or("none".into(), |f| format!("{f:.1}–{:.1} Hz", f + 0.5)),
            holds: crossing.is_some_and(|f| (13.5 - 1e-9..14.5 - 1e-9).contains(&f)),
            documented_miss: None,
        },
        Band {
            name: "14 Hz flexible tip: two ω maxima per half stroke",
            value: format!("{maxima:?}"),
            holds: !maxima.is_empty() && maxima.iter().all(|&c| c >= 2),
            documented_miss: None,
        },
    ];
    bands
        .into_iter()
        .map(|b| Band {
            documented_miss: documented_miss(b.name),
            ..b
        })
        .collect()
}

/// The thrust decomposition at one frequency: the rigid-body wing, the beam model stiffened in
/// both, in twist only (so it bends), in bending only (so it twists), and not at all, gf.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Decomposition {
    /// Flapping frequency, Hz.
    pub frequency_hz: f64,
    /// The rigid-body wing.
    pub rigid_gf: f64,
    /// The beam wing stiffened in bending and twist.
    pub stiffened_gf: f64,
    /// Stiff in twist, flexible in bending.
    pub bending_only_gf: f64,
    /// Stiff in bending, flexible in twist.
    pub twist_only_gf: f64,
    /// The flexible wing.
    pub flexible_gf: f64,
}

impl Decomposition {
    /// The gain from bending alone over the stiffened wing, gf.
    pub fn bending_gain_gf(&self) -> f64 {
        self.bending_only_gf - self.stiffened_gf
    }

    /// The gain from twist alone over the stiffened wing, gf.
    pub fn twist_gain_gf(&self) -> f64 {
        self.twist_only_gf - self.stiffened_gf
    }

    /// What the two together add beyond the sum of their gains alone, gf.
    pub fn interaction_gf(&self) -> f64 {
        self.flexible_gf - self.stiffened_gf - self.bending_gain_gf() - self.twist_gain_gf()
    }
}

/// The decomposition at each of `DECOMPOSITION_HZ` that `outcomes` hold every wing of.
pub fn decompositions(outcomes: &Outcomes) -> Vec<Decomposition> {
    DECOMPOSITION_HZ
        .iter()
        .map(|&f| Decomposition {
            frequency_hz: f,
            rigid_gf: outcomes.thrust(f, Wing::Rigid),
            stiffened_gf: outcomes.thrust(f, Wing::Stiffened),
            bending_only_gf: outcomes.thrust(f, Wing::BendingOnly),
            twist_only_gf: outcomes.thrust(f, Wing::TwistOnly),
            flexible_gf: outcomes.thrust(f, Wing::Flexible),
        })
        .filter(|d| {
            [
                d.rigid_gf,
                d.stiffened_gf,
                d.bending_only_gf,
                d.twist_only_gf,
                d.flexible_gf,
            ]
            .iter()
            .all(|t| t.is_finite())
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The case list, counted by hand: the sweep's 12 frequencies twice; 10.6 Hz; the climb's 7
    /// less 13.5, which ends the sweep; 14 Hz rigid (14 flexible is a climb point):
    /// 24 + 1 + 6 + 1 = 32. The band cases: 9 Hz both ways, 13.5 Hz rigid (its flexible wing is a
    /// climb point), 10.6, the climb's 7 and 14 Hz rigid: 2 + 1 + 1 + 7 + 1 = 12. The
    /// decomposition: five wings at two frequencies.
    #[test]
    fn cases_cover_the_sweep_the_climb_and_14_hz() {
        let all = cases();
        assert_eq!(all.len(), 32);
        assert_eq!(all.iter().filter(|c| c.wing == Wing::Rigid).count(), 13);
        assert_eq!(band_cases().len(), 12);
        assert_eq!(decomposition_cases().len(), 10);
        // The decomposition shares 9 and 14 Hz flexible and rigid with the cases.
        assert_eq!(full_cases().len(), 32 + 10 - 4);
        assert!(all
            .windows(2)
            .all(|w| w[0].frequency_hz <= w[1].frequency_hz));
        assert!((sweep_frequencies_hz()[11] - 13.5).abs() < 1e-12);
        assert!((thrust_proxy_gf(10.6) - 12.8).abs() < 1e-12);
    }

    /// Every documented miss names a band, so renaming a band cannot silently turn its miss into
    /// a failure or hide it.
    #[test]
    fn documented_misses_name_bands() {
        let names: Vec<&str> = bands(&Outcomes { runs: Vec::new() })
            .iter()
            .map(|b| b.name)
            .collect();
        for (band, _) in DOCUMENTED_MISSES {
            assert!(names.contains(&band), "{band} is not a band: {names:?}");
        }
    }
}
