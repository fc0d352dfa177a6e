//! What a repaired mesh must be: every edge used by exactly two faces in opposite directions, one
//! fan of faces per vertex, positive volume per closed component. Checked after welding
//! coincident positions, so two copies of a point count as one (position-manifold).

use morphoseg_mesh::Mesh;
use morphoseg_mesh::topology;
use morphoseg_mesh::topology::TopologyReport;

use crate::weld::weld;

/// The manifold checks of a mesh.
#[derive(Clone, Debug, PartialEq)]
pub struct ManifoldCheck {
    /// Counts of `morphoseg info` after welding bit-identical positions.
    pub topology: TopologyReport,
    /// Signed volume (positive when faces point outward), summed over components.
    pub volume: f64,
    /// The smallest signed volume of a component (`None` without faces).
    pub smallest_component_volume: Option<f64>,
}

impl ManifoldCheck {
    /// Closed, 2-manifold, consistently oriented, with positive volume (a cavity is a component
    /// of negative volume inside another, so components are not checked one by one).
    #[must_use]
    pub fn is_closed_manifold(&self) -> bool {
        let t = &self.topology;
        t.faces > 0
            && t.closed
            && t.manifold
            && t.oriented
            && t.degenerate_faces == 0
            && t.duplicate_faces == 0
            && self.volume > 0.0
    }
}

/// Checks `mesh` (which must be valid).
#[must_use]
pub fn check_manifold(mesh: &Mesh) -> ManifoldCheck {
    let map = weld(&mesh.positions, 0.0);
    let welded = Mesh {
        positions: mesh.positions.clone(),
        faces: mesh
            .faces
            .iter()
            .map(|f| f.map(|v| map[v as usize]))
            .collect(),
    };
    let mut topology = topology::analyze(&welded);
    // Vertices that only duplicated a position are not "unreferenced" defects of the surface.
    topology.unreferenced_vertices = topology.unreferenced_vertices.saturating_sub(
        map.iter()
            .enumerate()
            .filter(|&(v, &m)| m as usize != v)
            .count(),
    );
    let volumes = component_volumes(&welded);
    ManifoldCheck {
        topology,
        volume: volumes.iter().sum(),
        smallest_component_volume: volumes.iter().copied().reduce(f64::min),
    }
}

/// Signed volume of every edge-connected component (divergence theorem, about the first
/// vertex of the mesh to keep the sums well conditioned).
pub fn component_volumes(mesh: &Mesh) -> Vec<f64> {
    let (labels, count) = topology::EdgeTable::new(mesh).face_components();
    morphoseg_mesh::geometry::component_volumes(mesh, &labels, count)
}

#[cfg(test)]
mod tests {
    use super::*;
    use morphoseg_test_support::shapes;

    #[test]
    fn a_tetrahedron_is_a_closed_manifold_and_its_inside_out_twin_is_not() {
        let tet = shapes::tetrahedron();
        let check = check_manifold(&tet);
        assert!(check.is_closed_manifold(), "{check:?}");
        assert!((check.volume - 1.0 / 6.0).abs() < 1e-12);
        let mut flipped = tet.clone();
        for f in &mut flipped.faces {
            f.swap(1, 2);
        }
        assert!(!check_manifold(&flipped).is_closed_manifold());
        let mut open = tet;
        open.faces.pop();
        assert!(!check_manifold(&open).is_closed_manifold());
    }

    #[test]
    fn coincident_positions_count_as_one_vertex() {
        // Two tetrahedra touching at one point through separate vertex copies: manifold by
        // index, not by position.
        let mut mesh = shapes::tetrahedron();
        let offset = mesh.positions.len() as u32;
        for p in shapes::tetrahedron().positions {
            mesh.positions.push([-p[0], -p[1], -p[2]]);
        }
        for f in shapes::tetrahedron().faces {
            mesh.faces.push(f.map(|v| v + offset));
        }
        let check = check_manifold(&mesh);
        assert_eq!(check.topology.nonmanifold_vertices, 1, "{check:?}");
        assert!(!check.is_closed_manifold());
    }
}
