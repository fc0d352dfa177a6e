//! Telling, in one topology pass, that the local repair has nothing to do: the fast path that
//! lets a clean mesh pay next to nothing for `--repair auto`.

use morphoseg_mesh::Mesh;
use morphoseg_mesh::geometry::{component_areas_and_volumes, weld_key};
use morphoseg_mesh::topology::{ByVertex, DEGENERATE_AREA_FRACTION, EdgeTable, analyze_with};
use morphoseg_mesh::union_find::UnionFind;
use rayon::prelude::*;
use rustc_hash::{FxBuildHasher, FxHashSet};
use std::hash::BuildHasher;

/// Below this share of `area^1.5` a closed component's volume is too near 0 for its sign to be
/// trusted here (the local repair's own sum decides it).
const VOLUME_MARGIN: f64 = 1e-6;

/// Whether the local repair without welding tolerance or hole filling would give `mesh` back
/// unchanged (same faces, same order, identity face map), and into how many edge-connected
/// components it falls. Sufficient conditions: every vertex referenced and at its own
/// position, no degenerate or duplicate face, every edge with one or two faces, one fan of
/// faces around every vertex, neighbours consistently wound, and every closed component of
/// clearly positive volume (the repair turns inward ones outward). A closed mesh is checked
/// on its vertex links ([`closed_manifold_components`]), anything else on an edge table.
/// `fill_holes` says whether holes would be filled (then a boundary is a change). `None`
/// means "not shown clean": the full repair runs and decides, so the answer is never wrong,
/// only sometimes slow.
pub(crate) fn clean_components(mesh: &Mesh, fill_holes: bool) -> Option<usize> {
    if mesh.validate().is_err() || mesh.faces.is_empty() {
        return None;
    }
    let (components, distinct) = rayon::join(
        || closed_manifold_components(mesh).or_else(|| table_components(mesh, fill_holes)),
        || positions_distinct(&mesh.positions),
    );
    let Components {
        labels,
        count,
        closed,
    } = components?;
    if !distinct {
        return None;
    }
    let label = |f: usize| if labels.is_empty() { 0 } else { labels[f] };
    let sums = component_areas_and_volumes(mesh, label, count);
    // A face with a repeated corner has area 0, so this also rules those out.
    let threshold = DEGENERATE_AREA_FRACTION * mesh.diagonal_squared();
    let outward = (0..count)
        .filter(|&c| closed[c])
        .all(|c| sums.volumes[c] > VOLUME_MARGIN * sums.areas[c].powf(1.5));
    (sums.smallest_face > threshold && outward).then_some(count)
}

/// Whether no two vertices share a position (as the weld compares them: `-0` is `0`). The
/// positions' hashes are sorted and compared in parallel; only when two hashes are equal (two
/// equal positions, or a collision) does a set of the positions themselves decide.
fn positions_distinct(positions: &[[f64; 3]]) -> bool {
    let mut hashes: Vec<u64> = positions
        .par_iter()
        .map(|&p| FxBuildHasher.hash_one(weld_key(p)))
        .collect();
    hashes.par_sort_unstable();
    if hashes.par_windows(2).all(|w| w[0] != w[1]) {
        return true;
    }
    drop(hashes);
    let mut seen = FxHashSet::default();
    seen.reserve(positions.len());
    positions.iter().all(|&p| seen.insert(weld_key(p)))
}

/// The edge-connected components of a mesh shown free of topological defects, and which of
/// them are closed.
struct Components {
    /// Each face's component; may be empty when there is one.
    labels: Vec<u32>,
    count: usize,
    closed: Vec<bool>,
}

/// The general check, on an edge table: any mesh, open or closed (see [`clean_components`]).
fn table_components(mesh: &Mesh, fill_holes: bool) -> Option<Components> {
    let table = EdgeTable::new(mesh);
    let topology = analyze_with(mesh, &table);
    let defects = topology.nonmanifold_edges
        + topology.nonmanifold_vertices
        + topology.degenerate_faces
        + topology.duplicate_faces
        + topology.unreferenced_vertices
        + topology.inconsistent_edges;
    if defects > 0 || (fill_holes && topology.boundary_edges > 0) {
        return None;
    }
    let (labels, count) = table.face_components();
    let mut closed = vec![true; count];
    for e in 0..table.len() {
        if let [side] = table.sides(e) {
            closed[labels[*side as usize / 3] as usize] = false;
        }
    }
    Some(Components {
        labels,
        count,
        closed,
    })
}

