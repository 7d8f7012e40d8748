//! Section `reference`: time per strain against the reference code's own figures on this
//! machine (shear, φ = 0.70, explicit Euler, d_max = 2e-3), at the reference code's step
//! control (the fastest particle, d_max = 2e-3) and at the default numerics, back to back.

use crate::table_csv::push_row;
use crate::{BenchArgs, Section, scenes::scene, timed::timed};
use oddflow_runner::{BenchFlags, Flow, Model, NUMERICS_REVISION, StepControl};
use std::fmt::Write as _;

/// Reference code on this machine (its best single-core build, explicit Euler,
/// d_max = 2e-3, φ = 0.70, shear): (scene, model, N, steps per strain, CPU s per strain).
const REFERENCE: [(&str, Model, usize, f64, f64); 3] = [
    ("smooth, N = 500", Model::Smooth, 500, 1928.0, 9.9),
    ("gear, N = 500", Model::Gear, 500, 4800.0, 24.0),
    ("smooth, N = 3000", Model::Smooth, 3000, 2399.0, 113.6),
];

/// Runs the section: reference.csv and its Markdown table.
pub(crate) fn section(args: &BenchArgs) -> anyhow::Result<String> {
    let mut out = String::from(
        "## Against the reference code (shear, φ = 0.70, explicit Euler, d_max = 2e-3)\n\n",
    );
    out.push_str("| scene | numerics | steps per strain | CPU s per strain | ms per step | reference CPU s per strain | speed-up |\n|---|---|---|---|---|---|---|\n");
    let mut csv = String::from(
        "model,particles,numerics,steps_per_strain,seconds_per_strain,ms_per_step,reference_seconds_per_strain,speedup\n",
    );
    let default_label = format!("default (revision {NUMERICS_REVISION})");
    for (name, model, n, _ref_steps, ref_cpu) in REFERENCE {
        let strain = if args.quick {
            0.3
        } else if n > 1000 {
            1.0
        } else {
            3.0
        };
        // The reference code's control first, then the default, so each pair is measured
        // in the same few minutes.
        for (label, fastest) in [
            ("fastest d_max 2e-3", true),
            (default_label.as_str(), false),
        ] {
            let mut sc = scene(model, Flow::Shear, 0.7, n, strain);
            if fastest {
                sc.numerics.step_control = StepControl::Fastest;
                sc.numerics.d_max = 2e-3;
            }
            let t = timed(
                &sc,
                BenchFlags::default(),
                &Section::Reference.runs_dir(&args.out),
            )?;
            let (sps, sec) = (t.steps_per_strain(), t.seconds_per_strain());
            writeln!(
                out,
                "| {name} | {label} | {sps:.0} | {sec:.2} | {:.2} | {ref_cpu} | {:.1}× |",
                1e3 * sec / sps,
                ref_cpu / sec
            )?;
            push_row(
                &mut csv,
                [
                    model.to_string(),
                    n.to_string(),
                    label.to_string(),
                    format!("{sps:.1}"),
                    format!("{sec:.4}"),
                    format!("{:.4}", 1e3 * sec / sps),
                    ref_cpu.to_string(),
                    format!("{:.2}", ref_cpu / sec),
                ],
            )?;
        }
    }
    std::fs::write(Section::Reference.file(&args.out, ".csv"), csv)?;
    out.push_str(
        "\nCPU seconds are the CPU time of the single simulation thread over the time loop (packing excluded), read from the Linux scheduler statistics.\n",
    );
    Ok(out)
}
