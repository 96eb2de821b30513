//! Process metrics in the Prometheus text format (version 0.0.4): the solve-time histogram and
//! solve counters kept in memory here, the queue gauges read from the store at scrape time. Five
//! series do not justify a metrics crate.

use std::fmt::Write;
use std::sync::Mutex;

use crate::store::Totals;

/// Upper bounds (s) of the solve-time histogram's buckets.
pub const SOLVE_BUCKETS_S: [f64; 10] = [0.1, 0.25, 0.5, 1.0, 2.5, 5.0, 10.0, 30.0, 60.0, 300.0];

#[derive(Debug, Default)]
struct Histogram {
    /// Observations per bucket: above the previous bound, at or below this one (cumulative
    /// counts are formed at render time).
    buckets: [u64; SOLVE_BUCKETS_S.len()],
    count: u64,
    sum_s: f64,
    succeeded: u64,
    failed: u64,
}

/// The metrics this process keeps: solve times and outcomes, shared by the workers and `/metrics`.
#[derive(Debug, Default)]
pub struct Metrics {
    solves: Mutex<Histogram>,
}

impl Metrics {
    /// Counts one finished solve of `seconds` wall time, succeeded (`ok`) or failed.
    pub fn observe_solve(&self, seconds: f64, ok: bool) {
        let mut h = match self.solves.lock() {
            Ok(g) => g,
            Err(p) => p.into_inner(),
        };
        if let Some(i) = SOLVE_BUCKETS_S.iter().position(|&b| seconds <= b) {
            h.buckets[i] += 1;
        }
        h.count += 1;
        h.sum_s += seconds;
        if ok {
            h.succeeded += 1;
        } else {
            h.failed += 1;
        }
    }

    /// The exposition text with the store's totals.
    pub fn render(&self, totals: &Totals, workers: usize) -> String {
        let h = match self.solves.lock() {
            Ok(g) => g,
            Err(p) => p.into_inner(),
        };
        let mut out = String::new();
        let p = &totals.points;
        let _ = writeln!(
            out,
            "# HELP flapsweep_queue_depth Points waiting for a worker.\n\
             # TYPE flapsweep_queue_depth gauge\nflapsweep_queue_depth {}",
            p.queued
        );
        let _ = writeln!(
            out,
            "# HELP flapsweep_points Points in the store by status.\n# TYPE flapsweep_points gauge"
        );
        for (status, n) in [
            ("queued", p.queued),
            ("running", p.running),
            ("done", p.done),
            ("failed", p.failed),
            ("cancelled", p.cancelled),
        ] {
            let _ = writeln!(out, "flapsweep_points{{status=\"{status}\"}} {n}");
        }
        let _ = writeln!(
            out,
            "# HELP flapsweep_results Stored results (the cache).\n# TYPE flapsweep_results gauge\n\
             flapsweep_results {}\n\
             # HELP flapsweep_workers Points this process solves at once.\n\
             # TYPE flapsweep_workers gauge\nflapsweep_workers {workers}",
            totals.results
        );
        let _ = writeln!(
            out,
            "# HELP flapsweep_solves_total Solves finished by this process.\n\
             # TYPE flapsweep_solves_total counter\n\
             flapsweep_solves_total{{outcome=\"ok\"}} {}\n\
             flapsweep_solves_total{{outcome=\"failed\"}} {}",
            h.succeeded, h.failed
        );
        let _ = writeln!(
            out,
            "# HELP flapsweep_solve_seconds Wall time of one design point.\n\
             # TYPE flapsweep_solve_seconds histogram"
        );
        let mut cumulative = 0;
        for (bound, n) in SOLVE_BUCKETS_S.iter().zip(h.buckets) {
            cumulative += n;
            let _ = writeln!(
                out,
                "flapsweep_solve_seconds_bucket{{le=\"{bound}\"}} {cumulative}"
            );
        }
        let _ = writeln!(
            out,
            "flapsweep_solve_seconds_bucket{{le=\"+Inf\"}} {}\n\
             flapsweep_solve_seconds_sum {}\nflapsweep_solve_seconds_count {}",
            h.count, h.sum_s, h.count
        );
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Buckets are cumulative and +Inf equals the count: 0.05 s and 0.3 s fall in le=0.1 and
    /// le=0.5, 400 s only in +Inf.
    #[test]
    fn histogram_is_cumulative() {
        let m = Metrics::default();
        for s in [0.05, 0.3, 400.0] {
            m.observe_solve(s, true);
        }
        let text = m.render(&Totals::default(), 1);
        assert!(text.contains("flapsweep_solve_seconds_bucket{le=\"0.1\"} 1\n"));
        assert!(text.contains("flapsweep_solve_seconds_bucket{le=\"0.25\"} 1\n"));
        assert!(text.contains("flapsweep_solve_seconds_bucket{le=\"0.5\"} 2\n"));
        assert!(text.contains("flapsweep_solve_seconds_bucket{le=\"300\"} 2\n"));
        assert!(text.contains("flapsweep_solve_seconds_bucket{le=\"+Inf\"} 3\n"));
        assert!(text.contains("flapsweep_solve_seconds_count 3\n"));
    }
}
