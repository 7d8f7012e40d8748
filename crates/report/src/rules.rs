//! The rules page (`oddflow report --rules`): the friction variants of one campaign side by
//! side. For each variant (engagement rule, finite friction pair) the chirality-even and
//! -odd parts ½(I ± II) of Z, η, λ/η, θ and Ψ1 against φ, the paper's eight trends under
//! each of the four conventions the paper leaves open (the orientation of e_con, i.e. the
//! sign of λ, and which ratchet is "I"), where the odd part of λ/η changes sign, and the
//! contact statistics behind it (engaged fraction, lifetime of engagements, release rate).
//!
//! Smooth and gear-like particles have no variant: every variant's trends are evaluated
//! against the same smooth and gear rows.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use oddflow_runner::{Flow, Model};
use plotters::style::RGBColor;

use crate::data::{Aggregates, Quantity};
use crate::plot::{self, Figure, Marker, Panel, Point, Series, SeriesStyle};
use crate::{Database, ReportError, Status, TrendInput, evaluate, model_style};

/// What the rules page is made of.
#[derive(Clone, Debug)]
pub struct RulesData {
    /// Campaign name.
    pub campaign: String,
    /// Aggregates of each variant (ratchet rows of the variant, smooth and gear rows of
    /// the defaults), in the order of [`Database::variants`].
    pub variants: Vec<(String, Aggregates)>,
    /// Contact statistics per (variant, flow, model, φ) at +ṡ.
    pub contacts: BTreeMap<(String, Flow, Model, i64), ContactStats>,
}

/// Means over seeds of a state point's engagement statistics.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ContactStats {
    /// Seeds.
    pub n: u32,
    /// Mean lifetime of an engagement, in strain.
    pub lifetime_strain: f64,
    /// Engagements ended per particle and unit strain.
    pub releases: f64,
    /// Contacts held on their switching surface per step.
    pub held_per_step: f64,
    /// Seeds whose result has the contact fabric (runs before it existed do not).
    pub n_fabric: u32,
    /// Fabric F:D̂/sgn(ṡ) (negative: contacts along the compression axis).
    pub fabric_d: f64,
    /// Fabric F:Ĝ/sgn(ṡ) (odd under a reflection).
    pub fabric_g: f64,
}

/// Display name of a variant label (`""` is the default rule).
pub fn variant_name(v: &str) -> String {
    if v.is_empty() {
        "centre".into()
    } else if v.starts_with("mu_") {
        format!("centre {v}")
    } else {
        v.to_owned()
    }
}

fn phi_key(phi: f64) -> i64 {
    (phi * 1e9).round() as i64
}

/// Reads every variant of `campaign` (read-only).
pub async fn load(db: &Path, campaign: &str) -> Result<RulesData, ReportError> {
    let mut database = Database::open(db).await?;
    let variants = database.variants(campaign).await?;
    database.select_variant("");
    let base = database.aggregates(campaign).await?;
    let mut out = Vec::new();
    for v in &variants {
        database.select_variant(v);
        let own = database.aggregates(campaign).await?;
        let rows = base
            .rows()
            .filter(|r| !r.model.ratchet())
            .chain(own.rows().filter(|r| r.model.ratchet()))
            .cloned()
            .collect::<Vec<_>>();
        if rows.iter().any(|r| r.model.ratchet()) {
            out.push((v.clone(), Aggregates::new(rows)));
        }
    }
    let contacts = database.engagement(campaign).await?;
    database.close().await;
    Ok(RulesData {
        campaign: campaign.to_owned(),
        variants: out,
        contacts,
    })
}

/// One of the four conventions: the sign given to λ (and so to λ/η and θ) by the
/// orientation of e_con, and whether "ratchet I" is our ratchet-cw or ratchet-ccw.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Convention {
    /// λ → −λ: e_con of the opposite orientation.
    pub flip_lambda: bool,
    /// The paper's ratchet I is our ratchet-ccw.
    pub swap_ratchets: bool,
}

impl Convention {
    /// The four conventions, ours first.
    pub const ALL: [Convention; 4] = [
        Convention {
            flip_lambda: false,
            swap_ratchets: false,
        },
        Convention {
            flip_lambda: true,
            swap_ratchets: false,
        },
        Convention {
            flip_lambda: false,
            swap_ratchets: true,
        },
        Convention {
            flip_lambda: true,
            swap_ratchets: true,
        },
    ];

