//! The bench's figures, drawn by the report's plotting code: log–log panels of labelled
//! point series, saved as `<name>.svg` and `<name>.png` in the output directory.

use oddflow_report::plot::{Figure, Panel, Point, Series, SeriesStyle, save};
use std::path::Path;

/// A series of (x, y) points without error bars.
pub(crate) fn series(label: String, style: SeriesStyle, points: &[(f64, f64)]) -> Series {
    Series {
        label,
        style,
        points: points
            .iter()
            .map(|&(x, y)| Point { x, y, se: None })
            .collect(),
    }
}

/// A panel with both axes logarithmic.
pub(crate) fn log_log_panel(
    title: &str,
    x_label: &str,
    y_label: &str,
    series: Vec<Series>,
) -> Panel {
    Panel {
        title: title.into(),
        x_label: x_label.into(),
        y_label: y_label.into(),
        log_x: true,
        log_y: true,
        series,
    }
}

/// Draws `panels` as the figure `out/name.svg` (and `.png`).
pub(crate) fn write(out: &Path, name: &str, title: &str, panels: Vec<Panel>) -> anyhow::Result<()> {
    let figure = Figure {
        name: name.into(),
        title: title.into(),
        caption: String::new(),
        panels,
    };
    save(&figure, out, name)?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use oddflow_report::plot::integrator_style;
    use oddflow_runner::Integrator;

    #[test]
    fn labels_with_markup_characters_are_escaped_in_the_svg() {
        let dir = std::env::temp_dir().join(format!("oddflow-bench-fig-{}", std::process::id()));
        let points = [(1.0, 2.0), (10.0, 0.5), (100.0, 0.01)];
        let s = series(
            "a<b & c>\"d\"".into(),
            integrator_style(Integrator::Midpoint),
            &points,
        );
        let panel = log_log_panel("x < y & z", "cost <s>", "error & more", vec![s]);
        write(&dir, "escape", "t<1>", vec![panel]).expect("figure");
        let svg = std::fs::read_to_string(dir.join("escape.svg")).expect("svg");
        assert!(svg.contains("a&lt;b &amp; c&gt;"), "label not escaped");
        assert!(svg.contains("x &lt; y &amp; z"), "title not escaped");
        for raw in ["a<b", "<b &", "x < y", "cost <s>", "t<1>"] {
            assert!(!svg.contains(raw), "raw {raw:?} in the SVG");
        }
        assert!(dir.join("escape.png").exists());
        let _ = std::fs::remove_dir_all(&dir);
    }
}
