//! Why a statement is not met, in sentences generated from the data: which comparison
//! fails and by how many standard errors, whether more data could decide it, and what the
//! contact statistics (engaged fraction, lifetime and release rate of engagements, contact
//! fabric) point to; and how the verdicts depend on the conventions the paper leaves open.

use std::fmt::Write as _;

use oddflow_runner::{Flow, Model};

use super::groups::{failing_groups, places};
use super::{Judged, VerdictData};
use crate::data::Quantity;
use crate::format::{num, phi as fmt_phi};
use crate::trends::checks::{APPROX_FRACTION, Val};
use crate::trends::margin::sigmas_text as sigmas;
use crate::trends::margin::{Comparison, Outcome, Test};
use crate::variants::{ContactStats, sign_changes};

/// What the explanations read.
mod odd;

use odd::odd_sign;

pub(super) struct Context<'a> {
    pub(super) data: &'a VerdictData,
    pub(super) main: &'a Judged,
    pub(super) rules: &'a [(String, Judged)],
}

impl Context<'_> {
    fn val(&self, flow: Flow, model: Model, phi: f64, q: Quantity) -> Option<Val> {
        let e = self.data.main_aggregates.get(flow, model, phi, 1, q)?;
        Some(Val::over_seeds(e.mean, e.se?, e.n))
    }

    fn stats(&self, model: Model, phi: f64) -> Option<&ContactStats> {
        let key = (
            String::new(),
            Flow::Shear,
            model,
            (phi * 1e9).round() as i64,
        );
        self.data.main_contacts.get(&key)
    }
}

/// Whether a comparison involves the ratchets (its label names them or their parts).
fn chiral(label: &str) -> bool {
    ["ratchet", "odd", "even", "(I)", "(II)"]
        .iter()
        .any(|m| label.contains(m))
}

fn percent(x: f64) -> String {
    format!("{:.0} %", 100.0 * x)
}

/// "a" or "a … b" (first and last of a series).
fn span(vals: &[String]) -> String {
    match vals {
        [] => String::new(),
        [one] => one.clone(),
        [first, .., last] => format!("{first} … {last}"),
    }
}

/// The range of |margins| of a group, e.g. "2.3–24σ".
fn sigma_range(cs: &[&Comparison]) -> String {
    let abs: Vec<f64> = cs.iter().map(|c| c.sigmas.abs()).collect();
    let lo = abs.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = abs.iter().copied().fold(0.0, f64::max);
    if (hi - lo).abs() < 0.05 {
        format!("{lo:.1}σ")
    } else {
        format!("{lo:.1}–{hi:.1}σ")
    }
}

/// By how much the errors would have to shrink for an unresolved comparison to be shown
/// (at 5 % one-sided on t with its present degrees of freedom) if the means stayed: a
/// factor t₀.₉₅/margin (all errors scale together), or none when the mean leans against
/// the statement.
fn shrink(c: &Comparison) -> Option<f64> {
    let needed = crate::trends::stats::t_quantile_upper(crate::trends::stats::ALPHA, c.dof);
    (c.sigmas > 0.0 && c.sigmas.is_finite()).then(|| needed / c.sigmas)
}

/// " (0.19–0.47 of its reference, …)" for "≈" comparisons.
fn fraction_clause(cs: &[&Comparison]) -> String {
    let fractions: Vec<f64> = cs
        .iter()
        .filter_map(|c| c.fraction_of_reference())
        .collect();
    if fractions.len() != cs.len() || cs.is_empty() {
        return String::new();
    }
    let lo = fractions.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = fractions.iter().copied().fold(0.0, f64::max);
    format!(
        " ({} of its reference, where \"≈\" asks for less than {APPROX_FRACTION})",
        if (hi - lo).abs() < 0.005 {
            format!("{lo:.2}")
        } else {
            format!("{lo:.2}–{hi:.2}")
        }
    )
}

/// Whether the reference of an "≈" comparison is within two standard errors of zero.
fn weak_reference(c: &Comparison) -> bool {
    c.fraction_of_reference().is_some()
        && c.reference
            .as_ref()
            .is_some_and(|(_, s)| s.mean.abs() < 2.0 * s.se)
}

