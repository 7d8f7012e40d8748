//! Scaled resistance scalars of one pair and the in-plane tensors built from them
//! (Kim & Karrila, "Microhydrodynamics" (1991), ch. 11). Units of 6πη0 (docs/physics.md §1).
//!
//! Sign convention: the fluid exerts on the pair
//! (F, T) = −R·(U − U∞, Ω − Ω∞) + (G̃:E∞, H̃:E∞), and the pair adds
//! S = −G·(U − U∞) − H·(Ω − Ω∞) + M:E∞ to the bulk stress.
//! Index pairs αβ are stored in the order [11, 12, 21, 22] with 1 = i and 2 = j.

use crate::functions::*;
use oddflow_geometry::Vec2Ext;
use oddflow_geometry::{Sym2, Vec2};

/// Resistance scalars of one pair at given (c, L), for the pair (i, j).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PairResistance {
    /// X^A_αβ (squeeze).
    pub xa: [f64; 4],
    /// Y^A_αβ (shear).
    pub ya: [f64; 4],
    /// Y^B_αβ (torque on α from translation of β).
    pub yb: [f64; 4],
    /// Y^C_αβ (rotation).
    pub yc: [f64; 4],
    /// X^G_αβ (stresslet on α from translation of β, normal part).
    pub xg: [f64; 4],
    /// Y^G_αβ (stresslet, tangential part).
    pub yg: [f64; 4],
    /// Y^H_αβ (stresslet on α from spin of β).
    pub yh: [f64; 4],
    /// X^M_αβ (stresslet from strain, normal part).
    pub xm: [f64; 4],
    /// Y^M_αβ (stresslet from strain, tangential part).
    pub ym: [f64; 4],
}

/// Velocities of the two particles relative to the background flow at their centres.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PairVelocity {
    /// U_i − U∞(x_i).
    pub u_i: Vec2,
    /// Ω_i − Ω∞.
    pub w_i: f64,
    /// U_j − U∞(x_j).
    pub u_j: Vec2,
    /// Ω_j − Ω∞.
    pub w_j: f64,
}

/// Force and torque on each particle of the pair from the imposed strain, G̃:E∞ and H̃:E∞.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct StrainResponse {
    /// Force on i (the force on j is its negative).
    pub force_i: Vec2,
    /// z-torque on i.
    pub torque_i: f64,
    /// z-torque on j.
    pub torque_j: f64,
}

/// Builds the scalars for radii (a_i, a_j) and gap coefficients c (squeeze) and L (log).
pub fn pair_resistance(a_i: f64, a_j: f64, c: f64, l: f64) -> PairResistance {
    let b = a_j / a_i;
    let ib = 1.0 / b;
    let ro = a_i + a_j;
    let (ai2, aj2) = (a_i * a_i, a_j * a_j);
    let (ai3, aj3) = (ai2 * a_i, aj2 * a_j);
    let ro2 = ro * ro;
    let ro3 = ro2 * ro;
    let bp = 1.0 + b;
    // X^A and Y^A: [a_i g(β), −ro/(1+β) g(β), same, a_j g(1/β)].
    let a_pattern = |g: fn(f64) -> f64, s: f64| {
        let off = -(ro / bp) * g(b) * s;
        [a_i * g(b) * s, off, off, a_j * g(ib) * s]
    };
    // Y^B, X^G, Y^G: [(2/3)a_i² g(β), −(ro²/6)(4/(1+β)²) g(β), (ro²/6)(4β²/(1+β)²) g(1/β), −(2/3)a_j² g(1/β)].
    let b_pattern = |g: fn(f64) -> f64, s: f64| {
        [
            (2.0 / 3.0) * ai2 * g(b) * s,
            -(ro2 / 6.0) * (4.0 / (bp * bp)) * g(b) * s,
            (ro2 / 6.0) * (4.0 * b * b / (bp * bp)) * g(ib) * s,
            -(2.0 / 3.0) * aj2 * g(ib) * s,
        ]
    };
    let yc12 = (ro3 / 6.0) * g4yc(b) * l;
    let m_pattern = |g1: fn(f64) -> f64, g4: fn(f64) -> f64, s: f64| {
        let off = (5.0 * ro3 / 36.0) * (8.0 / bp.powi(3)) * g4(b) * s;
        [
            (10.0 / 9.0) * ai3 * g1(b) * s,
            off,
            off,
            (10.0 / 9.0) * aj3 * g1(ib) * s,
        ]
    };
    PairResistance {
        xa: a_pattern(g1xa, c),
        ya: a_pattern(g2ya, l),
        yb: b_pattern(g2yb, l),
        yc: [
            (4.0 / 3.0) * ai3 * g2yc(b) * l,
            yc12,
            yc12,
            (4.0 / 3.0) * aj3 * g2yc(ib) * l,
        ],
        xg: b_pattern(g1xg, c),
        yg: b_pattern(g2yg, l),
        yh: [
            (4.0 / 3.0) * ai3 * g2yh(b) * l,
            (ro3 / 6.0) * (8.0 / bp.powi(3)) * g5yh(b) * l,
            (ro3 / 6.0) * (8.0 * b.powi(3) / bp.powi(3)) * g5yh(ib) * l,
            (4.0 / 3.0) * aj3 * g2yh(ib) * l,
        ],
        xm: m_pattern(g1xm, g4xm, c),
        ym: m_pattern(g2ym, g5ym, l),
    }
}

