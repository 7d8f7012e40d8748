//! The command-line contract of `oddflow run`: bad numbers, negative ones included, are
//! refused with the field's name and its allowed range, and exit non-zero.

use std::process::Command;

fn run_with(args: &[&str]) -> (bool, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_oddflow"))
        .arg("run")
        .args(args)
        .output()
        .unwrap();
    (
        out.status.success(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// A successful `oddflow run` with `args` (which ask for `--json`): its summary, the JSON
/// object on the last line of stdout.
fn run_json<S: AsRef<std::ffi::OsStr>>(args: &[S]) -> serde_json::Value {
    let out = Command::new(env!("CARGO_BIN_EXE_oddflow"))
        .arg("run")
        .args(args)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let stdout = String::from_utf8_lossy(&out.stdout);
    let last = stdout.lines().last().expect("a last line");
    serde_json::from_str(last).expect("JSON on the last line")
}

const BASE: [&str; 12] = [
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
    "0.01",
];

fn with(flag: &str, value: &str) -> Vec<String> {
    let mut v: Vec<String> = BASE.iter().map(|s| s.to_string()).collect();
    match v.iter().position(|a| a == flag) {
        Some(i) => v[i + 1] = value.to_string(),
        None => {
            v.push(flag.to_string());
            v.push(value.to_string());
        }
    }
    v
}

#[test]
fn negative_numbers_are_refused_by_range_naming_the_field() {
    for (flag, value, field) in [
        ("--phi", "-0.2", "phi = -0.2: allowed range is (0, 0.8]"),
        (
            "--strain",
            "-3",
            "strain = -3: allowed range is (0, 100000]",
        ),
        (
            "--particles",
            "-5",
            "particles = -5: allowed range is [4, 200000]",
        ),
        (
            "--seed",
            "-1",
            "seed = -1: allowed range is [0, 18446744073709551615]",
        ),
        (
            "--d-max",
            "-0.001",
            "numerics.d_max = -0.001: allowed range is (0, 0.1]",
        ),
        (
            "--kn",
            "-10",
            "numerics.kn = -10: allowed range is (0, 1000000000]",
        ),
        (
            // the default control (stress) takes a relative tolerance of up to 0.1
            "--tolerance",
            "-1e-5",
            "numerics.tolerance = -0.00001: allowed range is (0, 0.1]",
        ),
        // a negative number in scientific notation is a number too
        (
            "--d-max",
            "-2e-3",
            "numerics.d_max = -0.002: allowed range is (0, 0.1]",
        ),
    ] {
        let args = with(flag, value);
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        let (ok, stderr) = run_with(&args);
        assert!(!ok, "{flag} {value} was accepted");
        assert!(
            stderr.contains(field),
            "{flag} {value}: expected {field:?} in\n{stderr}"
        );
        assert!(!stderr.contains("unexpected argument"), "{stderr}");
    }
}

#[test]
fn friction_flags_are_refused_by_range_and_by_model() {
    let ratchet = |extra: &[&str]| {
        let mut v = with("--model", "ratchet-cw");
        v.extend(extra.iter().map(|s| s.to_string()));
        v
    };
    for (args, expect) in [
        (
            ratchet(&["--mu-lock", "-1"]),
            "mu_lock = -1: allowed range is [0, 1000000]",
        ),
        (
            ratchet(&["--mu-free", "-0.5"]),
            "mu_free = -0.5: allowed range is [0, 1000000]",
        ),
        (
            ratchet(&["--mu-lock", "0.5", "--mu-free", "1"]),
            "mu_free = 1: allowed range is [0, mu_lock = 0.5]",
        ),
        (
            ratchet(&["--rule", "sideways"]),
            "allowed: centre, slip, one-way, centre-hold",
        ),
        (
            ratchet(&["--rule", "slip", "--events", "lagged"]),
            "need events = \"consistent\"",
        ),
        (with("--model", "coulomb"), "mu: required for model coulomb"),
        (
            {
                let mut v = with("--model", "coulomb");
                v.extend(["--mu".to_string(), "-2".to_string()]);
                v
            },
            "mu = -2: allowed range is [0, 1000000]",
        ),
        (
            {
                let mut v = with("--model", "gear");
                v.extend(["--mu".to_string(), "1".to_string()]);
                v
            },
            "mu: only for model coulomb",
        ),
        (
            {
                let mut v = with("--model", "smooth");
                v.extend(["--rule".to_string(), "slip".to_string()]);
                v
            },
            "rule = slip: only for the ratchets",
        ),
    ] {
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        let (ok, stderr) = run_with(&args);
        assert!(!ok, "{args:?} was accepted");
        assert!(
            stderr.contains(expect),
            "{args:?}: expected {expect:?} in\n{stderr}"
        );
    }
    // the defaults written out are accepted (inf engaged, 0 free)
    let args = ratchet(&["--mu-lock", "inf", "--mu-free", "0", "--rule", "centre"]);
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    let (ok, stderr) = run_with(&args);
    assert!(ok, "{stderr}");
}

#[test]
fn unknown_events_mode_names_the_allowed_values() {
    let args = with("--events", "sometimes");
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    let (ok, stderr) = run_with(&args);
    assert!(!ok);
    assert!(stderr.contains("allowed: lagged, consistent"), "{stderr}");
}

#[test]
fn json_summary_is_the_last_line_and_names_its_fields_and_numerics() {
    let v = run_json(&[
        "--model",
        "ratchet-ccw",
        "--flow",
        "shear",
        "--phi",
        "0.5",
        "--rate",
        "-1",
        "--particles",
        "60",
        "--strain",
        "0.2",
        "--average-from",
        "0.1",
        "--json",
    ]);
    for field in [
        "eta",
        "eta_se",
        "lambda",
        "lambda_over_eta",
        "theta",
        "n1",
        "psi1",
        "p",
        "z",
        "stuck_fraction",
        "max_overlap",
        "max_stretch",
        "kn",
        "kt",
        "steps",
        "strain",
        "samples",
    ] {
        assert!(v.get(field).is_some(), "missing {field} in {v}");
    }
    assert!(v["eta"].as_f64().unwrap() > 1.0);
    // the production window: an explicit start, said to be one, with its checks
    let st = &v["steady_state"];
    assert_eq!(st["window"], "average_from", "{v}");
    assert_eq!(st["ended_by"], "strain", "{v}");
    assert!(st["from_strain"].as_f64().unwrap() >= 0.1, "{v}");
    assert!(st["steady"].is_boolean() && st["statistical_inefficiency"].as_f64().unwrap() >= 1.0);
    assert!(st["effective_samples"].as_f64().unwrap() > 0.0, "{v}");
    // ratchet results carry their engagement statistics
    let e = &v["engagement"];
    assert!(
        e["lifetime_steps"].is_number() && e["histogram"].is_array(),
        "{v}"
    );
}

/// The cluster commands refuse bad values, negative ones included, naming the flag; none
/// of them creates or changes a database on the way.
#[test]
fn cluster_flags_are_refused_by_range_naming_the_field() {
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("cli-cluster-flags");
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let db = dir.join("never.sqlite");
    let db_s = db.to_string_lossy().into_owned();
    let smoke = concat!(env!("CARGO_MANIFEST_DIR"), "/campaigns/smoke.toml");
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let too_many = (cores + 1).to_string();
    let cases: Vec<(Vec<&str>, &[&str])> = vec![
        (
            vec!["worker", "--db", &db_s, "--lease-timeout", "-3"],
            &["--lease-timeout", "allowed"],
        ),
        (
            vec!["worker", "--db", &db_s, "--heartbeat", "0"],
            &["--heartbeat", "allowed"],
        ),
        (
            vec!["worker", "--db", &db_s, "--db-retry", "-1"],
            &["--db-retry", "allowed"],
        ),
        (
            vec!["worker", "--db", &db_s, "--slots", "0"],
            &["--slots", "1.."],
        ),
        (vec!["worker", "--db", &db_s, "--slots", "-2"], &["--slots"]),
        (
            vec![
                "worker",
                "--db",
                &db_s,
                "--slots",
                "2",
                "--threads-per-job",
                &too_many,
            ],
            &["threads-per-job", "--oversubscribe"],
        ),
        (
            vec!["slurm", smoke, "--db", &db_s, "--tasks", "2"],
            &["--db", "postgres://"],
        ),
        (
            vec![
                "slurm",
                smoke,
                "--db",
                "postgres://u@127.0.0.1:1/x",
                "--tasks",
                "0",
            ],
            &["--tasks", "1..=100000"],
        ),
        (
            vec![
                "slurm",
                smoke,
                "--db",
                "postgres://u@127.0.0.1:1/x",
                "--tasks",
                "-4",
            ],
            &["--tasks"],
        ),
        (
            vec![
                "slurm",
                smoke,
                "--db",
                "postgres://u@127.0.0.1:1/x",
                "--tasks",
                "2",
                "--time",
                "25:00",
            ],
            &["--time", "HH:MM:SS"],
        ),
        (
            vec!["export", "--db", &db_s, "--to", &db_s],
            &["same database"],
        ),
        (
            vec!["status", "--db", "mysql://u@h/x"],
            &["--db", "postgres:// URL"],
        ),
    ];
    for (args, needles) in cases {
        let out = Command::new(env!("CARGO_BIN_EXE_oddflow"))
            .args(&args)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success(), "{args:?} was accepted");
        for n in needles {
            assert!(err.contains(n), "{args:?}: {n:?} not in:\n{err}");
        }
    }
    assert!(!db.exists(), "a refused command created the database");
}

#[test]
fn thread_counts_outside_the_cores_are_refused_and_every_count_gives_the_same_bits() {
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let range = format!("allowed range is [1, {cores}]");
    for value in ["-1".to_string(), "0".to_string(), (cores + 1).to_string()] {
        let args = with("--threads", &value);
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        let (ok, stderr) = run_with(&args);
        assert!(!ok, "--threads {value} was accepted");
        assert!(
            stderr.contains(&format!("threads = {value}: {range}")),
            "--threads {value}: {stderr}"
        );
    }
    // a system large enough for a parallel factorisation: the JSON summary of one thread
    // and of every core agree in every field but the timings
    let summary = |threads: usize| {
        let mut args = with("--particles", "1200");
        args.extend([
            "--threads".to_string(),
            threads.to_string(),
            "--json".to_string(),
        ]);
        let mut v = run_json(&args);
        let map = v.as_object_mut().unwrap();
        map.retain(|k, _| !k.contains("wall") && !k.contains("seconds") && !k.contains("rss"));
        v
    };
    assert_eq!(summary(1), summary(cores));
}

/// `--strain auto` needs a target and a largest strain, each in range; the messages name
/// the field and its range, negative numbers included.
#[test]
fn automatic_length_flags_are_refused_naming_the_field() {
    let auto = |extra: &[&str]| {
        let mut v: Vec<String> = with("--strain", "auto");
        v.extend(extra.iter().map(|s| s.to_string()));
        let args: Vec<&str> = v.iter().map(String::as_str).collect();
        run_with(&args)
    };
    for (extra, expected) in [
        (&[][..], "--strain auto needs --target-se"),
        (
            &["--target-se", "0.01"][..],
            "--strain auto needs --max-strain",
        ),
        (
            &["--target-se", "0", "--max-strain", "20"][..],
            "target_se = 0: allowed range is (0, 1)",
        ),
        (
            &["--target-se", "-0.01", "--max-strain", "20"][..],
            "target_se = -0.01: allowed range is (0, 1)",
        ),
        (
            &["--target-se", "1.5", "--max-strain", "20"][..],
            "target_se = 1.5: allowed range is (0, 1)",
        ),
        (
            &["--target-se", "0.01", "--max-strain", "3"][..],
            "max_strain = 3: allowed range is [5, 100000]",
        ),
        (
            &["--target-se", "0.01", "--max-strain", "-20"][..],
            "max_strain = -20: allowed range is [5, 100000]",
        ),
    ] {
        let (ok, stderr) = auto(extra);
        assert!(!ok, "{extra:?} was accepted");
        assert!(
            stderr.contains(expected),
            "{extra:?}: expected {expected:?} in\n{stderr}"
        );
    }
    let args = with("--strain", "fifteen");
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    let (ok, stderr) = run_with(&args);
    assert!(
        !ok && stderr.contains("neither a number nor `auto`"),
        "{stderr}"
    );
    let mut args = with("--strain", "2");
    args.extend(["--target-se".to_string(), "0.01".to_string()]);
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    let (ok, stderr) = run_with(&args);
    assert!(!ok && stderr.contains("go with --strain auto"), "{stderr}");
}

#[test]
fn a_numerics_revision_flag_runs_that_revisions_settings_bit_for_bit() {
    // --numerics-revision 2 is revision 2's decision, relaxation and step control, and
    // the same run as those three flags given one by one
    let ratchet = |extra: &[&str]| {
        let mut args = vec![
            "--model",
            "ratchet-cw",
            "--flow",
            "shear",
            "--phi",
            "0.6",
            "--rate",
            "1",
            "--particles",
            "60",
            "--strain",
            "0.05",
            "--average-from",
            "0",
            "--json",
        ];
        args.extend_from_slice(extra);
        let mut v = run_json(&args);
        v.as_object_mut().unwrap().remove("wall_seconds");
        v
    };
    let preset = ratchet(&["--numerics-revision", "2"]);
    let by_hand = ratchet(&[
        "--events",
        "consistent",
        "--relaxation",
        "linear",
        "--step-control",
        "fastest",
    ]);
    assert_eq!(preset, by_hand);
    assert_ne!(preset, ratchet(&[]), "revision 2 is not today's default");
    // the current revision by number is the default
    assert_eq!(ratchet(&["--numerics-revision", "5"]), ratchet(&[]));
    // a flag overrides the preset
    let over = ratchet(&["--numerics-revision", "2", "--events", "refined"]);
    let by_hand = ratchet(&[
        "--events",
        "refined",
        "--relaxation",
        "linear",
        "--step-control",
        "fastest",
    ]);
    assert_eq!(over, by_hand);
}

#[test]
fn unpublished_revisions_and_settings_that_act_on_nothing_are_refused_by_name() {
    for bad in ["-1", "0", "6", "99999999999"] {
        let args = with("--numerics-revision", bad);
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        let (ok, stderr) = run_with(&args);
        assert!(!ok, "{bad}");
        assert!(
            stderr.contains("numerics-revision")
                && stderr.contains(bad)
                && stderr.contains("1 to 5"),
            "{bad}: {stderr}"
        );
    }
    // smooth particles never switch, and Euler advances no stretches
    for (flag, value, says) in [
        ("--events", "lagged", "numerics.events"),
        ("--relaxation", "linear", "numerics.relaxation"),
    ] {
        let args = with(flag, value);
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        let (ok, stderr) = run_with(&args);
        assert!(!ok && stderr.contains(says), "{flag}: {stderr}");
    }
    // a tolerance needs a control by the error
    let mut args = with("--step-control", "fastest");
    args.extend(["--tolerance".to_string(), "1e-3".to_string()]);
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    let (ok, stderr) = run_with(&args);
    assert!(
        !ok && stderr.contains("numerics.tolerance") && stderr.contains("fastest"),
        "{stderr}"
    );
}

#[test]
fn a_run_off_a_terminal_logs_a_progress_line_every_few_percent() {
    let args = with("--strain", "2");
    let out = Command::new(env!("CARGO_BIN_EXE_oddflow"))
        .arg("run")
        .args(&args)
        .output()
        .unwrap();
    assert!(out.status.success());
    let stderr = String::from_utf8_lossy(&out.stderr);
    let lines: Vec<&str> = stderr
        .lines()
        .filter(|l| l.starts_with("progress: strain "))
        .collect();
    // one line per 5 % (steps report every 32 steps, so a few may share one)
    assert!(lines.len() >= 10, "{stderr}");
    let percents: Vec<f64> = lines
        .iter()
        .map(|l| {
            let open = l.find('(').unwrap();
            let close = l.find(" %)").unwrap();
            l[open + 1..close].parse().unwrap()
        })
        .collect();
    assert!(percents.windows(2).all(|w| w[1] > w[0]), "{percents:?}");
    for l in &lines {
        assert!(
            l.contains("elapsed ") && l.contains("ETA ") && l.contains("steps "),
            "{l}"
        );
    }
    let eta: f64 = lines
        .last()
        .unwrap()
        .rsplit(' ')
        .next()
        .unwrap()
        .parse()
        .expect("η over the last strain once samples exist");
    assert!(eta > 1.0, "η of a suspension exceeds the solvent's: {eta}");
}
