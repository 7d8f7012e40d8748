//! Campaign files: expansion, stiffness resolution, and the error message of each kind of
//! malformed file (it must name the field, the value and what is allowed).

use std::path::Path;

use oddflow_runner::{Flow, Model};

use super::*;
use crate::job::Plan;

const GOOD: &str = r#"
name = "t"
particles = 60
strain = 2.0
average_from = 1.0
[grid]
models = ["smooth", "gear", "ratchet-cw", "ratchet-ccw"]
flows = ["shear", "extension"]
phi = [0.4, 0.7]
rates = [1, -1]
seeds = [1, 2]
"#;

fn parse(text: &str) -> Result<Campaign, String> {
    Campaign::from_toml(text, Path::new("t.toml")).map_err(|e| e.to_string())
}

fn error_of(text: &str) -> String {
    match parse(text) {
        Ok(_) => panic!("accepted a malformed campaign:\n{text}"),
        Err(e) => e,
    }
}

fn assert_mentions(err: &str, parts: &[&str]) {
    for p in parts {
        assert!(err.contains(p), "error {err:?} does not mention {p:?}");
    }
}

#[test]
fn expands_the_full_grid_in_order() {
    let c = parse(GOOD).unwrap();
    assert_eq!(c.jobs().len(), 4 * 2 * 2 * 2 * 2);
    let first = &c.jobs()[0].scene;
    assert_eq!(
        (first.flow, first.model, first.phi, first.rate, first.seed),
        (Flow::Shear, Model::Smooth, 0.4, 1, 1)
    );
    assert_eq!(c.jobs()[1].scene.seed, 2);
    assert!(c.jobs().iter().all(|j| j.plan == Plan::Run));
    let ids: std::collections::HashSet<_> = c.jobs().iter().map(|j| &j.id).collect();
    assert_eq!(ids.len(), c.jobs().len());
}

#[test]
fn stiffness_is_resolved_explicitly() {
    let c = parse(GOOD).unwrap();
    for j in c.jobs() {
        let (kn, kt) = oddflow_runner::default_stiffness(j.scene.model, j.scene.phi);
        assert_eq!(j.scene.numerics.kn, Some(kn));
        assert_eq!(
            j.scene.numerics.kt,
            j.scene.model.frictional().then_some(kt)
        );
    }
    let text =
        format!("{GOOD}\n[[stiffness]]\nphi = 0.7\nmodels = [\"gear\"]\nkn = 5e4\nkt = 2e4\n");
    let c = parse(&text).unwrap();
    let gear = c
        .jobs()
        .iter()
        .find(|j| j.scene.model == Model::Gear && j.scene.phi == 0.7)
        .unwrap();
    assert_eq!(
        (gear.scene.numerics.kn, gear.scene.numerics.kt),
        (Some(5e4), Some(2e4))
    );
    let smooth = c
        .jobs()
        .iter()
        .find(|j| j.scene.model == Model::Smooth && j.scene.phi == 0.7)
        .unwrap();
    assert_eq!(smooth.scene.numerics.kn, Some(1e4));
}

#[test]
fn derive_plans_seven_of_sixteen_per_phi_and_seed() {
    let c = parse(&GOOD.replace("name = \"t\"", "name = \"t\"\nsymmetry = \"derive\"")).unwrap();
    let run = c.jobs().iter().filter(|j| j.plan == Plan::Run).count();
    assert_eq!(run, 7 * 2 * 2);
}

#[test]
fn unknown_field_is_named() {
    let err = error_of(&GOOD.replace("strain = 2.0", "strain = 2.0\nstrian = 3"));
    assert_mentions(&err, &["t.toml", "strian"]);
    let err = error_of(&format!("{GOOD}\n[numerics]\ndleta = 1e-3\n"));
    assert_mentions(&err, &["dleta", "delta"]);
}

#[test]
fn bad_model_names_index_value_and_allowed() {
    let err = error_of(&GOOD.replace("\"gear\",", "\"gaer\","));
    assert_mentions(&err, &["grid.models[1]", "gaer", "allowed", "ratchet-cw"]);
}

