//! One line panel: axes with labels, a zero line when zero is in range, error bars of one
//! standard error, markers joined by thin lines, and a legend. Either axis is logarithmic
//! when the panel asks for it and every value allows it.

use std::ops::Range;

use plotters::coord::Shift;
use plotters::coord::ranged1d::{AsRangedCoord, ValueFormatter};
use plotters::prelude::*;

use super::{FAMILY, Marker, Panel};
use crate::format::tick;

type PlotResult<DB> = Result<(), DrawingAreaErrorKind<<DB as DrawingBackend>::ErrorType>>;

/// Marker half-size in pixels.
const MARKER: f64 = 5.5;

/// The outline of a marker, in pixel offsets from its centre; every shape is a polygon so
/// that markers of all series have one element type (data points and legend alike).
fn marker_outline(m: Marker) -> Vec<(i32, i32)> {
    let poly = |pts: &[(f64, f64)]| -> Vec<(i32, i32)> {
        pts.iter()
            .map(|&(x, y)| ((x * MARKER).round() as i32, (y * MARKER).round() as i32))
            .collect()
    };
    let ring = |n: usize, r: f64, r2: f64, phase: f64| -> Vec<(f64, f64)> {
        (0..n)
            .map(|k| {
                let rad = if k % 2 == 0 { r } else { r2 };
                let a = phase + std::f64::consts::TAU * k as f64 / n as f64;
                (rad * a.cos(), rad * a.sin())
            })
            .collect()
    };
    let up = std::f64::consts::FRAC_PI_2;
    let points = match m {
        Marker::Circle => ring(16, 1.0, 1.0, 0.0),
        Marker::Square => vec![(-0.85, -0.85), (0.85, -0.85), (0.85, 0.85), (-0.85, 0.85)],
        Marker::TriangleUp => ring(3, 1.2, 1.2, -up),
        Marker::TriangleDown => ring(3, 1.2, 1.2, up),
        Marker::Diamond => vec![(0.0, -1.2), (1.0, 0.0), (0.0, 1.2), (-1.0, 0.0)],
        Marker::Star => ring(10, 1.3, 0.55, -up),
    };
    poly(&points)
}

/// x range: the data's span with a margin (a default φ span when empty); on a log axis
/// the margin is a factor, and the range is `None` unless every x is positive.
fn x_range(panel: &Panel, log: bool) -> Option<Range<f64>> {
    let xs = panel
        .series
        .iter()
        .flat_map(|s| s.points.iter().map(|p| p.x));
    let (lo, hi) = xs.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
        (a.min(x), b.max(x))
    });
    match (lo.is_finite(), log) {
        (true, true) => (lo > 0.0).then(|| (lo / 1.3)..(hi * 1.3)),
        (true, false) => Some((lo - 0.03)..(hi + 0.03)),
        (false, true) => None,
        (false, false) => Some(0.25..0.8),
    }
}

/// Ticks of a log axis over `range` (positive): 1, 2 and 5 times the powers of ten
/// inside it, or every integer multiple of them when that gives fewer than three.
pub(crate) fn log_ticks(range: &Range<f64>) -> Vec<f64> {
    let pick = |mantissas: &[f64]| -> Vec<f64> {
        let (first, last) = (
            range.start.log10().floor() as i32,
            range.end.log10().ceil() as i32,
        );
        (first..=last)
            .flat_map(|e| mantissas.iter().map(move |m| m * 10f64.powi(e)))
            .filter(|v| range.contains(v))
            .collect()
    };
    let ticks = pick(&[1.0, 2.0, 5.0]);
    if ticks.len() >= 3 {
        ticks
    } else {
        pick(&[1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0])
    }
}

