//! `oddflow`: one run of a scene (`oddflow run`), campaigns (`oddflow campaign`), their
//! results and status. Errors are printed with their whole chain and a non-zero exit code.

mod campaign_cmd;
mod cluster_cmd;
mod error_line;
mod estimate_cmd;
mod init;
mod interrupt;
mod length;
mod numerics_flags;
mod progress;
mod rerun_cmd;
mod run_cmd;
mod run_dir;
mod run_exec;
mod run_summary;
mod setup;
mod snapshots;

use clap::{Parser, Subcommand};

/// Rheology of dense suspensions of chiral (ratchet) particles.
#[derive(Parser, Debug)]
#[command(name = "oddflow", version = oddflow_orchestrator::BUILD, about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Run one scene and print its steady-state summary.
    #[command(allow_negative_numbers = true)]
    Run(run_cmd::RunArgs),
    /// Run a stored job again from its stored scene, with full outputs, and say whether it
    /// reproduced the stored numbers.
    #[command(allow_negative_numbers = true)]
    Rerun(rerun_cmd::RerunArgs),
    /// Benchmarks: cost against error, scaling, skipped work, reference comparison.
    #[command(allow_negative_numbers = true)]
    Bench(oddflow_bench::BenchArgs),
    // Campaign orchestration (campaign_cmd.rs).
    /// Run every job of a campaign file (resumable), then print its summary.
    #[command(allow_negative_numbers = true)]
    Campaign(campaign_cmd::CampaignArgs),
    /// Print aggregate results of a database (table, csv or json).
    #[command(allow_negative_numbers = true)]
    Results(campaign_cmd::ResultsArgs),
    /// Show job counts, failures and an ETA per campaign.
    #[command(allow_negative_numbers = true)]
    Status(campaign_cmd::StatusArgs),
    /// Write the report: figures, tables and the paper's trends checked against the data.
    #[command(allow_negative_numbers = true)]
    Report(oddflow_report::cli::ReportArgs),
    /// Serve registered campaigns from a shared database until no job is left.
    #[command(allow_negative_numbers = true)]
    Worker(cluster_cmd::WorkerArgs),
    /// Copy campaigns between databases (SQLite and PostgreSQL, either way), bit for bit.
    #[command(allow_negative_numbers = true)]
    Export(cluster_cmd::ExportArgs),
    /// Register a campaign and write (or submit) a Slurm job array of workers.
    #[command(allow_negative_numbers = true)]
    Slurm(cluster_cmd::SlurmArgs),
}

fn init_tracing() {
    use std::io::IsTerminal;
    let filter = tracing_subscriber::EnvFilter::try_from_env("ODDFLOW_LOG")
        .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new("info"));
    tracing_subscriber::fmt()
        .with_env_filter(filter)
        .with_writer(std::io::stderr)
        .with_ansi(std::io::stderr().is_terminal())
        .with_target(false)
        .init();
}

fn main() -> std::process::ExitCode {
    init_tracing();
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Run(args) => run_cmd::main(args),
        Command::Rerun(args) => rerun_cmd::main(args),
        Command::Bench(args) => oddflow_bench::main(args),
        Command::Campaign(args) => campaign_cmd::main_campaign(args),
        Command::Results(args) => campaign_cmd::main_results(args),
        Command::Status(args) => campaign_cmd::main_status(args),
        Command::Report(args) => oddflow_report::cli::main(args).map_err(Into::into),
        Command::Worker(args) => cluster_cmd::main_worker(args),
        Command::Export(args) => cluster_cmd::main_export(args),
        Command::Slurm(args) => cluster_cmd::main_slurm(args),
    };
    match result {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) if e.is::<interrupt::Stopped>() => {
            let code = e.downcast_ref::<interrupt::Stopped>().map_or(1, |s| s.code);
            eprintln!("{e}");
            std::process::ExitCode::from(code)
        }
        Err(e) => {
            eprintln!("error: {}", error_line::error_line(&e));
            std::process::ExitCode::FAILURE
        }
    }
}
