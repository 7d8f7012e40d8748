//! Trends 6–8: planar extension at positive rate (docs/physics.md §7 items 6–8, the paper's
//! Fig. 4).

use oddflow_runner::Flow;

use super::checks::{Ledger, Val};
use super::{Spec, TrendInput, TrendResult, finish};
use crate::data::Quantity;
use crate::format::num;

fn ctx(phi: f64) -> String {
    format!("φ={phi}")
}

/// Trend 6: Z and η of the ratchets in extension.
pub(super) fn contact_number_and_viscosity(inp: &TrendInput<'_>) -> TrendResult {
    let spec = Spec {
        number: 6,
        title: "extension: Z and η/η0 of the ratchets (Figs. 4a, 4b)",
        claim: "extension: Z and η of the two ratchets alike, between smooth and gear",
        criterion: "Every φ, for Z and for η: |q_I − q_II| ≈ 0 compared with |q_gear − q_smooth|, and each ratchet \
                    strictly between smooth and gear.",
    };
    let mut l = Ledger::new(inp.aggregates);
    for phi in l.select(&inp.extension_phi, |_| true, "any extension φ") {
        for (q, sym) in [(Quantity::Z, "Z"), (Quantity::Eta, "η")] {
            let Some([s, g, i, ii]) = l.models(Flow::Extension, phi, q) else {
                continue;
            };
            let c = ctx(phi);
            let name = |m: &str| format!("{sym}({m})");
            l.small(
                &c,
                (&format!("{sym}(I) − {sym}(II)"), i.sub(ii)),
                (&format!("{sym}(gear) − {sym}(smooth)"), g.sub(s)),
            );
            l.between(
                &c,
                (&name("ratchet I"), i),
                (&name("smooth"), s),
                (&name("gear"), g),
            );
            l.between(
                &c,
                (&name("ratchet II"), ii),
                (&name("smooth"), s),
                (&name("gear"), g),
            );
        }
    }
    finish(spec, l, None)
}

/// The chirality-odd part at the densest grid point: the scale "≈ 0" is measured against.
fn odd_at_top(l: &mut Ledger<'_>, grid: &[f64], q: Quantity) -> Option<(f64, Val)> {
    let top = *grid.last()?;
    l.chirality(Flow::Extension, top, q)
        .map(|(_, odd)| (top, odd))
}

/// Which way ratchet I turns, in this project's sign convention.
fn sign_note(what: &str, top: f64, odd: Val) -> String {
    let dir = if odd.mean > 0.0 {
        "positive: ratchet I rises and ratchet II falls with φ, as the paper states"
    } else {
        "negative: ratchet I falls and ratchet II rises with φ; with e_con = e_ext turned by −90° (docs/physics.md §5) \
         this project's sign is the opposite of the paper's wording, which does not fix e_con"
    };
    format!(
        "sign convention: the chirality-odd part of {what} at φ={top} is {} ({dir})",
        num(odd.mean)
    )
}

/// Trend 7: reorientation angle in extension.
pub(super) fn angle(inp: &TrendInput<'_>) -> TrendResult {
    let spec = Spec {
        number: 7,
        title: "extension: reorientation angle θ (Fig. 4c)",
        claim: "extension: θ ≈ 0 for smooth and gear; ratchet I rises and ratchet II falls with φ (the trend holds \
                when θ_I = −θ_II within errors and |θ| grows with φ)",
        criterion: "odd = ½(θ_I − θ_II). Every φ: θ(smooth) and θ(gear) ≈ 0 compared with odd at the densest φ; \
                    θ_I = −θ_II (not contradicted). |odd| grows with φ (larger at the densest than at the most dilute \
                    point, shown, and no drop between neighbours contradicted). The sign is reported, not checked.",
    };
    let mut l = Ledger::new(inp.aggregates);
    let grid = l.select(&inp.extension_phi, |_| true, "any extension φ");
    let scale = odd_at_top(&mut l, &grid, Quantity::Theta);
    let mut series = Vec::new();
    for &phi in &grid {
        let Some([s, g, i, ii]) = l.models(Flow::Extension, phi, Quantity::Theta) else {
            continue;
        };
        let c = ctx(phi);
        if let Some((top, odd)) = scale {
            let name = format!("odd(θ) at φ={top}");
            l.small(&c, ("θ(smooth)", s), (&name, odd));
            l.small(&c, ("θ(gear)", g), (&name, odd));
        }
        l.agree(&c, ("θ(ratchet I)", i), ("−θ(ratchet II)", ii.scale(-1.0)));
        if let Some((_, odd)) = l.chirality(Flow::Extension, phi, Quantity::Theta) {
            series.push((phi, odd));
        }
    }
    l.grows("|odd(θ)|", &series);
    let note = scale.map(|(top, odd)| sign_note("θ", top, odd));
    finish(spec, l, note)
}

/// Trend 8: chirality parts of λ/(2η0) in extension.
pub(super) fn lambda_parity(inp: &TrendInput<'_>) -> TrendResult {
    let spec = Spec {
        number: 8,
        title: "extension: chirality-even and -odd parts of λ/(2η0) (Fig. 4d)",
        claim: "extension: λ/(2η0) chirality-even part ≈ 0, odd part grows with φ",
        criterion: "even = ½(I + II), odd = ½(I − II) of λ/(2η0) at +rate. Every φ: even ≈ 0 compared with odd at \
                    the densest φ. |odd| grows with φ (larger at the densest than at the most dilute point, shown, \
                    and no drop between neighbours contradicted). The sign is reported, not checked.",
    };
    let mut l = Ledger::new(inp.aggregates);
    let grid = l.select(&inp.extension_phi, |_| true, "any extension φ");
    let scale = odd_at_top(&mut l, &grid, Quantity::LambdaHalf);
    let mut series = Vec::new();
    for &phi in &grid {
        let Some((even, odd)) = l.chirality(Flow::Extension, phi, Quantity::LambdaHalf) else {
            continue;
        };
        if let Some((top, s)) = scale {
            l.small(
                &ctx(phi),
                ("even(λ/(2η0))", even),
                (&format!("odd at φ={top}"), s),
            );
        }
        series.push((phi, odd));
    }
    l.grows("|odd(λ/(2η0))|", &series);
    let note = scale.map(|(top, odd)| sign_note("λ/(2η0)", top, odd));
    finish(spec, l, note)
}
