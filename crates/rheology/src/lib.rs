//! Rheology: stress by source, projection on the flow basis tensors, time averages with
//! block-averaged standard errors, and even/odd parts (Giusteri & Seto, J. Rheol. 62, 713
//! (2018); docs/physics.md §4–5). Knows nothing of how forces were computed.

mod average;
mod basis;

pub use average::{BlockAverage, Estimate};
pub use basis::{FlowBasis, Rheology, StressBySource, StressSource, even_odd};
