//! A compact undirected edge-weighted graph in compressed sparse row (CSR) form.
//!
//! Used for the dual graph of a mesh and by every stage after it (component tree, watershed),
//! which only ever see this type and so never know how the graph was built.

use std::sync::OnceLock;

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::{InvariantError, check_len};

/// An undirected graph with `vertex_count` vertices and a weight per edge.
///
/// Edge `e` joins `edges[e][0]` and `edges[e][1]` with weight `weights[e]`; edge ids are the
/// order of construction. Parallel edges are allowed, self-loops are not. The adjacency of a
/// vertex ([`EdgeWeightedGraph::neighbours`]) is built on first use: the component tree and
/// the cut from it read the edge list alone, so the default pipeline never pays for it.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
#[cfg_attr(feature = "wincode", derive(wincode::SchemaWrite, wincode::SchemaRead))]
pub struct EdgeWeightedGraph {
    /// Number of vertices (#V).
    pub vertex_count: u32,
    /// #E endpoint pairs, in edge-id order.
    pub edges: Vec<[u32; 2]>,
    /// #E edge weights, finite.
    pub weights: Vec<f64>,
    /// The adjacency in compressed sparse row form, once built (never stored).
    #[serde(skip)]
    #[cfg_attr(feature = "wincode", wincode(skip))]
    adjacency: OnceLock<Adjacency>,
}

/// Per vertex its `(neighbour, edge id)` pairs, by increasing edge id: `entries[offsets[v]..
/// offsets[v + 1]]`.
#[derive(Clone, Debug, Default)]
struct Adjacency {
    offsets: Vec<u32>,
    entries: Vec<[u32; 2]>,
}

impl Adjacency {
    /// A counting sort of the edge ends by vertex; each vertex's entries stay in edge id order.
    fn of(vertex_count: u32, edges: &[[u32; 2]]) -> Self {
        let mut offsets = vec![0u32; vertex_count as usize + 1];
        for &[u, v] in edges {
            offsets[u as usize + 1] += 1;
            offsets[v as usize + 1] += 1;
        }
        for i in 0..vertex_count as usize {
            offsets[i + 1] += offsets[i];
        }
        let mut cursor = offsets.clone();
        let mut entries = vec![[0u32; 2]; edges.len() * 2];
        for (e, &[u, v]) in edges.iter().enumerate() {
            for (from, to) in [(u, v), (v, u)] {
                entries[cursor[from as usize] as usize] = [to, e as u32];
                cursor[from as usize] += 1;
            }
        }
        Self { offsets, entries }
    }
}

/// Graphs are equal when their vertices, edges and weights are: the adjacency follows from them.
impl PartialEq for EdgeWeightedGraph {
    fn eq(&self, other: &Self) -> bool {
        self.vertex_count == other.vertex_count
            && self.edges == other.edges
            && self.weights == other.weights
    }
}

/// Why an edge list cannot become a graph.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum GraphError {
    /// An endpoint is not a vertex.
    #[error("edge {edge} ({u}, {v}) has an endpoint ≥ the vertex count {vertex_count}")]
    EndpointOutOfRange {
        /// Offending edge.
        edge: usize,
        /// First endpoint.
        u: u32,
        /// Second endpoint.
        v: u32,
        /// Number of vertices.
        vertex_count: u32,
    },
    /// An edge joins a vertex to itself.
    #[error("edge {edge} is a self-loop on vertex {vertex}")]
    SelfLoop {
        /// Offending edge.
        edge: usize,
        /// Its vertex.
        vertex: u32,
    },
    /// A weight is NaN or infinite.
    #[error("edge {edge} has a non-finite weight {weight}")]
    NonFiniteWeight {
        /// Offending edge.
        edge: usize,
        /// Its weight.
        weight: f64,
    },
    /// Edge and weight arrays differ in length.
    #[error("{edges} edges but {weights} weights")]
    LengthMismatch {
        /// Number of edges.
        edges: usize,
        /// Number of weights.
        weights: usize,
    },
    /// More than `u32::MAX / 2` edges.
    #[error("{0} edges: more than this graph type can index")]
    TooManyEdges(usize),
}

