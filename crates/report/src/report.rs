//! The content of report.md and report.html: parameters, conventions, the eight trends
//! with their verdicts and numbers, the figures, and the tables (every aggregate point,
//! rate parity, chirality parity, mirror consistency).

use oddflow_runner::{Flow, Model};

use crate::data::{AggregateRow, Quantity, Tables, model_label};
use crate::db::{CampaignInfo, StiffnessRow};
use crate::doc::{Block, Table};
use crate::format::{phi, pm};
use crate::trends::{Status, TrendResult};

/// A figure as the report links it.
#[derive(Clone, Debug, PartialEq)]
pub struct FigureEntry {
    /// Caption.
    pub caption: String,
    /// PNG path relative to the report.
    pub png: String,
    /// SVG path relative to the report.
    pub svg: String,
}

/// Everything the report text is made from.
pub struct Content<'a> {
    /// Database file, as given.
    pub db: &'a str,
    /// Campaign parameters.
    pub info: &'a CampaignInfo,
    /// The views.
    pub tables: &'a Tables,
    /// Spring constants of the runs.
    pub stiffness: &'a [StiffnessRow],
    /// Evaluated trends.
    pub trends: &'a [TrendResult],
    /// Figures, in order.
    pub figures: &'a [FigureEntry],
    /// What the force-chain figure shows (or why it is absent).
    pub snapshot_notes: &'a [String],
    /// Rate sign of the figures.
    pub sign: i32,
}

/// Quantities shown in the parity tables (all are in the CSV files).
const PARITY_QUANTITIES: [Quantity; 6] = [
    Quantity::Z,
    Quantity::Eta,
    Quantity::LambdaOverEta,
    Quantity::Theta,
    Quantity::Psi1Half,
    Quantity::LambdaHalf,
];
/// Quantities shown in the mirror table.
const MIRROR_QUANTITIES: [Quantity; 6] = [
    Quantity::Z,
    Quantity::Eta,
    Quantity::Lambda,
    Quantity::LambdaOverEta,
    Quantity::Theta,
    Quantity::P,
];
/// The whole document.
pub fn document(c: &Content<'_>) -> Vec<Block> {
    let mut out = vec![
        Block::Heading(
            1,
            format!("oddflow report: campaign `{}`", c.info.counts.name),
        ),
        Block::Para(format!(
            "Results database `{}`. Reproduce with `cargo xtask report --db {} --campaign {}`.",
            c.db, c.db, c.info.counts.name
        )),
    ];
    out.extend(crate::parameters::parameters(c.info, c.stiffness));
    out.extend(conventions(c));
    out.extend(trends(c.trends));
    out.extend(figures(c.figures, c.snapshot_notes));
    out.extend(tables(c.tables));
    out
}

fn conventions(c: &Content<'_>) -> Vec<Block> {
    let rate = if c.sign > 0 {
        "positive rate (ṡ > 0), the paper's convention"
    } else {
        "negative rate (ṡ < 0), as asked"
    };
    vec![
        Block::Heading(2, "Conventions".into()),
        Block::List(vec![
            format!("Figures show values at {rate}; the trends are always checked at ṡ > 0."),
            "Error bars and ± are one standard error of the mean over seeds; a single seed has none.".into(),
            "η = σ:D̂/(2ṡ) and λ = σ:Ĝ/(2ṡ) with the basis of docs/physics.md §5 (e_con = e_ext turned by −90°). In shear \
             N1 = 2ṡλ, Ψ1 = N1/|ṡ| = 2 sgn(ṡ) λ and λ/η = N1/(2σxy); the paper writes Ψ1 = sgn(γ̇)λ and λ/η ≡ N1/σxy, \
             whose factor 2 is loose. The values here follow docs/physics.md."
                .into(),
            "θ = ½ atan2(λ, η), in radians.".into(),
            "Chirality parity (Figs. 3c, 3d, 4d): even = ½(Λ_I + Λ_II), odd = ½(Λ_I − Λ_II) at the same ṡ. \
             Rate parity: even/odd = ½[Λ(+ṡ) ± Λ(−ṡ)] per model."
                .into(),
            "ratchet I = `ratchet-cw` (clockwise teeth, χ = +1), ratchet II = `ratchet-ccw` (χ = −1).".into(),
        ]),
    ]
}

