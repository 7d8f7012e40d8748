//! Deforming periodic cells and everything that depends on them: the imposed flow
//! (U∞ = Γ·x, E∞, Ω∞), Lees–Edwards (simple shear) and Kraynik–Reinelt (planar extension)
//! lattices, minimum images and an O(N) neighbour grid valid at every strain.
//!
//! Both cells are a lattice with basis H (columns L1, L2) that moves with the flow,
//! dH/dt = Γ·H, and is recombined into an equivalent basis when it gets too skewed
//! (a Lees–Edwards shift wrap, a Kraynik–Reinelt retrim). Knows nothing of contacts,
//! lubrication, stress or I/O.

mod cell;
mod grid;

pub use cell::{
    Boundary, KR_ANGLE, KR_HENCKY_PERIOD, KraynikReinelt, LeesEdwards, minimal_image, wrap,
};
pub use grid::{NeighbourGrid, PairImage};
