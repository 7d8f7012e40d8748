//! The step control by pair rates on hand-made configurations: what shrinks the step and
//! what must not.

use crate::cell::Cell;
use crate::engine::{Engine, State};
use crate::{Flow, Model, Scene, StepControl};
use oddflow_boundary::{Boundary, LeesEdwards};
use oddflow_contact::Frictionless;
use oddflow_geometry::{Mat2Ext, Vec2};

/// Smooth unit disks at `offsets` from the middle of a large sheared cell, solved once.
fn engine_at(offsets: &[Vec2]) -> Engine<LeesEdwards, Frictionless> {
    let mut scene = Scene::new(Model::Smooth, Flow::Shear, 0.01, 1, 1, offsets.len(), 1.0);
    scene.numerics.step_control = StepControl::PairRms;
    let side = 60.0;
    let cell = LeesEdwards::build(side, 1.0, false);
    let centre = cell.basis().mul_vec(Vec2::new(0.01, 0.02));
    let x = offsets.iter().map(|&o| centre + o).collect();
    let state = State::fresh(cell, x, 1.0, Some(0.0));
    let radii = vec![1.0; offsets.len()];
    let mut e = Engine::new(&scene, radii, side * side, state).expect("engine");
    e.solve(None).expect("solve");
    e
}

/// Velocity vector (U', Ω' per particle) with particle `p` moving at `u`.
fn with_velocity(e: &Engine<LeesEdwards, Frictionless>, p: usize, u: Vec2) -> Vec<f64> {
    let mut v = e.sol.vel.clone();
    v[3 * p] = u.x;
    v[3 * p + 1] = u.y;
    v
}

#[test]
fn a_rattler_moving_fast_through_empty_space_does_not_shrink_the_step() {
    // a lubricated pair in the middle, and a third disk 20 a away from both
    let x = Vec2::new(1.0, 0.0);
    let e = engine_at(&[-x * 1.05, x * 1.05, Vec2::new(0.0, 20.0)]);
    let (old_rest, new_rest) = e.step_speeds(&e.sol.vel);
    let fast = with_velocity(&e, 2, Vec2::new(8.0, -6.0));
    let (old_fast, new_fast) = e.step_speeds(&fast);
    // the old control follows the rattler: ten times shorter steps
    assert!(
        old_fast >= 10.0 - 1e-12 && old_fast > 5.0 * old_rest,
        "{old_rest} → {old_fast}"
    );
    // the new one does not see it at all
    assert_eq!(
        new_fast.to_bits(),
        new_rest.to_bits(),
        "{new_rest} → {new_fast}"
    );
    // until it could move a quarter of the skin in one step, which it may not
    let faster = with_velocity(&e, 2, Vec2::new(80.0, -60.0));
    let (_, capped) = e.step_speeds(&faster);
    let dt = e.scene.numerics.d_max / capped;
    assert!(
        (dt * 100.0 - 0.25 * e.scene.numerics.skin).abs() < 1e-12,
        "dt = {dt}"
    );
}

#[test]
fn two_particles_closing_a_lubricated_gap_shrink_the_step() {
    // reduced gap 0.1, inside the cut-off 0.5: closing at a relative speed of 20 a|ṡ|
    let x = Vec2::new(1.0, 0.0);
    let e = engine_at(&[-x * 1.05, x * 1.05]);
    let (_, rest) = e.step_speeds(&e.sol.vel);
    let mut closing = with_velocity(&e, 0, x * 10.0);
    closing[3] = -10.0;
    let (_, fast) = e.step_speeds(&closing);
    assert!(rest < 2.0, "at rest: {rest}");
    assert!(
        fast > 19.0 && fast > 10.0 * rest,
        "closing: {rest} → {fast}"
    );
    // the same pair opening its gap beyond the cut-off does not interact, nor count
    let far = engine_at(&[-x * 1.4, x * 1.4]);
    let mut apart = with_velocity(&far, 0, x * 10.0);
    apart[3] = -10.0;
    let (_, far_fast) = far.step_speeds(&apart);
    assert!(far_fast < 2.0, "beyond the cut-off: {far_fast}");
}

#[test]
fn a_pair_near_the_overlap_bound_caps_its_own_step() {
    // overlap 0.495 against the bound's 0.5, closing at 2 a|ṡ|: the pair may cover at most
    // a quarter of its room 0.005 in the step, shorter than d_max / rms allows
    let x = Vec2::new(1.0, 0.0);
    let e = engine_at(&[-x * 0.7525, x * 0.7525]);
    let gap = e.gap(0);
    assert!((gap + 0.495).abs() < 1e-9, "gap {gap}");
    let mut closing = vec![0.0; e.sol.vel.len()];
    closing[0] = 1.0;
    closing[3] = -1.0;
    let (_, speed) = e.step_speeds(&closing);
    let dt = e.scene.numerics.d_max / speed;
    assert!(
        dt < e.scene.numerics.d_max / 2.0,
        "the cap binds: dt = {dt}"
    );
    assert!(dt * 2.0 <= 0.25 * 0.005 * (1.0 + 1e-9), "dt = {dt}");
}

