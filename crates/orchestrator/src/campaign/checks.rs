//! The checks of a campaign file's fields: each names its field, its value and what is
//! allowed, and every field is checked before any error is returned, so a file with
//! several mistakes gets them all at once, one per line (a check that needs another
//! field, such as the stiffness table's φ, runs only once that field passed).

use oddflow_runner::{Flow, Model, Numerics, Scene};

use super::friction::{Friction, check_friction, check_mu};
use super::lists::{distinct, non_empty, parse_list};
use super::stiffness::{self, Stiffness};
use super::sweep::{self, Sweep};
use super::{CampaignFile, DEFAULT_CHECKPOINT_EVERY, Symmetry, length};

/// The checked fields of a campaign file.
pub(super) struct Fields {
    pub(super) name: String,
    pub(super) phi: Vec<f64>,
    pub(super) models: Vec<Model>,
    pub(super) flows: Vec<Flow>,
    pub(super) rates: Vec<i32>,
    pub(super) seeds: Vec<u64>,
    pub(super) strain: f64,
    pub(super) target_se: Option<f64>,
    pub(super) symmetry: Symmetry,
    pub(super) checkpoint_every: f64,
    pub(super) friction: Vec<Friction>,
    pub(super) sweep: Sweep,
    pub(super) stiffness: Vec<Stiffness>,
}

/// Every field of `raw` checked (with `numerics`, the file's or the default), or all the
/// mistakes found.
pub(super) fn fields(raw: &CampaignFile, numerics: &Numerics) -> Result<Fields, String> {
    let mut e = Mistakes::default();
    let phi = e.keep(check_phi(&raw.grid.phi));
    let models = e.keep(check_models(&raw.grid.models));
    let name = e.keep(check_name(&raw.name));
    let flows = e.keep(check_flows(&raw.grid.flows));
    let rates = e.keep(check_rates(&raw.grid.rates));
    let seeds = e.keep(check_seeds(&raw.grid.seeds));
    let length = e.keep(length::check_length(
        &raw.strain,
        raw.target_se,
        raw.max_strain,
    ));
    let symmetry = e.keep(check_symmetry(raw.symmetry.as_deref()));
    let checkpoint_every = e.keep(check_checkpoint_every(raw.checkpoint_every));
    let friction = e.keep(check_friction(&raw.friction));
    e.keep(check_particles(raw.particles));
    let dependent = models
        .as_ref()
        .and_then(|m| dependent(raw, phi.as_deref(), m, numerics, &mut e));
    match (phi, models, name, flows, rates, seeds, length) {
        (
            Some(phi),
            Some(models),
            Some(name),
            Some(flows),
            Some(rates),
            Some(seeds),
            Some(length),
        ) if e.0.is_empty() => {
            let (Some(symmetry), Some(checkpoint_every), Some(friction), Some((sweep, stiffness))) =
                (symmetry, checkpoint_every, friction, dependent)
            else {
                return Err(e.text());
            };
            Ok(Fields {
                name,
                phi,
                models,
                flows,
                rates,
                seeds,
                strain: length.0,
                target_se: length.1,
                symmetry,
                checkpoint_every,
                friction,
                sweep,
                stiffness,
            })
        }
        _ => Err(e.text()),
    }
}

/// The checks that need the models (and the stiffness table also φ): the sweep axes, the
/// stiffness table and the μ of `coulomb`.
fn dependent(
    raw: &CampaignFile,
    phi: Option<&[f64]>,
    models: &[Model],
    numerics: &Numerics,
    e: &mut Mistakes,
) -> Option<(Sweep, Vec<Stiffness>)> {
    let sweep = e.keep(Sweep::check(
        &raw.grid,
        &sweep::Context {
            models,
            numerics,
            stiffness: &raw.stiffness,
            friction: &raw.friction,
        },
    ));
    let stiffness =
        phi.and_then(|phi| e.keep(stiffness::check(&raw.stiffness, phi, models, numerics)));
    e.keep(check_mu(models, &raw.grid.mu));
    Some((sweep?, stiffness?))
}

