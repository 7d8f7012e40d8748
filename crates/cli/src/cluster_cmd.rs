//! Campaigns beyond one machine: `oddflow worker` serves a registered campaign from a
//! shared database, `oddflow export` copies campaigns between stores, and `oddflow
//! slurm` writes (and submits) an sbatch job array of workers.

use std::fmt::Write as _;
use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::AtomicBool;
use std::time::Duration;

use anyhow::{Context, bail};
use clap::Args;
use oddflow_orchestrator::{Campaign, RunnerOptions, is_postgres_url, redact, run_worker};

use crate::campaign_cmd::{JOBS_INTERRUPTED, ProgressMode, check_cores, engine, reporter};
use crate::interrupt::spawn_interrupt_handler;
use crate::setup::{open, open_to_read, positive_seconds, runtime, seconds};

/// Flags of `oddflow worker`.
#[derive(Args, Debug)]
pub(crate) struct WorkerArgs {
    /// Database shared by the workers: `postgres://user@host[:port]/db` (credentials from
    /// the URL, PGPASSWORD or ~/.pgpass), or a SQLite file on this host.
    #[arg(long)]
    db: String,
    /// Only this campaign [default: every campaign with work left, in name order].
    #[arg(long)]
    campaign: Option<String>,
    /// Jobs this worker runs at the same time (one core each).
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u16).range(1..))]
    slots: u16,
    /// Threads of each job (the results are the same bits for any count).
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u16).range(1..))]
    threads_per_job: u16,
    /// Allow slots × threads-per-job above this host's cores.
    #[arg(long)]
    oversubscribe: bool,
    /// Checkpoint directory; on several hosts it must be one that every host sees
    /// [default: as for `oddflow campaign`].
    #[arg(long)]
    checkpoints: Option<PathBuf>,
    /// Seconds without heartbeat after which another host's job is re-queued.
    #[arg(long, default_value_t = 300.0)]
    lease_timeout: f64,
    /// Seconds between heartbeats (and between polls while lingering).
    #[arg(long, default_value_t = 5.0)]
    heartbeat: f64,
    /// Seconds a database that is down or unreachable is waited for before giving up.
    #[arg(long, default_value_t = 600.0)]
    db_retry: f64,
    /// Deadline of one database operation (seconds).
    #[arg(long, default_value_t = 30.0)]
    op_timeout: f64,
    /// Exit as soon as nothing is pending, instead of waiting while other workers still
    /// run jobs (a job whose worker dies is then left for a later worker).
    #[arg(long)]
    no_linger: bool,
    /// Progress display.
    #[arg(long, value_enum, default_value_t = ProgressMode::Plain)]
    progress: ProgressMode,
}

/// `oddflow worker`: claims and runs jobs until none is left.
pub(crate) fn main_worker(args: WorkerArgs) -> anyhow::Result<()> {
    // Every flag is checked before the database is touched.
    let lease_timeout = positive_seconds("lease-timeout", args.lease_timeout)?;
    let heartbeat = positive_seconds("heartbeat", args.heartbeat)?;
    let db_retry = seconds("db-retry", args.db_retry)?;
    positive_seconds("op-timeout", args.op_timeout)?;
    anyhow::ensure!(
        heartbeat < lease_timeout,
        "--heartbeat = {} s, --lease-timeout = {} s: allowed: heartbeat < lease timeout",
        args.heartbeat,
        args.lease_timeout
    );
    check_cores(
        "slots",
        usize::from(args.slots),
        usize::from(args.threads_per_job),
        args.oversubscribe,
    )?;
    runtime()?.block_on(async {
        let store = Arc::new(open(&args.db, args.op_timeout, false).await?);
        let stop = Arc::new(AtomicBool::new(false));
        spawn_interrupt_handler(stop.clone(), JOBS_INTERRUPTED);
        let slots = usize::from(args.slots);
        let mut opts = RunnerOptions::for_database(std::path::Path::new(&args.db));
        opts.checkpoint_dir = args
            .checkpoints
            .clone()
            .unwrap_or_else(|| store.default_checkpoints());
        opts.workers = slots;
        opts.threads_per_job = usize::from(args.threads_per_job);
        opts.engine = engine();
        opts.lease_timeout = lease_timeout;
        opts.heartbeat_every = heartbeat;
        opts.db_retry = db_retry;
        opts.linger = !args.no_linger;
        tracing::info!(
            "worker on {}: {slots} slot(s), checkpoints in {}",
            store.location(),
            opts.checkpoint_dir.display()
        );
        let report = run_worker(
            store.clone(),
            args.campaign.as_deref(),
            opts,
            stop,
            reporter(args.progress, slots),
        )
        .await?;
        store.close().await;
        tracing::info!(
            "worker done: {} jobs finished, {} failed, {} re-queued from dead workers",
            report.completed,
            report.failed,
            report.requeued
        );
        if report.interrupted {
            bail!("interrupted: running jobs were checkpointed and are pending again");
        }
        Ok(())
    })
}

