//! Block-sparse symmetric positive definite systems, as the resistance matrix of a
//! suspension is: one 3×3 block per unknown triple and per coupled pair of triples.
//!
//! [`Solver`] holds the block pattern (built once per list of coupled pairs), assembles
//! values into it without allocation, factorises it (faer's symbolic analysis, the
//! numeric factorisation of [`supernodal`] over the elimination tree, with the same bits
//! on any thread count) and solves with the factor. It knows nothing of particles: its
//! input is the list of coupled block pairs and the blocks' values.

mod solver;
mod supernodal;

pub use solver::{DOF, Solver};
