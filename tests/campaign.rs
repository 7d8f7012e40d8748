//! End-to-end tests of `oddflow campaign | results | status` through the real binary.
//!
//! The kill-and-resume test runs `campaigns/smoke.toml` on the real engine: an
//! uninterrupted reference run, a run killed with SIGKILL and restarted, a run stopped
//! with SIGINT and restarted, and a re-run of the finished campaign; all must hold the
//! same results bit for bit. The other tests use the fake engine (`ODDFLOW_FAKE_ENGINE=1`),
//! which sleeps instead of computing and fails scenes with seed 666 on purpose.

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::time::{Duration, Instant};

use sqlx::sqlite::{SqliteConnectOptions, SqlitePool};

const WORKSPACE: &str = env!("CARGO_MANIFEST_DIR");

/// A fresh directory for one test.
fn temp_dir(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("cli-campaign-{name}"));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn oddflow() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_oddflow"));
    c.current_dir(WORKSPACE).env_remove("ODDFLOW_FAKE_ENGINE");
    c
}

fn fake(c: &mut Command, job_millis: u64) -> &mut Command {
    c.env("ODDFLOW_FAKE_ENGINE", "1")
        .env("ODDFLOW_FAKE_ENGINE_MS", job_millis.to_string())
}

fn campaign_cmd(file: &Path, db: &Path) -> Command {
    let mut c = oddflow();
    c.arg("campaign")
        .arg(file)
        .arg("--db")
        .arg(db)
        .args(["--workers", "2", "--progress", "plain"]);
    c
}

fn run(c: &mut Command) -> Output {
    c.output().unwrap()
}

fn text(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes).into_owned()
}

fn assert_ok(out: &Output) {
    assert!(
        out.status.success(),
        "failed: {}\nstdout:\n{}\nstderr:\n{}",
        out.status,
        text(&out.stdout),
        text(&out.stderr)
    );
}

fn smoke() -> PathBuf {
    Path::new(WORKSPACE).join("campaigns/smoke.toml")
}

/// Direct read access to a campaign database (WAL: readers do not block the runner).
struct Db {
    rt: tokio::runtime::Runtime,
    pool: SqlitePool,
}

impl Db {
    fn open(path: &Path) -> Db {
        let rt = tokio::runtime::Builder::new_current_thread()
            .enable_all()
            .build()
            .unwrap();
        let opts = SqliteConnectOptions::new()
            .filename(path)
            .busy_timeout(Duration::from_secs(10));
        let pool = rt.block_on(SqlitePool::connect_with(opts)).unwrap();
        Db { rt, pool }
    }

    fn count(&self, sql: &'static str) -> i64 {
        self.try_count(sql).unwrap()
    }

    /// The count, or an error while the schema is still being created.
    fn try_count(&self, sql: &'static str) -> Result<i64, sqlx::Error> {
        self.rt
            .block_on(sqlx::query_scalar::<_, i64>(sql).fetch_one(&self.pool))
    }

    /// (job id, result JSON without wall_seconds) of every result, by job id.
    fn results_without_timing(&self) -> Vec<(String, String)> {
        let rows: Vec<(String, String)> = self
            .rt
            .block_on(
                sqlx::query_as("SELECT job_id, result_json FROM results ORDER BY job_id")
                    .fetch_all(&self.pool),
            )
            .unwrap();
        rows.into_iter()
            .map(|(id, json)| {
                let mut v: serde_json::Value = serde_json::from_str(&json).unwrap();
                v.as_object_mut().unwrap().remove("wall_seconds");
                (id, v.to_string())
            })
            .collect()
    }
}

fn checkpoints(db: &Path) -> usize {
    std::fs::read_dir(oddflow_orchestrator::checkpoint_dir(db))
        .map(|d| {
            d.filter_map(Result::ok)
                .filter(|e| e.path().extension().is_some_and(|x| x == "ckpt"))
                .count()
        })
        .unwrap_or(0)
}

