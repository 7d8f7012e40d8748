//! A campaign's run length: a fixed strain, or `"auto"` with a target and a largest strain.

use oddflow_runner::{Flow, Model, Scene};

use super::StrainFile;

/// `strain`, `target_se` and `max_strain`: a fixed strain alone, or `"auto"` with both;
/// the ranges themselves are the scene's (checked with every job).
pub(super) fn check_length(
    strain: &StrainFile,
    target_se: Option<f64>,
    max_strain: Option<f64>,
) -> Result<(f64, Option<f64>), String> {
    match strain {
        StrainFile::Fixed(v) => {
            if target_se.is_some() || max_strain.is_some() {
                return Err(format!(
                    "target_se, max_strain: only with strain = \"auto\" (strain = {v})"
                ));
            }
            if !(*v > 0.0 && *v <= 100_000.0) {
                return Err(format!(
                    "strain = {v}: allowed: a number in (0, 100000] or \"auto\""
                ));
            }
            Ok((*v, None))
        }
        StrainFile::Word(w) if w == "auto" => {
            let target = target_se.ok_or(
                "target_se: required with strain = \"auto\", the relative standard error of eta in (0, 1) at which a run stops",
            )?;
            let max = max_strain.ok_or(
                "max_strain: required with strain = \"auto\", the longest run (at least 5)",
            )?;
            let mut probe = Scene::new(Model::Smooth, Flow::Shear, 0.5, 1, 0, 100, max);
            probe.target_se = Some(target);
            probe.validate()?;
            Ok((max, Some(target)))
        }
        StrainFile::Word(w) => Err(format!(
            "strain = {w:?}: allowed: a number in (0, 100000] or \"auto\""
        )),
    }
}