fn trends(results: &[TrendResult]) -> Vec<Block> {
    let mut summary = Table::new(["trend", "statement", "result"]);
    for r in results {
        summary.rows.push(vec![
            r.number.to_string(),
            r.title.into(),
            format!("**{}**", r.status),
        ]);
    }
    let passed = results.iter().filter(|r| r.status == Status::Pass).count();
    let mut out = vec![
        Block::Heading(2, "Trends against the paper (docs/physics.md §7)".into()),
        Block::Para(format!(
            "{passed} of {} trends pass. Each comparison's margin (in standard errors) is read on Student's t \
             with the degrees of freedom of its error. A trend FAILs where Holm–Bonferroni over its comparisons \
             finds one contradicted at 5 % family-wise; it passes where none is and every comparison that must \
             be shown is shown at 5 % one-sided; it is not decidable otherwise, and INCONCLUSIVE (missing data) \
             where a needed point has no result or a single seed. Comparisons fixed by an exact symmetry of the \
             data are marked \"by symmetry\" and do not count (docs/physics.md §7). Each comparison is listed \
             with its numbers.",
            results.len()
        )),
        Block::Table(summary),
    ];
    for r in results {
        out.extend(trend(r));
    }
    out
}

/// At most this many missing points are listed per trend.
const MISSING_SHOWN: usize = 20;

fn trend(r: &TrendResult) -> Vec<Block> {
    let mut out = vec![
        Block::Heading(3, format!("Trend {}: {} — {}", r.number, r.title, r.status)),
        Block::Para(format!("**Paper:** {}", r.claim)),
        Block::Para(format!("**Check:** {}", r.criterion)),
    ];
    if let Some(note) = &r.note {
        out.push(Block::Para(format!("**Note:** {note}")));
    }
    if !r.lines.is_empty() {
        out.push(Block::Para(format!(
            "**Comparisons:** {}.",
            r.global_figure()
        )));
        out.push(Block::Pre(r.lines.clone()));
    }
    if !r.missing.is_empty() {
        let mut items: Vec<String> = r.missing.iter().take(MISSING_SHOWN).cloned().collect();
        if r.missing.len() > MISSING_SHOWN {
            items.push(format!("… and {} more", r.missing.len() - MISSING_SHOWN));
        }
        out.push(Block::Para("Missing:".into()));
        out.push(Block::List(items));
    }
    out
}

fn figures(entries: &[FigureEntry], snapshot_notes: &[String]) -> Vec<Block> {
    let mut out = vec![Block::Heading(2, "Figures".into())];
    if !snapshot_notes.is_empty() {
        out.push(Block::Para("Force-chain snapshots (Fig. 2c):".into()));
        out.push(Block::List(snapshot_notes.to_vec()));
    }
    out.extend(entries.iter().map(|e| Block::Figure {
        caption: e.caption.clone(),
        png: e.png.clone(),
        svg: e.svg.clone(),
    }));
    out
}

fn tables(t: &Tables) -> Vec<Block> {
    vec![
        Block::Heading(2, "Tables".into()),
        Block::Para(
            "Full precision, and every quantity, in `aggregates.csv`, `rate_parity.csv`, `chirality_parity.csv` \
             and `mirror_consistency.csv` next to this report."
                .into(),
        ),
        Block::Heading(3, "Every aggregate point (mean ± standard error over seeds; * = seeds derived from a mirror image)".into()),
        Block::Table(aggregate_table(t)),
        Block::Heading(3, "Rate parity: ½[Λ(+ṡ) ± Λ(−ṡ)] per model".into()),
        Block::Table(rate_parity_table(t)),
        Block::Heading(3, "Chirality parity: ½(Λ_I ± Λ_II) at the same ṡ".into()),
        Block::Table(chirality_table(t)),
        Block::Heading(3, "Mirror consistency: discrepancy between mirror-image state points, in standard errors".into()),
        Block::Para(mirror_summary(t)),
        Block::Table(mirror_table(t)),
    ]
}

fn aggregate_table(t: &Tables) -> Table {
    let mut header: Vec<String> = ["flow", "model", "φ", "sign", "n"]
        .map(String::from)
        .to_vec();
    header.extend(Quantity::ALL.iter().map(|q| q.symbol().to_string()));
    let mut table = Table {
        header,
        rows: Vec::new(),
    };
    let mut current: Option<(Flow, Model, f64, i32)> = None;
    for r in t.aggregates.rows() {
        let key = (r.flow, r.model, r.phi, r.sign);
        if current != Some(key) {
            table.rows.push(aggregate_row_start(r));
            current = Some(key);
        }
        if let (Some(row), Some(k)) = (
            table.rows.last_mut(),
            Quantity::ALL.iter().position(|q| *q == r.quantity),
        ) {
            row[5 + k] = pm(r.mean, r.se);
        }
    }
    table
}

fn aggregate_row_start(r: &AggregateRow) -> Vec<String> {
    let mut row = vec![
        r.flow.to_string(),
        model_label(r.model).into(),
        phi(r.phi),
        format!("{:+}", r.sign),
        format!("{}{}", r.n, if r.n_derived > 0 { "*" } else { "" }),
    ];
    row.extend(Quantity::ALL.iter().map(|_| "–".to_string()));
    row
}

