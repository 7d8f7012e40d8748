//! The engagement rules and finite friction on hand-made collisions and dense runs: each
//! rule engages on its own variable, holds or lets go as its release part says, keeps the
//! mirror identity bit for bit, and every spring stays inside its Coulomb cone.

use crate::cell::{Cell, initial_state};
use crate::engine::Engine;
use crate::tests::{cases, mirror_distance_with, two_particle_with};
use crate::{Flow, Model, Rule, Scene, packing};
use oddflow_boundary::{KraynikReinelt, LeesEdwards};
use oddflow_contact::{Coulomb, FrictionLaw, Frictionless, InfinitelyFrictional, Ratchet};
use oddflow_geometry::Vec2;

/// Index of the one active contact of a two-particle engine.
fn contact<B: Cell, F: FrictionLaw>(e: &Engine<B, F>) -> usize {
    e.st.contacts
        .iter()
        .position(|c| c.active)
        .expect("in contact")
}

/// (surface slip, w) of the free contact, from a frictionless engine: what a ratchet
/// contact whose teeth are free sees.
fn free_motion<B: Cell>(flow: Flow, rate: i32, n: Vec2) -> (f64, f64) {
    let mut e = two_particle_with::<B, Frictionless>(flow, rate, Model::Smooth, n, |_| {});
    e.solve(None).expect("solve");
    e.motion(contact(&e))
}

fn engaged_after_one_step<B: Cell, F: FrictionLaw>(
    flow: Flow,
    rate: i32,
    model: Model,
    n: Vec2,
    rule: Rule,
) -> bool {
    let mut e = two_particle_with::<B, F>(flow, rate, model, n, |s| s.rule = rule);
    e.step(1e-4).expect("step");
    e.st.contacts[contact(&e)].stuck
}

/// Collisions of the rule tests: (flow, rate sign, normal). In shear the particles spin
/// with the vorticity, so surface slip and centre motion disagree in sign within 45° of
/// the flow direction (slip ≈ ṡ(1 − 2n_y²)·a against w = −ṡ r n_y²); planar extension
/// has no vorticity, and for a free pair the two agree.
fn rule_cases() -> Vec<(Flow, i32, Vec2)> {
    let d = |deg: f64| Vec2::new(deg.to_radians().cos(), deg.to_radians().sin());
    let mut out: Vec<(Flow, i32, Vec2)> =
        [(-20.0, 1), (-70.0, 1), (20.0, -1), (70.0, -1), (20.0, 1)]
            .into_iter()
            .map(|(deg, rate)| (Flow::Shear, rate, d(deg)))
            .collect();
    out.extend(
        cases()
            .into_iter()
            .filter(|c| c.0 == Flow::Extension)
            .map(|c| (c.0, c.1, c.2)),
    );
    out
}

fn check_engagement<B: Cell>(flow: Flow) {
    let mut discriminating = 0;
    for (f, rate, n) in rule_cases().into_iter().filter(|c| c.0 == flow) {
        let (slip, w) = free_motion::<B>(f, rate, n);
        assert!(
            slip.abs() > 1e-3 && w.abs() > 1e-3,
            "{f} {rate} {n:?}: {slip} {w}"
        );
        discriminating += usize::from(slip * w < 0.0);
        for rule in Rule::ALL {
            let var = if rule.engages_on_slip() { slip } else { w };
            // teeth engaged from zero stretch carry no load: under the unload rules they
            // keep engaged through the step only if the slip loads them
            let kept =
                |chi: f64| chi * var > 0.0 && (!rule.releases_on_unload() || chi * slip > 0.0);
            let i = engaged_after_one_step::<B, Ratchet<true>>(f, rate, Model::RatchetCw, n, rule);
            let ii =
                engaged_after_one_step::<B, Ratchet<false>>(f, rate, Model::RatchetCcw, n, rule);
            assert_eq!(i, kept(1.0), "ratchet I, {rule}, {f} rate {rate} n {n:?}");
            assert_eq!(
                ii,
                kept(-1.0),
                "ratchet II, {rule}, {f} rate {rate} n {n:?}"
            );
        }
    }
    // in shear the cases include collisions where the two engage variables disagree, so
    // the test tells the rules apart
    assert!(
        flow == Flow::Extension || discriminating >= 2,
        "{flow}: {discriminating} cases separate slip from centre"
    );
}