/// Smallest and largest y including error bars.
fn y_extent(panel: &Panel) -> Option<(f64, f64)> {
    let ys = panel
        .series
        .iter()
        .flat_map(|s| s.points.iter())
        .flat_map(|p| {
            let e = p.se.unwrap_or(0.0);
            [p.y - e, p.y + e]
        });
    let (lo, hi) = ys
        .filter(|y| y.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), y| {
            (a.min(y), b.max(y))
        });
    lo.is_finite().then_some((lo, hi))
}

/// The data's y span, padded, with room at the top for the legend.
fn linear_range((lo, hi): (f64, f64)) -> Range<f64> {
    let pad = if hi > lo {
        0.06 * (hi - lo)
    } else {
        0.5 * lo.abs().max(1e-3)
    };
    (lo - pad)..(hi + pad + LEGEND_ROOM * (hi - lo + 2.0 * pad))
}

/// Fraction of the data span added above the data for the legend.
const LEGEND_ROOM: f64 = 0.3;

/// Draws one panel into `area`.
pub(crate) fn draw_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    panel: &Panel,
) -> PlotResult<DB> {
    let mut builder = ChartBuilder::on(area);
    builder
        .caption(&panel.title, (FAMILY, 18))
        .margin(12)
        .x_label_area_size(46)
        .y_label_area_size(74);
    match x_range(panel, panel.log_x) {
        Some(x) if panel.log_x => {
            let ticks = log_ticks(&x);
            draw_on(builder, x.log_scale().with_key_points(ticks), panel, true)
        }
        Some(x) => draw_on(builder, x, panel, false),
        None => {
            let x = x_range(panel, false).unwrap_or(0.25..0.8);
            draw_on(builder, x, panel, false)
        }
    }
}

/// Builds the y axis on the x axis `x` and fills the chart; `log_x` says whether `x` is
/// logarithmic (tick labels then follow each value's magnitude).
fn draw_on<'a, 'b, DB, X>(
    mut builder: ChartBuilder<'a, 'b, DB>,
    x: X,
    panel: &Panel,
    log_x: bool,
) -> PlotResult<DB>
where
    DB: DrawingBackend + 'a,
    X: AsRangedCoord<Value = f64>,
    X::CoordDescType: ValueFormatter<f64>,
{
    match y_extent(panel) {
        Some((lo, hi)) if panel.log_y && lo > 0.0 => {
            let top = hi * 1.3 * (hi * 1.3 / (lo / 1.3)).powf(LEGEND_ROOM);
            let y = lo / 1.3..top;
            let ticks = log_ticks(&y);
            let chart = builder.build_cartesian_2d(x, y.log_scale().with_key_points(ticks))?;
            fill_chart(chart, panel, false, (log_x, None))
        }
        Some(e) => {
            let y = linear_range(e);
            let zero = y.start < 0.0 && y.end > 0.0;
            let span = y.end - y.start;
            let chart = builder.build_cartesian_2d(x, y)?;
            fill_chart(chart, panel, zero, (log_x, Some(span)))
        }
        None => {
            let chart = builder.build_cartesian_2d(x, 0.0..1.0)?;
            let xr = chart.x_range();
            let at = (xr.start + 0.35 * (xr.end - xr.start), 0.5);
            chart
                .plotting_area()
                .draw(&Text::new("no data yet", at, (FAMILY, 20)))?;
            fill_chart(chart, panel, false, (log_x, Some(1.0)))
        }
    }
}

