//! `oddflow report`: the command-line front end of [`crate::generate`].

use std::path::PathBuf;

use crate::{ReportError, ReportOptions, SnapshotOptions, generate};

/// Arguments of `oddflow report`.
#[derive(clap::Args, Debug, Clone)]
pub struct ReportArgs {
    /// Results database, opened read-only: a SQLite file or a `postgres://` URL.
    #[arg(long, default_value = "results/oddflow.sqlite")]
    pub db: PathBuf,
    /// Campaign to report on [default: the one with the most finished jobs].
    #[arg(long)]
    pub campaign: Option<String>,
    /// Output directory for report.md, report.html, figures/ and the CSV tables.
    #[arg(long, default_value = "docs/results")]
    pub out: PathBuf,
    /// Folder of force-chain snapshots, one sub-folder per model (smooth, gear, ratchet-cw,
    /// ratchet-ccw) holding `oddflow run --out DIR --snapshots S` output; models without
    /// one are run now and their snapshot is kept there [default: OUT/snapshots].
    #[arg(long)]
    pub snapshots_dir: Option<PathBuf>,
    /// Strain of the snapshot runs the report makes [default: min(5, campaign strain)].
    #[arg(long, value_parser = positive)]
    pub snapshot_strain: Option<f64>,
    /// Particles of the snapshot runs [default: the campaign's N].
    #[arg(long)]
    pub snapshot_particles: Option<usize>,
    /// Leave out the force-chain figure (no runs).
    #[arg(long)]
    pub no_snapshots: bool,
    /// Rate sign of the plotted values: 1 (the paper's convention) or -1.
    #[arg(long, default_value_t = 1, allow_negative_numbers = true, value_parser = sign)]
    pub rate: i32,
    /// Write the rules page instead (OUT/rules.md): every friction variant of the
    /// campaign (default campaign "rules") side by side, with the trends under each of
    /// the paper's open conventions.
    #[arg(long)]
    pub rules: bool,
    /// Write the verdict page instead (OUT/verdict.md): the paper's eight statements
    /// judged on this database's campaign (the main campaign, default rule) and on every
    /// rule of the rules study.
    #[arg(long, conflicts_with = "rules")]
    pub verdict: bool,
    /// Write the steady-state tables and figures instead (OUT/steady_state/): every run of
    /// the database with a stored time series, its detected window against the fixed
    /// window 3–15 and the automatic length replayed on its series.
    #[arg(long, conflicts_with_all = ["rules", "verdict"])]
    pub steady: bool,
    /// Write the sensitivity page instead (OUT/sensitivity.md): λ/η, its chirality parts
    /// and their split by source against k_n, k_t/k_n, δ and μ_lock, from a campaign
    /// that varies them one at a time (default campaign "sensitivity").
    #[arg(long, conflicts_with_all = ["rules", "verdict", "steady"])]
    pub sensitivity: bool,
    /// Write the sources page instead (OUT/sources.md): the chirality-even and -odd parts
    /// of λ/η split by source (lubrication, normal contact, tangential contact on engaged
    /// and free teeth) against φ, one figure per flow (default campaign "sources").
    #[arg(long, conflicts_with_all = ["rules", "verdict", "steady", "sensitivity"])]
    pub sources: bool,
    /// Database of the split by source (campaign "sources") whose numbers explain the
    /// odd part of λ/η on the verdict page (read-only; left out when absent).
    #[arg(long, default_value = "docs/results/sources/sources.sqlite")]
    pub sources_db: PathBuf,
    /// Database of the sensitivity campaign the verdict page cites on the odd part's sign
    /// (read-only; left out when absent).
    #[arg(long, default_value = "docs/results/sensitivity/sensitivity.sqlite")]
    pub sensitivity_db: PathBuf,
    /// Database of the rules study the verdict page compares with (read-only).
    #[arg(long, default_value = "docs/results/rules/rules.sqlite")]
    pub rules_db: PathBuf,
    /// Campaign of the rules study.
    #[arg(long, default_value = "rules")]
    pub rules_campaign: String,
}

fn positive(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(v) if v > 0.0 && v.is_finite() => Ok(v),
        _ => Err(format!("{s:?}: expected a positive number")),
    }
}

fn sign(s: &str) -> Result<i32, String> {
    match s {
        "1" | "+1" => Ok(1),
        "-1" => Ok(-1),
        _ => Err(format!("{s:?}: allowed values are 1 and -1")),
    }
}

