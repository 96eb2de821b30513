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

/// One validation case: the base design at a frequency, flexible or rigid.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Case {
    /// Flapping frequency, Hz.
    pub frequency_hz: f64,
    /// The rigid wing instead of the flexible one.
    pub rigid: bool,
}

impl Case {
    /// The base design with this case's frequency and wing.
    pub fn design(&self, base: &Design) -> Result<Design, VehicleError> {
        let mut overrides = serde_json::Map::new();
        overrides.insert("frequency_hz".into(), self.frequency_hz.into());
        overrides.insert("rigid_wing".into(), self.rigid.into());
        base.with_overrides(&overrides)
    }
}

/// Every case `flapsweep validate` runs, by frequency, flexible before rigid: the sweep flexible
/// and rigid, the climb study flexible, and 14 Hz both ways.
pub fn cases() -> Vec<Case> {
    let case = |frequency_hz, rigid| Case {
        frequency_hz,
        rigid,
    };
    let mut all: Vec<Case> = sweep_frequencies_hz()
        .into_iter()
        .flat_map(|f| [case(f, false), case(f, true)])
        .collect();
    all.extend(climb_frequencies_hz().into_iter().map(|f| case(f, false)));
    all.extend([case(CLIMB_ONSET_HZ, false), case(CLIMB_ONSET_HZ, true)]);
    all.sort_by(|a, b| {
        a.frequency_hz
            .total_cmp(&b.frequency_hz)
            .then(a.rigid.cmp(&b.rigid))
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
    /// The successful result of the case at `frequency_hz` (to 1e-9 Hz) and wing, if it ran.
    pub fn find(&self, frequency_hz: f64, rigid: bool) -> Option<&VehicleResult> {
        self.runs
            .iter()
            .find(|(c, _)| (c.frequency_hz - frequency_hz).abs() < 1e-9 && c.rigid == rigid)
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
}

/// Runs `cases` of the `base` design on `pool`, calling `on_done` as each one finishes (from the
/// pool's threads, in completion order).
pub fn run(
    base: &Design,
    cases: &[Case],
    pool: &rayon::ThreadPool,
    on_done: &(dyn Fn(&Case, &Result<VehicleResult, VehicleError>) + Sync),
) -> Outcomes {
    let runs = pool.install(|| {
        cases
            .par_iter()
            .map(|case| {
                let outcome = case
                    .design(base)
                    .and_then(|d| simulate(&d, &mut |_| true, &|| false));
                on_done(case, &outcome);
                (*case, outcome)
            })
            .collect()
    });
    Outcomes { runs }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The case list, counted by hand: the sweep's 12 frequencies twice; the climb's 7 less 13.5,
    /// which ends the sweep; 14 Hz rigid (14 flexible is a climb point): 24 + 6 + 1 = 31.
    #[test]
    fn cases_cover_the_sweep_the_climb_and_14_hz() {
        let all = cases();
        assert_eq!(all.len(), 31);
        assert_eq!(all.iter().filter(|c| c.rigid).count(), 13);
        assert!(all
            .windows(2)
            .all(|w| w[0].frequency_hz <= w[1].frequency_hz));
        assert!((sweep_frequencies_hz()[11] - 13.5).abs() < 1e-12);
        assert!((thrust_proxy_gf(10.6) - 12.8).abs() < 1e-12);
    }
}
