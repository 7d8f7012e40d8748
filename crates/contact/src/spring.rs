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
    /// Frictional (μ = ∞) rather than frictionless.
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

/// Spring force of an active contact; `tangential = false` (a constant per scene) skips the
/// tangential part.
#[inline]
pub fn spring_force(
    pair: &PairGeometry,
    state: &ContactState,
    p: &ContactParams,
    tangential: bool,
) -> SpringForce {
    let abar = pair.mean_radius();
    let normal = pair.normal * (p.kn * abar * pair.gap);
    if !tangential || !state.stuck {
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

/// Frozen gap coefficients (c, L) of the contact dashpot: squeeze 4 k_n τ_n (or 1/δ when
/// τ_n = 0), tangential ln(1/δ) (PHYSICS.md §3.2).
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
        assert_eq!(smooth.tangential, Vec2::ZERO);
    }
}
