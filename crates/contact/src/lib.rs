//! Spring–dashpot contacts (Luding, Granular Matter 10, 235 (2008); Mari et al.,
//! J. Rheol. 58, 1693 (2014)): normal and tangential springs, the four friction laws,
//! the tangential stretch state and the contact virial (docs/physics.md §3.2, §4).
//!
//! The dashpot has the structure of the lubrication resistance with frozen coefficients and
//! is assembled by the caller from [`dashpot_coefficients`]. Knows nothing of lubrication,
//! the boundary in use or the solver.

mod friction;
mod spring;

pub use friction::{
    Coulomb, FrictionLaw, Frictionless, InfinitelyFrictional, Ratchet, STICK_THRESHOLD,
};
pub use spring::{
    ContactParams, ContactState, SpringForce, coulomb_cap, dashpot_coefficients, spring_force,
};
