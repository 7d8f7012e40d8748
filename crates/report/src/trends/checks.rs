//! The [`Ledger`] of the trend checks: it fetches points, records what is missing and
//! writes one line per comparison with the numbers that decided it. The value with its
//! standard error ([`Val`]) and the comparisons themselves are in [`super::val`],
//! re-exported here.

use oddflow_runner::{Flow, Model};

use super::margin::{self, Comparison, Test};
pub(crate) use super::val::PHI_EPS;
pub use super::val::{APPROX_FRACTION, Val};
use crate::data::{Aggregates, Quantity, model_label, same_phi};
use crate::format::num;

/// Collects the comparisons of one trend, the numbers behind them and the points it
/// needed but could not find. All points are at positive rate (the paper's convention).
pub(crate) struct Ledger<'a> {
    agg: &'a Aggregates,
    pub(crate) lines: Vec<String>,
    pub(crate) comparisons: Vec<Comparison>,
    pub(crate) missing: Vec<String>,
}

impl<'a> Ledger<'a> {
    pub(crate) fn new(agg: &'a Aggregates) -> Ledger<'a> {
        Ledger {
            agg,
            lines: Vec::new(),
            comparisons: Vec::new(),
            missing: Vec::new(),
        }
    }

    /// The aggregates the ledger reads.
    pub(crate) fn aggregates(&self) -> &'a Aggregates {
        self.agg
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
                Some(se) => Some(Val::over_seeds(e.mean, se, e.n)),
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

    /// Chirality-even and -odd parts ½(I ± II) at +rate. When one ratchet's value is the
    /// bitwise mirror image of the other's (II derived from I), the part that cancels is
    /// exactly zero by symmetry and the other is I itself.
    pub(crate) fn chirality(&mut self, flow: Flow, phi: f64, q: Quantity) -> Option<(Val, Val)> {
        let i = self.point(flow, Model::RatchetCw, phi, q);
        let ii = self.point(flow, Model::RatchetCcw, phi, q);
        let (i, ii) = (i?, ii?);
        if i.same_bits(ii) {
            return Some((i, Val::exact_zero()));
        }
        if i.same_bits(ii.scale(-1.0)) {
            return Some((Val::exact_zero(), i));
        }
        Some((i.add(ii).scale(0.5), i.sub(ii).scale(0.5)))
    }

    /// Records one comparison's line (its verdict is prefixed when the statement is
    /// decided, [`super::finish`]).
    fn record(&mut self, line: String) {
        self.lines.push(line);
    }

    /// Records one comparison, its line and its margin.
    fn compare(&mut self, line: String, c: Cmp<'_>) {
        self.comparisons.push(Comparison {
            ctx: c.ctx.to_owned(),
            phi: margin::ctx_phi(c.ctx),
            label: c.label,
            subject: (c.subject.0.to_owned(), c.subject.1),
            reference: c.reference.map(|(n, v)| (n.to_owned(), v)),
            sigmas: c.sigmas,
            test: c.test,
            dof: c.of.dof,
            error: c.of.se,
            identity: c.of.exact,
            contradicted: false,
        });
        self.record(line);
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
            format!("{ctx}: {name} = {x} < {}", num(bound)),
            c.margin(margin::below(x, bound), x),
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
            format!("{ctx}: {name} = {x} > {}", num(bound)),
            c.margin(margin::above(x, bound), x),
        );
    }

    /// `a > b`.
    pub(crate) fn greater(&mut self, ctx: &str, (na, a): (&str, Val), (nb, b): (&str, Val)) {
        let d = a.sub(b);
        let mut c = Cmp::new(Test::Greater, ctx, format!("{na} > {nb}"), (na, a));
        c.reference = Some((nb, b));
        self.compare(
            format!("{ctx}: {na} = {a} > {nb} = {b} (difference {d})"),
            c.margin(margin::greater(a, b), d),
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
            format!("{ctx}: {nx} = {x} between {na} = {a} and {nb} = {b}"),
            c.margin(margin::between(x, a, b), margin::between_side(x, a, b)),
        );
    }

    /// `x` not outside [a, b] (holds unless contradicted).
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
            format!("{ctx}: {nx} = {x} not outside [{na} = {a}, {nb} = {b}]"),
            c.margin(margin::not_outside(x, a, b), margin::between_side(x, a, b)),
        );
    }

    /// `x` small compared with `s`.
    pub(crate) fn small(&mut self, ctx: &str, (nx, x): (&str, Val), (ns, s): (&str, Val)) {
        let unresolved = if s.mean.abs() <= s.se {
            "; the reference itself is within 1 SE of zero"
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
            format!(
                "{ctx}: {nx} = {x} ≈ 0 compared with {ns} = {s} (|x|/|s| = {} against {APPROX_FRACTION}{unresolved})",
                if s.mean == 0.0 { "∞".to_owned() } else { num(x.mean.abs() / s.mean.abs()) }
            ),
            c.margin(margin::small(x, s), margin::small_error(x, s)),
        );
    }

    /// `a = b` (holds unless contradicted).
    pub(crate) fn agree(&mut self, ctx: &str, (na, a): (&str, Val), (nb, b): (&str, Val)) {
        let d = a.sub(b);
        let mut c = Cmp::new(Test::Agree, ctx, format!("{na} = {nb}"), (na, a));
        c.reference = Some((nb, b));
        self.compare(
            format!("{ctx}: {na} = {a} equals {nb} = {b} (difference {d})"),
            c.margin(margin::agree(a, b), d),
        );
    }

    /// `x` not positive (holds unless contradicted).
    pub(crate) fn not_positive(&mut self, ctx: &str, name: &str, x: Val) {
        let c = Cmp::new(
            Test::NotPositive,
            ctx,
            format!("{name} not positive"),
            (name, x),
        );
        self.compare(
            format!("{ctx}: {name} = {x} not positive"),
            c.margin(margin::below(x, 0.0), x),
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
                format!("{name}: no drop"),
                ("|x|", b.abs()),
            );
            c.reference = Some(("|x| before", a.abs()));
            self.compare(
                format!(
                    "{name}: no drop from φ={pa} ({}) to φ={pb} ({})",
                    a.abs(),
                    b.abs()
                ),
                c.margin(margin::greater(b.abs(), a.abs()), b.abs().sub(a.abs())),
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
    /// What the margin is measured on: its degrees of freedom and whether it is exact.
    of: Val,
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
            of: Val::new(0.0, 0.0),
            test,
        }
    }

    /// The margin and the value it is measured on (the subject, or the difference).
    fn margin(mut self, sigmas: f64, of: Val) -> Cmp<'a> {
        self.sigmas = sigmas;
        self.of = of;
        self
    }
}
