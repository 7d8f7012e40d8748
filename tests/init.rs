//! `oddflow run --init FILE [--frame K]`: a run started from a frame of an extended-XYZ
//! file. From a frame oddflow wrote at strain γ it starts with the stress the original
//! run had at γ, to rounding (the contact history and the step control's memory are not
//! in a frame, so the two runs part after that at the level of the integration error);
//! its folder keeps the frame, so a run killed before its first checkpoint starts again
//! the same; every malformed file, frame and flag is refused by name; and a property
//! test feeds truncated, garbled and hostile files to --init and folders to --resume:
//! an error every time, never a panic, and nothing written outside the folder.

mod support;

use proptest::prelude::*;
use std::path::Path;
use support::{assert_ok, oddflow, temp_dir, text};

/// `oddflow run` of a smooth scene of 100 particles with a trajectory every 0.5.
fn original(dir: &Path, flow: &str, rate: &str) {
    let out = oddflow()
        .args(["run", "--model", "smooth", "--flow", flow, "--phi", "0.6"])
        .args(["--rate", rate, "--particles", "100", "--strain", "1"])
        .args(["--trajectory-every", "0.5", "--out"])
        .arg(dir)
        .output()
        .unwrap();
    assert_ok(&out);
}

/// The rows of a time series: strain and the three stress components.
fn series(dir: &Path) -> Vec<[f64; 4]> {
    let body = std::fs::read_to_string(dir.join("timeseries.csv")).unwrap();
    body.lines()
        .skip(1)
        .map(|l| {
            let t: Vec<f64> = l.split(',').take(4).map(|v| v.parse().unwrap()).collect();
            [t[0], t[1], t[2], t[3]]
        })
        .collect()
}

/// The strain of frame `k` of a trajectory, from its comment line.
fn frame_time(dir: &Path, k: usize) -> f64 {
    let body = std::fs::read_to_string(dir.join("trajectory.xyz")).unwrap();
    let head = body
        .lines()
        .filter(|l| l.contains("Lattice="))
        .nth(k)
        .unwrap();
    let at = head.find(" Time=").unwrap() + 6;
    head[at..]
        .split_whitespace()
        .next()
        .unwrap()
        .parse()
        .unwrap()
}

fn continued(from: &Path, frame: &str, flow: &str, rate: &str, dir: &Path) {
    let out = oddflow()
        .args(["run", "--model", "smooth", "--flow", flow, "--rate", rate])
        .args(["--strain", "0.2", "--init"])
        .arg(from.join("trajectory.xyz"))
        .args(["--frame", frame, "--out"])
        .arg(dir)
        .output()
        .unwrap();
    assert_ok(&out);
}

/// The continued run's first sample is the stress of the frame's configuration, which
/// the original run sampled at the same step.
fn starts_with_the_frames_stress(flow: &str, rate: &str) {
    let first = temp_dir("init-original");
    original(&first, flow, rate);
    let next = temp_dir("init-continued");
    continued(&first, "1", flow, rate, &next);
    let at = frame_time(&first, 1);
    let reference = series(&first);
    let row = reference
        .iter()
        .find(|r| (r[0] - at).abs() < 1e-6)
        .expect("the original run sampled the frame's step");
    let start = series(&next)[0];
    assert_eq!(start[0], 0.0);
    for c in 1..4 {
        let scale = row[1].abs().max(row[2].abs()).max(row[3].abs());
        assert!(
            (start[c] - row[c]).abs() <= 1e-9 * scale,
            "{flow}: column {c}: {} continued, {} original",
            start[c],
            row[c]
        );
    }
    let summary: serde_json::Value =
        serde_json::from_slice(&std::fs::read(next.join("summary.json")).unwrap()).unwrap();
    assert!(
        summary["init"]
            .as_str()
            .unwrap()
            .ends_with("trajectory.xyz frame 1")
    );
    assert_eq!(summary["scene"]["particles"], 100);
    let phi = summary["scene"]["phi"].as_f64().unwrap();
    assert!((phi - 0.6).abs() < 1e-12, "phi {phi}");
    let _ = std::fs::remove_dir_all(&first);
    let _ = std::fs::remove_dir_all(&next);
}

