//! The trend checks against hand-made aggregate tables: a table built to follow every
//! statement of the paper passes all eight; single changes make one trend fail, and
//! missing points (or single seeds) make it inconclusive.

use oddflow_runner::{Flow, Model};

use super::checks::Val;
use super::margin::{Outcome, Test};
use super::{Status, TrendInput, TrendResult, evaluate};
use crate::data::{AggregateRow, Aggregates, Quantity};

const GRID: [f64; 10] = [0.3, 0.35, 0.4, 0.45, 0.5, 0.55, 0.6, 0.65, 0.7, 0.75];

/// Values of the paper-like table at +rate: (smooth, gear, ratchet I, ratchet II).
fn shear_values(q: Quantity, phi: f64) -> Option<[f64; 4]> {
    let eta_s = 1.0 / (0.84 - phi);
    let eta_g = 2.0 / (0.78 - phi);
    Some(match q {
        Quantity::Z if phi <= 0.5 => {
            let s = 0.3 + 2.0 * (phi - 0.3);
            [s, s + 0.2, s + 0.01, s + 0.19]
        }
        Quantity::Z => {
            let s = 1.5 + 5.0 * (phi - 0.6).max(-0.05);
            [s, s + 1.0, s + 0.52, s + 0.48]
        }
        Quantity::Eta if phi < 0.6 => [eta_s, eta_g, eta_s * 1.01, eta_g * 0.99],
        Quantity::Eta => {
            let mid = 0.5 * (eta_s + eta_g);
            [eta_s, eta_g, mid * 1.01, mid * 0.99]
        }
        Quantity::LambdaOverEta | Quantity::Theta => {
            let gear = if phi < 0.68 {
                0.001
            } else if phi < 0.72 {
                0.01
            } else {
                0.05
            };
            let even = -0.05 - 0.1 * phi;
            let odd = 0.4 * (0.698 - phi);
            let r = [-0.1 - 0.2 * phi, gear, even + odd, even - odd];
            if q == Quantity::Theta {
                r.map(|x| 0.5 * x.atan())
            } else {
                r
            }
        }
        Quantity::Psi1Half => {
            let s = -0.5 - 2.0 * (phi - 0.3);
            let even = if phi <= 0.6 { 1.02 * s } else { 0.6 * s };
            [s, -0.01, even + 0.05, even - 0.05]
        }
        _ => return None,
    })
}

fn extension_values(q: Quantity, phi: f64) -> Option<[f64; 4]> {
    Some(match q {
        Quantity::Z => {
            let s = 0.5 + 4.0 * (phi - 0.3);
            [s, s + 0.5, s + 0.26, s + 0.24]
        }
        Quantity::Eta => {
            let (s, g) = (1.0 / (0.84 - phi), 2.0 / (0.78 - phi));
            let mid = 0.5 * (s + g);
            [s, g, mid * 1.005, mid * 0.995]
        }
        Quantity::Theta => {
            let odd = 0.01 + 0.2 * (phi - 0.3);
            [1e-4, -1e-4, 5e-5 + odd, 5e-5 - odd]
        }
        Quantity::LambdaHalf => {
            let odd = 0.02 + 0.5 * (phi - 0.3);
            [0.0, 0.0, 5e-4 + odd, 5e-4 - odd]
        }
        _ => return None,
    })
}

/// The paper-like table: five seeds' worth of standard error, 0.2 % of the value + 1e-4.
fn paper_like() -> Vec<AggregateRow> {
    let mut rows = Vec::new();
    for (flow, values) in [
        (
            Flow::Shear,
            shear_values as fn(Quantity, f64) -> Option<[f64; 4]>,
        ),
        (Flow::Extension, extension_values),
    ] {
        for phi in GRID {
            for q in Quantity::ALL {
                let Some(v) = values(q, phi) else { continue };
                for (model, mean) in Model::ALL.into_iter().zip(v) {
                    let se = Some(0.002 * mean.abs() + 1e-4);
                    rows.push(AggregateRow {
                        model,
                        flow,
                        phi,
                        sign: 1,
                        quantity: q,
                        n: 5,
                        n_derived: 0,
                        mean,
                        se,
                    });
                }
            }
        }
    }
    rows
}