#[test]
fn bad_phi_uses_the_scene_message() {
    let err = error_of(&GOOD.replace("phi = [0.4, 0.7]", "phi = [0.4, 0.95]"));
    assert_mentions(&err, &["grid.phi[1]", "0.95", "allowed range"]);
}

#[test]
fn bad_rate_and_seed_and_duplicates() {
    assert_mentions(
        &error_of(&GOOD.replace("rates = [1, -1]", "rates = [1, 2]")),
        &["grid.rates[1] = 2", "1 and -1"],
    );
    assert_mentions(
        &error_of(&GOOD.replace("seeds = [1, 2]", "seeds = [1, -2]")),
        &["grid.seeds[1] = -2", "allowed range"],
    );
    assert_mentions(
        &error_of(&GOOD.replace("seeds = [1, 2]", "seeds = [1, 1]")),
        &["grid.seeds", "distinct"],
    );
    assert_mentions(
        &error_of(&GOOD.replace("seeds = [1, 2]", "seeds = []")),
        &["grid.seeds = []", "non-empty"],
    );
}

#[test]
fn bad_scene_fields_use_the_scene_messages() {
    assert_mentions(
        &error_of(&GOOD.replace("particles = 60", "particles = 2")),
        &["particles = 2", "allowed range"],
    );
    for n in ["0", "-5"] {
        assert_mentions(
            &error_of(&GOOD.replace("particles = 60", &format!("particles = {n}"))),
            &[&format!("particles = {n}"), "allowed range is [4, 200000]"],
        );
    }
    let err = error_of(&format!("{GOOD}\n[numerics]\ndelta = -1.0\n"));
    assert_mentions(&err, &["numerics.delta = -1", "allowed range"]);
    let err = error_of(&GOOD.replace("average_from = 1.0", "average_from = 2.5"));
    assert_mentions(&err, &["average_from = 2.5", "strain = 2"]);
}

#[test]
fn bad_symmetry_checkpoint_and_name() {
    assert_mentions(
        &error_of(&format!("symmetry = \"mirror\"\n{GOOD}")),
        &["symmetry = \"mirror\"", "simulate", "derive"],
    );
    assert_mentions(
        &error_of(&format!("checkpoint_every = 0.0\n{GOOD}")),
        &["checkpoint_every = 0", "allowed range"],
    );
    assert_mentions(
        &error_of(&GOOD.replace("name = \"t\"", "name = \"a b\"")),
        &["name = \"a b\"", "allowed"],
    );
}

#[test]
fn bad_stiffness_tables() {
    let entry = |body: &str| format!("{GOOD}\n[[stiffness]]\n{body}\n");
    assert_mentions(
        &error_of(&entry("phi = 0.5\nkn = 1e4\nkt = 1e3")),
        &["stiffness[0].phi = 0.5", "grid.phi"],
    );
    assert_mentions(
        &error_of(&entry("phi = 0.4\nkn = 1e4")),
        &["stiffness[0].kt", "missing", "gear"],
    );
    assert_mentions(
        &error_of(&entry(
            "phi = 0.4\nmodels = [\"smooth\"]\nkn = 1e4\nkt = 1.0",
        )),
        &["stiffness[0].kt", "smooth"],
    );
    assert_mentions(
        &error_of(&entry("phi = 0.4\nkn = -1.0\nkt = 1.0")),
        &["stiffness[0].kn = -1", "allowed range"],
    );
    let twice = format!(
        "{GOOD}\n[[stiffness]]\nphi = 0.4\nkn = 1e4\nkt = 1e3\n[[stiffness]]\nphi = 0.4\nmodels = [\"gear\"]\nkn = 2e4\nkt = 1e3\n"
    );
    assert_mentions(&error_of(&twice), &["stiffness[1]", "gear", "stiffness[0]"]);
    let both =
        format!("{GOOD}\n[numerics]\nkn = 1e4\n[[stiffness]]\nphi = 0.4\nkn = 1e4\nkt = 1e3\n");
    assert_mentions(&error_of(&both), &["numerics.kn", "[[stiffness]]"]);
}

