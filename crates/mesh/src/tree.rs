//! Component trees of edge-weighted graphs and the segmentations cut from them: the plain data
//! that crosses the comptree → watershed → output boundaries.

use crate::graph::{EdgeWeightedGraph, GraphError};
use crate::{InvariantError, check_len};

/// A rooted tree over the vertices of a graph, as a parent array.
///
/// Nodes `0..leaf_count` are the graph's vertices (leaves); internal nodes follow in
/// increasing altitude order of their creation, so that `parents[n] > n` for every node but the
/// root, which is last and is its own parent (Higra's convention).
#[derive(Clone, Debug, Default, PartialEq)]
#[cfg_attr(feature = "wincode", derive(wincode::SchemaWrite, wincode::SchemaRead))]
pub struct ComponentTree {
    /// Number of leaves (graph vertices).
    pub leaf_count: u32,
    /// Parent of every node (#nodes).
    pub parents: Vec<u32>,
    /// Altitude of every node: for an internal node, the level at which its region becomes
    /// connected; leaves take their parent's altitude. A root joining several connected
    /// components of the graph is at +∞.
    pub altitudes: Vec<f64>,
}

impl ComponentTree {
    /// Number of nodes.
    #[must_use]
    pub fn len(&self) -> usize {
        self.parents.len()
    }

    /// True when the tree has no node (empty graph).
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.parents.is_empty()
    }

    /// The root (last node).
    #[must_use]
    pub fn root(&self) -> Option<u32> {
        self.parents.len().checked_sub(1).map(|r| r as u32)
    }

    /// Checks the parent-array invariants.
    pub fn validate(&self) -> Result<(), InvariantError> {
        let n = self.parents.len();
        if self.altitudes.len() != n {
            return Err(InvariantError::LengthMismatch {
                what: "altitudes",
                expected: n,
                found: self.altitudes.len(),
            });
        }
        if (self.leaf_count as usize) > n || (n > 0 && self.leaf_count == 0) {
            return Err(InvariantError::Other(format!(
                "{} leaves in a tree of {n} nodes",
                self.leaf_count
            )));
        }
        for (node, &parent) in self.parents.iter().enumerate() {
            let is_root = node + 1 == n;
            let ok = if is_root {
                parent as usize == node
            } else {
                (parent as usize) > node && (parent as usize) < n
            };
            if !ok {
                return Err(InvariantError::Other(format!(
                    "node {node}: parent {parent} breaks the order (parent > node, root last)"
                )));
            }
            if node >= self.leaf_count as usize && !is_root && self.altitudes[node].is_nan() {
                return Err(InvariantError::Other(format!(
                    "node {node}: altitude is NaN"
                )));
            }
        }
        Ok(())
    }
}

/// A partition of the vertices of a graph (the faces of a mesh) into regions `0..region_count`,
/// numbered in order of each region's first vertex.
#[derive(Clone, Debug, Default, PartialEq)]
#[cfg_attr(feature = "wincode", derive(wincode::SchemaWrite, wincode::SchemaRead))]
pub struct Segmentation {
    /// Region of every vertex.
    pub labels: Vec<u32>,
    /// Number of regions.
    pub region_count: u32,
}

impl Segmentation {
    /// Renumbers arbitrary labels to `0..k` by first occurrence.
    #[must_use]
    pub fn from_labels(labels: &[u32]) -> Self {
        const UNSEEN: u32 = u32::MAX;
        let largest = labels.iter().copied().max().unwrap_or(0) as usize;
        let mut next = 0u32;
        let mut number = |slot: &mut u32| {
            if *slot == UNSEEN {
                *slot = next;
                next += 1;
            }
            *slot
        };
        // A table when the labels are few enough (a cut's are below its regions plus its
        // faces), a hash map otherwise.
        let renumbered: Vec<u32> = if largest <= 2 * labels.len() + 1024 {
            let mut table = vec![UNSEEN; largest + 1];
            labels
                .iter()
                .map(|&l| number(&mut table[l as usize]))
                .collect()
        } else {
            let mut map = rustc_hash::FxHashMap::default();
            labels
                .iter()
                .map(|&l| number(map.entry(l).or_insert(UNSEEN)))
                .collect()
        };
        Self {
            region_count: next,
            labels: renumbered,
        }
    }

