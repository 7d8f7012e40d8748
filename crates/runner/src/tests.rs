//! Tests that need the engine's insides: the ratchet rule on hand-made two-particle
//! collisions, and mirror-image runs that must follow each other to round-off.

use crate::cell::{Cell, initial_state};
use crate::engine::{Engine, State};
use crate::{Flow, Model, Scene, packing};
use oddflow_boundary::{KraynikReinelt, LeesEdwards, minimal_image};
use oddflow_contact::{FrictionLaw, Frictionless, InfinitelyFrictional, Ratchet};
use oddflow_geometry::Mat2Ext;
use oddflow_geometry::Vec2;

pub(crate) fn advance<B: Cell, F: FrictionLaw>(e: &mut Engine<B, F>, to: f64) {
    while e.st.strain < to - 1e-12 {
        let s = e.st.strain;
        e.step(to - s).expect("step");
    }
}

/// Two unit disks touching along `n` (slight overlap) in the middle of a large cell.
pub(crate) fn two_particle<B: Cell, F: FrictionLaw>(
    flow: Flow,
    rate: i32,
    model: Model,
    n: Vec2,
) -> Engine<B, F> {
    two_particle_with(flow, rate, model, n, |_| {})
}

/// [`two_particle`] with the scene adjusted by `edit` (rule, friction coefficients).
pub(crate) fn two_particle_with<B: Cell, F: FrictionLaw>(
    flow: Flow,
    rate: i32,
    model: Model,
    n: Vec2,
    edit: impl FnOnce(&mut Scene),
) -> Engine<B, F> {
    let mut scene = Scene::new(model, flow, 0.01, rate, 1, 2, 1.0);
    scene.numerics.kt = Some(5e3);
    edit(&mut scene);
    let side = 60.0;
    let cell = B::build(side, f64::from(rate), false);
    let centre = cell.basis().mul_vec(Vec2::new(0.01, 0.02));
    let x = vec![centre - n * 0.9995, centre + n * 0.9995];
    let state = State::fresh(cell, x, 1.0, Some(0.0));
    Engine::new(&scene, vec![1.0, 1.0], side * side, state).expect("engine")
}

fn stuck_after_one_step<B: Cell, F: FrictionLaw>(
    flow: Flow,
    rate: i32,
    model: Model,
    n: Vec2,
) -> bool {
    let mut e = two_particle::<B, F>(flow, rate, model, n);
    e.step(1e-4).expect("step");
    let c =
        e.st.contacts
            .iter()
            .find(|c| c.active)
            .expect("still in contact");
    c.stuck
}

pub(crate) fn cases() -> Vec<(Flow, i32, Vec2, f64)> {
    // (flow, rate sign, normal, sign of w = (Γ r)·t for the affine approach)
    let d = |deg: f64| Vec2::new(deg.to_radians().cos(), deg.to_radians().sin());
    vec![
        // shear +: compressional quadrant along (1, −1): w = −ṡ r n_y² < 0 always
        (Flow::Shear, 1, d(-45.0), -1.0),
        (Flow::Shear, 1, d(-20.0), -1.0),
        (Flow::Shear, -1, d(45.0), 1.0),
        (Flow::Shear, -1, d(70.0), 1.0),
        // extension +: compression along y; w = −2ε̇ r n_x n_y
        (Flow::Extension, 1, d(60.0), -1.0),
        (Flow::Extension, 1, d(120.0), 1.0),
        // extension −: compression along x
        (Flow::Extension, -1, d(30.0), 1.0),
        (Flow::Extension, -1, d(150.0), -1.0),
    ]
}

fn check_ratchets<B: Cell>(flow: Flow) {
    for (f, rate, n, w) in cases().into_iter().filter(|c| c.0 == flow) {
        let r1 = stuck_after_one_step::<B, Ratchet<true>>(f, rate, Model::RatchetCw, n);
        let r2 = stuck_after_one_step::<B, Ratchet<false>>(f, rate, Model::RatchetCcw, n);
        assert_eq!(r1, w > 0.0, "ratchet I, {f} rate {rate} n {n:?}");
        assert_eq!(r2, w < 0.0, "ratchet II, {f} rate {rate} n {n:?}");
        assert!(stuck_after_one_step::<B, InfinitelyFrictional>(
            f,
            rate,
            Model::Gear,
            n
        ));
        assert!(!stuck_after_one_step::<B, Frictionless>(
            f,
            rate,
            Model::Smooth,
            n
        ));
    }
}

