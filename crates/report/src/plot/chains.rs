//! The force-chain figure (the paper's Fig. 2c): one panel per model with the particles
//! as circles at their true size (equal axis scales), the periodic cell outlined, and
//! every contact as a segment between the centres whose width grows with the normal
//! force; frictional (stuck) and frictionless contacts in different colours.

use plotters::coord::Shift;
use plotters::prelude::*;

use super::{Draw, FAMILY};
use crate::snapshot::Snapshot;

type PlotResult<DB> = Result<(), DrawingAreaErrorKind<<DB as DrawingBackend>::ErrorType>>;

/// Colour of frictional (stuck) contacts.
const STUCK: RGBColor = RGBColor(200, 30, 30);
/// Colour of frictionless (sliding) contacts.
const SLIDING: RGBColor = RGBColor(30, 90, 200);
/// Width in pixels of the strongest contact (the weakest is 1).
const MAX_WIDTH: f64 = 6.0;
/// Margin around each panel's plot, pixels.
const MARGIN: u32 = 8;

/// One model's snapshot (or its absence).
#[derive(Clone, Debug)]
pub struct ChainPanel {
    /// Title (model and strain).
    pub title: String,
    /// The snapshot, if there is one.
    pub snapshot: Option<Snapshot>,
}

/// The figure: panels in a 2×2 grid.
#[derive(Clone, Debug)]
pub struct ChainsFigure {
    /// Title on top.
    pub title: String,
    /// Panels, row by row.
    pub panels: Vec<ChainPanel>,
}

impl Draw for ChainsFigure {
    fn size(&self) -> (u32, u32) {
        (1200, 1250)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> PlotResult<DB> {
        root.fill(&WHITE)?;
        let body = root.titled(&self.title, (FAMILY, 24))?;
        let height = body.dim_in_pixel().1;
        let (body, key) = body.split_vertically(height.saturating_sub(40));
        let cols = if self.panels.len() > 1 { 2 } else { 1 };
        let rows = self.panels.len().div_ceil(cols).max(1);
        for (panel, area) in self.panels.iter().zip(&body.split_evenly((rows, cols))) {
            draw_panel(area, panel)?;
        }
        let legend = "red: frictional (stuck) contact   blue: frictionless contact   width ∝ normal force   grey: cell";
        key.draw_text(legend, &(FAMILY, 16).into_text_style(&key), (20, 0))?;
        Ok(())
    }
}

/// Corners of the cell spanned by L1, L2 around the origin (the runner wraps centred).
fn cell_corners(s: &Snapshot) -> Vec<(f64, f64)> {
    let [(ax, ay), (bx, by)] = s.lattice;
    [
        (-1.0, -1.0),
        (1.0, -1.0),
        (1.0, 1.0),
        (-1.0, 1.0),
        (-1.0, -1.0),
    ]
    .iter()
    .map(|&(u, v)| (0.5 * (u * ax + v * bx), 0.5 * (u * ay + v * by)))
    .collect()
}

/// Data ranges with equal scales on both axes for a plot of `w`×`h` pixels, and the
/// pixels per unit length.
fn equal_ranges(
    s: &Snapshot,
    (w, h): (u32, u32),
) -> (std::ops::Range<f64>, std::ops::Range<f64>, f64) {
    let mut lo = (f64::INFINITY, f64::INFINITY);
    let mut hi = (f64::NEG_INFINITY, f64::NEG_INFINITY);
    let mut grow = |x: f64, y: f64, r: f64| {
        lo = (lo.0.min(x - r), lo.1.min(y - r));
        hi = (hi.0.max(x + r), hi.1.max(y + r));
    };
    for (x, y) in cell_corners(s) {
        grow(x, y, 0.0);
    }
    for p in &s.particles {
        grow(p.x, p.y, p.radius);
    }
    let (w, h) = (f64::from(w.max(1)), f64::from(h.max(1)));
    let scale = (w / (hi.0 - lo.0).max(1e-9)).min(h / (hi.1 - lo.1).max(1e-9));
    let (cx, cy) = (0.5 * (lo.0 + hi.0), 0.5 * (lo.1 + hi.1));
    let (hw, hh) = (0.5 * w / scale, 0.5 * h / scale);
    ((cx - hw)..(cx + hw), (cy - hh)..(cy + hh), scale)
}

fn draw_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    panel: &ChainPanel,
) -> PlotResult<DB> {
    let inner = area.titled(&panel.title, (FAMILY, 18))?;
    let Some(s) = &panel.snapshot else {
        let (w, h) = inner.dim_in_pixel();
        return inner.draw_text(
            "no snapshot",
            &(FAMILY, 20).into_text_style(&inner),
            (w as i32 / 2 - 50, h as i32 / 2),
        );
    };
    let (w, h) = inner.dim_in_pixel();
    let (xr, yr, scale) = equal_ranges(
        s,
        (w.saturating_sub(2 * MARGIN), h.saturating_sub(2 * MARGIN)),
    );
    let chart = ChartBuilder::on(&inner)
        .margin(MARGIN)
        .build_cartesian_2d(xr, yr)?;
    let plot = chart.plotting_area();
    plot.draw(&PathElement::new(
        cell_corners(s),
        BLACK.mix(0.35).stroke_width(1),
    ))?;
    for p in &s.particles {
        let r = (p.radius * scale).round().max(1.0) as u32;
        let fill = if p.radius > 1.0 {
            RGBColor(205, 205, 205)
        } else {
            RGBColor(230, 230, 230)
        };
        plot.draw(&Circle::new((p.x, p.y), r, fill.filled()))?;
        plot.draw(&Circle::new((p.x, p.y), r, BLACK.mix(0.3).stroke_width(1)))?;
    }
    let fmax = s
        .contacts
        .iter()
        .map(|c| c.normal_force.abs())
        .fold(0.0, f64::max);
    for c in &s.contacts {
        let Some(a) = s.particles.get(c.i) else {
            continue;
        };
        let width = 1.0
            + (MAX_WIDTH - 1.0)
                * if fmax > 0.0 {
                    c.normal_force.abs() / fmax
                } else {
                    0.0
                };
        let color = if c.stuck { STUCK } else { SLIDING };
        let seg = vec![(a.x, a.y), (a.x + c.r.0, a.y + c.r.1)];
        plot.draw(&PathElement::new(
            seg,
            color.stroke_width(width.round() as u32),
        ))?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::snapshot::Particle;

    #[test]
    fn equal_ranges_keep_the_aspect_of_the_plot() {
        let s = Snapshot {
            lattice: [(10.0, 0.0), (0.0, 10.0)],
            strain: None,
            particles: vec![Particle {
                x: 0.0,
                y: 0.0,
                radius: 1.0,
            }],
            contacts: vec![],
        };
        let (x, y, scale) = equal_ranges(&s, (400, 200));
        assert!(((x.end - x.start) * scale - 400.0).abs() < 1e-9);
        assert!(((y.end - y.start) * scale - 200.0).abs() < 1e-9);
        assert!(
            (y.end - y.start - 10.0).abs() < 1e-9,
            "the cell's height fills the plot"
        );
    }
}
