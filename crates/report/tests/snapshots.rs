//! Force-chain snapshots made by the real runner: a short shear run at φ = 0.65 writes the
//! files the report reads (the runner's file-name and format contract), and a second call
//! reuses them instead of running again.

use oddflow_report::plot::{ChainPanel, ChainsFigure, save};
use oddflow_report::snapshot::{SnapshotPlan, obtain, read, scene_for};
use oddflow_runner::Model;

use crate::common::temp_dir;

#[test]
fn runner_snapshot_is_read_and_drawn() {
    let dir = temp_dir("runner-snapshot");
    let plan = SnapshotPlan {
        dir: dir.join("snapshots"),
        strain: 0.1,
        particles: 40,
    };
    let scene = scene_for(Model::RatchetCcw, None, &plan);
    let path = obtain(Model::RatchetCcw, &scene, &plan).unwrap();
    assert_eq!(path, plan.dir.join("ratchet-ccw/snapshot_0000.1000.xyz"));
    let snap = read(&path).unwrap();
    assert_eq!(snap.particles.len(), 40);
    let [(ax, ay), (bx, by)] = snap.lattice;
    let area = (ax * by - ay * bx).abs();
    let disc: f64 = snap
        .particles
        .iter()
        .map(|p| std::f64::consts::PI * p.radius * p.radius)
        .sum();
    assert!(
        (disc / area - 0.65).abs() < 1e-6,
        "areal fraction {}",
        disc / area
    );
    assert!(
        snap.contacts
            .iter()
            .all(|c| c.i < 40 && c.j < 40 && c.normal_force.is_finite())
    );
    let modified = std::fs::metadata(&path).unwrap().modified().unwrap();
    assert_eq!(
        obtain(Model::RatchetCcw, &scene, &plan).unwrap(),
        path,
        "an existing snapshot is reused"
    );
    assert_eq!(
        std::fs::metadata(&path).unwrap().modified().unwrap(),
        modified
    );

    let fig = ChainsFigure {
        title: "test".into(),
        panels: vec![ChainPanel {
            title: "ratchet II".into(),
            snapshot: Some(snap),
        }],
    };
    let written = save(&fig, &dir, "chains").unwrap();
    assert!(
        std::fs::read_to_string(written.svg)
            .unwrap()
            .matches("<circle")
            .count()
            >= 40
    );
    assert!(std::fs::read(written.png).unwrap().starts_with(b"\x89PNG"));
}
