//! The runs the cost model is fitted to: a database's finished runs, or the bench's
//! committed figures.

use std::path::PathBuf;

use oddflow_runner::{Flow, Model, Scene};

use super::{CostSample, StoredRuns};
use crate::error::OrchestratorError;
use crate::store::{DbStore, StoreResult};

/// CPU seconds per strain measured by the bench (`docs/bench/cpu_per_strain.csv`, from
/// the tables of docs/bench/bench.md and docs/bench/events/cost.md, and revision 5's scaling
/// section, docs/bench/scaling_revision5.csv).
const BENCH_CSV: &str = include_str!("../../../../docs/bench/cpu_per_strain.csv");

/// The bench's figures as samples.
pub fn bench_samples() -> Vec<CostSample> {
    csv::ReaderBuilder::new()
        .flexible(true)
        .from_reader(BENCH_CSV.as_bytes())
        .records()
        .filter_map(|record| {
            let f = record.ok()?;
            Some(CostSample {
                model: f.get(0)?.parse::<Model>().ok()?,
                flow: f.get(1)?.parse::<Flow>().ok()?,
                phi: f.get(2)?.parse().ok()?,
                particles: f.get(3)?.parse().ok()?,
                revision: f.get(4)?.parse().ok()?,
                cpu_per_strain: f.get(5)?.parse().ok()?,
            })
        })
        .collect()
}

/// Finished runs whose result came from one uninterrupted attempt (a resumed attempt's
/// wall time covers only its part): the scene, wall seconds and strain reached.
const RUNS_SQL: &str =
    "SELECT j.scene, r.wall_seconds, r.strain FROM results r JOIN jobs j ON j.id = r.job_id
     WHERE NOT EXISTS (SELECT 1 FROM attempts a WHERE a.job_id = r.job_id AND a.resumed = 1)
     ORDER BY r.job_id";

/// The finished runs of every campaign in `store`, as cost samples (wall seconds of a
/// one-thread job taken as its CPU seconds).
pub async fn stored_samples(store: &DbStore) -> StoreResult<StoredRuns> {
    let location = store.location();
    let rows: Vec<(String, f64, f64)> = match store {
        DbStore::Sqlite(s) => sqlx::query_as(RUNS_SQL).fetch_all(s.pool()).await,
        DbStore::Postgres(p) => sqlx::query_as(RUNS_SQL).fetch_all(p.pool()).await,
    }
    .map_err(|cause| OrchestratorError::Database {
        path: PathBuf::from(&location),
        context: "reading finished runs for the cost estimate",
        cause,
    })?;
    let samples = rows
        .iter()
        .filter(|(_, wall, strain)| *wall > 0.0 && *strain > 0.0)
        .filter_map(|(scene, wall, strain)| {
            let s = Scene::from_stored_json(scene).ok()?;
            Some(CostSample {
                model: s.model,
                flow: s.flow,
                phi: s.phi,
                particles: s.particles,
                revision: s.numerics.latest_part_revision(),
                cpu_per_strain: wall / strain,
            })
        })
        .collect();
    Ok(StoredRuns { location, samples })
}
