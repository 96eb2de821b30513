//! The `flapsweep` command line: runs model decks, 2D sections and vehicle designs, and serves
//! the sweep service.

use std::io::Write;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use clap::{Args, Parser, Subcommand};
use serde_json::Value;

use flapsweep::deck::Deck;
use flapsweep::run::run_deck;
use flapsweep::vehicle::design::Design;
use flapsweep::vehicle::simulate::{low_pass, History, Summary, VehicleResult};
use flapsweep::vehicle::validation::{self, Outcomes};

mod cli;

#[derive(Parser)]
#[command(
    name = "flapsweep",
    version,
    about = "Flexible flapping-wing design-space exploration"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run a model deck (static, dynamic or modal analysis) and write its results as JSON.
    Solve(SolveArgs),
    /// Run a rigid 2D section through prescribed pitch and plunge (unsteady aerodynamics) and write
    /// its load histories as JSON.
    Section(SectionArgs),
    /// Compute a beam section's 6×6 Timoshenko stiffness and mass, its centres and principal axes
    /// from its shapes and materials (finite-element warping analysis; docs/sections.md).
    SectionProps(SectionPropsArgs),
    /// Simulate a vehicle design in hover to periodic steady state and report cycle-averaged
    /// thrust, control moments, power and the wing's deformation.
    Simulate(SimulateArgs),
    /// Run the seed vehicle through the paper's validation cases (the 9–13.5 Hz sweep, flexible and
    /// rigid; the 12.5–15.5 Hz climb study; 14 Hz histories), print the table and draw the
    /// figures of docs/validation.md.
    Validate(ValidateArgs),
    /// Serve the sweep API and run its worker pool (configs/server.toml, then FLAPSWEEP_*
    /// variables, then these flags).
    Serve(ServeArgs),
    /// Re-run a regression suite (configs/regression/NAME.toml) and compare it with its baseline:
    /// exit 0 without drift, 1 with drift, 2 on an error.
    Regress(cli::regress::RegressArgs),
    /// Solve queued points of an existing store without serving the API: one of many workers on
    /// a PostgreSQL database (or on an SQLite file of this machine). Drains on SIGTERM.
    Worker(cli::worker::WorkerArgs),
}

#[derive(Args)]
struct SolveArgs {
    /// The deck (TOML, or JSON).
    deck: PathBuf,
    /// Write the JSON results here instead of standard output.
    #[arg(long)]
    out: Option<PathBuf>,
    /// Also draw the probe histories (or the modal spectrum) as an SVG picture here.
    #[arg(long)]
    plot: Option<PathBuf>,
    /// Do not print progress on standard error.
    #[arg(long)]
    quiet: bool,
}

#[derive(Args)]
struct SectionArgs {
    /// The section deck (TOML, or JSON).
    deck: PathBuf,
    /// Write the JSON results here instead of standard output.
    #[arg(long)]
    out: Option<PathBuf>,
    /// Also plot lift and moment against time as SVG here.
    #[arg(long)]
    plot: Option<PathBuf>,
    /// Do not print progress on standard error.
    #[arg(long)]
    quiet: bool,
}

#[derive(Args)]
struct SectionPropsArgs {
    /// The section: shapes and materials (TOML or JSON), a VABS input file, or a mesh in
    /// flapsweep's own format (docs/sections.md).
    input: PathBuf,
    /// What the input is; by default from its extension: .toml and .json are shapes, .fsmesh is
    /// flapsweep's mesh format, anything else a VABS input file.
    #[arg(long, value_enum)]
    format: Option<SectionFormat>,
    /// Also write the mesh and materials as a VABS input file here, to analyse the same mesh
    /// with VABS.
    #[arg(long)]
    write_vabs: Option<PathBuf>,
    /// Write the JSON report here instead of standard output.
    #[arg(long)]
    out: Option<PathBuf>,
    /// Also draw the mesh, the centres and the warping of torsion as SVG here.
    #[arg(long)]
    plot: Option<PathBuf>,
}

/// The kinds of `section-props` input.
#[derive(Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
enum SectionFormat {
    /// Shapes and materials, TOML or JSON.
    Shapes,
    /// A VABS input file (new format).
    Vabs,
    /// flapsweep's own mesh format.
    Mesh,
}

#[derive(Args)]
struct SimulateArgs {
    /// The vehicle config (TOML, fields of the design; unset fields take the seed's values).
    config: PathBuf,
    /// Override a design field: --set frequency_hz=14 (repeatable).
    #[arg(long = "set", value_name = "FIELD=VALUE")]
    overrides: Vec<String>,
    /// Rigid wing instead of the flexible one (same as --set rigid_wing=true).
    #[arg(long)]
    rigid: bool,
    /// Print the result as JSON (summary, diagnostics, design) instead of a table.
    #[arg(long)]
    json: bool,
    /// Write the whole run's histories as CSV here.
    #[arg(long, value_name = "FILE.csv")]
    history: Option<PathBuf>,
    /// Low-pass the CSV histories at this cut-off (the paper filtered at 100 Hz).
    #[arg(long, value_name = "HZ")]
    filter_hz: Option<f64>,
    /// Start from the periodic state another run saved (`--save-state`) instead of from rest; a
    /// design of another structure runs from rest with a warning.
    #[arg(long, value_name = "FILE")]
    warm_start: Option<PathBuf>,
    /// Save the state the run ends in, for `--warm-start` of a neighbouring design.
    #[arg(long, value_name = "FILE")]
    save_state: Option<PathBuf>,
    /// Do not print progress on standard error.
    #[arg(long)]
    quiet: bool,
}

