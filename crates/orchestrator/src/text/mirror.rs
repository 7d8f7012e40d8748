//! The mirror-consistency line of the summary: how the runs of mirror-image state points
//! compare, and whether comparing them means anything at this length.

use super::table::cell_human;
use crate::store::{Cell, Table};

/// Fewest seeds behind any state point of the table.
pub(super) fn min_seeds(agg: &Table) -> Option<i64> {
    let n = agg.column("n")?;
    agg.rows
        .iter()
        .filter_map(|r| match r.get(n) {
            Some(Cell::Int(k)) => Some(*k),
            _ => None,
        })
        .min()
}

/// The fewest seeds per state point for which the standard error over seeds, and so the
/// z of a comparison between independent runs, means something: with two it rests on a
/// single degree of freedom.
pub const MIN_SEEDS_TO_COMPARE: i64 = 3;

/// The shortest averaging window (strain) over which runs from different starting
/// configurations are compared: over a shorter one their means still carry the start.
pub const MIN_WINDOW_TO_COMPARE: f64 = 2.0;

/// Why comparing independent runs would mean nothing at this length (too few seeds per
/// point, or too short an averaging window), if it would.
fn too_short_to_compare(min_seeds: Option<i64>, window: Option<f64>) -> Option<String> {
    let mut why = Vec::new();
    if let Some(n) = min_seeds.filter(|&n| n < MIN_SEEDS_TO_COMPARE) {
        why.push(format!(
            "{n} seeds per point ({MIN_SEEDS_TO_COMPARE} needed)"
        ));
    }
    if let Some(w) = window.filter(|&w| w < MIN_WINDOW_TO_COMPARE) {
        why.push(format!(
            "an averaging window of {w} strain ({MIN_WINDOW_TO_COMPARE} needed)"
        ));
    }
    (!why.is_empty()).then(|| why.join(" and "))
}

pub(super) fn mirror_line(mirror: &Table, min_seeds: Option<i64>, window: Option<f64>) -> String {
    let Some(zi) = mirror.column("z") else {
        return String::new();
    };
    let zs: Vec<(f64, &Vec<Cell>)> = mirror
        .rows
        .iter()
        .filter_map(|r| match r.get(zi) {
            Some(Cell::Value(Some(z))) => Some((z.abs(), r)),
            _ => None,
        })
        .collect();
    let Some((worst, row)) = zs.iter().max_by(|a, b| a.0.total_cmp(&b.0)) else {
        return "mirror consistency: no mirror pair simulated on both sides with two or more seeds\n".into();
    };
    // pairs whose partner started from the mirrored configuration agree exactly
    let exact = zs.iter().filter(|(z, _)| *z == 0.0).count();
    let statistical = zs.len() - exact;
    let beyond = zs.iter().filter(|(z, _)| *z > 3.0).count();
    let text = |name: &str| {
        mirror
            .column(name)
            .and_then(|i| row.get(i))
            .map(cell_human)
            .unwrap_or_default()
    };
    let caveat = match min_seeds {
        Some(n) if n < 5 && statistical > 0 => {
            format!(" [only {n} seeds per point: the standard errors, and so z, are rough]")
        }
        _ => String::new(),
    };
    let exact_text = if exact > 0 {
        format!("{exact} exact (partner started from the mirrored configuration: difference 0); ")
    } else {
        String::new()
    };
    if statistical == 0 {
        return format!(
            "mirror consistency: {} comparisons, all exact (every partner started from the mirrored configuration: difference 0)\n",
            zs.len()
        );
    }
    if let Some(why) = too_short_to_compare(min_seeds, window) {
        return format!(
            "mirror consistency: {} comparisons, {exact_text}the {statistical} between independent runs are not meaningful at this length and not shown: {why}\n",
            zs.len()
        );
    }
    format!(
        "mirror consistency: {} comparisons, {exact_text}{statistical} between independent runs, {beyond} of them beyond 3 standard errors; largest |z| = {worst:.2} \
         ({} {} {}{} vs {}{} phi={}, {}){caveat}\n",
        zs.len(),
        text("flow"),
        text("quantity"),
        text("model_a"),
        text("sign_a"),
        text("model_b"),
        text("sign_b"),
        text("phi"),
        text("relation"),
    )
}
