//! The dual (vertex per face) graph of a triangle mesh, weighted by a curvature map per mesh
//! edge.
//!
//! Node `i` is face `i`; every mesh edge shared by exactly two faces becomes one graph edge,
//! which remembers its mesh edge. Boundary edges give no graph edge; a non-manifold edge (three
//! or more faces) is an error, since a dual edge would have to pick two of its faces. The weight
//! of the edge over mesh edge `(a, b)` is `map(L·(kmax[a] + kmax[b]) / 2, L·(kmin[a] + kmin[b]) / 2)`
//! with `L` the mesh's characteristic length (so weights do not change when the mesh is scaled).
//!
//! A pure function of a mesh, a curvature field and parameters: no IO, no other stage crate
//! (the curvature field is the model's type, whoever computed it). The curvature maps ([`maps`])
//! live here: the edge map is this stage's choice.

pub mod maps;

use crate::maps::{CurvatureMap, characteristic_length_of_area};
use morphoseg_mesh::Mesh;
use morphoseg_mesh::checked_number;
use morphoseg_mesh::curvature::CurvatureField;
use morphoseg_mesh::geometry::dihedral_fold;
use morphoseg_mesh::graph::DualGraph;
use morphoseg_mesh::graph::EdgeWeightedGraph;
use morphoseg_mesh::params::StageParams;
use morphoseg_mesh::topology::EdgeTable;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

checked_number! {
    /// Passes of one-ring curvature averaging.
    SmoothPasses(u32, wide i64) = 2;
    |v| (0..=100).contains(&v), "an integer from 0 to 100"
}

checked_number! {
    /// Weight of the sharp-crease term.
    SharpWeight(f64, wide f64) = 0.5;
    |v| v.is_finite() && (0.0..=100.0).contains(&v), "a number from 0 to 100"
}

pub use morphoseg_mesh::geometry::SHARP_FOLD;

checked_number! {
    /// Weight of the concave dihedral term.
    DihedralWeight(f64, wide f64) = 0.5;
    |v| v.is_finite() && (0.0..=100.0).contains(&v), "a number from 0 to 100"
}

/// Parameters of the dual-graph stage ([`dual_graph`]): the edge map. The defaults are those
/// measured on the Princeton benchmark subset (README).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "clap", derive(clap::Args))]
#[serde(default, deny_unknown_fields)]
pub struct GraphParams {
    /// Edge map: h, k, d, hinv, m, si, c, or on the minimal curvature k2inv, negk2, negk2c.
    #[cfg_attr(feature = "clap", arg(long, default_value_t = CurvatureMap::ConcaveMinimal))]
    pub map: CurvatureMap,
    /// Passes of one-ring curvature averaging before the edge average (0–100).
    #[cfg_attr(feature = "clap", arg(long, value_name = "N", default_value_t))]
    pub smooth: SmoothPasses,
    /// Weight of the concave dihedral term W·(1 − cos θ) on valley edges (0 turns it off).
    #[cfg_attr(feature = "clap", arg(long, value_name = "W", default_value_t))]
    pub dihedral: DihedralWeight,
    /// Weight of the sharp-crease term W·(1 − cos θ) on edges where the faces meet at more
    /// than 30°, convex or concave: the creases of machined parts (0 turns it off).
    #[cfg_attr(feature = "clap", arg(long, value_name = "W", default_value_t))]
    pub sharp: SharpWeight,
}

impl Default for GraphParams {
    fn default() -> Self {
        Self {
            map: CurvatureMap::ConcaveMinimal,
            smooth: SmoothPasses::default(),
            dihedral: DihedralWeight::default(),
            sharp: SharpWeight::default(),
        }
    }
}

impl GraphParams {
    /// `map` alone: no smoothing and no dihedral term.
    #[must_use]
    pub fn plain(map: CurvatureMap) -> Self {
        Self {
            map,
            smooth: SmoothPasses(0),
            dihedral: DihedralWeight(0.0),
            sharp: SharpWeight(0.0),
        }
    }
}

impl StageParams for GraphParams {
    fn label(&self) -> Option<String> {
        let sharp = if self.sharp.get() == 0.0 {
            String::new()
        } else {
            format!(" sharp={}", self.sharp)
        };
        Some(format!(
            "map {} smooth={} dihedral={}{sharp}",
            self.map, self.smooth, self.dihedral
        ))
    }
}

/// Why a dual graph cannot be built.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum DualGraphError {
    /// The mesh breaks a structural invariant.
    #[error("invalid mesh: {0}")]
    InvalidMesh(#[from] morphoseg_mesh::InvariantError),
    /// The curvature field is not the mesh's.
    #[error("curvature field has {found} vertices, the mesh {expected}")]
    FieldMismatch {
        /// Mesh vertices.
        expected: usize,
        /// Field vertices.
        found: usize,
    },
    /// Some edges have three or more faces.
    #[error(
        "{count} non-manifold edge(s), the first between vertices {} and {} with {faces} faces; \
         repair the mesh first (split or remove the extra faces)",
        first[0], first[1]
    )]
    NonManifoldEdges {
        /// Number of non-manifold edges.
        count: usize,
        /// The first one, as `[a, b]` with `a < b`.
        first: [u32; 2],
        /// How many face sides use it.
        faces: usize,
    },
}

