//! rheology