#[test]
fn the_error_estimate_ignores_a_rattler_and_follows_a_closing_gap() {
    // a lubricated pair in the middle, and a third disk 20 a away from both
    let x = Vec2::new(1.0, 0.0);
    let mut e = engine_at(&[-x * 1.05, x * 1.05, Vec2::new(0.0, 20.0)]);
    e.scene.numerics.step_control = StepControl::Error;
    e.scene.numerics.tolerance = Some(1e-6);
    let rest = e.sol.vel.clone();
    let dt = 1e-3;
    let (still, calm) = e.error_plan(&rest, &rest, dt);
    assert_eq!(still, 0.0, "no rate changed");
    assert!(calm > dt, "an error-free step lets the next grow: {calm}");
    // the rattler speeds up from rest to 10 a|ṡ| between the two solves: no pair sees it
    let rattler = with_velocity(&e, 2, Vec2::new(8.0, -6.0));
    let (error, next) = e.error_plan(&rest, &rattler, dt);
    assert_eq!((error, next.to_bits()), (0.0, calm.to_bits()));
    // the pair starts closing at 2 a|ṡ| (each disk at 1): its normal rate changes by 2,
    // so the estimate is ½ dt · 2 over the one interacting pair
    let mut closing = with_velocity(&e, 0, x);
    closing[3] = -1.0;
    let (error, next) = e.error_plan(&rest, &closing, dt);
    assert!((error - dt).abs() < 1e-15, "estimate {error}");
    // a thousand times the tolerance, for the first estimate: H211PI takes the step by
    // 0.9 (tol / error)^(1/12 + 1/12) = 0.9 · 10^(−1/2)
    let expected = 0.9 * 10f64.powf(-0.5) * dt;
    assert!((next - expected).abs() < 1e-15, "{dt} → {next}");
}

/// Velocities relative to the flow under which every disk moves with the flow and turns
/// with the surface of its neighbours (Ω' = −Ω∞, so that a pair along x has no surface
/// slip), with disks 0 and 1 closing along x at a relative speed of 2 a|ṡ| when `closing`.
fn without_slip(e: &Engine<LeesEdwards, Frictionless>, closing: bool) -> Vec<f64> {
    let spin = e.st.cell.background_spin();
    let mut v = vec![0.0; e.sol.vel.len()];
    for p in 0..v.len() / 3 {
        v[3 * p + 2] = -spin;
    }
    if closing {
        v[0] = 1.0;
        v[3] = -1.0;
    }
    v
}

#[test]
fn the_stress_error_is_the_relative_force_error_of_a_closing_pair() {
    let x = Vec2::new(1.0, 0.0);
    let dt = 1e-3;
    // a lubricated pair at reduced gap ĥ = 0.1 and a rattler 20 a away: the squeeze force
    // goes as 1/(ĥ + δ), so a gap error ½ dt · 2 is a relative force error dt/(ĥ + δ)
    let mut e = engine_at(&[-x * 1.05, x * 1.05, Vec2::new(0.0, 20.0)]);
    e.scene.numerics.step_control = StepControl::Stress;
    e.scene.numerics.tolerance = Some(1e-3);
    let (rest, closing) = (without_slip(&e, false), without_slip(&e, true));
    let (still, _) = e.error_plan(&rest, &rest, dt);
    assert_eq!(still, 0.0, "no rate changed");
    let (error, next) = e.error_plan(&rest, &closing, dt);
    let expected = dt / (0.1 + e.scene.numerics.delta);
    assert!(
        (error - expected).abs() < 1e-12 * expected,
        "{error} against {expected}"
    );
    // the rattler's speeding up changes neither the estimate nor the plan, bit for bit
    let mut fast = closing.clone();
    fast[6] = 8.0;
    fast[7] = -6.0;
    let (with_rattler, plan) = e.error_plan(&rest, &fast, dt);
    assert_eq!(
        (with_rattler.to_bits(), plan.to_bits()),
        (error.to_bits(), next.to_bits())
    );
    // an overlap of 0.01 closing the same way: the spring force k_n ā |h| errs by
    // k_n ā · ½ dt · 2, whatever k_n, a relative error dt / 0.01
    let mut e = engine_at(&[-x * 0.995, x * 0.995]);
    e.scene.numerics.step_control = StepControl::Stress;
    let (rest, closing) = (without_slip(&e, false), without_slip(&e, true));
    let (error, _) = e.error_plan(&rest, &closing, dt);
    assert!((error - dt / 0.01).abs() < 1e-9 * error, "contact: {error}");
}

