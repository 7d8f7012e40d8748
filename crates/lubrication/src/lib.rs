//! Pairwise lubrication: the leading singular resistance functions of two unequal spheres
//! (Jeffrey & Onishi, J. Fluid Mech. 139, 261 (1984); Jeffrey, Phys. Fluids A 4, 16 (1992)),
//! regularised as in Ball & Melrose, Physica A 247, 444 (1997), restricted to in-plane
//! translation and z-spin (docs/physics.md §3.1). Also serves the contact dashpot, which has the
//! same structure with the coefficients frozen at their contact values.
//!
//! Knows nothing about boundaries or the global matrix format: the caller hands in the
//! radii, the normal n from i to j and the two coefficients (c, L).

mod functions;
mod resistance;

pub use functions::{
    coefficients, g1xa, g1xg, g1xm, g2ya, g2yb, g2yc, g2yg, g2yh, g2ym, g4xm, g4yc, g5yh, g5ym,
};
pub use resistance::{PairResistance, PairVelocity, StrainResponse, pair_resistance};