/// Waits until the running campaign has finished `min_done` jobs, has a job running and a
/// checkpoint on disk.
fn wait_mid_run(child: &mut Child, db: &Path, min_done: i64) {
    let deadline = Instant::now() + Duration::from_secs(120);
    while !db.exists() {
        assert!(Instant::now() < deadline, "database never appeared");
        std::thread::sleep(Duration::from_millis(5));
    }
    let reader = Db::open(db);
    loop {
        assert!(
            child.try_wait().unwrap().is_none(),
            "campaign finished before it could be interrupted"
        );
        assert!(Instant::now() < deadline, "campaign did not progress");
        let done = reader
            .try_count("SELECT COUNT(*) FROM jobs WHERE state = 'done'")
            .unwrap_or(0);
        let running = reader
            .try_count("SELECT COUNT(*) FROM jobs WHERE state = 'running'")
            .unwrap_or(0);
        if done >= min_done && running > 0 && checkpoints(db) > 0 {
            return;
        }
        std::thread::sleep(Duration::from_millis(3));
    }
}

/// Every view in CSV: the bytes two databases with the same results must share.
fn all_views_csv(db: &Path) -> String {
    let mut all = String::new();
    for view in [
        "aggregates",
        "rate-parity",
        "chirality-parity",
        "mirror",
        "runs",
    ] {
        let out = run(oddflow()
            .args(["results", "--format", "csv", "--view", view])
            .arg("--db")
            .arg(db));
        assert_ok(&out);
        all.push_str(&text(&out.stdout));
    }
    all
}

/// Every job has exactly one result and finished exactly once.
fn assert_each_job_finished_once(db: &Db) {
    let jobs = db.count("SELECT COUNT(*) FROM jobs");
    assert_eq!(jobs, 64);
    assert_eq!(db.count("SELECT COUNT(*) FROM results"), jobs);
    assert_eq!(
        db.count("SELECT COUNT(*) FROM jobs WHERE state = 'done' AND completions = 1"),
        jobs
    );
    assert_eq!(
        db.count("SELECT COUNT(*) FROM attempts WHERE outcome = 'done'"),
        jobs
    );
    assert_eq!(db.count("SELECT COUNT(*) FROM (SELECT job_id FROM attempts WHERE outcome = 'done' GROUP BY job_id HAVING COUNT(*) > 1)"), 0);
}

