//! The `flapsweep` command line: runs model decks and (later) the sweep service.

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
    }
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
    let deck = flapsweep::section_deck::SectionDeck::parse(&text)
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
