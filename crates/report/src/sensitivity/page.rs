//! The markdown of the sensitivity page.

use std::fmt::Write as _;

use oddflow_runner::Model;

use super::{Cell, MODELS, Sensitivity, Stat};
use crate::format::{num, pm};

/// Two-sided 95 % quantiles of Student's t for 1 … 10 degrees of freedom.
const T95: [f64; 10] = [
    12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306, 2.262, 2.228,
];

/// The 95 % two-sided quantile of Student's t for `n` seeds (n − 1 degrees of freedom;
/// the normal's 1.96 beyond the table).
pub fn t95(n: usize) -> Option<f64> {
    match n {
        0 | 1 => None,
        n if n - 1 <= T95.len() => Some(T95[n - 2]),
        _ => Some(1.96),
    }
}

/// The sign of a mean at 95 % (Student t for its seeds): `+`, `−`, or `0` when the interval
/// holds zero; `?` without an error.
pub fn sign(s: &Stat) -> &'static str {
    match (s.t(), t95(s.n)) {
        (Some(t), Some(c)) if t > c => "+",
        (Some(t), Some(c)) if t < -c => "−",
        (Some(_), Some(_)) => "0",
        _ => "?",
    }
}

/// The axis of a setting label, its value and how the page names it; the baseline ("")
/// first, then k_n, k_t/k_n, δ and μ_lock, each by value.
fn setting(label: &str) -> (usize, f64, String) {
    if label.is_empty() {
        return (0, 0.0, "baseline".into());
    }
    let (key, value) = label.split_once('=').unwrap_or((label, ""));
    let v: f64 = value.parse().unwrap_or(f64::NAN);
    match key {
        "kn_scale" => (1, v, format!("k_n × {}", fraction(v))),
        "kt_over_kn" => (2, v, format!("k_t/k_n = {v}")),
        "delta" => (3, -v, format!("δ = {v:e}")),
        "mu_lock" => (4, v, format!("μ_lock = {v}")),
        _ => (5, 0.0, label.to_owned()),
    }
}

fn fraction(v: f64) -> String {
    if (v * 3.0 - 1.0).abs() < 1e-6 {
        "1/3".into()
    } else {
        format!("{v}")
    }
}

fn ordered<'a>(labels: impl Iterator<Item = &'a String>) -> Vec<&'a String> {
    let mut v: Vec<&String> = labels.collect();
    v.sort_by(|a, b| {
        let (x, y) = (setting(a), setting(b));
        x.0.cmp(&y.0).then(x.1.total_cmp(&y.1))
    });
    v
}

fn stat(s: Option<Stat>) -> String {
    s.map_or_else(|| "–".into(), |s| pm(s.mean, s.se))
}

fn with_n(c: Option<&Cell>) -> String {
    match c {
        None => "–".into(),
        Some(c) => {
            let mut t = stat(c.lambda_over_eta);
            if let Some(s) = c.lambda_over_eta {
                let _ = write!(t, " ({})", s.n);
            }
            if c.unsteady > 0 {
                let _ = write!(t, " [{} not steady]", c.unsteady);
            }
            t
        }
    }
}

fn phi_of(k: i64) -> String {
    format!("{}", k as f64 / 1000.0)
}