#[test]
fn kill_interrupt_and_rerun_reproduce_an_uninterrupted_run_bit_for_bit() {
    let dir = temp_dir("kill");
    // Reference: one uninterrupted run.
    let reference = dir.join("reference/db.sqlite");
    assert_ok(&run(&mut campaign_cmd(&smoke(), &reference)));
    let ref_db = Db::open(&reference);
    assert_each_job_finished_once(&ref_db);
    let ref_csv = all_views_csv(&reference);
    let ref_results = ref_db.results_without_timing();
    assert_eq!(
        checkpoints(&reference),
        0,
        "checkpoints must be deleted after commit"
    );

    // SIGKILL mid-run (Child::kill sends SIGKILL on unix), then restart.
    let killed = dir.join("killed/db.sqlite");
    let mut child = campaign_cmd(&smoke(), &killed)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    wait_mid_run(&mut child, &killed, 8);
    child.kill().unwrap();
    child.wait().unwrap();
    let db = Db::open(&killed);
    assert!(
        db.count("SELECT COUNT(*) FROM jobs WHERE state = 'running'") >= 1,
        "SIGKILL should leave jobs running"
    );
    let left_checkpoints = checkpoints(&killed);
    let status = run(oddflow().arg("status").arg("--db").arg(&killed));
    assert_ok(&status);
    let status = text(&status.stdout);
    assert!(
        status.contains("owner gone") && status.contains("idle (no live runner)"),
        "{status}"
    );
    let out = run(&mut campaign_cmd(&smoke(), &killed));
    assert_ok(&out);
    assert!(
        text(&out.stderr).contains("re-queued"),
        "stderr:\n{}",
        text(&out.stderr)
    );
    assert!(db.count("SELECT COUNT(*) FROM attempts WHERE outcome = 'abandoned'") >= 1);
    if left_checkpoints > 0 {
        assert!(
            db.count("SELECT COUNT(*) FROM attempts WHERE resumed = 1") >= 1,
            "a checkpoint was left but not resumed"
        );
    }
    assert_each_job_finished_once(&db);
    assert_eq!(
        all_views_csv(&killed),
        ref_csv,
        "results after kill and resume differ from the reference"
    );
    assert_eq!(db.results_without_timing(), ref_results);

    // SIGINT mid-run: a clean stop with checkpoints, then resume.
    let stopped = dir.join("stopped/db.sqlite");
    let mut child = campaign_cmd(&smoke(), &stopped)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    wait_mid_run(&mut child, &stopped, 4);
    let kill = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(kill.success());
    let out = child.wait_with_output().unwrap();
    assert!(
        !out.status.success(),
        "an interrupted campaign must not report success"
    );
    assert!(
        text(&out.stderr).contains("interrupted"),
        "stderr:\n{}",
        text(&out.stderr)
    );
    let db = Db::open(&stopped);
    assert_eq!(
        db.count("SELECT COUNT(*) FROM jobs WHERE state = 'running'"),
        0,
        "Ctrl-C must leave no job running"
    );
    assert!(db.count("SELECT COUNT(*) FROM attempts WHERE outcome = 'interrupted'") >= 1);
    assert!(db.count("SELECT COUNT(*) FROM jobs WHERE state = 'pending'") >= 1);
    assert!(
        checkpoints(&stopped) >= 1,
        "interrupted jobs must leave their checkpoint"
    );
    assert_ok(&run(&mut campaign_cmd(&smoke(), &stopped)));
    assert!(db.count("SELECT COUNT(*) FROM attempts WHERE resumed = 1") >= 1);
    assert_each_job_finished_once(&db);
    assert_eq!(
        all_views_csv(&stopped),
        ref_csv,
        "results after Ctrl-C and resume differ from the reference"
    );
    assert_eq!(db.results_without_timing(), ref_results);

    // Re-running the finished campaign runs nothing and prints the same summary.
    let attempts = ref_db.count("SELECT COUNT(*) FROM attempts");
    let out = run(&mut campaign_cmd(&smoke(), &reference));
    assert_ok(&out);
    assert!(
        text(&out.stdout).contains("64 jobs: 64 done, 0 failed"),
        "stdout:\n{}",
        text(&out.stdout)
    );
    assert!(
        text(&out.stderr).contains("this run finished 0"),
        "stderr:\n{}",
        text(&out.stderr)
    );
    assert_eq!(ref_db.count("SELECT COUNT(*) FROM attempts"), attempts);
    assert_eq!(all_views_csv(&reference), ref_csv);
}

/// A small fake-engine campaign file in `dir`.
fn write_campaign(dir: &Path, name: &str, seeds: &str) -> PathBuf {
    let path = dir.join(format!("{name}.toml"));
    let text = format!(
        "name = \"{name}\"\nparticles = 60\nstrain = 1.0\naverage_from = 0.5\ncheckpoint_every = 0.25\n\
         [grid]\nmodels = [\"smooth\", \"ratchet-cw\"]\nflows = [\"shear\", \"extension\"]\nphi = [0.5]\n\
         rates = [1, -1]\nseeds = [{seeds}]\n"
    );
    std::fs::write(&path, text).unwrap();
    path
}

