//! `flapsweep regress`: a suite's points solved in this process on a rayon pool, each exactly as
//! the service's workers solve it (or, with `--server`, by a running service: `remote`),
//! compared with the suite's baseline; the drift table on standard output, progress on standard
//! error, JUnit and Markdown reports. `--update` writes the baseline from the run instead. The
//! suite, the baseline and the comparison are `flapsweep::sweep::regress`.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

use anyhow::{Context, Result};
use clap::Args;
use rayon::prelude::*;
use serde_json::{Map, Value};

use super::remote::{self, Server};
use flapsweep::service::warm::Start;
use flapsweep::service::worker::{Evaluator, FsiSolver};
use flapsweep::store::compared_output_names;
use flapsweep::sweep::regress::{
    baseline_and_now, compare, describe, Baseline, PointOutcome, Row, Suite, Verdict,
};
use flapsweep::sweep::{expand, solver_version, BaseDesign};
use flapsweep::vehicle::design::Design;

#[derive(Args)]
pub struct RegressArgs {
    /// The suite (TOML).
    pub suite: PathBuf,
    /// The baseline to compare with [default: configs/baselines/SUITE_NAME.json].
    #[arg(long)]
    pub baseline: Option<PathBuf>,
    /// Rewrite the baseline from this run instead of failing on drift, and print what changed.
    #[arg(long)]
    pub update: bool,
    /// Set a design field in every point, keeping each point's identity (repeatable).
    #[arg(long = "set", value_name = "FIELD=VALUE")]
    pub overrides: Vec<String>,
    /// Points solved at once (in this process; a server runs its own workers).
    #[arg(long, default_value_t = 2)]
    pub jobs: usize,
    /// Run the suite on the service at this URL instead, following its progress by SSE.
    #[arg(long, value_name = "URL")]
    pub server: Option<String>,
    /// The service's API token, for submitting the sweeps.
    #[arg(long, env = "FLAPSWEEP_API_TOKEN", hide_env_values = true)]
    pub token: Option<String>,
    /// Write a JUnit XML report here: one test case per point and output.
    #[arg(long)]
    pub junit: Option<PathBuf>,
    /// Write a Markdown report here: the drift table, and plots of baseline against now.
    #[arg(long)]
    pub markdown: Option<PathBuf>,
    /// Where the Markdown report's SVG plots go [default: beside it, in REPORT-plots/].
    #[arg(long)]
    pub plots: Option<PathBuf>,
    /// Where named base designs are (NAME.toml); `seed` is built in.
    #[arg(long, default_value = "configs/vehicles")]
    pub vehicles: PathBuf,
}

/// The most points a suite may hold, all sweeps together: the service's limit for one sweep.
const MAX_POINTS: usize = 10_000;

/// The most work a point may take, in seed design points (`Design::work_relative_to_seed`): the
/// service's default limit.
const MAX_WORK_PER_POINT: f64 = 20.0;

/// Runs the suite and compares it (or, with `--update`, rewrites its baseline); the exit code:
/// 0 without drift, 1 with drift.
pub fn run(args: &RegressArgs) -> Result<i32> {
    let text = std::fs::read_to_string(&args.suite)
        .with_context(|| format!("cannot read the suite {}", args.suite.display()))?;
    let suite = Suite::from_toml(&text, &compared_output_names())
        .with_context(|| format!("in {}", args.suite.display()))?;
    let baseline_path = args
        .baseline
        .clone()
        .unwrap_or_else(|| PathBuf::from("configs/baselines").join(format!("{}.json", suite.name)));
    // The baseline is read before anything runs: a broken one stops the run, and is never
    // overwritten, with or without --update.
    let baseline = read_baseline(&baseline_path, &suite.name, args.update)?;
    let overrides = assignments(&args.overrides)?;
    let points = points_of(&suite, &overrides, &args.vehicles)?;
    let (now, now_version) = match &args.server {
        None => (solve_all(&points, args.jobs)?, solver_version()),
        Some(url) => {
            let server = Server {
                url,
                token: args.token.as_deref(),
            };
            let answered = remote::solve_on_server(&server, &suite, &overrides, &points)?;
            (answered.points, answered.solver_version)
        }
    };
    let mut out = std::io::stdout().lock();
    if args.update {
        if let Some(old) = &baseline {
            let changes: Vec<Row> = compare(&old.points, &now, &suite.tolerances)
                .into_iter()
                .filter(Row::drifted)
                .collect();
            writeln!(out, "changes against the previous baseline:")?;
            write_table(&mut out, &changes, now.len())?;
        }
        write_baseline(&baseline_path, &suite.name, &now_version, now)?;
        writeln!(out, "wrote {}", baseline_path.display())?;
        return Ok(0);
    }
    let Some(baseline) = baseline else {
        anyhow::bail!(
            "no baseline at {} (make one with --update)",
            baseline_path.display()
        );
    };
    let rows = compare(&baseline.points, &now, &suite.tolerances);
    let drifted: Vec<Row> = rows.iter().filter(|r| r.drifted()).cloned().collect();
    writeln!(
        out,
        "suite {} against {} (solver {}, commit {}, {}):",
        suite.name,
        baseline_path.display(),
        baseline.solver_version,
        baseline.commit,
        baseline.created
    )?;
    write_table(&mut out, &drifted, now.len())?;
    if let Some(path) = &args.junit {
        write_junit(path, &suite.name, &rows)?;
    }
    if let Some(path) = &args.markdown {
        let report = Report {
            suite: &suite,
            baseline_path: &baseline_path,
            baseline: &baseline,
            now: &now,
            now_version: &now_version,
            rows: &rows,
        };
        write_markdown(path, args.plots.as_deref(), &report)?;
    }
    Ok(if drifted.is_empty() { 0 } else { 1 })
}

