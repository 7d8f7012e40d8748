//! Result tables of `oddflow results`: an aligned table, CSV or JSON. CSV and JSON are
//! deterministic (rows sorted by the store, numbers as `{:.9e}`, no timings), so two
//! databases holding the same results print the same bytes.

use crate::number::{machine, num};
use crate::store::{Cell, Table};

/// Output format of `oddflow results`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Format {
    /// Aligned columns for reading.
    Table,
    /// Comma-separated values with a header line.
    Csv,
    /// A JSON array with one object per row.
    Json,
}

impl std::str::FromStr for Format {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "table" => Ok(Format::Table),
            "csv" => Ok(Format::Csv),
            "json" => Ok(Format::Json),
            _ => Err(format!("format = {s:?}: allowed: table, csv, json")),
        }
    }
}

/// Renders a table in the given format (ends with a newline).
pub fn render(table: &Table, format: Format) -> String {
    match format {
        Format::Table => render_table(table),
        Format::Csv => render_csv(table),
        Format::Json => render_json(table),
    }
}

fn cell_csv(c: &Cell) -> String {
    match c {
        Cell::Text(s) => s.clone(),
        Cell::Int(i) | Cell::Sign(i) => i.to_string(),
        Cell::Coord(x) => x.to_string(),
        Cell::Value(v) => machine(*v).unwrap_or_default(),
    }
}

fn cell_json(c: &Cell) -> String {
    match c {
        Cell::Text(s) => serde_json::Value::String(s.clone()).to_string(),
        Cell::Int(i) | Cell::Sign(i) => i.to_string(),
        Cell::Coord(x) => x.to_string(),
        Cell::Value(v) => machine(*v).unwrap_or_else(|| "null".into()),
    }
}

pub(super) fn cell_human(c: &Cell) -> String {
    match c {
        Cell::Text(s) => s.clone(),
        Cell::Int(i) => i.to_string(),
        Cell::Sign(i) => format!("{i:+}"),
        Cell::Coord(x) => x.to_string(),
        Cell::Value(v) => v.map(num).unwrap_or_else(|| "-".into()),
    }
}

/// CSV through the `csv` writer: `\n`-terminated lines, a field quoted only where it
/// must be (a comma, a quote or a line break in it).
fn render_csv(t: &Table) -> String {
    let mut w = csv::WriterBuilder::new()
        .terminator(csv::Terminator::Any(b'\n'))
        .quote_style(csv::QuoteStyle::Necessary)
        .from_writer(Vec::new());
    // writing to memory cannot fail
    let _ = w.write_record(&t.columns);
    for row in &t.rows {
        let _ = w.write_record(row.iter().map(cell_csv));
    }
    String::from_utf8(w.into_inner().unwrap_or_default()).unwrap_or_default()
}

fn render_json(t: &Table) -> String {
    let rows: Vec<String> = t
        .rows
        .iter()
        .map(|row| {
            let fields: Vec<String> = t
                .columns
                .iter()
                .zip(row)
                .map(|(name, c)| format!("\"{name}\":{}", cell_json(c)))
                .collect();
            format!("  {{{}}}", fields.join(","))
        })
        .collect();
    if rows.is_empty() {
        "[]\n".into()
    } else {
        format!("[\n{}\n]\n", rows.join(",\n"))
    }
}

fn render_table(t: &Table) -> String {
    let cells: Vec<Vec<String>> = t
        .rows
        .iter()
        .map(|r| r.iter().map(cell_human).collect())
        .collect();
    let header: Vec<String> = t.columns.iter().map(|c| c.to_string()).collect();
    aligned(&header, &cells)
}

/// Columns padded to their widest cell; text left-aligned, the rest right-aligned.
pub(super) fn aligned(header: &[String], rows: &[Vec<String>]) -> String {
    let widths: Vec<usize> = (0..header.len())
        .map(|i| {
            rows.iter()
                .map(|r| r[i].chars().count())
                .chain([header[i].chars().count()])
                .max()
                .unwrap_or(0)
        })
        .collect();
    let line = |cells: &[String]| {
        let padded: Vec<String> = cells
            .iter()
            .zip(&widths)
            .map(|(c, &w)| {
                let numeric =
                    c.starts_with(|ch: char| ch.is_ascii_digit() || ch == '-' || ch == '+');
                if numeric {
                    format!("{c:>w$}")
                } else {
                    format!("{c:<w$}")
                }
            })
            .collect();
        padded.join("  ").trim_end().to_owned() + "\n"
    };
    let mut out = line(header);
    for r in rows {
        out.push_str(&line(r));
    }
    out
}
