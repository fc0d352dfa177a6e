//! Progress bars: on stderr, only when it is a terminal and warnings are not silenced.

use std::io::IsTerminal;

use std::path::Path;
use std::time::Duration;

use indicatif::{ProgressBar, ProgressStyle};
use morphoseg_pipeline::{PipelineParams, Run, StageId};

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
/// rules as [`bar`]; runs opened through it report to it. Cleared by [`Stages::done`] or when
/// dropped, so the summary line that follows stands alone.
pub struct Stages {
    line: ProgressBar,
    file: String,
    show: Box<dyn Fn(StageId) + Send + Sync>,
    warn: Box<dyn Fn(&str) + Send + Sync>,
}

/// A spinning line with `message` and the time spent, for work that reports no steps, under
/// the same rules as [`bar`].
pub fn spinner(message: String, global: Global) -> ProgressBar {
    if global.quiet || !std::io::stderr().is_terminal() {
        return ProgressBar::hidden();
    }
    let line = ProgressBar::new_spinner().with_message(message);
    if let Ok(style) = ProgressStyle::with_template("{spinner} {msg} {elapsed}") {
        line.set_style(style);
    }
    line.enable_steady_tick(Duration::from_millis(120));
    line
}

impl Stages {
    pub fn new(file: &Path, global: Global) -> Self {
        let line = spinner(String::new(), global);
        let file = file.display().to_string();
        line.set_message(format!("{file}: reading"));
        let show = {
            let (line, file) = (line.clone(), file.clone());
            Box::new(move |stage: StageId| line.set_message(format!("{file}: {}", stage.name())))
        };
        let warn = {
            let line = line.clone();
            Box::new(move |message: &str| line.suspend(|| global.warn(message)))
        };
        Self {
            line,
            file,
            show,
            warn,
        }
    }

    /// A run of `path` (see [`Run::open`]) that shows each stage it computes on this line and
    /// prints its warnings without tearing it.
    pub fn open<'a>(
        &'a self,
        path: &'a Path,
        params: &'a PipelineParams,
        work: Option<&Path>,
    ) -> morphoseg_pipeline::Result<Run<'a>> {
        let mut run = Run::open(path, params, work, &*self.warn)?;
        run.set_progress(&*self.show);
        Ok(run)
    }

    /// Shows that `stage` is being computed.
    pub fn show(&self, stage: StageId) {
        (self.show)(stage);
    }

    /// An observer of the repair's steps (for `morphoseg_mesh_repair::observing_steps`) that
    /// shows each on this line.
    pub fn repair_steps(&self) -> impl Fn(&str) + 'static {
        let (line, file) = (self.line.clone(), self.file.clone());
        move |step: &str| line.set_message(format!("{file}: repair: {step}"))
    }

    /// Shows what the command is doing now (`writing`).
    pub fn doing(&self, what: &str) {
        self.line.set_message(format!("{}: {what}", self.file));
    }

    /// Prints a warning without tearing the line.
    pub fn warn(&self, message: &str) {
        (self.warn)(message);
    }

    /// Clears the line: the work is done and the summary comes next.
    pub fn done(&self) {
        self.line.finish_and_clear();
    }
}

impl Drop for Stages {
    fn drop(&mut self) {
        self.line.finish_and_clear();
    }
}
