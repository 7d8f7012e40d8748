//! Rheology: stress by source, projection on the flow basis tensors, time averages with
//! block-averaged standard errors, the start of the steady state and the statistical
//! inefficiency of a time series, and even/odd parts (Giusteri & Seto, J. Rheol. 62, 713
//! (2018); docs/physics.md §4–5). Knows nothing of how forces were computed.

mod average;
mod basis;
pub mod steady;

pub use average::{BlockAverage, Estimate};
pub use basis::{FlowBasis, Rheology, StressBySource, StressSource, even_odd};
pub use steady::{Stationarity, mean_and_error, statistical_inefficiency};
