//! Puts the digest of this crate's sources into `IMPLEMENTATION`, the crate's part of every
//! cache key that its code computes (see `morphoseg-build-id`).

fn main() {
    morphoseg_build_id::emit_source_digest();
}
