//! The decision rule on synthetic data (docs/physics.md §7): statements of 60 comparisons
//! between five-seed means drawn from normal seeds, decided through the same ledger,
//! Student-t margins and Holm–Bonferroni as the campaigns.

use super::checks::{Ledger, Val};
use super::{Status, decide, status_of};
use crate::data::Aggregates;

/// A small deterministic generator: SplitMix64 (Steele, Lea & Flood 2014) with
/// Box–Muller normals.
struct Normals(u64);

impl Normals {
    fn uniform(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        ((z >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    }

    fn normal(&mut self) -> f64 {
        let (u, v) = (self.uniform(), self.uniform());
        (-2.0 * u.ln()).sqrt() * (2.0 * std::f64::consts::PI * v).cos()
    }

    /// The mean of `n` seeds around `mu` (unit spread) with its standard error.
    fn mean_of_seeds(&mut self, mu: f64, n: usize) -> Val {
        let x: Vec<f64> = (0..n).map(|_| mu + self.normal()).collect();
        let mean = x.iter().sum::<f64>() / n as f64;
        let var = x.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1) as f64;
        Val::over_seeds(mean, (var / n as f64).sqrt(), n as i64)
    }
}

const SEEDS: usize = 5;
const COMPARISONS: usize = 60;
const DRAWS: usize = 4000;

/// The true standard error of a difference of two five-seed means of unit spread.
fn sigma_of_difference() -> f64 {
    (2.0 / SEEDS as f64).sqrt()
}

/// What fraction of `DRAWS` statements end in each status. `shift[k]` is comparison k's
/// true difference a − b in units of [`sigma_of_difference`]; `equal` picks "a = b within
/// errors" comparisons, otherwise "a > b".
fn rates(shift: &[f64], equal: bool, seed: u64) -> (f64, f64) {
    let mut g = Normals(seed);
    let agg = Aggregates::new(Vec::new());
    let (mut pass, mut fail) = (0usize, 0usize);
    for _ in 0..DRAWS {
        let mut l = Ledger::new(&agg);
        for (k, &d) in shift.iter().enumerate() {
            let a = g.mean_of_seeds(d * sigma_of_difference(), SEEDS);
            let b = g.mean_of_seeds(0.0, SEEDS);
            let ctx = format!("φ={k}");
            if equal {
                l.agree(&ctx, ("a", a), ("b", b));
            } else {
                l.greater(&ctx, ("a", a), ("b", b));
            }
        }
        decide(&mut l.comparisons);
        match status_of(&l.comparisons, false) {
            Status::Pass => pass += 1,
            Status::Fail => fail += 1,
            _ => {}
        }
    }
    let out = (pass as f64 / DRAWS as f64, fail as f64 / DRAWS as f64);
    eprintln!(
        "shift {:+} equal {equal}: pass {:.4} fail {:.4}",
        shift[0], out.0, out.1
    );
    out
}

#[test]
fn a_true_statement_of_sixty_equalities_passes_in_ninety_five_per_cent_of_draws() {
    let (pass, fail) = rates(&[0.0; COMPARISONS], true, 1);
    assert!(pass >= 0.95, "passes in {pass}");
    assert!(
        (pass + fail - 1.0).abs() < 1e-12,
        "an equality is never unresolved"
    );
}

#[test]
fn a_true_statement_of_sixty_inequalities_shown_with_room_passes() {
    // every a − b is 8σ: each shown at 5 % with ample power
    let (pass, fail) = rates(&[8.0; COMPARISONS], false, 2);
    assert!(pass >= 0.95, "passes in {pass}");
    assert!(fail <= 0.05, "fails in {fail}");
}

#[test]
fn a_statement_on_its_boundaries_is_contradicted_in_at_most_five_per_cent_of_draws() {
    // a = b exactly: the worst case of a true "a > b" (the truth on every boundary)
    let (_, fail) = rates(&[0.0; COMPARISONS], false, 3);
    assert!(fail <= 0.05, "fails in {fail}");
}

#[test]
fn a_false_statement_with_a_three_sigma_effect_fails() {
    // every a − b is 3σ where the statement says a = b
    let (_, fail) = rates(&[3.0; COMPARISONS], true, 4);
    assert!(fail >= 0.95, "fails in {fail}");
    // every a − b is −3σ where the statement says a > b
    let (_, fail) = rates(&[-3.0; COMPARISONS], false, 5);
    assert!(fail >= 0.95, "fails in {fail}");
}
