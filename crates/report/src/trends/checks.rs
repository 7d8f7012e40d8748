//! The building blocks of the trend checks: a value with its standard error ([`Val`]),
//! the comparisons a trend is made of, each decided beyond one standard error, and the
//! [`Ledger`] that fetches points, records what is missing and writes one line per
//! comparison with the numbers that decided it.
//!
//! Comparisons (σ is the standard error, differences add errors in quadrature, as for
//! independent seeds):
//! - `a > b` (shown): (a − b) > σ(a − b).
//! - `x < bound` / `x > bound` (shown): x + σ < bound / x − σ > bound.
//! - `x between a and b` (shown): x above the lower and below the upper, each shown.
//! - `x ≈ 0 compared with s` (shown): |x| + σ_x < f · (|s| − σ_s), f = [`APPROX_FRACTION`]:
//!   even the upper end of |x| is below a fraction of the lower end of |s|. This is how
//!   "≈" and "near zero" in the paper's text are decided: an equality cannot be shown
//!   beyond one standard error, a small upper bound can.
//! - `a = b within errors`: |a − b| ≤ [`AGREE_SE`] · σ(a − b). Used only where the text
//!   says "within errors" about an exact symmetry (trend 7); 2σ rather than 1σ so that a
//!   true equality passes at ten points with fair odds.
//! - `|x| grows with φ`: |x| at the largest φ exceeds |x| at the smallest (shown), and no
//!   step between neighbouring grid points decreases by more than one standard error.

use oddflow_runner::{Flow, Model};

use super::margin::{self, Comparison, Test};
use crate::data::{Aggregates, Quantity, model_label, same_phi};
use crate::format::num;

/// Fraction of the reference scale below which a difference counts as "≈ 0".
pub const APPROX_FRACTION: f64 = 0.25;
/// Standard errors within which an exact symmetry counts as satisfied.
pub const AGREE_SE: f64 = 2.0;
/// Tolerance on grid coordinates when selecting φ ranges.
pub(crate) const PHI_EPS: f64 = 1e-9;

/// A mean and its standard error.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Val {
    /// Mean.
    pub mean: f64,
    /// Standard error.
    pub se: f64,
}

impl Val {
    /// A value with its error.
    pub fn new(mean: f64, se: f64) -> Val {
        Val { mean, se }
    }

    /// a − b, errors in quadrature. Bitwise identical values are the same data (a state
    /// point derived from its mirror image): their difference is exactly zero, with no error.
    pub fn sub(self, b: Val) -> Val {
        if self.mean.to_bits() == b.mean.to_bits() && self.se.to_bits() == b.se.to_bits() {
            return Val::new(0.0, 0.0);
        }
        Val::new(self.mean - b.mean, self.se.hypot(b.se))
    }

    /// a + b, errors in quadrature.
    pub fn add(self, b: Val) -> Val {
        Val::new(self.mean + b.mean, self.se.hypot(b.se))
    }

    /// k · a.
    pub fn scale(self, k: f64) -> Val {
        Val::new(k * self.mean, k.abs() * self.se)
    }

    /// |a| with the same error.
    pub fn abs(self) -> Val {
        Val::new(self.mean.abs(), self.se)
    }
}

impl std::fmt::Display for Val {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{} ± {}", num(self.mean), num(self.se))
    }
}

/// a > b beyond one standard error of the difference.
pub fn greater(a: Val, b: Val) -> bool {
    let d = a.sub(b);
    d.mean > d.se
}

/// x + σ < bound.
pub fn below(x: Val, bound: f64) -> bool {
    x.mean + x.se < bound
}

/// x − σ > bound.
pub fn above(x: Val, bound: f64) -> bool {
    x.mean - x.se > bound
}

/// x strictly between a and b (either order), both sides shown.
pub fn between(x: Val, a: Val, b: Val) -> bool {
    let (lo, hi) = if a.mean <= b.mean { (a, b) } else { (b, a) };
    greater(x, lo) && greater(hi, x)
}

/// x not outside [a, b] (either order) by more than one standard error.
pub fn not_outside(x: Val, a: Val, b: Val) -> bool {
    let (lo, hi) = if a.mean <= b.mean { (a, b) } else { (b, a) };
    !greater(lo, x) && !greater(x, hi)
}

