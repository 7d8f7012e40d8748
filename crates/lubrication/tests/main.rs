//! Properties of the pair resistance that hold for every gap, size ratio and orientation
//! (docs/physics.md §7): symmetry and positive semi-definiteness, no force under rigid
//! translation, a vanishing residual under rigid rotation, the sign of the squeeze
//! stresslet and its agreement with the force dipole at contact.

use oddflow_geometry::{Sym2, Vec2, Vec2Ext};
use oddflow_lubrication::{PairVelocity, coefficients, pair_resistance};
use proptest::prelude::*;

/// Eigenvalues of a symmetric matrix by cyclic Jacobi rotations (independent of the code
/// under test).
fn eigenvalues(mut a: [[f64; 6]; 6]) -> [f64; 6] {
    for _sweep in 0..100 {
        let off: f64 = (0..6)
            .flat_map(|p| (0..6).filter(move |&q| q != p).map(move |q| (p, q)))
            .map(|(p, q)| a[p][q] * a[p][q])
            .sum();
        if off < 1e-30 {
            break;
        }
        for p in 0..6 {
            for q in p + 1..6 {
                if a[p][q].abs() < 1e-300 {
                    continue;
                }
                let theta = 0.5 * (a[q][q] - a[p][p]) / a[p][q];
                let t = theta.signum() / (theta.abs() + (theta * theta + 1.0).sqrt());
                let t = if theta == 0.0 { 1.0 } else { t };
                let c = 1.0 / (t * t + 1.0).sqrt();
                let s = t * c;
                for k in 0..6 {
                    let (akp, akq) = (a[k][p], a[k][q]);
                    a[k][p] = c * akp - s * akq;
                    a[k][q] = s * akp + c * akq;
                }
                for k in 0..6 {
                    let (apk, aqk) = (a[p][k], a[q][k]);
                    a[p][k] = c * apk - s * aqk;
                    a[q][k] = s * apk + c * aqk;
                }
            }
        }
    }
    std::array::from_fn(|k| a[k][k])
}

fn rigid_rotation(a_i: f64, a_j: f64, n: Vec2, gap: f64, omega: f64) -> PairVelocity {
    // rotate about the centre of i: U_j = ω e_z × r
    let r = n * (a_i + a_j + gap);
    PairVelocity {
        u_i: Vec2::zeros(),
        w_i: omega,
        u_j: r.rot90() * omega,
        w_j: omega,
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(512))]

    #[test]
    fn pair_matrix_is_symmetric_positive_semidefinite(
        hhat in 1e-6..0.5f64, delta in 1e-5..1e-2f64, beta in prop::sample::select(vec![1.0, 1.4, 1.0 / 1.4]),
        ratio in 0.3..3.0f64, angle in 0.0..std::f64::consts::TAU, a_i in 0.5..2.0f64,
    ) {
        for b in [beta, ratio] {
            let (c, l) = coefficients(hhat, delta);
            let res = pair_resistance(a_i, a_i * b, c, l);
            let n = Vec2::new(angle.cos(), angle.sin());
            let m = res.matrix(n);
            let scale = m.iter().flatten().fold(0.0f64, |s, v| s.max(v.abs()));
            for r in 0..6 {
                for s in 0..6 {
                    prop_assert!((m[r][s] - m[s][r]).abs() <= 1e-14 * scale);
                }
            }
            let ev = eigenvalues(m);
            for e in ev {
                prop_assert!(e >= -1e-10 * scale, "eigenvalue {e} (scale {scale}) at ĥ={hhat}, β={b}");
            }
        }
    }

    #[test]
    fn rigid_translation_gives_no_force(
        hhat in 1e-5..0.5f64, b in 0.3..3.0f64, angle in 0.0..std::f64::consts::TAU, vx in -1.0..1.0f64, vy in -1.0..1.0f64,
    ) {
        let (c, l) = coefficients(hhat, 1e-3);
        let res = pair_resistance(1.0, b, c, l);
        let n = Vec2::new(angle.cos(), angle.sin());
        let u = Vec2::new(vx, vy);
        let f = res.apply(n, &PairVelocity { u_i: u, w_i: 0.0, u_j: u, w_j: 0.0 });
        let scale = res.xa[0].abs().max(1.0);
        for v in f {
            prop_assert!(v.abs() <= 1e-12 * scale, "{f:?}");
        }
    }

    #[test]
    fn antisymmetric_force_balance(
        hhat in 1e-5..0.5f64, b in 0.3..3.0f64, angle in 0.0..std::f64::consts::TAU,
        v in prop::array::uniform6(-1.0..1.0f64),
    ) {
        // lubrication conserves momentum: F_i = −F_j for any motion
        let (c, l) = coefficients(hhat, 1e-3);
        let res = pair_resistance(1.0, b, c, l);
        let n = Vec2::new(angle.cos(), angle.sin());
        let vel = PairVelocity { u_i: Vec2::new(v[0], v[1]), w_i: v[2], u_j: Vec2::new(v[3], v[4]), w_j: v[5] };
        let f = res.apply(n, &vel);
        let scale = res.xa[0].abs().max(1.0);
        prop_assert!((f[0] + f[3]).abs() <= 1e-11 * scale && (f[1] + f[4]).abs() <= 1e-11 * scale);
    }
}