/// What more data could do for the unresolved comparisons of a group.
fn unresolved_clauses(subject: &str, us: &[&Comparison]) -> String {
    let mut out = String::new();
    let weak: Vec<&&Comparison> = us.iter().filter(|c| weak_reference(c)).collect();
    if !weak.is_empty() {
        let refs: Vec<String> = weak
            .iter()
            .filter_map(|c| {
                let (name, s) = c.reference.as_ref()?;
                Some(format!(
                    "at {} {name} = {s} is only {:.1}σ from zero",
                    c.ctx,
                    s.mean.abs() / s.se
                ))
            })
            .collect();
        let _ = write!(
            out,
            " {}, so whether {subject} is ≈ 0 against it cannot be decided there.",
            capitalise(&refs.join("; "))
        );
    }
    let rest: Vec<&Comparison> = us.iter().copied().filter(|c| !weak_reference(c)).collect();
    let (ahead, behind): (Vec<&Comparison>, Vec<&Comparison>) =
        rest.iter().partition(|c| shrink(c).is_some());
    if let Some(k) = ahead.iter().filter_map(|c| shrink(c)).reduce(f64::max) {
        let _ = write!(
            out,
            " At {}, if the means held, the errors would have to shrink {k:.1}× (about {:.0}× the seeds or strain) to decide it.",
            places(&ahead),
            (k * k).ceil()
        );
    }
    if !behind.is_empty() {
        let _ = write!(
            out,
            " At {} the mean is on the wrong side of the boundary, though not contradicted: more data would more likely contradict the statement than confirm it.",
            places(&behind)
        );
    }
    out
}

fn capitalise(s: &str) -> String {
    let mut c = s.chars();
    c.next()
        .map(|f| f.to_uppercase().chain(c).collect())
        .unwrap_or_default()
}

/// Sentences on a group of failing comparisons of the same kind: the contradicted ones,
/// then the unresolved ones and what more data could do for them.
pub(super) fn group_sentences(label: &str, cs: &[&Comparison]) -> Vec<String> {
    let subject = &cs[0].subject.0;
    let (con, un): (Vec<&Comparison>, Vec<&Comparison>) = cs
        .iter()
        .partition(|c| c.outcome() == Outcome::Contradicted);
    let one = |c: &Comparison| match &c.reference {
        Some((name, r)) if c.test != Test::Small => format!("{} against {name} = {r}", c.subject.1),
        _ => c.subject.1.to_string(),
    };
    let values = |v: &[&Comparison]| span(&v.iter().map(|c| one(c)).collect::<Vec<_>>());
    let mut out = Vec::new();
    if !con.is_empty() {
        out.push(format!(
            "`{label}` is contradicted at {}: {subject} = {}{}, {} on the wrong side of the boundary.",
            places(&con),
            values(&con),
            fraction_clause(&con),
            sigma_range(&con)
        ));
    }
    if !un.is_empty() {
        out.push(format!(
            "`{label}` is unresolved at {}: {subject} = {}{}, margin {}.{}",
            places(&un),
            values(&un),
            fraction_clause(&un),
            span(&un.iter().map(|c| sigmas(c.sigmas)).collect::<Vec<_>>()),
            unresolved_clauses(subject, &un)
        ));
    }
    out
}

/// The reasons a statement is not met, as page lines.
pub(super) fn reasons(cx: &Context<'_>, n: u8) -> Vec<String> {
    let (_, k) = cx.main.best(n);
    let t = cx.main.trend(k, n);
    let mut out = Vec::new();
    let groups = failing_groups(&t.comparisons);
    for (label, _) in &groups {
        if !chiral(label) {
            out.push(format!(
                "`{label}` involves only smooth and gear-like particles, whose runs every rule shares: no contact rule of the ratchets can change it."
            ));
        }
    }
    let mechanism = match n {
        1 => ratchets_across_the_gap(cx, &groups, Quantity::Z),
        5 => ratchets_across_the_gap(cx, &groups, Quantity::Psi1Half),
        4 => odd_sign(cx),
        _ => None,
    };
    out.extend(mechanism);
    out.extend(closest_rule(cx, n));
    out
}

/// Where the ratchets lie between smooth (0) and gear-like (1) particles in `q` at the φ
/// of the failing "≈" comparisons whose reference gap is resolved, and what their
/// engagement statistics are there.
/// Where the ratchets lie from smooth (0) to gear-like (1) particles: each ratchet's Z at
/// `pi` and `pii`, or their even part at `even`.
fn between(q: Quantity, pi: f64, pii: f64, even: f64) -> String {
    if q == Quantity::Z {
        format!(
            "the ratchets' Z lie at {pi:.2} (I) and {pii:.2} (II) of the way from smooth (0) to gear-like (1) particles"
        )
    } else {
        format!(
            "the ratchets' even part ½(Ψ1_I + Ψ1_II) lies at {even:.2} of the way from smooth (0) to gear-like (1) particles"
        )
    }
}