/// The fast check for the common case, a closed mesh, on the link of each vertex instead of
/// an edge table. Each face `(u, v, w)` gives `u` the link edge `v → w` (and likewise `v` and
/// `w`). The mesh is a closed, consistently wound 2-manifold exactly when every vertex's link
/// edges form one cycle through distinct vertices: a side `u → v` is used once when `v` heads
/// one link edge of `u`, its reverse `v → u` once when `v` ends one, and the cycle is the single
/// fan. A cycle of at least three also rules out a face repeated with either winding.
/// Everything is local to one vertex, so the check runs in parallel over the vertices, on
/// memory grouped by vertex. `Some` when it passes; `None` leaves the decision to
/// [`table_components`]. Degenerate faces are [`clean_components`]' to rule out.
fn closed_manifold_components(mesh: &Mesh) -> Option<Components> {
    let faces = &mesh.faces;
    let vertex_count = mesh.positions.len();

    // The link edges of each vertex, `(tail << 32) | head`.
    let links = ByVertex::new(faces, vertex_count, |_, [a, b, c]| {
        [(a, b, c), (b, c, a), (c, a, b)]
            .map(|(u, v, w)| Some((u, (u64::from(v) << 32) | u64::from(w))))
    });
    let one_cycles = links.chunks().into_par_iter().all(|vertices| {
        let mut link = Vec::new();
        vertices.into_iter().all(|u| {
            links.group(u, &mut link);
            is_one_cycle(&link)
        })
    });
    drop(links);
    if !one_cycles {
        return None;
    }

    // One fan around every vertex: vertex-connected is edge-connected.
    let mut sets = UnionFind::new(vertex_count);
    for &[a, b, c] in faces {
        sets.union(a, b);
        sets.union(a, c);
    }
    let (vertex_labels, count) = sets.labels();
    let labels = if count == 1 {
        Vec::new()
    } else {
        faces
            .par_iter()
            .map(|face| vertex_labels[face[0] as usize])
            .collect()
    };
    Some(Components {
        labels,
        count,
        closed: vec![true; count],
    })
}

/// The tail and head of a link edge `(tail << 32) | head`.
fn tail(edge: u64) -> u32 {
    (edge >> 32) as u32
}
fn head(edge: u64) -> u32 {
    edge as u32
}

/// Links up to this long are checked by scanning; longer ones are sorted first, so that a
/// vertex of degree 3,000 (a fan of slivers) costs `d log d`, not `d²`.
const SCANNED_LINK: usize = 32;

/// Whether one vertex's link edges form a single cycle through distinct vertices (at least
/// three: see [`closed_manifold_components`]).
fn is_one_cycle(edges: &[u64]) -> bool {
    if edges.len() < 3 {
        return false;
    }
    if edges.len() <= SCANNED_LINK {
        let distinct = |key: fn(u64) -> u32| {
            edges
                .iter()
                .enumerate()
                .all(|(i, &e)| edges[..i].iter().all(|&d| key(d) != key(e)))
        };
        return distinct(tail)
            && distinct(head)
            && walks_once(edges, |v| edges.iter().copied().find(|&e| tail(e) == v));
    }
    let mut by_tail = edges.to_vec();
    by_tail.sort_unstable();
    let mut heads: Vec<u32> = edges.iter().map(|&e| head(e)).collect();
    heads.sort_unstable();
    by_tail.windows(2).all(|w| tail(w[0]) != tail(w[1]))
        && heads.windows(2).all(|w| w[0] != w[1])
        && walks_once(edges, |v| {
            by_tail
                .binary_search_by_key(&v, |&e| tail(e))
                .ok()
                .map(|i| by_tail[i])
        })
}

/// With distinct tails and heads, following each edge to the one leaving its head (`leaving`)
/// is a walk on a cycle: back at the first edge after exactly `len` steps, or not one.
fn walks_once(edges: &[u64], leaving: impl Fn(u32) -> Option<u64>) -> bool {
    let mut at = edges[0];
    for step in 1..=edges.len() {
        let Some(next) = leaving(head(at)) else {
            return false; // a side without its reverse
        };
        at = next;
        if at == edges[0] {
            return step == edges.len();
        }
    }
    false
}

#[cfg(test)]
mod tests {
    use morphoseg_test_support::shapes;
    use proptest::prelude::*;

    use super::{clean_components, closed_manifold_components, table_components};
    use crate::local::{LocalLengths, repair};
    use morphoseg_mesh::Mesh;
    use morphoseg_mesh::topology::DEGENERATE_AREA_FRACTION;

    /// What the full local repair does with `mesh`: nothing?
    fn repair_changes_nothing(mesh: &Mesh) -> bool {
        repair(mesh, &LocalLengths::default())
            .is_ok_and(|r| r.provenance.is_identity() && r.mesh == *mesh)
    }

