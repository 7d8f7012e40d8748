use super::mirror::mirror_line;
use super::status::eta_seconds;
use super::table::{Format, render};
use crate::store::{CampaignStatus, Cell, Table};

fn table() -> Table {
    Table {
        columns: vec!["campaign", "phi", "sign", "mean", "se"],
        rows: vec![vec![
            Cell::Text("a,b".into()),
            Cell::Coord(0.4),
            Cell::Sign(-1),
            Cell::Value(Some(0.1)),
            Cell::Value(None),
        ]],
    }
}

#[test]
fn csv_is_fixed_format() {
    assert_eq!(
        render(&table(), Format::Csv),
        "campaign,phi,sign,mean,se\n\"a,b\",0.4,-1,1.000000000e-1,\n"
    );
}

#[test]
fn json_is_valid_and_ordered() {
    let text = render(&table(), Format::Json);
    let v: serde_json::Value = serde_json::from_str(&text).unwrap();
    assert_eq!(v[0]["mean"], 0.1);
    assert!(v[0]["se"].is_null());
    assert!(text.find("campaign").unwrap() < text.find("mean").unwrap());
}

/// A mirror view: `exact` pairs with z = 0 and independent ones with the given z.
fn mirror(exact: usize, independent: &[f64]) -> Table {
    let row = |z: f64| {
        let mut r: Vec<Cell> = ["extension", "eta", "smooth"]
            .map(|t| Cell::Text(t.into()))
            .into();
        r.extend([Cell::Sign(1), Cell::Text("smooth".into()), Cell::Sign(-1)]);
        r.extend([
            Cell::Coord(0.7),
            Cell::Text("rotate".into()),
            Cell::Value(Some(z)),
        ]);
        r
    };
    Table {
        columns: vec![
            "flow", "quantity", "model_a", "sign_a", "model_b", "sign_b", "phi", "relation", "z",
        ],
        rows: (0..exact)
            .map(|_| row(0.0))
            .chain(independent.iter().map(|&z| row(z)))
            .collect(),
    }
}

#[test]
fn independent_runs_too_short_or_too_few_are_not_compared() {
    let m = mirror(3, &[15.74, -4.0, 0.5]);
    // the smoke campaign: 2 seeds, averaged over 0.5 strain
    let line = mirror_line(&m, Some(2), Some(0.5));
    assert!(
        line.starts_with("mirror consistency: 6 comparisons, 3 exact"),
        "{line}"
    );
    assert!(
        line.contains("the 3 between independent runs are not meaningful at this length")
            && line.contains("2 seeds per point (3 needed)")
            && line.contains("an averaging window of 0.5 strain (2 needed)"),
        "{line}"
    );
    assert!(!line.contains("|z|") && !line.contains("beyond"), "{line}");
    // enough seeds, too short a window; and the other way round
    let short = mirror_line(&m, Some(5), Some(1.0));
    assert!(
        short.contains("not meaningful") && !short.contains("seeds per point"),
        "{short}"
    );
    let few = mirror_line(&m, Some(2), Some(12.0));
    assert!(
        few.contains("not meaningful") && !few.contains("window"),
        "{few}"
    );
}

#[test]
fn independent_runs_long_enough_are_compared_by_z() {
    let m = mirror(3, &[15.74, -4.0, 0.5]);
    let line = mirror_line(&m, Some(5), Some(12.0));
    assert!(
        line.contains(
            "3 between independent runs, 2 of them beyond 3 standard errors; largest |z| = 15.74"
        ),
        "{line}"
    );
    assert!(
        !line.contains("rough") && !line.contains("not meaningful"),
        "{line}"
    );
    let rough = mirror_line(&m, Some(3), Some(2.0));
    assert!(
        rough.contains("largest |z|") && rough.contains("only 3 seeds"),
        "{rough}"
    );
    // all exact: nothing statistical to qualify, whatever the length
    let exact = mirror_line(&mirror(4, &[]), Some(2), Some(0.5));
    assert!(exact.contains("4 comparisons, all exact"), "{exact}");
}

#[test]
fn eta_uses_running_workers() {
    let s = CampaignStatus {
        pending: 3,
        running: 2,
        running_fraction: 1.0,
        mean_job_seconds: Some(10.0),
        ..Default::default()
    };
    assert_eq!(eta_seconds(&s, 2), Some(20.0));
    assert_eq!(eta_seconds(&s, 0), None);
}