#[test]
fn derive_refuses_mirrors_with_different_parameters() {
    let text = format!(
        "symmetry = \"derive\"\n{GOOD}\n[[stiffness]]\nphi = 0.7\nmodels = [\"ratchet-ccw\"]\nkn = 5e4\nkt = 2e4\n"
    );
    assert_mentions(&error_of(&text), &["derive", "ratchet-ccw", "ratchet-cw"]);
}

#[test]
fn shipped_campaigns_parse() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../campaigns");
    let mut names = Vec::new();
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_some_and(|e| e == "toml") {
            let c = Campaign::load(&path).unwrap_or_else(|e| panic!("{e}"));
            assert!(!c.jobs().is_empty(), "{}", path.display());
            names.push(c.name);
        }
    }
    for name in ["smoke", "quick", "paper"] {
        assert!(
            names.iter().any(|n| n == name),
            "campaigns/{name}.toml is missing"
        );
    }
}

#[test]
fn a_stored_definition_reads_back_as_it_was_written() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../campaigns");
    for name in ["smoke", "rules", "coulomb", "finite_size"] {
        let c = Campaign::load(&dir.join(format!("{name}.toml"))).unwrap();
        let stored = c.definition_json().unwrap();
        let back: Campaign = serde_json::from_str(&stored).unwrap();
        assert_eq!(back.definition_json().unwrap(), stored, "{name}");
        assert!(back.jobs().is_empty(), "the jobs are not in the definition");
    }
}

#[test]
fn a_definition_stored_before_later_fields_takes_what_it_ran_with() {
    let c = parse(GOOD).unwrap();
    let mut v: serde_json::Value = serde_json::from_str(&c.definition_json().unwrap()).unwrap();
    let o = v.as_object_mut().unwrap();
    o.remove("integrator_given");
    o["numerics"].as_object_mut().unwrap().remove("events");
    assert!(!o.contains_key("friction") && !o.contains_key("mu"));
    let old: Campaign = serde_json::from_value(v).unwrap();
    assert_eq!(old.numerics.events, oddflow_runner::Events::LEGACY);
    assert_ne!(old.numerics.events, c.numerics.events);
    assert!(old.integrator_given);
    assert_eq!(old.friction, [Friction::DEFAULT]);
    assert!(old.mu.is_empty());
    assert_eq!((old.symmetry, old.phi.clone()), (c.symmetry, c.phi.clone()));
}

#[test]
fn automatic_length_needs_a_target_and_a_largest_strain_in_range() {
    let auto = GOOD.replace("strain = 2.0\naverage_from = 1.0", "strain = \"auto\"");
    let c = parse(&format!("target_se = 0.02\nmax_strain = 40.0\n{auto}")).unwrap();
    assert_eq!(
        (c.strain, c.target_se, c.average_from),
        (40.0, Some(0.02), None)
    );
    let scene = &c.jobs()[0].scene;
    assert_eq!(
        (scene.strain, scene.target_se, scene.average_from),
        (40.0, Some(0.02), None)
    );
    assert_mentions(
        &error_of(&auto),
        &["target_se", "required with strain = \"auto\""],
    );
    assert_mentions(
        &error_of(&format!("target_se = 0.02\n{auto}")),
        &["max_strain", "required with strain = \"auto\""],
    );
    for (t, shown) in [("0.0", "0"), ("1.0", "1"), ("-0.5", "-0.5")] {
        assert_mentions(
            &error_of(&format!("target_se = {t}\nmax_strain = 40.0\n{auto}")),
            &[&format!("target_se = {shown}"), "allowed range is (0, 1)"],
        );
    }
    assert_mentions(
        &error_of(&format!("target_se = 0.02\nmax_strain = 4.0\n{auto}")),
        &["max_strain = 4", "allowed range is [5, 100000]"],
    );
    assert_mentions(
        &error_of(&GOOD.replace("strain = 2.0", "strain = \"long\"")),
        &["strain = \"long\"", "\"auto\""],
    );
    assert_mentions(
        &error_of(&format!("target_se = 0.02\n{GOOD}")),
        &["target_se, max_strain: only with strain = \"auto\""],
    );
    // without average_from the window is detected per run; the fixed-strain jobs of a
    // file that gives one keep their scenes (and ids) as before
    let detected = parse(&GOOD.replace("average_from = 1.0\n", "")).unwrap();
    assert_eq!(detected.jobs()[0].scene.average_from, None);
    assert_ne!(detected.jobs()[0].id, parse(GOOD).unwrap().jobs()[0].id);
}

