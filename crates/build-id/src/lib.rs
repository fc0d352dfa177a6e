//! Build-time identity of a morphoseg crate: a digest of its source files, so cache keys change
//! whenever a stage's code does. A build-dependency only.
//!
//! A crate's `build.rs` calls [`emit_source_digest`]; the crate then reads
//! `env!("MORPHOSEG_SOURCE_DIGEST")` (16 hex digits) into its `IMPLEMENTATION` constant, which
//! the pipeline puts into the cache key of every stage that runs its code. Nobody bumps a
//! version by hand: any change to a file under `src/` (or the manifest) changes the digest.
//!
//! It depends on nothing and does nothing at run time.

use std::fs;
use std::io::Write;
use std::path::{Path, PathBuf};

/// FNV-1a, 64 bits: small and stable across Rust versions and platforms (std's hashers are
/// not), which is all a change detector needs.
struct Fnv(u64);

impl Fnv {
    fn new() -> Self {
        Self(0xcbf2_9ce4_8422_2325)
    }

    fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.0 ^= u64::from(b);
            self.0 = self.0.wrapping_mul(0x0000_0100_0000_01b3);
        }
    }
}

/// Every file below `dir`, sorted by path (xtask's tidy walks the sources with it too).
#[must_use]
pub fn files_below(dir: &Path) -> Vec<PathBuf> {
    let mut files = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(dir) = stack.pop() {
        let Ok(entries) = fs::read_dir(&dir) else {
            continue;
        };
        for entry in entries.filter_map(Result::ok) {
            let path = entry.path();
            if path.is_dir() {
                stack.push(path);
            } else {
                files.push(path);
            }
        }
    }
    files.sort();
    files
}

/// The digest of the calling crate's `Cargo.toml` and every file under its `src/`, as 16 hex
/// digits (paths relative to the crate, so the checkout's location does not matter).
#[must_use]
pub fn source_digest(crate_dir: &Path) -> String {
    let mut hash = Fnv::new();
    let mut files = vec![crate_dir.join("Cargo.toml")];
    files.extend(files_below(&crate_dir.join("src")));
    for file in files {
        let relative = file.strip_prefix(crate_dir).unwrap_or(&file);
        hash.write(relative.to_string_lossy().as_bytes());
        hash.write(&[0]);
        hash.write(&fs::read(&file).unwrap_or_default());
        hash.write(&[0]);
    }
    format!("{:016x}", hash.0)
}

/// For `build.rs`: sets `MORPHOSEG_SOURCE_DIGEST` for the crate being built and asks Cargo to
/// rerun the script when its sources change.
pub fn emit_source_digest() {
    let dir = PathBuf::from(std::env::var_os("CARGO_MANIFEST_DIR").unwrap_or_default());
    let digest = source_digest(&dir);
    let mut out = std::io::stdout().lock();
    // A build script talks to Cargo through its standard output; a failed write is Cargo's
    // problem to report.
    let _ = writeln!(out, "cargo::rerun-if-changed=src");
    let _ = writeln!(out, "cargo::rerun-if-changed=Cargo.toml");
    let _ = writeln!(out, "cargo::rustc-env=MORPHOSEG_SOURCE_DIGEST={digest}");
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_changed_source_file_changes_the_digest() {
        let dir = std::env::temp_dir().join(format!("morphoseg-build-id-{}", std::process::id()));
        let src = dir.join("src");
        fs::create_dir_all(&src).unwrap();
        fs::write(dir.join("Cargo.toml"), "[package]\n").unwrap();
        fs::write(src.join("lib.rs"), "//! a\n").unwrap();
        let before = source_digest(&dir);
        assert_eq!(source_digest(&dir), before, "stable");
        fs::write(src.join("lib.rs"), "//! b\n").unwrap();
        let after = source_digest(&dir);
        fs::remove_dir_all(&dir).unwrap();
        assert_ne!(before, after);
        assert_eq!(before.len(), 16);
    }
}
