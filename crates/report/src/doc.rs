//! A small document model (headings, paragraphs, lists, tables, figures, preformatted
//! lines) rendered to Markdown and to HTML, so that report.md and report.html say the
//! same thing.

use std::fmt::Write as _;

/// A table: header and rows of text cells.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Table {
    /// Column names.
    pub header: Vec<String>,
    /// Rows, one cell per column.
    pub rows: Vec<Vec<String>>,
}

impl Table {
    /// A table with the given column names and no rows.
    pub fn new<S: Into<String>>(header: impl IntoIterator<Item = S>) -> Table {
        Table {
            header: header.into_iter().map(Into::into).collect(),
            rows: Vec::new(),
        }
    }
}

/// One block of a document.
#[derive(Clone, Debug, PartialEq)]
pub enum Block {
    /// A heading of level 1–4.
    Heading(u8, String),
    /// A paragraph.
    Para(String),
    /// A bulleted list.
    List(Vec<String>),
    /// A table.
    Table(Table),
    /// A figure: caption, PNG and SVG paths relative to the document.
    Figure {
        /// Caption.
        caption: String,
        /// PNG file.
        png: String,
        /// SVG file.
        svg: String,
    },
    /// Preformatted lines.
    Pre(Vec<String>),
}

fn md_cell(s: &str) -> String {
    s.replace('|', "\\|").replace('\n', " ")
}

/// The document as Markdown.
pub fn markdown(blocks: &[Block]) -> String {
    let mut out = String::new();
    for b in blocks {
        match b {
            Block::Heading(level, text) => {
                let _ = writeln!(out, "{} {text}\n", "#".repeat(usize::from(*level)));
            }
            Block::Para(text) => {
                let _ = writeln!(out, "{text}\n");
            }
            Block::List(items) => {
                for item in items {
                    let _ = writeln!(out, "- {item}");
                }
                out.push('\n');
            }
            Block::Table(t) => md_table(&mut out, t),
            Block::Figure { caption, png, svg } => {
                let _ = writeln!(out, "![{caption}]({png})\n\n*{caption}* ([SVG]({svg}))\n");
            }
            Block::Pre(lines) => {
                let _ = writeln!(out, "```text\n{}\n```\n", lines.join("\n"));
            }
        }
    }
    out
}

fn md_table(out: &mut String, t: &Table) {
    let row = |cells: &[String]| {
        format!(
            "| {} |",
            cells
                .iter()
                .map(|c| md_cell(c))
                .collect::<Vec<_>>()
                .join(" | ")
        )
    };
    let _ = writeln!(out, "{}", row(&t.header));
    let _ = writeln!(
        out,
        "|{}|",
        t.header.iter().map(|_| "---").collect::<Vec<_>>().join("|")
    );
    for r in &t.rows {
        let _ = writeln!(out, "{}", row(r));
    }
    out.push('\n');
}

fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// Inline `**bold**` and `` `code` `` of the Markdown text, as HTML.
fn inline(s: &str) -> String {
    let mut out = String::new();
    let (mut bold, mut code) = (false, false);
    let mut rest = esc(s);
    while !rest.is_empty() {
        if let Some(r) = rest.strip_prefix("**").filter(|_| !code) {
            out.push_str(if bold { "</strong>" } else { "<strong>" });
            bold = !bold;
            rest = r.to_owned();
        } else if let Some(r) = rest.strip_prefix('`') {
            out.push_str(if code { "</code>" } else { "<code>" });
            code = !code;
            rest = r.to_owned();
        } else {
            let c = rest.chars().next().unwrap_or(' ');
            out.push(c);
            rest = rest[c.len_utf8()..].to_owned();
        }
    }
    out
}

const STYLE: &str = "body{font-family:sans-serif;max-width:1400px;margin:2em auto;padding:0 1em;line-height:1.4}\
table{border-collapse:collapse;font-size:0.85em;margin:1em 0}td,th{border:1px solid #ccc;padding:2px 6px;text-align:right}\
th{background:#eee}td:first-child,th:first-child{text-align:left}img{max-width:100%;border:1px solid #ddd}\
pre{background:#f6f6f6;padding:0.6em;overflow-x:auto;font-size:0.85em}figure{margin:1.5em 0}";

/// The document as a standalone HTML page.
pub fn html(title: &str, blocks: &[Block]) -> String {
    let mut out = format!(
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>{}</title>\n<style>{STYLE}</style>\n</head>\n<body>\n",
        esc(title)
    );
    for b in blocks {
        match b {
            Block::Heading(level, text) => {
                let _ = writeln!(out, "<h{level}>{}</h{level}>", inline(text));
            }
            Block::Para(text) => {
                let _ = writeln!(out, "<p>{}</p>", inline(text));
            }
            Block::List(items) => {
                let _ = writeln!(
                    out,
                    "<ul>{}</ul>",
                    items
                        .iter()
                        .map(|i| format!("<li>{}</li>", inline(i)))
                        .collect::<String>()
                );
            }
            Block::Table(t) => html_table(&mut out, t),
            Block::Figure { caption, svg, png } => {
                let _ = writeln!(
                    out,
                    "<figure><img src=\"{}\" alt=\"{}\"><figcaption>{} (<a href=\"{}\">PNG</a>)</figcaption></figure>",
                    esc(svg),
                    esc(caption),
                    inline(caption),
                    esc(png)
                );
            }
            Block::Pre(lines) => {
                let _ = writeln!(out, "<pre>{}</pre>", esc(&lines.join("\n")));
            }
        }
    }
    out.push_str("</body>\n</html>\n");
    out
}

fn html_table(out: &mut String, t: &Table) {
    out.push_str("<table>\n<tr>");
    for h in &t.header {
        let _ = write!(out, "<th>{}</th>", esc(h));
    }
    out.push_str("</tr>\n");
    for r in &t.rows {
        out.push_str("<tr>");
        for c in r {
            let _ = write!(out, "<td>{}</td>", inline(c));
        }
        out.push_str("</tr>\n");
    }
    out.push_str("</table>\n");
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn markdown_escapes_pipes_in_cells() {
        let mut t = Table::new(["a", "b"]);
        t.rows.push(vec!["x|y".into(), "1".into()]);
        let md = markdown(&[Block::Table(t)]);
        assert_eq!(md, "| a | b |\n|---|---|\n| x\\|y | 1 |\n\n");
    }

    #[test]
    fn html_escapes_and_renders_bold_and_code() {
        let page = html("t<", &[Block::Para("**PASS** for `a<b`".into())]);
        assert!(
            page.contains("<p><strong>PASS</strong> for <code>a&lt;b</code></p>"),
            "{page}"
        );
        assert!(page.contains("<title>t&lt;</title>"));
    }
}
