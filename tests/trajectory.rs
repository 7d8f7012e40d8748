//! `oddflow run --trajectory-every D`: one multi-frame extended-XYZ file whose frames
//! each carry their own cell (Lattice= and Origin=), and the contacts of each frame as
//! LAMMPS dump-local bonds. Read back here by a parser of its own and, where Python with
//! ASE and pandas is at hand (`ODDFLOW_PYTHON`, required in CI by
//! `ODDFLOW_REQUIRE_PYTHON=1`), by ASE and pandas themselves (tests/python/check_outputs.py).

mod support;

use std::path::{Path, PathBuf};
use std::process::Command;
use support::{WORKSPACE, assert_ok, oddflow, temp_dir, text};

/// One frame as read back: the two cell vectors, the origin, the strain, and per
/// particle (species, x, y, radius, id).
struct Frame {
    a1: [f64; 2],
    a2: [f64; 2],
    origin: [f64; 2],
    time: f64,
    particles: Vec<(String, f64, f64, f64, usize)>,
}

/// The quoted value of `key="..."` in an extended-XYZ comment line, as numbers.
fn quoted(line: &str, key: &str) -> Vec<f64> {
    let start = line
        .find(&format!("{key}=\""))
        .unwrap_or_else(|| panic!("no {key} in {line}"))
        + key.len()
        + 2;
    let len = line[start..].find('"').unwrap();
    line[start..start + len]
        .split_whitespace()
        .map(|t| t.parse().unwrap())
        .collect()
}

fn plain(line: &str, key: &str) -> f64 {
    let start = line.find(&format!(" {key}=")).unwrap() + key.len() + 2;
    line[start..]
        .split_whitespace()
        .next()
        .unwrap()
        .parse()
        .unwrap()
}

fn frames(path: &Path) -> Vec<Frame> {
    let body = std::fs::read_to_string(path).unwrap();
    let mut lines = body.lines();
    let mut out = Vec::new();
    while let Some(count) = lines.next() {
        let n: usize = count.trim().parse().unwrap();
        let head = lines.next().unwrap();
        let lattice = quoted(head, "Lattice");
        assert_eq!(lattice.len(), 9, "{head}");
        assert_eq!(&lattice[6..], &[0.0, 0.0, 1.0], "{head}");
        let origin = quoted(head, "Origin");
        assert!(
            head.contains("Properties=species:S:1:pos:R:3:radius:R:1:velo:R:3:spin:R:1:id:I:1"),
            "{head}"
        );
        let particles = (0..n)
            .map(|_| {
                let t: Vec<&str> = lines.next().unwrap().split_whitespace().collect();
                assert_eq!(t.len(), 10, "{t:?}");
                let num = |k: usize| t[k].parse::<f64>().unwrap();
                assert!((5..9).all(|k| num(k).is_finite()));
                (
                    t[0].to_owned(),
                    num(1),
                    num(2),
                    num(4),
                    t[9].parse().unwrap(),
                )
            })
            .collect();
        out.push(Frame {
            a1: [lattice[0], lattice[1]],
            a2: [lattice[3], lattice[4]],
            origin: [origin[0], origin[1]],
            time: plain(head, "Time"),
            particles,
        });
    }
    out
}

/// The blocks of contacts.dump: (timestep, rows of numbers).
fn dump(path: &Path) -> Vec<(u64, Vec<Vec<f64>>)> {
    let body = std::fs::read_to_string(path).unwrap();
    let lines: Vec<&str> = body.lines().collect();
    let mut out = Vec::new();
    let mut k = 0;
    while k < lines.len() {
        assert_eq!(lines[k], "ITEM: TIMESTEP");
        assert_eq!(lines[k + 2], "ITEM: NUMBER OF BONDS");
        assert!(lines[k + 4].starts_with("ITEM: BOX BOUNDS"));
        assert_eq!(
            lines[k + 8],
            "ITEM: BONDS id1 id2 normal_force tangential_force stuck rx ry"
        );
        let m: usize = lines[k + 3].parse().unwrap();
        let rows = lines[k + 9..k + 9 + m]
            .iter()
            .map(|l| l.split_whitespace().map(|t| t.parse().unwrap()).collect())
            .collect();
        out.push((lines[k + 1].parse().unwrap(), rows));
        k += 9 + m;
    }
    out
}

fn run(dir: &Path, flow: &str, model: &str, strain: &str, every: &str) {
    let out = oddflow()
        .args(["run", "--model", model, "--flow", flow, "--phi", "0.7"])
        .args(["--rate", "+1", "--particles", "60", "--strain", strain])
        .args(["--trajectory-every", every, "--out"])
        .arg(dir)
        .output()
        .unwrap();
    assert_ok(&out);
}

