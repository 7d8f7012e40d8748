//! How far each comparison of a trend is from its boundary, in standard errors, and what
//! a failed comparison says: that the opposite holds (contradicted), or that the data
//! cannot tell (unresolved).
//!
//! Every comparison gets a signed margin `sigmas`: the distance of the data from the
//! comparison's boundary in units of the error that decides it, positive on the side the
//! statement asks for. With the comparisons of [`super::val`]:
//! - `a > b`: (a − b)/σ(a − b); `x < bound`: (bound − x)/σ; `x > bound`: (x − bound)/σ;
//! - `x ≈ 0 compared with s`: (f|s| − |x|)/(σ_x + f σ_s), so that the check
//!   |x| + σ_x < f(|s| − σ_s) reads `sigmas > 1`, and |x| − σ_x > f(|s| + σ_s) (x shown to
//!   be larger than a fraction f of the scale) reads `sigmas < −1`;
//! - `x between a and b`: the smaller margin of its two sides;
//! - `x not outside [a, b]` and "no drop": the smaller of (x − lo)/σ and (hi − x)/σ;
//! - `a = b within k SE`: −|a − b|/σ(a − b).
//!
//! Comparisons that must be *shown* ([`Kind::Shown`]) pass at `sigmas > 1`; they are
//! contradicted at `sigmas < −1` and unresolved in between. Comparisons that allow the
//! statement within errors ([`Kind::Tolerance`]) pass at `sigmas ≥ −t`; a failure shows the
//! opposite beyond the tolerance and so is always a contradiction.

use super::val::{AGREE_SE, APPROX_FRACTION, Val};

/// How a comparison is decided.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Kind {
    /// The statement must be shown beyond one standard error (`sigmas > 1`).
    Shown,
    /// The statement holds unless the data contradict it by more than this many
    /// standard errors (`sigmas ≥ −t`).
    Tolerance(f64),
}

/// Which comparison of [`super::val`] was made.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Test {
    /// `x < bound`.
    Below,
    /// `x > bound`.
    Above,
    /// `a > b`.
    Greater,
    /// `x` strictly between `a` and `b`.
    Between,
    /// `x` not outside [a, b] by more than 1σ.
    NotOutside,
    /// `x ≈ 0 compared with s`.
    Small,
    /// `a = b` within [`AGREE_SE`] σ.
    Agree,
    /// `x` not positive beyond 1σ.
    NotPositive,
    /// `|x|` does not drop beyond 1σ between neighbouring φ.
    NoDrop,
}

impl Test {
    /// How it is decided.
    pub fn kind(self) -> Kind {
        match self {
            Test::Below | Test::Above | Test::Greater | Test::Between | Test::Small => Kind::Shown,
            Test::Agree => Kind::Tolerance(AGREE_SE),
            Test::NotOutside | Test::NotPositive | Test::NoDrop => Kind::Tolerance(1.0),
        }
    }
}

/// What one comparison says.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Outcome {
    /// It holds as the check asks.
    Holds,
    /// It fails, and the data are within one standard error of its boundary: more seeds
    /// or longer runs could turn it either way.
    Unresolved,
    /// It fails beyond the errors: the data show the opposite.
    Contradicted,
}

/// One comparison of a trend, with its numbers.
#[derive(Clone, Debug, PartialEq)]
pub struct Comparison {
    /// Where it is made ("φ=0.5", or a slope or series name).
    pub ctx: String,
    /// The grid point when there is one.
    pub phi: Option<f64>,
    /// What is compared, without numbers (e.g. "odd(λ/η) > 0"): the same at every φ.
    pub label: String,
    /// The quantity tested (a value or a difference) and its name.
    pub subject: (String, Val),
    /// The scale of an "≈ 0" comparison, or the other side of "a > b".
    pub reference: Option<(String, Val)>,
    /// Whether the check passed (the verdict of [`super::checks`], not recomputed).
    pub ok: bool,
    /// Signed margin in standard errors (see the module documentation).
    pub sigmas: f64,
    /// Which comparison it is.
    pub test: Test,
}

