//! Contact springs, the tangential stretch and the dashpot's frozen coefficients.

use oddflow_geometry::{PairGeometry, Vec2};
use serde::{Deserialize, Serialize};

/// Spring constants, per unit mean radius ā (the Seto–Mari convention).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContactParams {
    /// Normal stiffness k_n.
    pub kn: f64,
    /// Tangential stiffness k_t.
    pub kt: f64,
}

/// State of one pair's contact.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct ContactState {
    /// In contact (h ≤ 0 when last updated).
    pub active: bool,
    /// Sticking: for gear-like and Coulomb contacts always while active; for ratchets,
    /// teeth engaged (friction μ_lock) rather than free (μ_free).
    pub stuck: bool,
    /// Tangential stretch ξ along t = e_z × n (in 2D the tangent plane is one line, so ξ
    /// stays tangent as n turns).
    pub stretch: f64,
    /// Strain at which the teeth last engaged (bookkeeping of engagement lifetimes; it
    /// does not enter the dynamics).
    #[serde(default)]
    pub engaged_strain: f64,
    /// Step at which the teeth last engaged (bookkeeping, as `engaged_strain`).
    #[serde(default)]
    pub engaged_step: u64,
    /// Surface slip of the last step while stuck, 0 when it was not (bookkeeping of how
    /// often the stretch increment reverses from one step to the next).
    #[serde(default)]
    pub last_slip: f64,
    /// The spring is capped at μ|F_n| and the contact slides (finite friction): the
    /// stretch sits on the Coulomb cone, its sign the direction of sliding.
    #[serde(default)]
    pub sliding: bool,
}

/// Spring force on i (the force on j is its negative) and the torques.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SpringForce {
    /// Normal spring force on i, k_n ā h n.
    pub normal: Vec2,
    /// Tangential spring force on i, k_t ā ξ t.
    pub tangential: Vec2,
    /// z-torque on i, a_i (n × F^t).
    pub torque_i: f64,
    /// z-torque on j, a_j (n × F^t).
    pub torque_j: f64,
}

/// Spring force of an active contact; `tangential = false` (no tangential spring: smooth
/// particles, or free ratchet teeth without friction) skips the tangential part.
#[inline]
pub fn spring_force(
    pair: &PairGeometry,
    state: &ContactState,
    p: &ContactParams,
    tangential: bool,
) -> SpringForce {
    let abar = pair.mean_radius();
    let normal = pair.normal * (p.kn * abar * pair.gap);
    if !tangential {
        return SpringForce {
            normal,
            ..Default::default()
        };
    }
    let ft = p.kt * abar * state.stretch;
    SpringForce {
        normal,
        tangential: pair.tangent() * ft,
        torque_i: pair.radius_i * ft,
        torque_j: pair.radius_j * ft,
    }
}

/// Caps the stretch of a contact at the Coulomb cone, k_t ā |ξ| ≤ μ k_n ā |h| (the
/// normal spring force; Cundall & Strack, Géotechnique 29, 47 (1979)): a stretch beyond
/// it is set back onto the cone, keeping its sign, and the contact is marked sliding.
/// μ = ∞ leaves the stretch alone. `gap` is h ≤ 0 of the active contact.
#[inline]
pub fn coulomb_cap(state: &mut ContactState, mu: f64, gap: f64, p: &ContactParams) {
    if !mu.is_finite() {
        state.sliding = false;
        return;
    }
    let cap = mu * p.kn * (-gap).max(0.0) / p.kt;
    state.sliding = state.stretch.abs() > cap;
    if state.sliding {
        state.stretch = cap.copysign(state.stretch);
    }
}

/// Frozen gap coefficients (c, L) of the contact dashpot: squeeze 4 k_n τ_n (or 1/δ when
/// τ_n = 0), tangential ln(1/δ) (docs/physics.md §3.2).
pub fn dashpot_coefficients(kn: f64, tau_n: f64, delta: f64) -> (f64, f64) {
    let c = if tau_n > 0.0 {
        4.0 * kn * tau_n
    } else {
        1.0 / delta
    };
    (c, (1.0 / delta).ln())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn overlap_pushes_apart_and_stretch_drags_along() {
        let pair = PairGeometry::new(1.0, 1.4, Vec2::new(2.39, 0.0));
        let s = ContactState {
            active: true,
            stuck: true,
            stretch: 0.01,
            ..Default::default()
        };
        let p = ContactParams { kn: 1e4, kt: 5e3 };
        let f = spring_force(&pair, &s, &p, true);
        assert!(f.normal.x < 0.0 && f.normal.y == 0.0);
        assert!((f.normal.x - 1e4 * 1.2 * (-0.01)).abs() < 1e-9);
        // j's surface slid along +t relative to i: i is dragged along +t and spun +z
        assert!(f.tangential.y > 0.0 && f.torque_i > 0.0 && f.torque_j > 0.0);
        assert!((f.torque_j / f.torque_i - 1.4).abs() < 1e-12);
        let smooth = spring_force(&pair, &s, &p, false);
        assert_eq!(smooth.tangential, Vec2::zeros());
    }

    #[test]
    fn coulomb_cap_bounds_the_tangential_force_by_mu_times_the_normal_force() {
        let pair = PairGeometry::new(1.0, 1.4, Vec2::new(2.39, 0.0));
        let p = ContactParams { kn: 1e4, kt: 5e3 };
        for (stretch, mu) in [(0.01, 0.3), (-0.01, 0.3), (0.01, 1.0), (1e-4, 1.0)] {
            let mut s = ContactState {
                active: true,
                stuck: true,
                stretch,
                ..Default::default()
            };
            coulomb_cap(&mut s, mu, pair.gap, &p);
            let f = spring_force(&pair, &s, &p, true);
            let (ft, fnorm) = (f.tangential.norm(), f.normal.norm());
            // |F_t| ≤ μ|F_n|, with equality exactly when the contact slides
            assert!(ft <= mu * fnorm * (1.0 + 1e-12), "{ft} > {mu} {fnorm}");
            let limit = (stretch.abs() * p.kt) > mu * p.kn * 0.01;
            assert_eq!(s.sliding, limit);
            if s.sliding {
                assert!((ft - mu * fnorm).abs() < 1e-9 * fnorm);
                assert_eq!(s.stretch.signum(), stretch.signum());
            } else {
                assert_eq!(s.stretch, stretch);
            }
        }
        let mut s = ContactState {
            stretch: 3.0,
            ..Default::default()
        };
        coulomb_cap(&mut s, f64::INFINITY, pair.gap, &p);
        assert_eq!((s.stretch, s.sliding), (3.0, false));
    }
}
