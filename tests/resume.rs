//! One run as a job that survives its end: `oddflow run --out DIR` checkpoints, a SIGTERM
//! or Ctrl-C stops it with its partial outputs and a resume line, a SIGKILL loses only
//! what came after the last checkpoint, and `oddflow run --resume DIR` ends with the same
//! bits as an uninterrupted run (its JSON summary but the wall time, and every file of
//! its folder, the trajectory included), on one thread and on two, and also when it
//! continues a finished run to a longer strain. Bad values and folders are refused by
//! name, and nothing in them is lost.

mod support;

use std::collections::BTreeMap;
use std::os::unix::process::ExitStatusExt;
use std::path::Path;
use std::process::{Child, Output, Stdio};
use std::time::Duration;
use support::{assert_ok, finish, oddflow, temp_dir, text, wait_for};

/// A ratchet scene (contact states, engagement and the error control carry over) small
/// enough for a few seconds a run.
const SCENE: [&str; 10] = [
    "--model",
    "ratchet-cw",
    "--flow",
    "shear",
    "--phi",
    "0.65",
    "--rate",
    "+1",
    "--particles",
    "80",
];
const LONG: Duration = Duration::from_secs(300);
/// The flags of the interrupted runs and their references: the trajectory files are
/// among the outputs compared bit for bit.
const TRAJECTORY_AND_CHECKPOINTS: &[&str] =
    &["--checkpoint-every", "0.5", "--trajectory-every", "0.25"];

/// What a run leaves: its JSON summary without the wall time, and every file of its
/// folder (summary.json without the wall time).
#[derive(Debug, PartialEq)]
struct Outputs {
    json: serde_json::Value,
    files: BTreeMap<String, Vec<u8>>,
}

fn without_wall(mut v: serde_json::Value) -> serde_json::Value {
    v.as_object_mut().unwrap().remove("wall_seconds");
    v
}

fn last_json(out: &Output) -> serde_json::Value {
    let stdout = text(&out.stdout);
    let last = stdout.lines().last().expect("a last line");
    without_wall(serde_json::from_str(last).expect("JSON on the last line"))
}

fn files(dir: &Path) -> BTreeMap<String, Vec<u8>> {
    let mut map = BTreeMap::new();
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        let mut bytes = std::fs::read(&path).unwrap();
        if name == "summary.json" {
            let v: serde_json::Value = serde_json::from_slice(&bytes).unwrap();
            bytes = serde_json::to_vec(&without_wall(v)).unwrap();
        }
        map.insert(name, bytes);
    }
    map
}

/// Asserts two runs left the same bits, naming the first file that differs.
fn same(got: &Outputs, want: &Outputs) {
    assert_eq!(got.json, want.json, "the JSON summaries differ");
    let names = |o: &Outputs| o.files.keys().cloned().collect::<Vec<_>>();
    assert_eq!(names(got), names(want), "the folders hold other files");
    for (name, bytes) in &want.files {
        assert!(got.files[name] == *bytes, "{name} differs");
    }
}

fn outputs(out: &Output, dir: &Path) -> Outputs {
    assert_ok(out);
    Outputs {
        json: last_json(out),
        files: files(dir),
    }
}

/// `oddflow run SCENE --strain S --out DIR --json` with `extra` flags.
fn run(dir: &Path, strain: &str, extra: &[&str]) -> Output {
    oddflow()
        .arg("run")
        .args(SCENE)
        .args(["--strain", strain, "--json", "--out"])
        .arg(dir)
        .args(extra)
        .output()
        .unwrap()
}

fn spawn(args: &[&str], dir: &Path, extra: &[&str]) -> Child {
    oddflow()
        .arg("run")
        .args(args)
        .arg(dir)
        .args(extra)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap()
}

/// The strain the checkpoint in `dir` reached, once there is one.
fn checkpoint_strain(dir: &Path) -> Option<f64> {
    let bytes = std::fs::read(dir.join("checkpoint.json")).ok()?;
    let v: serde_json::Value = serde_json::from_slice(&bytes).ok()?;
    v["state"]["strain"].as_f64()
}