#[test]
fn the_fastest_control_is_not_recorded_and_others_read_back() {
    let mut scene = Scene::new(Model::Gear, Flow::Shear, 0.7, 1, 1, 100, 1.0);
    // revision 2's numerics
    scene.numerics.events = crate::Events::Consistent;
    scene.numerics.relaxation = crate::Relaxation::Linear;
    scene.numerics.step_control = StepControl::Fastest;
    let legacy = serde_json::to_string(&scene).expect("json");
    // the old control keeps the canonical JSON (and job hashes) it had before the field
    assert!(!legacy.contains("step_control"), "{legacy}");
    let old = Scene::from_stored_json(&legacy).expect("stored");
    assert_eq!(old.numerics.step_control, StepControl::Fastest);
    scene.numerics.events = crate::Events::Lagged;
    scene.numerics.step_control = StepControl::PairRms;
    let text = serde_json::to_string(&scene).expect("json");
    assert!(text.contains(r#""step_control":"pair-rms""#), "{text}");
    assert_eq!(Scene::from_stored_json(&text).expect("stored"), scene);
}

#[test]
fn an_unknown_step_control_names_the_field_and_the_choices() {
    let err = "step".parse::<StepControl>().expect_err("unknown");
    assert!(
        err.contains("step_control") && err.contains("pair-rms") && err.contains("error"),
        "{err}"
    );
}

#[test]
fn a_tolerance_is_recorded_only_when_given() {
    let mut scene = Scene::new(Model::Gear, Flow::Shear, 0.7, 1, 1, 100, 1.0);
    for control in [StepControl::Error, StepControl::Stress] {
        scene.numerics.step_control = control;
        scene.numerics.tolerance = None;
        let text = serde_json::to_string(&scene).expect("json");
        assert!(!text.contains("tolerance"), "{text}");
        scene.numerics.tolerance = Some(3e-5);
        let text = serde_json::to_string(&scene).expect("json");
        assert!(text.contains(r#""tolerance":0.00003"#), "{text}");
        assert_eq!(Scene::from_stored_json(&text).expect("stored"), scene);
    }
}

#[test]
fn each_error_control_checks_its_tolerance_against_its_own_range() {
    let mut scene = Scene::new(Model::Gear, Flow::Shear, 0.7, 1, 1, 100, 1.0);
    // the step's error (revision 4): an absolute error up to 0.01
    scene.numerics.step_control = StepControl::Error;
    scene.numerics.tolerance = Some(-1e-5);
    let err = scene.validate().expect_err("negative tolerance");
    assert!(
        err.contains("numerics.tolerance") && err.contains("(0, 0.01]"),
        "{err}"
    );
    // the stress's error (revision 5): a relative error, allowed up to 0.1
    scene.numerics.step_control = StepControl::Stress;
    scene.numerics.tolerance = Some(0.05);
    scene.validate().expect("a relative tolerance of 5 %");
    let text = serde_json::to_string(&scene).expect("json");
    assert!(text.contains(r#""step_control":"stress""#), "{text}");
    assert_eq!(Scene::from_stored_json(&text).expect("stored"), scene);
    scene.numerics.tolerance = Some(0.2);
    let err = scene.validate().expect_err("tolerance beyond 0.1");
    assert!(
        err.contains("numerics.tolerance") && err.contains("(0, 0.1]"),
        "{err}"
    );
}

#[test]
fn each_published_revision_is_its_preset_and_anything_else_is_custom() {
    use crate::{Events, Integrator, NUMERICS_REVISION, Numerics, PRESETS, Relaxation};
    // the table reads back through at_revision, and each preset is its own revision
    for p in PRESETS {
        let n = Numerics::at_revision(p.revision).expect("published");
        assert_eq!(
            (n.events, n.relaxation, n.step_control),
            (p.events, p.relaxation, p.step_control)
        );
        for integrator in Integrator::ALL {
            let n = Numerics {
                integrator,
                ..n.clone()
            };
            assert_eq!(n.revision(), Some(p.revision), "{p:?} {integrator}");
            assert_eq!(n.revision_label(), p.revision.to_string());
        }
    }
    assert_eq!(PRESETS.last().unwrap().revision, NUMERICS_REVISION);
    assert!(Numerics::default().is_current());
    let e = Numerics::at_revision(6).expect_err("unpublished");
    assert!(
        e.contains("numerics.revision = 6") && e.contains("1 to 5"),
        "{e}"
    );
    assert!(Numerics::at_revision(0).is_err());
    // one setting of a later revision over an earlier one is no revision
    let lagged_pair_rms = Numerics {
        step_control: StepControl::PairRms,
        ..Numerics::at_revision(1).unwrap()
    };
    assert_eq!(lagged_pair_rms.revision(), None);
    assert_eq!(lagged_pair_rms.revision_label(), "custom");
    let lagged_stress = Numerics {
        events: Events::Lagged,
        ..Numerics::default()
    };
    assert_eq!(lagged_stress.revision(), None);
    assert!(!lagged_stress.is_current());
    // the relaxation counts only where it acts (implicit-stretch)
    let linear = Numerics {
        relaxation: Relaxation::Linear,
        ..Numerics::default()
    };
    assert_eq!(
        linear.revision(),
        Some(NUMERICS_REVISION),
        "euler: no stretches"
    );
    let linear_stretch = Numerics {
        integrator: Integrator::ImplicitStretch,
        ..linear
    };
    assert_eq!(linear_stretch.revision(), None);
    // a tolerance is the revision's only at the control's default
    let mut tol = Numerics::default();
    tol.tolerance = Some(crate::STRESS_TOLERANCE);
    assert_eq!(tol.revision(), Some(NUMERICS_REVISION));
    tol.tolerance = Some(3e-3);
    assert_eq!(tol.revision(), None);
}

#[test]
fn a_file_starts_from_the_revision_it_names_and_its_fields_override_it() {
    use crate::{Events, Numerics, Relaxation};
    let n: Numerics = serde_json::from_str(r#"{"revision": 2}"#).expect("revision 2");
    assert_eq!(n, Numerics::at_revision(2).unwrap());
    assert_eq!(n.revision(), Some(2));
    let text = r#"{"revision": 2, "d_max": 1e-3, "events": "refined",
        "integrator": "implicit-stretch"}"#;
    let n: Numerics = serde_json::from_str(text).unwrap();
    assert_eq!(
        (n.events, n.relaxation),
        (Events::Refined, Relaxation::Linear)
    );
    assert_eq!(n.d_max, 1e-3);
    assert_eq!(
        n.revision(),
        None,
        "an override that changes the scheme is custom"
    );
    // where the linear relaxation does not act (euler), the same override is revision 3
    let n: Numerics = serde_json::from_str(r#"{"revision": 2, "events": "refined"}"#).unwrap();
    assert_eq!(n.revision(), Some(3));
    // no revision: today's defaults
    let n: Numerics = serde_json::from_str(r#"{"d_max": 1e-3}"#).unwrap();
    assert_eq!(n.revision(), Some(crate::NUMERICS_REVISION));
    let e = serde_json::from_str::<Numerics>(r#"{"revision": 9}"#).unwrap_err();
    assert!(e.to_string().contains("numerics.revision = 9"), "{e}");
    let e = serde_json::from_str::<Numerics>(r#"{"revison": 2}"#).unwrap_err();
    assert!(e.to_string().contains("revison"), "{e}");
    // the revision is an input only: the canonical JSON (and job hashes) never carry it
    let n: Numerics = serde_json::from_str(r#"{"revision": 5}"#).unwrap();
    let text = serde_json::to_string(&n).unwrap();
    assert!(!text.contains("revision"), "{text}");
    assert_eq!(text, serde_json::to_string(&Numerics::default()).unwrap());
}

#[test]
fn settings_that_act_on_no_model_of_an_input_are_refused_by_name() {
    use crate::{Given, Integrator, Model, Numerics};
    let n = Numerics::default();
    let smooth = [(Model::Smooth, Integrator::Euler)];
    let ratchet = [(Model::RatchetCw, Integrator::ImplicitStretch)];
    let events = Given {
        events: true,
        ..Given::default()
    };
    let e = n.check_given(events, &smooth).unwrap_err();
    assert!(
        e.contains("numerics.events") && e.contains("model = smooth"),
        "{e}"
    );
    n.check_given(events, &ratchet)
        .expect("events act on ratchets");
    let relaxation = Given {
        relaxation: true,
        ..Given::default()
    };
    let e = n.check_given(relaxation, &smooth).unwrap_err();
    assert!(
        e.contains("numerics.relaxation") && e.contains("integrator = euler"),
        "{e}"
    );
    n.check_given(relaxation, &ratchet)
        .expect("implicit-stretch");
    let tolerance = Given {
        tolerance: true,
        ..Given::default()
    };
    n.check_given(tolerance, &smooth).expect("stress control");
    let fastest = Numerics {
        step_control: StepControl::Fastest,
        ..Numerics::default()
    };
    let e = fastest.check_given(tolerance, &ratchet).unwrap_err();
    assert!(
        e.contains("numerics.tolerance") && e.contains("step_control = fastest"),
        "{e}"
    );
    fastest
        .check_given(Given::default(), &smooth)
        .expect("nothing given");
}
