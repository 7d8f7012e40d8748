//! Integration tests of the orchestrator library, one binary: the store (registration,
//! claims, leases, schema and lock errors), the aggregate views against hand-computed
//! numbers, and the scheduler with the fake engine.

mod aggregates;
mod common;
mod scheduler;
mod store;
