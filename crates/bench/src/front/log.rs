//! The log of the front's runs, `front_runs.csv`: one line appended as soon as a run
//! ends (so that an interrupted front keeps what it measured), read back by the tables
//! and by `--front-runs`.

use crate::stats::transient_error;
use crate::timed::Timed;
use anyhow::Context;
use oddflow_runner::Integrator;
use std::path::Path;

/// The header of `front_runs.csv`.
pub(crate) const FRONT_RUNS_HEADER: &str = "scene,role,integrator,d_max,cpu_seconds_per_strain,steps_per_strain,error_a,eta,eta_se,loe,loe_se,failure";

/// One logged run of the front (a line of `front_runs.csv`).
#[derive(Clone, Debug)]
pub(crate) struct Record {
    pub(crate) scene: String,
    pub(crate) reference: bool,
    pub(crate) integrator: String,
    pub(crate) d_max: f64,
    /// (cost, steps per strain, error (a), η, se, λ/η, se), or the failure.
    pub(crate) values: Result<[f64; 7], String>,
}

/// What one logged run is: its scene key, role (`reference` or `setting`), integrator
/// and step size.
pub(crate) struct RunId<'a> {
    pub(crate) key: &'a str,
    pub(crate) role: &'a str,
    pub(crate) integrator: Integrator,
    pub(crate) d_max: f64,
}

/// Appends one run to the log at `path` (writing the header first if it is new); its
/// error (a) is against `reference` (0 for the reference itself).
pub(crate) fn log_front_run(
    path: &Path,
    id: &RunId,
    outcome: &Result<Timed, String>,
    reference: Option<&Timed>,
) -> anyhow::Result<()> {
    let new = !path.exists();
    let file = std::fs::OpenOptions::new()
        .create(true)
        .append(true)
        .open(path)?;
    let mut w = csv::Writer::from_writer(file);
    if new {
        w.write_record(FRONT_RUNS_HEADER.split(','))?;
    }
    let RunId {
        key,
        role,
        integrator,
        d_max,
    } = id;
    let mut row = vec![
        key.to_string(),
        role.to_string(),
        integrator.name().to_string(),
        d_max.to_string(),
    ];
    match outcome {
        Ok(t) => {
            let ea = reference.map_or(0.0, |r| transient_error(&t.series, &r.series));
            row.extend([
                format!("{:.5}", t.seconds_per_strain()),
                format!("{:.1}", t.steps_per_strain()),
                format!("{ea:.4e}"),
                format!("{:.5}", t.result.eta),
                format!("{:.5}", t.result.eta_se),
                format!("{:.6}", t.result.lambda_over_eta),
                format!("{:.6}", t.result.lambda_over_eta_se),
                String::new(),
            ]);
        }
        Err(e) => {
            row.extend(std::iter::repeat_n(String::new(), 7));
            row.push(e.replace('\n', " "));
        }
    }
    w.write_record(&row)?;
    w.flush()?;
    Ok(())
}

/// Reads a log written by [`log_front_run`]; a malformed line is an error naming the
/// file and the line.
pub(crate) fn read_records(path: &Path) -> anyhow::Result<Vec<Record>> {
    let text = std::fs::read_to_string(path)
        .with_context(|| format!("front-runs: cannot read {}", path.display()))?;
    let mut out = Vec::new();
    let mut reader = csv::ReaderBuilder::new()
        .flexible(true)
        .from_reader(text.as_bytes());
    for record in reader.records() {
        let f = record.with_context(|| format!("front-runs: {}", path.display()))?;
        let line_no = f.position().map_or(0, |p| p.line() as usize - 1);
        anyhow::ensure!(
            f.len() == 12,
            "front-runs: {} line {}: {} fields, expected 12 ({FRONT_RUNS_HEADER})",
            path.display(),
            line_no + 1,
            f.len()
        );
        let num = |s: &str| -> anyhow::Result<f64> {
            s.parse().with_context(|| {
                format!("front-runs: {} line {}: {s:?}", path.display(), line_no + 1)
            })
        };
        let values = if f[11].is_empty() {
            let mut v = [0.0; 7];
            for (k, x) in v.iter_mut().enumerate() {
                *x = num(&f[4 + k])?;
            }
            Ok(v)
        } else {
            Err(f[11].to_string())
        };
        out.push(Record {
            scene: f[0].to_string(),
            reference: &f[1] == "reference",
            integrator: f[2].to_string(),
            d_max: num(&f[3])?,
            values,
        });
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn logged_runs_read_back_with_failures_kept() {
        let dir = std::env::temp_dir().join(format!("oddflow-front-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("dir");
        let path = dir.join("front_runs.csv");
        let failed = RunId {
            key: "smooth-shear-0.7",
            role: "setting",
            integrator: Integrator::Euler,
            d_max: 0.016,
        };
        std::fs::write(
            &path,
            format!(
                "{FRONT_RUNS_HEADER}\nsmooth-shear-0.7,reference,midpoint,0.0005,12.9,7639.8,0.0e0,26.7,0.5,-0.09,0.02,\n"
            ),
        )
        .expect("write");
        let outcome = Err("numerical failure at strain 1.0: overlap, too large\nhere".into());
        log_front_run(&path, &failed, &outcome, None).expect("append");
        let r = read_records(&path).expect("read");
        assert_eq!(r.len(), 2);
        assert!(r[0].reference && r[0].values.as_ref().is_ok_and(|v| v[3] == 26.7));
        assert!(!r[1].reference && r[1].integrator == "euler" && r[1].d_max == 0.016);
        assert!(
            r[1].values
                .as_ref()
                .is_err_and(|e| e.contains("overlap, too large here"))
        );
        std::fs::write(&path, format!("{FRONT_RUNS_HEADER}\na,b,c\n")).expect("write");
        let err = read_records(&path).unwrap_err().to_string();
        assert!(
            err.contains("line 2") && err.contains("expected 12"),
            "{err}"
        );
        let _ = std::fs::remove_dir_all(&dir);
    }
}