/// The whole page.
pub fn page(s: &Sensitivity, db: &str, campaign: &str) -> String {
    let mut p = String::new();
    let _ = writeln!(
        p,
        "# Where the paper's sign change sits: k_n, k_t/k_n, δ and μ_lock (generated)\n\n\
         Made by `oddflow report --sensitivity --db {db}` from campaign `{campaign}` \
         (`campaigns/sensitivity.toml`): shear at rate +1, N = 500, φ = {}, one parameter at a \
         time about the baseline (the stiffness table's k_n and its k_t/k_n = 0.5, δ = 1e-3, \
         μ_lock = ∞). Numerics revision {}; builds: {}.\n",
        s.cells
            .keys()
            .map(|k| phi_of(*k))
            .collect::<Vec<_>>()
            .join(", "),
        s.revision,
        if s.builds.is_empty() {
            "none".into()
        } else {
            s.builds.join(", ")
        },
    );
    if s.done < s.jobs {
        let _ = writeln!(
            p,
            "**Partial: {} of {} jobs finished.** The campaign claims the lowest seeds first, so \
             every setting has its first seeds; the numbers below are over the seeds finished \
             (their count in brackets) and will change as the rest come in. Resume with \
             `cargo xtask campaign campaigns/sensitivity.toml --db \
             docs/results/sensitivity/sensitivity.sqlite`, then regenerate this page.\n",
            s.done, s.jobs
        );
    } else {
        let _ = writeln!(p, "All {} jobs finished.\n", s.jobs);
    }
    p.push_str(
        "Each run's production window is detected from its own series (docs/physics.md §5.2); \
         runs that are not steady are counted and left out. Errors are standard errors over \
         seeds; the chirality parts ½(I ± II) combine the two ratchets' errors. A sign is \
         called at 95 % with Student's t for the seeds (n − 1 degrees of freedom, the fewer \
         of the two ratchets'): `+` or `−`, `0` when the interval holds zero. The odd part \
         is split by where the stress comes from (docs/physics.md §4.1): each source's \
         contribution to λ/η, so the sources sum to the total.\n\n",
    );
    tables(&mut p, s);
    signs(&mut p, s);
    jump(&mut p, s);
    p
}

fn tables(p: &mut String, s: &Sensitivity) {
    for (phi, settings) in &s.cells {
        let _ = writeln!(p, "## φ = {}\n", phi_of(*phi));
        p.push_str(
            "| setting | smooth | gear-like | ratchet I | ratchet II | even ½(I+II) | odd ½(I−II) \
             | odd: lubrication | odd: normal contact | odd: tangential | of which engaged \
             | largest overlap | largest stretch |\n|---|---|---|---|---|---|---|---|---|---|---|---|---|\n",
        );
        for label in ordered(settings.keys()) {
            let cells = &settings[label];
            let parity = s.parity(*phi, label);
            let _ = write!(p, "| {} ", setting(label).2);
            for m in MODELS {
                let _ = write!(p, "| {} ", with_n(cells.get(&m)));
            }
            match &parity {
                Some(par) => {
                    let _ = write!(p, "| {} | {} ", stat(par.even), stat(par.odd));
                    for k in 0..4 {
                        let _ = write!(p, "| {} ", stat(par.odd_sources[k]));
                    }
                }
                None => p.push_str("| – | – | – | – | – | – "),
            }
            let (ov, st) = cells.values().fold((0.0f64, 0.0f64), |(o, t), c| {
                (o.max(c.max_overlap), t.max(c.max_stretch))
            });
            let _ = writeln!(p, "| {} | {} |", num(ov), num(st));
        }
        p.push('\n');
    }
    let _ = writeln!(
        p,
        "The largest overlap and stretch are over every model and seed of the row, as \
         fractions of the smaller radius (the stiffness criterion asks about 5 %). Sources \
         not listed (the imposed term, free teeth with μ_free = 0) carry no odd part. A dash: \
         no steady run yet, or a parameter that does not act on the model (k_t for smooth \
         particles, μ_lock for all but the ratchets), whose baseline row then applies.\n"
    );
}

fn signs(p: &mut String, s: &Sensitivity) {
    p.push_str("## The sign of the odd part\n\n| setting |");
    for phi in s.cells.keys() {
        let _ = write!(p, " φ = {} |", phi_of(*phi));
    }
    p.push_str("\n|---|");
    for _ in s.cells.keys() {
        p.push_str("---|");
    }
    p.push('\n');
    let labels: Vec<String> = {
        let mut all: Vec<String> = s.cells.values().flat_map(|m| m.keys().cloned()).collect();
        all.sort();
        all.dedup();
        ordered(all.iter()).into_iter().cloned().collect()
    };
    let mut flips = Vec::new();
    for label in &labels {
        let _ = write!(p, "| {} |", setting(label).2);
        for phi in s.cells.keys() {
            match s.parity(*phi, label).and_then(|x| x.odd) {
                Some(o) => {
                    let sg = sign(&o);
                    let base = s.parity(*phi, "").and_then(|x| x.odd).map(|b| sign(&b));
                    if matches!((sg, base), ("+", Some("−")) | ("−", Some("+"))) {
                        flips.push(format!("{} at φ = {}", setting(label).2, phi_of(*phi)));
                    }
                    let _ = write!(p, " {} ({sg}) |", pm(o.mean, o.se));
                }
                None => p.push_str(" – |"),
            }
        }
        p.push('\n');
    }
    p.push('\n');
    if flips.is_empty() {
        p.push_str(
            "**No setting turns the sign of the odd part of λ/η against the baseline's** at 95 % \
             (a sign that neither is sure of is not counted as a change).\n\n",
        );
    } else {
        let _ = writeln!(
            p,
            "**The sign of the odd part turns against the baseline's** for: {}.\n",
            flips.join("; ")
        );
    }
}

