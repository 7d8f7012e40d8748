//! Whole runs through the public entry point: determinism, bit-identical resume from a
//! checkpoint, the dilute limit, overlap and stretch bounds at φ = 0.75, and input errors.

use oddflow_runner::{
    Checkpointing, Events, Flow, Integrator, Model, RunError, RunOptions, RunResult, Scene, run,
};
use std::sync::atomic::{AtomicBool, Ordering};

fn without_time(mut r: RunResult) -> RunResult {
    r.wall_seconds = 0.0;
    r
}

fn bits(r: &RunResult) -> String {
    // compare every float bit for bit through the exact (round-trip) JSON form
    serde_json::to_string(&without_time(r.clone())).expect("json")
}

fn tmpdir(name: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("oddflow-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).expect("tmpdir");
    d
}

#[test]
fn same_seed_gives_bit_identical_output() {
    for (model, flow) in [
        (Model::RatchetCw, Flow::Shear),
        (Model::Gear, Flow::Extension),
    ] {
        let scene = Scene::new(model, flow, 0.6, 1, 5, 100, 0.6);
        let (d1, d2) = (
            tmpdir(&format!("same1{model}{flow}")),
            tmpdir(&format!("same2{model}{flow}")),
        );
        let o1 = RunOptions {
            out_dir: Some(d1.clone()),
            snapshot_strains: vec![0.3],
            ..Default::default()
        };
        let o2 = RunOptions {
            out_dir: Some(d2.clone()),
            snapshot_strains: vec![0.3],
            ..Default::default()
        };
        let a = run(&scene, &o1).expect("run");
        let b = run(&scene, &o2).expect("run");
        assert_eq!(bits(&a), bits(&b));
        for f in [
            "timeseries.csv",
            "snapshot_0000.3000.xyz",
            "snapshot_0000.3000_contacts.csv",
        ] {
            let (x, y) = (
                std::fs::read(d1.join(f)).expect(f),
                std::fs::read(d2.join(f)).expect(f),
            );
            assert!(!x.is_empty() && x == y, "{f} differs");
        }
        let other = run(
            &Scene {
                seed: 6,
                ..scene.clone()
            },
            &RunOptions::default(),
        )
        .expect("run");
        assert_ne!(
            bits(&a),
            bits(&other),
            "a different seed must give a different run"
        );
    }
}

#[test]
fn resumed_run_is_bit_identical_to_an_uninterrupted_one() {
    // every integrator with the consistent decision, the lagged one, and the other flow
    let mut cases: Vec<(Model, Flow, Option<Integrator>, Events)> = Integrator::ALL
        .into_iter()
        .map(|i| (Model::RatchetCcw, Flow::Shear, Some(i), Events::Consistent))
        .collect();
    cases.push((
        Model::RatchetCcw,
        Flow::Shear,
        Some(Integrator::Euler),
        Events::Lagged,
    ));
    cases.push((Model::RatchetCw, Flow::Extension, None, Events::Consistent));
    // revision 3's hold, direct at this size (refining on every step, which keeps
    // responses within blocks of steps, is the crate's own test: a check that default
    // builds leave out)
    cases.push((Model::RatchetCcw, Flow::Shear, None, Events::Refined));
    cases.push((Model::RatchetCw, Flow::Extension, None, Events::Refined));
    for (model, flow, integrator, events) in cases {
        let mut scene = Scene::new(model, flow, 0.65, -1, 3, 100, 1.2);
        scene.average_from = Some(0.2);
        if let Some(i) = integrator {
            scene.numerics.integrator = i;
        }
        scene.numerics.events = events;
        let flow = format!("{flow} {} {events}", scene.numerics.integrator);
        let reference = run(&scene, &RunOptions::default()).expect("run");
        let dir = tmpdir(&format!("resume{model}{}", flow.replace(' ', "-")));
        let ck = Checkpointing {
            path: dir.join("state.ckpt"),
            every: 0.25,
        };
        let stop = AtomicBool::new(false);
        let progress = |p: oddflow_runner::Progress| {
            if p.strain > 0.7 {
                stop.store(true, Ordering::Relaxed);
            }
        };
        let opts = RunOptions {
            checkpoint: Some(ck.clone()),
            stop: Some(&stop),
            progress: Some(&progress),
            ..Default::default()
        };
        match run(&scene, &opts) {
            Err(RunError::Interrupted { strain }) => assert!(strain > 0.7 && strain < 1.2),
            other => panic!("expected an interruption, got {other:?}"),
        }
        assert!(ck.path.exists());
        let resumed = run(
            &scene,
            &RunOptions {
                checkpoint: Some(ck),
                ..Default::default()
            },
        )
        .expect("resume");
        assert_eq!(bits(&reference), bits(&resumed), "{model} {flow}");
    }
}

#[test]
fn dilute_limit_recovers_the_solvent() {
    // η/η0 → 1 and λ → 0 as φ → 0; the excess viscosity shrinks with φ
    let mut excess = Vec::new();
    for phi in [0.05, 0.01] {
        let mut scene = Scene::new(Model::Smooth, Flow::Shear, phi, 1, 2, 60, 2.0);
        scene.average_from = Some(0.5);
        let r = run(&scene, &RunOptions::default()).expect("run");
        assert!(r.lambda.abs() < 0.05, "phi {phi}: lambda {}", r.lambda);
        excess.push(r.eta - 1.0);
    }
    assert!(excess[0] >= 0.0 && excess[0] < 0.3, "{excess:?}");
    assert!(
        excess[1].abs() < 0.05 && excess[1] < excess[0].max(1e-3),
        "{excess:?}"
    );
}

#[test]
fn overlap_and_stretch_stay_below_five_percent_at_phi_075() {
    // With the default stiffness table everywhere but for gear-like particles in
    // extension, where frictional jamming needs k_n = 1e6 (the table's 3e5 gives ~10 %
    // overlap there: a known shortfall of the table, recorded with every result as kn).
    let mut report = Vec::new();
    for flow in [Flow::Shear, Flow::Extension] {
        for model in Model::ALL {
            let stiff = model == Model::Gear && flow == Flow::Extension;
            let mut scene = Scene::new(model, flow, 0.75, 1, 4, 120, if stiff { 1.2 } else { 2.0 });
            scene.average_from = Some(if stiff { 0.6 } else { 1.0 });
            if stiff {
                scene.numerics.kn = Some(1e6);
                scene.numerics.kt = Some(5e5);
            }
            let r = run(&scene, &RunOptions::default()).expect("run");
            report.push(format!(
                "{model} {flow}: overlap {:.4} stretch {:.4} z {:.2}",
                r.max_overlap, r.max_stretch, r.z
            ));
            assert!(r.max_overlap < 0.05 && r.max_stretch < 0.05, "{report:?}");
            assert!(r.z > 1.0, "{report:?}");
        }
    }
}

#[test]
fn bad_input_is_rejected_with_the_field_named() {
    let good = Scene::new(Model::Smooth, Flow::Shear, 0.5, 1, 1, 100, 1.0);
    let cases: Vec<(Scene, &str)> = vec![
        (
            Scene {
                phi: 0.0,
                ..good.clone()
            },
            "phi",
        ),
        (
            Scene {
                phi: 0.9,
                ..good.clone()
            },
            "phi",
        ),
        (
            Scene {
                rate: 2,
                ..good.clone()
            },
            "rate",
        ),
        (
            Scene {
                particles: 3,
                ..good.clone()
            },
            "particles",
        ),
        (
            Scene {
                particles: 20,
                flow: Flow::Extension,
                phi: 0.7,
                ..good.clone()
            },
            "particles",
        ),
        (
            Scene {
                strain: -1.0,
                ..good.clone()
            },
            "strain",
        ),
        (
            Scene {
                numerics: oddflow_runner::Numerics {
                    d_max: 0.0,
                    ..Default::default()
                },
                ..good.clone()
            },
            "d_max",
        ),
        (
            Scene {
                target_se: Some(0.0),
                strain: 20.0,
                ..good.clone()
            },
            "target_se",
        ),
        (
            Scene {
                target_se: Some(1.0),
                strain: 20.0,
                ..good.clone()
            },
            "target_se",
        ),
        (
            Scene {
                target_se: Some(-0.01),
                strain: 20.0,
                ..good.clone()
            },
            "target_se",
        ),
        (
            Scene {
                target_se: Some(0.01),
                strain: 4.0,
                ..good.clone()
            },
            "max_strain",
        ),
    ];
    for (scene, field) in cases {
        match run(&scene, &RunOptions::default()) {
            Err(RunError::InvalidScene(m)) => assert!(
                m.contains(field) && m.contains("allowed") || m.contains("need at least"),
                "{m}"
            ),
            other => panic!("{field}: expected InvalidScene, got {other:?}"),
        }
    }
    assert!(
        "ratchet-x"
            .parse::<Model>()
            .unwrap_err()
            .contains("allowed")
    );
    assert!("couette".parse::<Flow>().unwrap_err().contains("allowed"));
    assert_eq!("ratchet-i".parse::<Model>(), Ok(Model::RatchetCw));
    assert_eq!("ratchet-ii".parse::<Model>(), Ok(Model::RatchetCcw));
}

#[test]
fn blow_up_is_a_reported_failure_not_a_panic() {
    // a spring far too soft for φ = 0.78 lets particles overlap beyond the bound
    let mut scene = Scene::new(Model::Gear, Flow::Shear, 0.78, 1, 1, 100, 3.0);
    scene.numerics.kn = Some(1.0);
    scene.numerics.kt = Some(0.5);
    match run(&scene, &RunOptions::default()) {
        Err(RunError::Diverged { strain, reason }) => {
            assert!(strain > 0.0 && reason.contains("overlap"), "{reason}")
        }
        other => panic!("expected a divergence, got {other:?}"),
    }
}

#[test]
fn every_integrator_event_mode_and_step_control_runs_a_ratchet_scene() {
    // the whole option space of the scheme (5 × 3 × 4, each relaxation where it acts),
    // on a small dense ratchet scene: each ends in a finite result
    for integrator in Integrator::ALL {
        for events in Events::ALL {
            for step_control in oddflow_runner::StepControl::ALL {
                let relaxations: &[oddflow_runner::Relaxation] =
                    if integrator == Integrator::ImplicitStretch {
                        &oddflow_runner::Relaxation::ALL
                    } else {
                        &[oddflow_runner::Relaxation::Exponential]
                    };
                for &relaxation in relaxations {
                    let mut scene = Scene::new(Model::RatchetCw, Flow::Shear, 0.7, 1, 2, 60, 0.02);
                    scene.average_from = Some(0.0);
                    scene.numerics.integrator = integrator;
                    scene.numerics.events = events;
                    scene.numerics.step_control = step_control;
                    scene.numerics.relaxation = relaxation;
                    let what = format!("{integrator} {events} {step_control} {relaxation}");
                    let r = run(&scene, &RunOptions::default()).expect(&what);
                    assert!(r.eta.is_finite() && r.eta > 1.0 && r.steps > 0, "{what}");
                }
            }
        }
    }
}

mod randomised {
    //! Randomised scenes across the valid ranges end in a result or a reported failure,
    //! never a panic; values outside the ranges are rejected naming the field.
    use super::*;
    use proptest::prelude::*;

    fn any_model() -> impl Strategy<Value = Model> {
        prop::sample::select(Model::ALL.to_vec())
    }

    proptest! {
        #![proptest_config(ProptestConfig { cases: 16, failure_persistence: None, ..ProptestConfig::default() })]

        #[test]
        fn valid_scenes_never_panic(
            model in any_model(), shear in any::<bool>(), phi in 0.05..0.8f64, rate in prop::sample::select(vec![1, -1]),
            seed in 0..1000u64, particles in 80..160usize, d_max in 1e-3..1e-2f64, delta in 1e-5..1e-2f64,
            kn in prop::sample::select(vec![1e3, 1e4, 1e5]), tau_n in prop::sample::select(vec![0.0, 1e-3]),
            integrator in prop::sample::select(Integrator::ALL.to_vec()),
            events in prop::sample::select(Events::ALL.to_vec()),
            step_control in prop::sample::select(oddflow_runner::StepControl::ALL.to_vec()),
            relaxation in prop::sample::select(oddflow_runner::Relaxation::ALL.to_vec()),
        ) {
            let flow = if shear { Flow::Shear } else { Flow::Extension };
            let mut scene = Scene::new(model, flow, phi, rate, seed, particles, 0.03);
            scene.numerics.d_max = d_max;
            scene.numerics.delta = delta;
            scene.numerics.kn = Some(kn);
            scene.numerics.kt = Some(kn / 2.0);
            scene.numerics.tau_n = tau_n;
            scene.numerics.integrator = integrator;
            scene.numerics.events = events;
            scene.numerics.step_control = step_control;
            scene.numerics.relaxation = relaxation;
            match run(&scene, &RunOptions::default()) {
                Ok(r) => prop_assert!(r.eta.is_finite() && r.steps > 0),
                Err(RunError::Diverged { reason, .. }) => prop_assert!(!reason.is_empty()),
                Err(RunError::InvalidScene(m)) => prop_assert!(m.contains("particles"), "{m}"),
                Err(e) => prop_assert!(false, "unexpected error {e}"),
            }
        }

        #[test]
        fn out_of_range_values_name_their_field(
            which in 0..7usize, bad in prop::sample::select(vec![f64::NAN, -1.0, 0.0, 1e12, f64::INFINITY]),
        ) {
            let mut scene = Scene::new(Model::Gear, Flow::Shear, 0.5, 1, 1, 100, 1.0);
            let field = match which {
                0 => { scene.phi = bad; "phi" }
                1 => { scene.strain = bad; "strain" }
                2 => { scene.numerics.delta = bad; "delta" }
                3 => { scene.numerics.h_max = bad; "h_max" }
                4 => { scene.numerics.kn = Some(bad); "kn" }
                5 => { scene.numerics.d_max = bad; "d_max" }
                _ => { scene.numerics.sample_every = bad; "sample_every" }
            };
            let accepted = scene.validate().is_ok();
            if !accepted {
                match run(&scene, &RunOptions::default()) {
                    Err(RunError::InvalidScene(m)) => prop_assert!(m.contains(field) && m.contains("allowed"), "{m}"),
                    other => prop_assert!(false, "{field} = {bad}: expected InvalidScene, got {other:?}"),
                }
            } else {
                // the only bad values a range may accept are in range
                prop_assert!(bad.is_finite() && bad >= 0.0);
            }
        }
    }
}

#[test]
fn gear_past_frictional_jamming_ends_cleanly() {
    // φ = 0.76 … 0.80: a result or a recorded failure, never NaN or a panic
    for phi in [0.76, 0.8] {
        let scene = Scene::new(Model::Gear, Flow::Shear, phi, 1, 2, 100, 0.3);
        match run(&scene, &RunOptions::default()) {
            Ok(r) => assert!(r.eta.is_finite() && r.eta > 0.0, "phi {phi}: {r:?}"),
            Err(RunError::Diverged { reason, .. }) => assert!(!reason.is_empty()),
            Err(e) => panic!("phi {phi}: unexpected {e}"),
        }
    }
}

#[test]
fn results_are_bit_identical_for_a_thread_count() {
    // The numeric factorisation runs the elimination tree's independent subtrees, and the
    // column panels of its widest supernodes, on a rayon pool of the given size. Every
    // entry of the factor sees the same operations in the same order on any number of
    // threads, so the bits agree for a thread count run twice and across counts 1, 2 and
    // 3. N = 1500 has supernodes wide enough for the panel path.
    let mut scene = Scene::new(Model::RatchetCcw, Flow::Shear, 0.7, 1, 2, 1500, 0.05);
    scene.average_from = Some(0.01);
    let with = |threads: usize| {
        run(
            &scene,
            &RunOptions {
                threads,
                ..Default::default()
            },
        )
        .expect("run")
    };
    let one = with(1);
    let two = with(2);
    let two_again = with(2);
    assert_eq!(bits(&two), bits(&two_again), "two threads, twice");
    assert_eq!(bits(&one), bits(&two), "one thread against two");
    let three = with(3);
    assert_eq!(bits(&one), bits(&three), "one thread against three");
}

#[test]
fn automatic_length_is_the_same_on_one_and_two_threads_and_after_a_resume() {
    // The stop is decided at whole strains from the series so far, so a run of automatic
    // length stops at the same step whatever the thread count, and a run resumed from a
    // checkpoint taken before its stop decides the same.
    // (this scene stops on its target, at strain 11, before its largest strain)
    let mut scene = Scene::new(Model::Smooth, Flow::Shear, 0.7, 1, 4, 100, 16.0);
    scene.average_from = None;
    scene.target_se = Some(0.04);
    let with = |threads: usize| {
        run(
            &scene,
            &RunOptions {
                threads,
                ..Default::default()
            },
        )
        .expect("run")
    };
    let one = with(1);
    let two = with(2);
    assert_eq!(bits(&one), bits(&two), "one thread against two");
    let st = one.steady_state.clone().expect("steady state");
    assert_eq!(st.target_se, Some(0.04));
    let series = one.series.clone().expect("series");
    let strain = series.column("strain").expect("strain").to_vec();
    // replay the decision offline from the stored series: it meets the target at the
    // strain the run ended and at no earlier check
    let met_at = |s: f64| {
        let n = strain.iter().take_while(|x| **x <= s + 1e-9).count();
        let prefix = series.prefix(n);
        prefix
            .scene_summary(&scene, oddflow_runner::Window::Detected)
            .stops(0.04)
    };
    match st.ended_by.as_str() {
        "target" => {
            assert!(one.strain < scene.strain, "{}", one.strain);
            assert!(met_at(one.strain), "the target holds where the run stopped");
            assert!(st.eta_relative_se <= 0.04 && st.steady, "{st:?}");
            assert!(st.effective_samples >= oddflow_runner::series::AUTO_MIN_EFFECTIVE_SAMPLES);
        }
        "max_strain" => assert!((one.strain - scene.strain).abs() < 1e-9),
        other => panic!("ended by {other}"),
    }
    let mut check = 5.0;
    while check < one.strain - 0.5 {
        assert!(
            !met_at(check),
            "the target was met earlier, at strain {check}"
        );
        check += 1.0;
    }
    let dir = tmpdir("auto-resume");
    let ck = Checkpointing {
        path: dir.join("state.ckpt"),
        every: 0.5,
    };
    let stop = AtomicBool::new(false);
    let progress = |p: oddflow_runner::Progress| {
        if p.strain > 4.3 {
            stop.store(true, Ordering::Relaxed);
        }
    };
    let first = run(
        &scene,
        &RunOptions {
            checkpoint: Some(ck.clone()),
            stop: Some(&stop),
            progress: Some(&progress),
            ..Default::default()
        },
    );
    assert!(
        matches!(first, Err(RunError::Interrupted { .. })),
        "{first:?}"
    );
    let resumed = run(
        &scene,
        &RunOptions {
            checkpoint: Some(ck),
            ..Default::default()
        },
    )
    .expect("resume");
    assert_eq!(bits(&one), bits(&resumed), "resumed against uninterrupted");
    assert_eq!(one.series, resumed.series, "the stored series");
}

#[test]
fn the_output_folder_says_what_produced_it_and_in_which_units() {
    let dir = std::env::temp_dir().join(format!("oddflow-describe-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let mut scene = Scene::new(Model::RatchetCw, Flow::Shear, 0.6, 1, 3, 60, 0.3);
    scene.average_from = Some(0.1);
    let opts = RunOptions {
        out_dir: Some(dir.clone()),
        build: Some("0.0.0 (test)"),
        ..Default::default()
    };
    let r = run(&scene, &opts).expect("run");
    let text = std::fs::read_to_string(dir.join("summary.json")).unwrap();
    let v: serde_json::Value = serde_json::from_str(&text).unwrap();
    // the scene in full reads back as the scene that ran, with its revision and build
    let back = Scene::from_stored_json(&v["scene"].to_string()).expect("scene");
    assert_eq!(back, scene);
    assert_eq!(
        v["numerics_revision"],
        oddflow_runner::NUMERICS_REVISION.to_string()
    );
    assert_eq!(v["build"], "0.0.0 (test)");
    assert!(v.get("partial").is_none());
    assert_eq!(v["eta"].as_f64().unwrap().to_bits(), r.eta.to_bits());
    // every number at the top level of the result has a unit
    let units = v["units"].as_object().unwrap();
    let result = serde_json::to_value(&r).unwrap();
    for (key, value) in result.as_object().unwrap() {
        if value.is_number() || value.is_object() {
            assert!(units.contains_key(key), "no unit for {key}");
        }
    }
    // a custom scheme says so
    let mut custom = scene.clone();
    custom.numerics.events = Events::Consistent;
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    run(&custom, &opts).expect("run");
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    assert_eq!(v["numerics_revision"], oddflow_runner::CUSTOM);
    // the time series' columns sidecar names every column of timeseries.csv, in order
    let mut series = csv::Reader::from_path(dir.join("timeseries.csv")).unwrap();
    let header: Vec<String> = series.headers().unwrap().iter().map(String::from).collect();
    assert!(series.records().count() > 10);
    let mut sidecar = csv::Reader::from_path(dir.join("timeseries.columns.csv")).unwrap();
    assert_eq!(
        sidecar.headers().unwrap().iter().collect::<Vec<_>>(),
        ["column", "unit", "description"]
    );
    let named: Vec<String> = sidecar
        .records()
        .map(|r| r.unwrap()[0].to_owned())
        .collect();
    assert_eq!(named, header);
    let _ = std::fs::remove_dir_all(&dir);
}