#[test]
fn ratchet_rule_in_two_particle_shear_collisions() {
    check_ratchets::<LeesEdwards>(Flow::Shear);
    // under positive shear ratchet I behaves as smooth, ratchet II as gear (Fig. 2a)
    let n = Vec2::new(1.0, -1.0) * std::f64::consts::FRAC_1_SQRT_2;
    assert!(!stuck_after_one_step::<LeesEdwards, Ratchet<true>>(
        Flow::Shear,
        1,
        Model::RatchetCw,
        n
    ));
    assert!(stuck_after_one_step::<LeesEdwards, Ratchet<false>>(
        Flow::Shear,
        1,
        Model::RatchetCcw,
        n
    ));
}

#[test]
fn ratchet_rule_in_two_particle_extension_collisions() {
    check_ratchets::<KraynikReinelt>(Flow::Extension);
}

#[test]
fn stuck_contacts_build_stretch_and_sliding_ones_do_not() {
    let n = Vec2::new(1.0, -1.0) * std::f64::consts::FRAC_1_SQRT_2;
    let mut e = two_particle::<LeesEdwards, Ratchet<false>>(Flow::Shear, 1, Model::RatchetCcw, n);
    for _ in 0..20 {
        e.step(1e-4).expect("step");
    }
    let c = e.st.contacts.iter().find(|c| c.active).expect("contact");
    assert!(c.stuck && c.stretch != 0.0);
    let mut e = two_particle::<LeesEdwards, Ratchet<true>>(Flow::Shear, 1, Model::RatchetCw, n);
    for _ in 0..20 {
        e.step(1e-4).expect("step");
    }
    let c = e.st.contacts.iter().find(|c| c.active).expect("contact");
    assert!(!c.stuck && c.stretch == 0.0);
}

/// Runs a scene and its mirror image for one strain unit and returns the largest distance
/// between mirrored positions. Every operation on the trajectory is odd under the
/// reflection (wrapping rounds to the centred cell), so the two agree bit for bit.
fn mirror_distance<B: Cell, F: FrictionLaw, G: FrictionLaw>(model: Model, flow: Flow) -> f64 {
    mirror_distance_with::<B, F, G>(model, flow, |_| {})
}

/// [`mirror_distance`] with both scenes adjusted by `edit` (rule, friction coefficients)
/// before the mirror image is taken.
pub(crate) fn mirror_distance_with<B: Cell, F: FrictionLaw, G: FrictionLaw>(
    model: Model,
    flow: Flow,
    edit: impl Fn(&mut Scene),
) -> f64 {
    let mut scene = Scene::new(model, flow, 0.7, 1, 11, 120, 1.0);
    edit(&mut scene);
    let mut mirrored = scene.clone();
    mirrored.model = model.mirror();
    mirrored.init_mirror = true;
    if flow == Flow::Shear {
        mirrored.rate = -1;
    }
    let radii = packing::radii(scene.particles);
    let area = packing::cell_area(&radii, scene.phi);
    let a = initial_state::<B>(&scene, &radii, area.sqrt()).expect("state");
    let b = initial_state::<B>(&mirrored, &radii, area.sqrt()).expect("state");
    let mut ea = Engine::<B, F>::new(&scene, radii.clone(), area, a).expect("engine");
    let mut eb = Engine::<B, G>::new(&mirrored, radii, area, b).expect("engine");
    advance(&mut ea, 1.0);
    advance(&mut eb, 1.0);
    assert!((ea.st.strain - eb.st.strain).abs() < 1e-9);
    assert_eq!(ea.st.steps, eb.st.steps);
    let h = eb.st.cell.basis();
    let hinv = h.inv();
    ea.st
        .positions
        .iter()
        .zip(&eb.st.positions)
        .map(|(&xa, &xb)| minimal_image(h, hinv, B::mirror(xa) - xb).norm())
        .fold(0.0, f64::max)
}

