//! The stress by source against closed forms, its sum rule on dense scenes, and its
//! transformation under the mirror (docs/physics.md §4.1, §5.1).

use crate::cell::Cell;
use crate::engine::{Engine, State};
use crate::tests::two_particle;
use crate::{Flow, Model, RunOptions, RunResult, Scene, run};
use oddflow_boundary::{Boundary, KraynikReinelt, LeesEdwards};
use oddflow_contact::{Frictionless, InfinitelyFrictional, dashpot_coefficients};
use oddflow_geometry::{Mat2Ext, Sym2, Vec2, Vec2Ext};
use oddflow_lubrication::{PairVelocity, pair_resistance};

fn close(a: Sym2, b: Sym2, tol: f64) -> bool {
    (a.xx - b.xx).abs() <= tol && (a.xy - b.xy).abs() <= tol && (a.yy - b.yy).abs() <= tol
}

/// Unit normal at `deg` degrees.
fn at(deg: f64) -> Vec2 {
    Vec2::new(deg.to_radians().cos(), deg.to_radians().sin())
}

fn touching_pair<B: Cell>(flow: Flow) {
    let n = at(30.0);
    let mut e = two_particle::<B, InfinitelyFrictional>(flow, 1, Model::Gear, n);
    let k =
        e.st.contacts
            .iter()
            .position(|c| c.active)
            .expect("contact");
    let xi = 2e-3;
    e.st.contacts[k].stuck = true;
    e.st.contacts[k].stretch = xi;
    e.solve(None).expect("solve");
    let s = e.sample(&e.sol, None);
    let src = s.sources;
    // closed form of the springs: r = 2 × 0.9995 n, h = −0.001, ā = 1, k_n = 10⁴ (φ 0.01
    // default of a gear scene is read back from the scene), k_t = 5 × 10³
    let (kn, kt) = e.scene.stiffness();
    let scale = 6.0 * std::f64::consts::PI / e.area;
    let r = 2.0 * 0.9995;
    let h = r - 2.0;
    let t = Vec2::new(-n.y, n.x);
    let normal_spring = n.sym_outer(n) * (scale * r * kn * h);
    let tangential = n.sym_outer(t) * (scale * r * kt * xi);
    let tol = 1e-9 * (scale * r * kn * h.abs()).max(1.0);
    assert_eq!(
        src.lubrication,
        Sym2::ZERO,
        "a pair in contact has no lubrication"
    );
    assert!(close(src.tangential_engaged, tangential, tol), "{src:?}");
    assert_eq!(src.tangential_free, Sym2::ZERO);
    let torque = 0.5 * scale * r * kt * xi;
    assert!((src.contact_antisymmetric - torque).abs() <= tol, "{src:?}");
    // the dashpot's stresslet, from the pair resistance at the frozen coefficients and the
    // solved velocities
    let (cs, cl) = dashpot_coefficients(kn, e.scene.numerics.tau_n, e.scene.numerics.delta);
    let v = PairVelocity {
        u_i: e.sol.u(0),
        w_i: e.sol.w(0),
        u_j: e.sol.u(1),
        w_j: e.sol.w(1),
    };
    let strain_rate = e.st.cell.velocity_gradient().sym();
    let dashpot = pair_resistance(1.0, 1.0, cs, cl).stresslet(n, &v, strain_rate) * scale;
    assert!(
        close(src.contact_normal, normal_spring + dashpot, tol),
        "{src:?}"
    );
    assert!(close(src.imposed, strain_rate * 2.0, 0.0));
    let sum = src.imposed + src.lubrication + src.contact_normal + tangential;
    assert!(close(sum, s.stress, tol), "{sum:?} {:?}", s.stress);
}

#[test]
fn a_touching_pair_files_its_springs_and_dashpot_under_contact_in_closed_form() {
    touching_pair::<LeesEdwards>(Flow::Shear);
    touching_pair::<KraynikReinelt>(Flow::Extension);
}

