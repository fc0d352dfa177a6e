//! The morphoseg pipeline as a library: the stage table, parameters composed from the stages'
//! own declarations, the cached step, sources (files or meshes in memory), run records and the
//! one report schema.
//!
//! Build the parameters ([`PipelineParams`]: defaults, a pipeline file's `[segment]` table,
//! a flat JSON object, or command-line options through the `clap` feature), open a [`Run`] on
//! a mesh file, an artifact or an in-memory mesh with an optional work directory, and ask it
//! for any stage's output (`run.output::<stage::Cut>()`); [`Segmented`] resolves labels per
//! input face, [`Report`] says what ran. The command-line tool, `run` and `index` files, the
//! Python package and the workflow all go through this API.
//!
//! It owns no algorithm (every stage is its crate's function) and no terminal: it prints
//! nothing and returns [`Error`]s; where output files go and how they are staged is the front
//! end's affair (it reads inputs and writes only its own cache).

pub mod error;
pub mod graph_cut;
pub mod index;
pub mod info;
pub mod params;
pub mod report;
pub mod run;
pub mod segmented;
pub mod table;

#[cfg(feature = "clap")]
pub mod cli;

pub use error::{Error, ErrorKind, Result};
pub use params::{TableError, describe_value, field_names};
pub use report::Report;
pub use run::{
    Interrupt, Progress, Reason, Record, Run, Source, Stage, Status, Warn, WorkUsage, ms,
    refuse_misnamed_artifact,
};
pub use segmented::{RegionStats, Segmented};
pub use table::{
    OPTIONAL_ROWS, OptionalRow, PipelineParams, StageId, describe_segmentation, repair_mesh, stage,
};

/// The pipeline's own part of every stage's cache key (its compute functions are glue, but
/// they shape the outputs; see [`morphoseg_mesh::implementation!`]).
pub const IMPLEMENTATION: &str = morphoseg_mesh::implementation!();