#[inline]
fn idx(alpha: usize, beta: usize) -> usize {
    2 * alpha + beta
}

impl PairResistance {
    /// The 6×6 pair matrix R in the unknown order (U_ix, U_iy, Ω_i, U_jx, U_jy, Ω_j), with
    /// (F, T) = −R·(U − U∞, Ω − Ω∞) for the velocity-dependent part. `n` points from i to j.
    pub fn matrix(&self, n: Vec2) -> [[f64; 6]; 6] {
        let t = n.rot90();
        let mut m = [[0.0; 6]; 6];
        for al in 0..2 {
            for be in 0..2 {
                let k = idx(al, be);
                let (r0, c0) = (3 * al, 3 * be);
                let (xa, ya) = (self.xa[k], self.ya[k]);
                m[r0][c0] = xa * n.x * n.x + ya * t.x * t.x;
                m[r0][c0 + 1] = xa * n.x * n.y + ya * t.x * t.y;
                m[r0 + 1][c0] = m[r0][c0 + 1];
                m[r0 + 1][c0 + 1] = xa * n.y * n.y + ya * t.y * t.y;
                // torque on α from velocity of β: −Y^B_αβ t·U_β
                m[r0 + 2][c0] = -self.yb[k] * t.x;
                m[r0 + 2][c0 + 1] = -self.yb[k] * t.y;
                // force on α from spin of β: −Y^B_βα t Ω_β
                let kt = idx(be, al);
                m[r0][c0 + 2] = -self.yb[kt] * t.x;
                m[r0 + 1][c0 + 2] = -self.yb[kt] * t.y;
                m[r0 + 2][c0 + 2] = self.yc[k];
            }
        }
        m
    }

    /// Force on i and the torques from the imposed strain E∞ (G̃:E∞, H̃:E∞).
    pub fn strain_response(&self, n: Vec2, e: Sym2) -> StrainResponse {
        let t = n.rot90();
        let en = e.apply(n);
        let (nen, ten) = (n.dot(&en), t.dot(&en));
        // F_β = Σ_α [X^G_αβ (n·E·n) n + 2 Y^G_αβ (t·E·n) t]; for β = i: α ∈ {i, j} → [11], [21].
        let xg = self.xg[0] + self.xg[2];
        let yg = self.yg[0] + self.yg[2];
        StrainResponse {
            force_i: n * (xg * nen) + t * (2.0 * yg * ten),
            torque_i: 2.0 * (self.yh[0] + self.yh[2]) * ten,
            torque_j: 2.0 * (self.yh[1] + self.yh[3]) * ten,
        }
    }

    /// In-plane part of the pair's stresslet S_i + S_j (3D-traceless convention, so the
    /// in-plane trace of its normal part is one third of the force dipole's).
    pub fn stresslet(&self, n: Vec2, v: &PairVelocity, e: Sym2) -> Sym2 {
        let t = n.rot90();
        let nn3 = Sym2::new(n.x * n.x - 1.0 / 3.0, n.x * n.y, n.y * n.y - 1.0 / 3.0);
        let nt = n.sym_outer(t) * 2.0; // n t + t n
        let en = e.apply(n);
        let (nen, ten) = (n.dot(&en), t.dot(&en));
        let u = [v.u_i, v.u_j];
        let w = [v.w_i, v.w_j];
        let (mut normal, mut tangential) = (0.0, 0.0);
        for al in 0..2 {
            for be in 0..2 {
                let k = idx(al, be);
                normal += -self.xg[k] * n.dot(&u[be]) + self.xm[k] * 1.5 * nen;
                tangential += -self.yg[k] * t.dot(&u[be]) - self.yh[k] * w[be] + self.ym[k] * ten;
            }
        }
        nn3 * normal + nt * tangential
    }

    /// Velocity-dependent force and torques −R·v on (i, j), for checks and the stress dipole.
    pub fn apply(&self, n: Vec2, v: &PairVelocity) -> [f64; 6] {
        let m = self.matrix(n);
        let x = [v.u_i.x, v.u_i.y, v.w_i, v.u_j.x, v.u_j.y, v.w_j];
        let mut out = [0.0; 6];
        for r in 0..6 {
            out[r] = -(0..6).map(|c| m[r][c] * x[c]).sum::<f64>();
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn squeeze_of_equal_spheres_is_one_over_four_h() {
        // Two unit spheres approaching at speed v: F = v/(4ĥ) to leading order (§3.1).
        for hhat in [1e-2, 1e-3, 1e-4] {
            let (c, l) = crate::coefficients(hhat, 0.0);
            let r = pair_resistance(1.0, 1.0, c, l);
            let n = Vec2::new(1.0, 0.0);
            let v = 1.0;
            let vel = PairVelocity {
                u_i: n * (v / 2.0),
                u_j: n * (-v / 2.0),
                ..Default::default()
            };
            let f = r.apply(n, &vel);
            // force on i pushes it away from j (−n) with magnitude v/(4ĥ)
            let expected = -v / (4.0 * hhat);
            assert!(
                (f[0] - expected).abs() <= 1e-12 * expected.abs(),
                "{} vs {expected}",
                f[0]
            );
            assert!((f[3] + f[0]).abs() <= 1e-12 * expected.abs());
        }
    }
}
