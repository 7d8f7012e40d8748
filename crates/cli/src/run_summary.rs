//! The summary `oddflow run` prints when a run ends: the scene, the window, the
//! steady-state verdict and the means, in the shared number format.

use oddflow_runner::{RunResult, Scene};

/// Prints the summary of a finished run.
pub(crate) fn print_summary(scene: &Scene, r: &RunResult) {
    println!(
        "oddflow run: {}{} in {}, phi = {}, rate = {:+}, seed = {}, N = {}",
        scene.model,
        match scene.variant() {
            v if v.is_empty() => String::new(),
            v => format!(" ({v})"),
        },
        scene.flow,
        scene.phi,
        scene.rate,
        scene.seed,
        scene.particles
    );
    println!(
        "  averaged over strain {} .. {} ({} samples), {} steps, {:.1} s",
        oddflow_orchestrator::number::num(r.average_from),
        oddflow_orchestrator::number::num(r.strain),
        r.samples,
        r.steps,
        r.wall_seconds
    );
    if let Some(st) = &r.steady_state {
        let verdict = if st.steady {
            "steady".to_owned()
        } else {
            format!("NOT STEADY: {}", st.reason)
        };
        println!(
            "  window {} from strain {:.2}: g = {:.1} samples, {:.0} effective, {verdict}; ended by {}{}",
            st.window,
            st.from_strain,
            st.statistical_inefficiency,
            st.effective_samples,
            st.ended_by,
            st.target_se
                .map(|t| format!(" (target {t}, reached {:.4})", st.eta_relative_se))
                .unwrap_or_default()
        );
    }
    // four significant digits, as `oddflow results` and the report print them
    use oddflow_orchestrator::number::num;
    println!("  eta/eta0       = {} ± {}", num(r.eta), num(r.eta_se));
    println!(
        "  lambda/eta0    = {} ± {}   (lambda/eta = {} ± {})",
        num(r.lambda),
        num(r.lambda_se),
        num(r.lambda_over_eta),
        num(r.lambda_over_eta_se)
    );
    println!("  theta          = {} rad", num(r.theta));
    if let (Some(n1), Some(psi1)) = (r.n1, r.psi1) {
        println!(
            "  N1/(eta0|s|)   = {}   Psi1/eta0 = {}   (Psi1 = N1/|s| = 2 sgn(s) lambda)",
            num(n1),
            num(psi1)
        );
    }
    println!("  p/(eta0|s|)    = {}", num(r.p));
    println!(
        "  Z = {:.3}, stuck fraction = {:.3}, max overlap = {:.2e}, max stretch = {:.2e}, kn = {}, kt = {}",
        r.z, r.stuck_fraction, r.max_overlap, r.max_stretch, r.kn, r.kt
    );
}