/// The baseline at `path` if there is one; a missing one is an error unless `may_be_missing`.
fn read_baseline(path: &Path, suite: &str, may_be_missing: bool) -> Result<Option<Baseline>> {
    let text = match std::fs::read_to_string(path) {
        Ok(text) => text,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound && may_be_missing => return Ok(None),
        Err(e) => {
            return Err(e).with_context(|| format!("cannot read the baseline {}", path.display()))
        }
    };
    Baseline::from_json(&text, suite)
        .map(Some)
        .with_context(|| format!("in {}", path.display()))
}

/// `--set` assignments as design overrides.
fn assignments(list: &[String]) -> Result<Map<String, Value>> {
    let mut overrides = Map::new();
    for a in list {
        let (name, value) = Design::parse_assignment(a).context("in --set")?;
        overrides.insert(name, value);
    }
    Ok(overrides)
}

/// Every point of the suite, its design with the `--set` overrides on top; its identity (sweep
/// and varied values) stays as the suite gives it.
fn points_of(
    suite: &Suite,
    overrides: &Map<String, Value>,
    vehicles: &Path,
) -> Result<Vec<PointOutcome>> {
    let mut points = Vec::new();
    for (i, sweep) in suite.sweeps.iter().enumerate() {
        let base =
            base_design(&sweep.base, vehicles).with_context(|| format!("sweeps[{i}].base"))?;
        let room = MAX_POINTS - points.len();
        let expanded = expand(sweep, &base, sweep.seed.unwrap_or(0), room).with_context(|| {
            format!(
                "sweeps[{i}] ('{}'), with {room} of the suite's {MAX_POINTS} points left",
                sweep.name
            )
        })?;
        for p in expanded {
            let design = p.design.with_overrides(overrides).context("in --set")?;
            let work = design.work_relative_to_seed();
            if work > MAX_WORK_PER_POINT {
                anyhow::bail!(
                    "sweeps[{i}] ('{}'): a point needs {work:.1} seed points of work, more than \
                     {MAX_WORK_PER_POINT} (mostly through {})",
                    sweep.name,
                    design.work_field()
                );
            }
            points.push(PointOutcome {
                sweep: sweep.name.clone(),
                params: p.params,
                design: Some(design),
                outputs: None,
                error: None,
            });
        }
    }
    Ok(points)
}

/// A sweep's base design: the built-in seed, a vehicle config by name, or inline fields.
fn base_design(base: &BaseDesign, vehicles: &Path) -> Result<Design> {
    match base {
        BaseDesign::Named(name) if name == "seed" => Ok(Design::default()),
        BaseDesign::Named(name) => {
            let path = vehicles.join(format!("{name}.toml"));
            let text = std::fs::read_to_string(&path)
                .with_context(|| format!("cannot read {}", path.display()))?;
            Design::from_toml(&text).with_context(|| format!("in {}", path.display()))
        }
        BaseDesign::Inline(fields) => Ok(Design::default().with_overrides(fields)?),
    }
}

