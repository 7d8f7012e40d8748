//! The front's tables and figure from its logged runs: every run with its cost and its
//! errors (Markdown and front.csv), per scene the order of convergence of every
//! integrator and the cheapest accurate setting, and one log–log panel per scene of
//! error (a) against cost with one series per integrator.

use super::log::Record;
use crate::Section;
use crate::figure::{log_log_panel, series, write};
use crate::stats::order_of_convergence;
use crate::table_csv::push_row;
use oddflow_report::plot::{Panel, integrator_style};
use oddflow_runner::Integrator;
use std::fmt::Write as _;
use std::path::Path;

/// Seeds of a campaign point: σ₅ is the standard error of a point with this many.
const SEEDS_PER_POINT: f64 = 5.0;

const INTRO: &str = "Reference: midpoint with d_max = 5e-4. Cost: CPU seconds per strain unit. Error (a): RMS deviation of η(γ) from the reference over the first strain unit, relative to its mean. Error (b): |η − η_ref| and |λ/η − (λ/η)_ref| over strain 2 … end, in units of the combined standard error σ of the two runs. σ₅ = se_ref/√5 is the standard error of a five-seed campaign point of this size and window; a single-seed comparison resolves differences down to σ ≈ √2·se ≈ 3σ₅ only.\n\n";

const RUNS_HEAD: &str = "| scene | integrator | d_max | s per strain | steps per strain | error (a) | η ± se | Δη/σ | λ/η ± se | Δ(λ/η)/σ |\n|---|---|---|---|---|---|---|---|---|---|\n";

const CSV_HEAD: &str = "scene,integrator,d_max,seconds_per_strain,steps_per_strain,error_a,eta,eta_se,d_eta_sigma,loe,loe_se,d_loe_sigma,failure\n";

const TAIL: &str = "\nThe order is the log–log slope of error (a) against d_max; trajectories of dense suspensions decorrelate, so (a) measures integration error only while the runs still follow each other.\n";

/// The summary table's header: one order column per integrator.
fn summary_head() -> String {
    let orders: String = Integrator::ALL
        .iter()
        .map(|i| format!(" order ({}) |", i.name()))
        .collect();
    let rule = "---|".repeat(4 + Integrator::ALL.len() + 1);
    format!(
        "\n### Order of convergence and cheapest accurate setting\n\n| scene | reference η | reference λ/η | σ₅ (η) |{orders} cheapest setting with \\|Δ\\| < σ in η and λ/η, and \\|Δ\\| < 2σ at every smaller d_max of its integrator |\n|{rule}\n"
    )
}

/// The tables being written.
#[derive(Default)]
struct Out {
    runs: String,
    csv: String,
    summary: String,
    panels: Vec<Panel>,
}

/// |Δη|/σ and |Δ(λ/η)|/σ of a run's values against the reference's.
fn sigmas(v: &[f64; 7], rv: &[f64; 7]) -> (f64, f64) {
    let de = (v[3] - rv[3]).abs() / (v[4].powi(2) + rv[4].powi(2)).sqrt();
    let dl = (v[5] - rv[5]).abs() / (v[6].powi(2) + rv[6].powi(2)).sqrt();
    (de, dl)
}

/// The cheapest accurate setting so far: (cost, text).
type Cheapest = Option<(f64, String)>;

