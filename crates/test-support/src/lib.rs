//! Test support for the morphoseg workspace: synthetic meshes with known geometry and the
//! locator of the shared test data. Dev-only.
//!
//! Every test tree and bench takes its fixtures from here, so a test mesh or the rule for
//! finding `../shared/testdata` is written once. Nothing but tests and benches depends on it.

pub mod data;
pub mod reference;
pub mod shapes;

pub use data::{repo_testdata, shared_testdata};
pub use reference::plain_edge_uses;

/// `work` run on a pool of `threads` threads: what determinism tests compare across counts.
///
/// # Panics
/// When the pool cannot be built.
pub fn on_threads<T: Send>(threads: usize, work: impl FnOnce() -> T + Send) -> T {
    match rayon::ThreadPoolBuilder::new().num_threads(threads).build() {
        Ok(pool) => pool.install(work),
        Err(e) => panic!("a pool of {threads} threads: {e}"),
    }
}
