//! A campaign's numerics as a store kept them (fields added since read as what they ran
//! with) and as its file names them: a setting given explicitly that acts on
//! none of the campaign's models is refused ([`oddflow_runner::Numerics::check_given`]).

use oddflow_runner::{Given, Integrator, Model, Numerics};
use serde::{Deserialize, Deserializer};

/// The models of a campaign with the integrator each runs with.
fn integrators(models: &[Model], numerics: &Numerics, given: bool) -> Vec<(Model, Integrator)> {
    models
        .iter()
        .map(|&m| {
            let own = Integrator::default_for(m);
            (m, if given { numerics.integrator } else { own })
        })
        .collect()
}

/// Refuses, naming it, a setting of the file's `[numerics]` (in `table`) that acts on
/// none of the models of `campaign`.
pub(super) fn check_given(table: &toml::Table, campaign: &super::Campaign) -> Result<(), String> {
    let given = Given::named(|k| table.get("numerics").and_then(|n| n.get(k)).is_some());
    let models = integrators(
        &campaign.models,
        &campaign.numerics,
        campaign.integrator_given,
    );
    campaign.numerics.check_given(given, &models)
}

/// The numerics of a stored definition: a field added since it was stored takes the
/// value it ran with ([`Numerics::fill_legacy`]; no `events` is the lagged decision), while
/// a campaign file that leaves one out takes today's default, through [`CampaignFile`].
pub(crate) fn stored_numerics<'de, D: Deserializer<'de>>(d: D) -> Result<Numerics, D::Error> {
    let mut v = serde_json::Value::deserialize(d)?;
    if let Some(n) = v.as_object_mut() {
        Numerics::fill_legacy(n);
    }
    serde_json::from_value(v).map_err(serde::de::Error::custom)
}

/// `integrator_given` of a definition stored before the field existed: every model then
/// ran with the integrator of `numerics`.
pub(super) fn given_before_the_field() -> bool {
    true
}
