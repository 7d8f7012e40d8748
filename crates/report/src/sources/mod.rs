//! The sources page (`oddflow report --sources`): which forces carry the chirality-odd
//! part of λ/η. Each run stores its stress split by source (docs/physics.md §4.1: the
//! imposed flow, lubrication, normal contact, and tangential contact on engaged and on
//! free teeth), and the `chirality_parity` view gives, per flow and φ at rate +1, the
//! even part ½(I + II) and the odd part ½(I − II) of each source's contribution to λ/η
//! with their standard error over seeds (a derived job taking its mirror image's values
//! with the parity signs). The parts sum to the total in every run, so their means over
//! the same seeds do too: the page shows the sum beside the total as a check.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use oddflow_runner::Flow;

mod angles;

use crate::db::ChiralityPartRow;
use crate::format::{num, pm};
use crate::sensitivity::Stat;
use crate::sensitivity::page::sign;
use crate::{Database, ReportError};

/// The parts of the page, "total" (λ/η itself) first; the engaged and free teeth split
/// the tangential part.
pub const PARTS: [&str; 6] = [
    "total",
    "lubrication",
    "contact_normal",
    "contact_tangential",
    "contact_tangential_engaged",
    "contact_tangential_free",
];

/// The φ (× 1000) of the contacts-by-angle figures.
const ANGLE_PHIS: [i64; 2] = [500, 700];

/// How the page names a part.
fn name(part: &str) -> &'static str {
    match part {
        "total" => "λ/η",
        "lubrication" => "lubrication",
        "contact_normal" => "normal contact",
        "contact_tangential" => "tangential contact",
        "contact_tangential_engaged" => "engaged teeth",
        "contact_tangential_free" => "free teeth",
        _ => "?",
    }
}

/// Even and odd parts of one part at one (flow, φ).
#[derive(Clone, Copy, Debug)]
pub struct Parts {
    /// ½(I + II).
    pub even: Option<Stat>,
    /// ½(I − II).
    pub odd: Option<Stat>,
}

/// The campaign's split: (flow, φ × 1000) → part → even and odd.
#[derive(Clone, Debug, Default)]
pub struct Split {
    /// See the type.
    pub cells: BTreeMap<(Flow, i64), BTreeMap<String, Parts>>,
    /// Jobs simulated and done, and in all.
    pub done: i64,
    /// See `done`.
    pub jobs: i64,
    /// Jobs filled from a mirror image.
    pub derived: i64,
    /// Builds of the results.
    pub builds: Vec<String>,
    /// Numerics revision.
    pub revision: String,
    /// N.
    pub particles: usize,
}

impl Split {
    /// The rows at rate +1.
    pub fn of(rows: &[ChiralityPartRow]) -> Split {
        let mut s = Split::default();
        for r in rows.iter().filter(|r| r.sign == 1) {
            let stat = |v: Option<f64>| {
                v.map(|mean| Stat {
                    mean,
                    se: r.se,
                    n: r.seeds.max(0) as usize,
                })
            };
            s.cells
                .entry((r.flow, (r.phi * 1000.0).round() as i64))
                .or_default()
                .insert(
                    r.part.clone(),
                    Parts {
                        even: stat(r.even),
                        odd: stat(r.odd),
                    },
                );
        }
        s
    }

    /// The even and odd parts of `part` at (flow, φ × 1000).
    pub fn get(&self, flow: Flow, phi: i64, part: &str) -> Option<Parts> {
        self.cells.get(&(flow, phi))?.get(part).copied()
    }

    /// The φ (× 1000) of a flow.
    pub fn phis(&self, flow: Flow) -> Vec<i64> {
        self.cells
            .keys()
            .filter(|(f, _)| *f == flow)
            .map(|(_, p)| *p)
            .collect()
    }
}

/// The campaign's split by source, and its stored runs (read-only).
pub async fn load(
    db: &Path,
    campaign: &str,
) -> Result<(Split, Vec<crate::db::StoredRun>), ReportError> {
    let d = Database::open(db).await?;
    let counts = d.choose_campaign(Some(campaign)).await?;
    let rows = d.chirality_parts(campaign).await?;
    let runs = d.stored_runs(campaign).await?;
    let info = d.campaign_info(counts.clone()).await?;
    d.close().await;
    let mut s = Split::of(&rows);
    s.done = counts.done;
    s.jobs = counts.jobs;
    s.derived = counts.derived;
    s.revision = info.campaign.numerics.revision_label();
    s.particles = info.campaign.particles;
    s.builds = counts
        .builds
        .iter()
        .map(|(b, n)| format!("{b} ({n} results)"))
        .collect();
    Ok((s, runs))
}