    /// The fast closed-mesh check, with the degenerate faces ruled out as
    /// [`clean_components`] rules them out (the edge table counts them as defects).
    fn fast(mesh: &Mesh) -> Option<usize> {
        let threshold = DEGENERATE_AREA_FRACTION * mesh.diagonal_squared();
        let nondegenerate = (0..mesh.faces.len()).all(|f| mesh.face_area(f) > threshold);
        closed_manifold_components(mesh)
            .filter(|_| nondegenerate)
            .map(|c| c.count)
    }

    #[test]
    fn vertex_links_tell_closed_manifolds_from_near_misses() {
        let tet = shapes::tetrahedron();
        assert_eq!(fast(&tet), Some(1));
        assert_eq!(fast(&shapes::torus(1.0, 0.3, 12, 8)), Some(1));
        // Two tetrahedra sharing vertex 0: two fans there.
        let mut bowtie = tet.clone();
        bowtie
            .positions
            .extend(tet.positions[1..].iter().map(|p| [-p[0], -p[1], -p[2]]));
        bowtie.faces.extend(
            tet.faces
                .iter()
                .map(|f| f.map(|v| if v == 0 { 0 } else { v + 3 })),
        );
        assert_eq!(table_components(&bowtie, false).map(|c| c.count), None);
        assert_eq!(fast(&bowtie), None);
        // One triangle twice, once each way: closed and every link a cycle, of two.
        let pillow = Mesh {
            positions: tet.positions[..3].to_vec(),
            faces: vec![[0, 1, 2], [0, 2, 1]],
        };
        assert_eq!(fast(&pillow), None);
        let mut reversed = tet.clone();
        reversed.faces[0].swap(1, 2);
        assert_eq!(fast(&reversed), None);
        let mut open = tet.clone();
        open.faces.pop();
        assert_eq!(fast(&open), None);
        // Two apexes of degree 40 (past the scanned links): sorted links decide alike.
        let rim = 40u32;
        let mut bipyramid = Mesh {
            positions: vec![[0.0, 0.0, 1.0], [0.0, 0.0, -1.0]],
            faces: Vec::new(),
        };
        for i in 0..rim {
            let angle = f64::from(i) * std::f64::consts::TAU / f64::from(rim);
            bipyramid.positions.push([angle.cos(), angle.sin(), 0.0]);
            let (a, b) = (2 + i, 2 + (i + 1) % rim);
            bipyramid.faces.push([0, a, b]);
            bipyramid.faces.push([1, b, a]);
        }
        assert_eq!(fast(&bipyramid), Some(1));
        let mut flipped = bipyramid.clone();
        flipped.faces[10].swap(1, 2);
        assert_eq!(fast(&flipped), None);
        let mut pinched = bipyramid.clone();
        pinched.faces[10][0] = 1; // apex 1 on a face of apex 0's fan: a repeated side
        assert_eq!(fast(&pinched), None);
        assert_eq!(table_components(&open, false).map(|c| c.count), Some(1));
    }

    /// A closed mesh whose links are all single cycles but with one face squashed flat (a
    /// corner moved to the midpoint of the opposite side): the link check passes and the area
    /// test must still say "not clean".
    #[test]
    fn a_flat_face_with_distinct_corners_is_not_clean() {
        let mut mesh = shapes::icosphere(3);
        let [a, b, c] = mesh.faces[10];
        let (pa, pb) = (mesh.positions[a as usize], mesh.positions[b as usize]);
        mesh.positions[c as usize] = std::array::from_fn(|k| 0.5 * (pa[k] + pb[k]));
        assert_eq!(
            closed_manifold_components(&mesh).map(|c| c.count),
            Some(1),
            "the links still pass"
        );
        assert_eq!(clean_components(&mesh, false), None);
        assert!(!repair_changes_nothing(&mesh));
    }

    /// Past one range of faces (81,920, numbered as by subdivision, checked at four threads):
    /// clean, two copies make two components, and one face flipped deep in the second range
    /// or one vertex's fan pinched is seen.
    #[test]
    fn large_meshes_are_checked_across_ranges() {
        let sphere = shapes::benchmark_icosphere(6);
        let mut two = sphere.clone();
        let base = sphere.positions.len() as u32;
        two.positions
            .extend(sphere.positions.iter().map(|p| [p[0] + 5.0, p[1], p[2]]));
        two.faces
            .extend(sphere.faces.iter().map(|f| f.map(|v| v + base)));
        let mut flipped = sphere.clone();
        flipped.faces[60_000].swap(1, 2);
        let mut pinched = sphere.clone();
        let far = pinched.faces[70_000][0];
        pinched.faces[100][0] = far;
        morphoseg_test_support::on_threads(4, || {
            assert_eq!(fast(&sphere), Some(1));
            assert_eq!(clean_components(&sphere, false), Some(1));
            assert_eq!(clean_components(&two, false), Some(2));
            assert_eq!(fast(&flipped), None);
            assert_eq!(fast(&pinched), None);
            assert_eq!(clean_components(&pinched, false), None);
        });
    }