/// |x| + σ_x < f (|s| − σ_s): x is small compared with s, shown.
pub fn small(x: Val, s: Val, f: f64) -> bool {
    x.mean.abs() + x.se < f * (s.mean.abs() - s.se)
}

/// |a − b| ≤ k σ(a − b).
pub fn agree(a: Val, b: Val, k: f64) -> bool {
    let d = a.sub(b);
    d.mean.abs() <= k * d.se
}

/// Collects the comparisons of one trend, the numbers behind them and the points it
/// needed but could not find. All points are at positive rate (the paper's convention).
pub(crate) struct Ledger<'a> {
    agg: &'a Aggregates,
    pub(crate) lines: Vec<String>,
    pub(crate) comparisons: Vec<Comparison>,
    pub(crate) missing: Vec<String>,
    pub(crate) failed: usize,
}

impl<'a> Ledger<'a> {
    pub(crate) fn new(agg: &'a Aggregates) -> Ledger<'a> {
        Ledger {
            agg,
            lines: Vec::new(),
            comparisons: Vec::new(),
            missing: Vec::new(),
            failed: 0,
        }
    }

    /// Grid points satisfying `keep`; records a missing range when there are none.
    pub(crate) fn select(
        &mut self,
        grid: &[f64],
        keep: impl Fn(f64) -> bool,
        range: &str,
    ) -> Vec<f64> {
        let out: Vec<f64> = grid.iter().copied().filter(|&p| keep(p)).collect();
        if out.is_empty() {
            self.missing.push(format!("no grid point with {range}"));
        }
        out
    }

    /// The grid point equal to `phi`, or a missing record.
    pub(crate) fn at(&mut self, grid: &[f64], phi: f64, flow: Flow) -> Option<f64> {
        let found = grid.iter().copied().find(|&p| same_phi(p, phi));
        if found.is_none() {
            self.missing
                .push(format!("{flow} φ = {phi} is not in the grid"));
        }
        found
    }

    /// The value at (model, flow, φ, +rate), or a missing record (also for one seed).
    pub(crate) fn point(&mut self, flow: Flow, model: Model, phi: f64, q: Quantity) -> Option<Val> {
        let what = || {
            format!(
                "{} {flow} φ = {phi} {} (+rate)",
                model_label(model),
                q.name()
            )
        };
        match self.agg.get(flow, model, phi, 1, q) {
            None => {
                self.missing.push(format!("{}: no result", what()));
                None
            }
            Some(e) => match e.se {
                Some(se) => Some(Val::new(e.mean, se)),
                None => {
                    self.missing
                        .push(format!("{}: one seed, no standard error", what()));
                    None
                }
            },
        }
    }

    /// Values of the four models in `Model::ALL` order (smooth, gear, ratchet I, II).
    pub(crate) fn models(&mut self, flow: Flow, phi: f64, q: Quantity) -> Option<[Val; 4]> {
        let v = Model::ALL.map(|m| self.point(flow, m, phi, q));
        Some([v[0]?, v[1]?, v[2]?, v[3]?])
    }

    /// Chirality-even and -odd parts ½(I ± II) at +rate.
    pub(crate) fn chirality(&mut self, flow: Flow, phi: f64, q: Quantity) -> Option<(Val, Val)> {
        let i = self.point(flow, Model::RatchetCw, phi, q);
        let ii = self.point(flow, Model::RatchetCcw, phi, q);
        let (i, ii) = (i?, ii?);
        Some((i.add(ii).scale(0.5), i.sub(ii).scale(0.5)))
    }

    /// Records one comparison and its line.
    pub(crate) fn record(&mut self, ok: bool, line: String) {
        if !ok {
            self.failed += 1;
        }
        self.lines
            .push(format!("{} {line}", if ok { "pass" } else { "FAIL" }));
    }

    /// Records one comparison, its line and its margin.
    fn compare(&mut self, ok: bool, line: String, c: Cmp<'_>) {
        self.comparisons.push(Comparison {
            ctx: c.ctx.to_owned(),
            phi: margin::ctx_phi(c.ctx),
            label: c.label,
            subject: (c.subject.0.to_owned(), c.subject.1),
            reference: c.reference.map(|(n, v)| (n.to_owned(), v)),
            ok,
            sigmas: c.sigmas,
            test: c.test,
        });
        self.record(ok, line);
    }

    /// `name < bound`.
    pub(crate) fn below(&mut self, ctx: &str, name: &str, x: Val, bound: f64) {
        let c = Cmp::new(
            Test::Below,
            ctx,
            format!("{name} < {}", num(bound)),
            (name, x),
        );
        self.compare(
            below(x, bound),
            format!("{ctx}: {name} = {x} < {}", num(bound)),
            c.margin(margin::below(x, bound)),
        );
    }

    /// `name > bound`.
    pub(crate) fn above(&mut self, ctx: &str, name: &str, x: Val, bound: f64) {
        let c = Cmp::new(
            Test::Above,
            ctx,
            format!("{name} > {}", num(bound)),
            (name, x),
        );
        self.compare(
            above(x, bound),
            format!("{ctx}: {name} = {x} > {}", num(bound)),
            c.margin(margin::above(x, bound)),
        );
    }

    /// `a > b`.
    pub(crate) fn greater(&mut self, ctx: &str, (na, a): (&str, Val), (nb, b): (&str, Val)) {
        let d = a.sub(b);
        let mut c = Cmp::new(Test::Greater, ctx, format!("{na} > {nb}"), (na, a));
        c.reference = Some((nb, b));
        self.compare(
            greater(a, b),
            format!("{ctx}: {na} = {a} > {nb} = {b} (difference {d})"),
            c.margin(margin::greater(a, b)),
        );
    }

    /// `x` strictly between `a` and `b`.
    pub(crate) fn between(
        &mut self,
        ctx: &str,
        (nx, x): (&str, Val),
        (na, a): (&str, Val),
        (nb, b): (&str, Val),
    ) {
        let c = Cmp::new(
            Test::Between,
            ctx,
            format!("{nx} between {na} and {nb}"),
            (nx, x),
        );
        self.compare(
            between(x, a, b),
            format!("{ctx}: {nx} = {x} between {na} = {a} and {nb} = {b}"),
            c.margin(margin::between(x, a, b)),
        );
    }

    /// `x` not outside [a, b] by more than one standard error.
    pub(crate) fn not_outside(
        &mut self,
        ctx: &str,
        (nx, x): (&str, Val),
        (na, a): (&str, Val),
        (nb, b): (&str, Val),
    ) {
        let c = Cmp::new(
            Test::NotOutside,
            ctx,
            format!("{nx} not outside [{na}, {nb}]"),
            (nx, x),
        );
        self.compare(
            not_outside(x, a, b),
            format!("{ctx}: {nx} = {x} not outside [{na} = {a}, {nb} = {b}] by more than 1 SE"),
            c.margin(margin::not_outside(x, a, b)),
        );
    }

    /// `x` small compared with `s`.
    pub(crate) fn small(&mut self, ctx: &str, (nx, x): (&str, Val), (ns, s): (&str, Val)) {
        let unresolved = if s.mean.abs() <= s.se {
            "; the reference itself is not resolved beyond 1 SE"
        } else {
            ""
        };
        let mut c = Cmp::new(
            Test::Small,
            ctx,
            format!("{nx} ≈ 0 compared with {ns}"),
            (nx, x),
        );
        c.reference = Some((ns, s));
        self.compare(
            small(x, s, APPROX_FRACTION),
            format!(
                "{ctx}: {nx} = {x} ≈ 0 compared with {ns} = {s} (|x| + SE = {} < {APPROX_FRACTION}·(|s| − SE) = {}{unresolved})",
                num(x.mean.abs() + x.se),
                num(APPROX_FRACTION * (s.mean.abs() - s.se))
            ),
            c.margin(margin::small(x, s)),
        );
    }

    /// `a = b` within [`AGREE_SE`] standard errors.
    pub(crate) fn agree(&mut self, ctx: &str, (na, a): (&str, Val), (nb, b): (&str, Val)) {
        let d = a.sub(b);
        let mut c = Cmp::new(
            Test::Agree,
            ctx,
            format!("{na} = {nb} within {AGREE_SE} SE"),
            (na, a),
        );
        c.reference = Some((nb, b));
        self.compare(
            agree(a, b, AGREE_SE),
            format!("{ctx}: {na} = {a} equals {nb} = {b} within {AGREE_SE} SE (difference {d})"),
            c.margin(margin::agree(a, b)),
        );
    }

    /// `x` not positive beyond one standard error.
    pub(crate) fn not_positive(&mut self, ctx: &str, name: &str, x: Val) {
        let c = Cmp::new(
            Test::NotPositive,
            ctx,
            format!("{name} not positive"),
            (name, x),
        );
        self.compare(
            !above(x, 0.0),
            format!("{ctx}: {name} = {x} not positive beyond 1 SE"),
            c.margin(margin::below(x, 0.0)),
        );
    }

    /// `|x|` grows with φ over `series` (ascending φ).
    pub(crate) fn grows(&mut self, name: &str, series: &[(f64, Val)]) {
        let (Some(&(p0, first)), Some(&(p1, last))) = (series.first(), series.last()) else {
            return;
        };
        if series.len() < 2 {
            self.missing
                .push(format!("{name}: fewer than two grid points"));
            return;
        }
        self.greater(
            &format!("{name} grows"),
            (&format!("|x|(φ={p1})"), last.abs()),
            (&format!("|x|(φ={p0})"), first.abs()),
        );
        for w in series.windows(2) {
            let ((pa, a), (pb, b)) = (w[0], w[1]);
            let ctx = format!("{name} φ={pa}→{pb}");
            let mut c = Cmp::new(
                Test::NoDrop,
                &ctx,
                format!("{name}: no drop beyond 1 SE"),
                ("|x|", b.abs()),
            );
            c.reference = Some(("|x| before", a.abs()));
            self.compare(
                !greater(a.abs(), b.abs()),
                format!(
                    "{name}: no drop beyond 1 SE from φ={pa} ({}) to φ={pb} ({})",
                    a.abs(),
                    b.abs()
                ),
                c.margin(margin::greater(b.abs(), a.abs())),
            );
        }
    }
}

/// The parts of a [`Comparison`] a ledger method knows before it decides.
struct Cmp<'a> {
    ctx: &'a str,
    label: String,
    subject: (&'a str, Val),
    reference: Option<(&'a str, Val)>,
    sigmas: f64,
    test: Test,
}

impl<'a> Cmp<'a> {
    fn new(test: Test, ctx: &'a str, label: String, subject: (&'a str, Val)) -> Cmp<'a> {
        Cmp {
            ctx,
            label,
            subject,
            reference: None,
            sigmas: 0.0,
            test,
        }
    }