#[test]
fn rigid_rotation_residual_vanishes_with_the_gap() {
    // A pair turning as a rigid body has a surface slip ω·h at the gap, and the leading
    // singular terms respond to that slip only. So the residual, relative to the force of
    // a pure sliding motion at the same speeds, is proportional to ĥ (ĥ/2 for equal
    // spheres), and with the δ regularisation the residual itself vanishes linearly with
    // the gap: exactly linear, not faster, which this test pins (docs/physics.md §3.1).
    for b in [1.0, 1.4, 1.0 / 1.4] {
        let mut ratios = Vec::new();
        let mut absolute = Vec::new();
        for hhat in [1e-1, 1e-2, 1e-3, 1e-4, 1e-5] {
            let (a_i, a_j) = (1.0, b);
            let gap = 0.5 * hhat * (a_i + a_j);
            let n = Vec2::new(0.6, 0.8);
            let (c, l) = coefficients(hhat, 0.0);
            let res = pair_resistance(a_i, a_j, c, l);
            let f = res.apply(n, &rigid_rotation(a_i, a_j, n, gap, 1.0));
            let residual = f.iter().map(|v| v * v).sum::<f64>().sqrt();
            let sliding = res.apply(
                n,
                &PairVelocity {
                    u_i: Vec2::zeros(),
                    w_i: 0.0,
                    u_j: n.rot90() * (a_i + a_j),
                    w_j: 0.0,
                },
            );
            let scale = sliding.iter().map(|v| v * v).sum::<f64>().sqrt();
            ratios.push(residual / scale / hhat);
            let (c, l) = coefficients(hhat, 1e-3);
            let reg =
                pair_resistance(a_i, a_j, c, l).apply(n, &rigid_rotation(a_i, a_j, n, gap, 1.0));
            absolute.push(reg.iter().map(|v| v * v).sum::<f64>().sqrt());
        }
        for r in &ratios {
            assert!(
                (r / ratios[0] - 1.0).abs() < 0.05,
                "β={b}: residual/(scale ĥ) not constant: {ratios:?}"
            );
        }
        if b == 1.0 {
            assert!((ratios[0] - 0.5).abs() < 1e-6, "equal spheres: {ratios:?}");
        }
        for w in absolute.windows(2) {
            assert!(
                w[1] < 0.2 * w[0],
                "β={b}: regularised residual not vanishing: {absolute:?}"
            );
        }
    }
}

#[test]
fn approaching_pair_gives_positive_pressure_and_matches_dipole() {
    // Squeeze stresslet: trace negative (positive particle pressure) for an approaching
    // pair, and its deviatoric part equals that of the force dipole r ⊗ F_i at contact.
    for b in [1.0, 1.4, 1.0 / 1.4] {
        for hhat in [1e-2, 1e-3, 1e-4] {
            let (a_i, a_j) = (1.0, b);
            let (c, l) = coefficients(hhat, 0.0);
            let res = pair_resistance(a_i, a_j, c, l);
            let n = Vec2::new(0.8, -0.6);
            let r = n * (a_i + a_j) * (1.0 + 0.5 * hhat);
            let v = PairVelocity {
                u_i: n * 0.5,
                w_i: 0.0,
                u_j: n * -0.5,
                w_j: 0.0,
            };
            let s = res.stresslet(n, &v, Sym2::ZERO);
            assert!(s.trace() < 0.0);
            let f = res.apply(n, &v);
            let dipole = r.sym_outer(Vec2::new(f[0], f[1]));
            let dev = |t: Sym2| Sym2::new(0.5 * (t.xx - t.yy), t.xy, -0.5 * (t.xx - t.yy));
            let (ds, dd) = (dev(s), dev(dipole));
            let err = ((ds.xx - dd.xx).powi(2) + (ds.xy - dd.xy).powi(2)).sqrt();
            let size = (dd.xx.powi(2) + dd.xy.powi(2)).sqrt();
            assert!(
                err <= 2.0 * hhat * size,
                "β={b} ĥ={hhat}: stresslet {ds:?} vs dipole {dd:?}"
            );
        }
    }
}

#[test]
fn strain_drives_the_same_squeeze_as_the_affine_motion() {
    // G̃:E for a pair held at the background velocity equals, to leading order, the squeeze
    // force of the affine relative motion r·(n·E·n) (an independent check of X^G and X^A).
    for b in [1.0, 1.4, 1.0 / 1.4] {
        let hhat = 1e-4;
        let (a_i, a_j) = (1.0, b);
        let (c, l) = coefficients(hhat, 0.0);
        let res = pair_resistance(a_i, a_j, c, l);
        let n = Vec2::new(0.6, 0.8);
        let e = Sym2::new(0.0, 0.5, 0.0);
        let sr = res.strain_response(n, e);
        let r = (a_i + a_j) * (1.0 + 0.5 * hhat);
        let affine = PairVelocity {
            u_i: Vec2::zeros(),
            w_i: 0.0,
            u_j: n * (r * n.dot(&(e.apply(n)))),
            w_j: 0.0,
        };
        let f = res.apply(n, &affine);
        let fa = Vec2::new(f[0], f[1]).dot(&n);
        let fs = sr.force_i.dot(&n);
        assert!((fa - fs).abs() <= 1e-3 * fa.abs(), "β={b}: {fs} vs {fa}");
    }
}