#[test]
fn mirror_image_runs_follow_each_other_in_shear() {
    let tol = 0.0;
    let d = [
        mirror_distance::<LeesEdwards, Frictionless, Frictionless>(Model::Smooth, Flow::Shear),
        mirror_distance::<LeesEdwards, InfinitelyFrictional, InfinitelyFrictional>(
            Model::Gear,
            Flow::Shear,
        ),
        mirror_distance::<LeesEdwards, Ratchet<true>, Ratchet<false>>(
            Model::RatchetCw,
            Flow::Shear,
        ),
        mirror_distance::<LeesEdwards, Ratchet<false>, Ratchet<true>>(
            Model::RatchetCcw,
            Flow::Shear,
        ),
    ];
    assert!(
        d.iter().all(|&x| x <= tol),
        "largest mirrored distance per model: {d:?}"
    );
}

#[test]
fn mirror_image_runs_follow_each_other_in_extension() {
    let tol = 0.0;
    let d = [
        mirror_distance::<KraynikReinelt, Frictionless, Frictionless>(
            Model::Smooth,
            Flow::Extension,
        ),
        mirror_distance::<KraynikReinelt, InfinitelyFrictional, InfinitelyFrictional>(
            Model::Gear,
            Flow::Extension,
        ),
        mirror_distance::<KraynikReinelt, Ratchet<true>, Ratchet<false>>(
            Model::RatchetCw,
            Flow::Extension,
        ),
        mirror_distance::<KraynikReinelt, Ratchet<false>, Ratchet<true>>(
            Model::RatchetCcw,
            Flow::Extension,
        ),
    ];
    assert!(
        d.iter().all(|&x| x <= tol),
        "largest mirrored distance per model: {d:?}"
    );
}

#[test]
fn repulsive_contacts_and_approaching_pairs_give_positive_pressure() {
    // An overlapping pair pushed together by the flow: negative σ_xx + σ_yy (docs/physics.md §4).
    let n = Vec2::new(1.0, -1.0) * std::f64::consts::FRAC_1_SQRT_2;
    let mut e = two_particle::<LeesEdwards, Frictionless>(Flow::Shear, 1, Model::Smooth, n);
    e.solve(None).expect("solve");
    let s = e.sample(&e.sol, None);
    assert!(s.stress.trace() < -2.0 * 1e-12, "contact: {:?}", s.stress);
    // a lubricated pair (gap 0.01) on the compressional axis
    let mut e = two_particle::<LeesEdwards, Frictionless>(Flow::Shear, 1, Model::Smooth, n);
    let c = e.st.positions[0] + e.st.positions[1];
    e.st.positions[0] = c * 0.5 - n * 1.01;
    e.st.positions[1] = c * 0.5 + n * 1.01;
    e.st.contacts
        .iter_mut()
        .for_each(|c| *c = Default::default());
    e.solve(None).expect("solve");
    let s = e.sample(&e.sol, None);
    // the solvent part 2E∞ is traceless, so the trace is the particles' alone
    assert!(s.stress.trace() < 0.0, "lubrication: {:?}", s.stress);
    assert_eq!(s.z, 0.0);
}

#[test]
fn a_timed_window_counts_only_the_steps_after_its_start() {
    use crate::{BenchFlags, RunOptions, run_profiled};
    let scene = Scene::new(Model::Smooth, Flow::Shear, 0.5, 1, 1, 60, 0.3);
    let (whole, p_whole) =
        run_profiled(&scene, &RunOptions::default(), BenchFlags::default()).expect("run");
    let flags = BenchFlags {
        time_from: 0.1,
        ..Default::default()
    };
    let (windowed, p) = run_profiled(&scene, &RunOptions::default(), flags).expect("run");
    // timing changes nothing in the physics
    assert_eq!(whole.eta.to_bits(), windowed.eta.to_bits());
    assert_eq!(whole.steps, windowed.steps);
    assert_eq!(p_whole.window_steps, whole.steps);
    // independent count: step an engine as the run loop does until strain 0.1
    let radii = packing::radii(scene.particles);
    let area = packing::cell_area(&radii, scene.phi);
    let st = initial_state::<LeesEdwards>(&scene, &radii, area.sqrt()).expect("state");
    let mut e = Engine::<LeesEdwards, Frictionless>::new(&scene, radii, area, st).expect("engine");
    while e.st.strain < 0.1 - 1e-12 {
        let s = e.st.strain;
        e.step(scene.strain - s).expect("step");
    }
    assert_eq!(p.window_steps, whole.steps - e.st.steps);
    assert_eq!(p.window_from.to_bits(), e.st.strain.to_bits());
    assert!(p.factorisations <= p_whole.factorisations);
    // the window is part of its own run (never compared with another run's time)
    assert!(p.window_seconds > 0.0 && p.window_seconds <= windowed.wall_seconds);
    if p.window_cpu_seconds.is_finite() {
        assert!(p.window_cpu_seconds > 0.0);
    }
}