/// Solves every point on a pool of `jobs` threads, as the service's workers do, cold (no result
/// is reused), with a progress bar on standard error.
fn solve_all(points: &[PointOutcome], jobs: usize) -> Result<Vec<PointOutcome>> {
    // More threads than points would only idle.
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(jobs.clamp(1, points.len().max(1)))
        .build()
        .context("starting the regression threads")?;
    let done = AtomicUsize::new(0);
    let total = points.len();
    let never = AtomicBool::new(false);
    let solver = FsiSolver {
        store_histories: false,
    };
    let solved = pool.install(|| {
        points
            .par_iter()
            .map(|p| {
                let mut p = p.clone();
                let solved = match &p.design {
                    Some(design) => solver
                        .evaluate(design, &Start::default(), &never)
                        .map_err(|e| e.to_string()),
                    None => Err("no design".to_string()),
                };
                match solved {
                    Ok(record) => p.outputs = Some(record.compared_outputs()),
                    Err(e) => p.error = Some(e),
                }
                remote::progress(done.fetch_add(1, Ordering::Relaxed) + 1, total);
                p
            })
            .collect()
    });
    eprintln!();
    Ok(solved)
}

/// Writes the run as the suite's baseline, with the solver version that made it, the commit and
/// the time.
fn write_baseline(
    path: &Path,
    suite: &str,
    solver_version: &str,
    points: Vec<PointOutcome>,
) -> Result<()> {
    let baseline = Baseline {
        suite: suite.to_string(),
        solver_version: solver_version.to_string(),
        commit: git_commit(),
        created: now_utc(),
        points,
    };
    let text = serde_json::to_string_pretty(&baseline).context("serialising the baseline")?;
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    }
    std::fs::write(path, text + "\n").with_context(|| format!("cannot write {}", path.display()))
}

/// The time now, UTC, RFC 3339 to the second.
fn now_utc() -> String {
    chrono::Utc::now().to_rfc3339_opts(chrono::SecondsFormat::Secs, true)
}

/// The checked-out commit, or "unknown" outside a git work tree.
fn git_commit() -> String {
    std::process::Command::new("git")
        .args(["rev-parse", "HEAD"])
        .output()
        .ok()
        .filter(|o| o.status.success())
        .and_then(|o| String::from_utf8(o.stdout).ok())
        .map_or_else(|| "unknown".into(), |s| s.trim().to_string())
}

/// A value of the table, to seven significant digits; – when there is none.
fn number(v: Option<f64>) -> String {
    v.map_or("–".to_string(), |v| format!("{v:.6e}"))
}

/// A verdict in words.
fn verdict(v: &Verdict) -> String {
    match v {
        Verdict::Within => "within".into(),
        Verdict::Drifted => "drifted".into(),
        Verdict::Failed { error } => format!("failed: {error}"),
        Verdict::Missing => "missing now".into(),
        Verdict::New => "not in the baseline".into(),
    }
}

/// The drift table (Markdown), or a line saying there is none.
fn write_table(out: &mut dyn Write, drifted: &[Row], points: usize) -> Result<()> {
    if drifted.is_empty() {
        writeln!(out, "no drift: {points} points within their tolerances")?;
        return Ok(());
    }
    writeln!(
        out,
        "| sweep | point | output | baseline | now | difference | tolerance | verdict |"
    )?;
    writeln!(out, "|---|---|---|---|---|---|---|---|")?;
    for r in drifted {
        writeln!(
            out,
            "| {} | {} | {} | {} | {} | {} | {} | {} |",
            r.sweep,
            describe(&r.params),
            r.output.as_deref().unwrap_or("(point)"),
            number(r.base),
            number(r.now),
            number(r.difference()),
            number(r.allowed),
            verdict(&r.verdict),
        )?;
    }
    writeln!(out, "{} drifted, {points} points run", drifted.len())?;
    Ok(())
}

/// The JUnit report: one test case per row, a failure for each drifted one.
fn write_junit(path: &Path, suite: &str, rows: &[Row]) -> Result<()> {
    use quick_junit::{NonSuccessKind, Report, TestCase, TestCaseStatus, TestSuite};
    let mut report = Report::new("flapsweep regress");
    let mut cases = TestSuite::new(suite);
    for r in rows {
        let name = format!(
            "{} [{}] {}",
            r.sweep,
            describe(&r.params),
            r.output.as_deref().unwrap_or("(point)")
        );
        let status = if r.drifted() {
            let mut status = TestCaseStatus::non_success(NonSuccessKind::Failure);
            status.set_message(format!(
                "{}: baseline {}, now {}, difference {}, allowed {}",
                verdict(&r.verdict),
                number(r.base),
                number(r.now),
                number(r.difference()),
                number(r.allowed)
            ));
            status
        } else {
            TestCaseStatus::success()
        };
        cases.add_test_case(TestCase::new(name, status));
    }
    report.add_test_suite(cases);
    let xml = report.to_string().context("writing the JUnit report")?;
    std::fs::write(path, xml).with_context(|| format!("cannot write {}", path.display()))
}