#[test]
fn a_failing_job_is_recorded_and_does_not_stop_the_others() {
    let dir = temp_dir("failing");
    let file = write_campaign(&dir, "failing", "1, 666");
    let db = dir.join("db.sqlite");
    let out = run(fake(&mut campaign_cmd(&file, &db), 20));
    assert!(
        !out.status.success(),
        "failed jobs must give a non-zero exit code"
    );
    let stdout = text(&out.stdout);
    assert!(
        stdout.contains("16 jobs: 8 done, 8 failed"),
        "stdout:\n{stdout}"
    );
    assert!(
        stdout.contains("failing seed"),
        "the summary should list the reasons:\n{stdout}"
    );
    assert!(text(&out.stderr).contains("--retry-failed"));

    let status = run(oddflow().arg("status").arg("--db").arg(&db));
    assert_ok(&status);
    assert!(
        text(&status.stdout).contains("seed=666"),
        "{}",
        text(&status.stdout)
    );
    // the same in JSON: the campaign's counts and each failure with its job and error
    let json = run(oddflow().args(["status", "--json", "--db"]).arg(&db));
    assert_ok(&json);
    let v: serde_json::Value = serde_json::from_slice(&json.stdout).unwrap();
    let c = &v["campaigns"][0];
    assert_eq!(
        (c["campaign"].as_str(), c["jobs"].as_i64()),
        (Some("failing"), Some(16))
    );
    assert_eq!(
        (c["done"].as_i64(), c["failed"].as_i64()),
        (Some(8), Some(8))
    );
    let failures = c["failures"].as_array().unwrap();
    assert_eq!(failures.len(), 8);
    assert!(
        failures
            .iter()
            .all(|f| f["label"].as_str().unwrap().contains("seed=666")
                && f["error"].as_str().unwrap().contains("failing seed")),
        "{c}"
    );

    let retry = run(fake(&mut campaign_cmd(&file, &db), 20).arg("--retry-failed"));
    assert!(
        text(&retry.stderr).contains("8 failed jobs reset"),
        "{}",
        text(&retry.stderr)
    );
    let reader = Db::open(&db);
    assert_eq!(
        reader.count("SELECT COUNT(*) FROM jobs WHERE attempts = 2"),
        8
    );
    assert_eq!(
        reader.count("SELECT COUNT(*) FROM jobs WHERE state = 'done' AND attempts = 1"),
        8
    );
}

#[test]
fn a_malformed_campaign_file_names_the_field_value_and_allowed_values() {
    let dir = temp_dir("malformed");
    let db = dir.join("db.sqlite");
    let good = std::fs::read_to_string(write_campaign(&dir, "m", "1")).unwrap();
    let cases = [
        (
            good.replace("strain = 1.0", "strain = 1.0\nstrian = 2.0"),
            vec!["strian"],
        ),
        (
            good.replace("\"ratchet-cw\"", "\"ratchet-x\""),
            vec!["grid.models[1]", "ratchet-x", "allowed"],
        ),
        (
            good.replace("phi = [0.5]", "phi = [0.9]"),
            vec!["grid.phi[0]", "0.9", "allowed range"],
        ),
        (
            good.replace("rates = [1, -1]", "rates = [1, 3]"),
            vec!["grid.rates[1] = 3", "1 and -1"],
        ),
    ];
    for (i, (body, parts)) in cases.iter().enumerate() {
        let file = dir.join(format!("bad{i}.toml"));
        std::fs::write(&file, body).unwrap();
        let out = run(fake(&mut campaign_cmd(&file, &db), 10));
        assert!(!out.status.success());
        let err = text(&out.stderr);
        assert!(err.contains(&format!("bad{i}.toml")), "{err}");
        for p in parts {
            assert!(
                err.contains(p),
                "error for case {i} does not mention {p:?}:\n{err}"
            );
        }
    }
    assert!(
        !db.exists(),
        "a malformed campaign must not touch the database"
    );
}

#[test]
fn a_locked_database_is_reported_and_the_next_run_succeeds() {
    let dir = temp_dir("locked");
    let file = write_campaign(&dir, "locked", "1");
    let db = dir.join("db.sqlite");
    assert_ok(&run(fake(&mut campaign_cmd(&file, &db), 5)));
    let changed = write_campaign(&dir, "locked", "1, 2");
    // Another process's lock, held by this test.
    let holder = Db::open(&db);
    let mut conn = holder.rt.block_on(holder.pool.acquire()).unwrap();
    holder
        .rt
        .block_on(sqlx::query("BEGIN EXCLUSIVE").execute(&mut *conn))
        .unwrap();
    let start = Instant::now();
    let out = run(fake(&mut campaign_cmd(&changed, &db), 5).args(["--busy-timeout", "0.5"]));
    assert!(!out.status.success());
    assert!(
        text(&out.stderr).contains("is locked by another process"),
        "{}",
        text(&out.stderr)
    );
    assert!(start.elapsed() < Duration::from_secs(20));
    holder.rt.block_on(async move {
        sqlx::query("ROLLBACK").execute(&mut *conn).await.unwrap();
        drop(conn);
    });
    assert_ok(&run(fake(&mut campaign_cmd(&changed, &db), 5)));
    assert_eq!(holder.count("SELECT COUNT(*) FROM results"), 16);
}