fn signal(child: &Child, name: &str) {
    let status = std::process::Command::new("kill")
        .args([name, &child.id().to_string()])
        .status()
        .unwrap();
    assert!(status.success(), "kill {name} failed");
}

fn json_file(path: &Path) -> serde_json::Value {
    serde_json::from_slice(&std::fs::read(path).unwrap()).unwrap()
}

/// Starts the run, stops it with `sig` once its first checkpoint exists, and checks what
/// an interrupted run leaves: exit 128 + the signal's number, the line that resumes it,
/// a partial summary and a partial series that the full run's series begins with.
fn interrupt(dir: &Path, strain: &str, sig: &str, code: i32, full_series: &[u8]) {
    let child = spawn(
        &[&SCENE[..], &["--strain", strain, "--json", "--out"]].concat(),
        dir,
        TRAJECTORY_AND_CHECKPOINTS,
    );
    wait_for(LONG, "the first checkpoint", || {
        checkpoint_strain(dir).is_some()
    });
    signal(&child, sig);
    let out = finish(child, LONG);
    let stderr = text(&out.stderr);
    assert_eq!(out.status.code(), Some(code), "{stderr}");
    let resume = format!("oddflow run --resume {}", dir.display());
    assert!(stderr.contains(&resume), "{stderr}");
    let summary = json_file(&dir.join("summary.json"));
    assert_eq!(summary["partial"], serde_json::json!(true), "{summary}");
    assert_eq!(json_file(&dir.join("run.json"))["status"], "interrupted");
    let partial = std::fs::read(dir.join("timeseries.csv")).unwrap();
    let rows = partial.iter().filter(|&&b| b == b'\n').count();
    assert!(rows > 2, "a partial series of {rows} lines");
    assert!(
        full_series.starts_with(&partial),
        "the partial series is not the start of the full one"
    );
}

/// SIGTERM after the first checkpoint, a resume on `threads` threads killed (SIGKILL)
/// between two later checkpoints, and a second resume to the end: the same bits as the
/// uninterrupted run on one thread.
fn stopped_killed_and_resumed(threads: &str) {
    let reference_dir = temp_dir("resume-reference");
    let reference = outputs(
        &run(&reference_dir, "12", TRAJECTORY_AND_CHECKPOINTS),
        &reference_dir,
    );
    let dir = temp_dir("resume");
    let series = &reference.files["timeseries.csv"];
    interrupt(&dir, "12", "-TERM", 143, series);
    let stopped_at = checkpoint_strain(&dir).unwrap();
    let resume = ["--resume"];
    let mut child = spawn(&resume, &dir, &["--threads", threads, "--json"]);
    wait_for(LONG, "two more checkpoints", || {
        checkpoint_strain(&dir).is_some_and(|s| s > stopped_at + 0.9)
    });
    child.kill().unwrap();
    let killed = finish(child, LONG);
    assert_eq!(killed.status.signal(), Some(9), "{}", text(&killed.stderr));
    let out = oddflow()
        .args(["run", "--resume"])
        .arg(&dir)
        .args(["--threads", threads, "--json"])
        .output()
        .unwrap();
    same(&outputs(&out, &dir), &reference);
    let _ = std::fs::remove_dir_all(&dir);
    let _ = std::fs::remove_dir_all(&reference_dir);
}

#[test]
fn a_run_stopped_by_sigterm_and_killed_resumes_to_the_same_bits_on_one_thread() {
    stopped_killed_and_resumed("1");
}

#[test]
fn a_run_stopped_by_sigterm_and_killed_resumes_to_the_same_bits_on_two_threads() {
    if std::thread::available_parallelism().map_or(1, |n| n.get()) < 2 {
        eprintln!("SKIPPED: one core; --threads 2 is refused here");
        return;
    }
    stopped_killed_and_resumed("2");
}

