//! Progress bars on stderr and the software name stamped into every file.

use indicatif::{ProgressBar, ProgressStyle};

/// The project's progress bar: rate and ETA on stderr.
pub fn progress_bar(len: u64, what: &str) -> ProgressBar {
    let bar = ProgressBar::new(len);
    bar.set_style(
        ProgressStyle::with_template("{msg:>16} [{bar:40}] {percent:>3}% {human_pos}/{human_len} {per_sec} ETA {eta}")
            .expect("static template")
            .progress_chars("=> "),
    );
    bar.set_message(what.to_string());
    bar
}

/// Name and version written into every file.
pub fn software() -> String {
    format!("slowlight {}", env!("CARGO_PKG_VERSION"))
}
