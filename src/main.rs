//! The `flapsweep` command line: runs model decks, 2D sections and vehicle designs, and serves
//! the sweep service.

use std::io::Write;
use std::path::PathBuf;

use anyhow::{Context, Result};
use clap::{Parser, Subcommand};

use flapsweep::deck::Deck;
use flapsweep::run::run_deck;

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
    Solve {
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
    },
    /// Run a rigid 2D section through prescribed pitch and plunge (unsteady aerodynamics) and write
    /// its load histories as JSON.
    Section {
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
    },
    /// Simulate a vehicle design in hover to periodic steady state and report cycle-averaged
    /// thrust, control moments, power and the wing's deformation.
    Simulate {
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
        /// Do not print progress on standard error.
        #[arg(long)]
        quiet: bool,
    },
    /// Run the seed vehicle through the paper's validation cases (the 9–13.5 Hz sweep, flexible and
    /// rigid; the 12.5–15.5 Hz climb study; 14 Hz histories), print the table and draw the
    /// figures of docs/validation.md.
    Validate {
        /// The vehicle config.
        #[arg(long, default_value = "configs/vehicles/seed.toml")]
        config: PathBuf,
        /// Where the SVG figures go.
        #[arg(long, default_value = "docs/figures")]
        out_dir: PathBuf,
        /// Worker threads for the independent runs.
        #[arg(long, default_value_t = 2)]
        threads: usize,
    },
    /// Serve the sweep API and run its worker pool (configs/server.toml, then FLAPSWEEP_*
    /// variables, then these flags).
    Serve {
        /// Address to listen on [default: 127.0.0.1:8080].
        #[arg(long, env = "FLAPSWEEP_BIND", value_name = "ADDR:PORT")]
        bind: Option<String>,
        /// sqlite://PATH (created and migrated at start) or postgres://… [default: sqlite://flapsweep.db].
        #[arg(long, env = "FLAPSWEEP_DATABASE", value_name = "URL")]
        database: Option<String>,
        /// Points solved at once [default: cores − 1].
        #[arg(long, env = "FLAPSWEEP_WORKERS")]
        workers: Option<usize>,
        /// The server configuration file.
        #[arg(long, env = "FLAPSWEEP_CONFIG", default_value = "configs/server.toml")]
        config: PathBuf,
    },
}

fn main() {
    if let Err(err) = run() {
        eprintln!("error: {err:#}");
        std::process::exit(1);
    }
}

fn run() -> Result<()> {
    let cli = Cli::parse();
    match cli.command {
        Command::Solve {
            deck,
            out,
            plot,
            quiet,
        } => solve(&deck, out.as_deref(), plot.as_deref(), quiet),
        Command::Section {
            deck,
            out,
            plot,
            quiet,
        } => section(&deck, out.as_deref(), plot.as_deref(), quiet),
        Command::Simulate {
            config,
            overrides,
            rigid,
            json,
            history,
            filter_hz,
            quiet,
        } => simulate(
            &config,
            &overrides,
            rigid,
            json,
            history.as_deref(),
            filter_hz,
            quiet,
        ),
        Command::Validate {
            config,
            out_dir,
            threads,
        } => validate(&config, &out_dir, threads),
        Command::Serve {
            bind,
            database,
            workers,
            config,
        } => serve(bind, database, workers, &config),
    }
}

