//! The report generator of oddflow: reads a results database (read-only), evaluates the
//! paper's eight trends on the aggregates, draws the paper's figures (SVG and PNG) and
//! force-chain snapshots, and writes `report.md`, `report.html` and CSV tables.
//!
//! ```no_run
//! use oddflow_report::{ReportOptions, generate};
//!
//! let opts = ReportOptions::new("results/oddflow.sqlite".into(), "docs/results".into());
//! let summary = generate(&opts)?;
//! for (number, status) in &summary.trends {
//!     println!("trend {number}: {status}");
//! }
//! # Ok::<(), oddflow_report::ReportError>(())
//! ```

#![warn(missing_docs)]

pub mod cli;
mod csv;
pub mod data;
mod db;
mod doc;
mod error;
mod figures;
mod format;
mod parameters;
pub mod plot;
mod report;
pub mod rules;
pub mod sensitivity;
pub mod snapshot;
pub mod sources;
pub mod steady;
pub mod trends;
pub mod variants;
pub mod verdict;

pub use db::{CampaignCounts, CampaignInfo, Database, StiffnessRow};
pub use error::ReportError;
pub use figures::{model_style, paper_figures};
pub use trends::{Status, TrendInput, TrendResult, evaluate};

use std::path::{Path, PathBuf};

use oddflow_runner::{Flow, Model, Scene};

use data::Tables;
use plot::{ChainPanel, ChainsFigure};
use report::{Content, FigureEntry};
use snapshot::SnapshotPlan;

/// How to make Fig. 2c.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SnapshotOptions {
    /// Folder with one sub-folder per model (default `OUT/snapshots`).
    pub dir: Option<PathBuf>,
    /// Strain of the snapshot runs (default the smaller of 5 and the campaign's strain).
    pub strain: Option<f64>,
    /// Particles of the snapshot runs (default the campaign's N).
    pub particles: Option<usize>,
}

/// What to report on and where.
#[derive(Clone, Debug, PartialEq)]
pub struct ReportOptions {
    /// Results database.
    pub db: PathBuf,
    /// Campaign (default: the one with the most finished jobs).
    pub campaign: Option<String>,
    /// Output directory.
    pub out_dir: PathBuf,
    /// Force-chain snapshots; `None` leaves out Fig. 2c.
    pub snapshots: Option<SnapshotOptions>,
    /// Rate sign of the plotted values (+1: the paper's convention).
    pub sign: i32,
}

impl ReportOptions {
    /// Defaults: the campaign with the most finished jobs, snapshots, positive rate.
    pub fn new(db: PathBuf, out_dir: PathBuf) -> ReportOptions {
        ReportOptions {
            db,
            campaign: None,
            out_dir,
            snapshots: Some(SnapshotOptions::default()),
            sign: 1,
        }
    }
}

/// Everything read from the database.
#[derive(Clone, Debug)]
pub struct ReportData {
    /// Campaign parameters.
    pub info: CampaignInfo,
    /// The views.
    pub tables: Tables,
    /// Spring constants of the finished runs.
    pub stiffness: Vec<StiffnessRow>,
    /// Per model, the campaign's stored shear scene closest to φ = 0.65, if any.
    pub scenes: Vec<(Model, Option<Scene>)>,
}

/// What a report run produced.
#[derive(Clone, Debug)]
pub struct ReportSummary {
    /// The campaign reported on.
    pub campaign: String,
    /// Files written, report first.
    pub files: Vec<PathBuf>,
    /// Trend numbers and outcomes.
    pub trends: Vec<(u8, Status)>,
}

/// Reads what a report needs from the database (read-only).
pub async fn load(db: &Path, campaign: Option<&str>) -> Result<ReportData, ReportError> {
    let database = Database::open(db).await?;
    let counts = database.choose_campaign(campaign).await?;
    let name = counts.name.clone();
    let info = database.campaign_info(counts).await?;
    let tables = database.tables(&name).await?;
    let stiffness = database.stiffness(&name).await?;
    let mut scenes = Vec::new();
    for model in Model::ALL {
        scenes.push((
            model,
            database
                .scene_near(&name, model, Flow::Shear, snapshot::SNAPSHOT_PHI)
                .await?,
        ));
    }
    database.close().await;
    Ok(ReportData {
        info,
        tables,
        stiffness,
        scenes,
    })
}

/// Reads the database and writes the report (blocking; runs its own small runtime).
pub fn generate(opts: &ReportOptions) -> Result<ReportSummary, ReportError> {
    let runtime = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .map_err(ReportError::io(&opts.db))?;
    let data = runtime.block_on(load(&opts.db, opts.campaign.as_deref()))?;
    drop(runtime);
    write(&data, opts)
}

fn write_file(path: &Path, text: &str, files: &mut Vec<PathBuf>) -> Result<(), ReportError> {
    std::fs::write(path, text).map_err(ReportError::io(path))?;
    files.push(path.to_owned());
    Ok(())
}

