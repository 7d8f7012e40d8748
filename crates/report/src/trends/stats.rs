//! The statistics a statement is decided by (docs/physics.md §7): Student's t
//! distribution for a mean over a few seeds, the Welch–Satterthwaite degrees of freedom of
//! a difference, and the Holm–Bonferroni step-down procedure over a statement's
//! comparisons.

/// The family-wise level at which a statement is contradicted, and the level at which
/// each comparison of a statement that must be shown is shown.
pub const ALPHA: f64 = 0.05;

/// Cumulative distribution of Student's t with `nu` degrees of freedom at `t`
/// (`nu = ∞`: the normal distribution, through a large finite `nu`).
///
/// F(t) = 1 − ½ I_x(ν/2, ½) for t ≥ 0, x = ν/(ν + t²), with the regularised incomplete
/// beta function I (Abramowitz & Stegun 26.7.1).
pub fn t_cdf(t: f64, nu: f64) -> f64 {
    if t.is_nan() || nu.is_nan() || nu <= 0.0 {
        return f64::NAN;
    }
    if t == f64::INFINITY {
        return 1.0;
    }
    if t == f64::NEG_INFINITY {
        return 0.0;
    }
    let nu = nu.min(1e7);
    let x = nu / (nu + t * t);
    let tail = 0.5 * incomplete_beta(0.5 * nu, 0.5, x);
    if t >= 0.0 { 1.0 - tail } else { tail }
}

/// The probability that a t variable with `nu` degrees of freedom exceeds `t`.
pub fn t_upper(t: f64, nu: f64) -> f64 {
    t_cdf(-t, nu)
}

/// The regularised incomplete beta function I_x(a, b), by its continued fraction in
/// Lentz's form (Press, Teukolsky, Vetterling & Flannery, *Numerical Recipes*, 3rd ed.,
/// §6.4), with the symmetry I_x(a, b) = 1 − I_{1−x}(b, a) where the fraction converges
/// slowly.
pub fn incomplete_beta(a: f64, b: f64, x: f64) -> f64 {
    if x <= 0.0 {
        return 0.0;
    }
    if x >= 1.0 {
        return 1.0;
    }
    let ln_front = a * x.ln() + b * (1.0 - x).ln() - ln_beta(a, b);
    if x < (a + 1.0) / (a + b + 2.0) {
        ln_front.exp() * beta_fraction(a, b, x) / a
    } else {
        1.0 - ln_front.exp() * beta_fraction(b, a, 1.0 - x) / b
    }
}

/// ln B(a, b).
fn ln_beta(a: f64, b: f64) -> f64 {
    ln_gamma(a) + ln_gamma(b) - ln_gamma(a + b)
}

/// ln Γ(x) for x > 0, Lanczos' approximation (g = 7, nine coefficients; relative error
/// below 1e-15 on the positive axis), with Γ(x) = Γ(x + 1)/x below ½.
pub fn ln_gamma(x: f64) -> f64 {
    const G: f64 = 7.0;
    const C: [f64; 9] = [
        0.999_999_999_999_809_9,
        676.520_368_121_885_1,
        -1_259.139_216_722_402_8,
        771.323_428_777_653_1,
        -176.615_029_162_140_6,
        12.507_343_278_686_905,
        -0.138_571_095_265_720_12,
        9.984_369_578_019_572e-6,
        1.505_632_735_149_311_6e-7,
    ];
    if x < 0.5 {
        return ln_gamma(x + 1.0) - x.ln();
    }
    let x = x - 1.0;
    let mut sum = C[0];
    for (k, &c) in C.iter().enumerate().skip(1) {
        sum += c / (x + k as f64);
    }
    let t = x + G + 0.5;
    0.5 * (2.0 * std::f64::consts::PI).ln() + (x + 0.5) * t.ln() - t + sum.ln()
}

/// The continued fraction of I_x(a, b) (Numerical Recipes §6.4, `betacf`).
fn beta_fraction(a: f64, b: f64, x: f64) -> f64 {
    const TINY: f64 = 1e-300;
    const EPS: f64 = 1e-15;
    let (qab, qap, qam) = (a + b, a + 1.0, a - 1.0);
    let mut c = 1.0;
    let mut d = 1.0 - qab * x / qap;
    if d.abs() < TINY {
        d = TINY;
    }
    d = 1.0 / d;
    let mut h = d;
    // one step of Lentz's recurrence with the partial numerator `aa`: the factor it
    // multiplies the fraction by
    let mut step = |aa: f64| {
        d = 1.0 + aa * d;
        if d.abs() < TINY {
            d = TINY;
        }
        c = 1.0 + aa / c;
        if c.abs() < TINY {
            c = TINY;
        }
        d = 1.0 / d;
        d * c
    };
    for m in 1..100_000 {
        let m = f64::from(m);
        let m2 = 2.0 * m;
        h *= step(m * (b - m) * x / ((qam + m2) * (a + m2)));
        let del = step(-(a + m) * (qab + m) * x / ((a + m2) * (qap + m2)));
        h *= del;
        if (del - 1.0).abs() < EPS {
            break;
        }
    }
    h
}

