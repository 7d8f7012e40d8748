//! The estimate's choice of basis and its bad inputs. No timings: the estimate is checked
//! against measured CPU time in the bench, not here.

use std::path::Path;

use oddflow_runner::{Flow, Model};

use super::*;

fn campaign(models: &str, extra: &str) -> Campaign {
    let mu = if models.contains("coulomb") {
        "mu = [0.5]"
    } else {
        ""
    };
    let text = format!(
        "name = \"e\"\nparticles = 500\nstrain = 4.0\naverage_from = 1.0\n{extra}\n[grid]\nmodels = [{models}]\nflows = [\"shear\", \"extension\"]\nphi = [0.5, 0.7]\nrates = [1, -1]\nseeds = [1, 2]\n{mu}\n"
    );
    Campaign::from_toml(&text, Path::new("e.toml")).unwrap()
}

fn run(model: Model, flow: Flow, phi: f64, n: usize, revision: u32, cpu: f64) -> CostSample {
    CostSample {
        model,
        flow,
        phi,
        particles: n,
        revision,
        cpu_per_strain: cpu,
    }
}

fn stored(samples: Vec<CostSample>) -> StoredRuns {
    StoredRuns {
        location: "runs.sqlite".into(),
        samples,
    }
}

#[test]
fn without_runs_it_falls_back_to_the_bench_and_says_so() {
    let c = campaign("\"smooth\", \"gear\"", "");
    let empty = stored(Vec::new());
    let e = estimate(&c, Some(&empty), 2).unwrap();
    assert!(
        e.basis
            .iter()
            .any(|b| b.contains("no usable runs in runs.sqlite")
                && b.contains("docs/bench/cpu_per_strain.csv")),
        "{:?}",
        e.basis
    );
    assert!(e.groups.iter().all(|g| g.source == "bench"));
    // the bench law reproduces the bench's own figure at N = 500, φ = 0.7 within two
    // standard deviations of its residuals (the factor is one)
    let bench = bench_samples();
    let measured = bench
        .iter()
        .find(|s| s.model == Model::Smooth && s.particles == 500)
        .unwrap()
        .cpu_per_strain;
    let g = e
        .groups
        .iter()
        .find(|g| g.model == Model::Smooth && g.flow == Flow::Shear)
        .unwrap();
    let ratio = g.fit.cpu_per_strain(500, 0.7) / measured;
    let two_sigma = g.fit.factor.powi(2);
    assert!(
        ratio < two_sigma && 1.0 / ratio < two_sigma,
        "{ratio} {}",
        g.fit.factor
    );
    // extension has no bench figures for smooth: borrowed from shear, and said
    let ext = e
        .groups
        .iter()
        .find(|g| g.model == Model::Smooth && g.flow == Flow::Extension)
        .unwrap();
    assert!(
        ext.note.contains("extension cost taken from shear"),
        "{}",
        ext.note
    );
    // 32 jobs, none derived; the total is the sum over the points
    assert_eq!((e.jobs, e.derived), (32, 0));
    let sum: f64 = e
        .points
        .iter()
        .map(|p| p.jobs as f64 * p.cpu_seconds_per_job)
        .sum();
    assert!((sum / e.cpu_seconds - 1.0).abs() < 1e-12);
}

#[test]
fn runs_of_another_revision_are_used_and_the_revision_named() {
    let c = campaign("\"smooth\"", "");
    let current = oddflow_runner::NUMERICS_REVISION;
    assert_eq!(e_revision(&c), current);
    let runs = stored(vec![
        run(Model::Smooth, Flow::Shear, 0.5, 500, 1, 1.0),
        run(Model::Smooth, Flow::Shear, 0.7, 500, 1, 2.0),
        run(Model::Smooth, Flow::Shear, 0.7, 1000, 1, 5.0),
        run(Model::Smooth, Flow::Extension, 0.7, 500, 1, 3.0),
    ]);
    let e = estimate(&c, Some(&runs), 4).unwrap();
    assert!(
        e.basis.iter().any(
            |b| b.contains(&format!("no runs at numerics revision {current}"))
                && b.contains("fitted on its runs of revision 1")
        ),
        "{:?}",
        e.basis
    );
    assert!(
        e.groups
            .iter()
            .all(|g| g.source == "database" && g.revision == 1)
    );
    // shear: three runs, three terms, exact; the law goes through them
    let shear = e.groups.iter().find(|g| g.flow == Flow::Shear).unwrap();
    assert!((shear.fit.cpu_per_strain(1000, 0.7) / 5.0 - 1.0).abs() < 1e-9);
    assert_eq!(shear.fit.factor, UNMEASURED_FACTOR);
}

fn e_revision(c: &Campaign) -> u32 {
    estimate(c, None, 1).unwrap().campaign_revision
}

#[test]
fn runs_of_the_campaigns_revision_are_preferred() {
    let c = campaign("\"smooth\"", "");
    let runs = stored(vec![
        run(Model::Smooth, Flow::Shear, 0.7, 500, 1, 100.0),
        run(Model::Smooth, Flow::Shear, 0.7, 500, 2, 2.0),
    ]);
    let e = estimate(&c, Some(&runs), 1).unwrap();
    let shear = e.groups.iter().find(|g| g.flow == Flow::Shear).unwrap();
    assert_eq!(
        (shear.source, shear.revision, shear.fit.runs),
        ("database", 2, 1)
    );
    assert!(
        e.basis.iter().all(|b| !b.contains("revision 1")),
        "{:?}",
        e.basis
    );
}

#[test]
fn a_model_without_any_data_is_an_error_naming_it() {
    let c = campaign("\"coulomb\"", "");
    let err = estimate(&c, Some(&stored(Vec::new())), 2).unwrap_err();
    assert!(
        err.contains("model coulomb") && err.contains("no data"),
        "{err}"
    );
    // with stored coulomb runs it estimates
    let runs = stored(vec![
        run(Model::Coulomb, Flow::Shear, 0.5, 500, 2, 3.0),
        run(Model::Coulomb, Flow::Extension, 0.5, 500, 2, 3.0),
    ]);
    assert!(estimate(&c, Some(&runs), 2).is_ok());
}

#[test]
fn derived_jobs_cost_nothing_and_the_wall_time_is_bounded_by_the_work() {
    let c = campaign(
        "\"smooth\", \"ratchet-cw\", \"ratchet-ccw\"",
        "symmetry = \"derive\"",
    );
    let e = estimate(&c, None, 3).unwrap();
    assert!(e.derived > 0 && e.jobs + e.derived == c.jobs().len());
    let longest = e
        .points
        .iter()
        .map(|p| p.cpu_seconds_per_job)
        .fold(0.0, f64::max);
    assert!(e.wall_seconds >= e.cpu_seconds / 3.0 - 1e-9 && e.wall_seconds >= longest);
    assert!(e.wall_seconds <= e.cpu_seconds / 3.0 + longest + 1e-9);
    let one = estimate(&c, None, 1).unwrap();
    assert!((one.wall_seconds / one.cpu_seconds - 1.0).abs() < 1e-12);
    assert!(estimate(&c, None, 0).unwrap_err().contains("workers = 0"));
    // the last line of the JSON form carries the totals
    let j = e.json();
    assert_eq!(j["cpu_seconds"].as_f64(), Some(e.cpu_seconds));
    assert_eq!(j["wall_seconds"].as_f64(), Some(e.wall_seconds));
}