fn parity_header(keys: &[&str]) -> Vec<String> {
    let mut h: Vec<String> = keys.iter().map(|k| k.to_string()).collect();
    for q in PARITY_QUANTITIES {
        h.push(format!("{} even", q.symbol()));
        h.push(format!("{} odd", q.symbol()));
    }
    h
}

/// Fills the even/odd cells of `q` in the last row of `table` (starting at column `first`).
fn put_parity(table: &mut Table, first: usize, q: Quantity, even: f64, odd: f64, se: Option<f64>) {
    if let (Some(row), Some(k)) = (
        table.rows.last_mut(),
        PARITY_QUANTITIES.iter().position(|p| *p == q),
    ) {
        row[first + 2 * k] = pm(even, se);
        row[first + 2 * k + 1] = pm(odd, se);
    }
}

fn rate_parity_table(t: &Tables) -> Table {
    let mut table = Table {
        header: parity_header(&["flow", "model", "φ"]),
        rows: Vec::new(),
    };
    let mut current = None;
    for r in &t.rate_parity {
        let key = (r.flow, r.model, r.phi);
        if current != Some(key) {
            let mut row = vec![r.flow.to_string(), model_label(r.model).into(), phi(r.phi)];
            row.extend((0..2 * PARITY_QUANTITIES.len()).map(|_| "–".to_string()));
            table.rows.push(row);
            current = Some(key);
        }
        put_parity(&mut table, 3, r.quantity, r.even, r.odd, r.se);
    }
    table
}

fn chirality_table(t: &Tables) -> Table {
    let mut table = Table {
        header: parity_header(&["flow", "φ", "sign"]),
        rows: Vec::new(),
    };
    let mut current = None;
    for r in &t.chirality_parity {
        let key = (r.flow, r.phi, r.sign);
        if current != Some(key) {
            let mut row = vec![r.flow.to_string(), phi(r.phi), format!("{:+}", r.sign)];
            row.extend((0..2 * PARITY_QUANTITIES.len()).map(|_| "–".to_string()));
            table.rows.push(row);
            current = Some(key);
        }
        put_parity(&mut table, 3, r.quantity, r.even, r.odd, r.se);
    }
    table
}

fn mirror_summary(t: &Tables) -> String {
    let zs: Vec<(f64, &crate::data::MirrorRow)> = t
        .mirror
        .iter()
        .filter_map(|r| r.z().map(|z| (z.abs(), r)))
        .collect();
    let Some((worst, row)) = zs.iter().max_by(|a, b| a.0.total_cmp(&b.0)) else {
        return "No mirror pair was simulated on both sides with two or more seeds.".into();
    };
    let beyond = |k: f64| zs.iter().filter(|(z, _)| *z > k).count();
    format!(
        "{} comparisons; {} beyond 2 and {} beyond 3 standard errors (for independent Gaussian errors about 4.6 % \
         and 0.3 % are expected). Largest |z| = {:.2}: {} {} {}{:+} vs {}{:+} at φ = {} ({}).",
        zs.len(),
        beyond(2.0),
        beyond(3.0),
        worst,
        row.flow,
        row.quantity.name(),
        model_label(row.model_a),
        row.sign_a,
        model_label(row.model_b),
        row.sign_b,
        phi(row.phi),
        row.relation
    )
}

fn mirror_table(t: &Tables) -> Table {
    let mut header: Vec<String> = ["flow", "relation", "state a", "state b", "φ"]
        .map(String::from)
        .to_vec();
    header.extend(
        MIRROR_QUANTITIES
            .iter()
            .map(|q| format!("z {}", q.symbol())),
    );
    header.push("max |z| (all)".into());
    let mut table = Table {
        header,
        rows: Vec::new(),
    };
    let mut current = None;
    for r in &t.mirror {
        let key = (
            r.flow,
            r.relation.clone(),
            r.model_a,
            r.sign_a,
            r.model_b,
            r.sign_b,
            r.phi.to_bits(),
        );
        if current.as_ref() != Some(&key) {
            let mut row = vec![
                r.flow.to_string(),
                r.relation.clone(),
                format!("{} {:+}", model_label(r.model_a), r.sign_a),
                format!("{} {:+}", model_label(r.model_b), r.sign_b),
                phi(r.phi),
            ];
            row.extend((0..=MIRROR_QUANTITIES.len()).map(|_| "–".to_string()));
            table.rows.push(row);
            current = Some(key);
        }
        let Some(row) = table.rows.last_mut() else {
            continue;
        };
        let Some(z) = r.z() else { continue };
        if let Some(k) = MIRROR_QUANTITIES.iter().position(|q| *q == r.quantity) {
            row[5 + k] = format!("{z:+.2}");
        }
        let last = row.len() - 1;
        let prev = row[last].parse::<f64>().unwrap_or(0.0);
        if z.abs() >= prev {
            row[last] = format!("{:.2}", z.abs());
        }
    }
    table
}
