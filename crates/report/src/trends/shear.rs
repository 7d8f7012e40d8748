//! Trends 1–5: simple shear at positive rate (docs/physics.md §7 items 1–5, the paper's
//! Figs. 2a and 3).

use oddflow_runner::{Flow, Model};

use super::checks::{Ledger, PHI_EPS, Val};
use super::{Spec, TrendInput, TrendResult, finish};
use crate::data::Quantity;

/// Largest φ of the dilute regime (Z < 1, two-body collisions).
const DILUTE_MAX: f64 = 0.5;
/// Smallest φ of the dense regime (Z > 1, multi-particle contacts).
const DENSE_MIN: f64 = 0.6;
/// Largest φ at which gear-like particles still have λ/η ≈ 0 (the text: "up to ≈ 0.7").
const GEAR_FLAT_MAX: f64 = 0.65;
/// Largest φ where the chirality-odd part of λ/η is positive.
const ODD_POSITIVE_MAX: f64 = 0.65;
/// Where the chirality-odd part of λ/η changes sign.
const CROSSING_PHI: f64 = 0.7;
/// The densest grid point of the paper, near frictional jamming of gear-like particles.
const JAMMING_PHI: f64 = 0.75;
/// Largest φ where the ratchets' even Ψ1 is like that of smooth particles.
const PSI_LIKE_MAX: f64 = 0.6;
/// Smallest φ where it is smaller.
const PSI_SMALLER_MIN: f64 = 0.65;
/// "Rises sharply": the last slope exceeds this multiple of every earlier one.
const SHARP_FACTOR: f64 = 2.0;

/// Display names of `Model::ALL`.
const NAMES: [&str; 4] = ["smooth", "gear", "ratchet I", "ratchet II"];

fn ctx(phi: f64) -> String {
    format!("φ={phi}")
}

/// Trend 1: contact number in shear.
pub(super) fn contact_number(inp: &TrendInput<'_>) -> TrendResult {
    let spec = Spec {
        number: 1,
        title: "shear: contact number Z (Fig. 2a)",
        claim: "shear, φ ≤ 0.5: Z < 1; ratchet I ≈ smooth, ratchet II ≈ gear; φ ≥ 0.6: Z > 1 and the two \
                ratchets coincide between smooth and gear",
        criterion: "φ ≤ 0.5: Z < 1 for all four models; |Z_I − Z_smooth| and |Z_II − Z_gear| ≈ 0 compared \
                    with |Z_gear − Z_smooth|. φ ≥ 0.6: Z > 1 for all; |Z_I − Z_II| ≈ 0 compared with \
                    |Z_gear − Z_smooth|; each ratchet strictly between smooth and gear.",
    };
    let mut l = Ledger::new(inp.aggregates);
    let grid = &inp.shear_phi;
    for phi in l.select(grid, |p| p <= DILUTE_MAX + PHI_EPS, "shear φ ≤ 0.5") {
        let Some([s, g, i, ii]) = l.models(Flow::Shear, phi, Quantity::Z) else {
            continue;
        };
        let c = ctx(phi);
        for (name, v) in NAMES.iter().zip([s, g, i, ii]) {
            l.below(&c, &format!("Z({name})"), v, 1.0);
        }
        let gap = ("Z(gear) − Z(smooth)", g.sub(s));
        l.small(&c, ("Z(ratchet I) − Z(smooth)", i.sub(s)), gap);
        l.small(&c, ("Z(ratchet II) − Z(gear)", ii.sub(g)), gap);
    }
    for phi in l.select(grid, |p| p >= DENSE_MIN - PHI_EPS, "shear φ ≥ 0.6") {
        let Some([s, g, i, ii]) = l.models(Flow::Shear, phi, Quantity::Z) else {
            continue;
        };
        let c = ctx(phi);
        for (name, v) in NAMES.iter().zip([s, g, i, ii]) {
            l.above(&c, &format!("Z({name})"), v, 1.0);
        }
        l.small(
            &c,
            ("Z(ratchet I) − Z(ratchet II)", i.sub(ii)),
            ("Z(gear) − Z(smooth)", g.sub(s)),
        );
        l.between(&c, ("Z(ratchet I)", i), ("Z(smooth)", s), ("Z(gear)", g));
        l.between(&c, ("Z(ratchet II)", ii), ("Z(smooth)", s), ("Z(gear)", g));
    }
    finish(spec, l, None)
}

