//! The scheduler with the fake engine: failures do not stop the others, a finished
//! campaign runs nothing, `retry_failed` re-runs, and a stop request checkpoints the
//! running jobs, which then resume and give the same results.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use oddflow_orchestrator::{
    Engine, FAKE_FAILING_SEED, LogReporter, RunnerOptions, SqliteStore, Store, checkpoint_dir,
    fake_result, run_campaign,
};

use crate::common::{campaign, open, scalar_i64, temp_db};

fn options(db: &std::path::Path, job_millis: u64) -> RunnerOptions {
    let mut o = RunnerOptions::for_database(db);
    o.engine = Engine::Fake { job_millis };
    o.heartbeat_every = Duration::from_millis(50);
    o
}

async fn run(
    store: &Arc<SqliteStore>,
    c: &oddflow_orchestrator::Campaign,
    o: RunnerOptions,
    stop: Arc<AtomicBool>,
) -> oddflow_orchestrator::RunReport {
    run_campaign(store.clone(), c, None, o, stop, Arc::new(LogReporter))
        .await
        .unwrap()
}

#[tokio::test]
async fn a_failing_job_is_recorded_and_the_others_finish() {
    let db = temp_db("scheduler-failing");
    let store = Arc::new(open(&db).await);
    let seeds = format!("1, {FAKE_FAILING_SEED}");
    let c = campaign(
        "fail",
        r#""smooth", "gear""#,
        r#""shear""#,
        "1, -1",
        &seeds,
        "",
    );
    let report = run(&store, &c, options(&db, 20), Arc::default()).await;
    assert_eq!(
        (report.completed, report.failed, report.interrupted),
        (4, 4, false)
    );
    let status = &store.status(Some("fail")).await.unwrap()[0];
    assert_eq!(
        (status.done, status.failed, status.pending, status.running),
        (4, 4, 0, 0)
    );
    assert!(
        status
            .failures
            .iter()
            .all(|(_, e)| e.contains("failing seed")),
        "{:?}",
        status.failures
    );

    // Finished: a second run does nothing.
    let again = run(&store, &c, options(&db, 20), Arc::default()).await;
    assert_eq!(
        (again.completed, again.failed, again.registration.inserted),
        (0, 0, 0)
    );
    // --retry-failed runs the failed ones again (and they fail again).
    let mut o = options(&db, 20);
    o.retry_failed = true;
    let retry = run(&store, &c, o, Arc::default()).await;
    assert_eq!(
        (retry.reset_failed, retry.failed, retry.completed),
        (4, 4, 0)
    );
    assert_eq!(
        scalar_i64(&store, "SELECT MAX(attempts) FROM jobs").await,
        2
    );
    assert_eq!(
        scalar_i64(&store, "SELECT MAX(completions) FROM jobs").await,
        1
    );
}

#[tokio::test]
async fn a_stop_request_checkpoints_and_the_next_run_resumes() {
    let db = temp_db("scheduler-stop");
    let store = Arc::new(open(&db).await);
    let c = campaign(
        "stop",
        r#""smooth", "gear""#,
        r#""shear""#,
        "1",
        "1, 2",
        "checkpoint_every = 0.1",
    );
    let stop = Arc::new(AtomicBool::new(false));
    let flag = stop.clone();
    tokio::spawn(async move {
        tokio::time::sleep(Duration::from_millis(400)).await;
        flag.store(true, Ordering::Relaxed);
    });
    let report = run(&store, &c, options(&db, 1000), stop).await;
    assert!(report.interrupted);
    assert_eq!(report.completed, 0);
    assert_eq!(
        scalar_i64(&store, "SELECT COUNT(*) FROM jobs WHERE state = 'running'").await,
        0
    );
    let interrupted = scalar_i64(
        &store,
        "SELECT COUNT(*) FROM attempts WHERE outcome = 'interrupted'",
    )
    .await;
    assert_eq!(
        interrupted, 2,
        "both workers should have been stopped mid-job"
    );
    let checkpoints = std::fs::read_dir(checkpoint_dir(&db)).unwrap().count();
    assert_eq!(checkpoints, 2);

    let report = run(&store, &c, options(&db, 1000), Arc::default()).await;
    assert_eq!(report.completed, 4);
    assert_eq!(
        scalar_i64(&store, "SELECT COUNT(*) FROM attempts WHERE resumed = 1").await,
        2
    );
    assert_eq!(std::fs::read_dir(checkpoint_dir(&db)).unwrap().count(), 0);
    let rows: Vec<(String, String)> = sqlx::query_as(
        "SELECT j.scene, r.result_json FROM jobs j JOIN results r ON r.job_id = j.id",
    )
    .fetch_all(store.pool())
    .await
    .unwrap();
    for (scene, json) in rows {
        let scene: oddflow_runner::Scene = serde_json::from_str(&scene).unwrap();
        let stored: oddflow_runner::RunResult = serde_json::from_str(&json).unwrap();
        // the series is stored beside the result (table series), not in its JSON
        let expected = oddflow_runner::RunResult {
            series: None,
            ..fake_result(&scene)
        };
        assert_eq!(stored, expected);
    }
}

