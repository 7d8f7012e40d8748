//! The SQLite store: idempotent registration, revisions, atomic claims, owner-checked
//! completion, stale leases, and the errors for a newer schema and a locked database.

use std::path::Path;
use std::time::Duration;

use oddflow_orchestrator::{
    OrchestratorError, Owner, SqliteStore, Store, StoreOptions, fake_result,
};

use crate::common::{campaign, finish_all, open, scalar_i64, temp_db};

#[tokio::test]
async fn registration_is_idempotent() {
    let db = temp_db("store-idempotent");
    let store = open(&db).await;
    let c = campaign("rev", r#""smooth", "gear""#, r#""shear""#, "1", "1, 2", "");
    let first = store.register(&c, None).await.unwrap();
    assert_eq!((first.jobs, first.inserted), (4, 4));
    let again = store.register(&c, None).await.unwrap();
    assert_eq!((again.inserted, &again.revision), (0, &first.revision));
}

#[tokio::test]
async fn a_new_revision_reuses_finished_jobs_and_keeps_old_results_out_of_its_views() {
    let db = temp_db("store-revisions");
    let store = open(&db).await;
    let c = campaign("rev", r#""smooth", "gear""#, r#""shear""#, "1", "1, 2", "");
    let first = store.register(&c, None).await.unwrap();
    finish_all(&store, "rev", fake_result).await;

    // One more seed: a new revision that reuses the four finished jobs.
    let more = campaign(
        "rev",
        r#""smooth", "gear""#,
        r#""shear""#,
        "1",
        "1, 2, 3",
        "",
    );
    let r = store.register(&more, None).await.unwrap();
    assert_eq!((r.jobs, r.inserted), (6, 2));
    assert_ne!(r.revision, first.revision);
    assert_eq!(finish_all(&store, "rev", fake_result).await.len(), 2);

    // A changed parameter: all jobs new, old results untouched, views show only the new set.
    let changed = campaign(
        "rev",
        r#""smooth", "gear""#,
        r#""shear""#,
        "1",
        "1, 2, 3",
        "[numerics]\nd_max = 1e-3",
    );
    let r = store.register(&changed, None).await.unwrap();
    assert_eq!(r.inserted, 6);
    assert_eq!(scalar_i64(&store, "SELECT COUNT(*) FROM results").await, 6);
    let status = store.status(Some("rev")).await.unwrap();
    assert_eq!(
        (status[0].jobs, status[0].done, status[0].pending),
        (6, 0, 6)
    );
    let n: i64 = scalar_i64(
        &store,
        "SELECT COUNT(*) FROM aggregates WHERE campaign = 'rev'",
    )
    .await;
    assert_eq!(
        n, 0,
        "aggregates of the new revision must not include old results"
    );
}

#[tokio::test]
async fn concurrent_claims_never_share_a_job() {
    let db = temp_db("store-claims");
    let store = std::sync::Arc::new(open(&db).await);
    let c = campaign(
        "race",
        r#""smooth", "gear""#,
        r#""shear""#,
        "1, -1",
        "1",
        "",
    );
    store.register(&c, None).await.unwrap();
    let mut tasks = Vec::new();
    for i in 0..8 {
        let store = store.clone();
        tasks.push(tokio::spawn(async move {
            store
                .claim("race", &Owner::current(), &format!("t/w{i}"))
                .await
                .unwrap()
        }));
    }
    let mut ids = Vec::new();
    for t in tasks {
        if let Some(job) = t.await.unwrap() {
            ids.push(job.id);
        }
    }
    ids.sort();
    let n = ids.len();
    ids.dedup();
    assert_eq!((n, ids.len()), (4, 4));
    assert_eq!(scalar_i64(&store, "SELECT COUNT(*) FROM attempts").await, 4);
}

#[tokio::test]
async fn a_requeued_job_cannot_be_completed_by_its_old_owner() {
    let db = temp_db("store-stale");
    let store = open(&db).await;
    let c = campaign("stale", r#""smooth""#, r#""shear""#, "1", "1", "");
    store.register(&c, None).await.unwrap();
    let me = Owner::current();
    // A dead process on this host (no such pid) held the job.
    let ghost = Owner {
        host: me.host.clone(),
        pid: u32::MAX - 7,
        start: 12345,
    };
    let job = store
        .claim("stale", &ghost, "ghost/w0")
        .await
        .unwrap()
        .unwrap();
    let leases = store.leases().await.unwrap();
    assert_eq!(leases.len(), 1);
    assert!(me.is_stale(
        &leases[0],
        oddflow_orchestrator_now(),
        Duration::from_secs(3600)
    ));
    assert!(store.requeue(&leases[0]).await.unwrap());
    assert!(
        !store.requeue(&leases[0]).await.unwrap(),
        "requeue must be conditional"
    );
    assert!(
        !store
            .complete(&job, &ghost, &fake_result(&job.scene))
            .await
            .unwrap()
    );
    assert_eq!(scalar_i64(&store, "SELECT COUNT(*) FROM results").await, 0);
    let outcome: String = sqlx::query_scalar("SELECT outcome FROM attempts")
        .fetch_one(store.pool())
        .await
        .unwrap();
    assert_eq!(outcome, "abandoned");
    // The live owner finishes it: attempt 2, one completion.
    assert_eq!(finish_all(&store, "stale", fake_result).await[0].attempt, 2);
    assert_eq!(scalar_i64(&store, "SELECT completions FROM jobs").await, 1);
}

fn oddflow_orchestrator_now() -> f64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .unwrap()
        .as_secs_f64()
}

#[tokio::test]
async fn a_database_from_a_newer_schema_is_refused() {
    let db = temp_db("store-newer");
    let store = open(&db).await;
    sqlx::query(
        "INSERT INTO _sqlx_migrations (version, description, success, checksum, execution_time)
         VALUES (29990101000000, 'from the future', 1, x'00', 0)",
    )
    .execute(store.pool())
    .await
    .unwrap();
    store.close().await;
    let err = SqliteStore::open(&db, &StoreOptions::default())
        .await
        .unwrap_err();
    assert!(
        matches!(
            err,
            OrchestratorError::SchemaTooNew {
                applied: 29990101000000,
                ..
            }
        ),
        "{err}"
    );
    assert!(err.to_string().contains("newer"), "{err}");
}

#[tokio::test]
async fn a_locked_database_gives_a_clear_error() {
    let db = temp_db("store-locked");
    let store = open(&db).await;
    let c = campaign("lock", r#""smooth""#, r#""shear""#, "1", "1", "");
    // Another connection (standing in for another process) holds the write lock.
    let mut holder = store.pool().acquire().await.unwrap();
    sqlx::query("BEGIN EXCLUSIVE")
        .execute(&mut *holder)
        .await
        .unwrap();
    let opts = StoreOptions {
        busy_timeout: Duration::from_millis(200),
        create: false,
        read_only: false,
    };
    let other = SqliteStore::open(&db, &opts).await.unwrap();
    let err = other.register(&c, None).await.unwrap_err();
    assert!(matches!(err, OrchestratorError::Locked { .. }), "{err}");
    assert!(
        err.to_string().contains("locked by another process"),
        "{err}"
    );
    sqlx::query("ROLLBACK").execute(&mut *holder).await.unwrap();
    drop(holder);
    other.register(&c, None).await.unwrap();
}

#[tokio::test]
async fn read_only_commands_do_not_create_a_database() {
    let db = temp_db("store-missing");
    let opts = StoreOptions {
        create: false,
        ..StoreOptions::default()
    };
    let err = SqliteStore::open(&db, &opts).await.unwrap_err();
    assert!(matches!(err, OrchestratorError::NoDatabase { .. }), "{err}");
    assert!(!db.exists());
}

#[tokio::test]
async fn campaigns_queued_before_numerics_revision_two_stay_queryable_and_labelled_old() {
    let db = temp_db("store-numerics-revision");
    let store = open(&db).await;
    let c = campaign("old", r#""ratchet-cw""#, r#""shear""#, "1", "1, 2", "");
    store.register(&c, None).await.unwrap();
    finish_all(&store, "old", fake_result).await;
    // what a store written before revision 2 holds: scenes without numerics.events
    sqlx::query("UPDATE jobs SET scene = json_remove(scene, '$.numerics.events', '$.numerics.relaxation', '$.numerics.step_control')")
        .execute(store.pool())
        .await
        .unwrap();
    let status = store.status(Some("old")).await.unwrap();
    assert_eq!(status[0].numerics, "1 (old)");
    assert_eq!(status[0].done, 2, "old results stay queryable");
    let n = scalar_i64(
        &store,
        "SELECT COUNT(*) FROM aggregates WHERE campaign = 'old'",
    )
    .await;
    assert!(n > 0);
}

#[tokio::test]
async fn a_database_that_applied_the_views_before_their_comment_change_still_opens() {
    // the checksum a database records for the views migration as shipped before its
    // comments were reworded (SHA-384 of that text, as stored in every such database)
    let old = "0DC37E773B2F481A553A9FA21CFC4C521B893A166A382B7A379FF074EA9FB48E0F989749B17CF32491C2E91DD27EDB27";
    let old: Vec<u8> = (0..old.len() / 2)
        .map(|k| u8::from_str_radix(&old[2 * k..2 * k + 2], 16).unwrap())
        .collect();
    let db = temp_db("store-comment-revision");
    let store = open(&db).await;
    let c = campaign("kept", r#""smooth""#, r#""shear""#, "1", "1", "");
    store.register(&c, None).await.unwrap();
    let current: Vec<u8> =
        sqlx::query_scalar("SELECT checksum FROM _sqlx_migrations WHERE version = 20251213000001")
            .fetch_one(store.pool())
            .await
            .unwrap();
    assert_ne!(current, old, "the comments have changed since");
    sqlx::query("UPDATE _sqlx_migrations SET checksum = ? WHERE version = 20251213000001")
        .bind(&old)
        .execute(store.pool())
        .await
        .unwrap();
    store.close().await;
    // reopened read-write: the old checksum is accepted and replaced, nothing is lost
    let store = open(&db).await;
    let after: Vec<u8> =
        sqlx::query_scalar("SELECT checksum FROM _sqlx_migrations WHERE version = 20251213000001")
            .fetch_one(store.pool())
            .await
            .unwrap();
    assert_eq!(after, current);
    assert_eq!(scalar_i64(&store, "SELECT COUNT(*) FROM jobs").await, 1);
    store.close().await;
    // any other checksum is still refused
    let store = open(&db).await;
    sqlx::query("UPDATE _sqlx_migrations SET checksum = X'00' WHERE version = 20251213000001")
        .execute(store.pool())
        .await
        .unwrap();
    store.close().await;
    assert!(
        SqliteStore::open(&db, &StoreOptions::default())
            .await
            .is_err()
    );
}

#[tokio::test]
async fn old_results_read_back_with_no_series_and_steady_unknown() {
    // a database written before the steady state was measured: the committed paper500
    // campaign, copied, its aggregates counted before the store migrates it
    let shipped =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../docs/results/paper500/paper500.sqlite");
    let db = temp_db("store-steady-migration");
    std::fs::copy(&shipped, &db).unwrap();
    let count = |sql: &'static str| {
        let db = db.clone();
        async move {
            let pool = sqlx::SqlitePool::connect(&format!("sqlite://{}", db.display()))
                .await
                .unwrap();
            let n: i64 = sqlx::query_scalar(sql).fetch_one(&pool).await.unwrap();
            pool.close().await;
            n
        }
    };
    let before_results = count("SELECT COUNT(*) FROM results").await;
    let before_aggregates = count("SELECT COUNT(*) FROM aggregates").await;
    let before_sum: f64 = {
        let pool = sqlx::SqlitePool::connect(&format!("sqlite://{}", db.display()))
            .await
            .unwrap();
        let v = sqlx::query_scalar("SELECT TOTAL(mean) FROM aggregates")
            .fetch_one(&pool)
            .await
            .unwrap();
        pool.close().await;
        v
    };
    assert!(before_results > 0);
    let store = open(&db).await;
    assert_eq!(
        scalar_i64(&store, "SELECT COUNT(*) FROM results").await,
        before_results
    );
    assert_eq!(scalar_i64(&store, "SELECT COUNT(*) FROM series").await, 0);
    assert_eq!(
        scalar_i64(&store, "SELECT COUNT(*) FROM results WHERE steady IS NULL").await,
        before_results
    );
    assert_eq!(
        scalar_i64(
            &store,
            "SELECT COUNT(*) FROM steady_state WHERE steady = 'unknown'"
        )
        .await,
        scalar_i64(&store, "SELECT COUNT(*) FROM steady_state").await
    );
    // unknown steadiness is kept: the aggregates are those of before, bit for bit
    assert_eq!(
        scalar_i64(&store, "SELECT COUNT(*) FROM aggregates").await,
        before_aggregates
    );
    let after_sum: f64 = sqlx::query_scalar("SELECT TOTAL(mean) FROM aggregates")
        .fetch_one(store.pool())
        .await
        .unwrap();
    assert_eq!(after_sum.to_bits(), before_sum.to_bits());
    let status = store.status(Some("paper500")).await.unwrap();
    assert_eq!(status[0].steady_unknown, status[0].done);
    assert!(status[0].unsteady.is_empty());
    let some_job: String = sqlx::query_scalar("SELECT job_id FROM results LIMIT 1")
        .fetch_one(store.pool())
        .await
        .unwrap();
    assert_eq!(store.series(&some_job).await.unwrap(), None);
    let text = oddflow_orchestrator::text::status(&status);
    assert!(text.contains("steady state unknown in paper500"), "{text}");
}

#[tokio::test]
async fn runs_that_are_not_steady_are_kept_flagged_and_left_out_of_the_averages() {
    let db = temp_db("store-unsteady");
    let store = open(&db).await;
    let seeds = format!("1, 2, {}", oddflow_orchestrator::FAKE_UNSTEADY_SEED);
    let c = campaign("uns", r#""smooth""#, r#""shear""#, "1", &seeds, "");
    store.register(&c, None).await.unwrap();
    let jobs = finish_all(&store, "uns", fake_result).await;
    assert_eq!(jobs.len(), 3);
    let status = store.status(Some("uns")).await.unwrap();
    assert_eq!(status[0].done, 3);
    assert_eq!(status[0].unsteady.len(), 1, "{:?}", status[0].unsteady);
    assert!(
        status[0].unsteady[0].0.contains("seed=667"),
        "{:?}",
        status[0].unsteady
    );
    assert_eq!(status[0].steady_unknown, 0);
    let text = oddflow_orchestrator::text::status(&status);
    assert!(
        text.contains("not steady in uns (left out of the averages)"),
        "{text}"
    );
    // the aggregate is over the two steady seeds only, and equals their mean
    let n = scalar_i64(
        &store,
        "SELECT n FROM aggregates WHERE campaign = 'uns' AND quantity = 'eta'",
    )
    .await;
    assert_eq!(n, 2);
    let steady_eta: Vec<f64> = jobs
        .iter()
        .filter(|j| j.scene.seed != oddflow_orchestrator::FAKE_UNSTEADY_SEED)
        .map(|j| fake_result(&j.scene).eta)
        .collect();
    let mean: f64 = sqlx::query_scalar(
        "SELECT mean FROM aggregates WHERE campaign = 'uns' AND quantity = 'eta'",
    )
    .fetch_one(store.pool())
    .await
    .unwrap();
    assert!((mean - 0.5 * (steady_eta[0] + steady_eta[1])).abs() < 1e-12);
    assert_eq!(
        scalar_i64(
            &store,
            "SELECT COUNT(*) FROM steady_state WHERE steady = 'no'"
        )
        .await,
        1
    );
    // every job's series is stored and reads back bit for bit
    for job in &jobs {
        let (scene, format, blob) = store.series(&job.id).await.unwrap().expect("series");
        assert_eq!(format, 1);
        assert!(scene.contains("\"seed\""));
        let back = oddflow_runner::TimeSeries::decode(&blob).unwrap();
        assert_eq!(Some(back), fake_result(&job.scene).series);
    }
}