    /// Short label.
    pub fn label(self) -> &'static str {
        match (self.flip_lambda, self.swap_ratchets) {
            (false, false) => "λ as ours, I = cw",
            (true, false) => "λ reversed, I = cw",
            (false, true) => "λ as ours, I = ccw",
            (true, true) => "λ reversed, I = ccw",
        }
    }

    /// The aggregates as the convention reads them.
    pub fn apply(self, a: &Aggregates) -> Aggregates {
        let odd = |q: Quantity| {
            matches!(
                q,
                Quantity::Lambda | Quantity::LambdaOverEta | Quantity::Theta | Quantity::LambdaHalf
            )
        };
        Aggregates::new(a.rows().map(|r| {
            let mut r = r.clone();
            if self.flip_lambda && odd(r.quantity) {
                r.mean = -r.mean;
            }
            if self.swap_ratchets && r.model.ratchet() {
                r.model = r.model.mirror();
            }
            r
        }))
    }
}

/// ½(I ± II) of one quantity at +ṡ: (even, odd) with their common standard error.
fn parts(a: &Aggregates, flow: Flow, phi: f64, q: Quantity) -> Option<(f64, f64, Option<f64>)> {
    let i = a.get(flow, Model::RatchetCw, phi, 1, q)?;
    let ii = a.get(flow, Model::RatchetCcw, phi, 1, q)?;
    let se = i.se.zip(ii.se).map(|(x, y)| 0.5 * (x * x + y * y).sqrt());
    Some((0.5 * (i.mean + ii.mean), 0.5 * (i.mean - ii.mean), se))
}

/// Variant styles, none of them smooth's blue or gear's grey.
const PALETTE: [(u8, u8, u8, Marker); 6] = [
    (214, 39, 40, Marker::Circle),
    (148, 103, 189, Marker::Square),
    (44, 160, 44, Marker::TriangleUp),
    (255, 127, 14, Marker::TriangleDown),
    (227, 119, 194, Marker::Diamond),
    (188, 189, 34, Marker::Star),
];

fn style(i: usize) -> SeriesStyle {
    let (r, g, b, marker) = PALETTE[i % PALETTE.len()];
    SeriesStyle {
        color: RGBColor(r, g, b),
        marker,
    }
}

/// The figures: per flow and quantity, the even part (with smooth and gear for scale) and
/// the odd part of every variant.
pub fn figures(data: &RulesData) -> Vec<Figure> {
    let mut out = Vec::new();
    for flow in [Flow::Shear, Flow::Extension] {
        for q in [
            Quantity::Z,
            Quantity::Eta,
            Quantity::LambdaOverEta,
            Quantity::Theta,
            Quantity::Psi1Half,
            Quantity::StuckFraction,
        ] {
            if flow == Flow::Extension && q == Quantity::Psi1Half {
                continue;
            }
            let mut even = Vec::new();
            let mut odd = Vec::new();
            for (k, (v, a)) in data.variants.iter().enumerate() {
                let pts = |which: usize| {
                    a.phis(flow)
                        .into_iter()
                        .filter_map(|phi| {
                            parts(a, flow, phi, q).map(|(e, o, se)| Point {
                                x: phi,
                                y: if which == 0 { e } else { o },
                                se,
                            })
                        })
                        .collect::<Vec<_>>()
                };
                even.push(Series {
                    label: variant_name(v),
                    style: style(k),
                    points: pts(0),
                });
                odd.push(Series {
                    label: variant_name(v),
                    style: style(k),
                    points: pts(1),
                });
            }
            if let Some((_, a)) = data.variants.first() {
                for m in [Model::Smooth, Model::Gear] {
                    let points: Vec<Point> = a
                        .phis(flow)
                        .into_iter()
                        .filter_map(|phi| {
                            a.get(flow, m, phi, 1, q).map(|e| Point {
                                x: phi,
                                y: e.mean,
                                se: e.se,
                            })
                        })
                        .collect();
                    if !points.is_empty() {
                        even.push(Series {
                            label: crate::data::model_label(m).into(),
                            style: model_style(m),
                            points,
                        });
                    }
                }
            }
            let panel = |title: &str, series: Vec<Series>| Panel {
                title: format!("{title} of {} ({flow}, ṡ > 0)", q.symbol()),
                x_label: "areal fraction φ".into(),
                y_label: q.symbol().into(),
                log_x: false,
                log_y: false,
                series: series
                    .into_iter()
                    .filter(|s| !s.points.is_empty())
                    .collect(),
            };
            out.push(Figure {
                name: format!("rules_{}_{}", flow.name(), q.name()),
                title: format!("{} in {flow}: the rules side by side", q.symbol()),
                caption: format!(
                    "{} in {flow} at ṡ > 0: chirality-even part ½(I + II) with smooth and gear-like particles (left), odd part ½(I − II) (right), one series per rule; error bars one standard error over seeds.",
                    q.symbol()
                ),
                panels: vec![panel("even part ½(I + II)", even), panel("odd part ½(I − II)", odd)],
            });
        }
    }
    out.push(lifetime_figure(data));
    out
}

