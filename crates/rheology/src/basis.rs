//! Flow basis tensors D̂, Ĝ and the projection σ = −p I + ṡ (η D̂ + λ Ĝ + ζ Â).

use oddflow_geometry::Vec2Ext;
use oddflow_geometry::{Sym2, Vec2};

/// The fixed basis of the positive-rate flow: e_ext along the extension axis and
/// e_con = e_ext turned by −90° (clockwise). D̂ = e_ext e_ext − e_con e_con,
/// Ĝ = e_ext e_con + e_con e_ext.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FlowBasis {
    /// D̂.
    pub d: Sym2,
    /// Ĝ.
    pub g: Sym2,
}

impl FlowBasis {
    /// Builds the basis from the extension axis.
    pub fn from_extension_axis(e_ext: Vec2) -> Self {
        let e_con = Vec2::new(e_ext.y, -e_ext.x);
        let outer = |a: Vec2, b: Vec2| a.sym_outer(b);
        FlowBasis {
            d: outer(e_ext, e_ext) - outer(e_con, e_con),
            g: outer(e_ext, e_con) * 2.0,
        }
    }
    /// Simple shear U∞ = (ṡ y, 0): e_ext = (1, 1)/√2, so D̂ = e_x e_y + e_y e_x and
    /// Ĝ = e_x e_x − e_y e_y.
    pub fn shear() -> Self {
        let s = std::f64::consts::FRAC_1_SQRT_2;
        Self::from_extension_axis(Vec2::new(s, s))
    }
    /// Planar extension U∞ = (ε̇ x, −ε̇ y): e_ext = e_x, so D̂ = e_x e_x − e_y e_y and
    /// Ĝ = −(e_x e_y + e_y e_x).
    pub fn extension() -> Self {
        Self::from_extension_axis(Vec2::new(1.0, 0.0))
    }
}

/// Rheological functions of one stress sample, in the units of the stress given.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Rheology {
    /// η = σ:D̂/(2ṡ).
    pub eta: f64,
    /// λ = σ:Ĝ/(2ṡ).
    pub lambda: f64,
    /// p = −(σ_xx + σ_yy)/2.
    pub pressure: f64,
}

impl Rheology {
    /// Projects a stress σ measured at rate sign `rate` (±1, |ṡ| = 1).
    pub fn of(sigma: Sym2, basis: &FlowBasis, rate: f64) -> Self {
        Rheology {
            eta: sigma.ddot(basis.d) / (2.0 * rate),
            lambda: sigma.ddot(basis.g) / (2.0 * rate),
            pressure: -0.5 * sigma.trace(),
        }
    }
    /// Reorientation angle θ = ½ atan2(λ, η) = atan[λ/(η + √(η² + λ²))].
    pub fn theta(eta: f64, lambda: f64) -> f64 {
        0.5 * lambda.atan2(eta)
    }
}

/// Sources of the particle stress, stored in a fixed array.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StressSource {
    /// Lubrication stresslets of non-contacting pairs.
    Lubrication,
    /// Contact springs (normal and tangential virial) and the contact dashpot.
    Contact,
}

/// Stress split by source; the parts plus the solvent sum to the total.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct StressBySource {
    /// Indexed by `StressSource as usize`.
    pub parts: [Sym2; 2],
    /// Solvent stress 2η0 E∞.
    pub solvent: Sym2,
}

impl StressBySource {
    /// Adds a contribution.
    #[inline]
    pub fn add(&mut self, source: StressSource, s: Sym2) {
        self.parts[source as usize] += s;
    }
    /// Total stress.
    pub fn total(&self) -> Sym2 {
        self.parts.iter().fold(self.solvent, |acc, &p| acc + p)
    }
}

/// Even and odd parts ½(a + b), ½(a − b) with propagated standard errors
/// (√(se_a² + se_b²)/2 each).
pub fn even_odd(a: f64, se_a: f64, b: f64, se_b: f64) -> ((f64, f64), (f64, f64)) {
    let se = 0.5 * (se_a * se_a + se_b * se_b).sqrt();
    ((0.5 * (a + b), se), (0.5 * (a - b), se))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn solvent_gives_unit_viscosity_and_no_lambda() {
        for rate in [1.0, -1.0] {
            for basis in [FlowBasis::shear(), FlowBasis::extension()] {
                // E∞ = (ṡ/2) D̂ in both flows; σ = 2η0 E∞ with η0 = 1
                let sigma = basis.d * rate;
                let r = Rheology::of(sigma, &basis, rate);
                assert!(
                    (r.eta - 1.0).abs() < 1e-15
                        && r.lambda.abs() < 1e-15
                        && r.pressure.abs() < 1e-15
                );
            }
        }
        let s = FlowBasis::shear();
        assert!(s.d.xx.abs() < 1e-15 && (s.d.xy - 1.0).abs() < 1e-15 && s.d.yy.abs() < 1e-15);
        assert!(
            (s.g.xx - 1.0).abs() < 1e-15 && s.g.xy.abs() < 1e-15 && (s.g.yy + 1.0).abs() < 1e-15
        );
        let e = FlowBasis::extension();
        assert!(e.g.xx.abs() < 1e-15 && (e.g.xy + 1.0).abs() < 1e-15 && e.g.yy.abs() < 1e-15);
        assert!(
            (e.d.xx - 1.0).abs() < 1e-15 && e.d.xy.abs() < 1e-15 && (e.d.yy + 1.0).abs() < 1e-15
        );
    }

    #[test]
    fn theta_matches_both_forms() {
        for (eta, lambda) in [(3.0, -1.0), (2.0, 0.5), (10.0, 0.0)] {
            let a = Rheology::theta(eta, lambda);
            let b = (lambda / (eta + (eta * eta + lambda * lambda).sqrt())).atan();
            assert!((a - b).abs() < 1e-14);
        }
    }

    #[test]
    fn even_odd_by_hand() {
        let ((e, se), (o, so)) = even_odd(3.0, 0.3, 1.0, 0.4);
        assert_eq!((e, o), (2.0, 1.0));
        assert!((se - 0.25).abs() < 1e-15 && (so - 0.25).abs() < 1e-15);
    }
}