#[test]
fn a_run_from_a_sheared_frame_starts_with_that_frames_stress() {
    starts_with_the_frames_stress("shear", "+1");
}

#[test]
fn a_run_from_an_extended_frame_starts_with_that_frames_stress() {
    starts_with_the_frames_stress("extension", "-1");
}

/// The folder keeps the frame: a run given --init and killed before its first checkpoint
/// (its checkpoint and outputs gone) starts again from the same frame, to the same bits.
#[test]
fn a_run_from_a_frame_resumed_before_its_first_checkpoint_is_the_same_run() {
    let first = temp_dir("init-source");
    original(&first, "shear", "+1");
    let dir = temp_dir("init-run");
    continued(&first, "-1", "shear", "+1", &dir);
    let want = std::fs::read(dir.join("timeseries.csv")).unwrap();
    for f in ["checkpoint.json", "timeseries.csv", "summary.json"] {
        let _ = std::fs::remove_file(dir.join(f));
    }
    let manifest = dir.join("run.json");
    let mut record: serde_json::Value =
        serde_json::from_slice(&std::fs::read(&manifest).unwrap()).unwrap();
    record["status"] = serde_json::json!("running");
    record.as_object_mut().unwrap().remove("strain_reached");
    std::fs::write(&manifest, serde_json::to_vec(&record).unwrap()).unwrap();
    std::fs::remove_dir_all(&first).unwrap();
    let out = oddflow()
        .args(["run", "--resume"])
        .arg(&dir)
        .output()
        .unwrap();
    assert_ok(&out);
    assert_eq!(std::fs::read(dir.join("timeseries.csv")).unwrap(), want);
    let _ = std::fs::remove_dir_all(&dir);
}

/// A small valid frame: 60 particles of oddflow's two sizes on a grid in a square cell with its
/// origin at 0, the way a user's own file may look.
fn user_frame() -> String {
    let n = 60;
    // oddflow's mixture (radii 1 and 1.4), here in the order the runner keeps them
    let radii = oddflow_runner::radii(n);
    let area: f64 = radii
        .iter()
        .map(|r| std::f64::consts::PI * r * r)
        .sum::<f64>()
        / 0.5;
    let l = area.sqrt();
    let mut s = format!(
        "{n}\nLattice=\"{l} 0 0 0 {l} 0 0 0 1\" Properties=species:S:1:pos:R:3:radius:R:1 pbc=\"T T F\"\n"
    );
    for (k, r) in radii.iter().enumerate() {
        let (i, j) = (k % 8, k / 8);
        let x = (i as f64 + 0.5) * l / 8.0;
        let y = (j as f64 + 0.5) * l / 8.0;
        s.push_str(&format!("A {x} {y} 0 {r}\n"));
    }
    s
}

fn init_run(file: &Path, extra: &[&str], out: &Path) -> std::process::Output {
    oddflow()
        .args([
            "run", "--model", "smooth", "--flow", "shear", "--rate", "+1",
        ])
        .args(["--strain", "0.1", "--init"])
        .arg(file)
        .args(extra)
        .arg("--out")
        .arg(out)
        .output()
        .unwrap()
}

