//! One module per subcommand: its arguments and its `run`.

pub mod batch;
pub mod convert;
pub mod curvature;
pub mod eval;
pub mod graph;
pub mod graph_watershed;
pub mod index;
pub mod info;
pub mod psb;
pub mod query;
pub mod render;
pub mod repair;
pub mod retrieval_eval;
pub mod run;
pub mod segment;
pub mod tree;
pub mod view;
pub mod watershed;

use std::path::Path;
use std::sync::Arc;

use anyhow::Result;
use morphoseg_artifact::MeshArtifact;
use morphoseg_pipeline::{PipelineParams, Report, Run, Stage, StageId, stage};

use crate::staged::Staged;

/// Writes the artifact of a stage command: `S`'s output with the mesh it refers to (as loaded,
/// and as repaired), so the next stage (and every per-face export) needs this one file.
pub fn write_stage_artifact<S: Stage>(
    staged: &mut Staged,
    run: &mut Run<'_>,
    path: &Path,
) -> Result<()> {
    let bytes = run.stage_artifact::<S>()?;
    staged.bytes(path, &bytes)
}

/// Warns (once per command) about every option that is set but has no effect with the others.
pub fn warn_ignored(params: &PipelineParams, global: crate::Global) {
    for line in params.ignored() {
        global.warn(&line);
    }
}

/// The mesh of a command's input: a mesh file, or an artifact that holds one.
pub fn input_mesh(path: &Path, warn: &(dyn Fn(&str) + Sync)) -> Result<Arc<MeshArtifact>> {
    let params = PipelineParams::default();
    Ok(Run::open(path, &params, None, warn)?.output::<stage::Load>()?)
}

/// The summary a stage command prints: the file, what stage `S` made of it, and the time of
/// every stage that ran (in table order).
pub fn stage_summary<S: Stage>(report: &Report, what: &str) -> String {
    let times: Vec<String> = StageId::ALL
        .iter()
        .filter(|id| {
            S::ID.with_ancestors().contains(id) && report.stages[id.name()]["status"] != "unused"
        })
        .map(|id| {
            format!(
                "{} {:.0} ms",
                id.name(),
                report.timings_ms[id.name()].as_f64().unwrap_or(0.0)
            )
        })
        .collect();
    format!("{}: {what} ({})", report.file, times.join(", "))
}

/// `1 minimum`, `2 minima`.
pub fn plural(n: usize, one: &str, many: &str) -> String {
    format!("{n} {}", if n == 1 { one } else { many })
}

/// `text` as it may be printed on a terminal: control characters (a forged index's paths may
/// hold escape sequences) written as escapes (`\u{1b}`), everything else as it is.
pub fn printable(text: &str) -> std::borrow::Cow<'_, str> {
    if text.chars().any(char::is_control) {
        text.chars()
            .map(|c| {
                if c.is_control() {
                    c.escape_default().to_string()
                } else {
                    c.to_string()
                }
            })
            .collect::<String>()
            .into()
    } else {
        text.into()
    }
}

#[cfg(test)]
mod tests {
    use super::printable;

    #[test]
    fn control_characters_are_printed_as_escapes() {
        assert_eq!(printable("scans/a.ply"), "scans/a.ply");
        assert_eq!(printable("é/\u{1b}[2Jx\n"), "é/\\u{1b}[2Jx\\n");
    }
}