/// Flags of `oddflow export`.
#[derive(Args, Debug)]
pub(crate) struct ExportArgs {
    /// Source: a SQLite file or a `postgres://` URL.
    #[arg(long)]
    db: String,
    /// Destination: a SQLite file (created if missing) or a `postgres://` URL.
    #[arg(long)]
    to: String,
    /// Only this campaign [default: all].
    #[arg(long)]
    campaign: Option<String>,
    /// Overwrite campaigns already in the destination (their rows there are deleted
    /// first, in the same transaction).
    #[arg(long)]
    replace: bool,
}

/// `oddflow export`: copies campaigns between stores, bit for bit.
pub(crate) fn main_export(args: ExportArgs) -> anyhow::Result<()> {
    anyhow::ensure!(
        args.db != args.to,
        "--db and --to are the same database; allowed: two different ones"
    );
    runtime()?.block_on(async {
        let from = open_to_read(&args.db, 30.0).await?;
        let to = open(&args.to, 30.0, true).await?;
        let dump = from.dump(args.campaign.as_deref()).await?;
        to.load(&dump, args.replace).await?;
        let counts: Vec<String> = dump
            .counts()
            .iter()
            .map(|(t, n)| format!("{n} {t}"))
            .collect();
        println!(
            "exported {} campaign(s) ({}) from {} to {}: {}",
            dump.campaigns.len(),
            dump.campaigns.join(", "),
            from.location(),
            to.location(),
            counts.join(", ")
        );
        from.close().await;
        to.close().await;
        Ok(())
    })
}

/// Flags of `oddflow slurm`.
#[derive(Args, Debug)]
pub(crate) struct SlurmArgs {
    /// Campaign file (TOML): registered in the database now, run by the array's workers.
    file: PathBuf,
    /// PostgreSQL URL that every node reaches. Put the password in ~/.pgpass or
    /// PGPASSWORD: the script never contains one.
    #[arg(long)]
    db: String,
    /// Array tasks (one worker each).
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..=100_000))]
    tasks: u32,
    /// CPUs per task; the worker runs this many jobs at once.
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u16).range(1..))]
    cpus_per_task: u16,
    /// Time limit per task, HH:MM:SS (or D-HH:MM:SS) [default: the cost estimate's wall
    /// time on tasks × cpus-per-task workers, at its upper end plus 10 %, rounded up to
    /// a quarter hour; see `oddflow campaign FILE --estimate`].
    #[arg(long)]
    time: Option<String>,
    /// Partition.
    #[arg(long)]
    partition: Option<String>,
    /// Checkpoint directory every node sees [default: results/checkpoints/<campaign>
    /// under the submission directory].
    #[arg(long)]
    checkpoints: Option<PathBuf>,
    /// Directory of the tasks' logs.
    #[arg(long, default_value = "results/slurm")]
    logs: PathBuf,
    /// Seconds without heartbeat after which a task's job is re-queued.
    #[arg(long, default_value_t = 300.0)]
    lease_timeout: f64,
    /// Seconds between heartbeats.
    #[arg(long, default_value_t = 5.0)]
    heartbeat: f64,
    /// Where to write the script [default: results/slurm/<campaign>.sbatch].
    #[arg(long)]
    out: Option<PathBuf>,
    /// The oddflow binary the tasks run [default: this one].
    #[arg(long)]
    binary: Option<PathBuf>,
    /// Extra environment for the tasks, NAME=VALUE (repeatable), e.g. ODDFLOW_HOST.
    #[arg(long = "env", value_name = "NAME=VALUE")]
    env: Vec<String>,
    /// Submit the script with sbatch.
    #[arg(long)]
    submit: bool,
}