/// Writes figures, tables and the report for `data` into `opts.out_dir`.
pub fn write(data: &ReportData, opts: &ReportOptions) -> Result<ReportSummary, ReportError> {
    let out = &opts.out_dir;
    let fig_dir = out.join("figures");
    std::fs::create_dir_all(&fig_dir).map_err(ReportError::io(&fig_dir))?;
    let info = &data.info;
    let name = &info.counts.name;
    let trends = evaluate(&TrendInput::with_grid(
        &data.tables.aggregates,
        &info.campaign.flows,
        &info.campaign.phi,
    ));
    let mut files = Vec::new();
    let mut entries = Vec::new();
    let mut notes = Vec::new();
    if let Some(s) = &opts.snapshots {
        let chains = force_chains(data, s, out, &mut notes)?;
        entries.push(save_entry(
            &chains,
            &fig_dir,
            "fig2c_force_chains",
            "Force chains in shear at φ = 0.65 (ṡ > 0, seed 1).",
            &mut files,
        )?);
    }
    for fig in paper_figures(&data.tables, opts.sign) {
        entries.push(save_entry(
            &fig,
            &fig_dir,
            &fig.name,
            &fig.caption,
            &mut files,
        )?);
    }
    write_file(
        &out.join("aggregates.csv"),
        &csv::aggregates(name, &data.tables.aggregates),
        &mut files,
    )?;
    write_file(
        &out.join("rate_parity.csv"),
        &csv::rate_parity(name, &data.tables.rate_parity),
        &mut files,
    )?;
    write_file(
        &out.join("chirality_parity.csv"),
        &csv::chirality_parity(name, &data.tables.chirality_parity),
        &mut files,
    )?;
    write_file(
        &out.join("mirror_consistency.csv"),
        &csv::mirror(name, &data.tables.mirror),
        &mut files,
    )?;
    let db = db::shown_db(&opts.db);
    let content = Content {
        db: &db,
        info,
        tables: &data.tables,
        stiffness: &data.stiffness,
        trends: &trends,
        figures: &entries,
        snapshot_notes: &notes,
        sign: opts.sign,
    };
    let blocks = report::document(&content);
    write_file(&out.join("report.md"), &doc::markdown(&blocks), &mut files)?;
    write_file(
        &out.join("report.html"),
        &doc::html(&format!("oddflow report: {name}"), &blocks),
        &mut files,
    )?;
    files.rotate_right(2);
    Ok(ReportSummary {
        campaign: name.clone(),
        files,
        trends: trends.iter().map(|t| (t.number, t.status)).collect(),
    })
}

fn save_entry(
    item: &impl plot::Draw,
    dir: &Path,
    stem: &str,
    caption: &str,
    files: &mut Vec<PathBuf>,
) -> Result<FigureEntry, ReportError> {
    let w = plot::save(item, dir, stem)?;
    files.extend([w.svg, w.png]);
    Ok(FigureEntry {
        caption: caption.into(),
        png: format!("figures/{stem}.png"),
        svg: format!("figures/{stem}.svg"),
    })
}

/// Snapshots of every model; a model whose snapshot cannot be made is noted and drawn empty.
fn force_chains(
    data: &ReportData,
    s: &SnapshotOptions,
    out: &Path,
    notes: &mut Vec<String>,
) -> Result<ChainsFigure, ReportError> {
    let plan = SnapshotPlan {
        dir: s.dir.clone().unwrap_or_else(|| out.join("snapshots")),
        strain: s.strain.unwrap_or(data.info.campaign.strain.min(5.0)),
        particles: s.particles.unwrap_or(data.info.campaign.particles),
    };
    let mut panels = Vec::new();
    for (model, stored) in &data.scenes {
        let scene = snapshot::scene_for(*model, stored.clone(), &plan);
        let label = data::model_label(*model);
        let read = snapshot::obtain(*model, &scene, &plan)
            .and_then(|p| snapshot::read(&p).map(|snap| (p, snap)));
        match read {
            Ok((path, snap)) => {
                let strain = snap.strain.map(format::phi).unwrap_or_else(|| "?".into());
                notes.push(format!(
                    "{label}: `{}` (N = {}, strain {strain}, {} contacts)",
                    path.display(),
                    snap.particles.len(),
                    snap.contacts.len()
                ));
                panels.push(ChainPanel {
                    title: format!("{label} (strain {strain})"),
                    snapshot: Some(snap),
                });
            }
            Err(e) => {
                tracing::warn!(model = %model, error = %e, "no force-chain snapshot");
                notes.push(format!("{label}: no snapshot: {e}"));
                panels.push(ChainPanel {
                    title: format!("{label} (no snapshot)"),
                    snapshot: None,
                });
            }
        }
    }
    Ok(ChainsFigure {
        title: "Fig. 2c: force chains, shear, φ = 0.65".into(),
        panels,
    })
}