impl ReportArgs {
    /// The options these arguments ask for.
    pub fn options(&self) -> ReportOptions {
        let snapshots = (!self.no_snapshots).then(|| SnapshotOptions {
            dir: self.snapshots_dir.clone(),
            strain: self.snapshot_strain,
            particles: self.snapshot_particles,
        });
        ReportOptions {
            db: self.db.clone(),
            campaign: self.campaign.clone(),
            out_dir: self.out.clone(),
            snapshots,
            sign: self.rate,
        }
    }
}

/// Runs `oddflow report` and prints what it wrote and the trend outcomes.
pub fn main(args: ReportArgs) -> Result<(), ReportError> {
    if args.rules {
        let campaign = args.campaign.as_deref().unwrap_or("rules");
        let files = crate::rules::generate(&args.db, campaign, &args.out)?;
        println!(
            "campaign {campaign}: wrote {} files to {}",
            files.len(),
            args.out.display()
        );
        if let Some(f) = files.first() {
            println!("  {}", f.display());
        }
        return Ok(());
    }
    if args.steady {
        let files = crate::steady::generate(&args.db, &args.out)?;
        println!(
            "wrote {} files to {}",
            files.len(),
            args.out.join("steady_state").display()
        );
        return Ok(());
    }
    if args.sources {
        let campaign = args.campaign.as_deref().unwrap_or("sources");
        let path = crate::sources::generate(&args.db, campaign, &args.out)?;
        println!("wrote {}", path.display());
        return Ok(());
    }
    if args.sensitivity {
        let campaign = args.campaign.as_deref().unwrap_or("sensitivity");
        let path = crate::sensitivity::generate(&args.db, campaign, &args.out)?;
        println!("wrote {}", path.display());
        return Ok(());
    }
    if args.verdict {
        let path = crate::verdict::generate(
            &args.db,
            args.campaign.as_deref(),
            &args.rules_db,
            &args.rules_campaign,
            &crate::verdict::Extra {
                sources_db: Some(&args.sources_db),
                sensitivity_db: Some(&args.sensitivity_db),
            },
            &args.out,
        )?;
        println!("wrote {}", path.display());
        return Ok(());
    }
    let summary = generate(&args.options())?;
    println!(
        "campaign {}: wrote {} files to {}",
        summary.campaign,
        summary.files.len(),
        args.out.display()
    );
    for f in summary.files.iter().take(2) {
        println!("  {}", f.display());
    }
    for (number, status) in &summary.trends {
        println!("trend {number}: {status}");
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::Parser;

    #[derive(Parser)]
    struct Cmd {
        #[command(flatten)]
        args: ReportArgs,
    }

    fn parse(args: &[&str]) -> Result<ReportOptions, String> {
        let argv = std::iter::once("report").chain(args.iter().copied());
        Cmd::try_parse_from(argv)
            .map(|c| c.args.options())
            .map_err(|e| e.to_string())
    }

    #[test]
    fn defaults_are_the_documented_ones() {
        let o = parse(&[]).unwrap();
        assert_eq!(
            (o.db, o.out_dir),
            (
                PathBuf::from("results/oddflow.sqlite"),
                PathBuf::from("docs/results")
            )
        );
        assert_eq!((o.campaign, o.sign), (None, 1));
        assert_eq!(o.snapshots, Some(SnapshotOptions::default()));
    }

    #[test]
    fn flags_reach_the_options() {
        let o = parse(&["--rate", "-1", "--no-snapshots", "--campaign", "quick"]).unwrap();
        assert_eq!(
            (o.sign, o.snapshots, o.campaign.as_deref()),
            (-1, None, Some("quick"))
        );
        let o = parse(&[
            "--snapshot-strain",
            "2.5",
            "--snapshot-particles",
            "300",
            "--snapshots-dir",
            "s",
        ])
        .unwrap();
        let s = o.snapshots.unwrap();
        assert_eq!(
            (s.strain, s.particles, s.dir),
            (Some(2.5), Some(300), Some(PathBuf::from("s")))
        );
    }

    #[test]
    fn bad_values_are_refused_by_name() {
        assert!(
            parse(&["--rate", "2"])
                .unwrap_err()
                .contains("allowed values are 1 and -1")
        );
        assert!(
            parse(&["--snapshot-strain", "0"])
                .unwrap_err()
                .contains("expected a positive number")
        );
    }
}
