//! The length of a run: a fixed strain, or `auto` with a target error and a largest strain
//! (docs/physics.md §5.2), from the command line and from a scene file.

use oddflow_runner::Scene;

use clap::Args;

/// The length flags (flattened into `oddflow run`'s).
#[derive(Args, Debug)]
pub(crate) struct LengthArgs {
    /// Total strain, or `auto`: run until steady with the error of η at most --target-se,
    /// or to --max-strain.
    #[arg(long, allow_hyphen_values = true)]
    pub(crate) strain: Option<String>,
    /// With --strain auto: the relative standard error of η to reach (0 < target < 1).
    #[arg(long, allow_hyphen_values = true)]
    pub(crate) target_se: Option<f64>,
    /// With --strain auto: the largest strain of the run (at least 5).
    #[arg(long, allow_hyphen_values = true)]
    pub(crate) max_strain: Option<f64>,
}

/// `--strain` (a number or `auto`), `--target-se` and `--max-strain` on the scene. A fixed
/// strain clears a target the scene file had; `auto` needs a target (from the flag or the
/// file) and a largest strain.
pub(crate) fn length(args: &LengthArgs, scene: &mut Scene, required: bool) -> anyhow::Result<()> {
    match args.strain.as_deref() {
        Some("auto") => {
            let target = args.target_se.or(scene.target_se).ok_or_else(|| {
                anyhow::anyhow!("--strain auto needs --target-se (the relative standard error of eta to reach, 0 < target-se < 1)")
            })?;
            scene.target_se = Some(target);
            scene.strain = match args.max_strain {
                Some(m) => m,
                None if scene.strain > 0.0 && !required => scene.strain,
                None => anyhow::bail!(
                    "--strain auto needs --max-strain (the largest strain of the run, at least {})",
                    oddflow_runner::series::AUTO_FIRST_CHECK
                ),
            };
        }
        Some(text) => {
            scene.strain = text.trim().parse::<f64>().map_err(|_| {
                anyhow::anyhow!("--strain: `{text}` is neither a number nor `auto`")
            })?;
            anyhow::ensure!(
                args.target_se.is_none() && args.max_strain.is_none(),
                "--target-se and --max-strain go with --strain auto"
            );
            scene.target_se = None;
        }
        None if required => anyhow::bail!("--strain is required (or give --scene FILE)"),
        None => {
            if let Some(t) = args.target_se {
                scene.target_se = Some(t);
            }
            if let Some(m) = args.max_strain {
                anyhow::ensure!(
                    scene.target_se.is_some(),
                    "--max-strain goes with --strain auto (or a scene file's target_se)"
                );
                scene.strain = m;
            }
        }
    }
    Ok(())
}

/// A scene file's `strain = "auto"` with `max_strain`: the scene's strain becomes the
/// largest strain (its `target_se` says the length is automatic).
pub(crate) fn auto_strain_in_file(value: &mut serde_json::Value) -> anyhow::Result<()> {
    let Some(obj) = value.as_object_mut() else {
        return Ok(());
    };
    let max = obj.remove("max_strain");
    match obj.get("strain") {
        Some(serde_json::Value::String(w)) if w == "auto" => {
            anyhow::ensure!(
                obj.get("target_se").is_some_and(|t| !t.is_null()),
                "strain = \"auto\" needs target_se (the relative standard error of eta to reach, 0 < target_se < 1)"
            );
            let max = max.ok_or_else(|| {
                anyhow::anyhow!(
                    "strain = \"auto\" needs max_strain (the largest strain of the run, at least {})",
                    oddflow_runner::series::AUTO_FIRST_CHECK
                )
            })?;
            obj.insert("strain".into(), max);
        }
        Some(serde_json::Value::String(w)) => {
            anyhow::bail!("strain: `{w}` is neither a number nor \"auto\"")
        }
        _ => anyhow::ensure!(max.is_none(), "max_strain goes with strain = \"auto\""),
    }
    Ok(())
}