/// Reads the campaign (default "sources") and writes `OUT/sources.md` with its figures in
/// `OUT/sources/`.
pub fn generate(db: &Path, campaign: &str, out: &Path) -> Result<PathBuf, ReportError> {
    let runtime = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .map_err(ReportError::io(db))?;
    let (s, runs) = runtime.block_on(load(db, campaign))?;
    let dir = out.join("sources");
    std::fs::create_dir_all(&dir).map_err(ReportError::io(&dir))?;
    let mut text = page(&s, &crate::db::shown_db(db), campaign);
    for flow in [Flow::Shear, Flow::Extension] {
        let figure = figure(&s, flow);
        if figure.has_data() {
            crate::plot::save(&figure, &dir, &figure.name)?;
            let _ = write!(
                text,
                "![{}](sources/{}.png)\n\n{}\n\n",
                figure.title, figure.name, figure.caption
            );
        }
    }
    let angles = angles::figures(&runs, &ANGLE_PHIS);
    if !angles.is_empty() {
        let _ = writeln!(
            text,
            "## Contacts by angle\n\nWhere around a particle the contacts sit, whether they \
             hold, and what they carry, against the angle of the contact normal to the flow \
             (docs/physics.md §4.2), shear at rate +1, ratchets against smooth and gear-like \
             particles.\n"
        );
    }
    for figure in angles {
        crate::plot::save(&figure, &dir, &figure.name)?;
        let _ = write!(
            text,
            "![{}](sources/{}.png)\n\n{}\n\n",
            figure.title, figure.name, figure.caption
        );
    }
    let path = out.join("sources.md");
    std::fs::write(&path, text).map_err(ReportError::io(&path))?;
    Ok(path)
}

fn cell(p: Option<Stat>) -> String {
    p.map_or_else(
        || "–".into(),
        |s| format!("{} {}", pm(s.mean, s.se), sign(&s)),
    )
}

/// The markdown before the figures.
pub fn page(s: &Split, db: &str, campaign: &str) -> String {
    let mut t = String::new();
    let _ = writeln!(t, "# What carries the odd response: λ/η by source\n");
    let _ = writeln!(
        t,
        "Generated by `oddflow report --sources --db {db}` from campaign `{campaign}` \
         (N = {}, numerics revision {}): {} of {} simulated jobs done ({} more derived by symmetry); builds: {}. Each run \
         stores its stress split by source (docs/physics.md §4.1), averaged over its own \
         detected steady state; the `chirality_parity` view gives the chirality-even part \
         ½(I + II) and the odd part ½(I − II) of each source's contribution to λ/η at rate \
         +1, with one standard error over seeds (ratchet II's values come from ratchet I's \
         mirror images where the campaign derives them). The mark after each value is its \
         sign at 95 % (Student t for the seeds): +, −, or 0 when the interval holds zero. \
         The imposed flow adds nothing to λ. The tangential part is split into engaged and \
         free teeth; Σ is lubrication + normal + tangential, which must equal λ/η to \
         rounding.\n",
        s.particles,
        s.revision,
        s.done,
        s.jobs - s.derived,
        s.derived,
        if s.builds.is_empty() {
            "none".into()
        } else {
            s.builds.join(", ")
        }
    );
    for flow in [Flow::Shear, Flow::Extension] {
        if s.phis(flow).is_empty() {
            continue;
        }
        for (odd, what) in [(true, "odd ½(I − II)"), (false, "even ½(I + II)")] {
            let _ = writeln!(t, "## {flow}: the {what} part of λ/η by source\n");
            if flow == Flow::Extension && !odd {
                let _ = writeln!(
                    t,
                    "In extension the reflection that maps the flow onto itself maps ratchet I \
                     onto ratchet II and reverses λ, so the even part vanishes by symmetry: with \
                     ratchet II derived from ratchet I's runs it is zero to the bit, an identity \
                     and not a measurement.\n"
                );
            }
            let mut head = String::from("| φ | seeds |");
            for p in PARTS {
                let _ = write!(head, " {} |", name(p));
            }
            head.push_str(" Σ |");
            let _ = writeln!(t, "{head}");
            let _ = writeln!(t, "|{}", "---|".repeat(PARTS.len() + 3));
            for phi in s.phis(flow) {
                let pick = |p: &str| {
                    s.get(flow, phi, p)
                        .and_then(|x| if odd { x.odd } else { x.even })
                };
                let seeds = pick("total").map_or(0, |x| x.n);
                let mut row = format!("| {} | {seeds} |", (phi as f64 / 1000.0));
                for p in PARTS {
                    let _ = write!(row, " {} |", cell(pick(p)));
                }
                let sum: Option<f64> = ["lubrication", "contact_normal", "contact_tangential"]
                    .iter()
                    .map(|p| pick(p).map(|x| x.mean))
                    .sum();
                let _ = write!(row, " {} |", sum.map_or_else(|| "–".into(), num));
                let _ = writeln!(t, "{row}");
            }
            t.push('\n');
        }
        let _ = writeln!(t, "{}", carriers(s, flow));
    }
    t
}

