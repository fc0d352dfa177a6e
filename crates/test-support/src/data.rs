//! Where test data lives: the repository's own `testdata/`, and the shared real meshes of
//! `../shared/testdata` (or `$MORPHOSEG_TESTDATA`), whose tests are ignored unless asked for.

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

/// `relative` under the shared test data. The tests that read it are `#[ignore]`d with the
/// reason "needs ../shared/testdata", so that `cargo test` counts them as not run rather than
/// passed; `cargo xtask test` runs them (with `--ignored`) when the folder is there and reports
/// its shared-data suite as not run when it is not.
///
/// # Panics
///
/// When the folder is missing: a test that was asked to run and cannot read its data fails,
/// saying where it looked.
#[must_use]
pub fn shared_testdata(relative: &str) -> PathBuf {
    let root = shared_root();
    assert!(
        root.is_dir(),
        "shared test data not found at {} (needed for {relative}; set MORPHOSEG_TESTDATA)",
        root.display()
    );
    root.join(relative)
}