/// What a Markdown report is made of.
struct Report<'a> {
    suite: &'a Suite,
    baseline_path: &'a Path,
    baseline: &'a Baseline,
    now: &'a [PointOutcome],
    now_version: &'a str,
    rows: &'a [Row],
}

/// The Markdown report: provenance, the drift table, and for every sweep's numeric varied
/// parameter, plots of baseline (black) against now (orange) for the thrust and for every output
/// that drifted in that sweep. The SVGs go to `plots`, by default `REPORT-plots/` beside it.
fn write_markdown(path: &Path, plots: Option<&Path>, report: &Report) -> Result<()> {
    let parent = path.parent().unwrap_or(Path::new(""));
    let stem = path
        .file_stem()
        .map_or("report".into(), |s| s.to_string_lossy().into_owned());
    let plots = plots.map_or_else(|| parent.join(format!("{stem}-plots")), Path::to_path_buf);
    std::fs::create_dir_all(&plots)
        .with_context(|| format!("cannot create {}", plots.display()))?;
    let drifted: Vec<Row> = report
        .rows
        .iter()
        .filter(|r| r.drifted())
        .cloned()
        .collect();
    let mut md = Vec::new();
    writeln!(md, "# Design regression: {}\n", report.suite.name)?;
    writeln!(
        md,
        "- baseline: `{}`, solver {}, commit {}, made {}",
        report.baseline_path.display(),
        report.baseline.solver_version,
        report.baseline.commit,
        report.baseline.created
    )?;
    writeln!(
        md,
        "- now: solver {}, commit {}, {}\n",
        report.now_version,
        git_commit(),
        now_utc()
    )?;
    write_table(&mut md, &drifted, report.now.len())?;
    for sweep in &report.suite.sweeps {
        for (file, title) in sweep_plots(&sweep.name, &plots, report, &drifted)? {
            let link = file.strip_prefix(parent).unwrap_or(&file);
            writeln!(md, "\n![{title}]({})", link.display())?;
        }
    }
    std::fs::write(path, md).with_context(|| format!("cannot write {}", path.display()))
}

/// The plots of one sweep, written to `dir`: (file, title) for each numeric varied parameter
/// and each output shown (the thrust, and every output that drifted in the sweep).
fn sweep_plots(
    sweep: &str,
    dir: &Path,
    report: &Report,
    drifted: &[Row],
) -> Result<Vec<(PathBuf, String)>> {
    let of_sweep = |points: &[PointOutcome]| -> Vec<PointOutcome> {
        points
            .iter()
            .filter(|p| p.sweep == sweep)
            .cloned()
            .collect()
    };
    let (base, now) = (of_sweep(&report.baseline.points), of_sweep(report.now));
    let mut outputs = vec!["mean_thrust_gf".to_string()];
    for r in drifted.iter().filter(|r| r.sweep == sweep) {
        if let Some(o) = &r.output {
            if !outputs.contains(o) {
                outputs.push(o.clone());
            }
        }
    }
    let parameters: std::collections::BTreeSet<String> =
        now.iter().flat_map(|p| p.params.keys().cloned()).collect();
    let slug = |s: &str| -> String {
        s.chars()
            .map(|c| if c.is_ascii_alphanumeric() { c } else { '-' })
            .collect()
    };
    let mut files = Vec::new();
    for parameter in &parameters {
        for output in &outputs {
            let (lines, dots) = baseline_and_now(&base, &now, parameter, output);
            if dots.is_empty() && lines.is_empty() {
                continue;
            }
            let title = format!("{sweep}: {output} against {parameter}");
            let svg = flapsweep::plot::render_chart(
                &title,
                parameter,
                output,
                &lines,
                &[("now".into(), dots)],
            );
            let file = dir.join(format!(
                "{}-{}-{}.svg",
                slug(sweep),
                slug(parameter),
                slug(output)
            ));
            let svg = svg.map_err(|e| anyhow::anyhow!("drawing {title}: {e}"))?;
            std::fs::write(&file, svg)
                .with_context(|| format!("cannot write {}", file.display()))?;
            files.push((file, title));
        }
    }
    Ok(files)
}
