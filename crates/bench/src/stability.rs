//! Sections `stability` and `long`: the slow numerical-stability cases of the benchmark:
//! gear particles past frictional jamming, stiffness and regularisation sweeps, and long
//! runs with hundreds of Kraynik–Reinelt retrims and a restart from a checkpoint
//! half-way (`long` runs these alone). Each case ends in a correct result or a recorded
//! failure; the table says which.

use crate::Section;
use oddflow_runner::{Checkpointing, Flow, Model, RunError, RunOptions, RunResult, Scene, run};
use std::fmt::Write as _;
use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};

fn outcome(r: &Result<RunResult, RunError>) -> String {
    match r {
        Ok(r) => format!(
            "ok: η = {:.2} ± {:.2}, Z = {:.2}, max overlap {:.2e}, max stretch {:.2e}",
            r.eta, r.eta_se, r.z, r.max_overlap, r.max_stretch
        ),
        Err(e) => format!("failed (recorded): {e}"),
    }
}

/// Runs the stability cases and returns their Markdown table.
pub(crate) fn section(quick: bool, out: &Path) -> anyhow::Result<String> {
    let n = if quick { 120 } else { 300 };
    let mut s = format!("## Numerical stability (N = {n})\n\n| case | outcome |\n|---|---|\n");
    for phi in [0.76, 0.78, 0.8] {
        let sc = Scene {
            average_from: Some(0.5),
            ..Scene::new(
                Model::Gear,
                Flow::Shear,
                phi,
                1,
                1,
                n,
                if quick { 1.0 } else { 3.0 },
            )
        };
        writeln!(
            s,
            "| gear, shear, φ = {phi} | {} |",
            outcome(&run(&sc, &RunOptions::default()))
        )?;
    }
    for (model, base) in [(Model::Smooth, 1e4), (Model::Gear, 3e4)] {
        for factor in [0.1, 1.0, 10.0, 100.0] {
            let mut sc = Scene {
                average_from: Some(1.0),
                ..Scene::new(
                    model,
                    Flow::Shear,
                    0.7,
                    1,
                    1,
                    n,
                    if quick { 3.0 } else { 8.0 },
                )
            };
            sc.numerics.kn = Some(base * factor);
            sc.numerics.kt = Some(base * factor / 2.0);
            writeln!(
                s,
                "| {model}, φ = 0.7, k_n = {:.0e}, k_t = {:.0e} | {} |",
                base * factor,
                base * factor / 2.0,
                outcome(&run(&sc, &RunOptions::default()))
            )?;
        }
    }
    for delta in [1e-3, 1e-4, 1e-5] {
        let mut sc = Scene {
            average_from: Some(0.5),
            ..Scene::new(Model::Smooth, Flow::Shear, 0.75, 1, 1, n, 1.5)
        };
        sc.numerics.delta = delta;
        writeln!(
            s,
            "| smooth, φ = 0.75, δ = {delta:e} | {} |",
            outcome(&run(&sc, &RunOptions::default()))
        )?;
    }
    s.push_str(&long_rows(quick, out)?);
    Ok(s)
}

/// The long runs alone (`--sections long`) under their own heading.
pub(crate) fn long_section(quick: bool, out: &Path) -> anyhow::Result<String> {
    Ok(format!(
        "## Long runs (ratchet I, φ = 0.6, N = 100)\n\n| case | outcome |\n|---|---|\n{}",
        long_rows(quick, out)?
    ))
}

/// The long runs: rows of the stability table.
fn long_rows(quick: bool, out: &Path) -> anyhow::Result<String> {
    let long = if quick { 40.0 } else { 200.0 };
    let mut s = String::new();
    for flow in [Flow::Extension, Flow::Shear] {
        writeln!(
            s,
            "| {flow}, {long} strain units, restart half-way | {} |",
            long_run(flow, long, out)?
        )?;
    }
    Ok(s)
}

fn long_run(flow: Flow, strain: f64, out: &Path) -> anyhow::Result<String> {
    let sc = Scene {
        average_from: Some(5.0),
        ..Scene::new(Model::RatchetCw, flow, 0.6, 1, 3, 100, strain)
    };
    let whole = run(&sc, &RunOptions::default());
    // the same run stopped at half the strain: its largest overlap against the whole run's
    // tells whether overlaps grow over the second half
    let first_half = run(
        &Scene {
            strain: 0.5 * strain,
            ..sc.clone()
        },
        &RunOptions::default(),
    );
    let runs = out.join("runs");
    let path = runs.join(format!("{}-{flow}.ckpt", Section::Stability.name()));
    let _ = std::fs::remove_file(&path);
    let stop = AtomicBool::new(false);
    let half = 0.5 * strain;
    let progress = |p: oddflow_runner::Progress| {
        if p.strain >= half {
            stop.store(true, Ordering::Relaxed);
        }
    };
    let ck = Checkpointing {
        path: path.clone(),
        every: strain / 10.0,
    };
    let first = run(
        &sc,
        &RunOptions {
            checkpoint: Some(ck.clone()),
            stop: Some(&stop),
            progress: Some(&progress),
            ..Default::default()
        },
    );
    let resumed = run(
        &sc,
        &RunOptions {
            checkpoint: Some(ck),
            ..Default::default()
        },
    );
    let same = match (&whole, &resumed) {
        (Ok(a), Ok(b)) => {
            let strip = |r: &RunResult| {
                serde_json::to_string(&RunResult {
                    wall_seconds: 0.0,
                    engagement: None,
                    fabric_d: 0.0,
                    fabric_g: 0.0,
                    ..r.clone()
                })
                .unwrap_or_default()
            };
            strip(a) == strip(b)
        }
        _ => false,
    };
    let interrupted = matches!(first, Err(RunError::Interrupted { .. }));
    let growth = match (&first_half, &whole) {
        (Ok(a), Ok(b)) => format!(
            "max overlap over strain 5 … {}: {:.2e}, over 5 … {strain}: {:.2e}",
            0.5 * strain,
            a.max_overlap,
            b.max_overlap
        ),
        _ => "half-length run failed".into(),
    };
    Ok(format!(
        "{}; {growth}; interrupted half-way: {interrupted}; resumed result bit-identical: {same}",
        outcome(&whole)
    ))
}
