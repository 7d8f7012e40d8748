//! What the page and its explanations say about comparisons: the failing ones grouped by
//! what they compare, where a group was made, one comparison's numbers and a margin in
//! standard errors.

use std::fmt::Write as _;

use crate::format::phi as fmt_phi;
use crate::trends::margin::{Comparison, Outcome};

/// φ values, comma-separated.
pub(super) fn join_phi(phis: &[f64]) -> String {
    phis.iter()
        .map(|&p| fmt_phi(p))
        .collect::<Vec<_>>()
        .join(", ")
}

/// The comparisons of a trend that do not hold (contradicted or unresolved) grouped by
/// what they compare, in order of first appearance: (label, comparisons).
pub(super) fn failing_groups(cmps: &[Comparison]) -> Vec<(String, Vec<&Comparison>)> {
    let mut out: Vec<(String, Vec<&Comparison>)> = Vec::new();
    for c in cmps
        .iter()
        .filter(|c| matches!(c.outcome(), Outcome::Contradicted | Outcome::Unresolved))
    {
        match out.iter_mut().find(|(l, _)| *l == c.label) {
            Some((_, v)) => v.push(c),
            None => out.push((c.label.clone(), vec![c])),
        }
    }
    out
}

/// Where a group of comparisons was made: the φ values, or the contexts.
pub(super) fn places(cs: &[&Comparison]) -> String {
    if cs.iter().all(|c| c.phi.is_some()) {
        format!(
            "φ = {}",
            join_phi(&cs.iter().filter_map(|c| c.phi).collect::<Vec<_>>())
        )
    } else {
        cs.iter()
            .map(|c| c.ctx.as_str())
            .collect::<Vec<_>>()
            .join("; ")
    }
}

/// One comparison's numbers: "subject = x ± σ (against ref = y ± σ), margin +1.2σ".
pub(super) fn numbers(c: &Comparison) -> String {
    let mut out = format!("{} = {}", c.subject.0, c.subject.1);
    if let Some((n, v)) = &c.reference {
        let _ = write!(out, " against {n} = {v}");
    }
    let _ = write!(out, ", {}", crate::trends::margin::describe(c));
    out
}