#[derive(Args)]
struct ValidateArgs {
    /// The vehicle config.
    #[arg(long, default_value = "configs/vehicles/seed.toml")]
    config: PathBuf,
    /// Where the SVG figures go.
    #[arg(long, default_value = "docs/figures")]
    out_dir: PathBuf,
    /// Worker threads for the independent runs.
    #[arg(long, default_value_t = 2)]
    threads: usize,
    /// Set a design field for every case, e.g. `--set trapeze_effect=membrane_and_veins`
    /// (repeatable).
    #[arg(long = "set", value_name = "FIELD=VALUE")]
    overrides: Vec<String>,
    /// Set a design field for the rigid wing's cases only, after its other fields (repeatable).
    #[arg(long = "rigid-set", value_name = "FIELD=VALUE")]
    rigid_overrides: Vec<String>,
    /// Calibrate the stroke amplitude on the 10.6 Hz point (12.5 gf) before the cases run.
    #[arg(long)]
    calibrate: bool,
    /// Run only the cases the bands need, print the bands and one study row, draw no figures.
    #[arg(long)]
    bands_only: bool,
    /// Write the bands as JUnit XML here: one test case per band, a documented miss skipped
    /// with its reason.
    #[arg(long)]
    junit: Option<PathBuf>,
    /// Write the bands and the figures' links as a Markdown report here.
    #[arg(long)]
    markdown: Option<PathBuf>,
}

#[derive(Args)]
struct ServeArgs {
    /// Address to listen on [default: 127.0.0.1:8080].
    #[arg(long, env = "FLAPSWEEP_BIND", value_name = "ADDR:PORT")]
    bind: Option<String>,
    /// sqlite://PATH (created and migrated at start) or postgres://… [default: sqlite://flapsweep.db].
    #[arg(long, env = "FLAPSWEEP_DATABASE", value_name = "URL")]
    database: Option<String>,
    /// Points solved at once; 0 serves the API alone, for `flapsweep worker` processes [default:
    /// cores − 1].
    #[arg(long, env = "FLAPSWEEP_WORKERS")]
    workers: Option<usize>,
    /// A directory of vehicle configs (NAME.toml) to offer beside the embedded seed.
    #[arg(long = "vehicles", env = "FLAPSWEEP_VEHICLES", value_name = "DIR")]
    vehicles_dir: Option<PathBuf>,
    /// Host names the service answers to besides the loopback ones (comma-separated), e.g. the
    /// name a lab network reaches this machine by.
    #[arg(
        long,
        env = "FLAPSWEEP_ALLOWED_HOSTS",
        value_name = "HOST,…",
        value_delimiter = ','
    )]
    allowed_hosts: Vec<String>,
    /// The server configuration file.
    #[arg(long, env = "FLAPSWEEP_CONFIG", default_value = "configs/server.toml")]
    config: PathBuf,
}

fn main() {
    let cli = Cli::parse();
    // `regress` keeps 1 for drift, so its errors exit 2.
    let error_code = if matches!(cli.command, Command::Regress(_)) {
        2
    } else {
        1
    };
    match run(cli) {
        Ok(code) => std::process::exit(code),
        Err(err) => {
            eprintln!("error: {err:#}");
            std::process::exit(error_code);
        }
    }
}

/// Runs the command; its exit code on success.
fn run(cli: Cli) -> Result<i32> {
    let done = |r: Result<()>| r.map(|()| 0);
    match cli.command {
        Command::Solve(args) => done(solve(&args)),
        Command::Section(args) => done(section(&args)),
        Command::SectionProps(args) => done(section_props(&args)),
        Command::Simulate(args) => done(simulate(&args)),
        Command::Validate(args) => done(validate(&args)),
        Command::Serve(args) => done(serve(args)),
        Command::Regress(args) => cli::regress::run(&args),
        Command::Worker(args) => {
            init_tracing();
            done(cli::worker::run(&args))
        }
    }
}

/// Logs to standard error, filtered by `RUST_LOG` (default `flapsweep=info`).
fn init_tracing() {
    tracing_subscriber::fmt()
        .with_env_filter(
            tracing_subscriber::EnvFilter::try_from_default_env()
                .unwrap_or_else(|_| "flapsweep=info,tower_http=warn".into()),
        )
        .with_writer(std::io::stderr)
        .init();
}

