//! `--snapshots`: the strains at which a run writes snapshots, as a comma-separated list
//! whose items are strains or ranges `from:to:step` (from, from + step, … up to `to`).

/// Most snapshots one run may ask for.
pub(crate) const SNAPSHOTS_MAX: usize = 100_000;

/// The strains of a `--snapshots` value, ascending and each once; a negative or
/// non-finite strain, a range with step ≤ 0 or from > to, and more than [`SNAPSHOTS_MAX`]
/// strains are refused naming the flag.
pub(crate) fn parse(text: &str) -> anyhow::Result<Vec<f64>> {
    let mut strains = Vec::new();
    for item in text.split(',') {
        let item = item.trim();
        let parts: Vec<&str> = item.split(':').collect();
        match parts.as_slice() {
            [one] => strains.push(strain(one, item)?),
            [from, to, step] => range(
                strain(from, item)?,
                strain(to, item)?,
                step,
                item,
                &mut strains,
            )?,
            _ => {
                anyhow::bail!("--snapshots: `{item}` is neither a strain nor a range from:to:step")
            }
        }
        anyhow::ensure!(
            strains.len() <= SNAPSHOTS_MAX,
            "--snapshots = {text}: more than {SNAPSHOTS_MAX} snapshots; allowed: at most {SNAPSHOTS_MAX}"
        );
    }
    strains.sort_by(f64::total_cmp);
    strains.dedup();
    Ok(strains)
}

/// A strain of the list: a finite number ≥ 0.
fn strain(text: &str, item: &str) -> anyhow::Result<f64> {
    let v: f64 = text.trim().parse().map_err(|_| {
        anyhow::anyhow!("--snapshots: `{}` in `{item}` is not a number", text.trim())
    })?;
    anyhow::ensure!(
        v.is_finite() && v >= 0.0,
        "--snapshots: strain {v} in `{item}`: allowed range is [0, inf)"
    );
    Ok(v)
}

/// The strains from, from + step, … ≤ to (each from + k·step, so that no rounding piles up;
/// `to` itself is in when it lies within 1e-9 steps of the last).
fn range(from: f64, to: f64, step: &str, item: &str, out: &mut Vec<f64>) -> anyhow::Result<()> {
    let step: f64 = step.trim().parse().map_err(|_| {
        anyhow::anyhow!(
            "--snapshots: step `{}` in `{item}` is not a number",
            step.trim()
        )
    })?;
    anyhow::ensure!(
        step.is_finite() && step > 0.0,
        "--snapshots: step {step} in `{item}`: allowed range is (0, inf)"
    );
    anyhow::ensure!(
        from <= to,
        "--snapshots: range `{item}` runs from {from} down to {to}; allowed: from <= to"
    );
    let count = ((to - from) / step + 1e-9).floor();
    anyhow::ensure!(
        count < SNAPSHOTS_MAX as f64,
        "--snapshots: range `{item}` gives {} snapshots; allowed: at most {SNAPSHOTS_MAX}",
        count + 1.0
    );
    out.extend((0..=count as usize).map(|k| from + k as f64 * step));
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_range_steps_from_its_start_and_ends_at_its_end() {
        let s = parse("0:0.5:0.1").unwrap();
        assert_eq!(s.len(), 6);
        for (k, v) in s.iter().enumerate() {
            assert_eq!(*v, k as f64 * 0.1);
        }
        // 2 is 3.33 steps away: the last strain is 1 + 3 · 0.3
        let s = parse("1:2:0.3").unwrap();
        assert_eq!(s, (0..4).map(|k| 1.0 + k as f64 * 0.3).collect::<Vec<_>>());
    }

    #[test]
    fn lists_and_ranges_mix_sorted_and_once_each() {
        assert_eq!(parse("5, 0:2:1,1").unwrap(), vec![0.0, 1.0, 2.0, 5.0]);
        assert_eq!(parse("3").unwrap(), vec![3.0]);
    }

    #[test]
    fn bad_ranges_and_strains_are_refused_naming_the_flag() {
        for (text, says) in [
            ("0:1:0", "step 0 in `0:1:0`: allowed range is (0, inf)"),
            (
                "0:1:-0.5",
                "step -0.5 in `0:1:-0.5`: allowed range is (0, inf)",
            ),
            ("2:1:0.5", "runs from 2 down to 1; allowed: from <= to"),
            ("-1", "strain -1 in `-1`: allowed range is [0, inf)"),
            ("-1:2:1", "strain -1 in `-1:2:1`"),
            ("0:1e9:1e-3", "allowed: at most 100000"),
            ("0:1", "neither a strain nor a range from:to:step"),
            ("x", "`x` in `x` is not a number"),
            ("inf", "allowed range is [0, inf)"),
        ] {
            let e = parse(text).unwrap_err().to_string();
            assert!(e.starts_with("--snapshots"), "{text}: {e}");
            assert!(e.contains(says), "{text}: {e}");
        }
    }
}
