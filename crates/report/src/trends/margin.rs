//! How far each comparison of a trend is from its boundary, in standard errors, and what
//! a failed comparison says: that the opposite holds (contradicted), or that the data
//! cannot tell (unresolved).
//!
//! Every comparison gets a signed margin `sigmas`: the distance of the data from the
//! comparison's boundary in units of the error that decides it, positive on the side the
//! statement asks for:
//! - `a > b`: (a − b)/σ(a − b); `x < bound`: (bound − x)/σ; `x > bound`: (x − bound)/σ;
//! - `x ≈ 0 compared with s`: (f|s| − |x|)/(σ_x + f σ_s), f = [`APPROX_FRACTION`]: the
//!   boundary is |x| = f|s|;
//! - `x between a and b`: the smaller margin of its two sides;
//! - `x not outside [a, b]` and "no drop": the smaller of (x − lo)/σ and (hi − x)/σ;
//! - `a = b`: −|a − b|/σ(a − b).
//!
//! A margin is read on Student's t with the degrees of freedom of its error
//! ([`Val::dof`]; Welch–Satterthwaite for differences). Comparisons that must be *shown*
//! ([`Kind::Shown`]) hold when the margin is significant at [`ALPHA`] one-sided.
//! Comparisons that allow the statement within errors ([`Kind::Tolerance`]) hold unless
//! contradicted. Whether a comparison is contradicted is decided for the whole statement
//! (Holm–Bonferroni over its comparisons' [`Comparison::p_against`], at family-wise
//! [`ALPHA`]; see [`super::finish`]); a comparison that neither holds nor is contradicted
//! is unresolved. A comparison fixed by an exact symmetry of the data (the difference of
//! bitwise mirror images) is neither: it holds *by symmetry* and is not evidence.

use super::stats::{ALPHA, t_cdf, t_upper};
use super::val::{APPROX_FRACTION, Val};

/// How a comparison is decided.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Kind {
    /// The statement must be shown (at 5 % one-sided on Student's t).
    Shown,
    /// The statement holds unless the data contradict it.
    Tolerance,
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
    /// `x` not outside [a, b] (unless contradicted).
    NotOutside,
    /// `x ≈ 0 compared with s`.
    Small,
    /// `a = b`.
    Agree,
    /// `x` not positive (unless contradicted).
    NotPositive,
    /// `|x|` does not drop between neighbouring φ (unless contradicted).
    NoDrop,
}

impl Test {
    /// How it is decided.
    pub fn kind(self) -> Kind {
        match self {
            Test::Below | Test::Above | Test::Greater | Test::Between | Test::Small => Kind::Shown,
            Test::Agree | Test::NotOutside | Test::NotPositive | Test::NoDrop => Kind::Tolerance,
        }
    }
}

/// What one comparison says.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Outcome {
    /// It holds: shown at [`ALPHA`] one-sided, or (a tolerance) not contradicted.
    Holds,
    /// Neither shown nor contradicted: more seeds or longer runs could turn it either way.
    Unresolved,
    /// The data show the opposite, at family-wise [`ALPHA`] over the statement.
    Contradicted,
    /// Fixed by an exact symmetry of the data, not measured: no evidence either way.
    BySymmetry,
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
    /// Signed margin in standard errors (see the module documentation).
    pub sigmas: f64,
    /// Which comparison it is.
    pub test: Test,
    /// Degrees of freedom of the margin's error.
    pub dof: f64,
    /// The error the margin is measured in (in the compared quantity's units): the
    /// margin times it is the effect, the data's distance from the boundary.
    pub error: f64,
    /// The compared quantity is fixed by an exact symmetry of the data.
    pub identity: bool,
    /// Contradicted at family-wise [`ALPHA`] over the statement's comparisons (set when
    /// the statement is decided).
    pub contradicted: bool,
}

