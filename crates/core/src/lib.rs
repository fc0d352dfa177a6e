//! Mesh model, topology queries, mesh readers/writers, versioned stage artifacts and the shared
//! graph and union-find building blocks of morphoseg.
//!
//! `morphoseg-core` is the only crate every stage depends on. It owns the data types that cross
//! stage boundaries ([`Mesh`], [`graph::EdgeWeightedGraph`]) and the single place where they touch
//! the file system: [`io`] for mesh formats and [`artifact`] for stage artifacts.
//!
//! It must not depend on any stage crate, on `anyhow`, or on anything terminal-related (no
//! printing, no progress bars): errors are returned as typed values and reported by the CLI.

pub mod artifact;
pub mod graph;
pub mod io;
pub mod maps;
pub mod mesh;
pub mod provenance;
pub mod shapes;
pub mod spatial;
pub mod sphere;
pub mod topology;
pub mod tree;
pub mod union_find;

pub use mesh::{InvariantError, Mesh};