/// `oddflow slurm`: registers the campaign, writes the sbatch script, optionally submits.
pub(crate) fn main_slurm(args: SlurmArgs) -> anyhow::Result<()> {
    let (lease, heartbeat) = check_slurm_flags(&args)?;
    let campaign = Campaign::load(&args.file)?;
    let cwd = std::env::current_dir().context("reading the working directory")?;
    let absolute = |p: &PathBuf| {
        if p.is_absolute() {
            p.clone()
        } else {
            cwd.join(p)
        }
    };
    let checkpoints = absolute(
        &args
            .checkpoints
            .clone()
            .unwrap_or_else(|| PathBuf::from("results/checkpoints").join(&campaign.name)),
    );
    let logs = absolute(&args.logs);
    let binary = match &args.binary {
        Some(b) => absolute(b),
        None => std::env::current_exe().context("locating the oddflow binary")?,
    };
    let out = absolute(&args.out.clone().unwrap_or_else(|| {
        PathBuf::from("results/slurm").join(format!("{}.sbatch", campaign.name))
    }));
    let workers = args.tasks as usize * usize::from(args.cpus_per_task);
    let time = runtime()?.block_on(async {
        let store = open(&args.db, 30.0, true).await?;
        crate::campaign_cmd::register(&store, &campaign, &args.file).await?;
        let time =
            crate::estimate_cmd::slurm_time_limit(args.time.as_deref(), &campaign, &store, workers)
                .await;
        store.close().await;
        time
    })?;
    let script = sbatch_script(&SbatchSpec {
        campaign: &campaign.name,
        db: &args.db,
        tasks: args.tasks,
        cpus: args.cpus_per_task,
        time: &time,
        partition: args.partition.as_deref(),
        checkpoints: &checkpoints,
        logs: &logs,
        binary: &binary,
        lease,
        heartbeat,
        env: &args.env,
    })?;
    for dir in [&checkpoints, &logs] {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    }
    if let Some(dir) = out.parent() {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    }
    std::fs::write(&out, &script).with_context(|| format!("writing {}", out.display()))?;
    println!("wrote {}", out.display());
    if args.submit {
        submit(&out, &args)?;
    } else {
        println!("submit it with: sbatch {}", out.display());
    }
    Ok(())
}

/// The checks of `oddflow slurm`'s flags before anything is registered: a PostgreSQL URL,
/// a time limit Slurm reads, a heartbeat inside the lease, well-formed `--env`. Returns
/// the lease timeout and the heartbeat.
fn check_slurm_flags(
    args: &SlurmArgs,
) -> anyhow::Result<(std::time::Duration, std::time::Duration)> {
    anyhow::ensure!(
        is_postgres_url(&args.db),
        "--db {}: allowed: a postgres:// URL that every node reaches (a SQLite file cannot be shared by nodes)",
        redact(&args.db)
    );
    args.time.as_deref().map(check_time).transpose()?;
    let lease = positive_seconds("lease-timeout", args.lease_timeout)?;
    let heartbeat = positive_seconds("heartbeat", args.heartbeat)?;
    anyhow::ensure!(
        heartbeat < lease,
        "--heartbeat = {} s, --lease-timeout = {} s: allowed: heartbeat < lease timeout",
        args.heartbeat,
        args.lease_timeout
    );
    for e in &args.env {
        anyhow::ensure!(
            e.split_once('=')
                .is_some_and(|(k, _)| !k.is_empty()
                    && k.chars().all(|c| c.is_ascii_alphanumeric() || c == '_')),
            "--env {e:?}: allowed: NAME=VALUE with NAME of letters, digits and _"
        );
    }
    Ok((lease, heartbeat))
}

