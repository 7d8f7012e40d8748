//! Statistics of the bench: power-law fits on log–log axes (slopes with their standard
//! errors, the order of convergence), the mean and standard error of independent values,
//! and the transient error of η(γ) against a reference run.

/// Least-squares slope of ln y against ln x and its standard error (from the residuals,
/// n − 2 degrees of freedom; NaN with fewer than three points).
pub fn log_log_fit(points: &[(f64, f64)]) -> (f64, f64) {
    let slope = log_log_slope(points);
    let n = points.len() as f64;
    let mx = points.iter().map(|p| p.0.ln()).sum::<f64>() / n;
    let my = points.iter().map(|p| p.1.ln()).sum::<f64>() / n;
    let sxx: f64 = points.iter().map(|p| (p.0.ln() - mx).powi(2)).sum();
    let rss: f64 = points
        .iter()
        .map(|p| (p.1.ln() - my - slope * (p.0.ln() - mx)).powi(2))
        .sum();
    let se = if points.len() > 2 {
        (rss / (n - 2.0) / sxx).sqrt()
    } else {
        f64::NAN
    };
    (slope, se)
}

/// Least-squares slope of ln y against ln x.
pub fn log_log_slope(points: &[(f64, f64)]) -> f64 {
    let n = points.len() as f64;
    let (sx, sy) = points
        .iter()
        .fold((0.0, 0.0), |(a, b), p| (a + p.0.ln(), b + p.1.ln()));
    let (mx, my) = (sx / n, sy / n);
    let num: f64 = points
        .iter()
        .map(|p| (p.0.ln() - mx) * (p.1.ln() - my))
        .sum();
    let den: f64 = points.iter().map(|p| (p.0.ln() - mx).powi(2)).sum();
    num / den
}

/// The order of convergence: the log–log slope of error against step size over the
/// (step, error) pairs whose error is positive and finite (NaN with fewer than two).
pub fn order_of_convergence(errors: &[(f64, f64)]) -> f64 {
    let usable: Vec<(f64, f64)> = errors
        .iter()
        .filter(|e| e.1 > 0.0 && e.1.is_finite())
        .copied()
        .collect();
    log_log_slope(&usable)
}

/// Mean and standard error of the mean of independent values.
pub fn mean_se(v: &[f64]) -> (f64, f64) {
    let n = v.len() as f64;
    let m = v.iter().sum::<f64>() / n;
    let var = v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (n - 1.0);
    (m, (var / n).sqrt())
}

/// RMS of η − η_ref over samples in the first strain unit, relative to mean |η_ref|.
pub fn transient_error(series: &[(f64, f64)], reference: &[(f64, f64)]) -> f64 {
    let pick = |s: &[(f64, f64)]| {
        s.iter()
            .filter(|p| p.0 <= 1.0 + 1e-9)
            .cloned()
            .collect::<Vec<_>>()
    };
    let (a, b) = (pick(series), pick(reference));
    let m = a.len().min(b.len());
    if m == 0 {
        return f64::NAN;
    }
    let scale = b[..m].iter().map(|p| p.1.abs()).sum::<f64>() / m as f64;
    let ss: f64 = a[..m]
        .iter()
        .zip(&b[..m])
        .map(|(x, y)| (x.1 - y.1).powi(2))
        .sum();
    (ss / m as f64).sqrt() / scale
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_log_log_slope_of_a_power_law_is_its_exponent() {
        let points: Vec<(f64, f64)> = [250.0, 1000.0, 4000.0, 10000.0]
            .iter()
            .map(|&n: &f64| (n, 0.3 * n.powf(1.3)))
            .collect();
        assert!((log_log_slope(&points) - 1.3).abs() < 1e-12);
        assert!(log_log_fit(&points).1 < 1e-7);
    }

    #[test]
    fn the_order_of_an_analytic_power_law_is_its_exponent() {
        // e = C d^p at the front's step sizes, for a first- and a second-order method
        let steps = [1.6e-2, 8e-3, 4e-3, 2e-3, 1e-3];
        for (c, p) in [(3.0, 1.0), (40.0, 2.0), (0.7, 1.5)] {
            let mut errors: Vec<(f64, f64)> =
                steps.iter().map(|&d: &f64| (d, c * d.powf(p))).collect();
            assert!((order_of_convergence(&errors) - p).abs() < 1e-12, "p = {p}");
            // a failed (NaN) or exactly reproduced (zero) run does not enter the fit
            errors.push((5e-4, f64::NAN));
            errors.push((2.5e-4, 0.0));
            assert!((order_of_convergence(&errors) - p).abs() < 1e-12, "p = {p}");
        }
        assert!(order_of_convergence(&[(1e-3, 1e-4)]).is_nan());
    }

    #[test]
    fn mean_and_standard_error_of_known_values() {
        // 1, 2, 3, 4: mean 2.5, sample variance 5/3, se = √(5/3/4)
        let (m, se) = mean_se(&[1.0, 2.0, 3.0, 4.0]);
        assert_eq!(m, 2.5);
        assert!((se - (5.0f64 / 12.0).sqrt()).abs() < 1e-15);
    }

    #[test]
    fn the_slope_error_follows_from_the_residuals() {
        // ln y = ln x + (r, −2r, r) at ln x = 0, 1, 2: the residuals are orthogonal to the
        // line, so the slope is 1, the residual sum 6r² and Σ(ln x − mean)² = 2, giving a
        // standard error √(6r² / (3 − 2) / 2) = √3 r
        let r = 0.01;
        let points: Vec<(f64, f64)> = [(0.0, r), (1.0, -2.0 * r), (2.0, r)]
            .iter()
            .map(|&(lx, d): &(f64, f64)| (lx.exp(), (lx + d).exp()))
            .collect();
        let (slope, se) = log_log_fit(&points);
        assert!((slope - 1.0).abs() < 1e-12, "{slope}");
        assert!((se - 3f64.sqrt() * r).abs() < 1e-12, "{se}");
        assert!(log_log_fit(&points[..2]).1.is_nan());
    }

    #[test]
    fn the_transient_error_is_zero_against_itself_and_relative_otherwise() {
        let a: Vec<(f64, f64)> = (0..=20).map(|k| (0.1 * k as f64, 10.0)).collect();
        assert_eq!(transient_error(&a, &a), 0.0);
        let b: Vec<(f64, f64)> = a.iter().map(|p| (p.0, p.1 + 1.0)).collect();
        // only samples up to strain 1 count; the offset is 10 % of the mean
        assert!((transient_error(&b, &a) - 0.1).abs() < 1e-12);
    }
}
