//! The number formats of every text oddflow writes, shared by `oddflow results` and
//! `oddflow status` (this crate) and the report (`oddflow-report`): four significant
//! digits for people, ten for machines, so that tables are readable and CSV and JSON exact.

/// A number for people: four significant digits, scientific outside [1e-3, 1e5).
pub fn num(v: f64) -> String {
    if v == 0.0 {
        return "0".into();
    }
    if !v.is_finite() {
        return format!("{v}");
    }
    let mag = v.abs();
    if (1e-3..1e5).contains(&mag) {
        let digits = (3 - mag.log10().floor() as i32).max(0) as usize;
        format!("{v:.digits$}")
    } else {
        format!("{v:.3e}")
    }
}

/// A number for machines: ten significant digits in scientific form, or nothing when it
/// is absent or not finite.
pub fn machine(v: Option<f64>) -> Option<String> {
    v.filter(|x| x.is_finite()).map(|x| format!("{x:.9e}"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn four_significant_digits_for_people_ten_for_machines() {
        assert_eq!(num(0.41234), "0.4123");
        assert_eq!(num(-123.456), "-123.5");
        assert_eq!(num(0.0123), "0.01230");
        assert_eq!(num(2.5e-5), "2.500e-5");
        assert_eq!(num(0.0), "0");
        assert_eq!(machine(Some(0.1)).as_deref(), Some("1.000000000e-1"));
        assert_eq!(machine(Some(f64::NAN)), None);
    }
}