impl Comparison {
    /// Holds, unresolved or contradicted.
    pub fn outcome(&self) -> Outcome {
        if self.ok {
            Outcome::Holds
        } else if matches!(self.test.kind(), Kind::Tolerance(_)) || self.sigmas < -1.0 {
            Outcome::Contradicted
        } else {
            Outcome::Unresolved
        }
    }

    /// For an "≈ 0" comparison: |x|/|s|, the fraction of the scale the subject is.
    pub fn fraction_of_reference(&self) -> Option<f64> {
        if self.test != Test::Small {
            return None;
        }
        let (_, s) = self.reference.as_ref()?;
        (s.mean != 0.0).then(|| self.subject.1.mean.abs() / s.mean.abs())
    }
}

/// `num / den`, with an exact zero error read as infinitely many standard errors (the
/// sign of `num`), and 0 when both vanish.
pub fn ratio(num: f64, den: f64) -> f64 {
    if den > 0.0 {
        num / den
    } else if num > 0.0 {
        f64::INFINITY
    } else if num < 0.0 {
        f64::NEG_INFINITY
    } else {
        0.0
    }
}

/// Margin of `a > b`.
pub fn greater(a: Val, b: Val) -> f64 {
    let d = a.sub(b);
    ratio(d.mean, d.se)
}

/// Margin of `x < bound`.
pub fn below(x: Val, bound: f64) -> f64 {
    ratio(bound - x.mean, x.se)
}

/// Margin of `x > bound`.
pub fn above(x: Val, bound: f64) -> f64 {
    ratio(x.mean - bound, x.se)
}

/// Margin of `x` strictly between `a` and `b` (either order).
pub fn between(x: Val, a: Val, b: Val) -> f64 {
    let (lo, hi) = if a.mean <= b.mean { (a, b) } else { (b, a) };
    greater(x, lo).min(greater(hi, x))
}

/// Margin of `x` not outside [a, b] (either order); passes at ≥ −1.
pub fn not_outside(x: Val, a: Val, b: Val) -> f64 {
    between(x, a, b)
}

/// Margin of `x ≈ 0 compared with s`.
pub fn small(x: Val, s: Val) -> f64 {
    let f = APPROX_FRACTION;
    ratio(f * s.mean.abs() - x.mean.abs(), x.se + f * s.se)
}

/// Margin of `a = b` within [`AGREE_SE`] standard errors; passes at ≥ −AGREE_SE.
pub fn agree(a: Val, b: Val) -> f64 {
    let d = a.sub(b);
    -ratio(d.mean.abs(), d.se)
}

/// The grid point of a context "φ=0.5" (none for slopes and series).
pub fn ctx_phi(ctx: &str) -> Option<f64> {
    ctx.strip_prefix("φ=")?.parse().ok()
}

#[cfg(test)]
mod tests {
    use super::super::val as checks;
    use super::*;

    fn cmp(ok: bool, sigmas: f64, test: Test) -> Comparison {
        Comparison {
            ctx: "φ=0.5".into(),
            phi: Some(0.5),
            label: "x".into(),
            subject: ("x".into(), Val::new(0.0, 1.0)),
            reference: None,
            ok,
            sigmas,
            test,
        }
    }

