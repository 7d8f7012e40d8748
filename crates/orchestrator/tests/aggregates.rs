//! The aggregate views against numbers computed by hand: means, squared standard errors
//! over seeds, rate and chirality parity, mirror consistency, and derived state points.

use oddflow_orchestrator::{Cell, Filter, Store, Table, View};
use oddflow_runner::{MeanSpin, Model, RunResult, Scene, SourcePart, StressBySource};

use crate::common::{campaign, finish_all, open, result_with, temp_db};

const TOL: f64 = 1e-12;

/// (η, λ) per (model, rate, seed) for the shear campaign below.
fn values(s: &Scene) -> (f64, f64) {
    let i = (s.seed - 1) as usize;
    match (s.model, s.rate) {
        (Model::Smooth, 1) => ([1.0, 2.0, 4.0][i], [-0.1, -0.1, -0.1][i]),
        (Model::Smooth, _) => ([2.0, 2.0, 5.0][i], [0.1, 0.1, 0.1][i]),
        (Model::RatchetCw, 1) => ([3.0, 3.0, 3.0][i], [0.1, 0.2, 0.3][i]),
        (Model::RatchetCw, _) => ([4.0, 5.0, 6.0][i], [0.3, 0.2, 0.25][i]),
        (Model::RatchetCcw, 1) => ([4.0, 6.0, 5.0][i], [-0.3, -0.1, -0.2][i]),
        (Model::RatchetCcw, _) => ([3.0, 3.0, 3.0][i], [-0.1, -0.3, -0.2][i]),
        (Model::Gear | Model::Coulomb, _) => (1.0, 0.0),
    }
}

/// The cell of `column` in the row whose named key cells equal `key`.
fn lookup(t: &Table, key: &[(&str, Cell)], column: &str) -> Option<f64> {
    let row = t
        .rows
        .iter()
        .find(|r| key.iter().all(|(k, v)| r[t.column(k).unwrap()] == *v))?;
    match &row[t.column(column).unwrap()] {
        Cell::Value(v) => *v,
        Cell::Int(i) => Some(*i as f64),
        other => panic!("{column} is {other:?}"),
    }
}

fn text(s: &str) -> Cell {
    Cell::Text(s.into())
}

fn close(a: Option<f64>, b: f64, what: &str) {
    let a = a.unwrap_or_else(|| panic!("{what}: missing"));
    assert!(
        (a - b).abs() <= TOL * b.abs().max(1.0),
        "{what}: {a} != {b}"
    );
}

