//! The two deforming cells and the lattice helpers they share.

use oddflow_geometry::Mat2Ext;
use oddflow_geometry::{Mat2, Sym2, Vec2};
use serde::{Deserialize, Serialize};

/// Magic angle of the Kraynik–Reinelt lattice, θ_KR = atan((√5 − 1)/2) ≈ 31.72°, between
/// the lattice and the extension axis (Kraynik & Reinelt, Int. J. Multiphase Flow 18, 1045
/// (1992); docs/physics.md §2).
pub const KR_ANGLE: f64 = 0.553_574_358_897_045_3;
/// Hencky strain |ε̇|t of one Kraynik–Reinelt period, ln((3 + √5)/2) ≈ 0.9624.
pub const KR_HENCKY_PERIOD: f64 = 0.962_423_650_119_206_9;

/// A deforming periodic cell with its imposed flow. Time is in 1/|ṡ|, so one unit of time
/// is one unit of strain.
pub trait Boundary: Clone + Send + Sync + 'static {
    /// Whether the flow is simple shear (which has a spin and N1).
    const SHEAR: bool;
    /// Current lattice basis H (columns L1, L2).
    fn basis(&self) -> Mat2;
    /// Velocity gradient Γ of the imposed flow, U∞(x) = Γ·x.
    fn velocity_gradient(&self) -> Mat2;
    /// Rate-of-strain tensor E∞ (symmetric part of Γ).
    fn strain_rate(&self) -> Sym2 {
        self.velocity_gradient().sym()
    }
    /// Background spin Ω∞_z.
    fn background_spin(&self) -> f64 {
        self.velocity_gradient().spin()
    }
    /// Advances the cell by a time dt. Returns `true` when the basis was recombined into an
    /// equivalent one (then integer image shifts computed before are stale).
    fn advance(&mut self, dt: f64) -> bool;
    /// Advances by dt without recombining the basis (for the half step of a
    /// predictor–corrector, where image shifts must stay valid).
    fn advance_within(&mut self, dt: f64);
}

/// Wraps a position into the primary cell of basis `h`, centred on the origin (fractional
/// coordinates in [−½, ½]). Rounding is an odd function, so a mirror image wraps to the
/// exact mirror image and mirrored runs stay mirrored bit for bit.
#[inline]
pub fn wrap(h: Mat2, hinv: Mat2, x: Vec2) -> Vec2 {
    let s = hinv.mul_vec(x);
    let s = Vec2::new(s.x - s.x.round(), s.y - s.y.round());
    h.mul_vec(s)
}

/// Shortest lattice image of a separation r in the lattice of basis `h`.
pub fn minimal_image(h: Mat2, hinv: Mat2, r: Vec2) -> Vec2 {
    let s = hinv.mul_vec(r);
    let base = Vec2::new(s.x - s.x.round(), s.y - s.y.round());
    let mut best = h.mul_vec(base);
    // Rounding fractional coordinates is exact only for orthogonal cells: check the
    // neighbouring images too, which covers any cell skewed by less than 45°.
    for k1 in -1..=1 {
        for k2 in -1..=1 {
            let c = h.mul_vec(Vec2::new(base.x + k1 as f64, base.y + k2 as f64));
            if c.norm_squared() < best.norm_squared() {
                best = c;
            }
        }
    }
    best
}

/// Lees–Edwards cell for simple shear, U∞ = (ṡ y, 0): L1 = (L_x, 0), L2 = (shift, L_y),
/// with the image shift wrapped into [−L_x/2, L_x/2).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LeesEdwards {
    /// Cell width L_x.
    pub lx: f64,
    /// Cell height L_y.
    pub ly: f64,
    /// Current x-offset of the image above, in [−L_x/2, L_x/2).
    pub shift: f64,
    /// Sign of ṡ.
    pub rate: f64,
}

impl LeesEdwards {
    /// A rectangular cell at zero strain.
    pub fn new(lx: f64, ly: f64, rate: f64) -> Self {
        LeesEdwards {
            lx,
            ly,
            shift: 0.0,
            rate,
        }
    }
}

impl Boundary for LeesEdwards {
    const SHEAR: bool = true;
    #[inline]
    fn basis(&self) -> Mat2 {
        Mat2::new(self.lx, self.shift, 0.0, self.ly)
    }
    #[inline]
    fn velocity_gradient(&self) -> Mat2 {
        Mat2::new(0.0, self.rate, 0.0, 0.0)
    }
    fn advance_within(&mut self, dt: f64) {
        self.shift += self.rate * self.ly * dt;
    }
    fn advance(&mut self, dt: f64) -> bool {
        self.shift += self.rate * self.ly * dt;
        // strict on both sides, so that a run at −ṡ wraps exactly when its mirror does
        if self.shift > 0.5 * self.lx {
            self.shift -= self.lx;
            true
        } else if self.shift < -0.5 * self.lx {
            self.shift += self.lx;
            true
        } else {
            false
        }
    }
}

/// Kraynik–Reinelt cell for planar extension, U∞ = (ε̇ x, −ε̇ y), ṡ = 2ε̇. The reference
/// basis is a square lattice turned by −θ_KR (or +θ_KR for its mirror image y → −y); it is
/// stretched by Λ = diag(e^{ε}, e^{−ε}) and reset to the reference basis every Hencky
/// period, when Λ·H0 = H0·M with M integer and unimodular ([[2,1],[1,1]] or its inverse).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct KraynikReinelt {
    /// Reference basis H0.
    pub reference: Mat2,
    /// Hencky strain since the last retrim, in [0, KR_HENCKY_PERIOD).
    pub hencky: f64,
    /// Sign of ṡ.
    pub rate: f64,
    /// Number of retrims so far.
    pub retrims: u64,
}

