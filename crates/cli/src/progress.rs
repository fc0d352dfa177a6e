//! Progress bars: on stderr, only when it is a terminal and warnings are not silenced.

use std::io::IsTerminal;

use std::path::Path;
use std::time::Duration;

use indicatif::{ProgressBar, ProgressStyle};
use morphoseg_pipeline::StageId;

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

/// One line naming the stage a command is computing (`mesh.ply: curvature`), under the same
/// rules as [`bar`]; cleared when dropped, so the summary line that follows stands alone.
pub struct Stages {
    line: ProgressBar,
    file: String,
}

impl Stages {
    pub fn new(file: &Path, global: Global) -> Self {
        let line = if global.quiet || !std::io::stderr().is_terminal() {
            ProgressBar::hidden()
        } else {
            let line = ProgressBar::new_spinner();
            if let Ok(style) = ProgressStyle::with_template("{spinner} {msg} {elapsed}") {
                line.set_style(style);
            }
            line.enable_steady_tick(Duration::from_millis(120));
            line
        };
        let file = file.display().to_string();
        line.set_message(format!("{file}: reading"));
        Self { line, file }
    }

    /// Shows that `stage` is being computed (a [`morphoseg_pipeline::Progress`]).
    pub fn show(&self, stage: StageId) {
        self.doing(stage.name());
    }

    /// Shows what the command is doing now (`writing`).
    pub fn doing(&self, what: &str) {
        self.line.set_message(format!("{}: {what}", self.file));
    }

    /// Prints a warning without tearing the line.
    pub fn warn(&self, global: Global, message: &str) {
        self.line.suspend(|| global.warn(message));
    }
}

impl Drop for Stages {
    fn drop(&mut self) {
        self.line.finish_and_clear();
    }
}