fn edit(
    rows: &mut [AggregateRow],
    flow: Flow,
    model: Model,
    phi: f64,
    q: Quantity,
    f: impl Fn(&mut AggregateRow),
) {
    let row = rows
        .iter_mut()
        .find(|r| r.flow == flow && r.model == model && r.phi == phi && r.quantity == q)
        .expect("row exists in the paper-like table");
    f(row);
}

fn run(rows: Vec<AggregateRow>) -> Vec<TrendResult> {
    let agg = Aggregates::new(rows);
    evaluate(&TrendInput::from_aggregates(&agg))
}

fn statuses(results: &[TrendResult]) -> Vec<Status> {
    results.iter().map(|r| r.status).collect()
}

fn explain(r: &TrendResult) -> String {
    let fails: Vec<&String> = r
        .lines
        .iter()
        .filter(|l| l.starts_with("CONTRADICTED") || l.starts_with("unresolved"))
        .collect();
    format!(
        "trend {}: {:?}, fails {fails:#?}, missing {:#?}",
        r.number, r.status, r.missing
    )
}

#[test]
fn paper_like_tables_pass_every_trend() {
    let results = run(paper_like());
    assert_eq!(results.len(), 8);
    for (k, r) in results.iter().enumerate() {
        assert_eq!(r.number as usize, k + 1);
        assert_eq!(r.status, Status::Pass, "{}", explain(r));
        assert!(
            r.lines.len() >= 5,
            "trend {} decided on {} comparisons",
            r.number,
            r.lines.len()
        );
    }
}

#[test]
fn ratchet_i_like_gear_in_dilute_shear_fails_trend_1() {
    let mut rows = paper_like();
    edit(
        &mut rows,
        Flow::Shear,
        Model::RatchetCw,
        0.4,
        Quantity::Z,
        |r| r.mean += 0.15,
    );
    let results = run(rows);
    assert_eq!(results[0].status, Status::Fail);
    assert!(
        results[0]
            .lines
            .iter()
            .any(|l| l.starts_with("CONTRADICTED φ=0.4: Z(ratchet I) − Z(smooth)")),
        "{}",
        explain(&results[0])
    );
    assert!(statuses(&results)[1..].iter().all(|s| *s == Status::Pass));
}

#[test]
fn gear_without_a_sharp_rise_fails_trend_2() {
    let mut rows = paper_like();
    let at_070 = shear_values(Quantity::Eta, 0.7).unwrap()[1];
    edit(
        &mut rows,
        Flow::Shear,
        Model::Gear,
        0.75,
        Quantity::Eta,
        |r| r.mean = at_070 * 1.05,
    );
    let r = &run(rows)[1];
    assert_eq!(r.status, Status::Fail);
    assert!(
        r.lines
            .iter()
            .any(|l| l.starts_with("CONTRADICTED gear slope φ=0.7→0.75")),
        "{}",
        explain(r)
    );
}

#[test]
fn odd_part_of_wrong_sign_fails_trend_4() {
    let mut rows = paper_like();
    // Swap the two ratchets at φ = 0.5: the chirality-odd part of λ/η changes sign.
    let [_, _, i, ii] = shear_values(Quantity::LambdaOverEta, 0.5).unwrap();
    edit(
        &mut rows,
        Flow::Shear,
        Model::RatchetCw,
        0.5,
        Quantity::LambdaOverEta,
        |r| r.mean = ii,
    );
    edit(
        &mut rows,
        Flow::Shear,
        Model::RatchetCcw,
        0.5,
        Quantity::LambdaOverEta,
        |r| r.mean = i,
    );
    let r = &run(rows)[3];
    assert_eq!(r.status, Status::Fail);
    assert!(
        r.lines
            .iter()
            .any(|l| l.starts_with("CONTRADICTED φ=0.5: odd(λ/η)")),
        "{}",
        explain(r)
    );
}

#[test]
fn large_errors_make_a_trend_undecided_not_pass() {
    let mut rows = paper_like();
    edit(
        &mut rows,
        Flow::Shear,
        Model::Smooth,
        0.3,
        Quantity::LambdaOverEta,
        |r| r.se = Some(1.0),
    );
    assert_eq!(
        run(rows)[2].status,
        Status::Undecided,
        "λ/η(smooth) = −0.16 ± 1 is neither shown negative nor shown positive"
    );
}