#[test]
fn a_pair_apart_files_its_stresslet_under_lubrication_only() {
    let scene = Scene::new(Model::Smooth, Flow::Shear, 0.01, 1, 1, 2, 1.0);
    let side = 60.0;
    let cell = LeesEdwards::build(side, 1.0, false);
    let centre = cell.basis().mul_vec(Vec2::new(0.01, 0.02));
    let n = at(-40.0);
    let x = vec![centre - n * 1.02, centre + n * 1.02];
    let state = State::fresh(cell, x, 1.0, Some(0.0));
    let mut e: Engine<LeesEdwards, Frictionless> =
        Engine::new(&scene, vec![1.0, 1.0], side * side, state).expect("engine");
    assert!(e.st.contacts.iter().all(|c| !c.active));
    e.solve(None).expect("solve");
    let s = e.sample(&e.sol, None);
    let src = s.sources;
    assert_eq!(src.contact_normal, Sym2::ZERO);
    assert_eq!(src.tangential_engaged + src.tangential_free, Sym2::ZERO);
    assert_eq!(src.contact_antisymmetric, 0.0);
    assert!(
        src.lubrication.xy.abs() > 0.0,
        "the pair interacts: {src:?}"
    );
    assert!(
        close(src.imposed + src.lubrication, s.stress, 1e-14),
        "{src:?}"
    );
}

/// η, λ, λ/η and the stress of every source of `r`, summed.
fn summed(r: &RunResult) -> [f64; 6] {
    let s = r.stress_by_source.as_ref().expect("stress by source");
    let parts = [
        &s.imposed,
        &s.lubrication,
        &s.contact_normal,
        &s.contact_tangential,
    ];
    let mut v = [0.0; 6];
    for p in parts {
        for (k, x) in [p.eta, p.lambda, p.lambda_over_eta, p.sxx, p.sxy, p.syy]
            .into_iter()
            .enumerate()
        {
            v[k] += x;
        }
    }
    v
}

#[test]
fn the_parts_sum_to_the_total_on_dense_scenes_of_every_model_and_flow() {
    for model in Model::ALL {
        for flow in [Flow::Shear, Flow::Extension] {
            let mut scene = Scene::new(model, flow, 0.72, 1, 4, 100, 0.6);
            // from strain 0, so that the angle bins' window (whole strains) is the run's
            scene.average_from = Some(0.0);
            if model == Model::Coulomb {
                scene.mu = Some(0.5);
            }
            let r = run(&scene, &RunOptions::default()).expect("run");
            let total = [r.eta, r.lambda, r.lambda_over_eta, r.sxx, r.sxy, r.syy];
            for (got, want) in summed(&r).iter().zip(total) {
                assert!(
                    (got - want).abs() <= 1e-12 * (1.0 + want.abs()),
                    "{model} {flow}: {got} against {want}"
                );
            }
            let s = r.stress_by_source.expect("parts");
            assert!(s.contact_normal.eta > 0.0, "{model} {flow}: {s:?}");
            match (s.contact_tangential_engaged, s.contact_tangential_free) {
                (Some(a), Some(b)) => {
                    assert!(model.ratchet());
                    let t = s.contact_tangential;
                    assert!((a.eta + b.eta - t.eta).abs() <= 1e-12 * (1.0 + t.eta.abs()));
                    assert!(
                        (a.lambda + b.lambda - t.lambda).abs() <= 1e-12 * (1.0 + t.lambda.abs())
                    );
                }
                (None, None) => assert!(!model.ratchet(), "{model}"),
                _ => panic!("{model}: engaged without free or the reverse"),
            }
            // the angle bins hold every contact of the window's samples
            let g = r.contacts_by_angle.as_ref().expect("contacts by angle");
            let width = std::f64::consts::PI / crate::ANGLE_BINS as f64;
            let half_z: f64 = g.density.iter().sum::<f64>() * width;
            assert!(
                g.normal_force.iter().all(|f| *f <= 0.0),
                "{model} {flow}: repulsive"
            );
            assert_eq!(g.samples, r.samples, "{model} {flow}");
            assert!(
                (half_z - 0.5 * r.z).abs() <= 1e-12 * r.z,
                "{model} {flow}: {half_z} {}",
                r.z
            );
            if model == Model::Smooth {
                assert_eq!(s.contact_tangential.eta, 0.0);
                assert_eq!(r.contact_antisymmetric.expect("antisymmetric").mean, 0.0);
            }
        }
    }
}