#[test]
fn a_campaign_starts_from_the_numerics_revision_it_names_and_keeps_its_hashes() {
    let at = |revision: &str| {
        let text = format!("{GOOD}[numerics]\n{revision}");
        parse(&text).unwrap()
    };
    let two = at("revision = 2\n");
    let by_hand =
        at("events = \"consistent\"\nrelaxation = \"linear\"\nstep_control = \"fastest\"\n");
    assert_eq!(two.numerics, by_hand.numerics);
    assert_eq!(two.numerics.revision(), Some(2));
    // naming today's revision changes no job id
    let five = at("revision = 5\n");
    let plain = parse(GOOD).unwrap();
    let ids = |c: &Campaign| c.jobs().iter().map(|j| j.id.clone()).collect::<Vec<_>>();
    assert_eq!(ids(&five), ids(&plain));
    assert_mentions(
        &error_of(&format!("{GOOD}[numerics]\nrevision = 7\n")),
        &["numerics.revision = 7", "1 to 5"],
    );
}

#[test]
fn a_campaign_setting_that_acts_on_none_of_its_models_is_refused() {
    let smooth = GOOD.replace(
        r#"models = ["smooth", "gear", "ratchet-cw", "ratchet-ccw"]"#,
        r#"models = ["smooth", "gear"]"#,
    );
    assert_mentions(
        &error_of(&format!("{smooth}[numerics]\nevents = \"lagged\"\n")),
        &["numerics.events", "only for the ratchets"],
    );
    let euler = GOOD.replace(
        r#"models = ["smooth", "gear", "ratchet-cw", "ratchet-ccw"]"#,
        r#"models = ["smooth"]"#,
    );
    assert_mentions(
        &error_of(&format!("{euler}[numerics]\nrelaxation = \"linear\"\n")),
        &["numerics.relaxation", "integrator = euler"],
    );
    assert_mentions(
        &error_of(&format!(
            "{GOOD}[numerics]\nstep_control = \"fastest\"\ntolerance = 1e-3\n"
        )),
        &["numerics.tolerance", "step_control = fastest"],
    );
    // where one model switches, events act
    parse(&format!("{GOOD}[numerics]\nevents = \"lagged\"\n")).expect("ratchets switch");
}

/// A file with a mistake in each of several fields gets them all in one error, each
/// naming its field; one mistake alone is reported as it always was.
#[test]
fn every_mistake_of_a_file_is_reported_at_once() {
    let text = "name = \"bad name\"\nparticles = 3\nstrain = -2.0\ncheckpoint_every = -1.0\nsymmetry = \"both\"\n\
                [grid]\nmodels = [\"smooth\", \"spiky\"]\nflows = [\"shear\"]\nphi = [1.5]\nrates = [2]\nseeds = [1]\n";
    let e = parse(text).unwrap_err();
    assert!(e.contains("8 mistakes:"), "{e}");
    for field in [
        "name = ",
        "particles = 3",
        "strain = -2",
        "checkpoint_every = -1",
        "symmetry",
        "spiky",
        "phi",
        "rates",
    ] {
        assert!(e.contains(field), "{field} not named in: {e}");
    }
    assert_eq!(e.matches("\n  - ").count(), 8, "{e}");
    let one = parse(
        "name = \"ok\"\nparticles = 60\nstrain = 1.0\n[grid]\nmodels = [\"smooth\"]\nflows = [\"shear\"]\nphi = [1.5]\nrates = [1]\nseeds = [1]\n",
    )
    .unwrap_err();
    assert!(!one.contains("mistakes"), "{one}");
    assert!(one.contains("phi"), "{one}");
}