impl Comparison {
    /// The p-value of the data against the comparison: the probability, were the truth on
    /// the comparison's boundary, of a margin this far on the wrong side (both sides for an
    /// equality).
    pub fn p_against(&self) -> f64 {
        match self.test {
            Test::Agree => (2.0 * t_cdf(-self.sigmas.abs(), self.dof)).min(1.0),
            _ => t_cdf(self.sigmas, self.dof),
        }
    }

    /// The p-value for the comparison: the probability, were the truth on its boundary, of
    /// a margin this far on the statement's side.
    pub fn p_for(&self) -> f64 {
        t_upper(self.sigmas, self.dof)
    }

    /// The effect: the data's distance from the comparison's boundary in the compared
    /// quantity's units, positive on the statement's side (none for an infinite margin).
    pub fn effect(&self) -> Option<f64> {
        (self.sigmas.is_finite() && self.error > 0.0).then(|| self.sigmas * self.error)
    }

    /// The effect's 95 % interval on Student's t with the margin's degrees of freedom.
    pub fn effect_interval(&self) -> Option<(f64, f64)> {
        let e = self.effect()?;
        let half = super::stats::t_quantile_upper(0.025, self.dof) * self.error;
        Some((e - half, e + half))
    }

    /// Holds, unresolved, contradicted or by symmetry.
    pub fn outcome(&self) -> Outcome {
        if self.identity {
            Outcome::BySymmetry
        } else if self.contradicted {
            Outcome::Contradicted
        } else if matches!(self.test.kind(), Kind::Tolerance) || self.p_for() <= ALPHA {
            Outcome::Holds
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

/// "effect +0.02 (95 % interval …), margin +2.3σ, ν = 4.0, p_for = 0.04, p_against = 0.96":
/// the effect with its t interval, the margin, its degrees of freedom and
/// the p-value against the comparison (for one that must be shown, also the p-value for
/// it); "exact, by symmetry" for an identity.
pub fn describe(c: &Comparison) -> String {
    if c.identity {
        return "exact, by symmetry".into();
    }
    let nu = if c.dof.is_finite() {
        format!("ν = {:.1}", c.dof)
    } else {
        "ν = ∞".into()
    };
    let p = match c.test.kind() {
        Kind::Shown => format!(
            "p_for {}, p_against {}",
            p_text(c.p_for()),
            p_text(c.p_against())
        ),
        Kind::Tolerance => format!("p_against {}", p_text(c.p_against())),
    };
    let effect = match (c.effect(), c.effect_interval()) {
        (Some(e), Some((lo, hi))) => format!(
            "effect {} (95 % interval {} … {}), ",
            signed(e),
            signed(lo),
            signed(hi)
        ),
        _ => String::new(),
    };
    format!("{effect}margin {}, {nu}, {p}", sigmas_text(c.sigmas))
}

/// A margin in standard errors: "+1.2σ", "−0.4σ", "+∞σ".
pub fn sigmas_text(z: f64) -> String {
    if z.is_infinite() {
        return if z > 0.0 { "+∞σ" } else { "−∞σ" }.into();
    }
    format!("{z:+.1}σ").replacen('-', "−", 1)
}

/// A number with its sign, four significant digits.
fn signed(v: f64) -> String {
    let t = super::super::format::num(v.abs());
    if v < 0.0 {
        format!("−{t}")
    } else {
        format!("+{t}")
    }
}

/// "= 0.03", "= 2.1e-4" or "< 1e-6": a p-value to two significant figures.
pub fn p_text(p: f64) -> String {
    if p < 1e-6 {
        "< 1e-6".into()
    } else if p >= 0.01 {
        format!("= {p:.2}")
    } else {
        format!("= {p:.1e}")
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
    let d = between_side(x, a, b);
    ratio(d.mean, d.se)
}

/// The difference the margin of `x` between `a` and `b` is measured on (the nearer side).
pub fn between_side(x: Val, a: Val, b: Val) -> Val {
    let (lo, hi) = if a.mean <= b.mean { (a, b) } else { (b, a) };
    if greater(x, lo) <= greater(hi, x) {
        x.sub(lo)
    } else {
        hi.sub(x)
    }
}

/// The error the margin of `x ≈ 0 compared with s` is measured in: σ_x + f σ_s, with the
/// degrees of freedom of the two terms combined by Welch–Satterthwaite; exact when `x` is.
pub fn small_error(x: Val, s: Val) -> Val {
    let f = APPROX_FRACTION;
    Val {
        mean: f * s.mean.abs() - x.mean.abs(),
        se: x.se + f * s.se,
        dof: super::stats::welch(&[(x.se, x.dof), (f * s.se, s.dof)]),
        exact: x.exact,
    }
}

/// Margin of `x` not outside [a, b] (either order).
pub fn not_outside(x: Val, a: Val, b: Val) -> f64 {
    between(x, a, b)
}

/// Margin of `x ≈ 0 compared with s`.
pub fn small(x: Val, s: Val) -> f64 {
    let d = small_error(x, s);
    ratio(d.mean, d.se)
}

/// Margin of `a = b`: −|a − b|/σ(a − b).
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
    use super::*;

    fn cmp(sigmas: f64, test: Test) -> Comparison {
        Comparison {
            ctx: "φ=0.5".into(),
            phi: Some(0.5),
            label: "x".into(),
            subject: ("x".into(), Val::new(0.0, 1.0)),
            reference: None,
            sigmas,
            test,
            dof: f64::INFINITY,
            error: 1.0,
            identity: false,
            contradicted: false,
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

    /// One comparison decided alone (a family of one), five seeds (ν = 4).
    fn alone(sigmas: f64, test: Test) -> Outcome {
        let mut c = vec![Comparison {
            dof: 4.0,
            ..cmp(sigmas, test)
        }];
        super::super::decide(&mut c);
        c[0].outcome()
    }

    #[test]
    fn margins_are_read_on_student_t_and_shown_or_contradicted_at_five_per_cent() {
        // t₄: P(T > 3) = 0.0200, P(T > 2.5) = 0.0334, P(T > 1.5) = 0.104
        assert_eq!(alone(3.0, Test::Greater), Outcome::Holds);
        assert_eq!(alone(1.5, Test::Greater), Outcome::Unresolved);
        assert_eq!(alone(-1.5, Test::Above), Outcome::Unresolved);
        assert_eq!(alone(-2.5, Test::Above), Outcome::Contradicted);
        // an equality is tested on both sides: 2 × 0.0334 > 0.05, 2 × 0.0200 < 0.05
        assert_eq!(alone(-2.5, Test::Agree), Outcome::Holds);
        assert_eq!(alone(-3.0, Test::Agree), Outcome::Contradicted);
        // a tolerance holds unless contradicted
        assert_eq!(alone(-1.5, Test::NoDrop), Outcome::Holds);
        assert_eq!(alone(-2.5, Test::NoDrop), Outcome::Contradicted);
        // an identity is neither
        let mut c = vec![Comparison {
            identity: true,
            ..cmp(-9.0, Test::Agree)
        }];
        super::super::decide(&mut c);
        assert_eq!(c[0].outcome(), Outcome::BySymmetry);
        // with ten comparisons Holm's first threshold is 0.005: p = 0.0334 no longer is
        let mut cs: Vec<Comparison> = (0..10)
            .map(|k| Comparison {
                dof: 4.0,
                ..cmp(if k == 0 { -2.5 } else { 5.0 }, Test::Above)
            })
            .collect();
        super::super::decide(&mut cs);
        assert_eq!(cs[0].outcome(), Outcome::Unresolved);
    }

    #[test]
    fn contexts_name_their_grid_point() {
        assert_eq!(ctx_phi("φ=0.65"), Some(0.65));
        assert_eq!(ctx_phi("gear slope φ=0.7→0.75"), None);
    }
}