fn serve(args: ServeArgs) -> Result<()> {
    use flapsweep::service::{self, worker::FsiSolver, Overrides, ServerConfig};
    init_tracing();
    // The token comes from the file or the environment only: a flag would show in `ps`.
    let overrides = Overrides {
        bind: args.bind,
        database: args.database,
        workers: args.workers,
        api_token: std::env::var("FLAPSWEEP_API_TOKEN").ok(),
        vehicles_dir: args.vehicles_dir,
        allowed_hosts: args.allowed_hosts,
    };
    let config = args.config.as_path();
    let explicit = std::env::var_os("FLAPSWEEP_CONFIG").is_some()
        || config != Path::new("configs/server.toml");
    let settings = ServerConfig::load(config, explicit, &overrides)
        .with_context(|| format!("loading the server configuration {}", config.display()))?;
    let evaluator = std::sync::Arc::new(FsiSolver {
        store_histories: settings.store_histories,
    });
    // Two async threads are plenty for the API; the solves run on the workers' rayon pool.
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
        .context("starting the async runtime")?;
    runtime
        .block_on(service::run(
            settings,
            evaluator,
            |addr| {
                println!("listening on http://{addr}");
                let _ = std::io::stdout().flush();
            },
            service::shutdown_signal(),
        ))
        .context("serving")?;
    Ok(())
}

/// `--set` assignments as design overrides.
fn overrides_of(assignments: &[String], flag: &str) -> Result<serde_json::Map<String, Value>> {
    let mut overrides = serde_json::Map::new();
    for a in assignments {
        let (name, value) = Design::parse_assignment(a).with_context(|| format!("in {flag}"))?;
        overrides.insert(name, value);
    }
    Ok(overrides)
}

/// The paper's validation cases for a vehicle config (docs/validation.md): the cases run on a
/// rayon pool of `threads`; the bands, the table and the thrust decomposition go to standard
/// output and the figures to `out_dir`. With `--bands-only`, only the bands' cases, and one
/// model-form study row. Without `--set` or `--rigid-set`, a missed band that
/// `validation::DOCUMENTED_MISSES` does not list is an error.
fn validate(args: &ValidateArgs) -> Result<()> {
    let config = read_design(&args.config)?;
    let mut base = config
        .with_overrides(&overrides_of(&args.overrides, "--set")?)
        .context("in --set")?;
    let rigid_overrides = overrides_of(&args.rigid_overrides, "--rigid-set")?;
    base.with_overrides(&rigid_overrides)
        .context("in --rigid-set")?;
    if args.calibrate {
        let (calibrated, tried) =
            validation::calibrate_stroke(&base).context("calibrating the stroke amplitude")?;
        for (amplitude, thrust) in &tried {
            eprintln!("calibration: stroke amplitude {amplitude:.3}° gives {thrust:.3} gf");
        }
        base = calibrated;
        println!(
            "stroke_amplitude_deg = {:.3} (calibrated on 12.5 gf at 10.6 Hz)\n",
            base.stroke_amplitude_deg
        );
    }
    let setup = validation::Setup {
        base: base.clone(),
        rigid_overrides,
    };
    let cases = if args.bands_only {
        validation::band_cases()
    } else {
        validation::full_cases()
    };
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(args.threads.max(1))
        .build()
        .context("starting the validation threads")?;
    let outcomes = validation::run(&setup, &cases, &pool, &|case, outcome| {
        eprintln!(
            "{:>5.2} Hz {:<12} {}",
            case.frequency_hz,
            case.wing.label(),
            match outcome {
                Ok(r) => format!("{:.3} gf", r.summary.mean_thrust_gf),
                Err(e) => format!("failed: {e}"),
            }
        );
    });
    write_bands(&outcomes)?;
    if !args.bands_only {
        write_validation_table(&outcomes)?;
        write_decomposition(&outcomes)?;
        std::fs::create_dir_all(&args.out_dir)
            .with_context(|| format!("cannot create {}", args.out_dir.display()))?;
        draw_validation_figures(&base, &outcomes, &args.out_dir)?;
    }
    let bands = validation::bands(&outcomes);
    if let Some(path) = &args.junit {
        write_bands_junit(path, &bands)?;
    }
    if let Some(path) = &args.markdown {
        let figures = (!args.bands_only).then_some(args.out_dir.as_path());
        write_bands_markdown(path, &bands, figures)?;
    }
    let failed = outcomes.failures();
    if failed > 0 {
        anyhow::bail!("{failed} validation runs failed");
    }
    // The documented misses are the seed's: a run with overrides is a study, not a check.
    let studied = !args.overrides.is_empty() || !args.rigid_overrides.is_empty();
    let unexplained: Vec<&str> = bands
        .iter()
        .filter(|b| !b.holds && b.documented_miss.is_none())
        .map(|b| b.name)
        .collect();
    if !studied && !unexplained.is_empty() {
        anyhow::bail!(
            "bands missed that docs/validation.md does not document: {}",
            unexplained.join("; ")
        );
    }
    Ok(())
}

