//! Statement 4's explanation: the sign of the odd part of λ/η in shear, which forces carry
//! it (the split by source) or, without that split, the odd part of the fabric's rotation,
//! and the sign at every setting of the sensitivity campaign.

use std::fmt::Write as _;

use oddflow_runner::{Flow, Model};

use super::{Context, fmt_phi, percent, rule_sign_changes};
use crate::data::Quantity;
use crate::format::num;

/// The odd part of λ/η in shear against the odd part of the fabric's rotation, and the
/// rules whose odd part changes sign.
/// The engaged fractions of ratchet I and II in shear at φ = `p`.
fn engaged_fractions(cx: &Context<'_>, p: f64) -> Option<(f64, f64)> {
    let e = |m| {
        cx.val(Flow::Shear, m, p, Quantity::StuckFraction)
            .map(|v| v.mean)
    };
    Some((e(Model::RatchetCw)?, e(Model::RatchetCcw)?))
}

pub(super) fn odd_sign(cx: &Context<'_>) -> Option<String> {
    let mut odd = Vec::new();
    let mut opposite = 0;
    let mut fabric = Vec::new();
    let mut engaged = Vec::new();
    for p in cx.data.main_aggregates.phis(Flow::Shear) {
        let (Some(i), Some(ii)) = (
            cx.val(Flow::Shear, Model::RatchetCw, p, Quantity::LambdaOverEta),
            cx.val(Flow::Shear, Model::RatchetCcw, p, Quantity::LambdaOverEta),
        ) else {
            continue;
        };
        let o = i.sub(ii).scale(0.5);
        if !o.sign_shown() {
            continue;
        }
        odd.push((p, o));
        if let (Some(fi), Some(fii)) = (
            cx.stats(Model::RatchetCw, p),
            cx.stats(Model::RatchetCcw, p),
        ) {
            if fi.n_fabric > 0 && fii.n_fabric > 0 {
                let f = 0.5 * (fi.fabric_g - fii.fabric_g);
                fabric.push(f);
                if f * o.mean < 0.0 {
                    opposite += 1;
                }
            }
        }
        engaged.extend(engaged_fractions(cx, p));
    }
    let positive = odd.iter().filter(|(_, o)| o.mean > 0.0).count();
    if odd.is_empty() || (positive != 0 && positive != odd.len()) {
        return None;
    }
    let sign = if positive > 0 { "positive" } else { "negative" };
    let (first, last) = (odd[0], odd[odd.len() - 1]);
    let mut out = format!(
        "The odd part of λ/η is {sign} at every φ where its sign is shown at 5 % ({} of them, from {} at φ = {} to {} at φ = {}).",
        odd.len(),
        first.1,
        fmt_phi(first.0),
        last.1,
        fmt_phi(last.0)
    );
    if let Some(text) = carried(cx) {
        out.push_str(&text);
        out.push_str(&sign_by_parameter(cx));
        out.push_str(&rule_sign_changes(cx));
        return Some(out);
    }
    out.push_str(&fabric_sentence(&fabric, opposite, &engaged));
    out.push_str(&rule_sign_changes(cx));
    Some(out)
}

/// The odd part of the fabric's rotation against the odd part of λ/η (where the split by
/// source is not at hand).
fn fabric_sentence(fabric: &[f64], opposite: usize, engaged: &[(f64, f64)]) -> String {
    let mut out = String::new();
    if !fabric.is_empty() {
        let _ = write!(
            out,
            " The odd part of the contact fabric's rotation off the compression axis, ½(F:Ĝ_I − F:Ĝ_II), has the opposite sign at {opposite} of {} of them (between {} and {}){}",
            fabric.len(),
            num(fabric.iter().copied().fold(f64::INFINITY, f64::min)),
            num(fabric.iter().copied().fold(f64::NEG_INFINITY, f64::max)),
            if opposite == fabric.len() {
                ": chirality turns the contact network off that axis the same way at every φ, and the odd normal-stress response follows that rotation"
            } else {
                ""
            }
        );
        if let (Some(lo), Some(hi), true) =
            (engaged.first(), engaged.last(), opposite == fabric.len())
        {
            let _ = write!(
                out,
                ", not the engaged fraction (ratchet I {} … {}, ratchet II {} … {})",
                percent(lo.0),
                percent(hi.0),
                percent(lo.1),
                percent(hi.1)
            );
        }
        out.push('.');
    }
    out
}

