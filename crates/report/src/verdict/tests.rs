//! The verdict classification on hand-made tables of trend 4 (the chirality parts of
//! λ/η in shear), whose margins are worked out by hand: each ratchet's λ/η has a standard
//! error of 0.01·√2, so that the odd and even parts ½(I ± II) have 0.01.

use oddflow_runner::{Flow, Model};

use super::page::unmet;
use super::why::group_sentences;
use super::{Judged, Verdict, classify};
use crate::data::{AggregateRow, Aggregates, Quantity};
use crate::trends::checks::Val;
use crate::trends::margin::{Comparison, Outcome, Test};
use crate::{TrendInput, evaluate};

const GRID: [f64; 4] = [0.6, 0.65, 0.7, 0.75];

/// Ratchet rows of λ/η in shear with the given even and odd parts at each φ of [`GRID`].
fn table(even: f64, odd: [f64; 4]) -> Aggregates {
    let se = 0.01 * std::f64::consts::SQRT_2;
    let row = |model, phi, mean| AggregateRow {
        model,
        flow: Flow::Shear,
        phi,
        sign: 1,
        quantity: Quantity::LambdaOverEta,
        n: 5,
        n_derived: 0,
        mean,
        se: Some(se),
    };
    Aggregates::new(GRID.iter().zip(odd).flat_map(|(&phi, o)| {
        [
            row(Model::RatchetCw, phi, even + o),
            row(Model::RatchetCcw, phi, even - o),
        ]
    }))
}

fn trend4(a: &Aggregates) -> crate::TrendResult {
    evaluate(&TrendInput::from_aggregates(a)).swap_remove(3)
}

fn margin_of(t: &crate::TrendResult, label: &str, phi: f64) -> f64 {
    t.comparisons
        .iter()
        .find(|c| c.label == label && c.phi == Some(phi))
        .unwrap_or_else(|| panic!("no {label} at {phi}"))
        .sigmas
}

#[test]
fn the_paper_s_pattern_passes_with_its_margins() {
    // odd: +0.05, +0.03, −0.001 (the crossing), −0.04; even −0.1 everywhere
    let t = trend4(&table(-0.1, [0.05, 0.03, -0.001, -0.04]));
    assert_eq!(classify(&t), Verdict::Pass);
    // odd − 0 at φ = 0.65: 0.03 / 0.01 = 3σ; even < 0: 0.1 / 0.01 = 10σ
    assert!((margin_of(&t, "odd(λ/η) > 0", 0.65) - 3.0).abs() < 1e-9);
    assert!((margin_of(&t, "even(λ/η) < 0", 0.6) - 10.0).abs() < 1e-9);
    // |odd| at 0.65 above |odd| at the crossing: 0.029 / (0.01·√2)
    let m = margin_of(&t, "|odd|(φ=0.65) > |odd|(φ=0.7)", 0.7);
    assert!(
        (m - 0.029 / (0.01 * std::f64::consts::SQRT_2)).abs() < 1e-9,
        "{m}"
    );
}

#[test]
fn a_failure_within_one_standard_error_is_not_decidable() {
    // odd at φ = 0.65 is +0.005: positive, but only half a standard error
    let t = trend4(&table(-0.1, [0.05, 0.005, -0.001, -0.04]));
    assert_eq!(classify(&t), Verdict::Undecided);
    let c = t
        .comparisons
        .iter()
        .find(|c| c.label == "odd(λ/η) > 0" && c.phi == Some(0.65))
        .unwrap();
    assert_eq!(c.outcome(), Outcome::Unresolved);
    assert!((c.sigmas - 0.5).abs() < 1e-9, "{}", c.sigmas);
    // and nothing is contradicted
    assert!(
        t.comparisons
            .iter()
            .all(|c| c.outcome() != Outcome::Contradicted)
    );
}

#[test]
fn a_failure_beyond_holm_s_threshold_fails() {
    // odd at φ = 0.65 is −0.06: six standard errors on the wrong side, p = 1.6e-4 on
    // t with 8 degrees of freedom, below 0.05 over the statement's comparisons
    let t = trend4(&table(-0.1, [0.05, -0.06, -0.001, -0.04]));
    assert_eq!(classify(&t), Verdict::Fail);
    assert!((margin_of(&t, "odd(λ/η) > 0", 0.65) + 6.0).abs() < 1e-9);
}