/// The runs of one integrator in one scene: their rows, and the candidates for the
/// cheapest accurate setting. Returns its order and its (cost, error (a)) points.
fn integrator_rows(
    key: &str,
    integrator: &str,
    runs: &[&Record],
    rv: &[f64; 7],
    out: &mut Out,
    cheapest: &mut Cheapest,
) -> anyhow::Result<(f64, Vec<(f64, f64)>)> {
    let (mut errs, mut points) = (Vec::new(), Vec::new());
    for run in runs {
        let v = match &run.values {
            Ok(v) => *v,
            Err(e) => {
                // the reason without the scene's debug dump
                let e = e.rsplit("}: ").next().unwrap_or(e);
                writeln!(
                    out.runs,
                    "| {key} | {integrator} | {} | failed: {e} | | | | | | |",
                    run.d_max
                )?;
                let mut row = vec![
                    key.to_string(),
                    integrator.to_string(),
                    run.d_max.to_string(),
                ];
                row.extend(std::iter::repeat_n(String::new(), 9));
                row.push(e.to_string());
                push_row(&mut out.csv, &row)?;
                continue;
            }
        };
        let [cost, steps, ea, eta, eta_se, loe, loe_se] = v;
        let (de, dl) = sigmas(&v, rv);
        writeln!(
            out.runs,
            "| {key} | {integrator} | {} | {cost:.3} | {steps:.0} | {ea:.2e} | {eta:.2} ± {eta_se:.2} | {de:.1} | {loe:.4} ± {loe_se:.4} | {dl:.1} |",
            run.d_max,
        )?;
        push_row(
            &mut out.csv,
            [
                key.to_string(),
                integrator.to_string(),
                run.d_max.to_string(),
                format!("{cost:.5}"),
                format!("{steps:.1}"),
                format!("{ea:.4e}"),
                format!("{eta:.5}"),
                format!("{eta_se:.5}"),
                format!("{de:.3}"),
                format!("{loe:.6}"),
                format!("{loe_se:.6}"),
                format!("{dl:.3}"),
                String::new(),
            ],
        )?;
        errs.push((run.d_max, ea));
        points.push((cost, ea.max(1e-12)));
        // robust to a lucky coarse run: every finer step of this integrator must
        // agree too (within 2σ), and none of them may have failed
        let finer_agree = runs.iter().filter(|r| r.d_max < run.d_max).all(|r| {
            r.values.as_ref().is_ok_and(|w| {
                let (a, b) = sigmas(w, rv);
                a < 2.0 && b < 2.0
            })
        });
        let accurate = de < 1.0 && dl < 1.0 && finer_agree;
        if accurate && cheapest.as_ref().is_none_or(|c| cost < c.0) {
            let text = format!(
                "{integrator} d_max = {} ({cost:.3} s per strain)",
                run.d_max
            );
            *cheapest = Some((cost, text));
        }
    }
    Ok((order_of_convergence(&errs), points))
}

/// One scene: the rows of its runs, its summary row and its panel.
fn scene_block(key: &str, records: &[Record], out: &mut Out) -> anyhow::Result<()> {
    let Some(reference) = records.iter().find(|r| r.scene == key && r.reference) else {
        return Ok(());
    };
    let rv = match &reference.values {
        Ok(v) => *v,
        Err(e) => {
            let blanks = " |".repeat(2 + Integrator::ALL.len() + 1);
            writeln!(out.summary, "| {key} | reference failed: {e} |{blanks}")?;
            return Ok(());
        }
    };
    let mut orders = String::new();
    let mut cheapest = None;
    let mut plotted = Vec::new();
    for integrator in Integrator::ALL {
        let name = integrator.name();
        let runs: Vec<&Record> = records
            .iter()
            .filter(|r| r.scene == key && !r.reference && r.integrator == name)
            .collect();
        let (order, points) = integrator_rows(key, name, &runs, &rv, out, &mut cheapest)?;
        write!(orders, " {order:.2} |")?;
        plotted.push(series(name.into(), integrator_style(integrator), &points));
    }
    let sigma5 = rv[4] / SEEDS_PER_POINT.sqrt();
    writeln!(
        out.summary,
        "| {key} | {:.2} ± {:.2} | {:.4} ± {:.4} | {sigma5:.2} |{orders} {} |",
        rv[3],
        rv[4],
        rv[5],
        rv[6],
        cheapest.map(|c| c.1).unwrap_or_else(|| "none".into())
    )?;
    out.panels
        .push(log_log_panel(key, "CPU s per strain", "error (a)", plotted));
    Ok(())
}