impl EdgeWeightedGraph {
    /// Builds the CSR adjacency from an edge list in O(V + E) (counting sort).
    pub fn from_edges(
        vertex_count: u32,
        edges: Vec<[u32; 2]>,
        weights: Vec<f64>,
    ) -> Result<Self, GraphError> {
        if edges.len() != weights.len() {
            return Err(GraphError::LengthMismatch {
                edges: edges.len(),
                weights: weights.len(),
            });
        }
        if edges.len() > (u32::MAX / 2) as usize {
            return Err(GraphError::TooManyEdges(edges.len()));
        }
        // Checked in parallel; the first offending edge (lowest index) is reported.
        let invalid = |(&[u, v], &weight): (&[u32; 2], &f64)| {
            u >= vertex_count || v >= vertex_count || u == v || !weight.is_finite()
        };
        if let Some(edge) = edges
            .par_iter()
            .zip(weights.par_iter())
            .with_min_len(1 << 14)
            .position_first(invalid)
        {
            let ([u, v], weight) = (edges[edge], weights[edge]);
            return Err(if u >= vertex_count || v >= vertex_count {
                GraphError::EndpointOutOfRange {
                    edge,
                    u,
                    v,
                    vertex_count,
                }
            } else if u == v {
                GraphError::SelfLoop { edge, vertex: u }
            } else {
                GraphError::NonFiniteWeight { edge, weight }
            });
        }
        Ok(Self {
            vertex_count,
            edges,
            weights,
            adjacency: OnceLock::new(),
        })
    }

    /// Number of edges (#E).
    #[must_use]
    pub fn edge_count(&self) -> usize {
        self.edges.len()
    }

    /// `(neighbour, edge id)` pairs of vertex `v`, by increasing edge id (the whole adjacency
    /// is built on the first call).
    ///
    /// # Panics
    /// If `v` is not a vertex.
    #[must_use]
    pub fn neighbours(&self, v: u32) -> &[[u32; 2]] {
        let adjacency = self
            .adjacency
            .get_or_init(|| Adjacency::of(self.vertex_count, &self.edges));
        let (lo, hi) = (
            adjacency.offsets[v as usize],
            adjacency.offsets[v as usize + 1],
        );
        &adjacency.entries[lo as usize..hi as usize]
    }

    /// Checks every documented invariant (array lengths, ranges, finiteness) in one linear
    /// pass: what a decoded graph must hold before anyone uses it (its adjacency is never
    /// decoded, only built from the edges).
    pub fn validate(&self) -> Result<(), InvariantError> {
        let e = self.edges.len();
        if self.weights.len() != e {
            return Err(InvariantError::Other(format!(
                "{e} edges but {} weights",
                self.weights.len()
            )));
        }
        if let Some(edge) = self
            .edges
            .iter()
            .zip(&self.weights)
            .position(|(&[a, b], w)| {
                a >= self.vertex_count || b >= self.vertex_count || a == b || !w.is_finite()
            })
        {
            return Err(InvariantError::Other(format!(
                "edge {edge} has a bad endpoint or a non-finite weight"
            )));
        }
        Ok(())
    }
}

/// A key whose unsigned order is the total order of `f64` (`-∞ < … < -0 < +0 < … < +∞`).
#[must_use]
pub fn sortable_bits(weight: f64) -> u64 {
    let bits = weight.to_bits();
    if bits >> 63 == 1 {
        !bits
    } else {
        bits | 1 << 63
    }
}

/// Edge ids by increasing weight, ties by increasing id: the order of every Kruskal-style pass
/// (component tree, minimum spanning forest), and Higra's (`stable_sort`). The keys are unique
/// (weight bits, id) pairs, so an unstable parallel sort gives this one order on any number of
/// threads. Edges at +∞ (off the spanning forest of a filtered map) go last in id order
/// without being sorted, which is where the sort would put them.
///
/// Measured on the 1,966,080-edge benchmark graph (2 cores): this parallel comparison sort
/// 56 ms; a 16-bit LSD radix sort 40 % slower (its scatter misses the cache); a bucket sort by
/// value range with parallel per-bucket sorts 66 ms (its histogram and scatter are serial).
#[must_use]
pub fn sorted_edge_order(weights: &[f64]) -> Vec<u32> {
    let mut keyed: Vec<(u64, u32)> = weights
        .par_iter()
        .with_min_len(1 << 14)
        .enumerate()
        .filter(|&(_, &w)| w != f64::INFINITY)
        .map(|(e, &w)| (sortable_bits(w), e as u32))
        .collect();
    keyed.par_sort_unstable();
    let mut order: Vec<u32> = keyed
        .into_par_iter()
        .with_min_len(1 << 14)
        .map(|(_, e)| e)
        .collect();
    if order.len() < weights.len() {
        order.extend(
            weights
                .iter()
                .enumerate()
                .filter(|&(_, &w)| w == f64::INFINITY)
                .map(|(e, _)| e as u32),
        );
    }
    order
}

#[cfg(test)]
mod tests {
    use super::{EdgeWeightedGraph, GraphError, sorted_edge_order};

    #[test]
    fn order_equals_a_plain_stable_sort() {
        // Clustered values, duplicates, a wide range and negative zero.
        let mut state = 7u64;
        let weights: Vec<f64> = (0..20_000)
            .map(|i| {
                state = state
                    .wrapping_mul(6_364_136_223_846_793_005)
                    .wrapping_add(1);
                let r = (state >> 11) as f64 / (1u64 << 53) as f64;
                match i % 4 {
                    0 => (r * 8.0).floor(),
                    1 => r * 1e-9,
                    2 => -r * 1e6,
                    _ => {
                        if i % 8 == 3 {
                            -0.0
                        } else {
                            r
                        }
                    }
                }
            })
            .collect();
        let mut expected: Vec<u32> = (0..weights.len() as u32).collect();
        expected.sort_by(|&a, &b| {
            weights[a as usize]
                .total_cmp(&weights[b as usize])
                .then(a.cmp(&b))
        });
        assert_eq!(sorted_edge_order(&weights), expected);
    }