#[tokio::test]
async fn aggregates_match_hand_computed_values() {
    let db = temp_db("aggregates-hand");
    let store = open(&db).await;
    let c = campaign(
        "agg",
        r#""smooth", "ratchet-cw", "ratchet-ccw""#,
        r#""shear""#,
        "1, -1",
        "1, 2, 3",
        "",
    );
    store.register(&c, None).await.unwrap();
    finish_all(&store, "agg", |s| {
        let (eta, lambda) = values(s);
        result_with(s, eta, lambda)
    })
    .await;
    let f = Filter {
        campaign: Some("agg".into()),
        ..Filter::default()
    };

    let agg = store.table(View::Aggregates, &f).await.unwrap();
    let key = |m: &str, sign: i64, q: &str| {
        vec![
            ("model", text(m)),
            ("sign", Cell::Sign(sign)),
            ("quantity", text(q)),
        ]
    };
    // smooth +: η = 1, 2, 4 → mean 7/3; Σ(x − m)² = 16/9 + 1/9 + 25/9 = 42/9; se² = (42/9)/(3·2) = 7/9.
    close(
        lookup(&agg, &key("smooth", 1, "eta"), "mean"),
        7.0 / 3.0,
        "mean eta smooth +",
    );
    close(
        lookup(&agg, &key("smooth", 1, "eta"), "se"),
        (7.0f64 / 9.0).sqrt(),
        "se eta smooth +",
    );
    close(lookup(&agg, &key("smooth", 1, "eta"), "n"), 3.0, "n");
    // smooth −: η = 2, 2, 5 → mean 3, Σ(x − m)² = 6, se² = 1.
    close(
        lookup(&agg, &key("smooth", -1, "eta"), "se"),
        1.0,
        "se eta smooth −",
    );
    // Identical values: se = 0; λ/2 and Ψ1/2 are halves.
    close(
        lookup(&agg, &key("smooth", 1, "lambda"), "se"),
        0.0,
        "se lambda smooth +",
    );
    close(
        lookup(&agg, &key("smooth", 1, "lambda_half"), "mean"),
        -0.05,
        "lambda_half",
    );
    // Ψ1 = 2 sgn(ṡ) λ = −0.2 for smooth + → Ψ1/2 = −0.1.
    close(
        lookup(&agg, &key("smooth", 1, "psi1_half"), "mean"),
        -0.1,
        "psi1_half",
    );

    // (a) Rate parity of η for smooth: even (7/3 + 3)/2 = 8/3, odd (7/3 − 3)/2 = −1/3,
    // se = sqrt(7/9 + 1)/2 = 2/3.
    let rate = store.table(View::RateParity, &f).await.unwrap();
    let rkey = vec![("model", text("smooth")), ("quantity", text("eta"))];
    close(lookup(&rate, &rkey, "even"), 8.0 / 3.0, "rate even");
    close(lookup(&rate, &rkey, "odd"), -1.0 / 3.0, "rate odd");
    close(lookup(&rate, &rkey, "se"), 2.0 / 3.0, "rate se");

    // (b) Chirality parity of λ at +: I = 0.1, 0.2, 0.3 (mean 0.2, se² = 0.02/6),
    // II = −0.3, −0.1, −0.2 (mean −0.2, se² = 0.02/6): even 0, odd 0.2, se² = (0.04/6)/4.
    let chir = store.table(View::ChiralityParity, &f).await.unwrap();
    let ckey = vec![("sign", Cell::Sign(1)), ("quantity", text("lambda"))];
    close(lookup(&chir, &ckey, "even"), 0.0, "chirality even");
    close(lookup(&chir, &ckey, "odd"), 0.2, "chirality odd");
    close(
        lookup(&chir, &ckey, "se"),
        (0.04f64 / 6.0 / 4.0).sqrt(),
        "chirality se",
    );

    // Mirror: (cw, −) vs (ccw, +), λ odd: discrepancy = 0.25 − (−1)(−0.2) = 0.05,
    // se² = 0.005/6 + 0.02/6 = 0.025/6, z = 0.05/sqrt(0.025/6).
    let mirror = store.table(View::Mirror, &f).await.unwrap();
    let mkey = |q: &str| {
        vec![
            ("model_a", text("ratchet-cw")),
            ("sign_a", Cell::Sign(-1)),
            ("model_b", text("ratchet-ccw")),
            ("quantity", text(q)),
        ]
    };
    close(
        lookup(&mirror, &mkey("lambda"), "discrepancy"),
        0.05,
        "mirror discrepancy",
    );
    close(
        lookup(&mirror, &mkey("lambda"), "z"),
        0.05 / (0.025f64 / 6.0).sqrt(),
        "mirror z",
    );
    // η is even: discrepancy = mean(4, 5, 6) − mean(4, 6, 5) = 0 exactly.
    close(
        lookup(&mirror, &mkey("eta"), "discrepancy"),
        0.0,
        "mirror eta",
    );
    // Smooth ± in shear: λ = −0.1 vs 0.1 with parity −1 agree exactly; se² is zero up to
    // round-off, so z is undefined or zero.
    let skey = vec![("model_a", text("smooth")), ("quantity", text("lambda"))];
    close(lookup(&mirror, &skey, "discrepancy"), 0.0, "smooth mirror");
    assert!(lookup(&mirror, &skey, "z").is_none_or(|z| z == 0.0));
}