/// Frame indifference (docs/physics.md §3.2.3): a rigid rotation ω superposed on a contact
/// pair, about any point, moves the decision variable of `centre` and `centre-hold` by
/// χ ω r and that of `slip` and `one-way` by χ ω h, h the gap (an overlap here).
fn check_rotation<B: Cell, F: FrictionLaw>(flow: Flow, model: Model, chi: f64) {
    for (f, rate, n) in rule_cases().into_iter().filter(|c| c.0 == flow) {
        for rule in Rule::ALL {
            let mut e = two_particle_with::<B, F>(f, rate, model, n, |s| s.rule = rule);
            e.solve(None).expect("solve");
            let k = contact(&e);
            let bg = e.background();
            let (i, j) = (e.st.pairs[k].i as usize, e.st.pairs[k].j as usize);
            let g = e.sol.geo[k];
            assert!(g.gap < 0.0 && g.gap > -0.01, "{rule}: gap {}", g.gap);
            let before = e.decision(&e.sol, &e.sol.vel, k, bg);
            for (omega, shift) in [(0.5, Vec2::new(0.3, -0.7)), (-1.3, Vec2::new(-2.0, 0.4))] {
                // about x₀ = x_i − shift/ω⊥: U_i gains a uniform shift, U_j the same plus
                // ω ẑ × (x_j − x_i) = ω r t, both spins gain ω
                let t = g.tangent() * (omega * g.distance);
                let mut v = e.sol.vel.clone();
                for (p, extra) in [(i, Vec2::zeros()), (j, t)] {
                    v[3 * p] += shift.x + extra.x;
                    v[3 * p + 1] += shift.y + extra.y;
                    v[3 * p + 2] += omega;
                }
                let moved = e.decision(&e.sol, &v, k, bg) - before;
                let expected = chi
                    * omega
                    * if rule.engages_on_slip() {
                        g.gap
                    } else {
                        g.distance
                    };
                assert!(
                    (moved - expected).abs() <= 1e-12 * (1.0 + before.abs() + expected.abs()),
                    "{rule}, {f} rate {rate}, n {n:?}, ω {omega}: moved {moved:e}, expected {expected:e}"
                );
                if rule.engages_on_slip() {
                    assert!(moved.abs() <= 0.01 * (omega * g.distance).abs());
                }
            }
        }
    }
}

#[test]
fn a_rigid_rotation_moves_the_centre_rules_by_omega_r_and_the_slip_rules_by_omega_h() {
    check_rotation::<LeesEdwards, Ratchet<true>>(Flow::Shear, Model::RatchetCw, 1.0);
    check_rotation::<LeesEdwards, Ratchet<false>>(Flow::Shear, Model::RatchetCcw, -1.0);
    check_rotation::<KraynikReinelt, Ratchet<true>>(Flow::Extension, Model::RatchetCw, 1.0);
    check_rotation::<KraynikReinelt, Ratchet<false>>(Flow::Extension, Model::RatchetCcw, -1.0);
}

#[test]
fn each_rule_engages_on_its_own_variable_in_shear_collisions() {
    check_engagement::<LeesEdwards>(Flow::Shear);
}

#[test]
fn each_rule_engages_on_its_own_variable_in_extension_collisions() {
    check_engagement::<KraynikReinelt>(Flow::Extension);
}