fn jump(p: &mut String, s: &Sensitivity) {
    let (Some(a), Some(b)) = (s.cells.get(&700), s.cells.get(&750)) else {
        return;
    };
    p.push_str(
        "## Between φ = 0.70 and 0.75\n\nThe stiffness table steps there (k_n 3e4 → 1e5 for the \
         ratchets, → 3e5 for gear-like particles), where the paper500 campaign saw the ratchets' \
         even λ/η go from −0.043 to 0.000 and gear-like λ/η turn positive. Per setting: the \
         change of the even part, and gear-like and smooth λ/η at both φ (sign at 95 % in \
         brackets).\n\n\
         | setting | even at 0.70 | even at 0.75 | change | gear-like 0.70 | gear-like 0.75 | smooth 0.70 | smooth 0.75 |\n\
         |---|---|---|---|---|---|---|---|\n",
    );
    let mut labels: Vec<&String> = a.keys().filter(|l| b.contains_key(*l)).collect();
    labels = ordered(labels.into_iter());
    for label in labels {
        let ea = s.parity(700, label).and_then(|x| x.even);
        let eb = s.parity(750, label).and_then(|x| x.even);
        let change = ea.zip(eb).map(|(x, y)| Stat {
            mean: y.mean - x.mean,
            se: x.se.zip(y.se).map(|(u, v)| u.hypot(v)),
            n: x.n.min(y.n),
        });
        let signed = |c: Option<Stat>| {
            c.map_or_else(
                || "–".into(),
                |c| format!("{} ({})", pm(c.mean, c.se), sign(&c)),
            )
        };
        let model = |t: &std::collections::BTreeMap<Model, Cell>, m: Model| {
            signed(t.get(&m).and_then(|c| c.lambda_over_eta))
        };
        let _ = writeln!(
            p,
            "| {} | {} | {} | {} | {} | {} | {} | {} |",
            setting(label).2,
            signed(ea),
            signed(eb),
            signed(change),
            model(&a[label], Model::Gear),
            model(&b[label], Model::Gear),
            model(&a[label], Model::Smooth),
            model(&b[label], Model::Smooth),
        );
    }
    p.push('\n');
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn signs_are_called_with_students_t_for_the_seeds() {
        let s = |mean: f64, se: f64, n: usize| Stat {
            mean,
            se: Some(se),
            n,
        };
        // 5 seeds: t = 2.5 is inside t(4) = 2.776, t = 3 outside.
        assert_eq!(sign(&s(0.025, 0.01, 5)), "0");
        assert_eq!(sign(&s(0.03, 0.01, 5)), "+");
        assert_eq!(sign(&s(-0.03, 0.01, 5)), "−");
        // 2 seeds: t(1) = 12.7.
        assert_eq!(sign(&s(0.1, 0.01, 2)), "0");
        assert_eq!(
            sign(&Stat {
                mean: 1.0,
                se: None,
                n: 1
            }),
            "?"
        );
    }

    #[test]
    fn settings_are_ordered_baseline_then_axes_by_value() {
        let labels: Vec<String> = [
            "mu_lock=1",
            "delta=0.0001",
            "",
            "kn_scale=10",
            "delta=0.01",
            "kn_scale=0.3333333333333333",
            "kt_over_kn=1",
        ]
        .iter()
        .map(|s| s.to_string())
        .collect();
        let names: Vec<String> = ordered(labels.iter())
            .iter()
            .map(|l| setting(l).2)
            .collect();
        assert_eq!(
            names,
            [
                "baseline",
                "k_n × 1/3",
                "k_n × 10",
                "k_t/k_n = 1",
                "δ = 1e-2",
                "δ = 1e-4",
                "μ_lock = 1"
            ]
        );
    }
}
