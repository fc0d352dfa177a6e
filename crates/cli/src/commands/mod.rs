//! One module per subcommand: its arguments and its `run`.

pub mod convert;
pub mod curvature;
pub mod eval;
pub mod graph;
pub mod graph_watershed;
pub mod info;
pub mod psb;
pub mod render;
pub mod run;
pub mod segment;
pub mod tree;
pub mod watershed;
