//! Drawing: figures as data (panels of series with error bars, or force-chain
//! snapshots), drawn by one function per kind that is generic over the plotters backend
//! and called twice, for SVG and for PNG. PNG text comes from the embedded DejaVu Sans
//! (registered once), so no system font or C library is involved.

mod chains;
mod chart;
mod style;

pub use chains::{ChainPanel, ChainsFigure};
pub use style::{INTEGRATOR_STYLES, integrator_style};

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use plotters::coord::Shift;
use plotters::prelude::*;

use crate::error::ReportError;

/// DejaVu Sans, embedded (licence: assets/LICENSE-DejaVuSans.txt).
static FONT: &[u8] = include_bytes!("../../assets/DejaVuSans.ttf");

/// The font family every text element uses.
pub(crate) const FAMILY: &str = "sans-serif";

/// Registers the embedded font under [`FAMILY`] (once per process).
pub fn register_font() -> Result<(), ReportError> {
    static DONE: OnceLock<bool> = OnceLock::new();
    let ok = *DONE
        .get_or_init(|| plotters::style::register_font(FAMILY, FontStyle::Normal, FONT).is_ok());
    if ok { Ok(()) } else { Err(ReportError::Font) }
}

/// A marker shape.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Marker {
    /// Filled circle.
    Circle,
    /// Filled square.
    Square,
    /// Triangle pointing up.
    TriangleUp,
    /// Triangle pointing down.
    TriangleDown,
    /// Diamond.
    Diamond,
    /// Five-pointed star.
    Star,
}

/// Colour and marker of a series; the same model has the same style in every panel.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SeriesStyle {
    /// Line, marker and error-bar colour.
    pub color: RGBColor,
    /// Marker shape.
    pub marker: Marker,
}

/// One point: x, y and the standard error of y (`None`: no error bar).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Point {
    /// Abscissa (φ).
    pub x: f64,
    /// Ordinate.
    pub y: f64,
    /// Standard error of `y`.
    pub se: Option<f64>,
}

/// A labelled series of points, ascending in x.
#[derive(Clone, Debug, PartialEq)]
pub struct Series {
    /// Legend text.
    pub label: String,
    /// Style.
    pub style: SeriesStyle,
    /// Points.
    pub points: Vec<Point>,
}

/// One chart of a figure.
#[derive(Clone, Debug, PartialEq)]
pub struct Panel {
    /// Title above the chart.
    pub title: String,
    /// x-axis label.
    pub x_label: String,
    /// y-axis label.
    pub y_label: String,
    /// Log scale on x (used only when every x is positive).
    pub log_x: bool,
    /// Log scale on y (used only when every value and lower error bar is positive).
    pub log_y: bool,
    /// The series.
    pub series: Vec<Series>,
}

/// A figure of line panels: side by side up to [`MAX_COLUMNS`], else in a grid of rows.
#[derive(Clone, Debug, PartialEq)]
pub struct Figure {
    /// File stem (`fig3a_shear_viscosity`).
    pub name: String,
    /// Title on top of the image.
    pub title: String,
    /// One sentence on what is shown, for the report.
    pub caption: String,
    /// Panels, left to right.
    pub panels: Vec<Panel>,
}

/// Most panels in one row of a figure.
pub const MAX_COLUMNS: usize = 3;

impl Figure {
    /// Columns and rows of the panel grid.
    pub fn grid(&self) -> (usize, usize) {
        let n = self.panels.len().max(1);
        let cols = n.min(MAX_COLUMNS);
        (cols, n.div_ceil(cols))
    }

    /// Whether any panel has a point.
    pub fn has_data(&self) -> bool {
        self.panels
            .iter()
            .any(|p| p.series.iter().any(|s| !s.points.is_empty()))
    }
}

/// Something drawn on any plotters backend.
pub trait Draw {
    /// Image size in pixels.
    fn size(&self) -> (u32, u32);
    /// Draws onto `root`.
    fn draw<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
    ) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>>;
}

impl Draw for Figure {
    fn size(&self) -> (u32, u32) {
        let (cols, rows) = self.grid();
        let height = if rows == 1 { 520 } else { 40 + 480 * rows };
        (40 + 620 * cols as u32, height as u32)
    }

    fn draw<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
    ) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
        root.fill(&WHITE)?;
        let body = root.titled(&self.title, (FAMILY, 24))?;
        let (cols, rows) = self.grid();
        let areas = body.split_evenly((rows, cols));
        for (panel, area) in self.panels.iter().zip(&areas) {
            chart::draw_panel(area, panel)?;
        }
        Ok(())
    }
}

/// The two files of a figure.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Written {
    /// The SVG file.
    pub svg: PathBuf,
    /// The PNG file.
    pub png: PathBuf,
}

/// Draws `item` as `dir/name.svg` and `dir/name.png`.
pub fn save(item: &impl Draw, dir: &Path, name: &str) -> Result<Written, ReportError> {
    register_font()?;
    std::fs::create_dir_all(dir).map_err(ReportError::io(dir))?;
    let svg = dir.join(format!("{name}.svg"));
    let png = dir.join(format!("{name}.png"));
    let plot_err = |path: &Path| {
        let path = path.to_owned();
        move |e: String| ReportError::Plot { path, message: e }
    };
    {
        let root = SVGBackend::new(&svg, item.size()).into_drawing_area();
        item.draw(&root)
            .and_then(|()| root.present())
            .map_err(|e| e.to_string())
            .map_err(plot_err(&svg))?;
    }
    {
        let root = BitMapBackend::new(&png, item.size()).into_drawing_area();
        item.draw(&root)
            .and_then(|()| root.present())
            .map_err(|e| e.to_string())
            .map_err(plot_err(&png))?;
    }
    Ok(Written { svg, png })
}

/// Colours and markers of the stress's parts in the by-source figures (λ/η itself in
/// black), shared by the sources and sensitivity pages.
pub(crate) const PART_STYLES: [(u8, u8, u8, Marker); 6] = [
    (0, 0, 0, Marker::Star),
    (31, 119, 180, Marker::Circle),
    (214, 39, 40, Marker::Square),
    (44, 160, 44, Marker::TriangleUp),
    (148, 103, 189, Marker::TriangleDown),
    (140, 86, 75, Marker::Diamond),
];