/// Trend 2: shear viscosity.
pub(super) fn viscosity(inp: &TrendInput<'_>) -> TrendResult {
    let spec = Spec {
        number: 2,
        title: "shear: viscosity η/η0 (Fig. 3a)",
        claim: "shear viscosity: ratchets between smooth and gear; gear rises sharply at φ = 0.75",
        criterion: "φ ≥ 0.6: each ratchet strictly between smooth and gear. φ < 0.6, where ratchet I ≈ smooth and \
                    ratchet II ≈ gear (trend 1), strict betweenness is not expected: there each ratchet must not lie \
                    outside [smooth, gear] (not contradicted). Sharp rise: the gear slope dη/dφ into φ = 0.75 exceeds \
                    2× every earlier gear slope and the slope of every other model into φ = 0.75.",
    };
    let mut l = Ledger::new(inp.aggregates);
    let grid = &inp.shear_phi;
    for phi in l.select(grid, |_| true, "any shear φ") {
        let Some([s, g, i, ii]) = l.models(Flow::Shear, phi, Quantity::Eta) else {
            continue;
        };
        let c = ctx(phi);
        for (name, v) in [("η(ratchet I)", i), ("η(ratchet II)", ii)] {
            if phi >= DENSE_MIN - PHI_EPS {
                l.between(&c, (name, v), ("η(smooth)", s), ("η(gear)", g));
            } else {
                l.not_outside(&c, (name, v), ("η(smooth)", s), ("η(gear)", g));
            }
        }
    }
    sharp_rise(&mut l, grid);
    finish(spec, l, None)
}

/// Slope of `model`'s η between two grid points.
fn slope(l: &mut Ledger<'_>, model: Model, a: f64, b: f64) -> Option<Val> {
    let va = l.point(Flow::Shear, model, a, Quantity::Eta);
    let vb = l.point(Flow::Shear, model, b, Quantity::Eta);
    Some(vb?.sub(va?).scale(1.0 / (b - a)))
}

fn sharp_rise(l: &mut Ledger<'_>, grid: &[f64]) {
    let Some(top) = l.at(grid, JAMMING_PHI, Flow::Shear) else {
        return;
    };
    let below: Vec<f64> = grid
        .iter()
        .copied()
        .filter(|&p| p < top - PHI_EPS)
        .collect();
    if below.len() < 2 {
        l.missing
            .push("shear: fewer than two grid points below φ = 0.75 (no earlier slope)".into());
        return;
    }
    let prev = below[below.len() - 1];
    let Some(last) = slope(l, Model::Gear, prev, top) else {
        return;
    };
    let c = format!("gear slope φ={prev}→{top}");
    for w in below.windows(2) {
        if let Some(s) = slope(l, Model::Gear, w[0], w[1]) {
            let name = format!("{SHARP_FACTOR}× gear slope φ={}→{}", w[0], w[1]);
            l.greater(&c, ("dη/dφ", last), (&name, s.scale(SHARP_FACTOR)));
        }
    }
    for (model, name) in [
        (Model::Smooth, "smooth"),
        (Model::RatchetCw, "ratchet I"),
        (Model::RatchetCcw, "ratchet II"),
    ] {
        if let Some(s) = slope(l, model, prev, top) {
            l.greater(&c, ("dη/dφ", last), (&format!("{name} slope"), s));
        }
    }
}

/// Trend 3: λ/η and θ of smooth, gear-like and ratchet particles.
pub(super) fn normal_stress_ratio(inp: &TrendInput<'_>) -> TrendResult {
    let spec = Spec {
        number: 3,
        title: "shear: λ/η and θ (Fig. 3b)",
        claim: "λ/η and θ: clearly negative for smooth particles, near zero for gear-like ones up to φ ≈ 0.7 and \
                turning positive near frictional jamming; ratchets I and II differ from each other",
        criterion: "Every φ: λ/η < 0 and θ < 0 for smooth. φ ≤ 0.65: λ/η(gear) ≈ 0 compared with \
                    λ/η(smooth). φ = 0.75: λ/η(gear) > 0. Every φ except 0.7 (where trend 4 has their \
                    difference vanish): |λ/η(I) − λ/η(II)| > 0.",
    };
    let mut l = Ledger::new(inp.aggregates);
    let grid = &inp.shear_phi;
    for phi in l.select(grid, |_| true, "any shear φ") {
        let c = ctx(phi);
        if let Some(s) = l.point(Flow::Shear, Model::Smooth, phi, Quantity::LambdaOverEta) {
            l.below(&c, "λ/η(smooth)", s, 0.0);
            if phi <= GEAR_FLAT_MAX + PHI_EPS {
                if let Some(g) = l.point(Flow::Shear, Model::Gear, phi, Quantity::LambdaOverEta) {
                    l.small(&c, ("λ/η(gear)", g), ("λ/η(smooth)", s));
                }
            }
        }
        if let Some(t) = l.point(Flow::Shear, Model::Smooth, phi, Quantity::Theta) {
            l.below(&c, "θ(smooth)", t, 0.0);
        }
        if (phi - CROSSING_PHI).abs() > PHI_EPS {
            if let Some((_, odd)) = l.chirality(Flow::Shear, phi, Quantity::LambdaOverEta) {
                l.above(&c, "|λ/η(I) − λ/η(II)|", odd.scale(2.0).abs(), 0.0);
            }
        }
    }
    if let Some(top) = l.at(grid, JAMMING_PHI, Flow::Shear) {
        if let Some(g) = l.point(Flow::Shear, Model::Gear, top, Quantity::LambdaOverEta) {
            l.above(&ctx(top), "λ/η(gear)", g, 0.0);
        }
    }
    finish(spec, l, None)
}

