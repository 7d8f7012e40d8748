//! The β-dependent functions g of Jeffrey & Onishi (1984) and Jeffrey (1992), β = a_j/a_i,
//! and the regularised gap coefficients (c, L) of docs/physics.md §3.1.

/// Squeeze function g1XA(β) = 2β²/(1+β)³ (multiplies c).
pub fn g1xa(b: f64) -> f64 {
    2.0 * b * b / (1.0 + b).powi(3)
}
/// Shear function g2YA(β) = (4/15) β(2+β+2β²)/(1+β)³ (multiplies L).
pub fn g2ya(b: f64) -> f64 {
    (4.0 / 15.0) * b * (2.0 + b + 2.0 * b * b) / (1.0 + b).powi(3)
}
/// Translation–rotation function g2YB(β) = −(1/5) β(4+β)/(1+β)² (multiplies L).
pub fn g2yb(b: f64) -> f64 {
    -0.2 * b * (4.0 + b) / (1.0 + b).powi(2)
}
/// Rotation function g2YC(β) = (2/5) β/(1+β) (multiplies L).
pub fn g2yc(b: f64) -> f64 {
    0.4 * b / (1.0 + b)
}
/// Rotation coupling g4YC(β) = (4/5) β²/(1+β)⁴ (multiplies L).
pub fn g4yc(b: f64) -> f64 {
    0.8 * b * b / (1.0 + b).powi(4)
}
/// Stresslet from velocity, squeeze: g1XG(β) = 3β²/(1+β)³.
pub fn g1xg(b: f64) -> f64 {
    3.0 * b * b / (1.0 + b).powi(3)
}
/// Stresslet from velocity, shear: g2YG(β) = (1/10) β(4−β+7β²)/(1+β)³.
pub fn g2yg(b: f64) -> f64 {
    0.1 * b * (4.0 - b + 7.0 * b * b) / (1.0 + b).powi(3)
}
/// Stresslet from spin: g2YH(β) = (1/10) β(2−β)/(1+β)².
pub fn g2yh(b: f64) -> f64 {
    0.1 * b * (2.0 - b) / (1.0 + b).powi(2)
}
/// Stresslet from spin, coupling: g5YH(β) = (1/20) β²(1+7β)/(1+β)².
pub fn g5yh(b: f64) -> f64 {
    0.05 * b * b * (1.0 + 7.0 * b) / (1.0 + b).powi(2)
}
/// Stresslet from strain, squeeze: g1XM(β) = (6/5) β²/(1+β)³.
pub fn g1xm(b: f64) -> f64 {
    1.2 * b * b / (1.0 + b).powi(3)
}
/// Stresslet from strain, squeeze coupling: g4XM(β) = (6/5) β³/(1+β)³.
pub fn g4xm(b: f64) -> f64 {
    1.2 * b.powi(3) / (1.0 + b).powi(3)
}
/// Stresslet from strain, shear: g2YM(β) = (6/25) β(1−β+4β²)/(1+β)³.
pub fn g2ym(b: f64) -> f64 {
    0.24 * b * (1.0 - b + 4.0 * b * b) / (1.0 + b).powi(3)
}
/// Stresslet from strain, shear coupling: g5YM(β) = (3/50) β²(7−10β+7β²)/(1+β)³.
pub fn g5ym(b: f64) -> f64 {
    0.06 * b * b * (7.0 - 10.0 * b + 7.0 * b * b) / (1.0 + b).powi(3)
}

/// Regularised gap coefficients (c, L) for a reduced gap ĥ: c = 1/(ĥ + δ) and L = ln c
/// when c > 1, else 0 (docs/physics.md §3.1).
#[inline]
pub fn coefficients(reduced_gap: f64, delta: f64) -> (f64, f64) {
    let c = 1.0 / (reduced_gap + delta);
    (c, if c > 1.0 { c.ln() } else { 0.0 })
}
