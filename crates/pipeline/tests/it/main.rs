//! Integration tests of `morphoseg-pipeline`: one binary, one module per area.

// Test helpers unwrap: a failure there is a failed test, not a crash on user data.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod cut;
mod keys;
mod library;
