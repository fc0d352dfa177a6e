//! The pipeline's one error type: a one-line message that names the file and the problem, and
//! a kind that front ends map (the CLI prints the message and exits 1; the Python package
//! raises `ValueError`, `OSError`, …).

use std::path::Path;

/// What kind of problem an [`Error`] is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ErrorKind {
    /// A parameter outside its rule, an unknown key, or options that do not go together.
    Parameters,
    /// The operating system refused: a missing file, a permission, a full disk.
    Io,
    /// The input is not what was asked for: a malformed mesh file, an artifact without the
    /// section needed or damaged, parts that do not fit together.
    Input,
    /// A stage refused the mesh (a non-manifold edge, no surface to repair, …).
    Stage,
    /// The front end asked the run to stop (Ctrl-C in Python), between two stages.
    Interrupted,
}

/// A failure of the pipeline, with its message already in the user's terms.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("{message}")]
pub struct Error {
    /// What kind of problem.
    pub kind: ErrorKind,
    /// One line: the file, what, why.
    pub message: String,
}

/// The pipeline's results.
pub type Result<T, E = Error> = std::result::Result<T, E>;

impl Error {
    /// An error of `kind` saying `message`.
    pub fn new(kind: ErrorKind, message: impl Into<String>) -> Self {
        Self {
            kind,
            message: message.into(),
        }
    }

    /// A parameter problem.
    pub fn parameters(message: impl Into<String>) -> Self {
        Self::new(ErrorKind::Parameters, message)
    }

    /// An input problem.
    pub fn input(message: impl Into<String>) -> Self {
        Self::new(ErrorKind::Input, message)
    }

    /// Stage `stage` failed on the file at `path`.
    pub fn stage(path: &Path, stage: &str, error: impl std::fmt::Display) -> Self {
        Self::new(
            ErrorKind::Stage,
            format!("{}: {stage}: {error}", path.display()),
        )
    }

    /// The operating system refused `what` (`cannot read x.off`).
    pub fn io(what: impl std::fmt::Display, error: &std::io::Error) -> Self {
        Self::new(ErrorKind::Io, format!("{what}: {error}"))
    }

    /// The same error with `context: ` in front of its message.
    #[must_use]
    pub fn context(self, context: impl std::fmt::Display) -> Self {
        Self {
            kind: self.kind,
            message: format!("{context}: {}", self.message),
        }
    }
}

impl From<morphoseg_io::MeshIoError> for Error {
    fn from(error: morphoseg_io::MeshIoError) -> Self {
        let kind = if matches!(error.kind, morphoseg_io::FormatError::Io(_)) {
            ErrorKind::Io
        } else {
            ErrorKind::Input
        };
        Self::new(kind, error.to_string())
    }
}

impl From<morphoseg_artifact::ArtifactFileError> for Error {
    fn from(error: morphoseg_artifact::ArtifactFileError) -> Self {
        let kind = if matches!(error.kind, morphoseg_artifact::ArtifactError::Io(_)) {
            ErrorKind::Io
        } else {
            ErrorKind::Input
        };
        Self::new(kind, error.to_string())
    }
}

impl From<morphoseg_artifact::ArtifactError> for Error {
    fn from(error: morphoseg_artifact::ArtifactError) -> Self {
        Self::input(error.to_string())
    }
}
