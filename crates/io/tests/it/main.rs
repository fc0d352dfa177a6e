//! Integration tests of `morphoseg-io`: one binary, one module per area.

// Test helpers unwrap: a failure there is a failed test, not a crash on user data.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod formats;
mod fuzz;
mod gltf;
mod malformed;
mod ply_reference;
mod shared_data;