/// The degrees of freedom of a sum of independent terms with standard errors `s` and
/// degrees of freedom `nu` (Welch 1947, Satterthwaite 1946):
/// ν = (Σ s²)² / Σ (s⁴/ν). Terms with no error drop out; no error at all gives ∞.
pub fn welch(terms: &[(f64, f64)]) -> f64 {
    let num: f64 = terms.iter().map(|&(s, _)| s * s).sum();
    let den: f64 = terms
        .iter()
        .filter(|&&(s, _)| s > 0.0)
        .map(|&(s, nu)| s.powi(4) / nu)
        .sum();
    if num == 0.0 || den == 0.0 {
        f64::INFINITY
    } else {
        num * num / den
    }
}

/// Holm's step-down procedure (Holm 1979) at family-wise level `alpha`: which of the
/// hypotheses with p-values `p` are rejected. Sorted ascending, p₍ₖ₎ is rejected while
/// p₍ₖ₎ ≤ α/(m − k + 1); the first that is not stops the procedure. It holds the
/// probability of rejecting any true hypothesis at or below α whatever the dependence
/// between the tests.
pub fn holm(p: &[f64], alpha: f64) -> Vec<bool> {
    let m = p.len();
    let mut order: Vec<usize> = (0..m).collect();
    order.sort_by(|&a, &b| p[a].total_cmp(&p[b]).then(a.cmp(&b)));
    let mut rejected = vec![false; m];
    for (k, &i) in order.iter().enumerate() {
        if p[i] <= alpha / (m - k) as f64 {
            rejected[i] = true;
        } else {
            break;
        }
    }
    rejected
}

/// The one-sided critical value t with P(T_ν > t) = `p`, by bisection on [`t_cdf`].
pub fn t_quantile_upper(p: f64, nu: f64) -> f64 {
    let (mut lo, mut hi) = (-1e3, 1e3);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if t_upper(mid, nu) > p {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn t_distribution_against_closed_forms_and_tables() {
        for &t in &[-30.0, -3.0, -1.0, -0.2, 0.0, 0.5, 1.0, 2.5, 10.0] {
            // ν = 1 is Cauchy's: ½ + atan(t)/π
            let cauchy = 0.5 + f64::atan(t) / std::f64::consts::PI;
            assert!((t_cdf(t, 1.0) - cauchy).abs() < 1e-13, "ν=1 t={t}");
            // ν = 2: ½ + t / (2 √(2 + t²))
            let two = 0.5 + t / (2.0 * (2.0 + t * t).sqrt());
            assert!((t_cdf(t, 2.0) - two).abs() < 1e-13, "ν=2 t={t}");
            // ν = 4: ½ + t (t² + 6) / (2 (t² + 4)^{3/2})
            let four = 0.5 + t * (t * t + 6.0) / (2.0 * (t * t + 4.0).powf(1.5));
            assert!((t_cdf(t, 4.0) - four).abs() < 1e-13, "ν=4 t={t}");
        }
        // the familiar table values: t₀.₉₇₅ for ν = 4, 8 and ∞, t₀.₉₅ for ν = 4
        assert!((t_cdf(2.776_445, 4.0) - 0.975).abs() < 1e-6);
        assert!((t_cdf(2.131_847, 4.0) - 0.95).abs() < 1e-6);
        assert!((t_cdf(2.306_004, 8.0) - 0.975).abs() < 1e-6);
        assert!((t_cdf(1.959_964, f64::INFINITY) - 0.975).abs() < 1e-6);
        assert!((t_quantile_upper(0.05, 4.0) - 2.131_847).abs() < 1e-5);
    }

    #[test]
    fn welch_degrees_of_freedom() {
        // two equal errors, four degrees of freedom each: eight
        assert!((welch(&[(0.1, 4.0), (0.1, 4.0)]) - 8.0).abs() < 1e-12);
        // one term: its own
        assert!((welch(&[(0.3, 4.0)]) - 4.0).abs() < 1e-12);
        // an exact term does not count
        assert!((welch(&[(0.3, 4.0), (0.0, 4.0)]) - 4.0).abs() < 1e-12);
        assert_eq!(welch(&[(0.0, 4.0)]), f64::INFINITY);
        // a dominant term: close to its own
        assert!((welch(&[(1.0, 4.0), (0.01, 4.0)]) - 4.0).abs() < 1e-3);
    }

    #[test]
    fn holm_by_hand() {
        // m = 4 at 5 %: thresholds 0.0125, 0.0167, 0.025, 0.05
        let p = [0.04, 0.001, 0.016, 0.2];
        assert_eq!(holm(&p, 0.05), [false, true, true, false]);
        // m = 2: 0.03 > 0.025 stops the procedure at its first step
        assert_eq!(holm(&[0.04, 0.03], 0.05), [false, false]);
        assert_eq!(holm(&[0.025, 0.02], 0.05), [true, true]);
        assert_eq!(holm(&[0.6, 0.02], 0.05), [false, true]);
        assert!(holm(&[], 0.05).is_empty());
    }
}