/// Steps of an engaged ratchet contact under shear at rate `rate`, 20° off the flow
/// direction in the compressional quadrant (mirrored for rate −1, ratchet I there), from
/// a loaded stretch: (engaged, stretch) after each step. There the centres approach
/// against ratchet II's teeth (χ·w > 0) while the surfaces slip with them (χ·ẋ_s < 0),
/// so the rules disagree.
fn engaged_sequence(rule: Rule, rate: i32, steps: usize) -> Vec<(bool, f64)> {
    let d = |deg: f64| Vec2::new(deg.to_radians().cos(), deg.to_radians().sin());
    let edit = |sc: &mut Scene| {
        sc.rule = rule;
        sc.numerics.integrator = crate::Integrator::Euler;
    };
    // loaded: χ·ξ > 0
    let (n, chi) = if rate > 0 {
        (d(-20.0), -1.0)
    } else {
        (d(200.0), 1.0)
    };
    let loaded = 0.002 * chi;
    let mut out = Vec::new();
    macro_rules! run {
        ($f:ty, $m:expr) => {{
            let mut e = two_particle_with::<LeesEdwards, $f>(Flow::Shear, rate, $m, n, edit);
            let k = contact(&e);
            e.st.contacts[k].stuck = true;
            e.st.contacts[k].stretch = loaded;
            for _ in 0..steps {
                e.step(1e-4).expect("step");
                let c = e.st.contacts[k];
                assert!(c.active);
                out.push((c.stuck, c.stretch * chi));
            }
        }};
    }
    if rate > 0 {
        run!(Ratchet<false>, Model::RatchetCcw)
    } else {
        run!(Ratchet<true>, Model::RatchetCw)
    }
    out
}

#[test]
fn engaged_contacts_follow_each_rules_stick_slide_sequence() {
    for rate in [1, -1] {
        // centre: the centres keep approaching against the teeth, so they never let go
        // (the stretch, χ·ξ in the second slot, is driven through zero and beyond)
        let s = engaged_sequence(Rule::Centre, rate, 400);
        assert!(s.iter().all(|&(e, _)| e), "centre let go");
        assert!(
            s.last().unwrap().1 < 0.0,
            "centre: the slip unloads and reverses the spring"
        );
        // slip: the surfaces slip with the teeth, so the contact is held on its switching
        // surface by a shrinking part of the spring and then lets go, for good
        let s = engaged_sequence(Rule::Slip, rate, 400);
        assert!(
            s[0].1 < 0.002 * (1.0 - 1e-3),
            "slip: the full spring was kept"
        );
        let free = s.iter().position(|&(e, _)| !e).expect("slip never let go");
        assert!(s[free..].iter().all(|&(e, x)| !e && x == 0.0));
        // the unload rules: loaded teeth hold, unloading with the slip, and let go at the
        // step where the stretch passes zero; then centre-hold re-engages on the centres'
        // approach and lets go within the same step, and one-way never re-engages
        for rule in [Rule::OneWay, Rule::CentreHold] {
            let s = engaged_sequence(rule, rate, 400);
            let free = s.iter().position(|&(e, _)| !e).expect("never let go");
            assert!(free > 0, "{rule}: let go while loaded");
            assert!(s[..free].iter().all(|&(e, x)| e && x > 0.0), "{rule}");
            assert!(
                s[..free].windows(2).all(|w| w[1].1 < w[0].1),
                "{rule}: not unloading"
            );
            assert!(
                s[free..].iter().all(|&(e, x)| !e && x == 0.0),
                "{rule}: {:?}",
                &s[free..]
            );
        }
        // the reverse rules keep strictly less than the unload rules at the first step
        let (slip, hold) = (
            engaged_sequence(Rule::Slip, rate, 1),
            engaged_sequence(Rule::OneWay, rate, 1),
        );
        assert!(!slip[0].0 || slip[0].1 < hold[0].1, "{slip:?} {hold:?}");
    }
}