#[test]
fn a_database_from_a_newer_schema_is_refused() {
    let dir = temp_dir("newer");
    let file = write_campaign(&dir, "newer", "1");
    let db = dir.join("db.sqlite");
    assert_ok(&run(fake(&mut campaign_cmd(&file, &db), 5)));
    let writer = Db::open(&db);
    writer
        .rt
        .block_on(
            sqlx::query(
                "INSERT INTO _sqlx_migrations (version, description, success, checksum, execution_time)
                 VALUES (29990101000000, 'from a newer oddflow', 1, x'00', 0)",
            )
            .execute(&writer.pool),
        )
        .unwrap();
    for args in [
        vec!["status"],
        vec!["results"],
        vec!["campaign", file.to_str().unwrap()],
    ] {
        let out = run(fake(oddflow().args(&args).arg("--db").arg(&db), 5));
        assert!(!out.status.success(), "{args:?} accepted a newer schema");
        let err = text(&out.stderr);
        assert!(
            err.contains("schema version 29990101000000") && err.contains("newer"),
            "{err}"
        );
    }
}

/// A copy of a finished database with garbage written over its pages after the first
/// (`keep` bytes of the header kept; 0: the whole file is garbage).
fn damaged_copy(dir: &Path, name: &str, valid: &Path, keep: usize) -> PathBuf {
    let mut bytes = std::fs::read(valid).unwrap();
    for (i, b) in bytes.iter_mut().enumerate().skip(keep) {
        *b = (i as u8).wrapping_mul(37) ^ 0x5a;
    }
    let path = dir.join(name);
    std::fs::write(&path, bytes).unwrap();
    path
}

#[test]
fn a_damaged_database_is_reported_once_with_what_to_do() {
    let dir = temp_dir("damaged");
    let file = write_campaign(&dir, "damaged", "1");
    let db = dir.join("db.sqlite");
    assert_ok(&run(fake(&mut campaign_cmd(&file, &db), 5)));
    let page = 4096;
    for (copy, keep, cause) in [
        ("malformed.sqlite", page, "database disk image is malformed"),
        ("garbage.sqlite", 0, "file is not a database"),
    ] {
        let damaged = damaged_copy(&dir, copy, &db, keep);
        let out_dir = dir.join("report");
        for args in [
            vec!["status"],
            vec!["results"],
            vec!["campaign", file.to_str().unwrap()],
            vec![
                "report",
                "--no-snapshots",
                "--out",
                out_dir.to_str().unwrap(),
            ],
        ] {
            let out = run(fake(oddflow().args(&args).arg("--db").arg(&damaged), 5));
            assert!(!out.status.success(), "{args:?} accepted a damaged file");
            let err = text(&out.stderr);
            let line = err.lines().find(|l| l.starts_with("error: ")).unwrap_or("");
            assert_eq!(line.matches(cause).count(), 1, "{args:?}: {err}");
            assert_eq!(line.matches(copy).count(), 2, "{args:?}: {err}");
            assert!(
                line.contains(&format!("database {} is damaged", damaged.display()))
                    && line.contains("restore it from a copy")
                    && line.contains(".recover"),
                "{args:?}: {err}"
            );
        }
    }
}

/// A finished fake campaign "res" (three seeds) in a database of its own: (dir, db).
fn finished_res_campaign(tag: &str) -> (std::path::PathBuf, std::path::PathBuf) {
    let dir = temp_dir(tag);
    let file = write_campaign(&dir, "res", "1, 2, 3");
    let db = dir.join("db.sqlite");
    assert_ok(&run(fake(&mut campaign_cmd(&file, &db), 5)));
    (dir, db)
}

