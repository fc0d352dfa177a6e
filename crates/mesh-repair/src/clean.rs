//! Telling, in one topology pass, that the local repair has nothing to do: the fast path that
//! lets a clean mesh pay next to nothing for `--repair auto`.

use morphoseg_mesh::Mesh;
use morphoseg_mesh::geometry::{component_volumes, weld_key};
use morphoseg_mesh::topology::{EdgeTable, analyze_with};
use rustc_hash::FxHashSet;

/// Below this share of `area^1.5` a closed component's volume is too near 0 for its sign to be
/// trusted here (the local repair's own sum decides it).
const VOLUME_MARGIN: f64 = 1e-6;

/// Whether the local repair without welding tolerance or hole filling would give `mesh` back
/// unchanged (same faces, same order, identity face map), and into how many edge-connected
/// components it falls. Sufficient conditions, all from one edge table: every vertex
/// referenced and at its own position, no degenerate or duplicate face, every edge with one
/// or two faces, one fan of faces around every vertex, neighbours consistently wound, and
/// every closed component of clearly positive volume (the repair turns inward ones outward).
/// `fill_holes` says whether holes would be filled (then a boundary is a change). `None`
/// means "not shown clean": the full repair runs and decides, so the answer is never wrong,
/// only sometimes slow.
pub(crate) fn clean_components(mesh: &Mesh, fill_holes: bool) -> Option<usize> {
    if mesh.validate().is_err() || mesh.faces.is_empty() {
        return None;
    }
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
    let mut seen = FxHashSet::default();
    seen.reserve(mesh.positions.len());
    if !mesh.positions.iter().all(|&p| seen.insert(weld_key(p))) {
        return None;
    }
    let (labels, count) = table.face_components();
    let mut closed = vec![true; count];
    let mut area = vec![0.0; count];
    for e in 0..table.len() {
        if let [side] = table.sides(e) {
            closed[labels[*side as usize / 3] as usize] = false;
        }
    }
    for (f, &label) in labels.iter().enumerate() {
        area[label as usize] += mesh.face_area(f);
    }
    let volumes = component_volumes(mesh, &labels, count);
    let outward = (0..count)
        .filter(|&c| closed[c])
        .all(|c| volumes[c] > VOLUME_MARGIN * area[c].powf(1.5));
    outward.then_some(count)
}

#[cfg(test)]
mod tests {
    use morphoseg_test_support::shapes;
    use proptest::prelude::*;

    use super::clean_components;
    use crate::local::{LocalLengths, repair};
    use morphoseg_mesh::Mesh;

    /// What the full local repair does with `mesh`: nothing?
    fn repair_changes_nothing(mesh: &Mesh) -> bool {
        repair(mesh, &LocalLengths::default())
            .is_ok_and(|r| r.provenance.is_identity() && r.mesh == *mesh)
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