/// The bands as JUnit XML: a test case per band, failed when missed, skipped with its reason
/// when the miss is documented.
fn write_bands_junit(path: &Path, bands: &[validation::Band]) -> Result<()> {
    use quick_junit::{NonSuccessKind, Report, TestCase, TestCaseStatus, TestSuite};
    let mut suite = TestSuite::new("the paper's validation bands");
    for b in bands {
        let status = match (b.holds, b.documented_miss) {
            (true, _) => TestCaseStatus::success(),
            (false, Some(why)) => {
                let mut s = TestCaseStatus::skipped();
                s.set_message(format!("{}: {why}", b.value));
                s
            }
            (false, None) => {
                let mut s = TestCaseStatus::non_success(NonSuccessKind::Failure);
                s.set_message(format!("the model gives {}", b.value));
                s
            }
        };
        suite.add_test_case(TestCase::new(b.name, status));
    }
    let mut report = Report::new("flapsweep validate");
    report.add_test_suite(suite);
    let xml = report.to_string().context("writing the JUnit report")?;
    std::fs::write(path, xml).with_context(|| format!("cannot write {}", path.display()))
}

/// The bands as a Markdown report, and the figures (in `figures`, when drawn) linked below.
fn write_bands_markdown(
    path: &Path,
    bands: &[validation::Band],
    figures: Option<&Path>,
) -> Result<()> {
    let mut md = String::from(
        "# The paper's validation bands\n\n| band | model | verdict |\n|---|---|---|\n",
    );
    for b in bands {
        let verdict = match (b.holds, b.documented_miss) {
            (true, _) => "holds".to_string(),
            (false, Some(why)) => format!("missed, documented: {why}"),
            (false, None) => "**missed**".to_string(),
        };
        md.push_str(&format!("| {} | {} | {verdict} |\n", b.name, b.value));
    }
    if let Some(dir) = figures {
        for name in [
            "validation-thrust.svg",
            "validation-ratio.svg",
            "validation-thrust-14hz.svg",
            "validation-tip-omega-14hz.svg",
        ] {
            md.push_str(&format!("\n![{name}]({})\n", dir.join(name).display()));
        }
    }
    std::fs::write(path, md).with_context(|| format!("cannot write {}", path.display()))
}

/// The bands, one per line, then the model-form study's row: the bands' values and the
/// 10.6 Hz flexible wing's mid-stroke angles, pitch amplitude and power.
fn write_bands(outcomes: &Outcomes) -> Result<()> {
    let mut out = std::io::stdout().lock();
    let bands = validation::bands(outcomes);
    writeln!(out, "| band | model | holds |")?;
    writeln!(out, "|---|---|---|")?;
    for b in &bands {
        let holds = if b.holds { "yes" } else { "**no**" };
        writeln!(out, "| {} | {} | {holds} |", b.name, b.value)?;
    }
    let hover = outcomes.find(validation::CALIBRATION_HZ, false);
    let hover_cell = |f: &dyn Fn(&Summary) -> String| hover.map_or("–".into(), |r| f(&r.summary));
    let mut row = String::from("\nstudy row: |");
    for b in &bands {
        let mark = if b.holds { "" } else { " ✗" };
        row.push_str(&format!(" {}{mark} |", b.value));
    }
    row.push_str(&format!(
        " {} | {} | {} |",
        hover_cell(&|s| format!(
            "{:.0}° / {:.0}°",
            s.mid_stroke_aoa_deg, s.mid_stroke_geometric_aoa_deg
        )),
        hover_cell(&|s| format!("±{:.1}°", s.pitch_amplitude_deg)),
        hover_cell(&|s| format!("{:.2} W", 1e-3 * s.power_mw)),
    ));
    writeln!(out, "{row}\n")?;
    Ok(())
}

/// The thrust decomposition of the flexible wing against the stiffened one, per frequency.
fn write_decomposition(outcomes: &Outcomes) -> Result<()> {
    let mut out = std::io::stdout().lock();
    writeln!(
        out,
        "\n| f (Hz) | rigid bodies (gf) | stiffened beams (gf) | + bending alone | + twist alone | interaction | flexible (gf) |"
    )?;
    writeln!(out, "|---|---|---|---|---|---|---|")?;
    for d in validation::decompositions(outcomes) {
        writeln!(
            out,
            "| {:.2} | {:.2} | {:.2} | {:+.2} | {:+.2} | {:+.2} | {:.2} |",
            d.frequency_hz,
            d.rigid_gf,
            d.stiffened_gf,
            d.bending_gain_gf(),
            d.twist_gain_gf(),
            d.interaction_gf(),
            d.flexible_gf
        )?;
    }
    Ok(())
}

