//! Text output of `oddflow results` and `oddflow status`: result tables as an aligned
//! table, CSV or JSON ([`render`]), the end-of-run summary ([`campaign_summary`]) and the
//! status report ([`status`]).

mod mirror;
mod status;
mod status_json;
mod summary;
mod table;
#[cfg(test)]
mod tests;

pub use mirror::{MIN_SEEDS_TO_COMPARE, MIN_WINDOW_TO_COMPARE};
pub use status::{builds_list, eta_seconds, new_build_warning, status, status_with_lease};
pub use status_json::{campaign_summary_json, status_json};
pub use summary::{campaign_summary, summary};
pub use table::{Format, render};
