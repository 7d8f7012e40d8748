//! Observed order of convergence of each integrator on two-particle ratchet collisions,
//! at fixed step sizes against a run with a step 64 times finer: on a trajectory without
//! events (an engaged contact that stays engaged), and on one whose switch (the contact
//! forms and its teeth engage) falls inside a step.

use crate::cell::Cell;
use crate::engine::{Engine, State};
use crate::{Events, Flow, Integrator, Model, Relaxation, Scene};
use oddflow_boundary::{Boundary, LeesEdwards};
use oddflow_contact::Ratchet;
use oddflow_geometry::{Mat2Ext, Vec2};

/// A numerical scheme of the test: integrator, relaxation factor, ratchet decision.
type Scheme = (Integrator, Relaxation, Events);

/// Ratchet II disks of unit radius at centre distance `distance` along (1, −1), in
/// positive shear, stepped with `steps` equal steps to strain `to`. Returns the pair's
/// separation vector and the stretch of its contact at the end (0 without one) and the
/// strain at which the teeth first engaged.
fn collide(scheme: Scheme, distance: f64, to: f64, steps: u32) -> (Vec2, f64, f64) {
    let (integrator, relaxation, events) = scheme;
    let mut scene = Scene::new(Model::RatchetCcw, Flow::Shear, 0.01, 1, 1, 2, 1.0);
    scene.numerics.kt = Some(5e3);
    // the step is set by the caller alone
    scene.numerics.d_max = 1e6;
    scene.numerics.step_control = crate::StepControl::Fastest;
    scene.numerics.integrator = integrator;
    scene.numerics.relaxation = relaxation;
    scene.numerics.events = events;
    let side = 60.0;
    let cell = LeesEdwards::build(side, 1.0, false);
    let n = Vec2::new(1.0, -1.0) * std::f64::consts::FRAC_1_SQRT_2;
    let centre = cell.basis().mul_vec(Vec2::new(0.01, 0.02));
    let x = vec![centre - n * (0.5 * distance), centre + n * (0.5 * distance)];
    let state = State::fresh(cell, x, 1.0, Some(0.0));
    let mut e: Engine<LeesEdwards, Ratchet<false>> =
        Engine::new(&scene, vec![1.0, 1.0], side * side, state).expect("engine");
    let dt = to / f64::from(steps);
    let mut engaged_at = f64::NAN;
    for _ in 0..steps {
        e.step(dt).expect("step");
        if engaged_at.is_nan() && e.st.contacts.iter().any(|c| c.active && c.stuck) {
            engaged_at = e.st.strain;
        }
    }
    let r = e.st.positions[1] - e.st.positions[0];
    let stretch =
        e.st.contacts
            .iter()
            .find(|c| c.active)
            .map_or(0.0, |c| c.stretch);
    (r, stretch, engaged_at)
}

/// Errors in the separation and in the stretch at `steps`, 2·`steps`, 4·`steps` against
/// 64·`steps`, and the observed orders log₂(e(n)/e(2n)).
fn observed_orders(scheme: Scheme, distance: f64, to: f64, steps: u32) -> Vec<(f64, f64)> {
    let (r_ref, s_ref, _) = collide(scheme, distance, to, 64 * steps);
    let errors: Vec<(f64, f64)> = [1, 2, 4]
        .iter()
        .map(|&m| {
            let (r, s, _) = collide(scheme, distance, to, m * steps);
            ((r - r_ref).norm(), (s - s_ref).abs())
        })
        .collect();
    errors
        .windows(2)
        .map(|w| ((w[0].0 / w[1].0).log2(), (w[0].1 / w[1].1).log2()))
        .collect()
}

/// Every integrator with its nominal order; the implicit-stretch advance with both
/// relaxation factors.
const SCHEMES: [(Scheme, f64); 6] = [
    (
        (Integrator::Euler, Relaxation::Linear, Events::Refined),
        1.0,
    ),
    (
        (Integrator::Midpoint, Relaxation::Linear, Events::Refined),
        2.0,
    ),
    (
        (
            Integrator::ImplicitSprings,
            Relaxation::Linear,
            Events::Refined,
        ),
        1.0,
    ),
    (
        (
            Integrator::ImplicitContacts,
            Relaxation::Linear,
            Events::Refined,
        ),
        1.0,
    ),
    (
        (
            Integrator::ImplicitStretch,
            Relaxation::Linear,
            Events::Refined,
        ),
        1.0,
    ),
    (
        (
            Integrator::ImplicitStretch,
            Relaxation::Exponential,
            Events::Refined,
        ),
        1.0,
    ),
];

/// Strain of the window and the coarsest number of steps: dt = 5e-4 to 1.25e-4, inside
/// the normal springs' stability range (their relaxation takes a few 1e-3 of strain).
const WINDOW: f64 = 0.1;
const STEPS: u32 = 200;

#[test]
fn each_integrator_converges_at_its_order_on_a_collision_without_events() {
    // touching at the start: the contact forms in the first step and its teeth engage at
    // the start of the second, in every run, and it stays engaged over the window, so
    // nothing switches inside a step
    for (scheme, order) in SCHEMES {
        let (_, stretch, at) = collide(scheme, 2.0, WINDOW, STEPS);
        assert!(
            at <= 2.0 * WINDOW / f64::from(STEPS) && stretch != 0.0,
            "{scheme:?}: engaged at {at}, final stretch {stretch}"
        );
        let p = observed_orders(scheme, 2.0, WINDOW, STEPS);
        let mean = |f: fn(&(f64, f64)) -> f64| p.iter().map(f).sum::<f64>() / p.len() as f64;
        assert!(
            (mean(|x| x.0) - order).abs() <= 0.25,
            "{scheme:?}: separation converges at {p:?}, nominal order {order}"
        );
        assert!(
            mean(|x| x.1) >= order - 0.25,
            "{scheme:?}: stretch converges at {p:?}, nominal order {order}"
        );
    }
}

#[test]
fn a_switch_inside_a_step_keeps_first_order() {
    // a gap of 2e-4 closes under the shear and the teeth engage as the contact forms,
    // at a strain that is no multiple of any of the steps
    for (scheme, _) in SCHEMES {
        let (_, _, at) = collide(scheme, 2.0002, WINDOW, 64 * STEPS);
        let dt = WINDOW / f64::from(STEPS);
        let within = (at / dt).fract();
        assert!(
            at > 0.2 * WINDOW && at < 0.95 * WINDOW && within > 0.05 && within < 0.95,
            "{scheme:?}: engaged at {at}"
        );
        let p = observed_orders(scheme, 2.0002, WINDOW, STEPS);
        let finest = p.last().expect("two orders");
        assert!(
            finest.0 >= 0.8 && finest.1 >= 0.8,
            "{scheme:?}: engaged at {at}, observed orders {p:?}"
        );
    }
}