/// Mean lifetime of an engagement (in strain) against φ in shear, ratchet I and II of
/// every variant.
fn lifetime_figure(data: &RulesData) -> Figure {
    let mut panels = Vec::new();
    for (title, model) in [
        ("ratchet I (cw)", Model::RatchetCw),
        ("ratchet II (ccw)", Model::RatchetCcw),
    ] {
        let series = data
            .variants
            .iter()
            .enumerate()
            .map(|(k, (v, _))| Series {
                label: variant_name(v),
                style: style(k),
                points: data
                    .contacts
                    .iter()
                    .filter(|((var, flow, m, _), _)| {
                        var == v && *flow == Flow::Shear && *m == model
                    })
                    .map(|((_, _, _, phi), st)| Point {
                        x: *phi as f64 * 1e-9,
                        y: st.lifetime_strain,
                        se: None,
                    })
                    .collect(),
            })
            .filter(|s| !s.points.is_empty())
            .collect();
        panels.push(Panel {
            title: format!("engagement lifetime, {title} (shear, ṡ > 0)"),
            x_label: "areal fraction φ".into(),
            y_label: "mean lifetime (strain)".into(),
            log_x: false,
            log_y: true,
            series,
        });
    }
    Figure {
        name: "rules_shear_lifetime".into(),
        title: "How long engaged teeth hold, per rule".into(),
        caption: "Mean strain from engagement to release in shear at ṡ > 0, mean over seeds, per rule; log scale.".into(),
        panels,
    }
}

/// Where the odd part of λ/η in shear changes sign: pairs of neighbouring φ whose odd
/// parts have opposite signs, each beyond one standard error (`strict`), or merely
/// opposite means (not strict).
pub fn sign_changes(a: &Aggregates) -> Vec<(f64, f64, bool)> {
    let phis = a.phis(Flow::Shear);
    let vals: Vec<(f64, (f64, f64, Option<f64>))> = phis
        .iter()
        .filter_map(|&phi| parts(a, Flow::Shear, phi, Quantity::LambdaOverEta).map(|p| (phi, p)))
        .collect();
    let mut out = Vec::new();
    for w in vals.windows(2) {
        let ((p0, (_, o0, s0)), (p1, (_, o1, s1))) = (w[0], w[1]);
        if o0 * o1 < 0.0 {
            let beyond = |o: f64, s: Option<f64>| s.is_some_and(|s| o.abs() > s);
            out.push((p0, p1, beyond(o0, s0) && beyond(o1, s1)));
        }
    }
    out
}

fn fmt_est(mean: f64, se: Option<f64>) -> String {
    match se {
        Some(s) => format!("{mean:.4} ± {s:.4}"),
        None => format!("{mean:.4}"),
    }
}

fn status_cell(s: Status) -> &'static str {
    match s {
        Status::Pass => "PASS",
        Status::Fail => "FAIL",
        Status::Inconclusive => "n/a",
    }
}

/// The markdown page; figure links point at `figures/rules/NAME.svg`.
pub fn page(data: &RulesData, figures: &[Figure]) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "# Which contact rule gives which odd response\n\nCampaign `{}`, generated by `oddflow report --rules` from the committed database (docs/results/rules/). Rules and conventions are defined in docs/physics.md §3.2.3 and §7. Values at ṡ > 0; ± one standard error over seeds; odd = ½(I − II), even = ½(I + II) with I = ratchet-cw (χ = +1) unless a convention says otherwise.\n",
        data.campaign
    );
    let phis: Vec<f64> = data
        .variants
        .first()
        .map(|(_, a)| a.phis(Flow::Shear))
        .unwrap_or_default();
    what_ran(&mut s, data);
    trend_table(&mut s, data);
    sign_changes_table(&mut s, data, &phis);
    contact_table(&mut s, data, &phis);
    let _ = writeln!(s, "\n## Figures\n");
    for f in figures {
        let _ = writeln!(
            s,
            "![{}](figures/rules/{}.svg)\n\n{}\n",
            f.title, f.name, f.caption
        );
    }
    s
}

