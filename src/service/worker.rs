//! The worker pool: claims queued points from the store under leases, solves them on a dedicated
//! rayon pool (never on tokio's threads), renews the leases while they run and while their
//! results are written, and stores results (with the worker that solved them) or errors. A lost
//! lease (the sweep was cancelled or deleted, or the point was reaped) cancels the running solve
//! at its next time step; shutdown stops claiming, lets running points finish up to a deadline,
//! then cancels and releases the rest. The same pool runs inside `flapsweep serve` and alone in
//! `flapsweep worker`.
//!
//! Lease, heartbeat and retries are chosen together. The heartbeat renews a lease every third of
//! it, at most a second apart; the reaper runs every half lease; so a point of a worker that died
//! is claimed again within about 1.5 leases (9 s at the default 6 s). A write that fails is
//! retried while heartbeats keep renewing the lease, so a live worker keeps its points through a
//! store's hiccup; when the renewals fail too, it gives up before the lease can have run out.

use std::collections::HashSet;
use std::panic::AssertUnwindSafe;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use tokio::sync::{oneshot, watch, Notify, Semaphore};
use tokio::task::JoinSet;
use tracing::{info, info_span, warn, Instrument};

use crate::service::metrics::Metrics;
use crate::service::refine;
use crate::service::warm::{start_of, Start};
use crate::store::{Claimed, ResultRecord, Store};
use crate::sweep::solver_version;
use crate::vehicle::design::Design;
use crate::vehicle::simulate::{simulate_from, History};
use crate::vehicle::VehicleError;

/// What the pool runs on a design point. The service uses [`FsiSolver`]; benchmarks of the
/// service's own overhead use an evaluator that costs nothing.
pub trait Evaluator: Send + Sync + 'static {
    /// Solves one design from `start`, polling `cancel` between time steps.
    fn evaluate(
        &self,
        design: &Design,
        start: &Start,
        cancel: &AtomicBool,
    ) -> Result<ResultRecord, VehicleError>;
}

/// The flexible FSI solver of `vehicle::simulate`, storing the last cycle's histories.
#[derive(Debug, Clone, Copy, Default)]
pub struct FsiSolver {
    /// Keep the last cycle's histories (`t_s`, `stroke_deg`, `thrust_gf`, moments) in
    /// `ResultRecord::history_json`.
    pub store_histories: bool,
}

impl Evaluator for FsiSolver {
    fn evaluate(
        &self,
        design: &Design,
        start: &Start,
        cancel: &AtomicBool,
    ) -> Result<ResultRecord, VehicleError> {
        let started = Instant::now();
        let from = start.from.as_ref();
        let r = simulate_from(design, from.map(|(_, state)| state), &mut |_| true, &|| {
            cancel.load(Ordering::Relaxed)
        })?;
        let warm_start_from = from
            .filter(|_| r.diagnostics.warm_started)
            .map(|(hash, _)| hash.clone());
        // Only a periodic end is a state worth starting a neighbour from.
        let end_state =
            (start.warm_start && r.diagnostics.periodic).then(|| r.end_state.to_bytes());
        let s = &r.summary;
        let history_json = self
            .store_histories
            .then(|| stored_history(&r.history, design.steps_per_cycle).to_string());
        Ok(ResultRecord {
            solver_version: solver_version(),
            mean_thrust_gf: s.mean_thrust_gf,
            mean_roll_nmm: s.mean_moment_nmm.roll,
            mean_pitch_nmm: s.mean_moment_nmm.pitch,
            mean_yaw_nmm: s.mean_moment_nmm.yaw,
            peak_roll_nmm: s.peak_moment_nmm.roll,
            peak_pitch_nmm: s.peak_moment_nmm.pitch,
            peak_yaw_nmm: s.peak_moment_nmm.yaw,
            power_mw: s.power_mw,
            tip_displacement_mm: s.tip_displacement_mm,
            pitch_amplitude_deg: s.pitch_amplitude_deg,
            mid_stroke_aoa_deg: s.mid_stroke_aoa_deg,
            mid_stroke_geometric_aoa_deg: Some(s.mid_stroke_geometric_aoa_deg),
            tip_bending_velocity_m_s: Some(s.tip_bending_velocity_m_s),
            wing_mass_g: s.wing_mass_g,
            vehicle_mass_g: s.vehicle_mass_g,
            cycles: r.diagnostics.cycles as i64,
            steps: r.diagnostics.steps as i64,
            newton_iterations: r.diagnostics.newton_iterations as i64,
            periodic: r.diagnostics.periodic,
            solve_s: started.elapsed().as_secs_f64(),
            warnings: r.diagnostics.warnings.join("; "),
            // The pool that stores it names itself.
            worker: None,
            warm_start_from,
            history_json,
            end_state,
        })
    }
}