/// The validation table: per frequency, flexible and rigid thrust, their ratio, periodicity.
fn write_validation_table(outcomes: &Outcomes) -> Result<()> {
    let mut out = std::io::stdout().lock();
    writeln!(
        out,
        "| f (Hz) | flexible (gf) | rigid (gf) | flexible/rigid | periodic (flex, rigid) |"
    )?;
    writeln!(out, "|---|---|---|---|---|")?;
    let cell = |r: Option<&VehicleResult>| {
        r.map_or("–".to_string(), |r| {
            format!("{:.2}", r.summary.mean_thrust_gf)
        })
    };
    let periodic = |r: Option<&VehicleResult>| {
        r.map_or("–", |r| if r.diagnostics.periodic { "yes" } else { "no" })
    };
    for f in outcomes.frequencies_hz() {
        let (fl, ri) = (outcomes.find(f, false), outcomes.find(f, true));
        let ratio = match (fl, ri) {
            (Some(a), Some(b)) => {
                format!("{:.3}", a.summary.mean_thrust_gf / b.summary.mean_thrust_gf)
            }
            _ => "–".into(),
        };
        writeln!(
            out,
            "| {f:.2} | {} | {} | {ratio} | {}, {} |",
            cell(fl),
            cell(ri),
            periodic(fl),
            periodic(ri)
        )?;
    }
    Ok(())
}

/// The figures of docs/validation.md: thrust against frequency with the paper's points, and the
/// 14 Hz thrust and rod-tip angular velocity over the last cycle.
fn draw_validation_figures(base: &Design, outcomes: &Outcomes, out_dir: &Path) -> Result<()> {
    let weight = base.body_mass_g()
        + outcomes
            .find(validation::CLIMB_ONSET_HZ, false)
            .map_or(0.0, |r| r.summary.wing_mass_g);
    let proxy: Vec<(f64, f64)> = (0..=40)
        .map(|i| 9.0 + 6.5 * i as f64 / 40.0)
        .map(|f| (f, validation::thrust_proxy_gf(f)))
        .collect();
    let paper = |target: validation::Target, f: f64| (f, target.value);
    let svg = flapsweep::plot::render_chart(
        "Mean thrust against flapping frequency",
        "flapping frequency (Hz)",
        "mean thrust (gf)",
        &[
            (
                "flexible (sweep and climb)".into(),
                outcomes.thrust_gf(&outcomes.frequencies_hz(), false),
            ),
            (
                "rigid".into(),
                outcomes.thrust_gf(&validation::sweep_frequencies_hz(), true),
            ),
            ("12.8 gf·(f/10.6)², the paper's proxy".into(), proxy),
            (
                format!("vehicle weight {weight:.1} g"),
                vec![(9.0, weight), (15.5, weight)],
            ),
        ],
        &[
            (
                "paper, measured (10.6 Hz)".into(),
                vec![(10.6, validation::MEASURED_THRUST_10_6_HZ_GF)],
            ),
            (
                "paper, computed flexible".into(),
                vec![
                    paper(validation::FLEXIBLE_THRUST_10_6_HZ_GF, 10.6),
                    paper(validation::FLEXIBLE_THRUST_14_HZ_GF, 14.0),
                ],
            ),
            (
                "paper, computed rigid".into(),
                vec![paper(validation::RIGID_THRUST_14_HZ_GF, 14.0)],
            ),
        ],
    );
    write_plot(&out_dir.join("validation-thrust.svg"), svg)?;
    draw_flexibility_gain(outcomes, out_dir)?;
    let thrust = |h: &History| h.thrust_gf.clone();
    let omega = |h: &History| h.tip_angular_velocity_rad_s.clone();
    let last_cycle = |rigid: bool, column: &dyn Fn(&History) -> Vec<f64>, filter: bool| {
        outcomes
            .find(validation::CLIMB_ONSET_HZ, rigid)
            .map_or(Vec::new(), |r| last_cycle_of(r, column(&r.history), filter))
    };
    let svg = flapsweep::plot::render_chart(
        "14 Hz: thrust over the last cycle, low-passed at 100 Hz",
        "t/T",
        "thrust (gf)",
        &[
            ("flexible".into(), last_cycle(false, &thrust, true)),
            ("rigid".into(), last_cycle(true, &thrust, true)),
        ],
        &[],
    );
    write_plot(&out_dir.join("validation-thrust-14hz.svg"), svg)?;
    let svg = flapsweep::plot::render_chart(
        "14 Hz: rod-tip angular velocity about the flapping axis",
        "t/T",
        "angular velocity (rad/s)",
        &[
            ("flexible".into(), last_cycle(false, &omega, false)),
            ("rigid".into(), last_cycle(true, &omega, false)),
        ],
        &[],
    );
    write_plot(&out_dir.join("validation-tip-omega-14hz.svg"), svg)
}

