//! Content-based retrieval over described meshes.
//!
//! - [`encode`]: descriptors quantised for the index: every histogram bin `h` is stored as the
//!   byte `round(255·√h)`, so one byte per bin keeps small bins distinguishable, and the
//!   distance between two histograms is the L1 distance of their square roots (a Hellinger-type
//!   distance) computed on the bytes directly;
//! - [`distance`]: per-part distances, the EGI compared under the four proper axis flips, the
//!   weighted object distance and the region-set distance (an optimal one-to-one assignment of
//!   query regions to object regions, weighted by area);
//! - [`bounds`]: sketches of the object rows whose distances bound the first pass's from
//!   below, so that [`search_bounded`] scores only the rows that can be candidates;
//! - [`index`]: building and extending an index (its three artifact sections) and searching it,
//!   reading region blocks only for the candidates;
//! - [`metrics`]: the Princeton Shape Benchmark's NN, FT, ST, E and DCG;
//! - [`evaluation`]: retrieval scores of a labelled collection (whole objects and fragments),
//!   the fit of the distance weights and its 5-fold cross-validation;
//! - [`sections`]: the index file's sections as data (the artifact container stores them);
//! - [`fragments`]: the fragments retrieval is measured with (region sets, planar breaks,
//!   partial scans), each drawn from a seed.
//!
//! This crate depends on `morphoseg-mesh` only; it reads no files (a search asks its caller for
//! the region blocks it needs) and prints nothing.

pub mod bounds;
pub mod distance;
pub mod encode;
pub mod evaluation;
pub mod fragments;
pub mod index;
pub mod metrics;
pub mod sections;

pub use bounds::RowBounds;
pub use distance::Weights;
pub use index::{Hit, IndexBuilder, Mode, ModeWeights, Query, SearchError, search, search_bounded};