/// The decision variable χ·w of the one contact of a two-particle engine, from a fresh
/// solve with the contact in the given state.
fn decision_with(e: &mut Engine<LeesEdwards, Ratchet<false>>, stuck: bool, stretch: f64) -> f64 {
    let k =
        e.st.contacts
            .iter()
            .position(|c| c.active)
            .expect("contact");
    e.st.contacts[k].stuck = stuck;
    e.st.contacts[k].stretch = stretch;
    e.solve(None).expect("solve");
    let bg = e.background();
    e.decision(&e.sol, &e.sol.vel, k, bg)
}

#[test]
fn a_contact_its_own_spring_would_reverse_is_held_on_the_switching_surface() {
    // Ratchet II under positive shear, contact along (1, −1): the approach engages the
    // teeth (χ·w > 0 while free). A stretch of the right sign makes the spring reverse
    // χ·w within the step; the consistent step holds the contact at χ·w = 0 with the
    // fraction α of its spring given by two independent solves, free and full.
    let n = Vec2::new(1.0, -1.0) * std::f64::consts::FRAC_1_SQRT_2;
    let mut e = two_particle::<LeesEdwards, Ratchet<false>>(Flow::Shear, 1, Model::RatchetCcw, n);
    let free = decision_with(&mut e, false, 0.0);
    assert!(free > 0.0, "the approach engages ratchet II: χ·w = {free}");
    // one sign of stretch adds to χ·w, the other reverses it
    let (plus, minus) = (
        decision_with(&mut e, true, 0.05),
        decision_with(&mut e, true, -0.05),
    );
    let reversing = if plus < 0.0 { 0.05 } else { -0.05 };
    let full = plus.min(minus);
    assert!(
        full < 0.0 && plus.max(minus) > free,
        "χ·w: free {free}, ±0.05: {plus}, {minus}"
    );
    // χ·w is affine in the applied fraction of the spring
    let alpha = free / (free - full);
    assert!(alpha > 0.0 && alpha < 1.0);
    let d = decision_with(&mut e, true, reversing);
    assert!(d < 0.0);
    e.consistent().expect("consistent");
    let k = e.st.contacts.iter().position(|c| c.active).unwrap();
    let c = e.st.contacts[k];
    assert!(c.stuck, "a held contact keeps its teeth engaged");
    assert!(
        (c.stretch - alpha * reversing).abs() <= 1e-9 * reversing.abs(),
        "held stretch {} against α ξ = {}",
        c.stretch,
        alpha * reversing
    );
    let bg = e.background();
    assert!(
        e.decision(&e.sol, &e.sol.vel, k, bg).abs() <= 1e-9,
        "held on χ·w = 0"
    );
    // and the held stretch is exactly the state a fresh solve finds on the surface
    assert!(decision_with(&mut e, true, alpha * reversing).abs() <= 1e-9);
}

