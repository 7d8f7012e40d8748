//! Section `skips`: the saving of each piece of work a scene skips, as the ratio of the
//! time per strain without the saving to that with it, both measured in this run.

use crate::table_csv::push_row;
use crate::{BenchArgs, Section, scenes::scene, timed::timed};
use oddflow_runner::{BenchFlags, Flow, Model, Scene};
use std::fmt::Write as _;

/// One comparison: name, scene and flags with the saving, and without.
type Case = (&'static str, Scene, BenchFlags, Scene, BenchFlags);

fn cases(n: usize, strain: f64) -> Vec<Case> {
    let base = scene(Model::Smooth, Flow::Shear, 0.7, n, strain);
    let every_step = {
        let mut s = base.clone();
        s.numerics.sample_every = 1e-9;
        s
    };
    let plain = BenchFlags::default();
    vec![
        (
            "no tangential state for smooth particles",
            base.clone(),
            plain,
            base.clone(),
            BenchFlags {
                tangential_for_smooth: true,
                ..Default::default()
            },
        ),
        (
            "stress only at samples (every 0.01 strain)",
            base.clone(),
            plain,
            every_step,
            plain,
        ),
        (
            "symbolic analysis only when the pattern changes",
            base.clone(),
            plain,
            base,
            BenchFlags {
                analyse_every_step: true,
                ..Default::default()
            },
        ),
    ]
}

/// Runs the section: skips.csv and its Markdown table.
pub(crate) fn section(args: &BenchArgs) -> anyhow::Result<String> {
    let n = if args.quick { 500 } else { 1000 };
    let strain = if args.quick { 0.3 } else { 1.0 };
    let mut out = format!("## Work a scene skips (shear, φ = 0.70, N = {n}, strain {strain})\n\n");
    out.push_str("| saving | scene | time per strain with (s) | without (s) | ratio |\n|---|---|---|---|---|\n");
    let mut csv = String::from("saving,model,seconds_with,seconds_without,ratio\n");
    let dir = Section::Skips.runs_dir(&args.out);
    for (name, a, fa, b, fb) in cases(n, strain) {
        let ta = timed(&a, fa, &dir)?;
        let tb = timed(&b, fb, &dir)?;
        let (sa, sb) = (ta.seconds_per_strain(), tb.seconds_per_strain());
        writeln!(
            out,
            "| {name} | {} | {sa:.3} | {sb:.3} | {:.2}× |",
            a.model,
            sb / sa
        )?;
        push_row(
            &mut csv,
            [
                name.to_string(),
                a.model.to_string(),
                format!("{sa:.5}"),
                format!("{sb:.5}"),
                format!("{:.3}", sb / sa),
            ],
        )?;
    }
    out.push_str("\nRotational unknowns do not decouple for any model here: the lubrication Y^B terms couple spin and translation even for smooth particles, so all three unknowns per particle are kept (the reference code keeps six).\n");
    std::fs::write(Section::Skips.file(&args.out, ".csv"), csv)?;
    Ok(out)
}
