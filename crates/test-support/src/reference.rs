//! Plain, obviously correct counts that fast paths are compared with.

use std::collections::BTreeMap;

use morphoseg_mesh::Mesh;

/// Uses of each undirected edge, counted naively from the face list (the reference for the
/// edge table's boundary and non-manifold counts).
#[must_use]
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