/// "What ran": state points and seeds per variant.
fn what_ran(s: &mut String, data: &RulesData) {
    let _ = writeln!(
        s,
        "## What ran\n\n| variant | state points (ratchets) | seeds per point |\n|---|---|---|"
    );
    for (v, a) in &data.variants {
        let ns: Vec<i64> = a
            .rows()
            .filter(|r| r.model.ratchet() && r.quantity == Quantity::Eta && r.sign == 1)
            .map(|r| r.n)
            .collect();
        let (lo, hi) = (
            ns.iter().min().copied().unwrap_or(0),
            ns.iter().max().copied().unwrap_or(0),
        );
        let _ = writeln!(s, "| {} | {} | {lo}–{hi} |", variant_name(v), ns.len());
    }
}

/// The paper's eight trends under each variant and convention.
fn trend_table(s: &mut String, data: &RulesData) {
    let _ = writeln!(
        s,
        "\n## The paper's eight trends, per rule and convention\n\nPASS: every comparison the trend needs holds beyond one standard error; FAIL: one fails; n/a: a point is missing. The criteria are those of docs/results/report.md.\n"
    );
    let _ = writeln!(
        s,
        "| rule | convention | 1 | 2 | 3 | 4 | 5 | 6 | 7 | 8 | passed |\n|---|---|---|---|---|---|---|---|---|---|---|"
    );
    for (v, a) in &data.variants {
        for c in Convention::ALL {
            let agg = c.apply(a);
            let trends = evaluate(&TrendInput::from_aggregates(&agg));
            let passed = trends.iter().filter(|t| t.status == Status::Pass).count();
            let cells: Vec<&str> = trends.iter().map(|t| status_cell(t.status)).collect();
            let _ = writeln!(
                s,
                "| {} | {} | {} | {passed} |",
                variant_name(v),
                c.label(),
                cells.join(" | ")
            );
        }
    }
}

/// The odd part of λ/η in shear per φ, and where it changes sign.
fn sign_changes_table(s: &mut String, data: &RulesData, phis: &[f64]) {
    let _ = writeln!(
        s,
        "\n## The odd part of λ/η in shear\n\nThe paper's odd part changes sign near φ = 0.7. Neighbouring φ with odd parts of opposite sign are listed; \"beyond 1σ\" when both are more than one standard error from zero. The sign itself depends on the convention for λ, a sign change does not.\n"
    );
    let _ = write!(s, "| rule |");
    for p in phis {
        let _ = write!(s, " φ = {p} |");
    }
    let _ = write!(s, " sign changes |\n|---|");
    for _ in phis {
        let _ = write!(s, "---|");
    }
    let _ = writeln!(s, "---|");
    for (v, a) in &data.variants {
        let _ = write!(s, "| {} |", variant_name(v));
        for &p in phis {
            let cell = parts(a, Flow::Shear, p, Quantity::LambdaOverEta)
                .map(|(_, o, se)| fmt_est(o, se))
                .unwrap_or_else(|| "–".into());
            let _ = write!(s, " {cell} |");
        }
        let ch: Vec<String> = sign_changes(a)
            .into_iter()
            .map(|(a, b, strict)| format!("{a}–{b}{}", if strict { " (beyond 1σ)" } else { "" }))
            .collect();
        let _ = writeln!(
            s,
            " {} |",
            if ch.is_empty() {
                "none".into()
            } else {
                ch.join(", ")
            }
        );
    }
}

/// Contact statistics in shear (ṡ > 0) per variant and φ.
fn contact_table(s: &mut String, data: &RulesData, phis: &[f64]) {
    let _ = writeln!(
        s,
        "\n## Contact statistics in shear (ṡ > 0)\n\nEngaged fraction: fraction of contacts with engaged teeth (time average). Lifetime: mean strain from engagement to release. Releases: engagements ended per particle and unit strain. Fabric: F = ⟨n n⟩ over contacts projected as F:Ĝ, its rotation off the compression axis (mean over the seeds whose runs recorded it, their number in brackets). I / II.\n"
    );
    let _ = writeln!(
        s,
        "| rule | φ | Z (I / II) | engaged fraction (I / II) | lifetime (I / II) | releases (I / II) | fabric F:Ĝ (I / II) | odd λ/η |\n|---|---|---|---|---|---|---|---|"
    );
    for (v, a) in &data.variants {
        for &p in phis {
            let get = |m: Model, q: Quantity| a.get(Flow::Shear, m, p, 1, q);
            let pair = |q: Quantity| match (get(Model::RatchetCw, q), get(Model::RatchetCcw, q)) {
                (Some(x), Some(y)) => format!("{:.3} / {:.3}", x.mean, y.mean),
                _ => "–".into(),
            };
            let stat = |m: Model| data.contacts.get(&(v.clone(), Flow::Shear, m, phi_key(p)));
            let (ci, cii) = (stat(Model::RatchetCw), stat(Model::RatchetCcw));
            let (life, rel) = match (ci, cii) {
                (Some(x), Some(y)) => (
                    format!("{:.3} / {:.3}", x.lifetime_strain, y.lifetime_strain),
                    format!("{:.2} / {:.2}", x.releases, y.releases),
                ),
                _ => ("–".into(), "–".into()),
            };
            let fabric = match (ci, cii) {
                (Some(x), Some(y)) if x.n_fabric > 0 && y.n_fabric > 0 => format!(
                    "{:.4} / {:.4} [{}]",
                    x.fabric_g,
                    y.fabric_g,
                    x.n_fabric.min(y.n_fabric)
                ),
                _ => "–".into(),
            };
            let odd = parts(a, Flow::Shear, p, Quantity::LambdaOverEta)
                .map(|(_, o, se)| fmt_est(o, se))
                .unwrap_or_else(|| "–".into());
            let _ = writeln!(
                s,
                "| {} | {p} | {} | {} | {life} | {rel} | {fabric} | {odd} |",
                variant_name(v),
                pair(Quantity::Z),
                pair(Quantity::StuckFraction)
            );
        }
    }
}