    #[test]
    fn clean_shapes_are_recognised_and_defects_are_not() {
        let tet = shapes::tetrahedron();
        let mut two = tet.clone();
        two.positions
            .extend(tet.positions.iter().map(|p| [p[0] + 5.0, p[1], p[2]]));
        two.faces.extend(tet.faces.iter().map(|f| f.map(|v| v + 4)));
        let mut open = shapes::icosphere(2);
        open.faces.remove(7);
        for (mesh, components) in [
            (shapes::icosphere(3), 1),
            (shapes::torus(1.0, 0.3, 24, 12), 1),
            (two, 2),
            (open.clone(), 1),
        ] {
            assert_eq!(clean_components(&mesh, false), Some(components));
            assert!(repair_changes_nothing(&mesh));
        }
        assert_eq!(clean_components(&open, true), None, "a hole to fill");
        let inward = Mesh {
            faces: tet.faces.iter().map(|&[a, b, c]| [a, c, b]).collect(),
            ..tet.clone()
        };
        let mut doubled = tet.clone();
        doubled.positions.push(tet.positions[0]);
        let mut unreferenced = tet.clone();
        unreferenced.positions.push([9.0, 9.0, 9.0]);
        let mut flipped = shapes::icosphere(1);
        flipped.faces[3].swap(1, 2);
        for mesh in [inward, doubled, unreferenced, flipped] {
            assert_eq!(clean_components(&mesh, false), None);
        }
    }

    /// Meshes near clean ones: a small icosphere and a tetrahedron (clean), then up to three
    /// faces dropped, flipped, repeated or squashed, a position repeated or a vertex left
    /// unreferenced: about one in five cases is clean, the rest are a defect or two away.
    fn near_clean() -> impl Strategy<Value = Mesh> {
        (
            proptest::collection::vec((0usize..84, 0u8..4), 0..3),
            any::<bool>(),
            any::<bool>(),
        )
            .prop_map(|(edits, repeat_position, unreferenced)| {
                let mut mesh = shapes::icosphere(1);
                let tet = shapes::tetrahedron();
                let base = mesh.positions.len() as u32;
                mesh.positions
                    .extend(tet.positions.iter().map(|p| [p[0] + 3.0, p[1], p[2]]));
                mesh.faces
                    .extend(tet.faces.iter().map(|f| f.map(|v| v + base)));
                let mut dropped = vec![false; mesh.faces.len()];
                let mut added = Vec::new();
                for (f, what) in edits {
                    let face = mesh.faces[f];
                    match what {
                        0 => dropped[f] = true,
                        1 => mesh.faces[f] = [face[0], face[2], face[1]],
                        2 => added.push(face),
                        _ => mesh.faces[f] = [face[0], face[0], face[1]],
                    }
                }
                let mut kept: Vec<[u32; 3]> = mesh
                    .faces
                    .iter()
                    .zip(&dropped)
                    .filter(|&(_, d)| !d)
                    .map(|(f, _)| *f)
                    .collect();
                kept.extend(added);
                mesh.faces = kept;
                if repeat_position {
                    mesh.positions.push(mesh.positions[0]);
                }
                if unreferenced {
                    mesh.positions.push([7.0, 7.0, 7.0]);
                }
                mesh
            })
    }

    proptest! {
        /// On a closed mesh the vertex links decide as the edge table does; on any other they
        /// leave the decision to it.
        #[test]
        fn vertex_links_agree_with_the_edge_table(mesh in near_clean()) {
            prop_assume!(mesh.validate().is_ok());
            let table = table_components(&mesh, false);
            let closed_and_clean = table
                .as_ref()
                .filter(|c| c.closed.iter().all(|&closed| closed))
                .map(|c| c.count);
            prop_assert_eq!(fast(&mesh), closed_and_clean);
        }

        /// The fast path never says "clean" where the full repair would change something.
        #[test]
        fn clean_means_the_local_repair_changes_nothing(mesh in near_clean()) {
            let clean = clean_components(&mesh, false).is_some();
            let unchanged = repair_changes_nothing(&mesh);
            prop_assert!(!clean || unchanged, "called clean, but the repair changes it");
            // And the check is not vacuous: a mesh the repair leaves alone, with every
            // position its own and every vertex used, is recognised.
            let distinct = mesh.positions.len() == 46;
            prop_assert!(!(unchanged && distinct) || clean, "clean but not recognised");
        }
    }
}