/// The flexibility gain (flexible over rigid thrust, less one) against frequency, with the
/// paper's band at 14 Hz and the least growth its trend is held to.
fn draw_flexibility_gain(outcomes: &Outcomes, out_dir: &Path) -> Result<()> {
    let gain: Vec<(f64, f64)> = validation::sweep_frequencies_hz()
        .into_iter()
        .chain([validation::CLIMB_ONSET_HZ])
        .filter_map(
            |f| match (outcomes.find(f, false), outcomes.find(f, true)) {
                (Some(a), Some(b)) => Some((
                    f,
                    100.0 * (a.summary.mean_thrust_gf / b.summary.mean_thrust_gf - 1.0),
                )),
                _ => None,
            },
        )
        .collect();
    let band = validation::FLEXIBLE_TO_RIGID_14_HZ;
    let at_14 = |ratio: f64| (validation::CLIMB_ONSET_HZ, 100.0 * (ratio - 1.0));
    let least_growth = gain.first().map_or(Vec::new(), |&(f, g)| {
        vec![(f, g), (13.5, g + 100.0 * validation::RATIO_GROWTH)]
    });
    let svg = flapsweep::plot::render_chart_with_legend(
        (
            "Flexibility gain (flexible over rigid thrust, less one) against frequency",
            "flapping frequency (Hz)",
            "flexibility gain (%)",
        ),
        &[
            ("model".into(), gain),
            (
                format!("paper's band at 14 Hz, {} ± {}", band.value, band.band),
                vec![at_14(band.value - band.band), at_14(band.value + band.band)],
            ),
            (
                "least growth the paper's trend is held to (+2 points, 9 to 13.5 Hz)".into(),
                least_growth,
            ),
        ],
        &[(
            "paper, 23.05/18.69 at 14 Hz".into(),
            vec![at_14(band.value)],
        )],
        flapsweep::plot::LegendPosition::LowerRight,
    );
    write_plot(&out_dir.join("validation-ratio.svg"), svg)
}

/// (t/T, value) over a run's last cycle, the values low-passed at the load cell's 100 Hz first
/// when `filter`.
fn last_cycle_of(r: &VehicleResult, values: Vec<f64>, filter: bool) -> Vec<(f64, f64)> {
    let h = &r.history;
    let n = r.design.steps_per_cycle;
    let len = h.t_s.len();
    let values = if filter {
        low_pass(
            &values,
            validation::LOAD_CELL_FILTER_HZ,
            r.design.time_step_s(),
        )
    } else {
        values
    };
    let t0 = h.t_s[len - n];
    (len - n..len)
        .map(|i| ((h.t_s[i] - t0) * r.design.frequency_hz, values[i]))
        .collect()
}

fn read_design(path: &Path) -> Result<Design> {
    let text = read_deck(path)?;
    Design::from_toml(&text).with_context(|| format!("in {}", path.display()))
}

/// One design point from the command line: the config with `--set` overrides, flown to periodic
/// steady state; the result as a table or JSON, the histories optionally as CSV.
fn simulate(args: &SimulateArgs) -> Result<()> {
    let base = read_design(&args.config)?;
    let mut overrides = serde_json::Map::new();
    for a in &args.overrides {
        let (name, value) = Design::parse_assignment(a).context("in --set")?;
        overrides.insert(name, value);
    }
    if args.rigid {
        overrides.insert("rigid_wing".into(), serde_json::Value::Bool(true));
    }
    let design = base.with_overrides(&overrides).context("in --set")?;
    let warm = match &args.warm_start {
        Some(path) => {
            let bytes =
                std::fs::read(path).with_context(|| format!("cannot read {}", path.display()))?;
            let state = flapsweep::vehicle::periodic::PeriodicState::from_bytes(&bytes)
                .with_context(|| format!("in --warm-start {}", path.display()))?;
            Some(state)
        }
        None => None,
    };
    let start = std::time::Instant::now();
    let quiet = args.quiet;
    let mut report = |p: flapsweep::vehicle::simulate::Progress| {
        if !quiet {
            eprintln!(
                "cycle {:>2}/{}: mean thrust {:.3} gf ({} steps)",
                p.cycle, p.max_cycles, p.mean_thrust_gf, p.steps
            );
        }
        true
    };
    let result =
        flapsweep::vehicle::simulate::simulate_from(&design, warm.as_ref(), &mut report, &|| false)
            .with_context(|| format!("simulating {}", args.config.display()))?;
    let wall = start.elapsed().as_secs_f64();
    if let Some(p) = &args.save_state {
        std::fs::write(p, result.end_state.to_bytes())
            .with_context(|| format!("cannot write {}", p.display()))?;
    }
    for w in &result.diagnostics.warnings {
        eprintln!("warning: {w}");
    }
    if let Some(p) = &args.history {
        let csv = history_csv(&result.history, design.time_step_s(), args.filter_hz);
        std::fs::write(p, csv).with_context(|| format!("cannot write {}", p.display()))?;
    }
    if args.json {
        let doc = serde_json::json!({
            "summary": result.summary,
            "diagnostics": result.diagnostics,
            "wall_time_s": wall,
            "design": result.design,
        });
        return write_results(
            None,
            serde_json::to_string_pretty(&doc).context("serialising results")?,
        );
    }
    write_summary_table(&design, &result, wall)
}