/// The most samples a stored history keeps per channel, however long the run: the seed's cycle
/// in full (400 steps), a longer cycle thinned evenly.
pub const HISTORY_SAMPLES: usize = 400;

/// The channels a stored history keeps, by name (`GET /api/points/{hash}`).
pub fn history_channels(history: &History) -> [(&'static str, &[f64]); 9] {
    [
        ("t_s", &history.t_s),
        ("stroke_deg", &history.stroke_deg),
        ("thrust_gf", &history.thrust_gf),
        ("roll_nmm", &history.roll_nmm),
        ("pitch_nmm", &history.pitch_nmm),
        ("yaw_nmm", &history.yaw_nmm),
        ("tip_displacement_mm", &history.tip_displacement_mm),
        ("pitch_75_deg", &history.pitch_75_deg),
        (
            "tip_angular_velocity_rad_s",
            &history.tip_angular_velocity_rad_s,
        ),
    ]
}

/// The last cycle of `history` (`steps_per_cycle` steps), at most [`HISTORY_SAMPLES`] samples
/// per channel, evenly spaced and ending at the last step.
pub fn stored_history(history: &History, steps_per_cycle: usize) -> serde_json::Value {
    let n = history.t_s.len();
    let from = n.saturating_sub(steps_per_cycle);
    let stride = (n - from).div_ceil(HISTORY_SAMPLES).max(1);
    // Counted back from the last step, so the cycle's end is always kept.
    let mut picks: Vec<usize> = (from..n).rev().step_by(stride).collect();
    picks.reverse();
    let map = history_channels(history)
        .into_iter()
        .map(|(name, values)| {
            let kept: Vec<f64> = picks
                .iter()
                .filter_map(|&i| values.get(i).copied())
                .collect();
            (name.to_string(), serde_json::Value::from(kept))
        })
        .collect();
    serde_json::Value::Object(map)
}

/// How the pool claims and runs points.
#[derive(Debug, Clone)]
pub struct WorkerSettings {
    /// Points solved at once (the rayon pool's size).
    pub workers: usize,
    /// Lease length; heartbeats renew it every third of it, at least once a second.
    pub lease_s: f64,
    /// Attempts before a point whose worker keeps dying is failed.
    pub max_attempts: i64,
    /// How often the queue is polled when nobody wakes the pool.
    pub poll_s: f64,
    /// This process's lease owner name.
    pub owner: String,
}

/// The most points one pool solves at once: each is a thread with its own solver state, and a
/// pool far wider than any machine's cores would only exhaust memory.
pub const MAX_CONCURRENCY: usize = 1024;

/// The default lease, s: short enough that a dead worker's point runs again within about 10 s,
/// long enough that a second of heartbeats missed on a loaded machine loses nothing.
pub const DEFAULT_LEASE_S: f64 = 6.0;

/// This process's lease owner name, which its results record as their worker: the host, the
/// process id and the start time in hexadecimal milliseconds, unique across restarts.
pub fn owner_name() -> String {
    format!(
        "{}-{}-{:x}",
        std::env::var("HOSTNAME").unwrap_or_else(|_| "host".into()),
        std::process::id(),
        (crate::store::now_s() * 1e3) as u64
    )
}

/// A running pool; [`WorkerPool::shutdown`] stops it.
pub struct WorkerPool {
    stop_claiming: watch::Sender<bool>,
    hard_stop: watch::Sender<bool>,
    task: tokio::task::JoinHandle<()>,
    store: Store,
    owner: String,
    activity: Arc<Activity>,
    registration: tokio::task::JoinHandle<()>,
}

/// How many points the pool holds, and since when it holds none (`--exit-when-idle`).
#[derive(Debug)]
struct Activity {
    running: AtomicUsize,
    idle_since: Mutex<Instant>,
}

impl Activity {
    fn begin(&self) {
        self.running.fetch_add(1, Ordering::SeqCst);
    }

    fn end(&self) {
        if self.running.fetch_sub(1, Ordering::SeqCst) == 1 {
            *self.idle_since.lock().unwrap_or_else(|p| p.into_inner()) = Instant::now();
        }
    }
}

struct Context {
    store: Store,
    evaluator: Arc<dyn Evaluator>,
    pool: rayon::ThreadPool,
    settings: WorkerSettings,
    metrics: Arc<Metrics>,
    hard_stop: watch::Receiver<bool>,
    activity: Arc<Activity>,
    /// Sweeps known not to refine. A sweep never starts refining after it stopped, so a point
    /// of these needs no refinement check: one query per sweep and process, not per point.
    settled: Mutex<HashSet<i64>>,
}

/// How many settled sweeps a pool remembers before it starts afresh (ids: a few hundred kB).
const SETTLED_CAPACITY: usize = 100_000;

impl Context {
    fn settled(&self, sweep_id: i64) -> bool {
        self.settled
            .lock()
            .unwrap_or_else(|p| p.into_inner())
            .contains(&sweep_id)
    }

    fn settle(&self, sweep_id: i64) {
        let mut settled = self.settled.lock().unwrap_or_else(|p| p.into_inner());
        if settled.len() >= SETTLED_CAPACITY {
            settled.clear();
        }
        settled.insert(sweep_id);
    }
}

impl WorkerPool {
    /// Starts claiming. `wake` is notified when new points are queued.
    pub fn start(
        store: Store,
        evaluator: Arc<dyn Evaluator>,
        settings: WorkerSettings,
        wake: Arc<Notify>,
        metrics: Arc<Metrics>,
    ) -> Result<Self, rayon::ThreadPoolBuildError> {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(settings.workers.max(1))
            .thread_name(|i| format!("solver-{i}"))
            .build()?;
        let (stop_claiming, stop_rx) = watch::channel(false);
        let (hard_stop, hard_rx) = watch::channel(false);
        let owner = settings.owner.clone();
        let activity = Arc::new(Activity {
            running: AtomicUsize::new(0),
            idle_since: Mutex::new(Instant::now()),
        });
        let ctx = Arc::new(Context {
            store: store.clone(),
            evaluator,
            pool,
            settings,
            metrics,
            hard_stop: hard_rx,
            activity: activity.clone(),
            settled: Mutex::new(HashSet::new()),
        });
        let registration = tokio::spawn(keep_registered(
            store.clone(),
            owner.clone(),
            ctx.settings.workers.max(1),
            heartbeat_period(ctx.settings.lease_s),
        ));
        let task = tokio::spawn(claim_loop(ctx, wake, stop_rx));
        Ok(Self {
            stop_claiming,
            hard_stop,
            task,
            store,
            owner,
            activity,
            registration,
        })
    }

    /// How long the pool has held no point; None while it holds one.
    pub fn idle_for(&self) -> Option<Duration> {
        if self.activity.running.load(Ordering::SeqCst) > 0 {
            return None;
        }
        let since = *self
            .activity
            .idle_since
            .lock()
            .unwrap_or_else(|p| p.into_inner());
        Some(since.elapsed())
    }

    /// Stops claiming, waits up to `grace` for running points, then cancels what still runs and
    /// gives its points back to the queue.
    pub async fn shutdown(self, grace: Duration) {
        let _ = self.stop_claiming.send(true);
        let mut task = self.task;
        if tokio::time::timeout(grace, &mut task).await.is_err() {
            info!("shutdown deadline reached: cancelling running points");
            let _ = self.hard_stop.send(true);
            let _ = task.await;
        }
        match self.store.release(&self.owner).await {
            Ok(0) => {}
            Ok(n) => info!(points = n, "released unfinished points to the queue"),
            Err(e) => warn!(error = %e, "releasing points at shutdown"),
        }
        self.registration.abort();
        if let Err(e) = self.store.deregister_worker(&self.owner).await {
            warn!(error = %e, "removing this pool from the registry");
        }
    }
}

/// Renews this pool's row in the worker registry every heartbeat until aborted.
async fn keep_registered(store: Store, owner: String, concurrency: usize, every: Duration) {
    let version = solver_version();
    loop {
        if let Err(e) = store.register_worker(&owner, &version, concurrency).await {
            warn!(error = %e, "renewing this pool's registration");
        }
        tokio::time::sleep(every).await;
    }
}

async fn claim_loop(ctx: Arc<Context>, wake: Arc<Notify>, mut stop: watch::Receiver<bool>) {
    let workers = ctx.settings.workers.max(1);
    let permits = Arc::new(Semaphore::new(workers));
    let mut running = JoinSet::new();
    let reap_every = Duration::from_secs_f64((ctx.settings.lease_s / 2.0).max(0.05));
    let mut last_reap: Option<Instant> = None;
    let poll = Duration::from_secs_f64(ctx.settings.poll_s.max(0.01));
    let version = solver_version();
    match ctx.store.queued_for_other_versions(&version).await {
        Ok(0) => {}
        Ok(n) => warn!(
            points = n,
            solver_version = %version,
            "queued points were submitted under another solver version; servers of that version \
             compute them (resubmit their sweeps to compute them with this one)"
        ),
        Err(e) => warn!(error = %e, "counting queued points of other versions"),
    }
    loop {
        if *stop.borrow() {
            break;
        }
        if last_reap.is_none_or(|t| t.elapsed() >= reap_every) {
            match ctx.store.reap(ctx.settings.max_attempts).await {
                Ok(0) => {}
                Ok(n) => info!(points = n, "reaped expired leases"),
                Err(e) => warn!(error = %e, "reaping leases"),
            }
            if let Err(e) = refine::advance_idle(&ctx.store).await {
                warn!(error = %e, "refining sweeps");
            }
            last_reap = Some(Instant::now());
        }
        let free = permits.available_permits();
        let claimed = if free > 0 {
            match ctx
                .store
                .claim(&ctx.settings.owner, &version, free, ctx.settings.lease_s)
                .await
            {
                Ok(c) => c,
                Err(e) => {
                    warn!(error = %e, "claiming points");
                    Vec::new()
                }
            }
        } else {
            Vec::new()
        };
        let claimed_any = !claimed.is_empty();
        for point in claimed {
            let Ok(permit) = permits.clone().acquire_owned().await else {
                break;
            };
            let ctx = ctx.clone();
            ctx.activity.begin();
            let span = info_span!("point", point_id = point.point_id, sweep_id = point.sweep_id,
                                  hash = %point.hash.get(..12).unwrap_or(&point.hash));
            running.spawn(
                async move {
                    run_point(&ctx, point).await;
                    ctx.activity.end();
                    drop(permit);
                }
                .instrument(span),
            );
        }
        if claimed_any && permits.available_permits() > 0 {
            // More may be queued: claim again at once.
            continue;
        }
        tokio::select! {
            _ = wake.notified() => {}
            Some(_) = running.join_next(), if !running.is_empty() => {}
            _ = stop.changed() => {}
            _ = tokio::time::sleep(poll) => {}
        }
    }
    while running.join_next().await.is_some() {}
}

/// Outcome of one solve on the rayon pool.
type Solved = (std::thread::Result<Result<ResultRecord, VehicleError>>, f64);

/// One claimed point: from the cache if its result is stored, else solved, then recorded; then
/// its sweep's refinement, which may add points now that this one is finished.
async fn run_point(ctx: &Context, point: Claimed) {
    finish_point(ctx, &point).await;
    if ctx.settled(point.sweep_id) {
        return;
    }
    match refine::advance(&ctx.store, point.sweep_id).await {
        Ok(None) => ctx.settle(point.sweep_id),
        Ok(Some(_)) => {}
        // The pool's maintenance tick plans again for a sweep left with nothing to run.
        Err(e) => warn!(error = %e, "refining the sweep"),
    }
}

async fn finish_point(ctx: &Context, point: &Claimed) {
    if completed_from_cache(ctx, point).await {
        return;
    }
    let Some(design) = read_design(ctx, point).await else {
        return;
    };
    let start = start_of(&ctx.store, point).await;
    let outcome = solve(ctx, point, design, start).await;
    if let Err(e) = record(ctx, point, outcome).await {
        // The lease runs out and the reaper requeues the point; a result already stored stays.
        warn!(error = %e, "recording the outcome");
    }
}

/// Marks the point done if its result is already stored (another sweep computed it meanwhile).
async fn completed_from_cache(ctx: &Context, point: &Claimed) -> bool {
    let store = &ctx.store;
    match store.has_result(&point.hash, &solver_version()).await {
        Ok(true) => {
            if let Err(e) = store.complete_cached(point, &ctx.settings.owner).await {
                warn!(error = %e, "marking a cached point done");
            }
            true
        }
        Ok(false) => false,
        Err(e) => {
            warn!(error = %e, "checking the cache");
            false
        }
    }
}

/// The point's stored design; an unreadable one fails the point for good.
async fn read_design(ctx: &Context, point: &Claimed) -> Option<Design> {
    match serde_json::from_str(&point.design_json) {
        Ok(d) => Some(d),
        Err(e) => {
            let message = format!("stored design is unreadable: {e}");
            if let Err(e) = ctx
                .store
                .fail(point, &ctx.settings.owner, &message, false, 0)
                .await
            {
                warn!(error = %e, "recording a failure");
            }
            None
        }
    }
}

/// Solves on the rayon pool while renewing the lease; a lost lease or a hard stop cancels the
/// solve at its next time step. Err when the solver thread went away without an answer.
async fn solve(
    ctx: &Context,
    point: &Claimed,
    design: Design,
    start: Start,
) -> Result<Solved, oneshot::error::RecvError> {
    let cancel = Arc::new(AtomicBool::new(false));
    let (tx, mut rx) = oneshot::channel::<Solved>();
    {
        let cancel = cancel.clone();
        let evaluator = ctx.evaluator.clone();
        ctx.pool.spawn(move || {
            let started = Instant::now();
            let r = std::panic::catch_unwind(AssertUnwindSafe(|| {
                evaluator.evaluate(&design, &start, &cancel)
            }));
            let _ = tx.send((r, started.elapsed().as_secs_f64()));
        });
    }
    // At least once a second: the heartbeat is also how a cancel reaches the solve.
    let beat = heartbeat_period(ctx.settings.lease_s);
    let mut heartbeat = tokio::time::interval_at(tokio::time::Instant::now() + beat, beat);
    let mut hard_stop = ctx.hard_stop.clone();
    loop {
        tokio::select! {
            r = &mut rx => break r,
            _ = heartbeat.tick() => {
                match ctx.store.heartbeat(point, &ctx.settings.owner, ctx.settings.lease_s).await {
                    Ok(true) => {}
                    Ok(false) => cancel.store(true, Ordering::Relaxed),
                    Err(e) => warn!(error = %e, "renewing a lease"),
                }
            }
            Ok(()) = hard_stop.changed() => cancel.store(true, Ordering::Relaxed),
        }
    }
}

/// Stores what the solve came to: the result, a failure (final for a solver error, which the
/// same design repeats; retried for a panic or a lost thread), or nothing for a cancel.
async fn record(
    ctx: &Context,
    point: &Claimed,
    outcome: Result<Solved, oneshot::error::RecvError>,
) -> Result<bool, crate::store::StoreError> {
    let (store, owner) = (&ctx.store, ctx.settings.owner.as_str());
    let retries = ctx.settings.max_attempts;
    match outcome {
        Ok((Ok(Ok(mut record)), elapsed)) => {
            ctx.metrics.observe_solve(elapsed, true);
            record.worker = Some(owner.to_string());
            complete_with_retries(store, point, owner, ctx.settings.lease_s, &record).await
        }
        Ok((Ok(Err(VehicleError::Cancelled { steps })), _)) => {
            // Cancelled in the store, or shutting down (the point is released afterwards).
            info!(steps, "solve cancelled");
            Ok(false)
        }
        Ok((Ok(Err(e)), elapsed)) => {
            ctx.metrics.observe_solve(elapsed, false);
            warn!(error = %e, "point failed");
            store.fail(point, owner, &e.to_string(), false, 0).await
        }
        Ok((Err(panic), elapsed)) => {
            ctx.metrics.observe_solve(elapsed, false);
            let what = panic_message(panic.as_ref());
            warn!(panic = %what, "solver panicked");
            let message = format!("the solver panicked: {what}");
            store.fail(point, owner, &message, true, retries).await
        }
        Err(_) => {
            let message = "the solver thread was lost";
            store.fail(point, owner, message, true, retries).await
        }
    }
}

fn panic_message(panic: &(dyn std::any::Any + Send)) -> String {
    panic
        .downcast_ref::<String>()
        .cloned()
        .or_else(|| panic.downcast_ref::<&str>().map(|s| s.to_string()))
        .unwrap_or_else(|| "unknown panic".into())
}

/// The heartbeat period for a lease of `lease_s`: a third of it, at most a second.
fn heartbeat_period(lease_s: f64) -> Duration {
    Duration::from_secs_f64((lease_s / 3.0).clamp(0.02, 1.0))
}

/// Stores a finished solve, retrying a failing store (a busy SQLite writer, a PostgreSQL
/// failover) while heartbeats keep the lease, so that a good result is not thrown away for a
/// transient error. A renewal that finds the lease gone ends the retries (the point was
/// cancelled or given to another worker); when renewals fail too, the retries stop a heartbeat
/// before the lease could have run out, and the point is solved again after it.
async fn complete_with_retries(
    store: &Store,
    point: &Claimed,
    owner: &str,
    lease_s: f64,
    record: &ResultRecord,
) -> Result<bool, crate::store::StoreError> {
    let beat = heartbeat_period(lease_s);
    // The solve renewed the lease at most a heartbeat ago.
    let mut renewed = Instant::now() - beat;
    let lease = Duration::from_secs_f64(lease_s);
    let mut wait = Duration::from_millis(100);
    loop {
        match store.complete(point, owner, record).await {
            Ok(ours) => return Ok(ours),
            Err(e) if renewed.elapsed() + wait + beat < lease => {
                warn!(error = %e, retry_in_s = wait.as_secs_f64(), "storing a result");
            }
            Err(e) => return Err(e),
        }
        tokio::time::sleep(wait).await;
        wait = (wait * 2).min(beat);
        match store.heartbeat(point, owner, lease_s).await {
            Ok(true) => renewed = Instant::now(),
            Ok(false) => return Ok(false),
            Err(e) => warn!(error = %e, "renewing a lease while storing a result"),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn history(steps: usize) -> History {
        let ramp: Vec<f64> = (0..steps).map(|i| i as f64).collect();
        History {
            t_s: ramp.clone(),
            stroke_deg: ramp.clone(),
            thrust_gf: ramp.clone(),
            roll_nmm: ramp.clone(),
            pitch_nmm: ramp.clone(),
            yaw_nmm: ramp.clone(),
            tip_displacement_mm: ramp.clone(),
            pitch_75_deg: ramp.clone(),
            tip_angular_velocity_rad_s: ramp,
            ..History::default()
        }
    }

    #[test]
    fn a_stored_history_is_the_last_cycle_within_the_sample_bound() {
        // Three cycles of 400: the last one in full.
        let h = stored_history(&history(1200), 400);
        for (name, _) in history_channels(&History::default()) {
            let v = h[name].as_array().expect(name);
            assert_eq!(v.len(), 400, "{name}");
            assert_eq!(v[0], 800.0);
            assert_eq!(v[399], 1199.0);
        }
        // A cycle of 100 000 steps: every 250th step, the last one kept.
        let h = stored_history(&history(300_000), 100_000);
        let t = h["t_s"].as_array().expect("t_s");
        assert_eq!(t.len(), HISTORY_SAMPLES);
        assert_eq!(t[HISTORY_SAMPLES - 1], 299_999.0);
        assert_eq!(t[0], 200_249.0);
        // A run shorter than a cycle keeps what there is.
        assert_eq!(
            stored_history(&history(7), 400)["thrust_gf"]
                .as_array()
                .map(Vec::len),
            Some(7)
        );
    }
}
