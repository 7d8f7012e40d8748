//! The paper's figures as data: which quantity of which flow goes in which panel, and one
//! colour and marker per model used in every panel (smooth, gear, ratchet I = ratchet-cw,
//! ratchet II = ratchet-ccw). Values are at one rate sign (positive by default, the
//! paper's convention); error bars are one standard error over seeds.

use oddflow_runner::{Flow, Model};
use plotters::style::RGBColor;

use crate::data::{ChiralityParityRow, Quantity, Tables, model_label};
use crate::plot::{Figure, Marker, Panel, Point, Series, SeriesStyle};

/// The style of a model, the same in every figure.
pub fn model_style(model: Model) -> SeriesStyle {
    match model {
        Model::Smooth => SeriesStyle {
            color: RGBColor(31, 119, 180),
            marker: Marker::Circle,
        },
        Model::Gear => SeriesStyle {
            color: RGBColor(60, 60, 60),
            marker: Marker::Square,
        },
        Model::RatchetCw => SeriesStyle {
            color: RGBColor(214, 39, 40),
            marker: Marker::TriangleUp,
        },
        Model::RatchetCcw => SeriesStyle {
            color: RGBColor(44, 160, 44),
            marker: Marker::TriangleDown,
        },
        Model::Coulomb => SeriesStyle {
            color: RGBColor(140, 86, 75),
            marker: Marker::Diamond,
        },
    }
}

/// Style of chirality-even parts.
const EVEN: SeriesStyle = SeriesStyle {
    color: RGBColor(148, 103, 189),
    marker: Marker::Diamond,
};
/// Style of chirality-odd parts.
const ODD: SeriesStyle = SeriesStyle {
    color: RGBColor(255, 127, 14),
    marker: Marker::Star,
};

/// Which values the figures show.
#[derive(Clone, Copy, Debug)]
struct Source<'a> {
    tables: &'a Tables,
    sign: i32,
}

impl Source<'_> {
    fn model_series(&self, flow: Flow, model: Model, q: Quantity) -> Series {
        let points = self
            .tables
            .aggregates
            .phis(flow)
            .into_iter()
            .filter_map(|phi| {
                self.tables
                    .aggregates
                    .get(flow, model, phi, self.sign, q)
                    .map(|e| Point {
                        x: phi,
                        y: e.mean,
                        se: e.se,
                    })
            })
            .collect();
        Series {
            label: model_label(model).into(),
            style: model_style(model),
            points,
        }
    }

    fn all_models(&self, flow: Flow, q: Quantity) -> Vec<Series> {
        Model::ALL
            .iter()
            .map(|&m| self.model_series(flow, m, q))
            .filter(|s| !s.points.is_empty())
            .collect()
    }

    fn parity_series(&self, flow: Flow, q: Quantity) -> Vec<Series> {
        let rows: Vec<&ChiralityParityRow> = self
            .tables
            .chirality_parity
            .iter()
            .filter(|r| r.flow == flow && r.sign == self.sign && r.quantity == q)
            .collect();
        let series =
            |label: &str, style: SeriesStyle, part: fn(&ChiralityParityRow) -> f64| Series {
                label: label.into(),
                style,
                points: rows
                    .iter()
                    .map(|r| Point {
                        x: r.phi,
                        y: part(r),
                        se: r.se,
                    })
                    .collect(),
            };
        if rows.is_empty() {
            return Vec::new();
        }
        vec![
            series("even ½(I + II)", EVEN, |r| r.even),
            series("odd ½(I − II)", ODD, |r| r.odd),
        ]
    }

    fn rate_text(&self) -> &'static str {
        if self.sign > 0 { "ṡ > 0" } else { "ṡ < 0" }
    }

    fn panel(&self, flow: Flow, title: &str, y_label: &str, series: Vec<Series>) -> Panel {
        Panel {
            title: format!("{title} ({flow}, {})", self.rate_text()),
            x_label: "areal fraction φ".into(),
            y_label: y_label.into(),
            log_x: false,
            log_y: false,
            series,
        }
    }
}

fn figure(name: &str, title: &str, caption: &str, panels: Vec<Panel>) -> Figure {
    Figure {
        name: name.into(),
        title: title.into(),
        caption: caption.into(),
        panels,
    }
}