/// Submits the written script `out` with sbatch and says how to watch it.
fn submit(out: &std::path::Path, args: &SlurmArgs) -> anyhow::Result<()> {
    let output = std::process::Command::new("sbatch")
        .arg("--parsable")
        .arg(&out)
        .output()
        .context("running sbatch (is Slurm installed and on PATH?)")?;
    anyhow::ensure!(
        output.status.success(),
        "sbatch failed: {}",
        String::from_utf8_lossy(&output.stderr).trim()
    );
    println!(
        "submitted job array {} ({} tasks); watch it with `oddflow status --db {}` and `squeue`",
        String::from_utf8_lossy(&output.stdout).trim(),
        args.tasks,
        redact(&args.db)
    );
    Ok(())
}

fn check_time(t: &str) -> anyhow::Result<()> {
    let (days, hms) = match t.split_once('-') {
        Some((d, rest)) => (Some(d), rest),
        None => (None, t),
    };
    let parts: Vec<&str> = hms.split(':').collect();
    let digits = |s: &str| !s.is_empty() && s.len() <= 2 && s.chars().all(|c| c.is_ascii_digit());
    let ok = parts.len() == 3
        && parts.iter().all(|p| digits(p))
        && parts[1].parse::<u32>().is_ok_and(|m| m < 60)
        && parts[2].parse::<u32>().is_ok_and(|s| s < 60)
        && days
            .is_none_or(|d| !d.is_empty() && d.len() <= 3 && d.chars().all(|c| c.is_ascii_digit()))
        && t != "00:00:00";
    anyhow::ensure!(
        ok,
        "--time {t:?}: allowed: HH:MM:SS or D-HH:MM:SS, more than zero"
    );
    Ok(())
}

struct SbatchSpec<'a> {
    campaign: &'a str,
    db: &'a str,
    tasks: u32,
    cpus: u16,
    time: &'a str,
    partition: Option<&'a str>,
    checkpoints: &'a std::path::Path,
    logs: &'a std::path::Path,
    binary: &'a std::path::Path,
    lease: Duration,
    heartbeat: Duration,
    env: &'a [String],
}

/// Single-quotes a value for the shell.
fn quote(s: &str) -> String {
    format!("'{}'", s.replace('\'', "'\\''"))
}

