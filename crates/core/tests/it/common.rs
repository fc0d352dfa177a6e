//! Helpers shared by the test modules: fixture paths, the shared test data, plain reference
//! counts.

use std::collections::BTreeMap;
use std::path::PathBuf;

use morphoseg_core::Mesh;

/// The repository's own `testdata/`.
pub fn testdata(relative: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../testdata")
        .join(relative)
}

/// `../shared/testdata` (or `$MORPHOSEG_TESTDATA`), when present.
pub fn shared(relative: &str) -> Option<PathBuf> {
    let root = std::env::var_os("MORPHOSEG_TESTDATA").map_or_else(
        || PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../../shared/testdata"),
        PathBuf::from,
    );
    if root.is_dir() {
        Some(root.join(relative))
    } else {
        eprintln!("skipping: shared test data not found at {}", root.display());
        None
    }
}

/// Uses of each undirected edge, counted naively from the face list (the reference for the
/// edge table's boundary and non-manifold counts).
pub fn plain_edge_uses(mesh: &Mesh) -> BTreeMap<(u32, u32), usize> {
    let mut uses = BTreeMap::new();
    for f in &mesh.faces {
        for s in 0..3 {
            let (a, b) = (f[s], f[(s + 1) % 3]);
            if a != b {
                *uses.entry((a.min(b), a.max(b))).or_insert(0) += 1;
            }
        }
    }
    uses
}

pub use morphoseg_core::shapes::tetrahedron;
