//! `oddflow campaign FILE --estimate`: the predicted CPU and wall time of a campaign
//! (see `oddflow_orchestrator::estimate`), and the `--time` default of `oddflow slurm`.

use std::path::Path;

use oddflow_orchestrator::estimate::{Estimate, StoredRuns, estimate, stored_samples};
use oddflow_orchestrator::{Campaign, DbStore, is_postgres_url};

use crate::setup::{open_to_read, runtime};

/// The runs of `db` for the cost model: a SQLite file is read without writing to it (one
/// of an older schema through an upgraded snapshot, the file itself untouched); a file that
/// does not exist has none.
async fn stored_runs(db: &str, busy_timeout: f64) -> anyhow::Result<StoredRuns> {
    if !is_postgres_url(db) && !Path::new(db).exists() {
        return Ok(StoredRuns {
            location: format!("{db} (no such file)"),
            samples: Vec::new(),
        });
    }
    let store = open_to_read(db, busy_timeout).await?;
    let runs = stored_samples(&store).await;
    store.close().await;
    let runs = runs?;
    Ok(runs)
}

/// `oddflow campaign FILE --estimate [--json]`: the estimate as text, and with `json`
/// one JSON object as the last line of stdout.
pub(crate) fn main_estimate(
    campaign: &Campaign,
    db: &str,
    busy_timeout: f64,
    workers: usize,
    json: bool,
) -> anyhow::Result<()> {
    let runs = runtime()?.block_on(stored_runs(db, busy_timeout))?;
    let e = estimate(campaign, Some(&runs), workers).map_err(anyhow::Error::msg)?;
    print!("{}", e.text());
    if json {
        println!("{}", e.json());
    }
    Ok(())
}

/// The `--time` of `oddflow slurm` when none is given: the estimated wall time on
/// `workers` workers at the upper end of its uncertainty, plus 10 %, rounded up to a
/// quarter hour (at least one). Workers checkpoint at the limit, so a short guess loses
/// nothing but a resubmission.
pub(crate) fn slurm_time(e: &Estimate) -> String {
    let quarter = 900.0;
    let seconds = (e.wall_seconds * e.factor * 1.1 / quarter).ceil().max(1.0) * quarter;
    let total = seconds as u64;
    let (days, rest) = (total / 86_400, total % 86_400);
    let hms = format!(
        "{:02}:{:02}:{:02}",
        rest / 3600,
        rest % 3600 / 60,
        rest % 60
    );
    if days > 0 {
        format!("{days}-{hms}")
    } else {
        hms
    }
}

/// The `--time` of `oddflow slurm`: `given`, else [`slurm_time`] of the estimate from the
/// campaign's database, which is printed.
pub(crate) async fn slurm_time_limit(
    given: Option<&str>,
    campaign: &Campaign,
    store: &DbStore,
    workers: usize,
) -> anyhow::Result<String> {
    if let Some(t) = given {
        return Ok(t.to_owned());
    }
    let runs = stored_samples(store).await?;
    let e = estimate(campaign, Some(&runs), workers)
        .map_err(|m| anyhow::anyhow!("{m}; give --time HH:MM:SS instead"))?;
    let t = slurm_time(&e);
    print!("{}", e.text());
    println!("--time not given: {t} from the estimate above");
    Ok(t)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn slurm_time_rounds_up_to_quarter_hours_and_writes_days() {
        let mut e = estimate(
            &Campaign::from_toml(
                "name = \"t\"\nparticles = 60\nstrain = 1.0\naverage_from = 0.5\n[grid]\nmodels = [\"smooth\"]\nflows = [\"shear\"]\nphi = [0.5]\nrates = [1]\nseeds = [1]\n",
                Path::new("t.toml"),
            )
            .unwrap(),
            None,
            1,
        )
        .unwrap();
        (e.wall_seconds, e.factor) = (100.0, 2.0);
        assert_eq!(slurm_time(&e), "00:15:00");
        (e.wall_seconds, e.factor) = (3600.0, 1.0);
        assert_eq!(slurm_time(&e), "01:15:00");
        (e.wall_seconds, e.factor) = (86_400.0, 1.5);
        assert_eq!(slurm_time(&e), "1-15:45:00");
    }
}