#[test]
fn results_filter_by_flow_view_and_quantity_in_each_format() {
    let (_dir, db) = finished_res_campaign("results-filter");
    let results = |args: &[&str]| run(oddflow().arg("results").arg("--db").arg(&db).args(args));
    let json = results(&["--format", "json", "--flow", "shear", "--quantity", "eta"]);
    assert_ok(&json);
    let rows: serde_json::Value = serde_json::from_slice(&json.stdout).unwrap();
    let rows = rows.as_array().unwrap();
    assert_eq!(rows.len(), 4, "2 models × 2 signs");
    assert!(
        rows.iter()
            .all(|r| r["flow"] == "shear" && r["quantity"] == "eta" && r["n"] == 3)
    );

    let csv = results(&[
        "--format",
        "csv",
        "--view",
        "rate-parity",
        "--quantity",
        "lambda",
    ]);
    assert_ok(&csv);
    let csv = text(&csv.stdout);
    assert!(
        csv.starts_with(
            "campaign,flow,model,variant,phi,quantity,n_plus,n_minus,n_derived,even,odd,se\n"
        ),
        "{csv}"
    );
    assert_eq!(csv.lines().count(), 1 + 4);

    let table = results(&["--view", "mirror", "--flow", "extension"]);
    assert_ok(&table);
    let table = text(&table.stdout);
    assert!(
        table.starts_with("campaign") && table.contains("rotate") && !table.contains("shear"),
        "{table}"
    );

    let bad = results(&["--quantity", "viscosity"]);
    assert!(!bad.status.success());
    assert!(
        text(&bad.stderr).contains("allowed: eta, lambda"),
        "{}",
        text(&bad.stderr)
    );
}

#[test]
fn each_jobs_steady_state_and_stored_series_are_queryable() {
    let (_dir, db) = finished_res_campaign("results-series");
    let results = |args: &[&str]| run(oddflow().arg("results").arg("--db").arg(&db).args(args));
    // each job's steady state, and its stored series as CSV
    let steady = results(&["--view", "steady-state", "--format", "csv"]);
    assert_ok(&steady);
    let steady = text(&steady.stdout);
    let header = steady.lines().next().unwrap();
    assert!(
        header.contains("steady,steady_from,statistical_inefficiency"),
        "{steady}"
    );
    let id_col = header.split(',').position(|c| c == "job_id").unwrap();
    let first = steady.lines().nth(1).expect("a finished job");
    assert!(first.contains(",yes,"), "{steady}");
    let id = first.split(',').nth(id_col).unwrap();
    let series = results(&["--job", id, "--timeseries"]);
    assert_ok(&series);
    let series = text(&series.stdout);
    assert!(
        series.starts_with("strain,sxx,sxy,syy,p,eta,lambda,theta,n1,z,stuck_fraction"),
        "{series}"
    );
    assert_eq!(
        series.lines().count(),
        1 + 21,
        "one row per sample of the fake engine"
    );
    let missing = results(&["--job", "0000000000000000", "--timeseries"]);
    assert!(!missing.status.success());
    assert!(
        text(&missing.stderr).contains("no stored time series"),
        "{}",
        text(&missing.stderr)
    );
}

#[test]
fn status_reports_a_campaign_as_a_table_and_as_json() {
    let (_dir, db) = finished_res_campaign("results-status");
    let status = run(oddflow()
        .arg("status")
        .arg("--db")
        .arg(&db)
        .args(["--campaign", "res"]));
    assert_ok(&status);
    let s = text(&status.stdout);
    assert!(s.contains("res") && s.contains("finished"), "{s}");
    let json = run(oddflow()
        .args(["status", "--json", "--campaign", "res", "--db"])
        .arg(&db));
    assert_ok(&json);
    let v: serde_json::Value = serde_json::from_slice(&json.stdout).unwrap();
    let reader = Db::open(&db);
    let c = &v["campaigns"][0];
    assert_eq!(v["campaigns"].as_array().unwrap().len(), 1);
    assert_eq!(c["campaign"], "res");
    assert_eq!(
        (c["jobs"].as_i64(), c["done"].as_i64()),
        (
            Some(reader.count("SELECT COUNT(*) FROM jobs")),
            Some(reader.count("SELECT COUNT(*) FROM jobs WHERE state = 'done'"))
        )
    );
    assert_eq!(
        (c["eta"].as_str(), &c["eta_seconds"]),
        (Some("finished"), &serde_json::Value::Null)
    );
    assert_eq!(v["workers"], serde_json::json!([]));
}

