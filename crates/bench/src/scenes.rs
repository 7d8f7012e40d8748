//! Scenes of the bench: one helper that builds a scene with the bench's averaging window,
//! and the scene keys (model-flow-φ) by which `--scenes` selects them.

use oddflow_runner::{Flow, Model, Scene};

/// A scene of the front or the seeds section: model, flow and φ.
pub(crate) type SceneId = (Model, Flow, f64);

/// A scene at rate +1, seed 1, averaged from strain 2 (or from its end, if shorter).
pub(crate) fn scene(model: Model, flow: Flow, phi: f64, n: usize, strain: f64) -> Scene {
    let mut s = Scene::new(model, flow, phi, 1, 1, n, strain);
    s.average_from = Some(strain.min(2.0));
    s
}

/// The key of a scene on the command line and in the tables (`smooth-shear-0.7`).
pub(crate) fn scene_key((model, flow, phi): SceneId) -> String {
    format!("{model}-{flow}-{phi}")
}

/// Every model in shear and in extension at φ.
pub(crate) fn both_flows(models: &[Model], phi: f64) -> Vec<SceneId> {
    models
        .iter()
        .flat_map(|&m| [(m, Flow::Shear, phi), (m, Flow::Extension, phi)])
        .collect()
}

/// The scenes of `known` named in `--scenes`, in `known`'s order; an unknown name is an
/// error that lists the allowed ones.
pub(crate) fn select_scenes(
    known: Vec<SceneId>,
    requested: &[String],
) -> anyhow::Result<Vec<SceneId>> {
    let keys: Vec<String> = known.iter().map(|&s| scene_key(s)).collect();
    if let Some(bad) = requested.iter().find(|s| !keys.contains(s)) {
        anyhow::bail!(
            "scenes: unknown value {bad:?}; allowed: {}",
            keys.join(", ")
        );
    }
    Ok(known
        .into_iter()
        .filter(|&s| requested.contains(&scene_key(s)))
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scenes_are_selected_by_key_in_the_known_order() {
        let known = both_flows(&[Model::Smooth, Model::Gear], 0.7);
        let picked = select_scenes(
            known.clone(),
            &["gear-extension-0.7".into(), "smooth-shear-0.7".into()],
        )
        .expect("known keys");
        assert_eq!(picked, vec![known[0], known[3]]);
        let err = select_scenes(known, &["gear-shear-0.8".into()])
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("gear-shear-0.8") && err.contains("smooth-shear-0.7"),
            "{err}"
        );
    }
}