#[test]
fn the_midpoint_corrector_keeps_the_consistency_passs_states_and_solves_its_own_velocities() {
    // With the midpoint integrator the consistency pass decides at the start of the step
    // (the hold's α, engagements, releases); the predictor moves to the half step with the
    // pass's velocities, and the corrector solves there with the pass's contact states.
    // So the held stretch α ξ is kept, and the stretch then advances over the step with
    // the corrector's slip, not with the pass's.
    let n = Vec2::new(1.0, -1.0) * std::f64::consts::FRAC_1_SQRT_2;
    let mut e = two_particle::<LeesEdwards, Ratchet<false>>(Flow::Shear, 1, Model::RatchetCcw, n);
    e.scene.numerics.integrator = crate::Integrator::Midpoint;
    let reversing = if decision_with(&mut e, true, 0.05) < 0.0 {
        0.05
    } else {
        -0.05
    };
    let k = e.st.contacts.iter().position(|c| c.active).unwrap();
    // the pass alone, from the start state: α ξ and the pass's slip
    let start = e.st.contacts.clone();
    let _ = decision_with(&mut e, true, reversing);
    e.consistent().expect("consistent");
    let held = e.st.contacts[k].stretch;
    let pass_slip = e.motion(k).0;
    assert!(e.st.contacts[k].stuck && held.abs() < reversing.abs() && held != 0.0);
    // one midpoint step from the same start
    e.st.contacts = start;
    let _ = decision_with(&mut e, true, reversing);
    let dt = e.step(1e-4).expect("step");
    let c = e.st.contacts[k];
    let corrector_slip = e.motion(k).0;
    assert!(c.stuck, "still held");
    let expected = held + dt * corrector_slip;
    assert!(
        (c.stretch - expected).abs() <= 1e-12 * expected.abs(),
        "stretch {} against α ξ + dt·slip(corrector) = {expected}",
        c.stretch
    );
    assert!(
        (corrector_slip - pass_slip).abs() > 1e-9 * pass_slip.abs().max(1e-12),
        "the corrector solves its own velocities: {corrector_slip} against {pass_slip}"
    );
}

#[test]
fn the_lagged_decision_steps_with_an_engaged_contact_moving_against_its_teeth() {
    // The same reversing stretch under numerics revision 1: the step is taken with the
    // full spring and χ·w < 0, and the contact lets go only after it (a step late).
    let n = Vec2::new(1.0, -1.0) * std::f64::consts::FRAC_1_SQRT_2;
    let mut e = two_particle::<LeesEdwards, Ratchet<false>>(Flow::Shear, 1, Model::RatchetCcw, n);
    e.scene.numerics.events = crate::Events::Lagged;
    let reversing = if decision_with(&mut e, true, 0.05) < 0.0 {
        0.05
    } else {
        -0.05
    };
    let _ = decision_with(&mut e, true, reversing);
    let k = e.st.contacts.iter().position(|c| c.active).unwrap();
    e.step(1e-4).expect("step");
    let c = e.st.contacts[k];
    assert!(!c.stuck && c.stretch == 0.0, "released after the step");
    // consistent: the same start stays engaged, held
    let mut e = two_particle::<LeesEdwards, Ratchet<false>>(Flow::Shear, 1, Model::RatchetCcw, n);
    let _ = decision_with(&mut e, true, reversing);
    e.step(1e-4).expect("step");
    let c = e.st.contacts[k];
    assert!(c.stuck && c.stretch != 0.0 && c.stretch.abs() < reversing.abs());
}

#[test]
fn consistent_steps_leave_no_engaged_contact_reversed_and_no_free_one_engaging() {
    for lagged in [false, true] {
        let mut scene = Scene::new(Model::RatchetCcw, Flow::Shear, 0.7, 1, 5, 120, 1.0);
        scene.average_from = Some(0.0);
        if lagged {
            scene.numerics.events = crate::Events::Lagged;
        }
        let radii = packing::radii(scene.particles);
        let area = packing::cell_area(&radii, scene.phi);
        let st = initial_state::<LeesEdwards>(&scene, &radii, area.sqrt()).expect("state");
        let mut e =
            Engine::<LeesEdwards, Ratchet<false>>::new(&scene, radii, area, st).expect("engine");
        let (mut reversed, mut engaging) = (0usize, 0usize);
        for _ in 0..400 {
            e.solve(None).expect("solve");
            if !lagged {
                e.consistent().expect("consistent");
            }
            let bg = e.background();
            for (k, c) in e.st.contacts.iter().enumerate() {
                if !c.active {
                    continue;
                }
                let d = e.decision(&e.sol, &e.sol.vel, k, bg);
                if c.stuck && c.stretch != 0.0 && d < -1e-9 {
                    reversed += 1;
                }
                if !c.stuck && d > 1e-9 {
                    engaging += 1;
                }
            }
            let s = e.st.strain;
            e.step(1.0 - s).expect("step");
        }
        if lagged {
            assert!(
                reversed > 0 && engaging > 0,
                "lagged: {reversed} reversed, {engaging} engaging"
            );
        } else {
            assert_eq!((reversed, engaging), (0, 0));
            assert!(
                e.st.engagement.hold.held_contacts > 0,
                "some contacts were held"
            );
        }
    }
}