/// Whether `a` is −`b` bit for bit (a zero of either sign matching a zero).
fn negated(a: f64, b: f64) -> bool {
    a.to_bits() == (-b).to_bits() || (a == 0.0 && b == 0.0)
}

#[test]
fn mirrored_runs_give_the_mirrored_sources_spins_and_antisymmetric_stress_bit_for_bit() {
    for (model, flow) in [
        (Model::RatchetCw, Flow::Shear),
        (Model::RatchetCcw, Flow::Extension),
        (Model::Gear, Flow::Shear),
    ] {
        let mut scene = Scene::new(model, flow, 0.7, 1, 11, 120, 0.6);
        scene.average_from = Some(0.1);
        let mut mirrored = scene.clone();
        mirrored.model = model.mirror();
        mirrored.init_mirror = true;
        if flow == Flow::Shear {
            mirrored.rate = -1;
        }
        let a = run(&scene, &RunOptions::default()).expect("run");
        let b = run(&mirrored, &RunOptions::default()).expect("mirror");
        let (sa, sb) = (a.stress_by_source.unwrap(), b.stress_by_source.unwrap());
        for ((name, p), (_, q)) in sa.parts().into_iter().zip(sb.parts()) {
            let what = format!("{model} {flow} {name}");
            // σ_xx, σ_yy and η keep their bits; σ_xy, λ and λ/η change sign
            assert_eq!(p.sxx.to_bits(), q.sxx.to_bits(), "{what}");
            assert_eq!(p.syy.to_bits(), q.syy.to_bits(), "{what}");
            assert_eq!(p.eta.to_bits(), q.eta.to_bits(), "{what}");
            assert!(negated(p.sxy, q.sxy), "{what}: {} {}", p.sxy, q.sxy);
            assert!(negated(p.lambda, q.lambda), "{what}");
            assert!(negated(p.lambda_over_eta, q.lambda_over_eta), "{what}");
            assert_eq!(p.lambda_se.to_bits(), q.lambda_se.to_bits(), "{what}");
        }
        // pseudo-scalars: the spin and the antisymmetric stress change sign
        let (wa, wb) = (a.mean_spin.unwrap(), b.mean_spin.unwrap());
        assert!(negated(wa.small, wb.small), "{model} {flow}");
        assert!(negated(wa.large, wb.large), "{model} {flow}");
        assert_eq!(
            wa.small_se.to_bits(),
            wb.small_se.to_bits(),
            "{model} {flow}"
        );
        let (ta, tb) = (
            a.contact_antisymmetric.unwrap(),
            b.contact_antisymmetric.unwrap(),
        );
        assert!(negated(ta.mean, tb.mean), "{model} {flow}");
        // contacts by angle: bin k onto bin 35 − k, tangential forces change sign
        let (ga, gb) = (a.contacts_by_angle.unwrap(), b.contacts_by_angle.unwrap());
        assert_eq!(ga.samples, gb.samples);
        for k in 0..crate::ANGLE_BINS {
            let m = crate::ANGLE_BINS - 1 - k;
            assert_eq!(
                ga.density[k].to_bits(),
                gb.density[m].to_bits(),
                "{model} {flow} bin {k}"
            );
            let (ea, eb) = (ga.engaged_fraction[k], gb.engaged_fraction[m]);
            assert_eq!(ea.to_bits(), eb.to_bits(), "{model} {flow} bin {k}");
            let (na, nb) = (ga.normal_force[k], gb.normal_force[m]);
            assert_eq!(na.to_bits(), nb.to_bits(), "{model} {flow} bin {k}");
            let (fa, fb) = (ga.tangential_force[k], gb.tangential_force[m]);
            assert!(negated(fa, fb), "{model} {flow} bin {k}");
        }
        assert!(
            wa.small != 0.0 && ta.mean != 0.0,
            "{model} {flow}: {wa:?} {ta:?}"
        );
    }
}
