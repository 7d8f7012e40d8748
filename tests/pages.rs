//! Pages generated from committed databases are what is committed, byte for byte:
//! `docs/results/verdict.md` regenerated from `docs/results/rules/rules.sqlite` (read-only)
//! with the command its page names.

use std::path::Path;
use std::process::Command;

#[test]
fn the_verdict_page_regenerates_byte_for_byte_from_the_committed_database() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let out = Path::new(env!("CARGO_TARGET_TMPDIR")).join("pages-verdict");
    let _ = std::fs::remove_dir_all(&out);
    let db = "docs/results/rules/rules.sqlite";
    let before = std::fs::read(root.join(db)).unwrap();
    let run = Command::new(env!("CARGO_BIN_EXE_oddflow"))
        .current_dir(root)
        .args(["report", "--verdict", "--db", db, "--campaign", "rules"])
        .args(["--rules-db", db, "--rules-campaign", "rules", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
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
            "docs/results/verdict.md differs from the regenerated page at {line}; regenerate it with `oddflow report --verdict --db {db} --campaign rules --out docs/results`"
        );
    }
    // the database is only read
    assert_eq!(std::fs::read(root.join(db)).unwrap(), before);
}