impl KraynikReinelt {
    /// The cell of side `l`; `mirrored` tilts the lattice the other way (y → −y).
    pub fn new(l: f64, rate: f64, mirrored: bool) -> Self {
        let (s, c) = KR_ANGLE.sin_cos();
        let sy = if mirrored { -1.0 } else { 1.0 };
        // columns (c, −s) and (s, c), mirrored: (c, s) and (s, −c)
        let reference = Mat2::new(l * c, l * s, -sy * l * s, sy * l * c);
        KraynikReinelt {
            reference,
            hencky: 0.0,
            rate,
            retrims: 0,
        }
    }

    /// Stretch matrix Λ after a Hencky strain `e` at this rate sign.
    #[inline]
    pub fn stretch(&self, e: f64) -> Mat2 {
        let f = (self.rate * e).exp();
        Mat2::new(f, 0.0, 0.0, 1.0 / f)
    }
}

impl Boundary for KraynikReinelt {
    const SHEAR: bool = false;
    #[inline]
    fn basis(&self) -> Mat2 {
        self.stretch(self.hencky).compose(self.reference)
    }
    #[inline]
    fn velocity_gradient(&self) -> Mat2 {
        let e = 0.5 * self.rate;
        Mat2::new(e, 0.0, 0.0, -e)
    }
    fn advance_within(&mut self, dt: f64) {
        self.hencky += 0.5 * dt;
    }
    fn advance(&mut self, dt: f64) -> bool {
        // |ε̇| = |ṡ|/2 = 1/2 in the units of time 1/|ṡ|
        self.hencky += 0.5 * dt;
        if self.hencky >= KR_HENCKY_PERIOD {
            self.hencky -= KR_HENCKY_PERIOD;
            self.retrims += 1;
            true
        } else {
            false
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn integer_recombination(old: Mat2, new: Mat2) -> Mat2 {
        old.inv().compose(new)
    }

    fn assert_unimodular_integer(m: Mat2, tol: f64) {
        for v in [m.m11, m.m12, m.m21, m.m22] {
            assert!((v - v.round()).abs() < tol, "{m:?} not integer");
        }
        assert!((m.det().abs() - 1.0).abs() < tol, "{m:?} not unimodular");
    }

    #[test]
    fn kraynik_reinelt_lattice_returns_to_itself_at_each_retrim() {
        for rate in [1.0, -1.0] {
            for mirrored in [false, true] {
                let mut cell = KraynikReinelt::new(17.0, rate, mirrored);
                let dt = 1e-3;
                let mut trims = 0;
                for _ in 0..20_000 {
                    let last = cell.basis();
                    if cell.advance(dt) {
                        trims += 1;
                        // the stretched lattice just before the retrim, continued to the
                        // exact period, is an integer recombination of the reference
                        let exact = cell.stretch(KR_HENCKY_PERIOD).compose(cell.reference);
                        assert_unimodular_integer(
                            integer_recombination(cell.reference, exact),
                            1e-9,
                        );
                        assert_unimodular_integer(integer_recombination(last, cell.basis()), 2e-3);
                    }
                }
                assert_eq!(trims, cell.retrims);
                assert!(trims >= 10);
                let m = integer_recombination(
                    cell.reference,
                    cell.stretch(KR_HENCKY_PERIOD).compose(cell.reference),
                );
                let expected = if rate > 0.0 {
                    [2.0, 1.0, 1.0, 1.0]
                } else {
                    [1.0, -1.0, -1.0, 2.0]
                };
                for (v, e) in [m.m11, m.m12, m.m21, m.m22].iter().zip(expected) {
                    assert!(
                        (v - e).abs() < 1e-9,
                        "rate {rate} mirrored {mirrored}: {m:?}"
                    );
                }
            }
        }
    }

    #[test]
    fn lees_edwards_images_move_with_the_flow() {
        let mut cell = LeesEdwards::new(10.0, 8.0, 1.0);
        let x = Vec2::new(3.0, 7.5);
        for _ in 0..3000 {
            cell.advance(1e-2);
            let h = cell.basis();
            let g = cell.velocity_gradient();
            // image above: position x + L2, velocity U∞(x + L2) = U∞(x) + (ṡ L_y, 0)
            let image = x + h.col1();
            let dv = g.mul_vec(image) - g.mul_vec(x);
            assert!((dv.x - 8.0).abs() < 1e-12 && dv.y.abs() < 1e-12);
            // the shift equals strain × L_y modulo L_x
            assert!(cell.shift >= -5.0 && cell.shift < 5.0);
        }
        let total: f64 = 30.0 * 8.0;
        let expected = total - 10.0 * ((total + 5.0) / 10.0).floor();
        assert!(
            (cell.shift - expected).abs() < 1e-9,
            "{} vs {expected}",
            cell.shift
        );
    }

    #[test]
    fn minimal_image_is_idempotent_and_shortest() {
        let mut rng = oddflow_geometry::SplitMix64::new(3);
        let mut cell = LeesEdwards::new(10.0, 10.0, 1.0);
        for step in 0..200 {
            cell.advance(0.013);
            let h = cell.basis();
            let hinv = h.inv();
            let r = Vec2::new(40.0 * rng.uniform() - 20.0, 40.0 * rng.uniform() - 20.0);
            let m = minimal_image(h, hinv, r);
            let m2 = minimal_image(h, hinv, m);
            assert!((m - m2).norm() < 1e-12, "step {step}");
            for k1 in -3..=3 {
                for k2 in -3..=3 {
                    let c = m + h.mul_vec(Vec2::new(k1 as f64, k2 as f64));
                    assert!(c.norm() >= m.norm() - 1e-12);
                }
            }
        }
    }
}
