//! Section `threads`: one large run on 1 and 2 threads (smooth, shear, φ = 0.7): wall
//! time per step inside the same strain window, fastest of the repeats, runs alternating
//! so that drift of the machine hits both counts alike. The parallel part is the numeric
//! factorisation (over the elimination tree); everything else runs on one thread, and
//! its share of the one-thread step is the serial fraction s of Amdahl's law,
//! S(p) ≤ 1/(s + (1 − s)/p).

use crate::BenchArgs;
use crate::subprocess::ChildRun;
use oddflow_runner::{Model, Profile};

const HEAD: &str = "## One run on several threads

Smooth particles, shear, φ = 0.7, seed 1; wall seconds per step in the window after the first 0.02 strain (fastest of the repeats, 1- and 2-thread runs alternating). Parallel: the numeric factorisation (independent subtrees of the elimination tree, and the column panels of its widest supernodes). Serial: neighbour search, symbolic analysis, assembly, the triangular solves, contact update, stress. s is the serial share of the one-thread step; Amdahl's bound 1/(s + (1 − s)/p) assumes the parallel part scales perfectly.

| N | steps | 1 thread ms/step | 2 threads ms/step | speed-up | efficiency | factorisation speed-up | s | bound p = 8 | bound p = 32 |
|---|---|---|---|---|---|---|---|---|---|
";

const TAIL: &str = "\nSerial today, with the plan for each: the triangular solves (the same tree: a forward solve that gathers from descendants and a backward one that reads ancestors, both in fixed order), the assembly (per-pair terms in parallel written straight into the pattern, each pair's off-diagonal block being its own, with the diagonal blocks and the right side summed per particle in pair order: a buffer of terms added in order measured 0.75× at N = 3000 and 0.96× at 10000 on two threads), neighbour search (bin in parallel, merge the per-cell lists in cell order), contact update and motion (per-pair and per-particle, independent), stress at samples (per-pair stresslets summed in pair order). The symbolic analysis (AMD) stays serial; it runs only at rebuilds.\n";

/// Wall milliseconds per step of a profile's window.
fn ms_per_step(p: &Profile) -> f64 {
    1e3 * p.window_seconds / p.window_steps.max(1) as f64
}

/// The fastest 1-thread and 2-thread profiles of `repeat` alternating runs at size `n`.
fn best_pair(n: usize, repeat: usize) -> anyhow::Result<Option<(Profile, Profile)>> {
    // the window: enough steps for a stable mean at each size
    let strain = if n >= 20000 {
        0.04
    } else if n >= 5000 {
        0.06
    } else {
        0.12
    };
    let mut best: [Option<Profile>; 2] = [None, None];
    for _ in 0..repeat {
        for (slot, threads) in [(0usize, 1usize), (1, 2)] {
            let run = ChildRun {
                model: Model::Smooth,
                n,
                from: 0.02,
                strain,
                threads,
            };
            let (p, _) = run.run()?;
            if best[slot]
                .as_ref()
                .is_none_or(|b| ms_per_step(&p) < ms_per_step(b))
            {
                best[slot] = Some(p);
            }
        }
    }
    Ok(best[0].zip(best[1]))
}

/// Runs the section and returns its Markdown table.
pub(crate) fn section(args: &BenchArgs) -> anyhow::Result<String> {
    let sizes = if !args.sizes.is_empty() {
        args.sizes.clone()
    } else if args.quick {
        vec![1000, 3000]
    } else {
        vec![3000, 10000, 30000]
    };
    let repeat = args.repeat.unwrap_or(if args.quick { 1 } else { 2 });
    let mut md = String::from(HEAD);
    for n in sizes {
        let Some((one, two)) = best_pair(n, repeat)? else {
            continue;
        };
        // phase times of the profile cover the timed window
        let s_frac = (1.0 - one.factorisation / one.window_seconds).clamp(0.0, 1.0);
        let par_speedup = one.factorisation / two.factorisation.max(1e-12);
        let amdahl = |p: f64| 1.0 / (s_frac + (1.0 - s_frac) / p);
        let speedup = ms_per_step(&one) / ms_per_step(&two);
        md.push_str(&format!(
            "| {n} | {} | {:.2} | {:.2} | {speedup:.2} | {:.0} % | {par_speedup:.2} | {s_frac:.2} | {:.2} | {:.2} |\n",
            one.window_steps,
            ms_per_step(&one),
            ms_per_step(&two),
            50.0 * speedup,
            amdahl(8.0),
            amdahl(32.0)
        ));
    }
    md.push_str(TAIL);
    Ok(md)
}