/// The front's tables (Markdown, front.csv, the figure front.svg/png) from its logged
/// runs; `size` is (N, strain) when the runs are this bench's own.
pub(crate) fn front_tables(
    dir: &Path,
    records: &[Record],
    size: Option<(usize, f64)>,
) -> anyhow::Result<String> {
    let mut md = match size {
        Some((n, strain)) => format!(
            "## Cost against error (N = {n}, {strain} strain units, one fixed initial state per scene)\n\n"
        ),
        None => String::from("## Cost against error (from logged runs)\n\n"),
    };
    md.push_str(INTRO);
    md.push_str(RUNS_HEAD);
    let mut out = Out {
        csv: CSV_HEAD.into(),
        summary: summary_head(),
        ..Out::default()
    };
    let mut scenes: Vec<&str> = Vec::new();
    for r in records {
        if !scenes.contains(&r.scene.as_str()) {
            scenes.push(&r.scene);
        }
    }
    for key in scenes {
        scene_block(key, records, &mut out)?;
    }
    std::fs::write(Section::Front.file(dir, ".csv"), &out.csv)?;
    let title = "transient error (a) against cost";
    write(dir, Section::Front.name(), title, out.panels)?;
    md.push_str(&out.runs);
    md.push_str(&out.summary);
    md.push_str(TAIL);
    Ok(md)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Cells of a Markdown table row (pipes escaped as `\|` stay inside their cell).
    fn cells(row: &str) -> usize {
        row.replace("\\|", "").matches('|').count() - 1
    }

    fn record(integrator: Integrator, d_max: f64, ea: f64, reference: bool) -> Record {
        Record {
            scene: "smooth-shear-0.7".into(),
            reference,
            integrator: integrator.name().into(),
            d_max,
            values: Ok([1e-3 / d_max, 1.0 / d_max, ea, 26.7, 0.5, -0.09, 0.02]),
        }
    }

    #[test]
    fn every_integrator_gets_its_order_column() {
        // error (a) = c d^p with a different p per integrator: the summary row shows
        // every p, in the header's column
        let mut records = vec![record(Integrator::Midpoint, 5e-4, 0.0, true)];
        let orders = [1.0, 2.0, 1.5, 0.5, 3.0];
        for (&i, &p) in Integrator::ALL.iter().zip(&orders) {
            for d in [4e-3, 2e-3, 1e-3] {
                records.push(record(i, d, 0.2 * (d / 1e-3f64).powf(p), false));
            }
        }
        let mut out = Out {
            summary: summary_head(),
            ..Out::default()
        };
        scene_block("smooth-shear-0.7", &records, &mut out).expect("tables");
        let rows: Vec<&str> = out.summary.lines().filter(|l| l.starts_with('|')).collect();
        assert_eq!(rows.len(), 3, "{}", out.summary);
        let columns = 4 + Integrator::ALL.len() + 1;
        assert_eq!(cells(rows[0]), columns);
        assert_eq!(rows[1].matches("---").count(), columns);
        assert_eq!(cells(rows[2]), columns);
        let row: Vec<&str> = rows[2].split('|').map(str::trim).collect();
        for (k, i) in Integrator::ALL.iter().enumerate() {
            let head: Vec<&str> = rows[0].split('|').map(str::trim).collect();
            assert_eq!(head[5 + k], format!("order ({})", i.name()));
            assert_eq!(row[5 + k], format!("{:.2}", orders[k]), "{}", i.name());
        }
        assert_eq!(out.panels.len(), 1);
        assert_eq!(out.panels[0].series.len(), Integrator::ALL.len());
        // every run is in the CSV, each line with the header's 13 fields
        assert_eq!(out.csv.lines().count(), 15);
    }

    #[test]
    fn a_failed_run_keeps_the_csv_columns() {
        let mut records = vec![record(Integrator::Midpoint, 5e-4, 0.0, true)];
        let mut failed = record(Integrator::Euler, 1.6e-2, 0.0, false);
        failed.values = Err("Scene { .. }: numerical failure at strain 1.0".into());
        records.push(failed);
        let mut out = Out::default();
        scene_block("smooth-shear-0.7", &records, &mut out).expect("tables");
        let line = out.csv.lines().next().expect("one line");
        assert_eq!(line.split(',').count(), CSV_HEAD.trim().split(',').count());
        assert!(line.ends_with(",numerical failure at strain 1.0"), "{line}");
    }
}