#[tokio::test]
async fn attempts_and_results_record_their_build_and_status_lists_the_builds() {
    use oddflow_orchestrator::text::{new_build_warning, status};
    let db = temp_db("scheduler-builds");
    let store = Arc::new(open(&db).await);
    let first = campaign("b", r#""smooth""#, r#""shear""#, "1, -1", "1", "");
    let mut o = options(&db, 10);
    o.build = "0.1.0 (aaaaaaaaaaaa)".into();
    assert_eq!(run(&store, &first, o, Arc::default()).await.completed, 2);
    // the campaign grows by a seed and is resumed by another build
    let grown = campaign("b", r#""smooth""#, r#""shear""#, "1, -1", "1, 2", "");
    let before = store.status(Some("b")).await.unwrap().remove(0);
    let warning = new_build_warning(&before, "0.1.0 (bbbbbbbbbbbb)").unwrap();
    assert!(
        warning.contains("adds build 0.1.0 (bbbbbbbbbbbb)")
            && warning.contains("0.1.0 (aaaaaaaaaaaa): 2 results of 2 attempts"),
        "{warning}"
    );
    assert_eq!(new_build_warning(&before, "0.1.0 (aaaaaaaaaaaa)"), None);
    let mut o = options(&db, 10);
    o.build = "0.1.0 (bbbbbbbbbbbb)".into();
    assert_eq!(run(&store, &grown, o, Arc::default()).await.completed, 2);
    let builds: Vec<(String, i64, i64)> = store.status(Some("b")).await.unwrap()[0]
        .builds
        .iter()
        .map(|b| (b.build.clone(), b.attempts, b.results))
        .collect();
    assert_eq!(
        builds,
        [
            ("0.1.0 (aaaaaaaaaaaa)".to_owned(), 2, 2),
            ("0.1.0 (bbbbbbbbbbbb)".to_owned(), 2, 2)
        ]
    );
    let per_seed: Vec<(i64, String)> = store
        .job_results("b")
        .await
        .unwrap()
        .into_iter()
        .map(|j| (j.seed, j.build))
        .collect();
    assert!(
        per_seed
            .iter()
            .all(|(seed, build)| build.contains(if *seed == 1 { "aaaa" } else { "bbbb" }))
    );
    // rows stored before builds were recorded read back as "unknown build"
    sqlx::query(
        "UPDATE results SET build = NULL WHERE job_id IN (SELECT id FROM jobs WHERE seed = 1)",
    )
    .execute(store.pool())
    .await
    .unwrap();
    sqlx::query(
        "UPDATE attempts SET build = NULL WHERE job_id IN (SELECT id FROM jobs WHERE seed = 1)",
    )
    .execute(store.pool())
    .await
    .unwrap();
    let s = store.status(Some("b")).await.unwrap();
    let text = status(&s);
    // first used first: the unknown build ran the first seed
    assert!(
        text.contains(
            "builds of b: unknown build: 2 results of 2 attempts; 0.1.0 (bbbbbbbbbbbb): 2 results of 2 attempts"
        ),
        "{text}"
    );
    let unknown = store.job_results("b").await.unwrap();
    assert_eq!(
        unknown
            .iter()
            .filter(|j| j.build == oddflow_orchestrator::UNKNOWN_BUILD)
            .count(),
        2
    );
}
