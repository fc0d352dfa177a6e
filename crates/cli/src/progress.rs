//! Progress bars: on stderr, only when it is a terminal and warnings are not silenced.

use std::io::IsTerminal;

use indicatif::{ProgressBar, ProgressStyle};

use crate::Global;

/// A bar over `len` steps, hidden when stderr is not a terminal or `--quiet` is set.
pub fn bar(len: u64, message: &'static str, global: Global) -> ProgressBar {
    if global.quiet || !std::io::stderr().is_terminal() {
        return ProgressBar::hidden();
    }
    let bar = ProgressBar::new(len).with_message(message);
    if let Ok(style) =
        ProgressStyle::with_template("{msg} [{bar:40}] {pos}/{len} {elapsed_precise} (eta {eta})")
    {
        bar.set_style(style.progress_chars("=> "));
    }
    bar
}
