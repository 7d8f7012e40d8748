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
    let out = Command::new(env!("CARGO_BIN_EXE_oddflow"))
        .args([
            "run",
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
        ])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let stdout = String::from_utf8_lossy(&out.stdout);
    let last = stdout.lines().last().expect("a last line");
    let v: serde_json::Value = serde_json::from_str(last).expect("JSON on the last line");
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
        assert!(v.get(field).is_some(), "missing {field} in {last}");
    }
    assert!(v["eta"].as_f64().unwrap() > 1.0);
    // ratchet results carry their engagement statistics
    let e = &v["engagement"];
    assert!(
        e["lifetime_steps"].is_number() && e["histogram"].is_array(),
        "{last}"
    );
}
