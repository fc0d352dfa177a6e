//! Node attributes of a component tree and the extinction values of its minima.
//!
//! Conventions are Higra's (`attribute_area`, `attribute_volume`, `attribute_height`,
//! `attribute_extinction_value`), so that ranking minima by them reproduces
//! `watershed_hierarchy_by_area / _by_volume / _by_dynamics`.

use morphoseg_mesh::tree::ComponentTree;

use crate::Attribute;

/// Sum of the leaf areas below every node (`vertex_areas`, or 1 per leaf).
#[must_use]
pub fn area(tree: &ComponentTree, vertex_areas: Option<&[f64]>) -> Vec<f64> {
    let leaves = tree.leaf_count as usize;
    let mut area = vec![0.0; tree.len()];
    for leaf in 0..leaves {
        area[leaf] = vertex_areas.map_or(1.0, |a| a[leaf]);
    }
    for node in 0..tree.len().saturating_sub(1) {
        area[tree.parents[node] as usize] += area[node];
    }
    area
}

/// Volume of every node: `area(n)·(alt(parent(n)) − alt(n)) + Σ volume(children)`, 0 on
/// leaves and no own term on the root (Higra's `attribute_volume`).
#[must_use]
pub fn volume(tree: &ComponentTree, area: &[f64]) -> Vec<f64> {
    let leaves = tree.leaf_count as usize;
    let mut volume = vec![0.0; tree.len()];
    let last = tree.len().saturating_sub(1);
    for node in leaves..last {
        let parent = tree.parents[node] as usize;
        volume[node] += area[node] * (tree.altitudes[parent] - tree.altitudes[node]).abs();
        volume[parent] += volume[node];
    }
    volume
}

/// Height of every node: the level of its parent minus the level of the deepest minimum
/// below it; 0 on leaves (Higra's `attribute_height`, increasing case).
#[must_use]
pub fn height(tree: &ComponentTree) -> Vec<f64> {
    let deepest = deepest_minimum_level(tree);
    let leaves = tree.leaf_count as usize;
    (0..tree.len())
        .map(|node| {
            if node < leaves || node + 1 == tree.len() {
                0.0
            } else {
                tree.altitudes[tree.parents[node] as usize] - deepest[node]
            }
        })
        .collect()
}

/// Level of the deepest minimum inside every internal node (+∞ on leaves).
fn deepest_minimum_level(tree: &ComponentTree) -> Vec<f64> {
    let leaves = tree.leaf_count as usize;
    let mut deepest = vec![f64::INFINITY; tree.len()];
    for node in leaves..tree.len() {
        // Children come first, so `deepest[node]` already holds the minimum over internal
        // children, or +∞ when it has none (then it is a minimum itself).
        if deepest[node] == f64::INFINITY {
            deepest[node] = tree.altitudes[node];
        }
        if node + 1 < tree.len() {
            let parent = tree.parents[node] as usize;
            deepest[parent] = deepest[parent].min(deepest[node]);
        }
    }
    deepest
}

/// The minima of a tree: internal nodes with no internal child, and leaves with no edge (a
/// leaf that is the root, or a child of the +∞ root of a disconnected graph), in node order.
#[must_use]
pub fn minima(tree: &ComponentTree) -> Vec<u32> {
    let leaves = tree.leaf_count as usize;
    let mut has_internal_child = vec![false; tree.len()];
    for node in leaves..tree.len().saturating_sub(1) {
        has_internal_child[tree.parents[node] as usize] = true;
    }
    let root = tree.len().saturating_sub(1);
    let isolated =
        |leaf: usize| leaf == root || tree.altitudes[tree.parents[leaf] as usize] == f64::INFINITY;
    (0..tree.len())
        .filter(|&n| {
            if n < leaves {
                isolated(n)
            } else {
                // The +∞ root over components is not a basin, even when all its children are
                // isolated vertices.
                let extra_root = n == root && tree.altitudes[n] == f64::INFINITY;
                !has_internal_child[n] && !extra_root
            }
        })
        .map(|n| n as u32)
        .collect()
}

/// How the minima of a tree are ranked: an attribute and an optional region-level contrast.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ranking<'a> {
    /// The attribute.
    pub attribute: Attribute,
    /// Per-vertex values (e.g. log thickness; NaN where unknown) and a weight `c`: where two
    /// branches meet, the one that goes extinct gets its value multiplied by
    /// `1 + c·|mean(loser) − mean(winner)|` (area-weighted means of the known values over each
    /// branch; no factor when either has none), so a part that differs from what it joins
    /// survives longer. `None` or `c = 0`: no contrast.
    pub contrast: Option<(&'a [f64], f64)>,
}