/// Reads the campaign's variants and writes `OUT/rules.md` with its figures under
/// `OUT/figures/rules/`; returns the files written.
pub fn generate(db: &Path, campaign: &str, out: &Path) -> Result<Vec<PathBuf>, ReportError> {
    let runtime = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .map_err(ReportError::io(db))?;
    let data = runtime.block_on(load(db, campaign))?;
    drop(runtime);
    let dir = out.join("figures").join("rules");
    let figs = figures(&data);
    let mut files = Vec::new();
    for f in &figs {
        if f.has_data() {
            let w = plot::save(f, &dir, &f.name)?;
            files.push(w.svg);
        }
    }
    let page_path = out.join("rules.md");
    std::fs::write(&page_path, page(&data, &figs)).map_err(ReportError::io(&page_path))?;
    files.insert(0, page_path);
    Ok(files)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::data::{AggregateRow, Estimate, same_phi};

    fn row(model: Model, phi: f64, q: Quantity, mean: f64) -> AggregateRow {
        AggregateRow {
            model,
            flow: Flow::Shear,
            phi,
            sign: 1,
            quantity: q,
            n: 5,
            n_derived: 0,
            mean,
            se: Some(0.01),
        }
    }

    #[test]
    fn conventions_flip_odd_quantities_and_swap_the_ratchets() {
        let a = Aggregates::new([
            row(Model::RatchetCw, 0.7, Quantity::LambdaOverEta, 0.2),
            row(Model::RatchetCcw, 0.7, Quantity::LambdaOverEta, -0.1),
            row(Model::RatchetCw, 0.7, Quantity::Eta, 30.0),
        ]);
        let get = |a: &Aggregates, m, q| a.get(Flow::Shear, m, 0.7, 1, q).map(|e: Estimate| e.mean);
        let flipped = Convention::ALL[1].apply(&a);
        assert_eq!(
            get(&flipped, Model::RatchetCw, Quantity::LambdaOverEta),
            Some(-0.2)
        );
        assert_eq!(get(&flipped, Model::RatchetCw, Quantity::Eta), Some(30.0));
        let swapped = Convention::ALL[2].apply(&a);
        assert_eq!(
            get(&swapped, Model::RatchetCcw, Quantity::LambdaOverEta),
            Some(0.2)
        );
        assert_eq!(get(&swapped, Model::RatchetCcw, Quantity::Eta), Some(30.0));
        assert_eq!(get(&swapped, Model::RatchetCw, Quantity::Eta), None);
    }

    #[test]
    fn a_sign_change_of_the_odd_part_is_found_and_graded() {
        // odd = ½(I − II): +0.05, +0.005, −0.05 at φ = 0.6, 0.65, 0.7 (se 0.007)
        let mut rows = Vec::new();
        for (phi, i, ii) in [(0.6, 0.1, 0.0), (0.65, 0.01, 0.0), (0.7, 0.0, 0.1)] {
            rows.push(row(Model::RatchetCw, phi, Quantity::LambdaOverEta, i));
            rows.push(row(Model::RatchetCcw, phi, Quantity::LambdaOverEta, ii));
        }
        let a = Aggregates::new(rows);
        let ch = sign_changes(&a);
        assert_eq!(ch.len(), 1);
        let (p0, p1, strict) = ch[0];
        assert!(same_phi(p0, 0.65) && same_phi(p1, 0.7));
        // |0.005| is inside one standard error (0.5·√2·0.01 ≈ 0.007)
        assert!(!strict);
    }
}