/// `passes` rounds of replacing each vertex's curvatures by the mean over it and its one-ring.
fn smooth(table: &EdgeTable, kmax: &[f64], kmin: &[f64], passes: u32) -> (Vec<f64>, Vec<f64>) {
    let (mut a, mut b) = (kmax.to_vec(), kmin.to_vec());
    for _ in 0..passes {
        let (mut sum_a, mut sum_b, mut count) = (a.clone(), b.clone(), vec![1.0f64; a.len()]);
        for &[x, y] in &table.edges {
            let (x, y) = (x as usize, y as usize);
            sum_a[x] += a[y];
            sum_a[y] += a[x];
            sum_b[x] += b[y];
            sum_b[y] += b[x];
            count[x] += 1.0;
            count[y] += 1.0;
        }
        for v in 0..a.len() {
            a[v] = sum_a[v] / count[v];
            b[v] = sum_b[v] / count[v];
        }
    }
    // Averages of ordered pairs stay ordered: kmax ≥ kmin still holds.
    (a, b)
}

/// Builds the dual graph of `mesh` weighted by `params.map` of `field`.
pub fn dual_graph(
    mesh: &Mesh,
    field: &CurvatureField,
    params: &GraphParams,
) -> Result<DualGraph, DualGraphError> {
    mesh.validate()?;
    if field.kmax.len() != mesh.positions.len() {
        return Err(DualGraphError::FieldMismatch {
            expected: mesh.positions.len(),
            found: field.kmax.len(),
        });
    }
    let table = EdgeTable::new(mesh);
    // Interior edges, in edge-table order (sorted by mesh edge): deterministic.
    let interior = table
        .interior_edges()
        .map_err(|e| DualGraphError::NonManifoldEdges {
            count: e.count,
            first: e.first,
            faces: e.faces,
        })?;
    // Areas and normals at unit scale (exact), so nothing under- or overflows at any scale;
    // areas and the length go back to the input's units.
    let (unit_mesh, scale) = mesh.normalised();
    let mesh = &*unit_mesh;
    let unit_areas: Vec<f64> = (0..mesh.faces.len())
        .into_par_iter()
        .with_min_len(1 << 12)
        .map(|f| mesh.face_area(f))
        .collect();
    // Summed in face order: the same value as `characteristic_length(mesh)`, one pass less.
    let length = characteristic_length_of_area(unit_areas.iter().sum()) / scale;
    let face_areas: Vec<f64> = unit_areas.iter().map(|a| a / (scale * scale)).collect();
    let map = params.map;
    let smoothed;
    let (kmax, kmin) = if params.smooth.get() > 0 {
        smoothed = smooth(&table, &field.kmax, &field.kmin, params.smooth.get());
        (&smoothed.0, &smoothed.1)
    } else {
        (&field.kmax, &field.kmin)
    };
    let (dihedral, sharp) = (params.dihedral.get(), params.sharp.get());
    let weights: Vec<f64> = interior
        .par_iter()
        .with_min_len(1 << 12)
        .map(|&e| {
            let e = e as usize;
            let [a, b] = table.edges[e];
            let (a, b) = (a as usize, b as usize);
            let k1 = 0.5 * length * (kmax[a] + kmax[b]);
            let k2 = 0.5 * length * (kmin[a] + kmin[b]);
            let mut w = map.apply(k1, k2);
            if dihedral != 0.0 || sharp != 0.0 {
                let sides = table.sides(e);
                let fold = dihedral_fold(mesh, sides[0] / 3, sides[1] / 3);
                if dihedral != 0.0 {
                    w += dihedral * if fold > 0.0 { fold } else { 0.0 };
                }
                if sharp != 0.0 && fold.abs() > SHARP_FOLD {
                    w += sharp * fold.abs();
                }
            }
            if w.is_finite() { w } else { 0.0 }
        })
        .collect();
    let edges: Vec<[u32; 2]> = interior
        .par_iter()
        .with_min_len(1 << 12)
        .map(|&e| {
            let sides = table.sides(e as usize);
            [sides[0] / 3, sides[1] / 3]
        })
        .collect();
    let mesh_edges = interior
        .par_iter()
        .with_min_len(1 << 12)
        .map(|&e| table.edges[e as usize])
        .collect();
    let face_count = u32::try_from(mesh.faces.len()).unwrap_or(u32::MAX);
    let graph = EdgeWeightedGraph::from_edges(face_count, edges, weights)
        .map_err(|e| morphoseg_mesh::InvariantError::Other(e.to_string()))?;
    let dual = DualGraph {
        graph,
        mesh_edges,
        face_areas,
    };
    debug_assert!(dual.validate().is_ok());
    Ok(dual)
}

/// This crate's identity in cache keys (see [`morphoseg_mesh::implementation!`]).
pub const IMPLEMENTATION: &str = morphoseg_mesh::implementation!();
