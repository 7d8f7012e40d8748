//! Integration tests of the report generator: one binary (see `autotests = false`).

mod common;
mod report_files;
mod snapshots;
