//! The whole report from a fake database: every file is written, report.md carries all
//! eight trend lines, the CSV holds every aggregate row in a fixed form, the output does not
//! depend on the run, and the database is left untouched.

use std::path::Path;

use oddflow_report::data::Quantity;
use oddflow_report::{ReportError, ReportOptions, SnapshotOptions, generate, load};
use oddflow_runner::{Flow, Model};

use crate::common::{JOBS, fake_database, fake_snapshot, temp_dir};

const FIGURES: [&str; 10] = [
    "fig2a_shear_z",
    "fig2c_force_chains",
    "fig3a_shear_viscosity",
    "fig3b_shear_lambda_over_eta_theta",
    "fig3c_shear_lambda_over_eta_parity",
    "fig3d_shear_psi1",
    "fig4a_extension_z",
    "fig4b_extension_viscosity",
    "fig4c_extension_lambda_over_eta_theta",
    "fig4d_extension_lambda_parity",
];

fn options(db: &Path, out: &Path, snapshots: &Path) -> ReportOptions {
    let mut opts = ReportOptions::new(db.to_owned(), out.to_owned());
    opts.snapshots = Some(SnapshotOptions {
        dir: Some(snapshots.to_owned()),
        ..SnapshotOptions::default()
    });
    opts
}

fn read(path: &Path) -> String {
    std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

#[test]
fn report_from_a_fake_database_writes_every_file() {
    let dir = temp_dir("fake-full");
    let db = dir.join("db.sqlite");
    fake_database(&db, 0);
    let snaps = dir.join("snapshots");
    for m in Model::ALL {
        fake_snapshot(&snaps, m.name());
    }
    let db_before = std::fs::read(&db).unwrap();
    let out = dir.join("out");
    let summary = generate(&options(&db, &out, &snaps)).unwrap();
    assert_eq!(summary.campaign, "fake");
    assert_eq!(
        summary.trends.iter().map(|t| t.0).collect::<Vec<_>>(),
        [1, 2, 3, 4, 5, 6, 7, 8]
    );
    assert_eq!(
        std::fs::read(&db).unwrap(),
        db_before,
        "the report must not write to the database"
    );

    for name in FIGURES {
        let svg = read(&out.join(format!("figures/{name}.svg")));
        assert!(
            svg.contains("<svg") && svg.contains("</svg>"),
            "{name}.svg is not an SVG document"
        );
        let png = std::fs::read(out.join(format!("figures/{name}.png"))).unwrap();
        assert!(
            png.starts_with(b"\x89PNG\r\n\x1a\n") && png.len() > 2000,
            "{name}.png is not a drawn PNG"
        );
    }
    let md = read(&out.join("report.md"));
    for (number, status) in &summary.trends {
        let line = md
            .lines()
            .find(|l| l.starts_with(&format!("### Trend {number}: ")))
            .unwrap_or_else(|| panic!("no line for trend {number}"));
        assert!(line.ends_with(&format!("— {status}")), "{line}");
    }
    for needle in [
        "particles N | 100",
        "strain per run | 2.000",
        "averaging from strain | 1.000",
        "seeds | 2 (1, 2)",
        "figures/fig3a_shear_viscosity.png",
        "Rate parity",
        "Chirality parity",
        "Mirror consistency",
        "k_n",
        "| builds | 0.1.0 (0123456789ab): 32 results; unknown build: 32 results (mixed: builds agree only to rounding) |",
    ] {
        assert!(md.contains(needle), "report.md lacks {needle:?}");
    }
    let html = read(&out.join("report.html"));
    assert!(
        html.starts_with("<!DOCTYPE html>")
            && html.contains("<img src=\"figures/fig2c_force_chains.svg\"")
    );
    assert_eq!(html.matches("<h3>Trend ").count(), 8);
}

#[test]
fn aggregates_csv_has_every_row_and_does_not_depend_on_the_run() {
    let dir = temp_dir("fake-csv");
    let db = dir.join("db.sqlite");
    fake_database(&db, 0);
    let mut opts = ReportOptions::new(db.clone(), dir.join("a"));
    opts.snapshots = None;
    generate(&opts).unwrap();
    opts.out_dir = dir.join("b");
    generate(&opts).unwrap();
    let (a, b) = (
        read(&dir.join("a/aggregates.csv")),
        read(&dir.join("b/aggregates.csv")),
    );
    assert_eq!(a, b);
    assert_eq!(
        read(&dir.join("a/report.md")),
        read(&dir.join("b/report.md"))
    );
    // 32 state points; shear has all 10 quantities, extension lacks N1 and Ψ1.
    let state_points = JOBS / 2;
    assert_eq!(
        a.lines().count(),
        1 + state_points / 2 * 10 + state_points / 2 * 8
    );
    assert_eq!(
        a.lines().next().unwrap(),
        "campaign,flow,model,phi,sign,quantity,n,n_derived,mean,se"
    );
    let first: Vec<&str> = a.lines().nth(1).unwrap().split(',').collect();
    assert_eq!(
        &first[..8],
        ["fake", "shear", "smooth", "0.5", "1", "eta", "2", "0"]
    );
    assert!(
        first[8].contains('e') && first[9].contains('e'),
        "mean and se in scientific form: {first:?}"
    );
    assert!(
        !dir.join("a/figures/fig2c_force_chains.svg").exists(),
        "no snapshots were asked for"
    );
}

#[test]
fn chirality_parity_view_matches_the_aggregates() {
    let dir = temp_dir("fake-parity");
    let db = dir.join("db.sqlite");
    fake_database(&db, 0);
    let rt = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .unwrap();
    let data = rt.block_on(load(&db, None)).unwrap();
    let agg = &data.tables.aggregates;
    assert!(!data.tables.chirality_parity.is_empty());
    for r in &data.tables.chirality_parity {
        let i = agg
            .get(r.flow, Model::RatchetCw, r.phi, r.sign, r.quantity)
            .unwrap();
        let ii = agg
            .get(r.flow, Model::RatchetCcw, r.phi, r.sign, r.quantity)
            .unwrap();
        assert!(
            (r.even - 0.5 * (i.mean + ii.mean)).abs() < 1e-12
                && (r.odd - 0.5 * (i.mean - ii.mean)).abs() < 1e-12
        );
        let se = 0.5 * i.se.unwrap().hypot(ii.se.unwrap());
        assert!(
            (r.se.unwrap() - se).abs() < 1e-12,
            "{} {}",
            r.se.unwrap(),
            se
        );
    }
    let z = agg
        .get(Flow::Extension, Model::Gear, 0.7, -1, Quantity::Z)
        .unwrap();
    assert_eq!(z.n, 2);
    assert_eq!(data.info.campaign.phi, [0.5, 0.7]);
    assert_eq!(data.scenes.len(), 4);
    assert!(data.scenes.iter().all(|(m, s)| {
        s.as_ref()
            .is_some_and(|s| s.model == *m && s.flow == Flow::Shear)
    }));
}

#[test]
fn unfinished_jobs_are_listed_as_missing_and_never_pass() {
    let dir = temp_dir("fake-partial");
    let db = dir.join("db.sqlite");
    fake_database(&db, 40);
    let mut opts = ReportOptions::new(db, dir.join("out"));
    opts.snapshots = None;
    let summary = generate(&opts).unwrap();
    assert!(
        summary
            .trends
            .iter()
            .all(|(_, s)| *s != oddflow_report::Status::Pass),
        "{:?}",
        summary.trends
    );
    let md = read(&dir.join("out/report.md"));
    assert!(md.contains("Missing:"));
    assert!(
        md.contains("(+rate): no result"),
        "unfinished state points are named"
    );
}

#[test]
fn unknown_campaign_is_named_with_the_known_ones() {
    let dir = temp_dir("fake-unknown");
    let db = dir.join("db.sqlite");
    fake_database(&db, JOBS);
    let mut opts = ReportOptions::new(db, dir.join("out"));
    opts.campaign = Some("nope".into());
    let err = generate(&opts).unwrap_err();
    assert!(matches!(err, ReportError::Campaign { .. }));
    let text = err.to_string();
    assert!(
        text.contains("no campaign \"nope\"") && text.contains("fake"),
        "{text}"
    );
}

#[test]
fn missing_database_is_refused_and_not_created() {
    let dir = temp_dir("no-db");
    let db = dir.join("absent.sqlite");
    let err = generate(&ReportOptions::new(db.clone(), dir.join("out"))).unwrap_err();
    assert!(matches!(err, ReportError::NoDatabase { .. }), "{err}");
    assert!(err.to_string().contains("absent.sqlite"));
    assert!(!db.exists());
}