    #[test]
    fn margins_by_hand() {
        // 1.0 ± 0.3 against 0.5 ± 0.4: difference 0.5 ± 0.5, one standard error
        let m = greater(Val::new(1.0, 0.3), Val::new(0.5, 0.4));
        assert!((m - 1.0).abs() < 1e-12, "{m}");
        // −0.04 ± 0.01 below 0: four standard errors on the statement's side
        assert!((below(Val::new(-0.04, 0.01), 0.0) - 4.0).abs() < 1e-12);
        // −0.04 ± 0.01 above 0: four standard errors against it
        assert!((above(Val::new(-0.04, 0.01), 0.0) + 4.0).abs() < 1e-12);
        // ≈: |x| = 0.043 ± 0.018 against s = 0.077 ± 0.015: (0.01925 − 0.043)/(0.018 + 0.00375)
        let m = small(Val::new(-0.043, 0.018), Val::new(0.077, 0.015));
        assert!((m - (0.01925 - 0.043) / 0.02175).abs() < 1e-12, "{m}");
        assert!(m < -1.0, "shown larger than a quarter of the scale: {m}");
        // between 0 ± 0.1 and 2 ± 0.1, x = 0.3 ± 0.1: the lower side, 0.3/(0.1·√2)
        let m = between(Val::new(0.3, 0.1), Val::new(2.0, 0.1), Val::new(0.0, 0.1));
        assert!((m - 0.3 / 0.1f64.hypot(0.1)).abs() < 1e-12, "{m}");
        // agree: difference 0.3 ± 0.1·√2 → −2.12 standard errors
        let m = agree(Val::new(1.0, 0.1), Val::new(1.3, 0.1));
        assert!((m + 0.3 / 0.1f64.hypot(0.1)).abs() < 1e-12, "{m}");
        // the same data give exactly zero difference and zero error
        assert_eq!(greater(Val::new(1.0, 0.1), Val::new(1.0, 0.1)), 0.0);
        assert_eq!(below(Val::new(0.5, 0.0), 1.0), f64::INFINITY);
    }

    #[test]
    fn margins_agree_with_the_checks() {
        let vals = [-0.3, -0.1, -0.02, 0.0, 0.02, 0.05, 0.1, 0.4];
        let ses = [0.0, 0.01, 0.03, 0.1];
        for &a in &vals {
            for &b in &vals {
                for &sa in &ses {
                    for &sb in &ses {
                        let (x, y) = (Val::new(a, sa), Val::new(b, sb));
                        let m = greater(x, y);
                        if (m - 1.0).abs() > 1e-9 {
                            assert_eq!(checks::greater(x, y), m > 1.0, "{x} > {y}: {m}");
                        }
                        let m = small(x, y);
                        if (m - 1.0).abs() > 1e-9 {
                            assert_eq!(
                                checks::small(x, y, APPROX_FRACTION),
                                m > 1.0,
                                "{x} ≈ 0 against {y}: {m}"
                            );
                        }
                        let m = agree(x, y);
                        if (m + AGREE_SE).abs() > 1e-9 {
                            assert_eq!(checks::agree(x, y, AGREE_SE), m >= -AGREE_SE);
                        }
                    }
                }
            }
        }
    }

    #[test]
    fn failures_are_unresolved_within_one_standard_error_and_contradicted_beyond() {
        assert_eq!(cmp(true, 3.0, Test::Greater).outcome(), Outcome::Holds);
        assert_eq!(cmp(false, 0.7, Test::Small).outcome(), Outcome::Unresolved);
        assert_eq!(
            cmp(false, -0.99, Test::Below).outcome(),
            Outcome::Unresolved
        );
        assert_eq!(
            cmp(false, -1.01, Test::Above).outcome(),
            Outcome::Contradicted
        );
        // a tolerance is only failed beyond itself
        assert_eq!(
            cmp(false, -2.5, Test::Agree).outcome(),
            Outcome::Contradicted
        );
        assert_eq!(cmp(true, -1.5, Test::Agree).outcome(), Outcome::Holds);
        assert_eq!(
            cmp(false, -1.2, Test::NoDrop).outcome(),
            Outcome::Contradicted
        );
    }

    #[test]
    fn contexts_name_their_grid_point() {
        assert_eq!(ctx_phi("φ=0.65"), Some(0.65));
        assert_eq!(ctx_phi("gear slope φ=0.7→0.75"), None);
    }
}
