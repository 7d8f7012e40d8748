//! Section `front`: cost against error of every integrator at every step size, per
//! scene, against a reference run (midpoint, d_max = 5e-4) of the same initial state.
//! Each run is logged as it ends ([`log`]); the tables and the figure are built from the
//! log ([`tables`]), also from the logs of earlier benches (`--front-runs`).

mod log;
mod tables;

use crate::scenes::{SceneId, both_flows, scene, scene_key, select_scenes};
use crate::timed::timed;
use crate::{BenchArgs, Section};
use log::{RunId, log_front_run, read_records};
use oddflow_runner::{BenchFlags, Flow, Integrator, Model, StepControl};

/// The reference setting of every scene.
const REFERENCE: (Integrator, f64) = (Integrator::Midpoint, 5e-4);

/// The scenes of the mode, restricted by `--scenes`.
fn scenes(args: &BenchArgs) -> anyhow::Result<Vec<SceneId>> {
    let mut scenes: Vec<SceneId> = if args.quick {
        vec![
            (Model::Smooth, Flow::Shear, 0.7),
            (Model::Gear, Flow::Shear, 0.7),
            (Model::RatchetCw, Flow::Shear, 0.7),
            (Model::Smooth, Flow::Extension, 0.7),
        ]
    } else {
        both_flows(&Model::ALL, 0.7)
    };
    if !args.quick {
        scenes.push((Model::Gear, Flow::Shear, 0.75));
    }
    if !args.scenes.is_empty() {
        scenes = select_scenes(scenes, &args.scenes)?;
    }
    Ok(scenes)
}

/// The step sizes: `--d-values`, or the mode's default.
fn d_values(args: &BenchArgs) -> anyhow::Result<Vec<f64>> {
    if let Some(bad) = args.d_values.iter().find(|&&d| !(d > 5e-4 && d <= 0.05)) {
        anyhow::bail!("d-values: {bad} is out of range; allowed: 5e-4 < d_max <= 0.05");
    }
    Ok(if !args.d_values.is_empty() {
        args.d_values.clone()
    } else if args.quick {
        vec![4e-3, 2e-3, 1e-3]
    } else {
        vec![1.6e-2, 8e-3, 4e-3, 2e-3, 1e-3]
    })
}

/// Runs the section (or reads `--front-runs`): front_runs.csv, front.csv, the figure
/// front.svg/png and the Markdown tables.
pub(crate) fn section(args: &BenchArgs) -> anyhow::Result<String> {
    let (n, mut strain) = if args.quick { (250, 6.0) } else { (500, 10.0) };
    if let Some(s) = args.front_strain {
        anyhow::ensure!(
            s.is_finite() && s > 2.0,
            "front-strain: {s} is out of range; allowed: > 2 (the average starts at strain 2)"
        );
        strain = s;
    }
    if !args.front_runs.is_empty() {
        let mut records = Vec::new();
        for p in &args.front_runs {
            records.extend(read_records(p)?);
        }
        return tables::front_tables(&args.out, &records, None);
    }
    let scenes = scenes(args)?;
    let d_values = d_values(args)?;
    let runs_log = Section::Front.file(&args.out, "_runs.csv");
    let _ = std::fs::remove_file(&runs_log);
    for id in scenes {
        run_scene(args, id, (n, strain), &d_values)?;
    }
    tables::front_tables(&args.out, &read_records(&runs_log)?, Some((n, strain)))
}

/// The reference run of one scene, then every integrator at every step size, each
/// logged as it ends. A failed reference is logged and ends the scene.
fn run_scene(
    args: &BenchArgs,
    id: SceneId,
    (n, strain): (usize, f64),
    d_values: &[f64],
) -> anyhow::Result<()> {
    let (model, flow, phi) = id;
    let dir = Section::Front.runs_dir(&args.out);
    let runs_log = Section::Front.file(&args.out, "_runs.csv");
    let key = scene_key(id);
    let run = |integrator: Integrator, d_max: f64| {
        let mut sc = scene(model, flow, phi, n, strain);
        sc.numerics.integrator = integrator;
        // d_max is the front's knob: the step of the fastest particle, as in the
        // reference code (under the default control of revision 5 it would only set the
        // first step).
        sc.numerics.step_control = StepControl::Fastest;
        sc.numerics.d_max = d_max;
        timed(&sc, BenchFlags::default(), &dir).map_err(|e| format!("{e:#}"))
    };
    eprintln!("front: {key}: reference");
    let (ref_integrator, ref_d) = REFERENCE;
    let reference = run(ref_integrator, ref_d);
    let ref_id = RunId {
        key: &key,
        role: "reference",
        integrator: ref_integrator,
        d_max: ref_d,
    };
    log_front_run(&runs_log, &ref_id, &reference, None)?;
    let Ok(reference) = reference else {
        return Ok(());
    };
    for integrator in Integrator::ALL {
        for &d_max in d_values {
            eprintln!("front: {key}: {} d_max = {d_max}", integrator.name());
            let outcome = run(integrator, d_max);
            let id = RunId {
                key: &key,
                role: "setting",
                integrator,
                d_max,
            };
            log_front_run(&runs_log, &id, &outcome, Some(&reference))?;
        }
    }
    Ok(())
}