/// The line figures of the paper (2a, 3a–d, 4a–d), at rate sign `sign`.
pub fn paper_figures(tables: &Tables, sign: i32) -> Vec<Figure> {
    let src = Source { tables, sign };
    let mut out = shear_figures(&src);
    out.extend(extension_figures(&src));
    out
}

fn shear_figures(src: &Source<'_>) -> Vec<Figure> {
    let s = Flow::Shear;
    let mut eta = src.panel(
        s,
        "shear viscosity",
        "η/η0",
        src.all_models(s, Quantity::Eta),
    );
    eta.log_y = true;
    vec![
        figure(
            "fig2a_shear_z",
            "Fig. 2a: contact number",
            "Average contact number Z against φ in simple shear.",
            vec![src.panel(s, "contact number", "Z", src.all_models(s, Quantity::Z))],
        ),
        figure(
            "fig3a_shear_viscosity",
            "Fig. 3a: shear viscosity",
            "Relative shear viscosity η/η0 (log scale).",
            vec![eta],
        ),
        figure(
            "fig3b_shear_lambda_over_eta_theta",
            "Fig. 3b: λ/η and reorientation angle θ",
            "λ/η = N1/(2σxy) and θ = ½ atan2(λ, η) in radians.",
            vec![
                src.panel(s, "λ/η", "λ/η", src.all_models(s, Quantity::LambdaOverEta)),
                src.panel(
                    s,
                    "reorientation angle",
                    "θ (rad)",
                    src.all_models(s, Quantity::Theta),
                ),
            ],
        ),
        figure(
            "fig3c_shear_lambda_over_eta_parity",
            "Fig. 3c: chirality-even and -odd parts of λ/η",
            "½(ratchet I ± ratchet II) of λ/η.",
            vec![src.panel(
                s,
                "ratchets, λ/η",
                "λ/η parts",
                src.parity_series(s, Quantity::LambdaOverEta),
            )],
        ),
        figure(
            "fig3d_shear_psi1",
            "Fig. 3d: first normal stress coefficient Ψ1/(2η0)",
            "Ψ1/(2η0) = sgn(ṡ)λ/η0 for all models, and its chirality-even and -odd parts.",
            vec![
                src.panel(
                    s,
                    "all models",
                    "Ψ1/(2η0)",
                    src.all_models(s, Quantity::Psi1Half),
                ),
                src.panel(
                    s,
                    "ratchets, parts",
                    "Ψ1/(2η0) parts",
                    src.parity_series(s, Quantity::Psi1Half),
                ),
            ],
        ),
    ]
}

fn extension_figures(src: &Source<'_>) -> Vec<Figure> {
    let e = Flow::Extension;
    let mut eta = src.panel(
        e,
        "extensional viscosity",
        "η/η0",
        src.all_models(e, Quantity::Eta),
    );
    eta.log_y = true;
    vec![
        figure(
            "fig4a_extension_z",
            "Fig. 4a: contact number",
            "Average contact number Z in planar extension.",
            vec![src.panel(e, "contact number", "Z", src.all_models(e, Quantity::Z))],
        ),
        figure(
            "fig4b_extension_viscosity",
            "Fig. 4b: extensional viscosity",
            "Relative extensional viscosity η/η0 (log scale).",
            vec![eta],
        ),
        figure(
            "fig4c_extension_lambda_over_eta_theta",
            "Fig. 4c: λ/η and reorientation angle θ",
            "λ/η and θ = ½ atan2(λ, η) in planar extension.",
            vec![
                src.panel(e, "λ/η", "λ/η", src.all_models(e, Quantity::LambdaOverEta)),
                src.panel(
                    e,
                    "reorientation angle",
                    "θ (rad)",
                    src.all_models(e, Quantity::Theta),
                ),
            ],
        ),
        figure(
            "fig4d_extension_lambda_parity",
            "Fig. 4d: chirality-even and -odd parts of λ/(2η0)",
            "½(ratchet I ± ratchet II) of λ/(2η0).",
            vec![src.panel(
                e,
                "ratchets, λ/(2η0)",
                "λ/(2η0) parts",
                src.parity_series(e, Quantity::LambdaHalf),
            )],
        ),
    ]
}