fn serve(
    bind: Option<String>,
    database: Option<String>,
    workers: Option<usize>,
    config: &std::path::Path,
) -> Result<()> {
    use flapsweep::service::{self, worker::FsiSolver, Overrides, ServerConfig};
    tracing_subscriber::fmt()
        .with_env_filter(
            tracing_subscriber::EnvFilter::try_from_default_env()
                .unwrap_or_else(|_| "flapsweep=info,tower_http=warn".into()),
        )
        .with_writer(std::io::stderr)
        .init();
    // The token comes from the file or the environment only: a flag would show in `ps`.
    let overrides = Overrides {
        bind,
        database,
        workers,
        api_token: std::env::var("FLAPSWEEP_API_TOKEN").ok(),
    };
    let explicit = std::env::var_os("FLAPSWEEP_CONFIG").is_some()
        || config != std::path::Path::new("configs/server.toml");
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

/// The paper's validation cases for a vehicle config (docs/validation.md).
fn validate(config: &std::path::Path, out_dir: &std::path::Path, threads: usize) -> Result<()> {
    use flapsweep::vehicle::design::Design;
    use flapsweep::vehicle::simulate::{low_pass, simulate, VehicleResult};
    let text = read_deck(config)?;
    let base = Design::from_toml(&text).with_context(|| format!("in {}", config.display()))?;
    // physics.md Gaps 13: the 12 sweep frequencies; §12: the climb study.
    let sweep: Vec<f64> = (0..12).map(|i| 9.0 + 4.5 * i as f64 / 11.0).collect();
    let climb: Vec<f64> = (0..7).map(|i| 12.5 + 0.5 * i as f64).collect();
    let mut jobs: Vec<(f64, bool)> = sweep
        .iter()
        .flat_map(|&f| [(f, false), (f, true)])
        .collect();
    jobs.extend(climb.iter().map(|&f| (f, false)));
    jobs.push((14.0, false));
    jobs.push((14.0, true));
    jobs.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
    jobs.dedup();
    let design_for = |(f, rigid): (f64, bool)| -> Result<Design> {
        let mut o = serde_json::Map::new();
        o.insert("frequency_hz".into(), f.into());
        o.insert("rigid_wing".into(), rigid.into());
        base.with_overrides(&o).context("validation design")
    };
    let next = std::sync::atomic::AtomicUsize::new(0);
    let results = std::sync::Mutex::new(Vec::<((f64, bool), Result<VehicleResult, String>)>::new());
    std::thread::scope(|scope| {
        for _ in 0..threads.max(1) {
            scope.spawn(|| loop {
                let i = next.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                let Some(&job) = jobs.get(i) else { break };
                let outcome = design_for(job).map_err(|e| format!("{e:#}")).and_then(|d| {
                    simulate(&d, &mut |_| true, &|| false).map_err(|e| e.to_string())
                });
                eprintln!(
                    "{:>5.2} Hz {:<8} {}",
                    job.0,
                    if job.1 { "rigid" } else { "flexible" },
                    match &outcome {
                        Ok(r) => format!("{:.3} gf", r.summary.mean_thrust_gf),
                        Err(e) => format!("failed: {e}"),
                    }
                );
                if let Ok(mut all) = results.lock() {
                    all.push((job, outcome));
                }
            });
        }
    });
    let results = results
        .into_inner()
        .map_err(|_| anyhow::anyhow!("a validation worker panicked"))?;
    let find = |f: f64, rigid: bool| {
        results
            .iter()
            .find(|((g, r), _)| (g - f).abs() < 1e-9 && *r == rigid)
            .and_then(|(_, o)| o.as_ref().ok())
    };
    let thrust = |freqs: &[f64], rigid: bool| -> Vec<(f64, f64)> {
        freqs
            .iter()
            .filter_map(|&f| find(f, rigid).map(|r| (f, r.summary.mean_thrust_gf)))
            .collect()
    };
    let mut out = std::io::stdout().lock();
    writeln!(
        out,
        "| f (Hz) | flexible (gf) | rigid (gf) | flexible/rigid | periodic (flex, rigid) |"
    )?;
    writeln!(out, "|---|---|---|---|---|")?;
    let mut all_freqs: Vec<f64> = jobs.iter().map(|j| j.0).collect();
    all_freqs.dedup_by(|a, b| (*a - *b).abs() < 1e-9);
    for &f in &all_freqs {
        let cell = |r: Option<&VehicleResult>| {
            r.map_or("–".to_string(), |r| {
                format!("{:.2}", r.summary.mean_thrust_gf)
            })
        };
        let (fl, ri) = (find(f, false), find(f, true));
        let ratio = match (fl, ri) {
            (Some(a), Some(b)) => {
                format!("{:.3}", a.summary.mean_thrust_gf / b.summary.mean_thrust_gf)
            }
            _ => "–".into(),
        };
        let periodic = |r: Option<&VehicleResult>| {
            r.map_or("–", |r| if r.diagnostics.periodic { "yes" } else { "no" })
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
    std::fs::create_dir_all(out_dir)
        .with_context(|| format!("cannot create {}", out_dir.display()))?;
    let weight = base.body_mass_g() + find(14.0, false).map_or(0.0, |r| r.summary.wing_mass_g);
    let proxy: Vec<(f64, f64)> = (0..=40)
        .map(|i| {
            let f = 9.0 + 6.5 * i as f64 / 40.0;
            (f, 12.8 * (f / 10.6).powi(2))
        })
        .collect();
    let svg = flapsweep::plot::render_chart(
        "Mean thrust against flapping frequency",
        "flapping frequency (Hz)",
        "mean thrust (gf)",
        &[
            ("flexible (sweep and climb)".into(), {
                let mut v = thrust(&all_freqs, false);
                v.sort_by(|a, b| a.0.total_cmp(&b.0));
                v
            }),
            ("rigid".into(), thrust(&sweep, true)),
            ("12.8 gf·(f/10.6)², the paper's proxy".into(), proxy),
            (
                format!("vehicle weight {weight:.1} g"),
                vec![(9.0, weight), (15.5, weight)],
            ),
        ],
        &[
            ("paper, measured (10.6 Hz)".into(), vec![(10.6, 12.8)]),
            (
                "paper, computed flexible".into(),
                vec![(10.6, 12.5), (14.0, 23.05)],
            ),
            ("paper, computed rigid".into(), vec![(14.0, 18.69)]),
        ],
    );
    write_plot(&out_dir.join("validation-thrust.svg"), svg)?;
    let history = |rigid: bool,
                   column: fn(&flapsweep::vehicle::simulate::History) -> &Vec<f64>,
                   filter: bool| {
        find(14.0, rigid).map_or(Vec::new(), |r| {
            let h = &r.history;
            let n = r.design.steps_per_cycle;
            let len = h.t_s.len();
            let dt = r.design.time_step_s();
            let values = if filter {
                low_pass(column(h), 100.0, dt)
            } else {
                column(h).clone()
            };
            let t0 = h.t_s[len - n];
            (len - n..len)
                .map(|i| ((h.t_s[i] - t0) * r.design.frequency_hz, values[i]))
                .collect()
        })
    };
    let svg = flapsweep::plot::render_chart(
        "14 Hz: thrust over the last cycle, low-passed at 100 Hz",
        "t/T",
        "thrust (gf)",
        &[
            ("flexible".into(), history(false, |h| &h.thrust_gf, true)),
            ("rigid".into(), history(true, |h| &h.thrust_gf, true)),
        ],
        &[],
    );
    write_plot(&out_dir.join("validation-thrust-14hz.svg"), svg)?;
    let svg = flapsweep::plot::render_chart(
        "14 Hz: rod-tip angular velocity about the flapping axis",
        "t/T",
        "angular velocity (rad/s)",
        &[
            (
                "flexible".into(),
                history(false, |h| &h.tip_angular_velocity_rad_s, false),
            ),
            (
                "rigid".into(),
                history(true, |h| &h.tip_angular_velocity_rad_s, false),
            ),
        ],
        &[],
    );
    write_plot(&out_dir.join("validation-tip-omega-14hz.svg"), svg)?;
    let failed = results.iter().filter(|(_, o)| o.is_err()).count();
    if failed > 0 {
        anyhow::bail!("{failed} validation runs failed");
    }
    Ok(())
}

fn simulate(
    path: &std::path::Path,
    assignments: &[String],
    rigid: bool,
    json: bool,
    history_path: Option<&std::path::Path>,
    filter_hz: Option<f64>,
    quiet: bool,
) -> Result<()> {
    use flapsweep::vehicle::design::Design;
    let text = read_deck(path)?;
    let base = Design::from_toml(&text).with_context(|| format!("in {}", path.display()))?;
    let mut overrides = serde_json::Map::new();
    for a in assignments {
        let (name, value) = Design::parse_assignment(a).context("in --set")?;
        overrides.insert(name, value);
    }
    if rigid {
        overrides.insert("rigid_wing".into(), serde_json::Value::Bool(true));
    }
    let design = base.with_overrides(&overrides).context("in --set")?;
    let start = std::time::Instant::now();
    let mut report = |p: flapsweep::vehicle::simulate::Progress| {
        if !quiet {
            eprintln!(
                "cycle {:>2}/{}: mean thrust {:.3} gf ({} steps)",
                p.cycle, p.max_cycles, p.mean_thrust_gf, p.steps
            );
        }
        true
    };
    let result = flapsweep::vehicle::simulate::simulate(&design, &mut report, &|| false)
        .with_context(|| format!("simulating {}", path.display()))?;
    let wall = start.elapsed().as_secs_f64();
    for w in &result.diagnostics.warnings {
        eprintln!("warning: {w}");
    }
    if let Some(p) = history_path {
        let h = &result.history;
        let dt = design.time_step_s();
        let f = |v: &[f64]| match filter_hz {
            Some(fc) => flapsweep::vehicle::simulate::low_pass(v, fc, dt),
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
        std::fs::write(p, csv).with_context(|| format!("cannot write {}", p.display()))?;
    }
    if json {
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
    let s = &result.summary;
    let d = &result.diagnostics;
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
            format!("{:.1}°", s.mid_stroke_aoa_deg),
        ),
        (
            "vehicle mass (wings)",
            format!("{:.2} g ({:.3} g)", s.vehicle_mass_g, s.wing_mass_g),
        ),
        (
            "cycles, steps, Newton + chord iterations",
            format!(
                "{} ({}), {}, {} + {}",
                d.cycles,
                if d.periodic {
                    "periodic"
                } else {
                    "not periodic"
                },
                d.steps,
                d.newton_iterations,
                d.chord_iterations
            ),
        ),
        ("wall time", format!("{wall:.2} s")),
    ];
    let mut out = std::io::stdout().lock();
    writeln!(
        out,
        "{} at {} Hz{}",
        design.name,
        design.frequency_hz,
        if design.rigid_wing {
            " (rigid wing)"
        } else {
            ""
        }
    )?;
    for (k, v) in rows {
        writeln!(out, "  {k:<40} {v}")?;
    }
    Ok(())
}

fn solve(
    path: &std::path::Path,
    out: Option<&std::path::Path>,
    plot: Option<&std::path::Path>,
    quiet: bool,
) -> Result<()> {
    let text = read_deck(path)?;
    let deck = Deck::parse(&text)
        .and_then(|d| d.build())
        .with_context(|| format!("in deck {}", path.display()))?;
    let mut progress = progress_printer(deck.title.clone(), quiet);
    let output = run_deck(&deck, Vec::new(), &mut progress)
        .with_context(|| format!("solving {}", path.display()))?;
    if let Some(p) = plot {
        write_plot(p, flapsweep::plot::render(&output))?;
    }
    write_results(
        out,
        serde_json::to_string_pretty(&output).context("serialising results")?,
    )?;
    if !quiet {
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

fn section(
    path: &std::path::Path,
    out: Option<&std::path::Path>,
    plot: Option<&std::path::Path>,
    quiet: bool,
) -> Result<()> {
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
    let mut progress = progress_printer(label, quiet);
    let history = flapsweep::aero::simulate::run(&case, model.as_ref(), &mut progress)
        .map_err(|e| anyhow::anyhow!(e))
        .with_context(|| format!("running {}", path.display()))?;
    if let Some(p) = plot {
        write_plot(p, flapsweep::plot::render_section(&deck.title, &history))?;
    }
    write_results(
        out,
        serde_json::to_string(&history).context("serialising results")?,
    )
}

fn read_deck(path: &std::path::Path) -> Result<String> {
    std::fs::read_to_string(path).with_context(|| format!("cannot read deck {}", path.display()))
}

fn write_plot(path: &std::path::Path, svg: Result<String, String>) -> Result<()> {
    let svg = svg.map_err(|e| anyhow::anyhow!("drawing the plot: {e}"))?;
    std::fs::write(path, svg).with_context(|| format!("cannot write {}", path.display()))
}

/// Writes JSON to `out`, or to standard output.
fn write_results(out: Option<&std::path::Path>, json: String) -> Result<()> {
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
