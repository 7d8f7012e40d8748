//! Sweep axes: which jobs they multiply, the values each job runs with, the labels the
//! views group by, the hashes of campaigns without axes, and every kind of refusal.

use std::path::Path;

use oddflow_runner::{Model, default_stiffness};

use super::*;

const BASE: &str = r#"
name = "s"
particles = 60
strain = 2.0
average_from = 1.0
"#;

fn campaign(grid: &str) -> Result<Campaign, String> {
    let text =
        format!("{BASE}[grid]\nflows = [\"shear\"]\nphi = [0.7]\nrates = [1]\nseeds = [1]\n{grid}");
    Campaign::from_toml(&text, Path::new("s.toml")).map_err(|e| e.to_string())
}

fn refused(grid: &str, parts: &[&str]) {
    match campaign(grid) {
        Ok(_) => panic!("accepted {grid}"),
        Err(e) => {
            for p in parts {
                assert!(e.contains(p), "{e:?} does not mention {p:?}");
            }
        }
    }
}

#[test]
fn each_axis_multiplies_only_the_models_it_acts_on() {
    let c = campaign(
        "models = [\"smooth\", \"gear\", \"ratchet-cw\"]\nkt_over_kn = [0.25, 0.5, 1.0]\nmu_lock = [1.0, inf]\n",
    )
    .unwrap();
    let count = |m: Model| c.jobs().iter().filter(|j| j.scene.model == m).count();
    assert_eq!(
        (
            count(Model::Smooth),
            count(Model::Gear),
            count(Model::RatchetCw)
        ),
        (1, 3, 6)
    );
    for j in c.jobs() {
        let (kn, kt) = (j.scene.numerics.kn.unwrap(), j.scene.numerics.kt);
        assert_eq!(kn, default_stiffness(j.scene.model, 0.7).0, "{}", j.variant);
        if j.scene.model == Model::Smooth {
            assert_eq!((kt, j.variant.as_str()), (None, ""));
            continue;
        }
        let label: f64 = j
            .variant
            .split(' ')
            .find_map(|p| p.strip_prefix("kt_over_kn="))
            .expect("labelled")
            .parse()
            .unwrap();
        assert!((kt.unwrap() / kn - label).abs() < 1e-12, "{}", j.variant);
    }
    let labels: std::collections::HashSet<_> = c
        .jobs()
        .iter()
        .map(|j| (j.scene.model, j.variant.clone()))
        .collect();
    assert_eq!(
        labels.len(),
        c.jobs().len(),
        "one label per job of a state point"
    );
    // μ_lock = ∞ is the default: those jobs carry no μ_lock and no mu_lock label
    let r: Vec<_> = c
        .jobs()
        .iter()
        .filter(|j| j.scene.model == Model::RatchetCw)
        .collect();
    assert_eq!(r.iter().filter(|j| j.scene.mu_lock.is_none()).count(), 3);
    assert_eq!(
        r.iter().filter(|j| j.variant.contains("mu_lock=1")).count(),
        3
    );
}

#[test]
fn the_default_point_of_a_sweep_is_the_job_of_a_campaign_without_it() {
    let plain = campaign("models = [\"ratchet-cw\", \"gear\"]\n").unwrap();
    let swept = campaign(
        "models = [\"ratchet-cw\", \"gear\"]\nmu_lock = [1.0, inf]\nmu_free = [0.0, 0.5]\n",
    )
    .unwrap();
    for j in plain.jobs() {
        let same = swept
            .jobs()
            .iter()
            .find(|s| s.id == j.id)
            .expect("the default point");
        assert_eq!(
            (&same.scene_json, &same.variant),
            (&j.scene_json, &j.variant)
        );
    }
    assert_eq!(swept.jobs().len(), 4 + 1);
    // a campaign without axes stores the definition it stored before the axes existed
    assert!(!plain.definition_json().unwrap().contains("sweep"));
    assert!(swept.definition_json().unwrap().contains("sweep"));
}

#[test]
fn kn_scale_multiplies_the_table_and_keeps_kt_over_kn() {
    let c =
        campaign("models = [\"gear\", \"smooth\"]\nkn_scale = [0.5, 3.0]\ndelta = [1e-2, 1e-4]\n")
            .unwrap();
    assert_eq!(c.jobs().len(), 2 * 2 * 2);
    for j in c.jobs() {
        let (kn0, kt0) = default_stiffness(j.scene.model, 0.7);
        let n = &j.scene.numerics;
        let f = n.kn.unwrap() / kn0;
        assert!((f - 0.5).abs() < 1e-12 || (f - 3.0).abs() < 1e-12, "{f}");
        if j.scene.model == Model::Gear {
            assert!((n.kt.unwrap() / n.kn.unwrap() - kt0 / kn0).abs() < 1e-12);
        }
        assert!(
            j.variant.contains(&format!("delta={}", n.delta)),
            "{}",
            j.variant
        );
    }
}

#[test]
fn mirror_images_are_derived_within_one_sweep_point() {
    let grid = "models = [\"ratchet-cw\", \"ratchet-ccw\"]\nkn_scale = [1.0, 3.0]\n";
    let c = Campaign::from_toml(
        &format!("{BASE}symmetry = \"derive\"\n[grid]\nflows = [\"shear\"]\nphi = [0.7]\nrates = [1, -1]\nseeds = [1]\n{grid}"),
        Path::new("s.toml"),
    )
    .unwrap();
    assert_eq!(c.jobs().len(), 8);
    for j in c.jobs() {
        if let crate::job::Plan::Derive { source, .. } = &j.plan {
            let s = c.jobs().iter().find(|k| &k.id == source).unwrap();
            assert_eq!(s.variant, j.variant);
            assert_eq!(s.scene.numerics.kn, j.scene.numerics.kn);
        }
    }
    let derived = c
        .jobs()
        .iter()
        .filter(|j| j.plan != crate::job::Plan::Run)
        .count();
    assert_eq!(derived, 4);
}