    fn margin(mut self, sigmas: f64) -> Cmp<'a> {
        self.sigmas = sigmas;
        self
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn comparisons_need_one_standard_error() {
        let a = Val::new(1.0, 0.3);
        let b = Val::new(0.5, 0.4);
        assert!(!greater(a, b), "difference 0.5 < se 0.5");
        assert!(greater(Val::new(1.1, 0.3), b));
        assert!(below(Val::new(0.8, 0.1), 1.0) && !below(Val::new(0.95, 0.1), 1.0));
        assert!(above(Val::new(1.2, 0.1), 1.0) && !above(Val::new(1.05, 0.1), 1.0));
    }

    #[test]
    fn between_works_in_either_order() {
        let (lo, hi) = (Val::new(0.0, 0.1), Val::new(2.0, 0.1));
        assert!(between(Val::new(1.0, 0.1), lo, hi) && between(Val::new(1.0, 0.1), hi, lo));
        assert!(
            !between(Val::new(0.1, 0.1), lo, hi),
            "too close to the lower end"
        );
        assert!(
            not_outside(Val::new(0.1, 0.1), lo, hi) && !not_outside(Val::new(-0.5, 0.1), lo, hi)
        );
    }

    #[test]
    fn small_bounds_the_upper_end_by_the_lower_end() {
        let scale = Val::new(1.0, 0.2);
        assert!(small(Val::new(0.1, 0.05), scale, 0.25), "0.15 < 0.2");
        assert!(!small(Val::new(0.1, 0.15), scale, 0.25), "0.25 > 0.2");
        assert!(
            !small(Val::new(0.0, 0.01), Val::new(0.1, 0.2), 0.25),
            "scale not shown nonzero"
        );
    }

    #[test]
    fn agree_allows_two_standard_errors() {
        assert!(agree(Val::new(1.0, 0.1), Val::new(1.2, 0.1), 2.0));
        assert!(!agree(Val::new(1.0, 0.1), Val::new(1.3, 0.1), 2.0));
    }
}
