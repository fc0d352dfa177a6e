//! Command-line options derived from the stage table (the `clap` feature): a command accepts
//! exactly the options of the stages it runs.
//!
//! [`StageOptions<S>`] are the options of stage `S` and of every stage before it (walked from
//! the table's parents at run time), so a stage command cannot forget an ancestor nor accept an
//! option of a later stage. [`GraphOptions`] are those of the tree and the cut on a plain graph:
//! no thickness stage there, so its switch (`--merge-thickness`) is refused.

use std::fmt;
use std::marker::PhantomData;

use clap::parser::ValueSource;

use crate::error::{Error, Result};
use crate::run::{Run, Stage};
use crate::table::{OPTIONAL_ROWS, PipelineParams, StageId, augment_stage, stage_from_matches};

/// Adds the options of `stages` to `command`; the switches of optional rows in `absent` are
/// hidden (and refused when given, by [`params_from`]).
fn augment(command: clap::Command, stages: &[StageId], absent: &[StageId]) -> clap::Command {
    let mut command = stages
        .iter()
        .fold(command, |command, &id| augment_stage(id, command));
    for row in OPTIONAL_ROWS.iter().filter(|row| absent.contains(&row.id)) {
        if stages
            .iter()
            .any(|id| id.param_keys().contains(&row.switch))
        {
            command = command.mut_arg(row.switch, |arg| arg.hide(true));
        }
    }
    command
}

/// The parameters of `stages` read from `matches` (every other stage at its defaults; each
/// optional row in `absent` off).
fn params_from(
    matches: &clap::ArgMatches,
    stages: &[StageId],
    absent: &[StageId],
) -> Result<PipelineParams, clap::Error> {
    let mut params = PipelineParams::default();
    for &id in stages {
        stage_from_matches(id, matches, &mut params)?;
    }
    for row in OPTIONAL_ROWS.iter().filter(|row| absent.contains(&row.id)) {
        if stages
            .iter()
            .any(|id| id.param_keys().contains(&row.switch))
        {
            if matches.value_source(row.switch) == Some(ValueSource::CommandLine) {
                return Err(clap::Error::raw(
                    clap::error::ErrorKind::UnknownArgument,
                    format!(
                        "unexpected argument '--{}': this command has no {} stage\n",
                        row.switch.replace('_', "-"),
                        row.id.name()
                    ),
                ));
            }
            (row.off)(&mut params);
        }
    }
    Ok(params)
}

/// The options of stage `S` and of every stage before it.
pub struct StageOptions<S> {
    /// The parameters given (the stages after `S` at their defaults).
    pub params: PipelineParams,
    stage: PhantomData<fn() -> S>,
}

impl<S: Stage> StageOptions<S> {
    /// The stages whose options these are: `S` and its ancestors, in table order.
    #[must_use]
    pub fn stages() -> Vec<StageId> {
        S::ID.with_ancestors()
    }
}

impl<S> fmt::Debug for StageOptions<S> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("StageOptions")
            .field("params", &self.params)
            .finish()
    }
}

impl<S: Stage> clap::Args for StageOptions<S> {
    fn augment_args(command: clap::Command) -> clap::Command {
        augment(command, &Self::stages(), &[])
    }

    fn augment_args_for_update(command: clap::Command) -> clap::Command {
        Self::augment_args(command)
    }
}

impl<S: Stage> clap::FromArgMatches for StageOptions<S> {
    fn from_arg_matches(matches: &clap::ArgMatches) -> Result<Self, clap::Error> {
        Ok(Self {
            params: params_from(matches, &Self::stages(), &[])?,
            stage: PhantomData,
        })
    }

    fn update_from_arg_matches(&mut self, matches: &clap::ArgMatches) -> Result<(), clap::Error> {
        *self = Self::from_arg_matches(matches)?;
        Ok(())
    }
}

/// The options of the component tree and the cut on a plain graph (no mesh, so no thickness).
#[derive(Debug)]
pub struct GraphOptions {
    /// The parameters given (the tree's and the cut's).
    pub params: PipelineParams,
}

impl GraphOptions {
    /// The stages whose options these are.
    pub const STAGES: &'static [StageId] = crate::graph_cut::GRAPH_STAGES;
    /// The optional rows a plain graph cannot provide.
    const ABSENT: &'static [StageId] = &[StageId::Thickness];
}

impl clap::Args for GraphOptions {
    fn augment_args(command: clap::Command) -> clap::Command {
        augment(command, Self::STAGES, Self::ABSENT)
    }

    fn augment_args_for_update(command: clap::Command) -> clap::Command {
        Self::augment_args(command)
    }
}

impl clap::FromArgMatches for GraphOptions {
    fn from_arg_matches(matches: &clap::ArgMatches) -> Result<Self, clap::Error> {
        Ok(Self {
            params: params_from(matches, Self::STAGES, Self::ABSENT)?,
        })
    }

    fn update_from_arg_matches(&mut self, matches: &clap::ArgMatches) -> Result<(), clap::Error> {
        *self = Self::from_arg_matches(matches)?;
        Ok(())
    }
}

/// For an artifact input, refuses options typed for a stage the artifact already holds: they
/// would not be used.
pub fn refuse_options_of_given_stages(run: &Run<'_>, matches: &clap::ArgMatches) -> Result<()> {
    let present: Vec<&str> = matches.ids().map(clap::Id::as_str).collect();
    for id in run.given() {
        for &key in id.param_keys() {
            if present.contains(&key) && matches.value_source(key) == Some(ValueSource::CommandLine)
            {
                return Err(Error::parameters(format!(
                    "{}: already holds {} (computed with its own parameters); --{} applies when \
                     the stage runs, so give the mesh instead",
                    run.source().path.display(),
                    id.name(),
                    key.replace('_', "-")
                )));
            }
        }
    }
    Ok(())
}