#[test]
fn the_refined_hold_gives_the_box_problems_answer_on_dense_steps() {
    // Revision 3 solves the hold by refinement with responses kept from earlier steps;
    // revision 2 solves the box problem with fresh responses. From the same state, each
    // step must hold and release the same contacts, leave every held one on the
    // switching surface under an independent fresh solve with the stretch it keeps, and
    // agree on the held stretches.
    let mut scene = Scene::new(Model::RatchetCw, Flow::Shear, 0.7, 1, 5, 150, 1.0);
    scene.average_from = Some(0.0);
    let radii = packing::radii(scene.particles);
    let area = packing::cell_area(&radii, scene.phi);
    let st = initial_state::<LeesEdwards>(&scene, &radii, area.sqrt()).expect("state");
    let mut e = Engine::<LeesEdwards, Ratchet<true>>::new(&scene, radii, area, st).expect("engine");
    // at this size the candidates fit in the direct columns: refine anyway
    e.flags.refine_always = true;
    let (mut compared, mut held, mut worst_d, mut worst_stretch) = (0, 0, 0.0f64, 0.0f64);
    for _ in 0..300 {
        let start = e.st.contacts.clone();
        e.scene.numerics.events = crate::Events::Consistent;
        e.solve(None).expect("solve");
        e.consistent().expect("box problem");
        let exact = e.st.contacts.clone();
        e.st.contacts = start;
        e.scene.numerics.events = crate::Events::Refined;
        e.solve(None).expect("solve");
        e.consistent().expect("refined hold");
        let refined = e.st.contacts.clone();
        let bg = e.background();
        for (k, (a, b)) in exact.iter().zip(&refined).enumerate() {
            assert_eq!((a.active, a.stuck), (b.active, b.stuck), "contact {k}");
            let scale = a.stretch.abs().max(1e-12);
            worst_stretch = worst_stretch.max((a.stretch - b.stretch).abs() / scale);
        }
        // the refined states under a fresh solve: no engaged contact with a load of its
        // own reversed beyond the decision tolerance, held ones on the surface
        e.solve(None).expect("fresh solve");
        for (k, c) in e.st.contacts.iter().enumerate() {
            if c.active && c.stuck && c.stretch != 0.0 {
                let d = e.decision(&e.sol, &e.sol.vel, k, bg);
                worst_d = worst_d.max((-d).max(0.0));
            }
        }
        held +=
            e.st.contacts
                .iter()
                .zip(&exact)
                .filter(|(c, a)| c.stuck && a.stuck && c.stretch != 0.0)
                .count();
        compared += 1;
        let s = e.st.strain;
        e.step(1.0 - s).expect("step");
    }
    eprintln!(
        "{held} held over {compared} steps; worst reversal {worst_d:e}, stretches {worst_stretch:e}"
    );
    assert!(compared == 300 && held > 0, "{compared} steps, {held} held");
    assert!(
        worst_d <= 1e-9,
        "an engaged contact reversed by {worst_d:e}"
    );
    assert!(
        worst_stretch <= 1e-6,
        "held stretches differ by {worst_stretch:e} relative"
    );
}

#[test]
fn the_default_scene_is_the_current_revision_and_reads_back() {
    let scene = Scene::new(Model::RatchetCw, Flow::Shear, 0.7, 1, 1, 100, 2.0);
    assert_eq!(scene.numerics.events, crate::Events::Refined);
    assert_eq!(scene.numerics.relaxation, crate::Relaxation::Exponential);
    assert_eq!(scene.numerics.revision(), Some(crate::NUMERICS_REVISION));
    let text = serde_json::to_string(&scene).unwrap();
    assert_eq!(Scene::from_stored_json(&text).unwrap(), scene);
    // the default relaxation is written out
    let v = serde_json::to_value(&scene).unwrap();
    assert_eq!(v["numerics"]["relaxation"], "exponential");
}

/// The numerics of revision 2 on a ratchet scene.
fn revision_two() -> Scene {
    let mut two = Scene::new(Model::RatchetCw, Flow::Shear, 0.7, 1, 1, 100, 2.0);
    two.numerics.events = crate::Events::Consistent;
    two.numerics.relaxation = crate::Relaxation::Linear;
    two.numerics.step_control = crate::StepControl::Fastest;
    two
}

