//! Where two of the paper's statements together imply the negation of a third (docs/physics.md
//! §7), with the numbers, and its sign statements as findings with the convention they
//! assume.

use std::fmt::Write as _;

use oddflow_runner::Flow;

use super::why::Context;
use crate::data::Quantity;
use crate::format::phi as fmt_phi;
use crate::trends::checks::{Ledger, Val};

/// "negative" / "positive" when the sign is shown ([`Val::sign_shown`]), "neither"
/// otherwise.
fn sign_word(v: Val) -> &'static str {
    if v.exact || v.se == 0.0 {
        return "exact";
    }
    if !v.sign_shown() {
        "neither"
    } else if v.mean > 0.0 {
        "positive"
    } else {
        "negative"
    }
}

/// The section.
pub(super) fn collisions(s: &mut String, cx: &Context<'_>) {
    let agg = &cx.data.main_aggregates;
    let mut l = Ledger::new(agg);
    let dilute: Vec<f64> = agg
        .phis(Flow::Shear)
        .into_iter()
        .filter(|&p| p <= 0.5 + 1e-9)
        .collect();
    let _ = writeln!(
        s,
        "## What the statements imply together\n\n**Statements 1 and 3 against statement 4 at φ ≤ 0.5.** Statement 1 has ratchet I behave as smooth particles and ratchet II as gear-like ones there; statement 3 has smooth λ/η clearly negative and gear-like λ/η near zero. Together they put the odd part ½(I − II) of λ/η at about ½(λ/η_smooth − λ/η_gear), which is negative; statement 4 asks it to be positive for φ ≤ 0.65. Reversing e_con reverses every λ and so statement 3's smooth sign; relabelling the ratchets breaks statement 1's pairing: no convention reconciles the three. The main campaign (ṡ > 0, odd = ½(I − II), I = `ratchet-cw`; a sign is named where it is shown at 5 % one-sided):\n"
    );
    let _ = writeln!(
        s,
        "| φ | λ/η smooth | λ/η gear | ½(smooth − gear) | λ/η ratchet I | λ/η ratchet II | odd part, measured | sign measured |\n|---|---|---|---|---|---|---|---|"
    );
    for &phi in &dilute {
        let Some([sm, g, i, ii]) = l.models(Flow::Shear, phi, Quantity::LambdaOverEta) else {
            continue;
        };
        let implied = sm.sub(g).scale(0.5);
        let Some((_, odd)) = l.chirality(Flow::Shear, phi, Quantity::LambdaOverEta) else {
            continue;
        };
        let _ = writeln!(
            s,
            "| {} | {sm} | {g} | {implied} ({}) | {i} | {ii} | {odd} | {} |",
            fmt_phi(phi),
            sign_word(implied),
            sign_word(odd)
        );
    }
    sign_findings(s, &mut l);
}

/// The odd parts' signs under this project's convention.
fn sign_findings(s: &mut String, l: &mut Ledger<'_>) {
    let agg = l.aggregates();
    let _ = writeln!(
        s,
        "\n**Sign findings.** The paper's sign statements (4 and 7, and 8's growth) depend on the orientation of e_con and on which ratchet is I. Under this project's convention (e_con = e_ext turned by −90°, ratchet I = `ratchet-cw`, χ = +1; docs/physics.md §5.1 and §7) the measured odd parts are, with their sign where it is shown at 5 % one-sided (\"exact\" where the ratchet II jobs are mirror images of ratchet I's, so that the part is fixed by symmetry):\n"
    );
    let _ = writeln!(
        s,
        "| φ | shear: odd λ/η | extension: odd λ/(2η0) | extension: odd θ |\n|---|---|---|---|"
    );
    let mut phis = agg.phis(Flow::Shear);
    for p in agg.phis(Flow::Extension) {
        if !phis.iter().any(|&q| (q - p).abs() < 1e-9) {
            phis.push(p);
        }
    }
    phis.sort_by(f64::total_cmp);
    let mut counts = [[0usize; 3]; 3];
    for &phi in &phis {
        let cells: Vec<String> = [
            (Flow::Shear, Quantity::LambdaOverEta),
            (Flow::Extension, Quantity::LambdaHalf),
            (Flow::Extension, Quantity::Theta),
        ]
        .iter()
        .enumerate()
        .map(|(k, &(flow, q))| match l.chirality(flow, phi, q) {
            Some((_, odd)) => {
                let w = sign_word(odd);
                match w {
                    "negative" => counts[k][0] += 1,
                    "positive" => counts[k][1] += 1,
                    _ => counts[k][2] += 1,
                }
                format!("{odd} ({w})")
            }
            None => "–".into(),
        })
        .collect();
        let _ = writeln!(s, "| {} | {} |", fmt_phi(phi), cells.join(" | "));
    }
    let names = ["shear odd λ/η", "extension odd λ/(2η0)", "extension odd θ"];
    let summary: Vec<String> = names
        .iter()
        .zip(counts)
        .map(|(n, [neg, pos, other])| {
            format!("{n}: negative at {neg}, positive at {pos}, neither shown at {other} φ")
        })
        .collect();
    let _ = writeln!(
        s,
        "\n{}. These are findings under the stated convention, not tests of the paper: its text fixes neither the orientation nor the labelling consistently (see the last section).\n",
        summary.join("; ")
    );
}