/// Ctrl-C (SIGINT) stops a run the same way, with exit code 130.
#[test]
fn ctrl_c_stops_a_run_that_then_resumes_to_the_same_bits() {
    let reference_dir = temp_dir("sigint-reference");
    let reference = outputs(
        &run(&reference_dir, "10", TRAJECTORY_AND_CHECKPOINTS),
        &reference_dir,
    );
    let dir = temp_dir("sigint");
    interrupt(&dir, "10", "-INT", 130, &reference.files["timeseries.csv"]);
    let out = oddflow()
        .args(["run", "--json", "--resume"])
        .arg(&dir)
        .output()
        .unwrap();
    same(&outputs(&out, &dir), &reference);
    let _ = std::fs::remove_dir_all(&dir);
    let _ = std::fs::remove_dir_all(&reference_dir);
}

/// A finished run continued to a longer strain ends as a run of that strain from the
/// start (its folder also keeps the snapshot of the first end); a folder written by
/// another build is resumed with a warning that says so.
#[test]
fn a_finished_run_continued_to_a_longer_strain_is_the_longer_run() {
    let longer_dir = temp_dir("longer");
    let trajectory = ["--trajectory-every", "0.25"];
    let longer = outputs(&run(&longer_dir, "6", &trajectory), &longer_dir);
    let dir = temp_dir("continued");
    assert_ok(&run(&dir, "3", &trajectory));
    let refused = oddflow()
        .args(["run", "--resume"])
        .arg(&dir)
        .output()
        .unwrap();
    assert!(!refused.status.success());
    assert!(
        text(&refused.stderr).contains("the run is finished at strain 3; give --strain S"),
        "{}",
        text(&refused.stderr)
    );
    // as if another build had written the folder
    let manifest = dir.join("run.json");
    let mut record = json_file(&manifest);
    record["oddflow"] = serde_json::json!("0.0.0 (elsewhere)");
    std::fs::write(&manifest, serde_json::to_vec(&record).unwrap()).unwrap();
    let out = oddflow()
        .args(["run", "--json", "--strain", "6", "--resume"])
        .arg(&dir)
        .output()
        .unwrap();
    assert!(
        text(&out.stderr).contains("was written by oddflow 0.0.0 (elsewhere)"),
        "{}",
        text(&out.stderr)
    );
    let mut continued = outputs(&out, &dir);
    let mut longer = longer;
    // the folder's record remembers the other build, and is otherwise the longer run's
    let record = |o: &mut Outputs| -> serde_json::Value {
        serde_json::from_slice(&o.files.remove("run.json").unwrap()).unwrap()
    };
    let mut continued_record = record(&mut continued);
    let earlier = continued_record
        .as_object_mut()
        .unwrap()
        .remove("earlier_builds");
    assert_eq!(earlier, Some(serde_json::json!(["0.0.0 (elsewhere)"])));
    assert_eq!(continued_record, record(&mut longer));
    for extra in ["snapshot_0003.0000.xyz", "snapshot_0003.0000_contacts.csv"] {
        assert!(continued.files.remove(extra).is_some(), "{extra} missing");
    }
    assert_eq!(continued, longer);
    let _ = std::fs::remove_dir_all(&dir);
    let _ = std::fs::remove_dir_all(&longer_dir);
}

/// `--snapshots` ranges write one snapshot per strain of the range, with a list beside.
#[test]
fn snapshot_ranges_write_a_snapshot_at_each_strain() {
    let dir = temp_dir("ranges");
    let out = oddflow()
        .args([
            "run", "--model", "smooth", "--flow", "shear", "--phi", "0.5",
        ])
        .args(["--rate", "+1", "--particles", "60", "--strain", "1"])
        .args(["--snapshots", "0:0.5:0.25,1", "--out"])
        .arg(&dir)
        .output()
        .unwrap();
    assert_ok(&out);
    let mut xyz: Vec<String> = files(&dir)
        .into_keys()
        .filter(|n| n.ends_with(".xyz"))
        .collect();
    xyz.sort();
    let want: Vec<String> = [0.0, 0.25, 0.5, 1.0]
        .iter()
        .map(|s| format!("snapshot_{s:09.4}.xyz"))
        .collect();
    assert_eq!(xyz, want);
    let _ = std::fs::remove_dir_all(&dir);
}