#[test]
fn results_and_status_refuse_a_campaign_or_database_they_do_not_hold() {
    let (dir, db) = finished_res_campaign("results-unknown");
    // results, like status, refuse a campaign the database does not hold
    for command in ["results", "status"] {
        let unknown = run(oddflow()
            .args([command, "--campaign", "nope", "--db"])
            .arg(&db));
        assert!(
            !unknown.status.success(),
            "{command} --campaign nope was accepted"
        );
        assert!(
            text(&unknown.stderr).contains("campaign \"nope\" is not in"),
            "{}",
            text(&unknown.stderr)
        );
    }
    let missing = run(oddflow()
        .arg("status")
        .arg("--db")
        .arg(dir.join("none.sqlite")));
    assert!(!missing.status.success());
    assert!(
        text(&missing.stderr).contains("no database"),
        "{}",
        text(&missing.stderr)
    );
}

#[test]
fn derive_skips_mirror_images_and_says_so() {
    let dir = temp_dir("derive");
    let file = write_campaign(&dir, "der", "1");
    let body = std::fs::read_to_string(&file).unwrap();
    std::fs::write(&file, format!("symmetry = \"derive\"\n{body}")).unwrap();
    let db = dir.join("db.sqlite");
    let out = run(fake(&mut campaign_cmd(&file, &db), 5));
    assert_ok(&out);
    // smooth and ratchet-cw, both flows and signs: smooth − in shear, and smooth − and
    // ratchet-cw − in extension, are mirror images of simulated points.
    let stdout = text(&out.stdout);
    assert!(
        stdout.contains("8 jobs: 5 done, 0 failed, 3 skipped by symmetry (derived)"),
        "{stdout}"
    );
    let derived = run(oddflow().arg("results").arg("--db").arg(&db).args([
        "--format",
        "csv",
        "--quantity",
        "lambda",
        "--flow",
        "shear",
    ]));
    assert_ok(&derived);
    let csv = text(&derived.stdout);
    assert!(
        csv.lines()
            .any(|l| l.starts_with("der,shear,smooth,,0.5,-1,lambda,1,1,")),
        "{csv}"
    );
}

#[test]
fn friction_variants_run_side_by_side_and_the_rules_page_compares_them() {
    let dir = temp_dir("variants");
    let file = dir.join("v.toml");
    let body = r#"name = "v"
symmetry = "derive"
particles = 60
strain = 1.0
average_from = 0.5

[grid]
models = ["smooth", "ratchet-cw", "ratchet-ccw", "coulomb"]
flows = ["shear"]
phi = [0.5, 0.7]
rates = [1]
seeds = [1, 2]
mu = [1.0]

[[friction]]
rule = "centre"

[[friction]]
rule = "one-way"
mu_lock = 1.0
"#;
    std::fs::write(&file, body).unwrap();
    let db = dir.join("db.sqlite");
    let out = run(fake(&mut campaign_cmd(&file, &db), 5));
    assert_ok(&out);
    // smooth and coulomb once each, the two ratchets once per variant: 6 models-variants
    // × 2 φ × 2 seeds
    let stdout = text(&out.stdout);
    assert!(stdout.contains("24 jobs: 24 done"), "{stdout}");
    let csv = run(oddflow().args(["results", "--db"]).arg(&db).args([
        "--format",
        "csv",
        "--quantity",
        "eta",
    ]));
    assert_ok(&csv);
    let csv = text(&csv.stdout);
    let rows: Vec<Vec<&str>> = csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').collect())
        .collect();
    // one row per (model, variant, φ), two seeds each: variants are never pooled
    assert_eq!(rows.len(), 12, "{csv}");
    assert!(rows.iter().all(|r| r[7] == "2"), "{csv}");
    let variants: std::collections::BTreeSet<(&str, &str)> =
        rows.iter().map(|r| (r[2], r[3])).collect();
    assert_eq!(
        variants.into_iter().collect::<Vec<_>>(),
        [
            ("coulomb", "mu=1"),
            ("ratchet-ccw", ""),
            ("ratchet-ccw", "one-way mu_lock=1"),
            ("ratchet-cw", ""),
            ("ratchet-cw", "one-way mu_lock=1"),
            ("smooth", ""),
        ]
    );
    // a bad entry is refused with its index, the field and the allowed values
    let bad = dir.join("bad.toml");
    std::fs::write(
        &bad,
        body.replace("rule = \"one-way\"", "rule = \"sideways\""),
    )
    .unwrap();
    let out = run(fake(&mut campaign_cmd(&bad, &db), 5));
    assert!(!out.status.success());
    let err = text(&out.stderr);
    assert!(
        err.contains("friction[1].rule") && err.contains("one-way"),
        "{err}"
    );
    // the rules page: one trend row per variant and convention
    let page_dir = dir.join("page");
    let out = run(oddflow()
        .args(["report", "--rules", "--campaign", "v", "--db"])
        .arg(&db)
        .arg("--out")
        .arg(&page_dir));
    assert_ok(&out);
    let page = std::fs::read_to_string(page_dir.join("rules.md")).unwrap();
    for v in ["centre", "one-way mu_lock=1"] {
        for c in [
            "λ as ours, I = cw",
            "λ reversed, I = cw",
            "λ as ours, I = ccw",
            "λ reversed, I = ccw",
        ] {
            let row = format!("| {v} | {c} |");
            assert_eq!(page.matches(&row).count(), 1, "{row} in\n{page}");
        }
    }
    assert!(page_dir.join("figures/rules/rules_shear_eta.svg").exists());
}