    /// Checks that labels are `0..region_count`, numbered by first vertex.
    pub fn validate(&self) -> Result<(), InvariantError> {
        let mut next = 0u32;
        for (v, &l) in self.labels.iter().enumerate() {
            if l > next || l >= self.region_count {
                return Err(InvariantError::Other(format!(
                    "vertex {v}: label {l} is not numbered by first vertex (next new label {next}, {} regions)",
                    self.region_count
                )));
            }
            if l == next {
                next += 1;
            }
        }
        if next != self.region_count {
            return Err(InvariantError::Other(format!(
                "{} regions declared, {next} used",
                self.region_count
            )));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::{ComponentTree, Segmentation};

    #[test]
    fn labels_renumber_by_first_vertex() {
        let s = Segmentation::from_labels(&[7, 7, 3, 9, 3]);
        assert_eq!(s.labels, vec![0, 0, 1, 2, 1]);
        assert_eq!(s.region_count, 3);
        s.validate().unwrap();
        // Labels far above the count take the hash map, with the same numbering.
        let sparse = Segmentation::from_labels(&[u32::MAX, 5, u32::MAX, 0, 4_000_000]);
        assert_eq!(sparse.labels, vec![0, 1, 0, 2, 3]);
        assert_eq!(sparse.region_count, 4);
        assert_eq!(Segmentation::from_labels(&[]).region_count, 0);
        let bad = Segmentation {
            labels: vec![1, 0],
            region_count: 2,
        };
        assert!(bad.validate().is_err());
    }

    #[test]
    fn tree_order_is_checked() {
        let good = ComponentTree {
            leaf_count: 2,
            parents: vec![2, 2, 2],
            altitudes: vec![1.0, 1.0, 1.0],
        };
        good.validate().unwrap();
        let bad = ComponentTree {
            parents: vec![2, 0, 2],
            ..good
        };
        assert!(bad.validate().is_err());
    }
}

/// The selection-independent half of a segmentation: the component tree, its minima ranked by
/// an attribute, and the minimum spanning forest with the tree node of each forest edge. A new
/// region count needs only this (the graph's other edges are +∞ in every filtered map).
#[derive(Clone, Debug, Default, PartialEq)]
#[cfg_attr(feature = "wincode", derive(wincode::SchemaWrite, wincode::SchemaRead))]
pub struct Hierarchy {
    /// The component tree (min-tree) of the edge map.
    pub tree: ComponentTree,
    /// The attribute the minima are ranked by.
    pub attribute: String,
    /// Every minimum (a tree node), most significant first.
    pub minima: Vec<u32>,
    /// Extinction value of each minimum, same order (non-increasing).
    pub extinction: Vec<f64>,
    /// Connected components of the graph.
    pub components: u32,
    /// Endpoints of the spanning-forest edges, in graph edge-id order.
    pub forest_edges: Vec<[u32; 2]>,
    /// For each forest edge, its tree node.
    pub forest_nodes: Vec<u32>,
}

impl Hierarchy {
    /// Checks every invariant a decoded value must hold before anyone uses it.
    pub fn validate(&self) -> Result<(), InvariantError> {
        self.tree.validate()?;
        let nodes = self.tree.len();
        let leaves = self.tree.leaf_count;
        check_len("extinction", self.minima.len(), self.extinction.len())?;
        check_len(
            "forest_nodes",
            self.forest_edges.len(),
            self.forest_nodes.len(),
        )?;
        if self
            .minima
            .iter()
            .chain(&self.forest_nodes)
            .any(|&n| n as usize >= nodes)
            || self.forest_edges.iter().flatten().any(|&v| v >= leaves)
        {
            return Err(InvariantError::Other(
                "hierarchy refers to a node or vertex that does not exist".into(),
            ));
        }
        if self.extinction.iter().any(|e| e.is_nan())
            || self.extinction.windows(2).any(|w| w[0] < w[1])
        {
            return Err(InvariantError::Other(
                "extinction values must be numbers, most significant first".into(),
            ));
        }
        if self.components as usize > self.minima.len() || (nodes > 0 && self.components == 0) {
            return Err(InvariantError::Other(format!(
                "{} components for {} minima",
                self.components,
                self.minima.len()
            )));
        }
        Ok(())
    }

    /// The spanning forest with the weights `forest_weights` (one per forest edge), as a graph
    /// over the tree's leaves: where the watershed of a filtered map is cut.
    pub fn forest_graph(&self, forest_weights: Vec<f64>) -> Result<EdgeWeightedGraph, GraphError> {
        EdgeWeightedGraph::from_edges(
            self.tree.leaf_count,
            self.forest_edges.clone(),
            forest_weights,
        )
    }
}
