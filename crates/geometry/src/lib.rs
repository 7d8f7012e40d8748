//! Geometry shared by every physics crate: 2D vectors and tensors, particles, and the
//! geometry of an interacting pair (gap, normal from i to j). Knows nothing of boundaries,
//! forces or files. The project is 2D; vector types live in [`math`] so a port touches
//! one module.

pub mod math;
mod pair;
mod rng;

pub use math::{Mat2, Mat2Ext, Sym2, Vec2, Vec2Ext, ZERO};
pub use pair::PairGeometry;
pub use rng::SplitMix64;