/// Per φ: the source whose odd contribution is largest in size, its share of the odd
/// part and its sign, and how the others compare.
fn carriers(s: &Split, flow: Flow) -> String {
    let mut t = format!("**Which source carries the odd part ({flow}).**");
    for phi in s.phis(flow) {
        let odd = |p: &str| s.get(flow, phi, p).and_then(|x| x.odd);
        let Some(total) = odd("total") else { continue };
        let parts = ["lubrication", "contact_normal", "contact_tangential"];
        let Some((best, b)) = parts
            .iter()
            .filter_map(|p| odd(p).map(|x| (*p, x)))
            .max_by(|a, b| a.1.mean.abs().total_cmp(&b.1.mean.abs()))
        else {
            continue;
        };
        let _ = write!(
            t,
            " At φ = {}: the odd part of λ/η is {} ({}); {} carries {} ({}, {} % of it)",
            (phi as f64 / 1000.0),
            pm(total.mean, total.se),
            sign(&total),
            name(best),
            pm(b.mean, b.se),
            sign(&b),
            num(100.0 * b.mean / total.mean)
        );
        let others: Vec<String> = parts
            .iter()
            .filter(|p| **p != best)
            .filter_map(|p| odd(p).map(|x| format!("{} {}", name(p), pm(x.mean, x.se))))
            .collect();
        let _ = write!(t, "; {}.", others.join(", "));
    }
    t.push('\n');
    t
}

/// The even and odd parts of each source's contribution to λ/η against φ, one flow.
pub fn figure(s: &Split, flow: Flow) -> crate::plot::Figure {
    use crate::plot::{Figure, Panel, Point, Series, SeriesStyle};
    let panel = |title: &str, odd: bool| Panel {
        title: title.into(),
        x_label: "φ".into(),
        y_label: "contribution to λ/η".into(),
        log_x: false,
        log_y: false,
        series: PARTS
            .iter()
            .enumerate()
            .map(|(k, part)| {
                let (r, g, b, marker) = crate::plot::PART_STYLES[k];
                let points = s
                    .phis(flow)
                    .into_iter()
                    .filter_map(|phi| {
                        let p = s.get(flow, phi, part)?;
                        let v = if odd { p.odd } else { p.even }?;
                        Some(Point {
                            x: phi as f64 / 1000.0,
                            y: v.mean,
                            se: v.se,
                        })
                    })
                    .collect();
                Series {
                    label: name(part).into(),
                    style: SeriesStyle {
                        color: plotters::style::RGBColor(r, g, b),
                        marker,
                    },
                    points,
                }
            })
            .collect(),
    };
    Figure {
        name: format!("sources_{flow}"),
        title: format!("λ/η by source, {flow}: chirality-even and -odd parts"),
        caption: format!(
            "{flow}, rate +1: the chirality-even part ½(I + II) (left) and the odd part \
             ½(I − II) (right) of λ/η (black) and of each source's contribution to it, \
             against φ; error bars one standard error over seeds. Engaged and free teeth \
             split the tangential contact's part."
        ),
        panels: vec![panel("even ½(I + II)", false), panel("odd ½(I − II)", true)],
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(part: &str, phi: f64, even: f64, odd: f64, sign: i32) -> ChiralityPartRow {
        ChiralityPartRow {
            flow: Flow::Shear,
            phi,
            sign,
            part: part.into(),
            even: Some(even),
            odd: Some(odd),
            se: Some(0.01),
            seeds: 3,
        }
    }

    /// Rows group by flow and φ at rate +1 only, and the page names the largest odd
    /// carrier with its share.
    #[test]
    fn the_split_names_the_largest_carrier_of_the_odd_part() {
        let rows = vec![
            row("total", 0.7, -0.04, -0.15, 1),
            row("lubrication", 0.7, 0.01, 0.01, 1),
            row("contact_normal", 0.7, -0.05, -0.18, 1),
            row("contact_tangential", 0.7, 0.0, 0.02, 1),
            row("total", 0.7, 9.0, 9.0, -1),
        ];
        let s = Split::of(&rows);
        assert_eq!(s.cells.len(), 1);
        assert_eq!(
            s.get(Flow::Shear, 700, "total").unwrap().odd.unwrap().mean,
            -0.15
        );
        let text = carriers(&s, Flow::Shear);
        assert!(
            text.contains("normal contact carries -0.1800 ± 0.01000"),
            "{text}"
        );
        assert!(text.contains("120.0 % of it"), "{text}");
        let page = page(&s, "db", "sources");
        // Σ of the three parts
        assert!(page.contains("| -0.1500 |"), "{page}");
    }
}
