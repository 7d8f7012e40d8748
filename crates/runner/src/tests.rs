//! Tests that need the engine's insides: the ratchet rule on hand-made two-particle
//! collisions, and mirror-image runs that must follow each other to round-off.

use crate::engine::{Engine, State};
use crate::sampling::Sampler;
use crate::{Cell, Flow, Model, Scene, initial_state, packing};
use oddflow_boundary::{KraynikReinelt, LeesEdwards, minimal_image};
use oddflow_contact::{FrictionLaw, Frictionless, InfinitelyFrictional, Ratchet};
use oddflow_geometry::Vec2;

fn advance<B: Cell, F: FrictionLaw>(e: &mut Engine<B, F>, to: f64) {
    while e.st.strain < to - 1e-12 {
        let s = e.st.strain;
        e.step(to - s).expect("step");
    }
}

/// Two unit disks touching along `n` (slight overlap) in the middle of a large cell.
fn two_particle<B: Cell, F: FrictionLaw>(
    flow: Flow,
    rate: i32,
    model: Model,
    n: Vec2,
) -> Engine<B, F> {
    let mut scene = Scene::new(model, flow, 0.01, rate, 1, 2, 1.0);
    scene.numerics.kt = Some(5e3);
    let side = 60.0;
    let cell = B::build(side, f64::from(rate), false);
    let centre = cell.basis().apply(Vec2::new(0.01, 0.02));
    let x = vec![centre - n * 0.9995, centre + n * 0.9995];
    let state = State {
        cell,
        positions: x,
        pairs: Vec::new(),
        contacts: Vec::new(),
        strain: 0.0,
        steps: 0,
        drift: Vec::new(),
        affine_since: 0.0,
        last_speed: 1.0,
        sampler: Sampler::new(1.0, 0.0),
        next_checkpoint: 0.0,
        next_snapshot: 0,
        engagement: Default::default(),
    };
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

fn cases() -> Vec<(Flow, i32, Vec2, f64)> {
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
    let scene = Scene::new(model, flow, 0.7, 1, 11, 120, 1.0);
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
    let h = eb.st.cell.basis();
    let hinv = h.inverse();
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
    // An overlapping pair pushed together by the flow: negative σ_xx + σ_yy (PHYSICS.md §4).
    let n = Vec2::new(1.0, -1.0) * std::f64::consts::FRAC_1_SQRT_2;
    let mut e = two_particle::<LeesEdwards, Frictionless>(Flow::Shear, 1, Model::Smooth, n);
    e.solve(None).expect("solve");
    let s = e.sample(None);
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
    let s = e.sample(None);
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
    assert!(p.window_seconds > 0.0 && p.window_seconds <= whole.wall_seconds);
    if p.window_cpu_seconds.is_finite() {
        assert!(p.window_cpu_seconds > 0.0);
    }
}
