//! The rules page's figures: per flow and quantity the even and odd parts of every
//! variant, and the lifetime of engagements.

use oddflow_runner::{Flow, Model};
use plotters::style::RGBColor;

use crate::data::{Aggregates, Quantity};
use crate::model_style;
use crate::plot::{Figure, Marker, Panel, Point, Series, SeriesStyle};
use crate::variants::{RulesData, parts, variant_name};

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

/// The quantities with a figure; Ψ1 in shear only.
const QUANTITIES: [Quantity; 6] = [
    Quantity::Z,
    Quantity::Eta,
    Quantity::LambdaOverEta,
    Quantity::Theta,
    Quantity::Psi1Half,
    Quantity::StuckFraction,
];

/// The figures: per flow and quantity, the even part (with smooth and gear for scale) and
/// the odd part of every variant.
pub fn figures(data: &RulesData) -> Vec<Figure> {
    let mut out = Vec::new();
    for flow in [Flow::Shear, Flow::Extension] {
        for q in QUANTITIES {
            if flow == Flow::Extension && q == Quantity::Psi1Half {
                continue;
            }
            out.push(parts_figure(data, flow, q));
        }
    }
    out.push(lifetime_figure(data));
    out
}

/// The even part (with smooth and gear for scale) and the odd part of one quantity.
fn parts_figure(data: &RulesData, flow: Flow, q: Quantity) -> Figure {
    let (mut even, odd) = variant_series(data, flow, q);
    if let Some((_, a)) = data.variants.first() {
        even.extend(reference_series(a, flow, q));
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
    Figure {
        name: format!("rules_{}_{}", flow.name(), q.name()),
        title: format!("{} in {flow}: the rules side by side", q.symbol()),
        caption: format!(
            "{} in {flow} at ṡ > 0: chirality-even part ½(I + II) with smooth and gear-like particles (left), odd part ½(I − II) (right), one series per rule; error bars one standard error over seeds.",
            q.symbol()
        ),
        panels: vec![
            panel("even part ½(I + II)", even),
            panel("odd part ½(I − II)", odd),
        ],
    }
}

/// One (even, odd) series per variant.
fn variant_series(data: &RulesData, flow: Flow, q: Quantity) -> (Vec<Series>, Vec<Series>) {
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
    (even, odd)
}

/// Smooth and gear-like particles, where they have points.
fn reference_series(a: &Aggregates, flow: Flow, q: Quantity) -> Vec<Series> {
    let mut out = Vec::new();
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
            out.push(Series {
                label: crate::data::model_label(m).into(),
                style: model_style(m),
                points,
            });
        }
    }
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