#[test]
fn missing_point_makes_only_its_trend_inconclusive() {
    let mut rows = paper_like();
    rows.retain(|r| {
        !(r.flow == Flow::Extension
            && r.model == Model::RatchetCcw
            && r.phi == 0.5
            && r.quantity == Quantity::Theta)
    });
    let results = run(rows);
    assert_eq!(
        results[6].status,
        Status::Inconclusive,
        "{}",
        explain(&results[6])
    );
    assert_eq!(
        results[6].missing,
        ["ratchet II extension φ = 0.5 theta (+rate): no result"]
    );
    assert_eq!(results[6].status.to_string(), "INCONCLUSIVE (missing data)");
    for r in results.iter().filter(|r| r.number != 7) {
        assert_eq!(r.status, Status::Pass, "{}", explain(r));
    }
}

#[test]
fn single_seed_counts_as_missing_data() {
    let mut rows = paper_like();
    edit(
        &mut rows,
        Flow::Shear,
        Model::Gear,
        0.75,
        Quantity::Eta,
        |r| {
            r.n = 1;
            r.se = None;
        },
    );
    let r = &run(rows)[1];
    assert_eq!(r.status, Status::Inconclusive);
    assert!(
        r.missing
            .iter()
            .any(|m| m.contains("gear shear φ = 0.75 eta") && m.contains("one seed")),
        "{:?}",
        r.missing
    );
}

#[test]
fn failure_takes_precedence_over_missing_data() {
    let mut rows = paper_like();
    rows.retain(|r| {
        !(r.flow == Flow::Shear
            && r.model == Model::Gear
            && r.phi == 0.3
            && r.quantity == Quantity::Z)
    });
    edit(
        &mut rows,
        Flow::Shear,
        Model::Smooth,
        0.7,
        Quantity::Z,
        |r| r.mean = 0.9,
    );
    let r = &run(rows)[0];
    assert_eq!(r.status, Status::Fail, "{}", explain(r));
    assert!(!r.missing.is_empty());
}

#[test]
fn grid_points_without_results_are_missing() {
    let agg = Aggregates::new(paper_like());
    let mut phi = GRID.to_vec();
    phi.push(0.8);
    let results = evaluate(&TrendInput::with_grid(&agg, &[Flow::Shear], &phi));
    assert_eq!(
        results[0].status,
        Status::Inconclusive,
        "{}",
        explain(&results[0])
    );
    assert!(results[0].missing.iter().any(|m| m.contains("φ = 0.8")));
    for r in &results[5..] {
        assert_eq!(r.status, Status::Inconclusive, "no extension in the grid");
        assert!(
            r.missing.iter().any(|m| m.starts_with("no grid point")),
            "{:?}",
            r.missing
        );
    }
}

#[test]
fn extension_sign_convention_is_reported_not_checked() {
    let mut rows = paper_like();
    for r in rows.iter_mut().filter(|r| {
        r.flow == Flow::Extension && matches!(r.quantity, Quantity::Theta | Quantity::LambdaHalf)
    }) {
        r.model = r.model.mirror();
    }
    let results = run(rows);
    for r in &results[6..] {
        assert_eq!(r.status, Status::Pass, "{}", explain(r));
        assert!(r.note.as_deref().unwrap().contains("is -"), "{:?}", r.note);
    }
    assert!(
        run(paper_like())[6]
            .note
            .as_deref()
            .unwrap()
            .contains("ratchet I rises")
    );
}

#[test]
fn identical_values_differ_by_exactly_zero() {
    let a = Val::new(1.25, 0.1);
    assert_eq!(a.sub(a), Val::exact_zero());
    let b = Val::new(1.25, 0.1000001);
    let d = b.sub(a);
    assert_eq!(d.mean, 0.0);
    assert!((d.se - 0.1f64.hypot(0.1000001)).abs() < 1e-15);
}

/// Ratchet II in extension as the bitwise mirror image of ratchet I (its jobs derived by
/// reflection): the ratchets' Z and η equal, θ and λ opposite, bit for bit.
fn mirrored_extension() -> Vec<AggregateRow> {
    let mut rows = paper_like();
    let first: Vec<AggregateRow> = rows
        .iter()
        .filter(|r| r.flow == Flow::Extension && r.model == Model::RatchetCw)
        .cloned()
        .collect();
    for i in first {
        edit(
            &mut rows,
            Flow::Extension,
            Model::RatchetCcw,
            i.phi,
            i.quantity,
            |r| {
                r.mean = match i.quantity {
                    Quantity::Theta | Quantity::LambdaHalf => -i.mean,
                    _ => i.mean,
                };
                r.se = i.se;
            },
        );
    }
    rows
}

