//! The mesh model of morphoseg: meshes, topology, graphs, trees, union-find, the spatial index,
//! face provenance, the geometry kernel and the plain data each stage hands the next. No IO.
//!
//! Every stage crate depends on this crate and on no other morphoseg crate, so the types that
//! cross a stage boundary live here ([`Mesh`], [`graph::EdgeWeightedGraph`],
//! [`curvature::CurvatureField`], [`graph::DualGraph`], [`thickness::Thickness`],
//! [`tree::Hierarchy`], [`tree::Segmentation`], [`descriptors::Descriptors`]): `watershed`
//! consumes a tree without linking `comptree`. Each has a `validate` that checks its invariants.
//!
//! It must not depend on any other morphoseg crate, nor on a file format, compression or
//! hashing crate, nor touch the file system or print: readers and writers are `morphoseg-io`'s,
//! the binary encodings `morphoseg-artifact`'s (through the `wincode` feature's derives).

pub mod curvature;
pub mod descriptors;
pub mod geometry;
pub mod graph;
pub mod locality;
pub mod mesh;
pub mod params;
pub mod provenance;
pub mod spatial;
pub mod sphere;
pub mod thickness;
pub mod topology;
pub mod tree;
pub mod union_find;

pub use mesh::{InvariantError, Mesh, check_len};

/// This crate's identity in cache keys (see [`implementation!`]).
pub const IMPLEMENTATION: &str = crate::implementation!();