/// A run's histories as CSV, one row per step; the loads low-passed at `filter_hz` if given.
fn history_csv(h: &History, dt_s: f64, filter_hz: Option<f64>) -> String {
    let f = |v: &[f64]| match filter_hz {
        Some(fc) => low_pass(v, fc, dt_s),
        None => v.to_vec(),
    };
    let columns = [
        ("stroke_deg", f(&h.stroke_deg)),
        ("thrust_gf", f(&h.thrust_gf)),
        ("roll_nmm", f(&h.roll_nmm)),
        ("pitch_nmm", f(&h.pitch_nmm)),
        ("yaw_nmm", f(&h.yaw_nmm)),
        ("power_mw", f(&h.power_mw)),
        (
            "tip_angular_velocity_rad_s",
            h.tip_angular_velocity_rad_s.clone(),
        ),
        ("pitch_75_deg", h.pitch_75_deg.clone()),
        ("aoa_75_deg", h.aoa_75_deg.clone()),
        ("geometric_aoa_75_deg", h.geometric_aoa_75_deg.clone()),
        ("tip_displacement_mm", h.tip_displacement_mm.clone()),
        (
            "tip_bending_velocity_m_s",
            h.tip_bending_velocity_m_s.clone(),
        ),
    ];
    let mut csv = String::from("t_s");
    for (name, _) in &columns {
        csv.push(',');
        csv.push_str(name);
    }
    csv.push('\n');
    for (i, t) in h.t_s.iter().enumerate() {
        csv.push_str(&format!("{t:.6e}"));
        for (_, v) in &columns {
            csv.push_str(&format!(",{:.6e}", v[i]));
        }
        csv.push('\n');
    }
    csv
}

/// The design point's outputs and run statistics as an aligned table on standard output.
fn write_summary_table(design: &Design, result: &VehicleResult, wall_s: f64) -> Result<()> {
    let s = &result.summary;
    let d = &result.diagnostics;
    let periodic = match (d.periodic, d.warm_started) {
        (true, false) => "periodic",
        (true, true) => "periodic, warm start",
        (false, false) => "not periodic",
        (false, true) => "not periodic, warm start",
    };
    let rows = [
        ("mean thrust", format!("{:.3} gf", s.mean_thrust_gf)),
        (
            "mean moment roll / pitch / yaw",
            format!(
                "{:.4} / {:.4} / {:.4} N·mm",
                s.mean_moment_nmm.roll, s.mean_moment_nmm.pitch, s.mean_moment_nmm.yaw
            ),
        ),
        (
            "peak moment roll / pitch / yaw",
            format!(
                "{:.3} / {:.3} / {:.3} N·mm",
                s.peak_moment_nmm.roll, s.peak_moment_nmm.pitch, s.peak_moment_nmm.yaw
            ),
        ),
        ("aerodynamic power", format!("{:.2} mW", s.power_mw)),
        (
            "tip displacement",
            format!("{:.2} mm", s.tip_displacement_mm),
        ),
        (
            "passive pitch amplitude at 75 %",
            format!("{:.1}°", s.pitch_amplitude_deg),
        ),
        (
            "mid-stroke angle of attack at 75 %",
            format!(
                "{:.1}° effective, {:.1}° geometric",
                s.mid_stroke_aoa_deg, s.mid_stroke_geometric_aoa_deg
            ),
        ),
        (
            "tip bending velocity",
            format!("{:.2} m/s", s.tip_bending_velocity_m_s),
        ),
        (
            "vehicle mass (wings)",
            format!("{:.2} g ({:.3} g)", s.vehicle_mass_g, s.wing_mass_g),
        ),
        (
            "cycles, steps, Newton + chord iterations",
            format!(
                "{} ({periodic}), {}, {} + {}",
                d.cycles, d.steps, d.newton_iterations, d.chord_iterations
            ),
        ),
        ("wall time", format!("{wall_s:.2} s")),
    ];
    let mut out = std::io::stdout().lock();
    let rigid = if design.rigid_wing {
        " (rigid wing)"
    } else {
        ""
    };
    writeln!(out, "{} at {} Hz{rigid}", design.name, design.frequency_hz)?;
    for (k, v) in rows {
        writeln!(out, "  {k:<40} {v}")?;
    }
    Ok(())
}

fn solve(args: &SolveArgs) -> Result<()> {
    let path = &args.deck;
    let text = read_deck(path)?;
    let deck = Deck::parse(&text)
        .and_then(|d| d.build())
        .with_context(|| format!("in deck {}", path.display()))?;
    let mut progress = progress_printer(deck.title.clone(), args.quiet);
    let output = run_deck(&deck, Vec::new(), &mut progress)
        .with_context(|| format!("solving {}", path.display()))?;
    if let Some(p) = &args.plot {
        write_plot(p, flapsweep::plot::render(&output))?;
    }
    write_results(
        args.out.as_deref(),
        serde_json::to_string_pretty(&output).context("serialising results")?,
    )?;
    if !args.quiet {
        eprintln!(
            "{}: {} steps, {} Newton and {} chord iterations, {:.3} s",
            output.analysis,
            output.diagnostics.steps,
            output.diagnostics.newton_iterations,
            output.diagnostics.chord_iterations,
            output.diagnostics.wall_time_s
        );
    }
    Ok(())
}

