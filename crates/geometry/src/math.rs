//! 2D vectors and general 2×2 matrices are nalgebra's fixed-size types behind aliases
//! (as rapier and parry keep theirs), with the few operations the physics adds in
//! [`Vec2Ext`] and [`Mat2Ext`]; each is written out component by component, in the order
//! the engine has always evaluated it, so results are the same bits as before. The
//! symmetric tensor [`Sym2`] (three components, the stress and strain-rate tensors) has
//! no nalgebra counterpart and stays a small struct of its own.

use serde::{Deserialize, Serialize};
use std::ops::{Add, AddAssign, Mul, Sub};

/// A 2D vector (nalgebra's `Vector2<f64>`; fields `x`, `y`).
pub type Vec2 = nalgebra::Vector2<f64>;

/// A general 2×2 matrix (nalgebra's `Matrix2<f64>`; `Mat2::new` takes the entries row by
/// row, fields `m11`, `m12`, `m21`, `m22`).
pub type Mat2 = nalgebra::Matrix2<f64>;

/// The zero vector.
pub const ZERO: Vec2 = Vec2::new(0.0, 0.0);

/// Operations on [`Vec2`] beyond nalgebra's (`dot(&b)`, `perp(&b)` = x b_y − y b_x,
/// `norm`, `norm_squared`).
pub trait Vec2Ext {
    /// The vector turned by +90°: (−y, x).
    fn rot90(self) -> Vec2;
    /// The symmetric part of the outer product, (a b + b a)/2.
    fn sym_outer(self, b: Vec2) -> Sym2;
}

impl Vec2Ext for Vec2 {
    #[inline]
    fn rot90(self) -> Vec2 {
        Vec2::new(-self.y, self.x)
    }
    #[inline]
    fn sym_outer(self, b: Vec2) -> Sym2 {
        Sym2::new(
            self.x * b.x,
            0.5 * (self.x * b.y + self.y * b.x),
            self.y * b.y,
        )
    }
}

/// A vector in the x-y plane.
/// A symmetric in-plane tensor (xx, xy, yy).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Sym2 {
    /// xx component.
    pub xx: f64,
    /// xy = yx component.
    pub xy: f64,
    /// yy component.
    pub yy: f64,
}

impl Sym2 {
    /// The zero tensor.
    pub const ZERO: Sym2 = Sym2 {
        xx: 0.0,
        xy: 0.0,
        yy: 0.0,
    };
    /// The identity.
    pub const IDENTITY: Sym2 = Sym2 {
        xx: 1.0,
        xy: 0.0,
        yy: 1.0,
    };
    /// Builds a tensor.
    #[inline]
    pub const fn new(xx: f64, xy: f64, yy: f64) -> Self {
        Sym2 { xx, xy, yy }
    }
    /// Double contraction A:B.
    #[inline]
    pub fn ddot(self, o: Sym2) -> f64 {
        self.xx * o.xx + 2.0 * self.xy * o.xy + self.yy * o.yy
    }
    /// A·v.
    #[inline]
    pub fn apply(self, v: Vec2) -> Vec2 {
        Vec2::new(self.xx * v.x + self.xy * v.y, self.xy * v.x + self.yy * v.y)
    }
    /// Trace.
    #[inline]
    pub fn trace(self) -> f64 {
        self.xx + self.yy
    }
}

impl Add for Sym2 {
    type Output = Sym2;
    #[inline]
    fn add(self, o: Sym2) -> Sym2 {
        Sym2::new(self.xx + o.xx, self.xy + o.xy, self.yy + o.yy)
    }
}
impl Sub for Sym2 {
    type Output = Sym2;
    #[inline]
    fn sub(self, o: Sym2) -> Sym2 {
        Sym2::new(self.xx - o.xx, self.xy - o.xy, self.yy - o.yy)
    }
}
impl Mul<f64> for Sym2 {
    type Output = Sym2;
    #[inline]
    fn mul(self, s: f64) -> Sym2 {
        Sym2::new(self.xx * s, self.xy * s, self.yy * s)
    }
}
impl AddAssign for Sym2 {
    #[inline]
    fn add_assign(&mut self, o: Sym2) {
        self.xx += o.xx;
        self.xy += o.xy;
        self.yy += o.yy;
    }
}

/// Operations on [`Mat2`], written out component by component.
pub trait Mat2Ext {
    /// The matrix with columns `c0`, `c1`.
    fn from_cols(c0: Vec2, c1: Vec2) -> Mat2;
    /// First column.
    fn col0(self) -> Vec2;
    /// Second column.
    fn col1(self) -> Vec2;
    /// The product with a vector (nalgebra's own `apply` maps entries in place).
    fn mul_vec(self, v: Vec2) -> Vec2;
    /// The determinant.
    fn det(self) -> f64;
    /// The inverse (no check for a singular matrix).
    fn inv(self) -> Mat2;
    /// The product `self · o`.
    fn compose(self, o: Mat2) -> Mat2;
    /// The symmetric part.
    fn sym(self) -> Sym2;
    /// The spin (c − b)/2 of the antisymmetric part.
    fn spin(self) -> f64;
}

impl Mat2Ext for Mat2 {
    #[inline]
    fn from_cols(c0: Vec2, c1: Vec2) -> Mat2 {
        Mat2::new(c0.x, c1.x, c0.y, c1.y)
    }
    #[inline]
    fn col0(self) -> Vec2 {
        Vec2::new(self.m11, self.m21)
    }
    #[inline]
    fn col1(self) -> Vec2 {
        Vec2::new(self.m12, self.m22)
    }
    #[inline]
    fn mul_vec(self, v: Vec2) -> Vec2 {
        Vec2::new(
            self.m11 * v.x + self.m12 * v.y,
            self.m21 * v.x + self.m22 * v.y,
        )
    }
    #[inline]
    fn det(self) -> f64 {
        self.m11 * self.m22 - self.m12 * self.m21
    }
    #[inline]
    fn inv(self) -> Mat2 {
        let inv = 1.0 / self.det();
        Mat2::new(
            self.m22 * inv,
            -self.m12 * inv,
            -self.m21 * inv,
            self.m11 * inv,
        )
    }
    #[inline]
    fn compose(self, o: Mat2) -> Mat2 {
        Mat2::new(
            self.m11 * o.m11 + self.m12 * o.m21,
            self.m11 * o.m12 + self.m12 * o.m22,
            self.m21 * o.m11 + self.m22 * o.m21,
            self.m21 * o.m12 + self.m22 * o.m22,
        )
    }
    #[inline]
    fn sym(self) -> Sym2 {
        Sym2::new(self.m11, 0.5 * (self.m12 + self.m21), self.m22)
    }
    #[inline]
    fn spin(self) -> f64 {
        0.5 * (self.m21 - self.m12)
    }
}