/// Draws mesh, series and legend; `y_span` is the y span of a linear axis (`None`: log).
fn fill_chart<'a, DB, X, Y>(
    mut chart: ChartContext<'a, DB, Cartesian2d<X, Y>>,
    panel: &Panel,
    zero: bool,
    (log_x, y_span): (bool, Option<f64>),
) -> PlotResult<DB>
where
    DB: DrawingBackend + 'a,
    X: Ranged<ValueType = f64> + ValueFormatter<f64>,
    Y: Ranged<ValueType = f64> + ValueFormatter<f64>,
{
    let x_fmt = |v: &f64| tick(*v, v.abs());
    let y_fmt = |v: &f64| tick(*v, y_span.unwrap_or(v.abs()));
    let mut mesh = chart.configure_mesh();
    if log_x {
        mesh.x_label_formatter(&x_fmt);
    }
    mesh.x_desc(panel.x_label.as_str())
        .y_desc(panel.y_label.as_str())
        .y_label_formatter(&y_fmt)
        .light_line_style(BLACK.mix(0.04))
        .bold_line_style(BLACK.mix(0.12))
        .label_style((FAMILY, 14))
        .axis_desc_style((FAMILY, 16))
        .draw()?;
    let xr = chart.x_range();
    if zero {
        chart.draw_series(std::iter::once(PathElement::new(
            vec![(xr.start, 0.0), (xr.end, 0.0)],
            BLACK.mix(0.5),
        )))?;
    }
    let floor = chart.y_range().start;
    for s in &panel.series {
        let color = s.style.color;
        let line: Vec<(f64, f64)> = s.points.iter().map(|p| (p.x, p.y)).collect();
        chart.draw_series(std::iter::once(PathElement::new(
            line,
            color.mix(0.6).stroke_width(1),
        )))?;
        chart.draw_series(s.points.iter().filter_map(|p| {
            p.se.filter(|e| *e > 0.0).map(|e| {
                ErrorBar::new_vertical(
                    p.x,
                    (p.y - e).max(floor),
                    p.y,
                    p.y + e,
                    color.stroke_width(1),
                    8,
                )
            })
        }))?;
        let outline = marker_outline(s.style.marker);
        let key = outline.clone();
        chart
            .draw_series(s.points.iter().map(|p| {
                EmptyElement::at((p.x, p.y)) + Polygon::new(outline.clone(), color.filled())
            }))?
            .label(s.label.as_str())
            .legend(move |c| EmptyElement::at(c) + Polygon::new(key.clone(), color.filled()));
    }
    if !panel.series.is_empty() {
        let corner = legend_corner(&chart, panel);
        chart
            .configure_series_labels()
            .position(corner)
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK.mix(0.4))
            .label_font((FAMILY, 14))
            .draw()?;
    }
    Ok(())
}

/// The legend's corner: the upper corner away from the panel's highest point, so that
/// the legend does not cover it (a falling curve has its legend on the right).
fn legend_corner<DB, X, Y>(
    chart: &ChartContext<'_, DB, Cartesian2d<X, Y>>,
    panel: &Panel,
) -> SeriesLabelPosition
where
    DB: DrawingBackend,
    X: Ranged<ValueType = f64>,
    Y: Ranged<ValueType = f64>,
{
    let highest = panel
        .series
        .iter()
        .flat_map(|s| &s.points)
        .filter(|p| p.x.is_finite() && p.y.is_finite())
        .max_by(|a, b| a.y.total_cmp(&b.y));
    let Some(p) = highest else {
        return SeriesLabelPosition::UpperLeft;
    };
    let (x, _) = chart.backend_coord(&(p.x, p.y));
    let (columns, _) = chart.plotting_area().get_pixel_range();
    if 2 * x < columns.start + columns.end {
        SeriesLabelPosition::UpperRight
    } else {
        SeriesLabelPosition::UpperLeft
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn log_ticks_are_one_two_five_or_every_multiple_in_narrow_ranges() {
        let close = |a: &[f64], b: &[f64]| {
            a.len() == b.len() && a.iter().zip(b).all(|(x, y)| (x - y).abs() < 1e-12 * y)
        };
        let wide = log_ticks(&(0.13..52.0));
        assert!(
            close(&wide, &[0.2, 0.5, 1.0, 2.0, 5.0, 10.0, 20.0, 50.0]),
            "{wide:?}"
        );
        let narrow = log_ticks(&(0.25..0.9));
        assert!(
            close(&narrow, &[0.3, 0.4, 0.5, 0.6, 0.7, 0.8]),
            "{narrow:?}"
        );
    }
}