/// Which source carries the odd part of λ/η, per flow and φ, from the split by source
/// (`None` without it). The fabric is no explanation: where normal contact forces
/// dominate, the contact part of λ is −Σ r|F_n|(nn:Ĝ)/(2ṡV), so the odd parts of λ and of
/// F:Ĝ have opposite signs by construction; the split says which forces carry it.
fn carried(cx: &Context<'_>) -> Option<String> {
    use crate::sources::Split;
    let (db, split): &(String, Split) = cx.data.sources.as_ref()?;
    let mut flows = Vec::new();
    for flow in [Flow::Shear, Flow::Extension] {
        let mut at = Vec::new();
        for phi in split.phis(flow) {
            let odd = |p: &str| split.get(flow, phi, p).and_then(|x| x.odd);
            let (Some(total), Some(normal), Some(lub), Some(tan)) = (
                odd("total"),
                odd("contact_normal"),
                odd("lubrication"),
                odd("contact_tangential"),
            ) else {
                continue;
            };
            at.push(format!(
                "φ = {}: {} of which normal contact {}, lubrication {}, tangential contact {}",
                fmt_phi(phi as f64 / 1000.0),
                crate::format::pm(total.mean, total.se),
                crate::format::pm(normal.mean, normal.se),
                crate::format::pm(lub.mean, lub.se),
                crate::format::pm(tan.mean, tan.se),
            ));
        }
        if !at.is_empty() {
            flows.push(format!("in {flow}, {}", at.join("; ")));
        }
    }
    if flows.is_empty() {
        return None;
    }
    let seeds = split
        .cells
        .values()
        .filter_map(|c| c.get("total").and_then(|p| p.odd).map(|s| s.n))
        .max()
        .unwrap_or(0);
    Some(format!(
        " What carries it, from the stress split by source (docs/results/sources.md; `{db}`, N = {}, up to {seeds} seeds, each run averaged over its detected steady state): {}. The contact fabric's rotation is no explanation of its own: where normal contact forces dominate, the contact part of λ is −Σ r|F_n|(nn:Ĝ)/(2ṡV), so the odd parts of λ and of F:Ĝ have opposite signs by construction.",
        split.particles,
        flows.join(". And ")
    ))
}

/// The odd part's sign at every setting of the sensitivity campaign (`""` without it).
fn sign_by_parameter(cx: &Context<'_>) -> String {
    let Some((db, s)) = cx.data.sensitivity.as_ref() else {
        return String::new();
    };
    let mut odd = Vec::new();
    for (phi, settings) in &s.cells {
        for setting in settings.keys() {
            if let Some(o) = s.parity(*phi, setting).and_then(|p| p.odd) {
                odd.push(o);
            }
        }
    }
    if odd.is_empty() {
        return String::new();
    }
    let negative = odd.iter().filter(|o| o.mean < 0.0).count();
    let with_error = odd.iter().filter(|o| o.se.is_some()).count();
    let resolved = odd
        .iter()
        .filter(|o| matches!(crate::sensitivity::page::sign(o), "+" | "−"))
        .count();
    let lo = odd.iter().map(|o| o.mean).fold(f64::INFINITY, f64::min);
    let hi = odd.iter().map(|o| o.mean).fold(f64::NEG_INFINITY, f64::max);
    format!(
        " Its sign against the parameters the paper fixes loosely (docs/results/sensitivity.md; `{db}`, shear, {} of {} jobs done): the odd part of λ/η is negative at {negative} of {} (φ, setting) points with both ratchets (k_n from ⅓ to 10 times the table's, k_t/k_n 0.25 to 1, δ 1e-2 to 1e-4, μ_lock 1 and ∞), between {} and {}; of the {with_error} with two or more seeds of each ratchet, {resolved} are resolved from zero at 95 % (Student t).",
        s.done,
        s.jobs,
        odd.len(),
        num(lo),
        num(hi)
    )
}
