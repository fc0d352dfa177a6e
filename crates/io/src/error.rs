//! The typed errors of mesh reading and writing; every one names the file.

use std::fmt;
use std::path::PathBuf;

/// Where in a file something went wrong.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Location {
    /// 1-based line of a text file.
    Line(usize),
    /// Byte offset into a binary file.
    Byte(u64),
}

impl fmt::Display for Location {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Line(line) => write!(f, "line {line}"),
            Self::Byte(offset) => write!(f, "byte {offset}"),
        }
    }
}

/// A mesh file that could not be read or written, with the file's path.
#[derive(Debug, thiserror::Error)]
#[error("{}: {kind}", path.display())]
pub struct MeshIoError {
    /// The file.
    pub path: PathBuf,
    /// What is wrong with it.
    pub kind: FormatError,
}

/// What is wrong with a mesh file. Element numbers are 0-based, lines 1-based.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum FormatError {
    /// The operating system refused (missing file, permissions, full disk).
    #[error("{0}")]
    Io(String),
    /// The file has no bytes.
    #[error("file is empty")]
    Empty,
    /// A gzip-compressed file does not decompress.
    #[error("gzip: {0}")]
    Gzip(String),
    /// Neither the extension nor the content tells the format.
    #[error("unknown mesh format: {0} (supported: .obj, .ply, .off, .stl)")]
    UnknownFormat(String),
    /// A line or header does not follow the format's grammar.
    #[error("{at}: {message}")]
    Syntax {
        /// Where.
        at: Location,
        /// What was expected.
        message: String,
    },
    /// A token that should be a number is not one.
    #[error("{at}: invalid number {token:?}")]
    InvalidNumber {
        /// Where.
        at: Location,
        /// The token, lossily decoded.
        token: String,
    },
    /// Bytes that should be text are not valid UTF-8.
    #[error("{at}: not valid UTF-8 text where data was expected")]
    NotUtf8 {
        /// Where.
        at: Location,
    },
    /// A coordinate is NaN or infinite.
    #[error("vertex {vertex} ({at}): non-finite coordinate {value}")]
    NonFiniteCoordinate {
        /// Vertex number.
        vertex: usize,
        /// The value.
        value: f64,
        /// Where.
        at: Location,
    },
    /// A face refers to a vertex that does not exist (negative, zero in OBJ, or too large).
    #[error("face {}{}: vertex index {index} out of range (the file has {vertex_count} vertices)", face + 1, at.map(|a| format!(" ({a})")).unwrap_or_default())]
    IndexOutOfRange {
        /// Face (polygon) number in the file, 0-based (messages count from 1).
        face: usize,
        /// The index as written in the file.
        index: i64,
        /// Number of vertices in the file.
        vertex_count: usize,
        /// Where, when known.
        at: Option<Location>,
    },
    /// A face with fewer than three vertices.
    #[error("face {} ({at}): {count} vertices, a face needs at least 3", face + 1)]
    TooFewVertices {
        /// Face (polygon) number.
        face: usize,
        /// Its vertex count.
        count: usize,
        /// Where.
        at: Location,
    },
    /// A header promises more elements than the rest of the file can hold (checked before
    /// anything is allocated).
    #[error(
        "header declares {count} {element} elements, needing at least {needed} bytes, but only {available} bytes follow"
    )]
    CountExceedsFile {
        /// Element name (`vertex`, `face`, `triangle`, ...).
        element: String,
        /// Declared count.
        count: u64,
        /// Minimum bytes they need.
        needed: u64,
        /// Bytes left in the file.
        available: u64,
    },
    /// The file ends inside an element.
    #[error("truncated: file ends inside {element} {index} ({at})")]
    Truncated {
        /// Element name.
        element: String,
        /// Element number.
        index: u64,
        /// Where the file ended.
        at: Location,
    },
    /// The general PLY parser (`ply-rs-bw`) refused the body; its message names the line.
    #[error("{0}")]
    Parser(String),
    /// Valid in the format, but not something morphoseg reads.
    #[error("unsupported: {0}")]
    Unsupported(String),
    /// More vertices than 32-bit indices can address.
    #[error("{0} vertices: more than 32-bit indices can address")]
    TooManyVertices(u64),
    /// The reader found neither vertices nor faces: not a mesh of this format.
    #[error("no vertices and no faces in this {format} file: {found}")]
    NoMesh {
        /// The format it was read as.
        format: &'static str,
        /// What the file holds instead, in words.
        found: String,
    },
}

impl FormatError {
    /// Attaches the file path.
    #[must_use]
    pub fn at_path(self, path: impl Into<PathBuf>) -> MeshIoError {
        MeshIoError {
            path: path.into(),
            kind: self,
        }
    }
}

impl From<std::io::Error> for FormatError {
    fn from(error: std::io::Error) -> Self {
        Self::Io(error.to_string())
    }
}

/// Result of a format parser, before the path is attached.
pub type FormatResult<T> = Result<T, FormatError>;
