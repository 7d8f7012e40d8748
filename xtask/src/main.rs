//! `cargo xtask`: project tasks as plain Rust (the cargo-xtask pattern). It only spawns
//! cargo and never links the simulation: the `xtask` alias builds it in the dev profile,
//! while the campaign runs the release build of `oddflow`.
//!
//! - `cargo xtask campaign FILE [--db PATH] [--workers K] [--retry-failed] ...`
//!   runs `cargo run --release -p oddflow -- campaign FILE ...`.
//! - `cargo xtask results [...]` and `cargo xtask status [...]` do the same for those
//!   subcommands.
//! - `cargo xtask report [--db PATH] [--campaign C] [--out DIR] ...` runs
//!   `cargo run --release -p oddflow -- report ...` (figures, tables, trend checks).
//! - `cargo xtask bench [--quick] [--out DIR] [--sections ...] [--sizes ...] [--scenes ...]` runs
//!   `cargo run --release -p oddflow -- bench ...` (tables, CSV and figures under target/bench).

use std::process::{Command, ExitCode};

const USAGE: &str = "usage: cargo xtask <task> [args...]

tasks:
  campaign FILE [--db PATH] [--workers K] [--retry-failed]
                 run a campaign with the release build (oddflow campaign --help for all flags)
  results [--db PATH] [--campaign C] [--flow F] [--quantity Q] [--view V] [--format table|csv|json]
                 print aggregate results
  status [--db PATH] [--campaign C]
                 show job counts and an ETA
  report [--db PATH] [--campaign C] [--out DIR] [--no-snapshots]
                 write report.md/html, figures and tables (oddflow report --help for all flags)
  bench [--quick] [--out DIR] [--sections S,...] [--sizes N,...] [--repeat K]
                 [--scenes model-flow-phi,...] [--front-strain S] [--d-values D,...]
                 benchmarks: cost against error, scaling, skipped work, stability
                 (oddflow bench --help lists the sections)";

fn main() -> ExitCode {
    let mut args = std::env::args().skip(1);
    let Some(task) = args.next() else {
        eprintln!("{USAGE}");
        return ExitCode::FAILURE;
    };
    let rest: Vec<String> = args.collect();
    match task.as_str() {
        "campaign" | "results" | "status" | "report" | "bench" => oddflow(&task, &rest),
        "help" | "-h" | "--help" => {
            println!("{USAGE}");
            ExitCode::SUCCESS
        }
        other => {
            eprintln!("xtask: unknown task {other:?}\n\n{USAGE}");
            ExitCode::FAILURE
        }
    }
}

/// Runs `cargo run --release -p oddflow -- <subcommand> <args>` and passes its exit code on.
fn oddflow(subcommand: &str, args: &[String]) -> ExitCode {
    let cargo = std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into());
    let status = Command::new(cargo)
        .args([
            "run",
            "--release",
            "--quiet",
            "-p",
            "oddflow",
            "--",
            subcommand,
        ])
        .args(args)
        .status();
    match status {
        Ok(s) if s.success() => ExitCode::SUCCESS,
        Ok(s) => {
            eprintln!("xtask: oddflow {subcommand} exited with {s}");
            ExitCode::from(
                s.code()
                    .and_then(|c| u8::try_from(c).ok())
                    .filter(|&c| c != 0)
                    .unwrap_or(1),
            )
        }
        Err(e) => {
            eprintln!("xtask: cannot start cargo: {e}");
            ExitCode::FAILURE
        }
    }
}