/// A dense ratchet II run (N = 120, φ = 0.7, shear) with the scene adjusted by `edit`,
/// checking after every consistent solve that the engaged set is what the rule says and
/// after every step that each spring is inside its Coulomb cone. Returns (engaged
/// contact-steps, held contact-steps, sliding contact-steps).
fn dense_invariants(edit: impl Fn(&mut Scene)) -> (usize, u64, usize) {
    let mut scene = Scene::new(Model::RatchetCcw, Flow::Shear, 0.7, 1, 5, 120, 1.0);
    scene.average_from = Some(0.0);
    edit(&mut scene);
    scene.validate().expect("valid scene");
    let (lock, free) = scene.friction_coefficients();
    let radii = packing::radii(scene.particles);
    let area = packing::cell_area(&radii, scene.phi);
    let st = initial_state::<LeesEdwards>(&scene, &radii, area.sqrt()).expect("state");
    let mut e =
        Engine::<LeesEdwards, Ratchet<false>>::new(&scene, radii, area, st).expect("engine");
    let (kn, kt) = scene.stiffness();
    let unload = scene.rule.releases_on_unload();
    let (mut engaged, mut sliding) = (0usize, 0usize);
    for step in 0..300 {
        e.solve(None).expect("solve");
        e.consistent().expect("consistent");
        let bg = e.background();
        for (k, c) in e.st.contacts.iter().enumerate() {
            if !c.active {
                continue;
            }
            let d = e.decision(&e.sol, &e.sol.vel, k, bg);
            // χ = −1 for ratchet II
            let load = -c.stretch;
            if c.stuck {
                engaged += 1;
                if unload && free == 0.0 {
                    assert!(
                        load >= 0.0,
                        "{}, step {step}: engaged teeth pulled the wrong way, {c:?}, now {}",
                        scene.rule,
                        e.st.steps
                    );
                } else if free == 0.0 && c.stretch != 0.0 {
                    assert!(d >= -1e-9, "step {step}: engaged contact reversed, {d}");
                }
            } else {
                assert!(d <= 1e-9, "step {step}: free contact left engaging, {d}");
            }
        }
        let s = e.st.strain;
        e.step(1.0 - s).expect("step");
        for k in 0..e.st.contacts.len() {
            let c = e.st.contacts[k];
            if !c.active {
                continue;
            }
            let mu = if c.stuck { lock } else { free };
            let cap = mu * kn * (-e.gap(k)) / kt;
            assert!(
                c.stretch.abs() <= cap * (1.0 + 1e-12),
                "step {step}: |ξ| = {} beyond the cone {cap}",
                c.stretch.abs()
            );
            sliding += usize::from(c.sliding);
        }
    }
    (engaged, e.st.engagement.hold.held_contacts, sliding)
}

#[test]
fn dense_runs_keep_each_rules_engaged_set_and_every_spring_inside_its_cone() {
    for rule in Rule::ALL {
        let (engaged, held, _) = dense_invariants(|s| s.rule = rule);
        assert!(engaged > 0, "{rule}: nothing engaged");
        // only the reverse rules hold contacts on a switching surface
        assert_eq!(held > 0, !rule.releases_on_unload(), "{rule}: {held} held");
    }
    // finite friction: engaged teeth slide at μ_lock, free ones at μ_free
    for (lock, free) in [(0.5, 0.0), (1.0, 0.1)] {
        for rule in [Rule::Centre, Rule::OneWay] {
            let (engaged, _, sliding) = dense_invariants(|s| {
                s.rule = rule;
                s.mu_lock = Some(lock);
                s.mu_free = (free > 0.0).then_some(free);
            });
            assert!(
                engaged > 0 && sliding > 0,
                "{rule} ({lock}, {free}): {engaged} {sliding}"
            );
        }
    }
}

/// Largest distance between ratchet II at +ṡ and its mirror image (ratchet I at −ṡ in
/// shear, at the same ṡ in extension) after one strain unit, both adjusted by `edit`.
fn mirror_distance<B: Cell, F: FrictionLaw, G: FrictionLaw>(
    flow: Flow,
    edit: impl Fn(&mut Scene),
) -> f64 {
    mirror_distance_with::<B, F, G>(Model::RatchetCcw, flow, edit)
}

