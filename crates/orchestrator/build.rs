//! Rebuilds the crate when a migration is added or changed: `sqlx::migrate!` embeds the
//! files of `migrations/` at compile time, and cargo would not notice new files otherwise.
//!
//! Also records the source revision the program is built from, as
//! `ODDFLOW_SOURCE_REVISION` (part of the crate's `BUILD` constant): the
//! environment variable of that name when set at build time (a build from a tarball),
//! else `git describe --always --dirty` of the checkout, else "unknown". The script
//! re-runs when the checked-out commit changes (HEAD, its ref, packed refs) or a source
//! file of the workspace does (so that "-dirty" is right); that rebuilds this crate and
//! the few above it (report, the CLI), never the simulation crates below it.

use std::path::{Path, PathBuf};
use std::process::Command;

fn main() {
    println!("cargo:rerun-if-changed=../../migrations");
    println!("cargo:rerun-if-changed=../../migrations/postgres");
    println!("cargo:rerun-if-env-changed=ODDFLOW_SOURCE_REVISION");
    let revision = match std::env::var("ODDFLOW_SOURCE_REVISION") {
        Ok(r) if !r.trim().is_empty() => r.trim().to_owned(),
        _ => git_revision().unwrap_or_else(|| "unknown".into()),
    };
    println!("cargo:rustc-env=ODDFLOW_SOURCE_REVISION={revision}");
}

/// Output of `git args...` run in this crate's directory, trimmed; `None` on any failure.
fn git(args: &[&str]) -> Option<String> {
    let out = Command::new("git").args(args).output().ok()?;
    if !out.status.success() {
        return None;
    }
    let text = String::from_utf8(out.stdout).ok()?.trim().to_owned();
    (!text.is_empty()).then_some(text)
}

/// The abbreviated commit id, with "-dirty" for uncommitted changes to tracked files;
/// registers the files whose change means another revision.
fn git_revision() -> Option<String> {
    let revision = git(&[
        "describe",
        "--always",
        "--dirty",
        "--abbrev=12",
        "--exclude=*",
    ])?;
    let mut watched = vec![git_path("HEAD")?, git_path("packed-refs")?];
    if let Some(head_ref) = git(&["symbolic-ref", "-q", "HEAD"]) {
        watched.push(git_path(&head_ref)?);
    }
    let root = Path::new("../..");
    watched.extend(["crates", "xtask", "Cargo.toml", "Cargo.lock"].map(|p| root.join(p)));
    // a path that does not exist would re-run the script at every build
    for path in watched.iter().filter(|p| p.exists()) {
        println!("cargo:rerun-if-changed={}", path.display());
    }
    Some(revision)
}

/// Where git keeps `name` (a worktree's HEAD is not in the main `.git`).
fn git_path(name: &str) -> Option<PathBuf> {
    let p = PathBuf::from(git(&["rev-parse", "--git-path", name])?);
    Some(if p.is_absolute() {
        p
    } else {
        std::env::current_dir().ok()?.join(p)
    })
}
