//! One module per subcommand: its arguments and its `run`.

pub mod convert;
pub mod curvature;
pub mod graph;
pub mod info;