#[test]
fn revision_two_leaves_its_relaxation_out_of_the_stored_json_and_reads_back() {
    // so that revision 2's scenes keep their hashes
    let two = revision_two();
    let v = serde_json::to_value(&two).unwrap();
    assert!(v["numerics"].get("relaxation").is_none());
    assert_eq!(Scene::from_stored_json(&v.to_string()).unwrap(), two);
    assert_eq!(two.numerics.revision(), Some(2));
}

#[test]
fn scenes_stored_without_the_events_field_read_back_as_numerics_revision_one() {
    let mut v = serde_json::to_value(revision_two()).unwrap();
    v["numerics"].as_object_mut().unwrap().remove("events");
    let old = Scene::from_stored_json(&v.to_string()).unwrap();
    assert_eq!(old.numerics.events, crate::Events::Lagged);
    assert_eq!(old.numerics.revision(), Some(1));
}

#[test]
fn a_scene_written_by_hand_without_the_numerics_fields_takes_todays_defaults() {
    let mut v = serde_json::to_value(revision_two()).unwrap();
    v["numerics"].as_object_mut().unwrap().remove("events");
    let by_hand: Scene = serde_json::from_value(v).unwrap();
    assert_eq!(by_hand.numerics.events, crate::Events::Refined);
    assert_eq!(by_hand.numerics.relaxation, crate::Relaxation::Exponential);
    assert_eq!(by_hand.numerics.revision(), Some(crate::NUMERICS_REVISION));
}

#[test]
fn the_fabric_of_one_contact_is_its_normal_squared() {
    let n = Vec2::new(0.6, -0.8);
    let mut e = two_particle::<LeesEdwards, Frictionless>(Flow::Shear, 1, Model::Smooth, n);
    e.solve(None).expect("solve");
    let f = e.sample(&e.sol, None).fabric;
    for (got, want) in [(f.xx, 0.36), (f.xy, -0.48), (f.yy, 0.64)] {
        assert!((got - want).abs() < 1e-12, "{f:?}");
    }
}

#[test]
fn a_run_that_refines_its_hold_on_every_step_resumes_bit_for_bit() {
    // Revision 3's refinement keeps the responses of held contacts within blocks of
    // steps; a checkpoint falls on a block start, so a resumed run repeats the
    // uninterrupted one. At N = 100 the candidates fit in the direct columns, so the
    // refinement is forced (the check `refine-always`).
    use crate::{BenchFlags, Checkpointing, RunError, RunOptions, run_profiled};
    use std::sync::atomic::{AtomicBool, Ordering};
    let flags = BenchFlags {
        refine_always: true,
        ..Default::default()
    };
    for (model, flow) in [
        (Model::RatchetCcw, Flow::Shear),
        (Model::RatchetCw, Flow::Extension),
    ] {
        let mut scene = Scene::new(model, flow, 0.65, -1, 3, 100, 1.2);
        scene.average_from = Some(0.2);
        let run = |opts: &RunOptions<'_>| run_profiled(&scene, opts, flags).map(|(r, _)| r);
        let reference = run(&RunOptions::default()).expect("run");
        let dir = std::env::temp_dir().join(format!(
            "oddflow-unit-{}-refine-{model}-{flow}",
            std::process::id()
        ));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).expect("dir");
        let ck = Checkpointing {
            path: dir.join("state.ckpt"),
            every: 0.25,
        };
        let stop = AtomicBool::new(false);
        let progress = |p: crate::Progress| {
            if p.strain > 0.7 {
                stop.store(true, Ordering::Relaxed);
            }
        };
        let interrupted = run(&RunOptions {
            checkpoint: Some(ck.clone()),
            stop: Some(&stop),
            progress: Some(&progress),
            ..Default::default()
        });
        assert!(
            matches!(interrupted, Err(RunError::Interrupted { strain }) if strain > 0.7),
            "{model} {flow}: expected an interruption"
        );
        let resumed = run(&RunOptions {
            checkpoint: Some(ck),
            ..Default::default()
        })
        .expect("resume");
        let bits = |r: &crate::RunResult| {
            let mut r = r.clone();
            r.wall_seconds = 0.0;
            serde_json::to_string(&r).expect("json")
        };
        assert_eq!(bits(&reference), bits(&resumed), "{model} {flow}");
        let _ = std::fs::remove_dir_all(&dir);
    }
}
