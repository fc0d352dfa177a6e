//! The one report schema of every command that runs the pipeline (`segment`, `run`, `repair`,
//! the stage commands, `index build`, `graph-watershed`) and of the Python package:
//!
//! ```json
//! {
//!   "command": "segment",
//!   "file": "figure.obj",
//!   "parameters": { "repair": "auto", "method": "rusinkiewicz", …, "regions": "auto" },
//!   "counts": { "faces": 3360, "regions": 4, … },
//!   "stages": { "load": { "status": "computed", "reason": "no_cache", "ms": 1.9 }, … },
//!   "cached_stages": [],
//!   "timings_ms": { "load": 1.9, …, "write": 0.4, "total": 21.0 },
//!   "warnings": [],
//!   "work": { "dir": "work", "files": 4, "bytes": 40273912 },
//!   …the command's own sections (`repair`, `region_stats`, `distances`, …)
//! }
//! ```
//!
//! `parameters` holds the effective parameters of the stages the command runs (flat keys, as
//! a pipeline file's `[segment]` table takes them); `stages` the status of each stage of the
//! table (`unused`, `given`, `cached`, `computed` with its reason) and the milliseconds it took;
//! `timings_ms` the same times by name plus `write` and `total`; `counts` plain numbers; `work`
//! (only with a work directory) the input's artifacts there after the command.

use std::time::Instant;

use serde::Serialize;

use crate::run::{Record, Run, WorkUsage, ms};
use crate::table::{PipelineParams, StageId};

/// A command's report.
#[derive(Clone, Debug, Default, Serialize)]
pub struct Report {
    /// The command (`segment`, `repair`, …).
    pub command: &'static str,
    /// The input, as given.
    pub file: String,
    /// The effective parameters of the stages the command runs (a flat object).
    pub parameters: serde_json::Value,
    /// Plain counts (`faces`, `regions`, …).
    pub counts: serde_json::Map<String, serde_json::Value>,
    /// Every stage's status and time, by name.
    pub stages: serde_json::Map<String, serde_json::Value>,
    /// The stages taken from the cache or the input (or not needed), up to the last one used.
    pub cached_stages: Vec<&'static str>,
    /// Milliseconds: every stage's, then `write` and `total`.
    pub timings_ms: serde_json::Map<String, serde_json::Value>,
    /// What the user should know that did not stop the command.
    pub warnings: Vec<String>,
    /// With a work directory: the input's artifacts there (their number and total size).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub work: Option<WorkUsage>,
    /// The command's own sections, flattened into the report.
    #[serde(flatten)]
    pub details: serde_json::Map<String, serde_json::Value>,
}

impl Report {
    /// The report of `command` over `run`, for the stages `stages` (their parameters).
    #[must_use]
    pub fn of_run(command: &'static str, run: &Run<'_>, stages: &[StageId]) -> Self {
        Self {
            command,
            file: run.source().path.display().to_string(),
            parameters: run.params().to_json_of(stages),
            counts: serde_json::Map::new(),
            stages: run.stage_records(),
            cached_stages: run.reused_stages(),
            timings_ms: run.timings(),
            warnings: run.warnings(),
            work: run.work_usage(),
            details: serde_json::Map::new(),
        }
    }

    /// The report of a command that runs no table stage (`graph-watershed` on an edge list):
    /// its own parameters and step times.
    #[must_use]
    pub fn of_steps(
        command: &'static str,
        file: String,
        params: &PipelineParams,
        stages: &[StageId],
    ) -> Self {
        Self {
            command,
            file,
            parameters: params.to_json_of(stages),
            ..Self::default()
        }
    }

    /// Records what happened to stage `id`, for a command that ran it by itself.
    pub fn record(&mut self, id: StageId, record: &Record) {
        self.stages.insert(
            id.name().to_owned(),
            serde_json::to_value(record).unwrap_or_default(),
        );
        self.timings_ms
            .insert(id.name().to_owned(), record.ms.into());
        self.cached_stages.retain(|name| *name != id.name());
    }

    /// Adds a count.
    pub fn count(&mut self, name: &str, value: impl Into<serde_json::Value>) {
        self.counts.insert(name.to_owned(), value.into());
    }

    /// Adds a section of the command's own.
    pub fn detail(&mut self, name: &str, value: impl Serialize) {
        self.details.insert(
            name.to_owned(),
            serde_json::to_value(value).unwrap_or_default(),
        );
    }

    /// Records a step's time (`write`, or a step of a command without a table).
    pub fn time(&mut self, name: &str, milliseconds: f64) {
        self.timings_ms.insert(name.to_owned(), milliseconds.into());
    }

    /// Records the time since `started` as `total`.
    pub fn finish(&mut self, started: Instant) {
        self.time("total", ms(started.elapsed()));
    }

    /// The report as pretty JSON.
    #[must_use]
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).unwrap_or_default()
    }
}