#[test]
fn comparisons_fixed_by_a_mirror_derivation_are_identities_and_do_not_count() {
    let results = run(mirrored_extension());
    // trend 6: the ratchets alike is an identity; between smooth and gear is evidence
    let t6 = &results[5];
    let alike: Vec<_> = t6
        .comparisons
        .iter()
        .filter(|c| c.label.contains("(I) −"))
        .collect();
    assert!(!alike.is_empty());
    assert!(alike.iter().all(|c| c.outcome() == Outcome::BySymmetry));
    assert!(
        t6.comparisons
            .iter()
            .filter(|c| c.label.contains("between"))
            .all(|c| c.outcome() == Outcome::Holds)
    );
    assert_eq!(t6.status, Status::Pass, "{}", explain(t6));
    assert!(t6.lines.iter().any(|l| l.starts_with("by symmetry")));
    // trend 7: θ_I = −θ_II is an identity; the rest is evidence
    let t7 = &results[6];
    assert!(
        t7.comparisons
            .iter()
            .filter(|c| c.test == Test::Agree)
            .all(|c| c.identity)
    );
    assert_eq!(t7.status, Status::Pass, "{}", explain(t7));
    // trend 8: the even part is exactly zero: every "≈ 0" comparison is an identity
    let t8 = &results[7];
    let small: Vec<_> = t8
        .comparisons
        .iter()
        .filter(|c| c.test == Test::Small)
        .collect();
    assert!(!small.is_empty() && small.iter().all(|c| c.identity));
    assert!(
        t8.comparisons.iter().any(|c| !c.identity),
        "the growth is measured"
    );
    // the odd part of a mirrored pair is ratchet I itself, with its own error
    let agg = Aggregates::new(mirrored_extension());
    let mut l = super::checks::Ledger::new(&agg);
    let (even, odd) = l
        .chirality(Flow::Extension, 0.5, Quantity::LambdaHalf)
        .unwrap();
    let i = agg
        .get(
            Flow::Extension,
            Model::RatchetCw,
            0.5,
            1,
            Quantity::LambdaHalf,
        )
        .unwrap();
    assert!(even.exact && even.mean == 0.0 && even.se == 0.0);
    assert_eq!(
        (odd.mean, odd.se, odd.exact),
        (i.mean, i.se.unwrap(), false)
    );
}

#[test]
fn a_statement_made_only_of_identities_holds_by_symmetry() {
    let agg = Aggregates::new(Vec::new());
    let mut l = super::checks::Ledger::new(&agg);
    let a = Val::over_seeds(1.0, 0.1, 5);
    for k in 0..4 {
        l.agree(&format!("φ=0.{k}"), ("a", a), ("b", a));
    }
    super::decide(&mut l.comparisons);
    assert_eq!(super::status_of(&l.comparisons, false), Status::BySymmetry);
    l.greater("φ=0.9", ("c", Val::over_seeds(2.0, 0.1, 5)), ("a", a));
    super::decide(&mut l.comparisons);
    assert_eq!(super::status_of(&l.comparisons, false), Status::Pass);
}

#[test]
fn a_comparison_reports_its_effect_with_a_student_t_interval() {
    let agg = Aggregates::new(Vec::new());
    let mut l = super::checks::Ledger::new(&agg);
    // five seeds each, equal errors: ν = 8, t₀.₉₇₅ = 2.306
    l.greater(
        "φ=0.5",
        ("a", Val::over_seeds(1.0, 0.1, 5)),
        ("b", Val::over_seeds(0.5, 0.1, 5)),
    );
    let c = &l.comparisons[0];
    assert!((c.dof - 8.0).abs() < 1e-12);
    assert!((c.effect().unwrap() - 0.5).abs() < 1e-12);
    let (lo, hi) = c.effect_interval().unwrap();
    let half = 2.306_004 * 0.1f64.hypot(0.1);
    assert!((lo - (0.5 - half)).abs() < 1e-5, "{lo}");
    assert!((hi - (0.5 + half)).abs() < 1e-5, "{hi}");
    // x < bound: the effect is bound − x
    l.below("φ=0.6", "x", Val::over_seeds(-0.04, 0.01, 5), 0.0);
    assert!((l.comparisons[1].effect().unwrap() - 0.04).abs() < 1e-12);
}