fn ratchets_across_the_gap(
    cx: &Context<'_>,
    groups: &[(String, Vec<&Comparison>)],
    q: Quantity,
) -> Option<String> {
    let phi = groups
        .iter()
        .flat_map(|(_, cs)| cs.iter())
        .filter(|c| c.fraction_of_reference().is_some() && !weak_reference(c))
        .filter(|c| c.phi.is_some())
        .min_by(|a, b| a.sigmas.total_cmp(&b.sigmas))?
        .phi?;
    let get = |m: Model, q: Quantity| cx.val(Flow::Shear, m, phi, q);
    let (s, g, i, ii) = (
        get(Model::Smooth, q)?,
        get(Model::Gear, q)?,
        get(Model::RatchetCw, q)?,
        get(Model::RatchetCcw, q)?,
    );
    let gap = g.mean - s.mean;
    let pos = |x: f64| (x - s.mean) / gap;
    let engaged = |m: Model| get(m, Quantity::StuckFraction).map(|v| percent(v.mean));
    let (si, sii) = (
        cx.stats(Model::RatchetCw, phi)?,
        cx.stats(Model::RatchetCcw, phi)?,
    );
    let gear = cx.stats(Model::Gear, phi);
    let (pi, pii) = (pos(i.mean), pos(ii.mean));
    let what = between(q, pi, pii, pos(0.5 * (i.mean + ii.mean)));
    let mut out = format!(
        "Contact statistics at φ = {}: {what}, where the paper has {}. Their teeth are engaged in {} (I) and {} (II) of their contacts (smooth {}, gear-like {}); an engagement lasts {} (I) and {} (II) strain and ends {} (I) and {} (II) times per particle and unit strain{}.",
        fmt_phi(phi),
        if q == Quantity::Z {
            "ratchet I on smooth and ratchet II on gear-like particles"
        } else {
            "it on smooth particles"
        },
        engaged(Model::RatchetCw)?,
        engaged(Model::RatchetCcw)?,
        engaged(Model::Smooth).unwrap_or_else(|| percent(0.0)),
        engaged(Model::Gear)?,
        num(si.lifetime_strain),
        num(sii.lifetime_strain),
        num(si.releases),
        num(sii.releases),
        gear.map(|g| format!(" (gear-like: {})", num(g.releases)))
            .unwrap_or_default()
    );
    if q == Quantity::Z {
        let mut why = Vec::new();
        if pii < 0.75 && gear.is_some_and(|g| g.releases < sii.releases) {
            why.push("ratchet II's engagements release, where gear-like teeth hold as long as the contact lasts");
        }
        if pi > 0.25 && si.releases > 0.0 {
            why.push("ratchet I's engaged contacts hold pairs together longer than smooth ones do");
        }
        if !why.is_empty() {
            let _ = write!(
                out,
                " Contacts that hold gather neighbours, so Z follows how long contacts last: {}{}.",
                why.join(", and "),
                if why.len() == 2 {
                    ", so both ratchets meet in between"
                } else {
                    ""
                }
            );
        }
    } else if (0.2..0.8).contains(&pos(0.5 * (i.mean + ii.mean))) {
        out.push_str(" The even part averages a ratchet whose contacts are mostly engaged, like gear-like ones, with one whose contacts mostly slide, like smooth ones, so it lies between them and can equal the smooth value only where gear-like and smooth Ψ1 agree.");
    }
    Some(out)
}

/// The sentence on the rules whose odd part of λ/η changes sign between neighbouring φ.
fn rule_sign_changes(cx: &Context<'_>) -> String {
    let mut out = String::new();
    let changes: Vec<String> = cx
        .data
        .rules
        .variants
        .iter()
        .flat_map(|(v, a)| {
            sign_changes(a).into_iter().map(move |(p0, p1, strict)| {
                format!(
                    "{} between φ = {} and {}{}",
                    crate::variants::variant_name(v),
                    fmt_phi(p0),
                    fmt_phi(p1),
                    if strict {
                        " (both signs shown at 5 %)"
                    } else {
                        " (not resolved)"
                    }
                )
            })
        })
        .collect();
    if changes.is_empty() {
        out.push_str(" No rule's odd part changes sign.");
    } else {
        let _ = write!(
            out,
            " Sign changes in the rules study: {}.",
            changes.join("; ")
        );
    }
    out
}

/// The rule (other than the default) with the fewest contradicted comparisons.
fn closest_rule(cx: &Context<'_>, n: u8) -> Option<String> {
    let count = |j: &Judged| {
        let (_, k) = j.best(n);
        let t = j.trend(k, n);
        let c = |o| t.comparisons.iter().filter(|c| c.outcome() == o).count();
        (c(Outcome::Contradicted), c(Outcome::Unresolved))
    };
    let (name, j) = cx
        .rules
        .iter()
        .filter(|(name, _)| name != "centre")
        .min_by_key(|(_, j)| count(j))?;
    let (c, u) = count(j);
    let (c0, u0) = count(cx.main);
    let (v, k) = j.best(n);
    let contradicted: Vec<String> = failing_groups(&j.trend(k, n).comparisons)
        .into_iter()
        .filter_map(|(l, cs)| {
            let con: Vec<&Comparison> = cs
                .into_iter()
                .filter(|c| c.outcome() == Outcome::Contradicted)
                .collect();
            (!con.is_empty()).then(|| format!("`{l}` at {}", places(&con)))
        })
        .collect();
    Some(format!(
        "Closest among the other rules: {name}, {v} ({c} contradicted and {u} unresolved comparisons, against {c0} and {u0} in the main campaign){}.",
        if contradicted.is_empty() {
            String::new()
        } else {
            format!("; contradicted there: {}", contradicted.join(", "))
        }
    ))
}
