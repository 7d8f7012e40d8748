//! The rules page (`oddflow report --rules`): the friction variants of one campaign side by
//! side. For each variant (engagement rule, finite friction pair) the chirality-even and
//! -odd parts ½(I ± II) of Z, η, λ/η, θ and Ψ1 against φ, the paper's eight trends under
//! each of the four conventions the paper leaves open (the orientation of e_con, i.e. the
//! sign of λ, and which ratchet is "I"), where the odd part of λ/η changes sign, and the
//! contact statistics behind it (engaged fraction, lifetime of engagements, release rate).
//!
//! Smooth and gear-like particles have no variant: every variant's trends are evaluated
//! against the same smooth and gear rows.

mod figures;
mod page;

pub use figures::figures;
pub use page::page;

use std::path::{Path, PathBuf};

use crate::ReportError;
use crate::plot;
use crate::variants::load;

/// Reads the campaign's variants and writes `OUT/rules.md` with its figures under
/// `OUT/figures/rules/`; returns the files written.
pub fn generate(db: &Path, campaign: &str, out: &Path) -> Result<Vec<PathBuf>, ReportError> {
    let runtime = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .map_err(ReportError::io(db))?;
    let data = runtime.block_on(load(db, campaign))?;
    drop(runtime);
    let dir = out.join("figures").join("rules");
    let figs = figures(&data);
    let mut files = Vec::new();
    for f in &figs {
        if f.has_data() {
            let w = plot::save(f, &dir, &f.name)?;
            files.push(w.svg);
        }
    }
    let page_path = out.join("rules.md");
    std::fs::write(&page_path, page(&data, &figs)).map_err(ReportError::io(&page_path))?;
    files.insert(0, page_path);
    Ok(files)
}
