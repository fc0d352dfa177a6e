//! One module per subcommand: its arguments and its `run`.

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
pub mod watershed;

use std::path::Path;
use std::rc::Rc;

use anyhow::{Result, bail};
use clap::parser::ValueSource;
use morphoseg_artifact::{Bundle, MeshArtifact};

use crate::params::SegmentParams;
use crate::pipeline::{Run, Stage, stage};
use crate::staged::Staged;

/// For an artifact input, refuses options typed for a stage the artifact already holds: they
/// would not be used.
pub fn refuse_options_of_given_stages(run: &Run<'_>, matches: &clap::ArgMatches) -> Result<()> {
    let present: Vec<&str> = matches.ids().map(clap::Id::as_str).collect();
    for id in run.given() {
        for &key in id.param_keys() {
            if present.contains(&key) && matches.value_source(key) == Some(ValueSource::CommandLine)
            {
                bail!(
                    "{}: already holds {} (computed with its own parameters); --{} applies when \
                     the stage runs, so give the mesh instead",
                    run.source().path.display(),
                    id.name(),
                    key.replace('_', "-")
                );
            }
        }
    }
    Ok(())
}

/// Writes the artifact of a stage command: `S`'s output with the mesh it refers to (as loaded,
/// and as repaired), so the next stage (and every per-face export) needs this one file.
pub fn write_stage_artifact<S: Stage>(
    staged: &mut Staged,
    run: &mut Run<'_>,
    path: &Path,
) -> Result<()> {
    let mut bundle = Bundle::new();
    run.add_to::<stage::Load>(&mut bundle)?;
    run.add_to::<stage::Repair>(&mut bundle)?;
    run.add_to::<S>(&mut bundle)?;
    staged.bytes(path, &bundle.encode())
}

/// The mesh of a command's input: a mesh file, or an artifact that holds one.
pub fn input_mesh(path: &Path, warn: &dyn Fn(&str)) -> Result<Rc<MeshArtifact>> {
    let params = SegmentParams::default();
    Run::new(path, &params, None, warn)?.output::<stage::Load>()
}
