//! Number formatting of the report's text: four significant digits for people and ten
//! for machines (the CSV), both from `oddflow_orchestrator::number`, which `oddflow
//! results` prints with too; axis ticks and grid coordinates.

pub use oddflow_orchestrator::number::num;

/// A number for machines: ten significant digits in scientific form; empty when absent.
pub fn machine(v: Option<f64>) -> String {
    oddflow_orchestrator::number::machine(v).unwrap_or_default()
}

/// `mean ± se` for tables (`mean` alone for a single seed).
pub fn pm(mean: f64, se: Option<f64>) -> String {
    match se {
        Some(s) => format!("{} ± {}", num(mean), num(s)),
        None => num(mean),
    }
}

/// An axis tick: as many decimals as an axis spanning `span` needs, trailing zeros
/// dropped, and exactly 0 for round-off next to zero.
pub fn tick(v: f64, span: f64) -> String {
    if !v.is_finite() {
        return format!("{v}");
    }
    if span > 0.0 && v.abs() < 1e-9 * span {
        return "0".into();
    }
    if v.abs() >= 1e6 {
        return format!("{v:.2e}");
    }
    let digits = if span > 0.0 {
        (2 - span.log10().floor() as i32).clamp(0, 12) as usize
    } else {
        3
    };
    let text = format!("{v:.digits$}");
    let text = if text.contains('.') {
        text.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        text
    };
    if text == "-0" { "0".into() } else { text }
}

/// A φ value (or a strain) in its shortest exact form (grid coordinates are short decimals).
pub fn phi(v: f64) -> String {
    format!("{v}")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn four_significant_digits() {
        assert_eq!(num(0.41234), "0.4123");
        assert_eq!(num(-123.456), "-123.5");
        assert_eq!(num(0.0123), "0.01230");
        assert_eq!(num(2.5e-5), "2.500e-5");
        assert_eq!(num(0.0), "0");
        assert_eq!(machine(Some(0.1)), "1.000000000e-1");
        assert_eq!(machine(None), "");
        assert_eq!(pm(1.0, Some(0.25)), "1.000 ± 0.2500");
    }

    #[test]
    fn ticks_drop_trailing_zeros_and_round_off() {
        assert_eq!(tick(0.02, 0.04), "0.02");
        assert_eq!(tick(-0.005, 0.04), "-0.005");
        assert_eq!(tick(8.7e-18, 0.02), "0");
        assert_eq!(tick(1500.0, 2000.0), "1500");
        assert_eq!(tick(20.0, 20.0), "20");
    }
}