#[test]
fn a_users_frame_runs_and_malformed_frames_are_refused_by_name() {
    let dir = temp_dir("init-user");
    let good = dir.join("good.xyz");
    std::fs::write(&good, user_frame()).unwrap();
    assert_ok(&init_run(&good, &[], &dir.join("good")));
    let frame = user_frame();
    let mut lines: Vec<String> = frame.lines().map(str::to_owned).collect();
    let with = |k: usize, line: &str| {
        let mut l = lines.clone();
        l[k] = line.to_owned();
        l.join("\n") + "\n"
    };
    let head = lines[1].clone();
    let first = lines[2].clone();
    let xy: Vec<&str> = first.split_whitespace().skip(1).take(2).collect();
    // particle 2 (small) on top of particle 1 (large)
    let overlapping = with(3, &format!("A {} {} 0 1", xy[0], xy[1]));
    // particle 2 made large: 21 large, 39 small
    let counts = with(3, &format!("{} 1.4", lines[3].strip_suffix(" 1").unwrap()));
    let cases: Vec<(&str, String, Vec<&str>, &str)> = vec![
        ("empty", String::new(), vec![], "holds no frame"),
        (
            "count",
            with(0, "sixty"),
            vec![],
            "should be a particle count",
        ),
        ("short", lines[..30].join("\n"), vec![], "is cut short"),
        (
            "nolattice",
            with(1, "Properties=species:S:1:pos:R:3:radius:R:1"),
            vec![],
            "no Lattice=",
        ),
        (
            "lattice8",
            with(1, &head.replacen("0 0 1\"", "0 1\"", 1)),
            vec![],
            "Lattice= holds 8 numbers",
        ),
        (
            "noradius",
            with(1, &head.replace(":radius:R:1", "")),
            vec![],
            "has no radius column",
        ),
        (
            "columns",
            with(2, "A 1 2 0"),
            vec![],
            "particle 1 has 4 columns",
        ),
        (
            "nan",
            with(2, "A nan 2 0 1.4"),
            vec![],
            "\"nan\" is not a finite number",
        ),
        (
            "z",
            with(2, &first.replace(" 0 1.4", " 3 1.4")),
            vec![],
            "z must be 0",
        ),
        (
            "size",
            with(2, &first.replace(" 1.4", " 1.2")),
            vec![],
            "radius 1.2",
        ),
        (
            "counts",
            counts,
            vec![],
            "21 large and 39 small particles; oddflow's N = 60 has 20 large and 40 small",
        ),
        (
            "skewed",
            with(1, &head.replacen(" 0 0 0 ", " 1 0 0 ", 1)),
            vec![],
            "Lees–Edwards",
        ),
        (
            "far",
            with(2, &first.replacen(&format!(" {} ", xy[0]), " 1e200 ", 1)),
            vec![],
            "more than 100 cells",
        ),
        ("overlap", overlapping, vec![], "overlapping by"),
        (
            "frame",
            frame.clone(),
            vec!["--frame", "1"],
            "--frame = 1: the file holds 1 frames; allowed range is [-1, 0]",
        ),
        (
            "negative",
            frame.clone(),
            vec!["--frame", "-2"],
            "--frame = -2",
        ),
        ("phi", frame.clone(), vec!["--phi", "0.5"], "--phi"),
    ];
    lines.clear();
    for (name, body, extra, says) in cases {
        let file = dir.join(format!("{name}.xyz"));
        std::fs::write(&file, &body).unwrap();
        let out_dir = dir.join(name);
        let o = init_run(&file, &extra, &out_dir);
        assert!(!o.status.success(), "{name} was accepted");
        assert_eq!(
            o.status.code(),
            Some(if name == "phi" { 2 } else { 1 }),
            "{name}"
        );
        assert!(
            text(&o.stderr).contains(says),
            "{name}: {}",
            text(&o.stderr)
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// How a file is spoiled: cut at a byte, bytes overwritten, a line duplicated or
/// dropped.
#[derive(Debug, Clone)]
enum Spoil {
    Cut(usize),
    Overwrite(usize, Vec<u8>),
    Duplicate(usize),
    Drop(usize),
}

fn spoil(bytes: &[u8], how: &Spoil) -> Vec<u8> {
    let lines = |b: &[u8]| -> Vec<Vec<u8>> {
        b.split_inclusive(|&c| c == b'\n')
            .map(<[u8]>::to_vec)
            .collect()
    };
    match how {
        Spoil::Cut(at) => bytes[..at % (bytes.len() + 1)].to_vec(),
        Spoil::Overwrite(at, with) => {
            let mut b = bytes.to_vec();
            for (k, c) in with.iter().enumerate() {
                let i = (at + k) % b.len();
                b[i] = *c;
            }
            b
        }
        Spoil::Duplicate(k) => {
            let mut l = lines(bytes);
            let i = k % l.len();
            let line = l[i].clone();
            l.insert(i, line);
            l.concat()
        }
        Spoil::Drop(k) => {
            let mut l = lines(bytes);
            l.remove(k % l.len());
            l.concat()
        }
    }
}

fn spoils() -> impl Strategy<Value = Spoil> {
    prop_oneof![
        any::<usize>().prop_map(Spoil::Cut),
        (
            any::<usize>(),
            proptest::collection::vec(any::<u8>(), 1..12)
        )
            .prop_map(|(a, w)| Spoil::Overwrite(a, w)),
        (
            any::<usize>(),
            proptest::sample::select(b"\"= -:\n0e".to_vec())
        )
            .prop_map(|(a, c)| Spoil::Overwrite(a, vec![c])),
        any::<usize>().prop_map(Spoil::Duplicate),
        any::<usize>().prop_map(Spoil::Drop),
    ]
}

/// Every file in `dir` and below, with its bytes.
fn tree(dir: &Path) -> std::collections::BTreeMap<std::path::PathBuf, Vec<u8>> {
    let mut out = std::collections::BTreeMap::new();
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            out.extend(tree(&p));
        } else {
            out.insert(p.clone(), std::fs::read(&p).unwrap());
        }
    }
    out
}

/// Whether the process ended as oddflow ends on an error it reports (exit 1, an
/// `error:` line), or succeeded: not a panic (101) nor a signal.
fn reported(o: &std::process::Output) -> bool {
    o.status.success() || (o.status.code() == Some(1) && text(&o.stderr).contains("error:"))
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]

    /// A spoiled --init file: a clear error or a run, never a panic; the spoiled file and
    /// its folder's other files are left as they were.
    #[test]
    fn spoiled_init_files_are_refused_or_run_never_panic(how in spoils()) {
        let dir = temp_dir("init-spoiled");
        let file = dir.join("frame.xyz");
        std::fs::write(&file, spoil(user_frame().as_bytes(), &how)).unwrap();
        let before = tree(&dir);
        let o = init_run(&file, &[], &dir.join("out"));
        prop_assert!(reported(&o), "{how:?}: {} {}", o.status, text(&o.stderr));
        let mut after = tree(&dir);
        after.retain(|p, _| !p.starts_with(dir.join("out")));
        prop_assert_eq!(after, before);
        let _ = std::fs::remove_dir_all(&dir);
    }

    /// A spoiled checkpoint or record of a stopped run: `--resume` reports an error or
    /// resumes, never panics, and writes nothing outside the folder.
    #[test]
    fn spoiled_run_folders_are_refused_or_resumed_never_panic(
        how in spoils(),
        which in proptest::sample::select(vec!["checkpoint.json", "run.json"]),
    ) {
        let root = temp_dir("resume-spoiled");
        let dir = root.join("run");
        let out = oddflow()
            .args(["run", "--model", "gear", "--flow", "shear", "--phi", "0.6", "--rate", "+1"])
            .args(["--particles", "60", "--strain", "0.4", "--checkpoint-every", "0.2", "--out"])
            .arg(&dir)
            .output()
            .unwrap();
        prop_assert!(out.status.success());
        let path = dir.join(which);
        let spoiled = spoil(&std::fs::read(&path).unwrap(), &how);
        std::fs::write(&path, &spoiled).unwrap();
        let o = oddflow()
            .current_dir(&root)
            .args(["run", "--strain", "0.6", "--resume"])
            .arg(&dir)
            .output()
            .unwrap();
        prop_assert!(reported(&o), "{how:?} in {which}: {} {}", o.status, text(&o.stderr));
        if !o.status.success() {
            prop_assert_eq!(std::fs::read(&path).unwrap(), spoiled, "{} was changed", which);
        }
        let outside: Vec<_> = tree(&root).into_keys().filter(|p| !p.starts_with(&dir)).collect();
        prop_assert!(outside.is_empty(), "written outside the folder: {outside:?}");
        let _ = std::fs::remove_dir_all(&root);
    }
}
