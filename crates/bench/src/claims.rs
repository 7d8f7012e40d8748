//! Section `claims`: how many job claims per second the store sustains, with 1,
//! 4 and 16 concurrent claimers in this process (each its own owner and connection),
//! each claim followed by the commit of a (stand-in) result, as a worker does.

use anyhow::Context as _;
use std::fmt::Write as _;
use std::path::Path;
use std::sync::Arc;
use std::time::{Duration, Instant};

use oddflow_orchestrator::{
    Campaign, DbStore, Owner, PgOptions, Store, StoreOptions, fake_result, is_postgres_url,
};

/// Jobs of the campaign drained at each concurrency level (quick: a quarter).
const JOBS: usize = 3200;

/// Runs the section on `db` (a fresh SQLite file in `out` when `None`).
pub(crate) fn section(db: Option<&str>, out: &Path, quick: bool) -> anyhow::Result<String> {
    let default = crate::Section::Claims.file(out, ".sqlite");
    if db.is_none() {
        let _ = std::fs::remove_file(&default);
    }
    let db = db.map_or_else(|| default.to_string_lossy().into_owned(), str::to_owned);
    let levels: &[usize] = if quick { &[1, 4] } else { &[1, 4, 16] };
    let jobs = if quick { JOBS / 4 } else { JOBS };
    let rt = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
        .context("starting the async runtime")?;
    let mut md = format!(
        "## Claims per second ({})\n\n\
         Each claimer loops claim → commit of a stand-in result (one transaction each, as a \
         worker does at the end of a job) until a fresh campaign of {jobs} jobs is drained; \
         claim latency is the claim call alone. One process, one connection per claimer.\n\n\
         | claimers | jobs | wall s | claim+commit cycles/s | claim latency mean ms | p95 ms |\n\
         |---|---|---|---|---|---|\n",
        if is_postgres_url(&db) {
            "PostgreSQL"
        } else {
            "SQLite"
        },
    );
    for &claimers in levels {
        let (jobs, wall, latencies) = rt.block_on(run_level(&db, claimers, jobs))?;
        let mut sorted = latencies.clone();
        sorted.sort_by(|a, b| a.total_cmp(b));
        let mean = sorted.iter().sum::<f64>() / sorted.len().max(1) as f64;
        let p95 = sorted
            .get((sorted.len() as f64 * 0.95) as usize)
            .copied()
            .unwrap_or(f64::NAN);
        writeln!(
            md,
            "| {claimers} | {jobs} | {wall:.2} | {:.0} | {:.2} | {:.2} |",
            jobs as f64 / wall,
            mean * 1e3,
            p95 * 1e3
        )?;
    }
    Ok(md)
}

/// One concurrency level: registers a campaign of about `jobs` jobs and drains it.
/// Returns (jobs, wall seconds, claim latencies in seconds).
async fn run_level(
    db: &str,
    claimers: usize,
    jobs: usize,
) -> anyhow::Result<(usize, f64, Vec<f64>)> {
    let name = format!("bench-claims-{}-{claimers}", std::process::id());
    // The smoke grid has 32 jobs per seed.
    let seeds = jobs.div_ceil(32);
    let seed_list: Vec<String> = (1..=seeds).map(|s| s.to_string()).collect();
    let text = format!(
        "name = \"{name}\"\nsymmetry = \"simulate\"\nparticles = 60\nstrain = 1.0\naverage_from = 0.5\n\
         [grid]\nmodels = [\"smooth\", \"gear\", \"ratchet-cw\", \"ratchet-ccw\"]\n\
         flows = [\"shear\", \"extension\"]\nphi = [0.4, 0.7]\nrates = [1, -1]\nseeds = [{}]\n",
        seed_list.join(", ")
    );
    let campaign = Campaign::from_toml(&text, Path::new("bench-claims.toml"))?;
    let pg = PgOptions {
        max_connections: claimers as u32 + 1,
        ..PgOptions::default()
    };
    let store = Arc::new(DbStore::open(db, &StoreOptions::default(), &pg).await?);
    let jobs = store.register(&campaign, None).await?.jobs;
    let t0 = Instant::now();
    let mut tasks = Vec::new();
    for k in 0..claimers {
        let (store, name) = (store.clone(), name.clone());
        tasks.push(tokio::spawn(async move {
            let owner = Owner {
                host: format!("bench-claimer-{k}"),
                pid: std::process::id(),
                start: k as u64 + 1,
            };
            let mut latencies = Vec::new();
            loop {
                let t = Instant::now();
                let Some(job) = store.claim(&name, &owner, "bench").await? else {
                    break;
                };
                latencies.push(t.elapsed().as_secs_f64());
                store
                    .complete(&job, &owner, &fake_result(&job.scene))
                    .await?;
            }
            anyhow::Ok(latencies)
        }));
    }
    let mut latencies = Vec::new();
    for t in tasks {
        latencies.extend(t.await??);
    }
    let wall = t0.elapsed().max(Duration::from_micros(1)).as_secs_f64();
    store.close().await;
    anyhow::ensure!(
        latencies.len() == jobs,
        "claimed {} of {jobs} jobs",
        latencies.len()
    );
    Ok((jobs, wall, latencies))
}
