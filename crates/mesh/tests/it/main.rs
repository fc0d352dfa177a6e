//! Integration tests of `morphoseg-mesh`: one binary, one module per area.

// Test helpers unwrap: a failure there is a failed test, not a crash on user data.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod geometry;
mod locality;
mod topology;