fn section(args: &SectionArgs) -> Result<()> {
    let path = &args.deck;
    let text = read_deck(path)?;
    let deck = flapsweep::deck::section::SectionDeck::parse(&text)
        .with_context(|| format!("in deck {}", path.display()))?;
    let (case, model) = deck
        .build()
        .with_context(|| format!("in deck {}", path.display()))?;
    let label = if deck.title.is_empty() {
        "section".to_string()
    } else {
        deck.title.clone()
    };
    let mut progress = progress_printer(label, args.quiet);
    let history = flapsweep::aero::simulate::run(&case, model.as_ref(), &mut progress)
        .map_err(|e| anyhow::anyhow!(e))
        .with_context(|| format!("running {}", path.display()))?;
    if let Some(p) = &args.plot {
        write_plot(p, flapsweep::plot::render_section(&deck.title, &history))?;
    }
    write_results(
        args.out.as_deref(),
        serde_json::to_string(&history).context("serialising results")?,
    )
}

fn section_props(args: &SectionPropsArgs) -> Result<()> {
    use flapsweep::section::mesh_file::{read_mesh, read_vabs, write_vabs, FileSection};
    use flapsweep::section::{analyse, input::SectionInput, input::SectionReport, mesh::mesh};
    let path = &args.input;
    let text = read_deck(path)?;
    let context = || format!("in {}", path.display());
    let extension = path.extension().and_then(|e| e.to_str()).unwrap_or("");
    let format = args.format.unwrap_or(match extension {
        "toml" | "json" => SectionFormat::Shapes,
        "fsmesh" => SectionFormat::Mesh,
        _ => SectionFormat::Vabs,
    });
    let file_title = || {
        path.file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default()
    };
    let (title, mesh_size_m, mesh, materials) = match format {
        SectionFormat::Shapes => {
            let input = SectionInput::parse(&text).with_context(context)?;
            let (materials, regions) = input.build().with_context(context)?;
            let mesh = mesh(&regions).with_context(context)?;
            (input.title, Some(input.mesh_size_m), mesh, materials)
        }
        SectionFormat::Vabs | SectionFormat::Mesh => {
            let read = if format == SectionFormat::Vabs {
                read_vabs(&text)
            } else {
                read_mesh(&text)
            };
            let FileSection { mesh, materials } = read.with_context(context)?;
            (file_title(), None, mesh, materials)
        }
    };
    if let Some(out) = &args.write_vabs {
        std::fs::write(out, write_vabs(&mesh, &materials))
            .with_context(|| format!("cannot write {}", out.display()))?;
    }
    let properties = analyse(&mesh, &materials, faer::Par::Seq).with_context(context)?;
    if let Some(p) = &args.plot {
        let triangles: Vec<[(f64, f64); 3]> = mesh
            .elements
            .iter()
            .map(|e| [0, 1, 2].map(|k| (mesh.nodes[e.nodes[k]][0], mesh.nodes[e.nodes[k]][1])))
            .collect();
        let warping: Vec<f64> = mesh
            .elements
            .iter()
            .map(|e| {
                let sum: f64 = e
                    .nodes
                    .iter()
                    .map(|&k| properties.torsion_warping_m2[k])
                    .sum();
                sum / 6.0 * 1e6
            })
            .collect();
        let point = |c: [f64; 2]| (c[0], c[1]);
        let centres = [
            ("tension centre", point(properties.tension_centre_m)),
            ("shear centre", point(properties.shear_centre_m)),
            ("mass centre", point(properties.mass_centre_m)),
        ];
        let title = format!(
            "{}: torsion warping (mm² per unit twist), {} elements",
            if title.is_empty() { "section" } else { &title },
            mesh.elements.len()
        );
        write_plot(
            p,
            flapsweep::plot::render_section_mesh(&title, &triangles, &warping, &centres),
        )?;
    }
    let report = SectionReport::of(&title, mesh_size_m, &mesh, &properties);
    write_results(
        args.out.as_deref(),
        serde_json::to_string_pretty(&report).context("serialising the report")?,
    )
}

fn read_deck(path: &Path) -> Result<String> {
    std::fs::read_to_string(path).with_context(|| format!("cannot read deck {}", path.display()))
}

fn write_plot(path: &Path, svg: Result<String, String>) -> Result<()> {
    let svg = svg.map_err(|e| anyhow::anyhow!("drawing the plot: {e}"))?;
    std::fs::write(path, svg).with_context(|| format!("cannot write {}", path.display()))
}

/// Writes JSON to `out`, or to standard output.
fn write_results(out: Option<&Path>, json: String) -> Result<()> {
    match out {
        Some(p) => {
            std::fs::write(p, json + "\n").with_context(|| format!("cannot write {}", p.display()))
        }
        None => writeln!(std::io::stdout().lock(), "{json}").context("writing results"),
    }
}

/// Prints "label  NN%" on standard error every 5 %, unless quiet.
fn progress_printer(label: String, quiet: bool) -> impl FnMut(f64) {
    let mut last_percent = -1i64;
    move |fraction: f64| {
        if quiet {
            return;
        }
        let p = (fraction * 100.0).floor() as i64;
        if p != last_percent && p % 5 == 0 {
            last_percent = p;
            eprint!("\r{label} {p:>3}%");
            if p >= 100 {
                eprintln!();
            }
        }
    }
}
