//! A value with its standard error and the degrees of freedom of that error ([`Val`]),
//! which [`super::checks`] compares and [`super::margin`] measures in standard errors;
//! differences add errors in quadrature, as for independent seeds.

use crate::format::num;

/// Fraction of the reference scale below which a difference counts as "≈ 0".
pub const APPROX_FRACTION: f64 = 0.25;
/// Tolerance on grid coordinates when selecting φ ranges.
pub(crate) const PHI_EPS: f64 = 1e-9;

/// A mean, its standard error and the degrees of freedom of that error.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Val {
    /// Mean.
    pub mean: f64,
    /// Standard error.
    pub se: f64,
    /// Degrees of freedom of the standard error (seeds − 1 for a mean over seeds; ∞ for an
    /// error taken as known). A margin in standard errors is read on Student's t with
    /// these degrees of freedom.
    pub dof: f64,
    /// The value is fixed by an exact symmetry of the data rather than measured: the
    /// difference of bitwise identical values, or the part of ½(I ± II) that cancels when
    /// one ratchet's value is the bitwise mirror image of the other's.
    pub exact: bool,
}

impl Val {
    /// A value with an error taken as known.
    pub fn new(mean: f64, se: f64) -> Val {
        Val {
            mean,
            se,
            dof: f64::INFINITY,
            exact: false,
        }
    }

    /// A mean over `n` seeds with its standard error: n − 1 degrees of freedom.
    pub fn over_seeds(mean: f64, se: f64, n: i64) -> Val {
        Val {
            dof: (n - 1).max(1) as f64,
            ..Val::new(mean, se)
        }
    }

    /// Zero, exactly, by symmetry.
    pub fn exact_zero() -> Val {
        Val {
            exact: true,
            ..Val::new(0.0, 0.0)
        }
    }

    /// The same value with `dof` degrees of freedom.
    pub fn with_dof(self, dof: f64) -> Val {
        Val { dof, ..self }
    }

    /// Whether `self` and `b` are the same bits (the same data).
    pub fn same_bits(self, b: Val) -> bool {
        self.mean.to_bits() == b.mean.to_bits() && self.se.to_bits() == b.se.to_bits()
    }

    /// a − b, errors in quadrature, degrees of freedom by Welch–Satterthwaite
    /// ([`super::stats::welch`]). Bitwise identical values are the same data (a state
    /// point derived from its mirror image): their difference is exactly zero, with no
    /// error, by symmetry.
    pub fn sub(self, b: Val) -> Val {
        if self.same_bits(b) {
            return Val::exact_zero();
        }
        self.combine(b, self.mean - b.mean)
    }

    /// a + b, errors in quadrature, degrees of freedom by Welch–Satterthwaite.
    pub fn add(self, b: Val) -> Val {
        self.combine(b, self.mean + b.mean)
    }

    fn combine(self, b: Val, mean: f64) -> Val {
        Val {
            mean,
            se: self.se.hypot(b.se),
            dof: super::stats::welch(&[(self.se, self.dof), (b.se, b.dof)]),
            exact: self.exact && b.exact,
        }
    }

    /// k · a.
    pub fn scale(self, k: f64) -> Val {
        Val {
            mean: k * self.mean,
            se: k.abs() * self.se,
            ..self
        }
    }

    /// Whether the mean's sign is shown: |mean|/se significant at [`super::stats::ALPHA`]
    /// one-sided on Student's t with `dof` degrees of freedom (never without an error).
    pub fn sign_shown(self) -> bool {
        self.se > 0.0
            && super::stats::t_upper(self.mean.abs() / self.se, self.dof) <= super::stats::ALPHA
    }

    /// |a| with the same error.
    pub fn abs(self) -> Val {
        Val {
            mean: self.mean.abs(),
            ..self
        }
    }
}

impl std::fmt::Display for Val {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{} ± {}", num(self.mean), num(self.se))
    }
}
