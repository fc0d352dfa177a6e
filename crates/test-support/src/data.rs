//! Where test data lives: the repository's own `testdata/`, and the shared real meshes of
//! `../shared/testdata` (or `$MORPHOSEG_TESTDATA`), which tests skip when they are absent.

use std::path::PathBuf;

/// `relative` under the repository's own `testdata/`.
#[must_use]
pub fn repo_testdata(relative: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../testdata")
        .join(relative)
}

/// The root of the shared test data: `$MORPHOSEG_TESTDATA`, else `../shared/testdata` beside
/// the repository.
#[must_use]
pub fn shared_root() -> PathBuf {
    std::env::var_os("MORPHOSEG_TESTDATA").map_or_else(
        || PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../../shared/testdata"),
        PathBuf::from,
    )
}

/// `relative` under the shared test data, when that folder is present; `None` (with a line on
/// stderr saying what is skipped) when it is not.
#[must_use]
pub fn shared_testdata(relative: &str) -> Option<PathBuf> {
    let root = shared_root();
    if root.is_dir() {
        Some(root.join(relative))
    } else {
        #[allow(clippy::print_stderr)] // the one place a skipped data test says so
        {
            eprintln!(
                "skipping: shared test data not found at {} (needed for {relative})",
                root.display()
            );
        }
        None
    }
}
