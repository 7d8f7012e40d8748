//! Pages generated from committed databases are what is committed, byte for byte:
//! `docs/results/verdict.md` regenerated from `docs/results/paper500/paper500.sqlite` and
//! `docs/results/rules/rules.sqlite`, with the split by source and the sensitivity
//! campaign beside them (read-only), with the command its page names, and the
//! trends of `docs/results/report.md` from the first.

use std::path::{Path, PathBuf};
use std::process::Command;

/// Runs `oddflow report ARGS --out DIR` from the repository root into a fresh folder under
/// the target's temporary directory, and returns that folder.
fn regenerate(folder: &str, args: &[&str]) -> PathBuf {
    let out = Path::new(env!("CARGO_TARGET_TMPDIR")).join(folder);
    let _ = std::fs::remove_dir_all(&out);
    let run = Command::new(env!("CARGO_BIN_EXE_oddflow"))
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .arg("report")
        .args(args)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    out
}

#[test]
fn the_verdict_page_regenerates_byte_for_byte_from_the_committed_database() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let db = "docs/results/paper500/paper500.sqlite";
    let rules = "docs/results/rules/rules.sqlite";
    // read too, for the explanation of the odd part (the defaults of --sources-db and
    // --sensitivity-db)
    let extra = [
        "docs/results/sources/sources.sqlite",
        "docs/results/sensitivity/sensitivity.sqlite",
    ];
    let before = (
        std::fs::read(root.join(db)).unwrap(),
        std::fs::read(root.join(rules)).unwrap(),
        extra.map(|p| std::fs::read(root.join(p)).ok()),
    );
    let out = regenerate(
        "pages-verdict",
        &[
            "--verdict",
            "--db",
            db,
            "--campaign",
            "paper500",
            "--rules-db",
            rules,
            "--rules-campaign",
            "rules",
        ],
    );
    let fresh = std::fs::read_to_string(out.join("verdict.md")).unwrap();
    let committed = std::fs::read_to_string(root.join("docs/results/verdict.md")).unwrap();
    if fresh != committed {
        let line = fresh
            .lines()
            .zip(committed.lines())
            .position(|(a, b)| a != b)
            .map_or_else(|| "their lengths".into(), |i| format!("line {}", i + 1));
        panic!(
            "docs/results/verdict.md differs from the regenerated page at {line}; regenerate it with `oddflow report --verdict --db {db} --campaign paper500 --out docs/results`"
        );
    }
    // the databases are only read
    assert_eq!(std::fs::read(root.join(db)).unwrap(), before.0);
    assert_eq!(std::fs::read(root.join(rules)).unwrap(), before.1);
    assert_eq!(extra.map(|p| std::fs::read(root.join(p)).ok()), before.2);
}

/// The section of a report page from `heading` to the next second-level heading.
fn section<'a>(page: &'a str, heading: &str) -> &'a str {
    let start = page
        .find(heading)
        .unwrap_or_else(|| panic!("no {heading:?} in the page"));
    let rest = &page[start..];
    let end = rest[heading.len()..]
        .find("\n## ")
        .map_or(rest.len(), |k| k + heading.len() + 1);
    &rest[..end]
}

#[test]
fn the_report_regenerates_its_trend_table_byte_for_byte_from_the_committed_database() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let db = "docs/results/paper500/paper500.sqlite";
    let before = std::fs::read(root.join(db)).unwrap();
    let out = regenerate(
        "pages-report",
        &["--db", db, "--campaign", "paper500", "--no-snapshots"],
    );
    let fresh = std::fs::read_to_string(out.join("report.md")).unwrap();
    let committed = std::fs::read_to_string(root.join("docs/results/report.md")).unwrap();
    let heading = "## Trends against the paper";
    assert!(
        section(&fresh, heading) == section(&committed, heading),
        "the trends of docs/results/report.md differ from those regenerated from {db}; regenerate it with `oddflow report --db {db} --campaign paper500 --out docs/results`"
    );
    // the same holds for the aggregates table the figures are drawn from
    assert_eq!(
        std::fs::read_to_string(out.join("aggregates.csv")).unwrap(),
        std::fs::read_to_string(root.join("docs/results/aggregates.csv")).unwrap()
    );
    assert_eq!(std::fs::read(root.join(db)).unwrap(), before);
}