/// Every refusal names its flag, exits non-zero and leaves the folder as it was.
#[test]
fn bad_values_and_folders_are_refused_by_name_and_lose_nothing() {
    let smooth = [
        "--model",
        "smooth",
        "--flow",
        "shear",
        "--phi",
        "0.5",
        "--rate",
        "+1",
        "--particles",
        "60",
        "--strain",
        "2",
    ];
    let dir = temp_dir("refusals");
    let run_dir = dir.join("run");
    let out = oddflow()
        .arg("run")
        .args(smooth)
        .arg("--out")
        .arg(&run_dir)
        .output()
        .unwrap();
    assert_ok(&out);
    let empty = dir.join("empty");
    std::fs::create_dir_all(&empty).unwrap();
    let garbled = dir.join("garbled");
    std::fs::create_dir_all(&garbled).unwrap();
    for (name, bytes) in files(&run_dir) {
        std::fs::write(garbled.join(name), bytes).unwrap();
    }
    // a checkpoint cut in half; one that parses but holds one particle of the 60; a
    // record that does not parse
    let copy = |name: &str| {
        let to = dir.join(name);
        std::fs::create_dir_all(&to).unwrap();
        for (file, bytes) in files(&run_dir) {
            std::fs::write(to.join(file), bytes).unwrap();
        }
        to
    };
    let (hostile, unreadable) = (copy("hostile"), copy("unreadable"));
    let ck = std::fs::read(garbled.join("checkpoint.json")).unwrap();
    std::fs::write(garbled.join("checkpoint.json"), &ck[..ck.len() / 2]).unwrap();
    let mut state = json_file(&hostile.join("checkpoint.json"));
    state["state"]["positions"] = serde_json::json!([state["state"]["positions"][0]]);
    std::fs::write(
        hostile.join("checkpoint.json"),
        serde_json::to_vec(&state).unwrap(),
    )
    .unwrap();
    std::fs::write(unreadable.join("run.json"), b"{\"oddflow\": ").unwrap();
    let (r, g, e) = (
        run_dir.to_str().unwrap(),
        garbled.to_str().unwrap(),
        empty.to_str().unwrap(),
    );
    let (h, u) = (hostile.to_str().unwrap(), unreadable.to_str().unwrap());
    fn fresh<'a>(smooth: &[&'a str], extra: &[&'a str]) -> Vec<&'a str> {
        [smooth, extra].concat()
    }
    let cases: Vec<(Vec<&str>, String)> = vec![
        (
            fresh(&smooth, &["--out", e, "--checkpoint-every", "0"]),
            "--checkpoint-every = 0: allowed range is (0, inf)".into(),
        ),
        (
            fresh(&smooth, &["--out", e, "--checkpoint-every", "-1"]),
            "--checkpoint-every = -1: allowed range is (0, inf)".into(),
        ),
        (
            fresh(&smooth, &["--out", e, "--checkpoint-every", "inf"]),
            "--checkpoint-every = inf: allowed range".into(),
        ),
        (
            fresh(&smooth, &["--checkpoint-every", "1"]),
            "--checkpoint-every needs --out DIR".into(),
        ),
        (
            fresh(&smooth, &["--out", r]),
            format!("--out {r}: the folder holds a run already"),
        ),
        (
            fresh(&smooth, &["--out", e, "--snapshots", "0:2:0"]),
            "--snapshots: step 0 in `0:2:0`: allowed range is (0, inf)".into(),
        ),
        (
            fresh(&smooth, &["--out", e, "--snapshots", "0:2:-1"]),
            "--snapshots: step -1".into(),
        ),
        (
            fresh(&smooth, &["--out", e, "--snapshots", "2:1:0.5"]),
            "allowed: from <= to".into(),
        ),
        (
            fresh(&smooth, &["--out", e, "--snapshots", "-1"]),
            "--snapshots: strain -1 in `-1`: allowed range is [0, inf)".into(),
        ),
        (
            vec!["--resume", e],
            format!("--resume {e}: no run to resume: {e}/run.json does not exist"),
        ),
        (
            vec!["--resume", g, "--strain", "4"],
            format!("--resume {g}: checkpoint {g}/checkpoint.json does not parse"),
        ),
        (
            vec!["--resume", h, "--strain", "4"],
            format!(
                "--resume {h}: checkpoint {h}/checkpoint.json holds 1 positions (finite ones for the scene's 60 particles expected)"
            ),
        ),
        (
            vec!["--resume", u],
            format!("--resume {u}: {u}/run.json does not parse"),
        ),
        (
            vec!["--resume", r, "--strain", "0.5"],
            "--strain = 0.5: allowed range with --resume is (".into(),
        ),
        (
            vec!["--resume", r, "--strain", "-3"],
            "--strain = -3: allowed range with --resume".into(),
        ),
        (
            vec!["--resume", r, "--strain", "auto"],
            "--strain auto: with --resume, a number".into(),
        ),
        (
            vec!["--resume", r, "--strain", "4", "--checkpoint-every", "-0.5"],
            "--checkpoint-every = -0.5".into(),
        ),
        (
            vec!["--resume", r, "--phi", "0.4"],
            "'--resume <DIR>' cannot be used with '--phi <PHI>'".into(),
        ),
        (
            vec!["--resume", r, "--out", e],
            "'--resume <DIR>' cannot be used with '--out <OUT>'".into(),
        ),
    ];
    let all = || [&run_dir, &garbled, &empty, &hostile, &unreadable].map(|d| files(d));
    let before = all();
    for (args, says) in cases {
        let out = oddflow().arg("run").args(&args).output().unwrap();
        let stderr = text(&out.stderr);
        assert!(!out.status.success(), "{args:?} was accepted");
        assert!(
            stderr.contains(&says),
            "{args:?}: expected {says:?} in\n{stderr}"
        );
        assert!(!stderr.contains("unexpected argument"), "{stderr}");
    }
    assert!(all() == before, "a refused command changed a folder");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_folder_a_process_runs_in_is_refused_to_a_second_until_the_first_ends() {
    let dir = temp_dir("locked");
    let child = spawn(
        &[&SCENE[..], &["--strain", "500", "--out"]].concat(),
        &dir,
        &["--checkpoint-every", "0.2"],
    );
    wait_for(LONG, "the first checkpoint", || {
        checkpoint_strain(&dir).is_some()
    });
    let busy = "another oddflow process is running in this folder";
    // a resume, and a fresh run into the same folder
    let fresh = [&SCENE[..], &["--strain", "1", "--out"]].concat();
    for args in [&["--resume"][..], &fresh] {
        let out = oddflow().arg("run").args(args).arg(&dir).output().unwrap();
        assert!(!out.status.success());
        assert!(text(&out.stderr).contains(busy), "{}", text(&out.stderr));
    }
    // killed, the first process holds nothing: the folder resumes
    let mut child = child;
    child.kill().unwrap();
    let _ = finish(child, LONG);
    let reached = checkpoint_strain(&dir).unwrap();
    let end = format!("{}", reached + 0.2);
    let out = oddflow()
        .args(["run", "--resume"])
        .arg(&dir)
        .args(["--strain", &end])
        .output()
        .unwrap();
    assert_ok(&out);
    assert_eq!(json_file(&dir.join("run.json"))["status"], "finished");
    let _ = std::fs::remove_dir_all(&dir);
}
