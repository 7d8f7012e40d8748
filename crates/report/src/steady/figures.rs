//! The steady-state figures: one per observable, a panel per φ, a line per model.

use oddflow_runner::Model;

use super::{BIN, RunAnalysis, group, mean_se};
use crate::model_style;
use crate::plot::{Figure, Marker, Panel, Point, Series, SeriesStyle};

const OBS: [(&str, &str, usize); 4] = [
    ("z", "Z", 1),
    ("eta", "η/η0", 2),
    ("lambda_over_eta", "λ/η", 3),
    ("fabric_d", "F:D̂ (contact fabric)", 4),
];

/// The figures of one N: one per observable, a panel per φ, a line per model (bin means
/// averaged over seeds) and a star at each model's median detected start.
pub fn figures(runs: &[RunAnalysis], particles: usize) -> Vec<Figure> {
    let groups = group(runs);
    let mut phis: Vec<i64> = groups
        .keys()
        .filter(|k| k.0 == particles)
        .map(|k| k.2)
        .collect();
    phis.sort_unstable();
    phis.dedup();
    OBS.iter()
        .map(|&(name, label, col)| {
            let panels = phis
                .iter()
                .map(|&p| {
                    let mut series = Vec::new();
                    for model in Model::ALL {
                        let Some(rs) = groups.get(&(particles, model, p)) else {
                            continue;
                        };
                        let len = rs.iter().map(|r| r.bins.len()).min().unwrap_or(0);
                        let points: Vec<Point> = (0..len)
                            .map(|b| {
                                let v: Vec<f64> = rs.iter().map(|r| r.bins[b][col]).collect();
                                let (y, se) = mean_se(&v);
                                Point {
                                    x: rs[0].bins[b][0],
                                    y,
                                    se,
                                }
                            })
                            .collect();
                        let mut starts: Vec<f64> =
                            rs.iter().map(|r| r.detected.steady.from_strain).collect();
                        starts.sort_by(f64::total_cmp);
                        let start = starts[starts.len() / 2];
                        let (lo, hi) = points.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), q| {
                            (a.min(q.y), b.max(q.y))
                        });
                        let style = model_style(model);
                        series.push(Series {
                            label: model.to_string(),
                            style,
                            points,
                        });
                        if lo.is_finite() {
                            // a vertical line at the median detected start
                            series.push(Series {
                                label: format!("{model}: detected start (median)"),
                                style: SeriesStyle {
                                    color: style.color,
                                    marker: Marker::Star,
                                },
                                points: vec![
                                    Point { x: start, y: lo, se: None },
                                    Point { x: start, y: hi, se: None },
                                ],
                            });
                        }
                    }
                    Panel {
                        title: format!("φ = {:.2}", p as f64 / 1000.0),
                        x_label: "strain".into(),
                        y_label: label.into(),
                        log_x: false,
                        log_y: false,
                        series,
                    }
                })
                .collect();
            Figure {
                name: format!("steady_{name}_n{particles}"),
                title: format!("{label} against strain, shear, N = {particles}"),
                caption: format!(
                    "{label} in bins of {BIN} strain, mean over seeds (bars: seed scatter), with each model's median detected start (vertical line between stars)"
                ),
                panels,
            }
        })
        .collect()
}