#[tokio::test]
async fn wide_view_agrees_with_long_view() {
    let db = temp_db("aggregates-wide");
    let store = open(&db).await;
    let c = campaign("wide", r#""smooth""#, r#""shear""#, "1", "1, 2, 3", "");
    store.register(&c, None).await.unwrap();
    finish_all(&store, "wide", |s| result_with(s, values(s).0, values(s).1)).await;
    let (eta, se2): (f64, f64) = sqlx::query_as(
        "SELECT eta, eta_se2 FROM aggregates_wide WHERE campaign = 'wide' AND model = 'smooth'",
    )
    .fetch_one(store.pool())
    .await
    .unwrap();
    close(Some(eta), 7.0 / 3.0, "wide eta");
    close(Some(se2), 7.0 / 9.0, "wide eta_se2");
}

#[tokio::test]
async fn derived_state_points_carry_the_parity_signs() {
    let db = temp_db("aggregates-derived");
    let store = open(&db).await;
    let c = campaign(
        "der",
        r#""smooth", "ratchet-cw", "ratchet-ccw""#,
        r#""shear", "extension""#,
        "1, -1",
        "1, 2",
        "symmetry = \"derive\"",
    );
    store.register(&c, None).await.unwrap();
    let ran = finish_all(&store, "der", |s| {
        let eta = 2.0 + s.seed as f64 + if s.rate < 0 { 0.5 } else { 0.0 };
        let lambda = 0.1 * s.seed as f64
            + if s.model == Model::RatchetCw {
                0.3
            } else {
                0.0
            };
        result_with(s, eta, lambda)
    })
    .await;
    // Shear runs smooth +, cw +, cw −; extension runs smooth +, cw +; two seeds each.
    assert_eq!(ran.len(), 2 * (3 + 2));
    let status = store.status(Some("der")).await.unwrap();
    assert_eq!((status[0].done, status[0].derived), (10, 14));

    let f = Filter {
        campaign: Some("der".into()),
        ..Filter::default()
    };
    let agg = store.table(View::Aggregates, &f).await.unwrap();
    let get = |flow: &str, m: &str, sign: i64, q: &str, col: &str| {
        lookup(
            &agg,
            &[
                ("flow", text(flow)),
                ("model", text(m)),
                ("sign", Cell::Sign(sign)),
                ("quantity", text(q)),
            ],
            col,
        )
    };
    // Shear: smooth − from smooth + by reflection: η equal, λ and θ flipped.
    close(
        get("shear", "smooth", -1, "eta", "mean"),
        3.5,
        "smooth − eta",
    );
    close(
        get("shear", "smooth", -1, "lambda", "mean"),
        -0.15,
        "smooth − lambda",
    );
    close(
        get("shear", "smooth", -1, "theta", "mean"),
        -get("shear", "smooth", 1, "theta", "mean").unwrap(),
        "theta",
    );
    close(
        get("shear", "smooth", -1, "eta", "n_derived"),
        2.0,
        "n_derived",
    );
    // ccw + from cw − (η 4, λ 0.45), ccw − from cw + (η 3.5, λ 0.45), λ flipped.
    close(
        get("shear", "ratchet-ccw", 1, "eta", "mean"),
        4.0,
        "ccw + eta",
    );
    close(
        get("shear", "ratchet-ccw", 1, "lambda", "mean"),
        -0.45,
        "ccw + lambda",
    );
    close(
        get("shear", "ratchet-ccw", -1, "eta", "mean"),
        3.5,
        "ccw − eta",
    );
    // Ψ1 is even under the reflection: Ψ1(ccw +) = Ψ1(cw −) = 2·(−1)·0.45.
    close(
        get("shear", "ratchet-ccw", 1, "psi1_half", "mean"),
        -0.45,
        "ccw + psi1/2",
    );
    // Extension: rotation keeps everything (cw −), reflection flips λ (ccw ±).
    close(
        get("extension", "ratchet-cw", -1, "lambda", "mean"),
        0.45,
        "ext cw − lambda",
    );
    close(
        get("extension", "ratchet-ccw", 1, "lambda", "mean"),
        -0.45,
        "ext ccw + lambda",
    );
    close(
        get("extension", "ratchet-ccw", -1, "lambda", "mean"),
        -0.45,
        "ext ccw − lambda",
    );
    close(
        get("extension", "smooth", -1, "lambda", "mean"),
        0.15,
        "ext smooth − lambda",
    );
    // Derived points are marked, and the mirror check only compares simulated ones.
    assert!(
        agg.rows
            .iter()
            .any(|r| r[agg.column("n_derived").unwrap()] == Cell::Int(2))
    );
    let mirror = store.table(View::Mirror, &f).await.unwrap();
    assert!(
        mirror.rows.is_empty(),
        "derived points were compared: {mirror:?}"
    );
}

/// A result whose stress by source, spins and antisymmetric stress are set from the scene:
/// lubrication carries η − 1 − c and λ − l, normal contacts c and l, the imposed term 1.
fn result_with_sources(s: &Scene, eta: f64, lambda: f64, c: f64, l: f64) -> RunResult {
    let mut r = result_with(s, eta, lambda);
    let part = |e: f64, lam: f64| SourcePart {
        eta: e,
        lambda: lam,
        lambda_over_eta: lam / eta,
        ..SourcePart::default()
    };
    r.stress_by_source = Some(StressBySource {
        imposed: part(1.0, 0.0),
        lubrication: part(eta - 1.0 - c, lambda - l),
        contact_normal: part(c, l),
        contact_tangential: part(0.0, 0.0),
        contact_tangential_engaged: None,
        contact_tangential_free: None,
    });
    r.mean_spin = Some(MeanSpin {
        small: 0.5 * l,
        large: l,
        ..MeanSpin::default()
    });
    r.contact_antisymmetric =
        Some(serde_json::from_value(serde_json::json!({"mean": -l, "se": 0.0})).unwrap());
    r
}

#[tokio::test]
async fn the_stress_by_source_aggregates_per_part_with_the_parity_signs() {
    let db = temp_db("aggregates-sources");
    let store = open(&db).await;
    let c = campaign(
        "src",
        r#""smooth", "ratchet-cw", "ratchet-ccw""#,
        r#""shear""#,
        "1, -1",
        "1, 2",
        "symmetry = \"derive\"",
    );
    store.register(&c, None).await.unwrap();
    finish_all(&store, "src", |s| {
        let k = s.seed as f64;
        let (eta, lambda) = (3.0 + k, 0.1 * k * s.rate as f64);
        if s.model == Model::Smooth {
            // Smooth particles' results as stored before the split: no part rows.
            let mut r = result_with(s, eta, lambda);
            (r.stress_by_source, r.mean_spin, r.contact_antisymmetric) = (None, None, None);
            return r;
        }
        result_with_sources(s, eta, lambda, 0.5 * k, 0.04 * k + 0.01 * s.rate as f64)
    })
    .await;
    let f = Filter {
        campaign: Some("src".into()),
        ..Filter::default()
    };
    let agg = store.table(View::Aggregates, &f).await.unwrap();
    let get = |m: &str, sign: i64, q: &str| {
        lookup(
            &agg,
            &[
                ("model", text(m)),
                ("sign", Cell::Sign(sign)),
                ("quantity", text(q)),
            ],
            "mean",
        )
    };
    // ratchet-cw +, seeds 1 and 2: contact_normal.eta = 0.5, 1.0; lambda part 0.05, 0.09;
    // lubrication.eta = 4 − 1 − 0.5, 5 − 1 − 1 (mean 2.75); spins half and whole the contact λ part.
    close(
        get("ratchet-cw", 1, "contact_normal.eta"),
        0.75,
        "cw+ normal eta",
    );
    close(
        get("ratchet-cw", 1, "contact_normal.lambda"),
        0.07,
        "cw+ normal lambda",
    );
    close(
        get("ratchet-cw", 1, "lubrication.eta"),
        2.75,
        "cw+ lubrication eta",
    );
    close(
        get("ratchet-cw", 1, "lubrication.lambda"),
        0.15 - 0.07,
        "cw+ lub lambda",
    );
    close(get("ratchet-cw", 1, "imposed.eta"), 1.0, "imposed");
    close(get("ratchet-cw", 1, "spin_large"), 0.07, "spin");
    close(
        get("ratchet-cw", 1, "contact_antisymmetric"),
        -0.07,
        "antisymmetric",
    );
    // The parts sum to the total.
    let sum: f64 = [
        "imposed",
        "lubrication",
        "contact_normal",
        "contact_tangential",
    ]
    .iter()
    .map(|p| get("ratchet-cw", -1, &format!("{p}.lambda")).unwrap())
    .sum();
    close(get("ratchet-cw", -1, "lambda"), sum, "sum rule");
    // ratchet-ccw + is derived from ratchet-cw − (contact λ part 0.03, 0.07): η parts
    // equal, λ parts and the pseudo-scalars change sign.
    close(
        get("ratchet-ccw", 1, "contact_normal.eta"),
        0.75,
        "ccw+ normal eta",
    );
    close(
        get("ratchet-ccw", 1, "contact_normal.lambda"),
        -0.05,
        "ccw+ normal lambda",
    );
    close(
        get("ratchet-ccw", 1, "spin_small"),
        0.025 * -1.0,
        "ccw+ spin",
    );
    close(
        get("ratchet-ccw", 1, "contact_antisymmetric"),
        0.05,
        "ccw+ antisymmetric",
    );
    // Results without the split add no rows, and the chirality parity covers the parts.
    assert_eq!(get("smooth", 1, "lubrication.eta"), None);
    assert!(get("smooth", 1, "eta").is_some());
    let chir = store.table(View::ChiralityParity, &f).await.unwrap();
    let odd = lookup(
        &chir,
        &[
            ("sign", Cell::Sign(1)),
            ("quantity", text("contact_normal.lambda")),
        ],
        "odd",
    );
    close(odd, (0.07 - -0.05) / 2.0, "odd part of the contact lambda");
    // A part's name is a valid filter; a made-up one is refused naming the field.
    let one = Filter {
        quantity: Some("lubrication.lambda_over_eta".into()),
        ..f.clone()
    };
    assert!(one.check().is_ok());
    let bad = Filter {
        quantity: Some("lubrication.zeta".into()),
        ..f
    };
    let e = bad.check().unwrap_err();
    assert!(
        e.contains("quantity") && e.contains("lubrication.eta"),
        "{e}"
    );
}