/// The mistakes found in a campaign file so far, each naming its field.
#[derive(Default)]
struct Mistakes(Vec<String>);

impl Mistakes {
    /// The value of a check that passed; a failed one's message is kept.
    fn keep<T>(&mut self, r: Result<T, String>) -> Option<T> {
        r.map_err(|e| self.0.push(e)).ok()
    }

    /// One mistake as it is; several, counted and one per line.
    fn text(&self) -> String {
        match self.0.as_slice() {
            [one] => one.clone(),
            all => format!("{} mistakes:\n  - {}", all.len(), all.join("\n  - ")),
        }
    }
}

/// N in [`oddflow_runner::PARTICLES_MIN`], 200 000.
fn check_particles(n: usize) -> Result<(), String> {
    let min = oddflow_runner::PARTICLES_MIN;
    if (min..=200_000).contains(&n) {
        Ok(())
    } else {
        Err(format!("particles = {n}: allowed range is [{min}, 200000]"))
    }
}

fn check_name(name: &str) -> Result<String, String> {
    let ok = !name.is_empty()
        && name.len() <= 64
        && name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || matches!(c, '_' | '-' | '.'));
    if ok {
        Ok(name.to_owned())
    } else {
        Err(format!(
            "name = {name:?}: allowed: 1 to 64 characters from A-Z a-z 0-9 _ - ."
        ))
    }
}

fn check_models(values: &[String]) -> Result<Vec<Model>, String> {
    parse_list(
        "grid.models",
        values,
        "smooth, gear, ratchet-cw, ratchet-ccw, coulomb",
    )
}

fn check_flows(values: &[String]) -> Result<Vec<Flow>, String> {
    parse_list("grid.flows", values, "shear, extension")
}

fn check_phi(values: &[f64]) -> Result<Vec<f64>, String> {
    non_empty("grid.phi", values, "areal fractions in (0, 0.8]")?;
    for (i, &phi) in values.iter().enumerate() {
        let mut probe = Scene::new(Model::Smooth, Flow::Shear, phi, 1, 0, 100, 10.0);
        probe.average_from = Some(0.0);
        probe
            .validate()
            .map_err(|e| format!("grid.phi[{i}]: {e}"))?;
    }
    distinct("grid.phi", values)?;
    Ok(values.to_vec())
}

fn check_rates(values: &[i64]) -> Result<Vec<i32>, String> {
    non_empty("grid.rates", values, "rate signs, 1 and -1")?;
    let rates = values
        .iter()
        .enumerate()
        .map(|(i, &r)| match r {
            1 | -1 => Ok(r as i32),
            _ => Err(format!(
                "grid.rates[{i}] = {r}: allowed values are 1 and -1"
            )),
        })
        .collect::<Result<Vec<i32>, String>>()?;
    distinct("grid.rates", &rates)?;
    Ok(rates)
}

fn check_seeds(values: &[i64]) -> Result<Vec<u64>, String> {
    non_empty("grid.seeds", values, "seeds, integers >= 0")?;
    let seeds = values
        .iter()
        .enumerate()
        .map(|(i, &s)| {
            u64::try_from(s)
                .map_err(|_| format!("grid.seeds[{i}] = {s}: allowed range is [0, {}]", i64::MAX))
        })
        .collect::<Result<Vec<u64>, String>>()?;
    distinct("grid.seeds", &seeds)?;
    Ok(seeds)
}

fn check_symmetry(value: Option<&str>) -> Result<Symmetry, String> {
    match value {
        None | Some("simulate") => Ok(Symmetry::Simulate),
        Some("derive") => Ok(Symmetry::Derive),
        Some(other) => Err(format!(
            "symmetry = {other:?}: allowed: \"simulate\", \"derive\""
        )),
    }
}

fn check_checkpoint_every(value: Option<f64>) -> Result<f64, String> {
    let v = value.unwrap_or(DEFAULT_CHECKPOINT_EVERY);
    if v.is_finite() && v > 0.0 && v <= 1e5 {
        Ok(v)
    } else {
        Err(format!(
            "checkpoint_every = {v}: allowed range is (0, 100000] (strain)"
        ))
    }
}
