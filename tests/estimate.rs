//! `oddflow campaign FILE --estimate`: what the estimate rests on (the bench's figures on
//! a database without runs, the stored runs of another numerics revision, named), its
//! JSON line, and the bad inputs. No timing is asserted: the estimate is checked against
//! measured CPU time in the bench (docs/bench/estimate.md).

mod support;

use std::path::{Path, PathBuf};
use std::process::Output;

use support::{assert_ok, oddflow, temp_dir, text};

/// A small campaign file in `dir`: smooth and gear in shear at N = 60, two φ;
/// `numerics` is appended (e.g. a `[numerics]` table).
fn campaign_file(dir: &Path, name: &str, particles: &str, models: &str, numerics: &str) -> PathBuf {
    let path = dir.join(format!("{name}.toml"));
    let mu = if models.contains("coulomb") {
        "mu = [0.5]\n"
    } else {
        ""
    };
    std::fs::write(
        &path,
        format!(
            "name = \"{name}\"\nparticles = {particles}\nstrain = 0.3\naverage_from = 0.1\n\
             [grid]\nmodels = [{models}]\nflows = [\"shear\"]\nphi = [0.4, 0.6]\nrates = [1]\nseeds = [1]\n{mu}{numerics}"
        ),
    )
    .unwrap();
    path
}

fn estimate(file: &Path, db: &Path, extra: &[&str]) -> Output {
    oddflow()
        .arg("campaign")
        .arg(file)
        .arg("--estimate")
        .arg("--db")
        .arg(db)
        .args(extra)
        .output()
        .unwrap()
}

/// The JSON object on the last line of a successful `--estimate --json`, and the text.
fn estimate_json(file: &Path, db: &Path) -> (serde_json::Value, String) {
    let out = estimate(file, db, &["--json", "--workers", "2"]);
    assert_ok(&out);
    let stdout = text(&out.stdout);
    let last = stdout.lines().last().expect("a last line");
    let v: serde_json::Value = serde_json::from_str(last).expect("JSON on the last line");
    for key in ["cpu_seconds", "wall_seconds", "uncertainty_factor"] {
        assert!(v[key].as_f64().is_some_and(|x| x > 0.0), "{key} in {last}");
    }
    assert!(
        v["per_job"].as_array().is_some_and(|a| !a.is_empty()),
        "{last}"
    );
    (v, stdout)
}

#[test]
fn a_database_without_runs_falls_back_to_the_bench_and_says_so() {
    let dir = temp_dir("estimate-empty");
    let file = campaign_file(&dir, "e", "500", r#""smooth", "gear""#, "");
    let db = dir.join("empty.sqlite");
    // registered but never run: jobs, no runs
    let out = oddflow()
        .arg("campaign")
        .arg(&file)
        .arg("--register-only")
        .arg("--db")
        .arg(&db)
        .output()
        .unwrap();
    assert_ok(&out);
    let (v, stdout) = estimate_json(&file, &db);
    let said = format!(
        "no usable runs in {}: falling back to the bench's figures",
        db.display()
    );
    assert!(stdout.contains(&said), "{stdout}");
    assert!(v["basis"][0].as_str().unwrap().contains(&said), "{v}");
    assert!(
        v["laws"]
            .as_array()
            .unwrap()
            .iter()
            .all(|l| l["source"] == "bench"),
        "{v}"
    );
    // a database file that does not exist is no different, and is not created
    let missing = dir.join("missing.sqlite");
    let (_, stdout) = estimate_json(&file, &missing);
    assert!(stdout.contains("(no such file): falling back"), "{stdout}");
    assert!(!missing.exists());
}

#[test]
fn runs_of_another_numerics_revision_are_used_and_the_revision_named() {
    let dir = temp_dir("estimate-revision");
    let old = campaign_file(
        &dir,
        "old",
        "60",
        r#""smooth", "gear""#,
        // revision 1 in full: its decision, its stretch relaxation and its step control
        // (named one by one, the decision would be refused: no model here switches)
        "[numerics]\nrevision = 1\n",
    );
    let db = dir.join("old.sqlite");
    let out = oddflow()
        .arg("campaign")
        .arg(&old)
        .arg("--db")
        .arg(&db)
        .args(["--workers", "2", "--progress", "plain"])
        .output()
        .unwrap();
    assert_ok(&out);
    let current = campaign_file(&dir, "new", "60", r#""smooth", "gear""#, "");
    let (v, stdout) = estimate_json(&current, &db);
    let current = oddflow_runner::NUMERICS_REVISION;
    assert_eq!(v["numerics_revision"], current);
    assert!(
        stdout.contains(&format!(
            "has no runs at numerics revision {current} (the campaign's): fitted on its runs of revision 1"
        )),
        "{stdout}"
    );
    assert!(
        v["laws"]
            .as_array()
            .unwrap()
            .iter()
            .all(|l| l["source"] == "database" && l["numerics_revision"] == 1),
        "{v}"
    );
    // a campaign of the database's own revision is fitted without that remark
    let (_, stdout) = estimate_json(&old, &db);
    assert!(
        !stdout.contains("has no runs at numerics revision"),
        "{stdout}"
    );
}

#[test]
fn bad_input_gets_a_clear_error() {
    let dir = temp_dir("estimate-bad");
    let db = dir.join("db.sqlite");
    let refused = |out: Output, parts: &[&str]| {
        assert!(!out.status.success(), "accepted: {}", text(&out.stdout));
        let err = text(&out.stderr);
        for p in parts {
            assert!(err.contains(p), "{err:?} lacks {p:?}");
        }
    };
    refused(
        estimate(&dir.join("nope.toml"), &db, &[]),
        &["nope.toml", "cannot read"],
    );
    for n in ["0", "-3"] {
        let file = campaign_file(&dir, "n", n, r#""smooth""#, "");
        refused(
            estimate(&file, &db, &[]),
            &[&format!("particles = {n}"), "allowed range is [4, 200000]"],
        );
    }
    let coulomb = campaign_file(&dir, "c", "500", r#""coulomb""#, "");
    refused(
        estimate(&coulomb, &db, &[]),
        &["model coulomb", "no data for a cost estimate", "--db"],
    );
    let ok = campaign_file(&dir, "ok", "500", r#""smooth""#, "");
    refused(estimate(&ok, &db, &["--workers", "0"]), &["--workers"]);
    refused(estimate(&ok, &db, &["--workers", "-2"]), &["--workers"]);
    assert!(
        !db.exists(),
        "an estimate or a refused command created the database"
    );
}

/// An estimate and an export only read their source: a database of an older schema (the
/// committed paper500 one) is read through an upgraded snapshot and stays byte for byte.
#[test]
fn estimate_and_export_leave_an_older_database_untouched() {
    let dir = std::env::temp_dir().join(format!("oddflow-untouched-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let db = dir.join("old.sqlite");
    let src = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("docs/results/paper500/paper500.sqlite");
    std::fs::copy(&src, &db).unwrap();
    let before = std::fs::read(&db).unwrap();
    let campaign = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("campaigns/smoke.toml");
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_oddflow"))
        .arg("campaign")
        .arg(&campaign)
        .arg("--estimate")
        .arg("--db")
        .arg(&db)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(
        String::from_utf8_lossy(&out.stdout).contains("finished runs"),
        "fitted on the stored runs: {}",
        String::from_utf8_lossy(&out.stdout)
    );
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_oddflow"))
        .arg("export")
        .arg("--db")
        .arg(&db)
        .arg("--to")
        .arg(dir.join("copy.sqlite"))
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(
        std::fs::read(&db).unwrap() == before,
        "the source was written"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
