//! Process metrics in the Prometheus text format (version 0.0.4): the solve-time histogram and
//! solve counters kept in memory here; the queue gauges, the live worker pools and the results'
//! rate read from the store at scrape time. A handful of series do not justify a metrics crate.

use std::fmt::Write;
use std::sync::Mutex;

use crate::store::{Totals, WorkerRecord, LIVE_WITHIN_S};

/// The worker pools across machines and how fast they store results, read from the store at
/// scrape time.
#[derive(Debug, Clone, Default)]
pub struct Fleet {
    /// The pools that renewed their registration within `LIVE_WITHIN_S`.
    pub live: Vec<WorkerRecord>,
    /// Results stored in the last minute.
    pub results_last_minute: i64,
}

/// A label value as the text format wants it: backslash, quote and line feed escaped.
fn label(value: &str) -> String {
    value
        .replace('\\', "\\\\")
        .replace('"', "\\\"")
        .replace('\n', "\\n")
}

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

    /// The exposition text with the store's totals and its worker pools.
    pub fn render(&self, totals: &Totals, workers: usize, fleet: &Fleet) -> String {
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
            "# HELP flapsweep_live_workers Worker pools (in servers and worker processes) that \
             renewed their registration within {LIVE_WITHIN_S} s.\n\
             # TYPE flapsweep_live_workers gauge\nflapsweep_live_workers {}\n\
             # HELP flapsweep_worker_heartbeat_age_seconds Seconds since a live pool's last renewal.\n\
             # TYPE flapsweep_worker_heartbeat_age_seconds gauge",
            fleet.live.len()
        );
        for w in &fleet.live {
            let _ = writeln!(
                out,
                "flapsweep_worker_heartbeat_age_seconds{{worker=\"{}\",solver_version=\"{}\",\
                 concurrency=\"{}\"}} {:.3}",
                label(&w.owner),
                label(&w.solver_version),
                w.concurrency,
                w.heartbeat_age_s
            );
        }
        let _ = writeln!(
            out,
            "# HELP flapsweep_points_per_second Results stored per second over the last minute, \
             by every worker.\n# TYPE flapsweep_points_per_second gauge\n\
             flapsweep_points_per_second {:.4}",
            fleet.results_last_minute as f64 / 60.0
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
        let text = m.render(&Totals::default(), 1, &Fleet::default());
        assert!(text.contains("flapsweep_solve_seconds_bucket{le=\"0.1\"} 1\n"));
        assert!(text.contains("flapsweep_solve_seconds_bucket{le=\"0.25\"} 1\n"));
        assert!(text.contains("flapsweep_solve_seconds_bucket{le=\"0.5\"} 2\n"));
        assert!(text.contains("flapsweep_solve_seconds_bucket{le=\"300\"} 2\n"));
        assert!(text.contains("flapsweep_solve_seconds_bucket{le=\"+Inf\"} 3\n"));
        assert!(text.contains("flapsweep_solve_seconds_count 3\n"));
    }

    /// Live pools are listed with their heartbeat age, a label value's quote escaped; 90
    /// results in the last minute are 1.5 points per second.
    #[test]
    fn the_fleet_is_listed() {
        let fleet = Fleet {
            live: vec![WorkerRecord {
                owner: "lab\"1-42-ff".into(),
                solver_version: "v".into(),
                concurrency: 2,
                heartbeat_age_s: 0.25,
            }],
            results_last_minute: 90,
        };
        let text = Metrics::default().render(&Totals::default(), 0, &fleet);
        assert!(text.contains("flapsweep_live_workers 1\n"), "{text}");
        assert!(text.contains(
            "flapsweep_worker_heartbeat_age_seconds{worker=\"lab\\\"1-42-ff\",solver_version=\"v\",concurrency=\"2\"} 0.250\n"
        ), "{text}");
        assert!(
            text.contains("flapsweep_points_per_second 1.5000\n"),
            "{text}"
        );
    }
}