#[test]
fn threads_per_job_beyond_the_cores_is_refused_before_the_database_is_touched() {
    let dir = temp_dir("threads");
    let file = write_campaign(&dir, "t", "1");
    let db = dir.join("db.sqlite");
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let too_many = (cores + 1).to_string();
    let out = run(fake(&mut campaign_cmd(&file, &db), 5).args(["--threads-per-job", &too_many]));
    assert!(!out.status.success());
    let err = text(&out.stderr);
    assert!(
        err.contains("threads-per-job") && err.contains("--oversubscribe"),
        "{err}"
    );
    assert!(!db.exists());
    // asked for explicitly, it runs
    let out = run(fake(&mut campaign_cmd(&file, &db), 5).args([
        "--threads-per-job",
        &too_many,
        "--oversubscribe",
    ]));
    assert_ok(&out);
}

/// `oddflow campaign FILE --json` ends with one JSON object: this run's counts, the
/// campaign's row of `oddflow status --json`, and the aggregates and mirror views as
/// `oddflow results --format json` prints them.
#[test]
fn the_end_of_run_summary_is_also_one_json_object() {
    let dir = temp_dir("summary-json");
    let file = write_campaign(&dir, "sj", "1, 2");
    let db = dir.join("db.sqlite");
    let out = run(fake(campaign_cmd(&file, &db).arg("--json"), 0));
    assert_ok(&out);
    let stdout = text(&out.stdout);
    let v: serde_json::Value = serde_json::from_str(stdout.lines().last().unwrap()).unwrap();
    assert_eq!(v["campaign"], "sj");
    assert_eq!(v["run"]["jobs"], 16);
    assert_eq!(v["run"]["completed"], 16);
    assert_eq!(v["run"]["failed"], 0);
    assert_eq!(v["run"]["interrupted"], false);
    assert_eq!(v["status"]["done"], 16);
    for (key, view) in [("aggregates", "aggregates"), ("mirror", "mirror")] {
        let results = run(oddflow()
            .args([
                "results",
                "--campaign",
                "sj",
                "--format",
                "json",
                "--view",
                view,
                "--db",
            ])
            .arg(&db));
        assert_ok(&results);
        let rows: serde_json::Value = serde_json::from_slice(&results.stdout).unwrap();
        assert_eq!(v[key], rows, "{key}");
        assert!(!rows.as_array().unwrap().is_empty(), "{key} has rows");
    }
    let _ = std::fs::remove_dir_all(&dir);
}