#[test]
fn out_of_range_values_are_refused_naming_the_axis() {
    refused(
        "models = [\"gear\"]\nkn = [-1.0]\n",
        &["grid.kn[0] = -1", "allowed"],
    );
    refused(
        "models = [\"gear\"]\ndelta = [1e-3, 0.5]\n",
        &["grid.delta[1] = 0.5", "allowed"],
    );
    refused(
        "models = [\"gear\"]\nkn_scale = [0.0]\n",
        &["grid.kn_scale[0] = 0", "(0, "],
    );
    refused(
        "models = [\"ratchet-cw\"]\nmu_lock = [-2.0]\n",
        &["grid.mu_lock[0] = -2", "or inf"],
    );
    refused(
        "models = [\"ratchet-cw\"]\nmu_free = [inf]\n",
        &["grid.mu_free[0] = inf", "allowed"],
    );
    refused(
        "models = [\"gear\"]\nkt = [1e3, 1e3]\n",
        &["grid.kt", "twice"],
    );
}

#[test]
fn axes_without_a_use_or_set_twice_are_refused_naming_the_field() {
    refused(
        "models = [\"smooth\"]\nkt = [1e3]\n",
        &["grid.kt", "smooth", "tangential"],
    );
    refused(
        "models = [\"smooth\", \"gear\"]\nmu_lock = [1.0]\n",
        &["grid.mu_lock", "ratchets"],
    );
    refused(
        "models = [\"gear\"]\nkn = [1e4]\nkn_scale = [2.0]\n",
        &["grid.kn and grid.kn_scale"],
    );
    refused(
        "models = [\"gear\"]\nkt = [1e4]\nkt_over_kn = [0.5]\n",
        &["grid.kt and grid.kt_over_kn"],
    );
    let with_table =
        "models = [\"gear\"]\nkn_scale = [2.0]\n[[stiffness]]\nphi = 0.7\nkn = 1e4\nkt = 5e3\n";
    refused(with_table, &["[[stiffness]]", "grid.kn"]);
    let with_friction = "models = [\"ratchet-cw\"]\nmu_lock = [1.0]\n[[friction]]\nmu_lock = 2.0\n";
    refused(with_friction, &["grid.mu_lock", "[[friction]]"]);
}

#[test]
fn one_at_a_time_runs_the_baseline_once_and_each_axis_alone() {
    let c = campaign(
        "models = [\"smooth\", \"gear\", \"ratchet-cw\"]\ndesign = \"one-at-a-time\"\n\
         kn_scale = [0.5, 1.0, 3.0]\nkt_over_kn = [0.25, 0.5]\ndelta = [1e-2, 1e-3]\nmu_lock = [1.0, inf]\n",
    )
    .unwrap();
    let labels = |m: Model| -> Vec<String> {
        c.jobs()
            .iter()
            .filter(|j| j.scene.model == m)
            .map(|j| j.variant.clone())
            .collect()
    };
    // k_n × 1, k_t/k_n = 0.5 (the table's), δ = 1e-3 (the default) and μ_lock = ∞ give
    // the baseline scene again, so they are the baseline job, labelled "".
    assert_eq!(
        labels(Model::Smooth),
        ["", "kn_scale=0.5", "kn_scale=3", "delta=0.01"]
    );
    assert_eq!(
        labels(Model::Gear),
        [
            "",
            "kn_scale=0.5",
            "kn_scale=3",
            "kt_over_kn=0.25",
            "delta=0.01"
        ]
    );
    assert_eq!(
        labels(Model::RatchetCw),
        [
            "",
            "kn_scale=0.5",
            "kn_scale=3",
            "kt_over_kn=0.25",
            "delta=0.01",
            "mu_lock=1"
        ]
    );
    let (kn0, kt0) = default_stiffness(Model::Gear, 0.7);
    for j in c.jobs().iter().filter(|j| j.scene.model == Model::Gear) {
        let n = &j.scene.numerics;
        let want = match j.variant.as_str() {
            "kn_scale=0.5" => (0.5 * kn0, 0.5 * kt0, 1e-3),
            "kn_scale=3" => (3.0 * kn0, 3.0 * kt0, 1e-3),
            "kt_over_kn=0.25" => (kn0, 0.25 * kn0, 1e-3),
            "delta=0.01" => (kn0, kt0, 1e-2),
            _ => (kn0, kt0, 1e-3),
        };
        assert_eq!(
            (n.kn.unwrap(), n.kt.unwrap(), n.delta),
            want,
            "{}",
            j.variant
        );
    }
    let product =
        campaign("models = [\"gear\"]\nkn_scale = [0.5, 3.0]\ndelta = [1e-2, 1e-4]\n").unwrap();
    assert_eq!(product.jobs().len(), 4);
}

#[test]
fn an_unknown_design_is_refused_by_name() {
    refused(
        "models = [\"gear\"]\ndesign = \"latin\"\nkn_scale = [3.0]\n",
        &["grid.design", "latin", "one-at-a-time"],
    );
}

#[test]
fn a_definition_with_an_infinite_mu_lock_reads_back() {
    let c = campaign("models = [\"ratchet-cw\"]\nmu_lock = [1.0, inf]\n").unwrap();
    let json = c.definition_json().unwrap();
    let back: Campaign = serde_json::from_str(&json).unwrap();
    assert_eq!(back.sweep.mu_lock, [1.0, f64::INFINITY]);
}
