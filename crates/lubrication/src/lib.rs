//! lubrication
