//! `oddflow rerun --db DB --job ID --out DIR`: a stored job run again from its stored
//! scene, with the full outputs, saying whether the stored numbers came back bit for
//! bit. The same build reproduces them; a stored number changed behind its back is found
//! and named (exit 1); under another build a difference is reported, not an error; bad
//! ids, folders and flags are refused by name.

mod support;

use sqlx::sqlite::{SqliteConnectOptions, SqlitePool};
use std::path::Path;
use support::{assert_ok, oddflow, temp_dir, text};

fn sql(db: &Path, statement: &'static str) -> Vec<String> {
    let rt = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .unwrap();
    rt.block_on(async {
        let pool = SqlitePool::connect_with(SqliteConnectOptions::new().filename(db))
            .await
            .unwrap();
        let rows: Vec<(String,)> = sqlx::query_as(statement).fetch_all(&pool).await.unwrap();
        pool.close().await;
        rows.into_iter().map(|r| r.0).collect()
    })
}

fn rerun(db: &Path, job: &str, out: &Path, extra: &[&str]) -> std::process::Output {
    oddflow()
        .arg("rerun")
        .arg("--db")
        .arg(db)
        .args(["--job", job, "--json", "--out"])
        .arg(out)
        .args(extra)
        .output()
        .unwrap()
}

fn last_json(out: &std::process::Output) -> serde_json::Value {
    let stdout = text(&out.stdout);
    serde_json::from_str(stdout.lines().last().unwrap()).unwrap()
}

#[test]
fn a_stored_job_reruns_bit_for_bit_and_a_changed_number_is_named() {
    let dir = temp_dir("rerun");
    let file = dir.join("tiny.toml");
    std::fs::write(
        &file,
        "name = \"tiny\"\nparticles = 60\nstrain = 1.0\ncheckpoint_every = 0.3\n[grid]\n\
         models = [\"ratchet-cw\"]\nflows = [\"shear\"]\nphi = [0.6]\nrates = [1]\nseeds = [1]\n",
    )
    .unwrap();
    let db = dir.join("db.sqlite");
    let out = oddflow()
        .args(["campaign"])
        .arg(&file)
        .arg("--db")
        .arg(&db)
        .args(["--workers", "1"])
        .output()
        .unwrap();
    assert_ok(&out);
    let id = sql(&db, "SELECT id FROM jobs").pop().unwrap();

    // the same build, from a prefix of the id, with a trajectory and two threads
    let first = dir.join("first");
    let o = rerun(&db, &id[..6], &first, &["--trajectory-every", "0.5"]);
    assert_ok(&o);
    assert!(
        text(&o.stdout).contains("reproduced bit for bit"),
        "{}",
        text(&o.stdout)
    );
    let v = last_json(&o);
    assert_eq!(v["bit_for_bit"], true);
    assert_eq!(v["job"], id.as_str());
    assert!(v["numbers"].as_u64().unwrap() > 100, "{v}");
    assert!(first.join("trajectory.xyz").exists() && first.join("timeseries.csv").exists());

    // a stored number changed: found and named, an error under the same build
    sql(
        &db,
        "UPDATE results SET result_json = json_set(result_json, '$.eta', 1.5) RETURNING job_id",
    );
    let second = dir.join("second");
    let o = rerun(&db, &id, &second, &[]);
    assert_eq!(o.status.code(), Some(1), "{}", text(&o.stderr));
    let v = last_json(&o);
    assert_eq!(v["bit_for_bit"], false);
    assert_eq!(v["differing"], 1);
    assert_eq!(v["worst"], "eta");
    assert!(v["max_sigma"].as_f64().unwrap() > 1.0, "{v}");
    assert_eq!(v["max_sigma_at"], "eta");
    assert!(
        text(&o.stderr).contains("did not reproduce its stored numbers bit for bit"),
        "{}",
        text(&o.stderr)
    );

    // stored by another build: the difference is reported, not an error
    sql(
        &db,
        "UPDATE results SET build = 'elsewhere' RETURNING job_id",
    );
    let third = dir.join("third");
    let o = rerun(&db, &id, &third, &[]);
    assert_ok(&o);
    assert!(
        text(&o.stdout).contains("stored by elsewhere"),
        "{}",
        text(&o.stdout)
    );

    // refusals name the flag and write no folder
    let spare = dir.join("spare");
    for (job, out, extra, says) in [
        (
            "zz",
            &spare,
            vec![],
            "--job \"zz\": a job id is hexadecimal",
        ),
        ("0000000000", &spare, vec![], "--job 0000000000: no job"),
        (id.as_str(), &first, vec![], "holds a run already"),
        (
            id.as_str(),
            &spare,
            vec!["--trajectory-every", "-1"],
            "--trajectory-every = -1",
        ),
        (
            id.as_str(),
            &spare,
            vec!["--threads", "-2"],
            "threads = -2: allowed range",
        ),
        (
            id.as_str(),
            &spare,
            vec!["--snapshots", "1:0:0.5"],
            "--snapshots",
        ),
    ] {
        let o = rerun(&db, job, out, &extra);
        assert_eq!(o.status.code(), Some(1), "{job} {extra:?}");
        assert!(
            text(&o.stderr).contains(says),
            "{job} {extra:?}: {}",
            text(&o.stderr)
        );
        assert!(!spare.exists(), "{job} {extra:?} wrote a folder");
    }
    let _ = std::fs::remove_dir_all(&dir);
}
