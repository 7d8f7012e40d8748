//! Helpers: fresh databases under the target directory, small campaigns, and finishing
//! jobs with chosen results.

use std::path::{Path, PathBuf};

use oddflow_orchestrator::{
    Campaign, ClaimedJob, Owner, SqliteStore, Store, StoreOptions, fake_result,
};
use oddflow_runner::{RunResult, Scene};

/// A fresh, empty directory for one test; returns the database path inside it.
pub fn temp_db(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("orchestrator-{name}"));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir.join("db.sqlite")
}

/// Opens (creating) a database with default options.
pub async fn open(db: &Path) -> SqliteStore {
    SqliteStore::open(db, &StoreOptions::default())
        .await
        .unwrap()
}

/// A campaign from TOML text with a small grid.
pub fn campaign(
    name: &str,
    models: &str,
    flows: &str,
    rates: &str,
    seeds: &str,
    extra: &str,
) -> Campaign {
    let text = format!(
        "name = \"{name}\"\nparticles = 60\nstrain = 1.0\naverage_from = 0.5\n{extra}\n\
         [grid]\nmodels = [{models}]\nflows = [{flows}]\nphi = [0.5]\nrates = [{rates}]\nseeds = [{seeds}]\n"
    );
    Campaign::from_toml(&text, Path::new("test.toml")).unwrap()
}

/// Claims every pending job of the campaign and completes it with `f(scene)`.
pub async fn finish_all(
    store: &SqliteStore,
    campaign: &str,
    f: impl Fn(&Scene) -> RunResult,
) -> Vec<ClaimedJob> {
    let owner = Owner::current();
    let mut done = Vec::new();
    while let Some(job) = store.claim(campaign, &owner, "test/w0").await.unwrap() {
        assert!(store.complete(&job, &owner, &f(&job.scene)).await.unwrap());
        done.push(job);
    }
    done
}

/// A result with the given η and λ (N1 and Ψ1 consistent with λ in shear), the rest fake.
pub fn result_with(scene: &Scene, eta: f64, lambda: f64) -> RunResult {
    let mut r = fake_result(scene);
    let sign = scene.rate_sign();
    r.eta = eta;
    r.lambda = lambda;
    r.lambda_over_eta = lambda / eta;
    r.theta = 0.5 * lambda.atan2(eta);
    if r.n1.is_some() {
        r.n1 = Some(2.0 * sign * lambda);
        r.psi1 = Some(2.0 * sign * lambda);
    }
    r
}

/// Scalar query helper.
pub async fn scalar_i64(store: &SqliteStore, sql: &'static str) -> i64 {
    sqlx::query_scalar(sql)
        .fetch_one(store.pool())
        .await
        .unwrap()
}
