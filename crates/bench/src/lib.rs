//! `oddflow bench`: run time against error, scaling with N, the saving of each skipped
//! piece of work, the comparison with the reference code's figures, threads, stability
//! and store claims. Prints tables and writes CSV, Markdown and figures (SVG and PNG)
//! under the output directory (default target/bench). Timings live here, never in
//! pass/fail tests; speeds are compared as ratios measured in the same run.
//!
//! One module per section; [`sections`] is the table of their names. Shared: scenes
//! ([`scenes`]), runs timed in this process ([`timed`]) or in a child process
//! ([`subprocess`]), statistics ([`stats`]) and figures ([`figure`]).

mod claims;
mod figure;
mod front;
mod reference;
mod scaling;
mod scenes;
pub mod sections;
mod seeds;
mod skips;
mod stability;
pub mod stats;
mod subprocess;
mod table_csv;
mod threads;
mod timed;

use clap::Args;
use std::path::PathBuf;

pub use sections::{SECTIONS, Section};

/// Flags of `oddflow bench`.
#[derive(Args, Debug)]
pub struct BenchArgs {
    /// Smaller systems, fewer settings and shorter runs (minutes instead of an hour).
    #[arg(long)]
    pub quick: bool,
    /// Output directory.
    #[arg(long, default_value = "target/bench")]
    pub out: PathBuf,
    /// Sections to run (comma separated).
    #[arg(long, value_delimiter = ',', default_values_t = Section::defaults())]
    pub sections: Vec<Section>,
    /// Particle numbers of the scaling section (comma separated; default by mode).
    #[arg(long, value_delimiter = ',')]
    pub sizes: Vec<usize>,
    /// Times each scaling run is repeated; the fastest repeat is reported, with the
    /// spread (default: 3 full, 1 quick).
    #[arg(long)]
    pub repeat: Option<usize>,
    /// Restrict the cost–error front to these scenes (comma separated, as
    /// model-flow-φ, e.g. smooth-shear-0.7); default: every scene of the mode.
    #[arg(long, value_delimiter = ',')]
    pub scenes: Vec<String>,
    /// Strain of each cost–error run (default: 10 full, 6 quick).
    #[arg(long)]
    pub front_strain: Option<f64>,
    /// Step sizes d_max of the cost–error front (comma separated; default by mode).
    #[arg(long, value_delimiter = ',')]
    pub d_values: Vec<f64>,
    /// Database of the `claims` section: a postgres:// URL or a SQLite path (default: a
    /// fresh SQLite file in the output directory). Its campaigns are named bench-claims-*.
    #[arg(long)]
    pub db: Option<String>,
    /// Build the front's tables from these logged runs (front_runs.csv files of earlier
    /// benches, comma separated) instead of running it.
    #[arg(long, value_delimiter = ',')]
    pub front_runs: Vec<PathBuf>,
}

/// Runs one section and returns its Markdown.
fn section(args: &BenchArgs, section: Section) -> anyhow::Result<String> {
    match section {
        Section::Reference => reference::section(args),
        Section::Skips => skips::section(args),
        Section::Scaling => scaling::section(args),
        Section::Threads => threads::section(args),
        Section::Front => front::section(args),
        Section::Seeds => seeds::section(args),
        Section::Stability => stability::section(args.quick, &args.out),
        Section::Long => stability::long_section(args.quick, &args.out),
        Section::Claims => claims::section(args.db.as_deref(), &args.out, args.quick),
    }
}

/// Runs `oddflow bench`: the sections in the order given, each printed and appended to
/// `bench.md` as soon as it ends.
pub fn main(args: BenchArgs) -> anyhow::Result<()> {
    std::fs::create_dir_all(&args.out)?;
    let mut md = format!(
        "# oddflow benchmarks ({})\n\n",
        if args.quick { "quick" } else { "full" }
    );
    let path = args.out.join("bench.md");
    for &s in &args.sections {
        let text = section(&args, s)?;
        println!("{text}");
        md.push_str(&text);
        md.push('\n');
        std::fs::write(&path, &md)?;
    }
    println!("wrote {}", path.display());
    Ok(())
}