#[test]
fn three_standard_errors_against_one_of_many_comparisons_is_not_decidable() {
    // −0.03 is three standard errors on the wrong side: p = 0.0085 on t₈, more than
    // Holm's first threshold 0.05/m for this statement's m comparisons
    let t = trend4(&table(-0.1, [0.05, -0.03, -0.001, -0.04]));
    assert!(t.comparisons.len() > 6, "{}", t.comparisons.len());
    assert!((margin_of(&t, "odd(λ/η) > 0", 0.65) + 3.0).abs() < 1e-9);
    assert_eq!(classify(&t), Verdict::Undecided);
}

#[test]
fn missing_data_without_a_failure_is_not_decidable() {
    // no point at φ = 0.75: the φ > 0.7 side of the crossing is missing
    let mut a = table(-0.1, [0.05, 0.03, -0.001, -0.04]);
    a = Aggregates::new(a.rows().filter(|r| r.phi < 0.72).cloned());
    let t = trend4(&a);
    assert!(!t.missing.is_empty());
    assert_eq!(classify(&t), Verdict::Undecided);
}

#[test]
fn a_rule_is_judged_by_the_convention_that_reads_it_best() {
    // the paper's pattern with λ of the opposite sign: even +0.1, odd −0.05 … +0.04
    let a = table(0.1, [-0.05, -0.03, 0.001, 0.04]);
    let j = Judged::new(&a);
    assert_eq!(classify(j.trend(0, 4)), Verdict::Fail);
    assert_eq!(classify(j.trend(1, 4)), Verdict::Pass, "λ reversed");
    assert_eq!(classify(j.trend(2, 4)), Verdict::Fail, "ratchets swapped");
    assert_eq!(j.best(4), (Verdict::Pass, 1));
    // statement 4 is met by this rule, so it is not among the unmet ones
    let failing = Judged::new(&table(-0.1, [-0.05, -0.03, -0.001, -0.04]));
    assert!(!unmet(&failing, &[("r".into(), j)]).contains(&4));
    assert!(unmet(&failing, &[]).contains(&4));
}

#[test]
fn an_unresolved_comparison_says_what_more_data_could_do() {
    let c = |phi: f64, subject: Val, reference: Val, sigmas: f64| Comparison {
        ctx: format!("φ={phi}"),
        phi: Some(phi),
        label: "a ≈ 0 compared with b".into(),
        subject: ("a".into(), subject),
        reference: Some(("b".into(), reference)),
        sigmas,
        test: Test::Small,
        dof: f64::INFINITY,
        error: 1.0,
        identity: false,
        contradicted: false,
    };
    // φ = 0.3: the reference is 0.011 / 0.025 = 0.44σ from zero
    let weak = c(0.3, Val::new(0.002, 0.024), Val::new(-0.011, 0.025), 0.02);
    // φ = 0.5: margin +0.25σ, known errors: to be shown at 5 % (1.645σ) the errors must
    // shrink 6.6× (44× the seeds)
    let near = c(0.5, Val::new(0.01, 0.01), Val::new(0.2, 0.01), 0.25);
    // φ = 0.6: margin −3σ, p = 0.0013 against, below Holm's first threshold 0.05/3
    let far = c(0.6, Val::new(0.1, 0.01), Val::new(0.2, 0.01), -3.0);
    let mut cs = vec![weak, near, far];
    crate::trends::decide(&mut cs);
    let [weak, near, far] = [&cs[0], &cs[1], &cs[2]];
    let text = group_sentences("a ≈ 0 compared with b", &[weak, near, far]).join("\n");
    assert!(text.contains("contradicted at φ = 0.6"), "{text}");
    assert!(text.contains("3.0σ on the wrong side"), "{text}");
    assert!(text.contains("unresolved at φ = 0.3, 0.5"), "{text}");
    assert!(
        text.contains("At φ=0.3 b = -0.01100 ± 0.02500 is only 0.4σ from zero"),
        "{text}"
    );
    assert!(text.contains("cannot be decided there"), "{text}");
    assert!(
        text.contains(
            "At φ = 0.5, if the means held, the errors would have to shrink 6.6× (about 44×"
        ),
        "{text}"
    );
}