#[test]
fn every_rule_and_finite_friction_keep_the_mirror_identity_bit_for_bit() {
    let mut d = Vec::new();
    for rule in Rule::ALL {
        let edit = |s: &mut Scene| s.rule = rule;
        d.push((
            rule.name(),
            mirror_distance::<LeesEdwards, Ratchet<false>, Ratchet<true>>(Flow::Shear, edit),
            mirror_distance::<KraynikReinelt, Ratchet<false>, Ratchet<true>>(Flow::Extension, edit),
        ));
    }
    let finite = |s: &mut Scene| {
        s.rule = Rule::OneWay;
        s.mu_lock = Some(1.0);
        s.mu_free = Some(0.1);
    };
    d.push((
        "one-way (1, 0.1)",
        mirror_distance::<LeesEdwards, Ratchet<false>, Ratchet<true>>(Flow::Shear, finite),
        mirror_distance::<KraynikReinelt, Ratchet<false>, Ratchet<true>>(Flow::Extension, finite),
    ));
    assert!(
        d.iter().all(|&(_, a, b)| a == 0.0 && b == 0.0),
        "largest mirrored distance (shear, extension): {d:?}"
    );
}

#[test]
fn coulomb_contacts_slide_on_the_cone_and_infinite_mu_is_gear_like() {
    // a pair pressed together in the compressional quadrant of shear, 20° off the flow
    // direction where the surfaces slip fast, μ = 0.05: the contact slides with
    // |F_t| = μ |F_n| exactly
    let n = Vec2::new(20f64.to_radians().cos(), -(20f64.to_radians().sin()));
    let mut e = two_particle_with::<LeesEdwards, Coulomb>(Flow::Shear, 1, Model::Coulomb, n, |s| {
        s.mu = Some(0.05)
    });
    let mut slid = 0;
    for _ in 0..200 {
        e.step(1e-4).expect("step");
        let k = contact(&e);
        let c = e.st.contacts[k];
        let (kn, kt) = e.scene.stiffness();
        let cone = 0.05 * kn * (-e.gap(k));
        let ft = kt * c.stretch.abs();
        assert!(ft <= cone * (1.0 + 1e-12), "{ft} beyond {cone}");
        if c.sliding {
            slid += 1;
            assert!((ft - cone).abs() <= 1e-12 * cone);
        }
    }
    assert!(slid > 0, "the contact never slid");
    // μ large enough never to be reached: the gear-like run, bit for bit
    let gear = Scene::new(Model::Gear, Flow::Shear, 0.6, 1, 4, 100, 0.5);
    let coulomb = Scene {
        model: Model::Coulomb,
        mu: Some(1e6),
        ..gear.clone()
    };
    let a = crate::run(&gear, &Default::default()).expect("gear");
    let b = crate::run(&coulomb, &Default::default()).expect("coulomb");
    assert_eq!(
        (a.eta.to_bits(), a.lambda.to_bits(), a.steps),
        (b.eta.to_bits(), b.lambda.to_bits(), b.steps)
    );
    // and μ = 0 carries no tangential force: the pair moves as smooth particles do
    let mut s =
        two_particle_with::<LeesEdwards, Frictionless>(Flow::Shear, 1, Model::Smooth, n, |_| {});
    let mut c = two_particle_with::<LeesEdwards, Coulomb>(Flow::Shear, 1, Model::Coulomb, n, |s| {
        s.mu = Some(0.0)
    });
    for _ in 0..50 {
        s.step(1e-4).expect("step");
        c.step(1e-4).expect("step");
    }
    for p in 0..2 {
        assert!((s.st.positions[p] - c.st.positions[p]).norm() < 1e-12);
    }
    let _ = InfinitelyFrictional;
}

#[test]
fn every_rule_recovers_the_solvent_in_the_dilute_limit() {
    for rule in Rule::ALL {
        for model in [Model::RatchetCw, Model::RatchetCcw] {
            let mut scene = Scene::new(model, Flow::Shear, 0.01, 1, 2, 60, 2.0);
            scene.average_from = Some(0.5);
            scene.rule = rule;
            let r = crate::run(&scene, &Default::default()).expect("run");
            assert!(r.lambda.abs() < 0.05, "{rule} {model}: lambda {}", r.lambda);
            assert!((r.eta - 1.0).abs() < 0.05, "{rule} {model}: eta {}", r.eta);
        }
    }
}