/// Checks one folder: frames at every Δγ with the cell of the run's area, each particle
/// inside its frame's cell, ids 1 … N, the last frame equal to the end snapshot, one
/// block of bonds per frame with the end snapshot's contacts.
fn check(dir: &Path, shear: bool, strain: f64, every: f64) {
    let fr = frames(&dir.join("trajectory.xyz"));
    let want = (strain / every + 1e-9).floor() as usize + 1;
    assert_eq!(fr.len(), want);
    let area: f64 = fr[0]
        .particles
        .iter()
        .map(|p| std::f64::consts::PI * p.3 * p.3)
        .sum::<f64>()
        / 0.7;
    for (k, f) in fr.iter().enumerate() {
        let det = f.a1[0] * f.a2[1] - f.a1[1] * f.a2[0];
        assert!(
            (det - area).abs() < 1e-9 * area,
            "frame {k}: area {det} vs {area}"
        );
        if shear {
            assert!((f.a1[0] - area.sqrt()).abs() < 1e-9 && f.a1[1] == 0.0);
        }
        assert!(f.time >= k as f64 * every - 1e-12 && f.time < k as f64 * every + 0.1);
        for (i, p) in f.particles.iter().enumerate() {
            assert_eq!(p.4, i + 1);
            assert_eq!(p.0, if p.3 > 1.0 { "He" } else { "H" });
            let (x, y) = (p.1 - f.origin[0], p.2 - f.origin[1]);
            let s1 = (x * f.a2[1] - y * f.a2[0]) / det;
            let s2 = (f.a1[0] * y - f.a1[1] * x) / det;
            assert!(
                (-1e-12..=1.0 + 1e-12).contains(&s1) && (-1e-12..=1.0 + 1e-12).contains(&s2),
                "frame {k}, particle {i} at ({s1}, {s2}) of the cell"
            );
        }
    }
    // the end snapshot is written by its own writer, to 10 decimals
    let name = format!("snapshot_{strain:09.4}");
    let snap = std::fs::read_to_string(dir.join(format!("{name}.xyz"))).unwrap();
    let last = fr.last().unwrap();
    for (line, p) in snap.lines().skip(2).zip(&last.particles) {
        let t: Vec<f64> = line
            .split_whitespace()
            .skip(1)
            .map(|v| v.parse().unwrap())
            .collect();
        assert!(
            (t[0] - p.1).abs() < 1e-9 && (t[1] - p.2).abs() < 1e-9,
            "{line}"
        );
    }
    let blocks = dump(&dir.join("contacts.dump"));
    let steps: Vec<u64> = blocks.iter().map(|b| b.0).collect();
    assert_eq!(steps, (0..want as u64).collect::<Vec<_>>());
    for (_, rows) in &blocks {
        for r in rows {
            assert_eq!(r.len(), 7);
            assert!((1.0..=60.0).contains(&r[0]) && (1.0..=60.0).contains(&r[1]));
            assert!(r[4] == 0.0 || r[4] == 1.0);
        }
    }
    let contacts = std::fs::read_to_string(dir.join(format!("{name}_contacts.csv"))).unwrap();
    assert_eq!(blocks.last().unwrap().1.len(), contacts.lines().count() - 1);
}

/// The interpreter with ASE and pandas: `ODDFLOW_PYTHON`, else `python3` when it has
/// both; `None` (the check skipped) unless `ODDFLOW_REQUIRE_PYTHON=1`.
fn python() -> Option<PathBuf> {
    let exe = std::env::var_os("ODDFLOW_PYTHON").map_or_else(|| "python3".into(), PathBuf::from);
    let has = Command::new(&exe)
        .args(["-c", "import ase, pandas"])
        .output()
        .is_ok_and(|o| o.status.success());
    let required = std::env::var("ODDFLOW_REQUIRE_PYTHON").is_ok_and(|v| v == "1");
    assert!(
        has || !required,
        "ODDFLOW_REQUIRE_PYTHON=1 but {} cannot import ase and pandas",
        exe.display()
    );
    has.then_some(exe)
}

#[test]
fn the_trajectory_carries_each_frames_cell_and_reads_back_in_ase() {
    let shear = temp_dir("trajectory-shear");
    run(&shear, "shear", "ratchet-cw", "1.5", "0.25");
    check(&shear, true, 1.5, 0.25);
    let extension = temp_dir("trajectory-extension");
    run(&extension, "extension", "gear", "1", "0.2");
    check(&extension, false, 1.0, 0.2);
    match python() {
        Some(py) => {
            let out = Command::new(py)
                .arg(Path::new(WORKSPACE).join("tests/python/check_outputs.py"))
                .args([&shear, &extension])
                .output()
                .unwrap();
            assert_ok(&out);
            assert_eq!(text(&out.stdout).matches("ok ").count(), 2);
        }
        None => eprintln!("SKIPPED: the ASE and pandas check (no python3 with ase and pandas)"),
    }
    let _ = std::fs::remove_dir_all(&shear);
    let _ = std::fs::remove_dir_all(&extension);
}

#[test]
fn bad_trajectory_intervals_are_refused_by_name() {
    let dir = temp_dir("trajectory-bad");
    let base = [
        "run",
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
        "1",
    ];
    let out_dir = dir.join("out");
    let out = out_dir.to_str().unwrap();
    for (extra, says) in [
        (
            vec!["--trajectory-every", "-0.5", "--out", out],
            "--trajectory-every = -0.5: allowed range is (0, inf) strain",
        ),
        (
            vec!["--trajectory-every", "0", "--out", out],
            "--trajectory-every = 0: allowed range is (0, inf) strain",
        ),
        (
            vec!["--trajectory-every", "1e-6", "--out", out],
            "allowed: at most 100000 frames",
        ),
        (
            vec!["--trajectory-every", "0.5"],
            "--trajectory-every needs --out DIR",
        ),
    ] {
        let o = oddflow().args(base).args(&extra).output().unwrap();
        assert!(!o.status.success(), "{extra:?} was accepted");
        assert!(
            text(&o.stderr).contains(says),
            "{extra:?}: {}",
            text(&o.stderr)
        );
        assert!(!out_dir.exists(), "{extra:?} wrote {}", out_dir.display());
    }
    let _ = std::fs::remove_dir_all(&dir);
}
