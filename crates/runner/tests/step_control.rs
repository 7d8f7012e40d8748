//! The step controls by pair rates (numerics revision 3), by the step's error (revision 4)
//! and by the stress's error (revision 5) through the public entry point: same bits on one
//! and two threads, bit-identical resume from a checkpoint, and no overlap beyond the bound
//! at frictional jamming over three decades of stiffness.

use oddflow_runner::{
    Checkpointing, Flow, Integrator, Model, RunError, RunOptions, RunResult, Scene, StepControl,
    run,
};
use std::sync::atomic::{AtomicBool, Ordering};

/// The result as exact JSON, wall time left out.
fn exact(r: &RunResult) -> String {
    let mut r = r.clone();
    r.wall_seconds = 0.0;
    serde_json::to_string(&r).expect("json")
}

/// The controls that follow the pairs rather than the fastest particle.
const CONTROLS: [StepControl; 3] = [
    StepControl::PairRms,
    StepControl::Error,
    StepControl::Stress,
];

fn controlled(
    control: StepControl,
    model: Model,
    flow: Flow,
    phi: f64,
    particles: usize,
    strain: f64,
) -> Scene {
    let mut scene = Scene::new(model, flow, phi, 1, 4, particles, strain);
    scene.average_from = Some(0.1 * strain);
    scene.numerics.step_control = control;
    scene
}

#[test]
fn the_new_control_gives_the_same_bits_on_one_and_two_threads() {
    for (model, control) in [Model::Smooth, Model::Gear]
        .into_iter()
        .flat_map(|m| CONTROLS.map(|c| (m, c)))
    {
        let scene = controlled(control, model, Flow::Shear, 0.7, 1500, 0.05);
        let on = |threads| RunOptions {
            threads,
            ..Default::default()
        };
        let (one, two) = (run(&scene, &on(1)), run(&scene, &on(2)));
        let (one, two) = (one.expect("one thread"), two.expect("two threads"));
        assert_eq!(
            exact(&one),
            exact(&two),
            "{model}, {control}: one thread against two"
        );
        let fastest = run(
            &Scene {
                numerics: oddflow_runner::Numerics {
                    step_control: StepControl::Fastest,
                    ..scene.numerics.clone()
                },
                ..scene.clone()
            },
            &RunOptions::default(),
        )
        .expect("run");
        // the stress control makes no such claim: at its default tolerance it takes about
        // as many steps as `fastest` up to N = 2000 (docs/bench/step_control.md)
        assert!(
            control == StepControl::Stress || one.steps < fastest.steps,
            "{model}, {control}: {} against {}",
            one.steps,
            fastest.steps
        );
    }
}

#[test]
fn a_run_with_the_new_control_resumes_bit_identically() {
    let cases = [
        (Model::Smooth, Flow::Shear, None, 1),
        (Model::Gear, Flow::Extension, None, 2),
        (Model::RatchetCw, Flow::Shear, None, 1),
        (
            Model::Gear,
            Flow::Shear,
            Some(Integrator::ImplicitSprings),
            2,
        ),
    ];
    for ((model, flow, integrator, threads), control) in
        cases.into_iter().flat_map(|c| CONTROLS.map(|k| (c, k)))
    {
        let mut scene = controlled(control, model, flow, 0.65, 100, 1.2);
        if let Some(i) = integrator {
            scene.numerics.integrator = i;
        }
        let name = format!(
            "{control}-{model}-{flow}-{}-{threads}",
            scene.numerics.integrator
        );
        let reference = run(&scene, &RunOptions::default()).expect("run");
        let dir =
            std::env::temp_dir().join(format!("oddflow-control-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).expect("dir");
        let ck = Checkpointing {
            path: dir.join("state.ckpt"),
            every: 0.25,
        };
        let stop = AtomicBool::new(false);
        let progress = |p: oddflow_runner::Progress| stop.store(p.strain > 0.7, Ordering::Relaxed);
        let interrupted = RunOptions {
            progress: Some(&progress),
            stop: Some(&stop),
            threads,
            checkpoint: Some(ck.clone()),
            ..Default::default()
        };
        let first = run(&scene, &interrupted);
        assert!(
            matches!(first, Err(RunError::Interrupted { strain }) if strain > 0.7 && strain < 1.2),
            "{name}: expected an interruption, got {first:?}"
        );
        let resumed = run(
            &scene,
            &RunOptions {
                checkpoint: Some(ck),
                threads,
                ..Default::default()
            },
        )
        .expect("resume");
        assert_eq!(exact(&reference), exact(&resumed), "{name}");
        let _ = std::fs::remove_dir_all(&dir);
    }
}

#[test]
fn no_overlap_beyond_the_bound_at_frictional_jamming_over_three_decades_of_stiffness() {
    // gear-like disks at φ = 0.78, k_n from 1e4 to 1e7 (k_t = k_n / 2): every run ends
    // with a result whose largest overlap stays below the bound 0.5 a
    for (kn, control) in [1e4, 1e5, 1e6, 1e7]
        .into_iter()
        .flat_map(|k| CONTROLS.map(|c| (k, c)))
    {
        let mut scene = controlled(control, Model::Gear, Flow::Shear, 0.78, 100, 0.3);
        scene.numerics.kn = Some(kn);
        scene.numerics.kt = Some(0.5 * kn);
        match run(&scene, &RunOptions::default()) {
            Ok(r) => assert!(
                r.max_overlap < 0.5 && r.eta.is_finite(),
                "k_n = {kn}, {control}: overlap {}",
                r.max_overlap
            ),
            Err(e) => panic!("k_n = {kn}, {control}: {e}"),
        }
    }
}
