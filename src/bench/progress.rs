//! The progress bars of the bench's long steps (references, the sweep, scaling).

use indicatif::{ProgressBar, ProgressStyle};

/// A bar of `len` steps named `what`, with elapsed time and estimate.
pub(super) fn bar(len: u64, what: &str) -> ProgressBar {
    let bar = ProgressBar::new(len);
    let template = format!("{what} {{bar:40}} {{pos}}/{{len}} {{msg}} ({{elapsed}}, eta {{eta}})");
    bar.set_style(ProgressStyle::with_template(&template).unwrap_or_else(|_| ProgressStyle::default_bar()));
    bar
}