/// Trend 4: chirality parts of λ/η.
pub(super) fn ratio_parity(inp: &TrendInput<'_>) -> TrendResult {
    let spec = Spec {
        number: 4,
        title: "shear: chirality-even and -odd parts of λ/η (Fig. 3c)",
        claim: "λ/η chirality-even part negative; odd part > 0 for φ ≤ 0.65, < 0 for φ ≥ 0.7, ≈ 0 near 0.7",
        criterion: "even = ½(I + II), odd = ½(I − II) at +rate. Every φ: even < 0. φ ≤ 0.65: odd > 0. \
                    φ > 0.7: odd < 0. At φ = 0.7 (the crossing): odd not positive (not contradicted), and |odd| \
                    smaller than at both neighbouring grid points. Inequalities are shown at 5 % one-sided.",
    };
    let mut l = Ledger::new(inp.aggregates);
    let grid = &inp.shear_phi;
    for phi in l.select(grid, |_| true, "any shear φ") {
        let Some((even, odd)) = l.chirality(Flow::Shear, phi, Quantity::LambdaOverEta) else {
            continue;
        };
        let c = ctx(phi);
        l.below(&c, "even(λ/η)", even, 0.0);
        if phi <= ODD_POSITIVE_MAX + PHI_EPS {
            l.above(&c, "odd(λ/η)", odd, 0.0);
        } else if phi > CROSSING_PHI + PHI_EPS {
            l.below(&c, "odd(λ/η)", odd, 0.0);
        }
    }
    crossing(&mut l, grid);
    finish(spec, l, None)
}

fn crossing(l: &mut Ledger<'_>, grid: &[f64]) {
    let Some(mid) = l.at(grid, CROSSING_PHI, Flow::Shear) else {
        return;
    };
    let before = grid.iter().copied().filter(|&p| p < mid - PHI_EPS).last();
    let after = grid.iter().copied().find(|&p| p > mid + PHI_EPS);
    let (Some(before), Some(after)) = (before, after) else {
        l.missing
            .push("shear: no grid point on both sides of φ = 0.7".into());
        return;
    };
    let Some((_, odd)) = l.chirality(Flow::Shear, mid, Quantity::LambdaOverEta) else {
        return;
    };
    let c = ctx(mid);
    l.not_positive(&c, "odd(λ/η)", odd);
    for p in [before, after] {
        if let Some((_, o)) = l.chirality(Flow::Shear, p, Quantity::LambdaOverEta) {
            l.greater(
                &c,
                (&format!("|odd|(φ={p})"), o.abs()),
                ("|odd|(φ=0.7)", odd.abs()),
            );
        }
    }
}

/// Trend 5: chirality-even part of Ψ1/(2η0) against smooth particles.
pub(super) fn psi1_even(inp: &TrendInput<'_>) -> TrendResult {
    let spec = Spec {
        number: 5,
        title: "shear: chirality-even part of Ψ1/(2η0) (Fig. 3d)",
        claim: "Ψ1/(2η0): ratchets' even part like smooth for φ ≤ 0.6, smaller for φ ≥ 0.65",
        criterion: "even = ½(Ψ1_I + Ψ1_II)/(2η0) at +rate. φ ≤ 0.6: even − Ψ1(smooth) ≈ 0 compared with Ψ1(smooth). \
                    φ ≥ 0.65: |even| smaller than |Ψ1(smooth)|, shown (\"smaller\" read as smaller in magnitude: \
                    Ψ1 of smooth particles is negative and the ratchets lie towards the gear-like value ≈ 0).",
    };
    let mut l = Ledger::new(inp.aggregates);
    for phi in l.select(&inp.shear_phi, |_| true, "any shear φ") {
        let s = l.point(Flow::Shear, Model::Smooth, phi, Quantity::Psi1Half);
        let parts = l.chirality(Flow::Shear, phi, Quantity::Psi1Half);
        let (Some(s), Some((even, _))) = (s, parts) else {
            continue;
        };
        let c = ctx(phi);
        if phi <= PSI_LIKE_MAX + PHI_EPS {
            l.small(
                &c,
                ("even − Ψ1/(2η0)(smooth)", even.sub(s)),
                ("Ψ1/(2η0)(smooth)", s),
            );
        } else if phi >= PSI_SMALLER_MIN - PHI_EPS {
            l.greater(&c, ("|Ψ1/(2η0)(smooth)|", s.abs()), ("|even|", even.abs()));
        }
    }
    finish(spec, l, None)
}