    #[test]
    fn edge_order_is_by_weight_then_id() {
        let weights = [
            2.0,
            -1.0,
            f64::INFINITY,
            2.0,
            f64::INFINITY,
            -0.0,
            0.0,
            -3.5,
        ];
        assert_eq!(sorted_edge_order(&weights), vec![7, 1, 5, 6, 0, 3, 2, 4]);
    }

    #[test]
    fn path_graph_adjacency() {
        let g = EdgeWeightedGraph::from_edges(3, vec![[0, 1], [2, 1]], vec![1.0, 2.0]).unwrap();
        let fresh = g.clone();
        assert_eq!(g.neighbours(0), &[[1, 0]]);
        assert_eq!(g.neighbours(1), &[[0, 0], [2, 1]]);
        assert_eq!(g.neighbours(2), &[[1, 1]]);
        g.validate().unwrap();
        // Building the adjacency changes nothing a graph is compared by, and a clone keeps it.
        assert_eq!(g, fresh);
        assert_eq!(g.clone().neighbours(1), &[[0, 0], [2, 1]]);
        // Tampered edges or weights are caught.
        let mut bad = g.clone();
        bad.edges[0] = [1, 1];
        assert!(bad.validate().is_err());
        let mut bad = g.clone();
        bad.edges[1] = [2, 3];
        assert!(bad.validate().is_err());
        let mut bad = g;
        bad.weights.pop();
        assert!(bad.validate().is_err());
    }

    #[test]
    fn parallel_edges_keep_their_id_order_at_each_end() {
        let g =
            EdgeWeightedGraph::from_edges(3, vec![[1, 0], [0, 2], [0, 1], [2, 1]], vec![0.0; 4])
                .unwrap();
        assert_eq!(g.neighbours(0), &[[1, 0], [2, 1], [1, 2]]);
        assert_eq!(g.neighbours(1), &[[0, 0], [0, 2], [2, 3]]);
        assert_eq!(g.neighbours(2), &[[0, 1], [1, 3]]);
    }

    #[test]
    fn rejects_bad_edges() {
        assert_eq!(
            EdgeWeightedGraph::from_edges(2, vec![[1, 1]], vec![0.0]),
            Err(GraphError::SelfLoop { edge: 0, vertex: 1 })
        );
        assert!(matches!(
            EdgeWeightedGraph::from_edges(2, vec![[0, 2]], vec![0.0]),
            Err(GraphError::EndpointOutOfRange { edge: 0, .. })
        ));
        assert!(matches!(
            EdgeWeightedGraph::from_edges(2, vec![[0, 1]], vec![f64::NAN]),
            Err(GraphError::NonFiniteWeight { edge: 0, .. })
        ));
    }
}

/// The dual graph of a mesh with its edge weights, written by the graph stage.
#[derive(Clone, Debug, Default, PartialEq)]
#[cfg_attr(feature = "wincode", derive(wincode::SchemaWrite, wincode::SchemaRead))]
pub struct DualGraph {
    /// Vertex `i` is face `i` of the mesh; one edge per mesh edge shared by exactly two faces.
    pub graph: EdgeWeightedGraph,
    /// #E: the mesh edge `[a, b]` (`a < b`) each graph edge crosses.
    pub mesh_edges: Vec<[u32; 2]>,
    /// #V: the area of each face (the weight of each graph vertex for area and volume
    /// attributes).
    pub face_areas: Vec<f64>,
}

impl DualGraph {
    /// Checks every invariant a decoded value must hold before anyone uses it.
    pub fn validate(&self) -> Result<(), InvariantError> {
        self.graph.validate()?;
        let faces = self.graph.vertex_count as usize;
        check_len("mesh_edges", self.graph.edges.len(), self.mesh_edges.len())?;
        check_len("face_areas", faces, self.face_areas.len())?;
        if let Some(f) = self
            .face_areas
            .iter()
            .position(|a| !(a.is_finite() && *a >= 0.0))
        {
            return Err(InvariantError::Other(format!(
                "face {f}: area {} must be finite and non-negative",
                self.face_areas[f]
            )));
        }
        if let Some(e) = self.mesh_edges.iter().position(|&[a, b]| a >= b) {
            return Err(InvariantError::Other(format!(
                "graph edge {e}: mesh edge {:?} is not ordered",
                self.mesh_edges[e]
            )));
        }
        Ok(())
    }
}