impl Ranking<'_> {
    /// Plain ranking by `attribute`.
    #[must_use]
    pub fn by(attribute: Attribute) -> Self {
        Self {
            attribute,
            contrast: None,
        }
    }
}

/// The area-weighted mean of `values` over the leaves below every node, NaN values (unknown)
/// left out; NaN where no leaf below has a value. Leaves weigh their area (1 without areas;
/// leaves of zero area count as a tiny weight, so a branch of them still has a mean).
fn branch_means(tree: &ComponentTree, vertex_areas: Option<&[f64]>, values: &[f64]) -> Vec<f64> {
    let leaves = tree.leaf_count as usize;
    let mut sums = vec![0.0; tree.len()];
    let mut weights = vec![0.0; tree.len()];
    for leaf in 0..leaves {
        if !values[leaf].is_nan() {
            let weight = vertex_areas.map_or(1.0, |a| a[leaf]).max(f64::MIN_POSITIVE);
            sums[leaf] = values[leaf] * weight;
            weights[leaf] = weight;
        }
    }
    for node in 0..tree.len().saturating_sub(1) {
        let parent = tree.parents[node] as usize;
        sums[parent] += sums[node];
        weights[parent] += weights[node];
    }
    sums.iter()
        .zip(&weights)
        .map(|(s, w)| if *w > 0.0 { s / w } else { f64::NAN })
        .collect()
}

/// Extinction value of every minimum of [`minima`] (same order) for `attribute`.
///
/// Where branches meet at a node, the most significant one continues (largest area or
/// volume; deepest minimum for depth) and every other branch's minimum goes extinct with its
/// branch's value: its area or volume, or for depth the meeting level minus its minimum's
/// level. Ties go to the branch with the lower node index. Minima that never go extinct — one
/// per connected component of the graph, and isolated vertices — get +∞.
#[must_use]
pub fn extinction_values(
    tree: &ComponentTree,
    vertex_areas: Option<&[f64]>,
    attribute: Attribute,
) -> (Vec<u32>, Vec<f64>) {
    ranked_extinction_values(tree, vertex_areas, &Ranking::by(attribute))
}

/// [`extinction_values`] with the refinements of a [`Ranking`].
#[must_use]
pub fn ranked_extinction_values(
    tree: &ComponentTree,
    vertex_areas: Option<&[f64]>,
    ranking: &Ranking<'_>,
) -> (Vec<u32>, Vec<f64>) {
    let minima = minima(tree);
    let n = tree.len();
    if n == 0 {
        return (minima, Vec::new());
    }
    let attribute = ranking.attribute;
    let (strength, deepest) = match attribute {
        Attribute::Area => (area(tree, vertex_areas), Vec::new()),
        Attribute::Volume => (volume(tree, &area(tree, vertex_areas)), Vec::new()),
        // Deeper is stronger: compare the negated level of the deepest minimum.
        Attribute::Depth => {
            let deepest = deepest_minimum_level(tree);
            (deepest.iter().map(|d| -d).collect(), deepest)
        }
    };
    // Which minimum each node's branch carries (index into `minima`), and the strongest child
    // branch seen so far at each node.
    let mut carried = vec![u32::MAX; n];
    for (i, &m) in minima.iter().enumerate() {
        carried[m as usize] = i as u32;
    }
    let mut extinction = vec![f64::INFINITY; minima.len()];
    let mut strongest_child = vec![u32::MAX; n];
    let contrast = ranking
        .contrast
        .filter(|&(_, weight)| weight != 0.0)
        .map(|(values, weight)| (branch_means(tree, vertex_areas, values), weight));
    for node in 0..n - 1 {
        if strongest_child[node] != u32::MAX {
            carried[node] = carried[strongest_child[node] as usize];
        }
        if carried[node] == u32::MAX {
            continue; // a leaf inside a basin
        }
        let parent = tree.parents[node] as usize;
        let best = strongest_child[parent];
        if best == u32::MAX {
            strongest_child[parent] = node as u32;
            continue;
        }
        let (winner, loser) = if strength[node] > strength[best as usize] {
            (node, best as usize)
        } else {
            (best as usize, node)
        };
        strongest_child[parent] = winner as u32;
        let parent_level = tree.altitudes[parent];
        extinction[carried[loser] as usize] = if parent_level == f64::INFINITY {
            f64::INFINITY
        } else {
            let value = match attribute {
                Attribute::Area | Attribute::Volume => strength[loser],
                Attribute::Depth => parent_level - deepest[loser],
            };
            match &contrast {
                // Unknown on either side (NaN): no contrast.
                Some((means, weight)) if !(means[loser] - means[winner]).is_nan() => {
                    value * (1.0 + weight * (means[loser] - means[winner]).abs())
                }
                _ => value,
            }
        };
    }
    (minima, extinction)
}
