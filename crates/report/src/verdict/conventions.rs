//! The section on the conventions the paper leaves open: how each verdict depends on the
//! orientation of e_con, on which ratchet is I, and on the fraction "≈" allows.

use std::fmt::Write as _;

use super::groups::failing_groups;
use super::why::Context;
use super::{Judged, Verdict, classify};
use crate::trends::checks::APPROX_FRACTION;
use crate::trends::margin::{Comparison, Outcome};
use crate::trends::stats::{ALPHA, t_quantile_upper};

/// The section on conventions.
pub(super) fn conventions(s: &mut String, cx: &Context<'_>) {
    let main = cx.main;
    let _ = writeln!(
        s,
        "## Conventions the paper leaves open\n\n**Orientation of e_con and which ratchet is I.** The paper's formulas fit e_con = e_ext turned by −90° (this project's choice) and its extension θ trend fits +90°; nor does it say which ratchet is I (docs/physics.md §7). Reversing e_con reverses λ, λ/η and θ; relabelling swaps the ratchets. The main campaign under each:\n"
    );
    let _ = write!(s, "| # |");
    for (c, _) in &main.by_convention {
        let _ = write!(s, " {} |", c.label());
    }
    let _ = writeln!(s, "\n|---|---|---|---|---|");
    for n in 1..=8u8 {
        let _ = write!(s, "| {n} |");
        for k in 0..main.by_convention.len() {
            let _ = write!(s, " {} |", classify(main.trend(k, n)));
        }
        let _ = writeln!(s);
    }
    let _ = writeln!(s);
    let all: Vec<&Judged> = std::iter::once(main)
        .chain(cx.rules.iter().map(|(_, j)| j))
        .collect();
    let same: Vec<u8> = (1..=8u8)
        .filter(|&n| {
            all.iter().all(|j| {
                (0..j.by_convention.len())
                    .all(|k| classify(j.trend(k, n)) == classify(j.trend(0, n)))
            })
        })
        .collect();
    let joined = |v: &[u8]| v.iter().map(u8::to_string).collect::<Vec<_>>().join(", ");
    let differ: Vec<u8> = (1..=8u8).filter(|n| !same.contains(n)).collect();
    let _ = writeln!(
        s,
        "- The verdict is the same under all four conventions, for the main campaign and every rule, for statements {}{}.",
        if same.is_empty() {
            "none".into()
        } else {
            joined(&same)
        },
        if differ.is_empty() {
            String::new()
        } else {
            format!("; it depends on them for {}", joined(&differ))
        }
    );
    convention_moves(s, main);
    for t in &main.by_convention[0].1 {
        if let Some(note) = &t.note {
            let _ = writeln!(s, "- Statement {}: {note}.", t.number);
        }
    }
    approx_fraction(s, main);
    let _ = writeln!(
        s,
        "\n**Factor 2 in Ψ1 and λ/η.** The paper writes Ψ1 = sgn(γ̇)λ and λ/η ≡ N1/σxy; this project has Ψ1 = 2 sgn(ṡ)λ and λ/η = N1/(2σxy) (docs/physics.md §5). A common factor changes no verdict: every comparison sets a quantity against the same quantity of another model, against zero, or as a ratio.\n\n**Even and odd parts.** The paper defines them by the sign of the rate and plots them by chirality, ½(I ± II) at ṡ > 0 (docs/physics.md §5.1), which is what this page uses. Read by the rate in extension, where a 90° rotation maps +ṡ onto −ṡ, the odd part vanishes identically and statement 8 would have no odd part to grow."
    );
}

/// For each statement, how the convention moves which comparison fails in the main
/// campaign.
fn convention_moves(s: &mut String, main: &Judged) {
    for n in 1..=8u8 {
        let labels = |k: usize| -> Vec<String> {
            failing_groups(&main.trend(k, n).comparisons)
                .into_iter()
                .map(|(l, _)| format!("`{l}`"))
                .collect()
        };
        let ours = labels(0);
        let moves: Vec<String> = (1..main.by_convention.len())
            .filter_map(|k| {
                let other = labels(k);
                let new: Vec<&str> = other
                    .iter()
                    .filter(|l| !ours.contains(l))
                    .map(String::as_str)
                    .collect();
                let gone: Vec<&str> = ours
                    .iter()
                    .filter(|l| !other.contains(l))
                    .map(String::as_str)
                    .collect();
                (!new.is_empty() || !gone.is_empty()).then(|| {
                    let mut m = format!("with {}", main.by_convention[k].0.label());
                    if !new.is_empty() {
                        let _ = write!(m, " {} fail", new.join(", "));
                    }
                    if !gone.is_empty() {
                        let _ = write!(
                            m,
                            "{}{} hold",
                            if new.is_empty() { " " } else { " and " },
                            gone.join(", ")
                        );
                    }
                    m
                })
            })
            .collect();
        if !moves.is_empty() {
            let _ = writeln!(
                s,
                "- Statement {n}: the convention moves which comparison fails in the main campaign: {}.",
                moves.join("; ")
            );
        }
    }
}

/// How the verdicts whose only failures are "≈" comparisons depend on the fraction "≈"
/// allows.
fn approx_fraction(s: &mut String, main: &Judged) {
    let _ = writeln!(
        s,
        "\n**What \"≈\" and \"near zero\" mean.** The paper gives no tolerance. This project reads them as |x| < f·|reference| with f = {APPROX_FRACTION}, shown at 5 % one-sided: the margin (f|reference| − |x|)/(σ_x + f σ_reference) beyond t₀.₉₅ on its degrees of freedom.\n"
    );
    for n in 1..=8u8 {
        let (v, k) = main.best(n);
        if v == Verdict::Pass {
            continue;
        }
        let t = main.trend(k, n);
        let failing: Vec<&Comparison> = t
            .comparisons
            .iter()
            .filter(|c| matches!(c.outcome(), Outcome::Contradicted | Outcome::Unresolved))
            .collect();
        if failing.is_empty()
            || !failing
                .iter()
                .all(|c| c.fraction_of_reference().is_some() && c.label.contains('≈'))
        {
            continue;
        }
        let needed: Option<f64> = failing
            .iter()
            .map(|c| {
                let (x, (_, r)) = (c.subject.1, c.reference.as_ref()?);
                let t = t_quantile_upper(ALPHA, c.dof);
                (r.mean.abs() > t * r.se)
                    .then(|| (x.mean.abs() + t * x.se) / (r.mean.abs() - t * r.se))
            })
            .try_fold(0.0f64, |acc, f| f.map(|f| acc.max(f)));
        let _ = writeln!(
            s,
            "- Statement {n} falls short only on \"≈\" comparisons: {}.",
            match needed {
                Some(f) => format!(
                    "it would pass in the main campaign if \"≈\" allowed up to {f:.2} of the reference"
                ),
                None =>
                    "no tolerance would make it pass, because a reference is not resolved from zero at 5 %"
                        .into(),
            }
        );
    }
}