/// The sbatch script: one worker per array task, `exec`ed so that Slurm's SIGTERM at
/// the time limit (or on `scancel`) reaches the worker, which checkpoints its jobs and
/// gives them back before SIGKILL follows (KillWait, 30 s by default). The database URL
/// appears without its password: the tasks read it from ~/.pgpass or PGPASSWORD.
fn sbatch_script(s: &SbatchSpec) -> anyhow::Result<String> {
    let db = redact(s.db);
    let query = s.db.split_once('?').map(|(_, q)| q);
    // Keep URL parameters (sslmode...) that carry no secret.
    let params: Vec<&str> = query
        .into_iter()
        .flat_map(|q| q.split('&'))
        .filter(|kv| {
            let k = kv.split('=').next().unwrap_or("").to_ascii_lowercase();
            !k.is_empty()
                && k != "password"
                && !k.contains("pass")
                && !k.starts_with("ssl-key")
                && k != "sslkey"
        })
        .collect();
    let url = if params.is_empty() {
        db
    } else {
        format!("{db}?{}", params.join("&"))
    };
    let mut o = String::new();
    let name: String = s
        .campaign
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' || c == '_' {
                c
            } else {
                '_'
            }
        })
        .collect();
    writeln!(o, "#!/bin/bash")?;
    writeln!(
        o,
        "# oddflow workers for campaign {name}: one worker per array task."
    )?;
    writeln!(
        o,
        "# The database password comes from ~/.pgpass or PGPASSWORD, never from this file."
    )?;
    writeln!(o, "#SBATCH --job-name=oddflow-{name}")?;
    writeln!(o, "#SBATCH --array=1-{}", s.tasks)?;
    writeln!(o, "#SBATCH --ntasks=1")?;
    writeln!(o, "#SBATCH --cpus-per-task={}", s.cpus)?;
    writeln!(o, "#SBATCH --time={}", s.time)?;
    if let Some(p) = s.partition {
        writeln!(o, "#SBATCH --partition={p}")?;
    }
    writeln!(o, "#SBATCH --output={}/%A_%a.out", s.logs.display())?;
    writeln!(o, "set -euo pipefail")?;
    for e in s.env {
        let (k, v) = e.split_once('=').unwrap_or((e, ""));
        writeln!(o, "export {k}={}", quote(v))?;
    }
    writeln!(
        o,
        "# exec: the worker itself receives Slurm's SIGTERM and checkpoints."
    )?;
    writeln!(
        o,
        "exec {} worker --db {} --campaign {} --slots \"${{SLURM_CPUS_PER_TASK:-{}}}\" --checkpoints {} --lease-timeout {} --heartbeat {}",
        quote(&s.binary.display().to_string()),
        quote(&url),
        quote(s.campaign),
        s.cpus,
        quote(&s.checkpoints.display().to_string()),
        s.lease.as_secs_f64(),
        s.heartbeat.as_secs_f64(),
    )?;
    Ok(o)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn spec<'a>(db: &'a str, env: &'a [String]) -> SbatchSpec<'a> {
        SbatchSpec {
            campaign: "smoke",
            db,
            tasks: 4,
            cpus: 2,
            time: "01:00:00",
            partition: Some("debug"),
            checkpoints: std::path::Path::new("/shared/ckpt"),
            logs: std::path::Path::new("/shared/logs"),
            binary: std::path::Path::new("/opt/oddflow"),
            lease: Duration::from_secs(60),
            heartbeat: Duration::from_secs(5),
            env,
        }
    }

    #[test]
    fn the_script_execs_the_worker_and_holds_no_password() {
        let env = vec!["ODDFLOW_HOST=node".to_string()];
        let s = sbatch_script(&spec(
            "postgres://alice:hunter2@db:5432/jobs?sslmode=require&password=hunter2",
            &env,
        ))
        .unwrap();
        assert!(!s.contains("hunter2"), "{s}");
        assert!(
            s.contains("postgres://alice@db:5432/jobs?sslmode=require"),
            "{s}"
        );
        assert!(s.contains("#SBATCH --array=1-4"));
        assert!(s.contains("#SBATCH --cpus-per-task=2"));
        assert!(s.contains("#SBATCH --partition=debug"));
        let last = s.lines().last().unwrap();
        assert!(
            last.starts_with("exec '/opt/oddflow' worker --db "),
            "{last}"
        );
        assert!(last.contains("--lease-timeout 60 --heartbeat 5"));
        assert!(s.contains("export ODDFLOW_HOST='node'"));
    }

    #[test]
    fn time_limits_are_checked() {
        for ok in ["01:00:00", "2-00:30:00", "00:00:30"] {
            assert!(check_time(ok).is_ok(), "{ok}");
        }
        for bad in [
            "1:00",
            "-01:00:00",
            "00:61:00",
            "00:00:00",
            "ab:cd:ef",
            "1-",
        ] {
            assert!(check_time(bad).is_err(), "{bad}");
        }
    }
}
