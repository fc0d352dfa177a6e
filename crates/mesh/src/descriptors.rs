//! What the descriptor stage writes: shape histograms of the whole object and of each region,
//! with the frames they were measured in and the regions' areas and adjacency.

use std::ops::Range;

use crate::{InvariantError, check_len};

/// The bin counts of a shape descriptor. Two descriptors are comparable only when their
/// layouts are equal; the layout travels with every descriptor artifact and index.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "wincode", derive(wincode::SchemaWrite, wincode::SchemaRead))]
pub struct DescriptorLayout {
    /// Bins of |cos| of the cord's angle to the first principal axis, over [0, 1].
    pub alpha: u16,
    /// The same for the second axis.
    pub beta: u16,
    /// Bins of the cord length over the mean cord, over [0, 3] (the last takes the rest).
    pub rho: u16,
    /// Subdivision level of the EGI's icosahedral sphere (`10 · 4^level + 2` cells).
    pub egi_level: u8,
    /// Bins of the shape index over [−1, 1]; one more bin holds the flat points.
    pub shape_index: u16,
    /// Bins of the distance between surface points over the mean cord, over [0, 4].
    pub d2: u16,
}

/// One part of a descriptor: a histogram that sums to 1 by itself.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Part {
    /// Cord angles to the first axis.
    Alpha,
    /// Cord angles to the second axis.
    Beta,
    /// Cord lengths.
    Rho,
    /// Extended Gaussian Image (area per normal direction, in the frame's axes).
    Egi,
    /// Shape index, flat points in the last bin.
    ShapeIndex,
    /// Distances between surface points (Osada's D2).
    D2,
}

impl Part {
    /// Every part, in storage order.
    pub const ALL: [Self; 6] = [
        Self::Alpha,
        Self::Beta,
        Self::Rho,
        Self::Egi,
        Self::ShapeIndex,
        Self::D2,
    ];

    /// A lowercase name for reports.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Self::Alpha => "cords-alpha",
            Self::Beta => "cords-beta",
            Self::Rho => "cords-rho",
            Self::Egi => "egi",
            Self::ShapeIndex => "shape-index",
            Self::D2 => "d2",
        }
    }
}

impl DescriptorLayout {
    /// Cells of the EGI sphere.
    #[must_use]
    pub fn egi_cells(&self) -> usize {
        10 * 4usize.pow(u32::from(self.egi_level)) + 2
    }

    /// Bins of one part.
    #[must_use]
    pub fn bins(&self, part: Part) -> usize {
        match part {
            Part::Alpha => usize::from(self.alpha),
            Part::Beta => usize::from(self.beta),
            Part::Rho => usize::from(self.rho),
            Part::Egi => self.egi_cells(),
            Part::ShapeIndex => usize::from(self.shape_index) + 1,
            Part::D2 => usize::from(self.d2),
        }
    }

    /// Where a part's bins lie in the descriptor vector.
    #[must_use]
    pub fn range(&self, part: Part) -> Range<usize> {
        let start: usize = Part::ALL
            .iter()
            .take_while(|p| **p != part)
            .map(|p| self.bins(*p))
            .sum();
        start..start + self.bins(part)
    }

    /// Length of a descriptor vector.
    #[must_use]
    pub fn len(&self) -> usize {
        Part::ALL.iter().map(|p| self.bins(*p)).sum()
    }

    /// False: every layout has bins.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Every count at least 1 and the sphere level at most 3.
    pub fn validate(&self) -> Result<(), InvariantError> {
        let counts = [self.alpha, self.beta, self.rho, self.shape_index, self.d2];
        if counts.contains(&0) || self.egi_level > 3 {
            return Err(InvariantError::Other(format!(
                "descriptor layout {self:?}: every bin count must be at least 1 and the EGI level at most 3"
            )));
        }
        Ok(())
    }

    /// Checks that `values` is a descriptor of this layout: right length, finite, every part
    /// a histogram summing to 1 (or all zero, for a part of a surface without area).
    pub fn check(&self, what: &'static str, values: &[f32]) -> Result<(), InvariantError> {
        check_len(what, self.len(), values.len())?;
        for part in Part::ALL {
            let bins = &values[self.range(part)];
            let sum: f64 = bins.iter().map(|&v| f64::from(v)).sum();
            let finite = bins.iter().all(|v| v.is_finite() && *v >= 0.0);
            if !finite || !(sum == 0.0 || (sum - 1.0).abs() < 1e-3) {
                return Err(InvariantError::Other(format!(
                    "{what}: {} does not sum to 1 (sum {sum})",
                    part.name()
                )));
            }
        }
        Ok(())
    }
}

/// A surface's own frame: area-weighted centroid, continuous-PCA axes and mean cord.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
#[cfg_attr(feature = "wincode", derive(wincode::SchemaWrite, wincode::SchemaRead))]
pub struct Frame {
    /// Area-weighted centroid of the surface, in file coordinates.
    pub centroid: [f64; 3],
    /// Unit principal axes, largest spread first, right-handed.
    pub axes: [[f64; 3]; 3],
    /// Variances of the surface along the axes, largest first.
    pub spread: [f64; 3],
    /// Area-weighted mean distance from the centroid (the unit of cord and D2 lengths).
    pub scale: f64,
}

/// The descriptor of one region, in the region's own frame.
#[derive(Clone, Debug, Default, PartialEq)]
#[cfg_attr(feature = "wincode", derive(wincode::SchemaWrite, wincode::SchemaRead))]
pub struct RegionDescriptor {
    /// The region's label in the segmentation.
    pub label: u32,
    /// Its share of the object's area.
    pub area_fraction: f64,
    /// Its edges on the surface's boundary: a region cut by the edge of a fragment or scan
    /// is only part of what it was.
    pub boundary_edges: u32,
    /// Its own frame, in file coordinates.
    pub frame: Frame,
    /// Histograms in the region layout.
    pub shape: Vec<f32>,
}

/// The descriptor stage's output.
#[derive(Clone, Debug, Default, PartialEq)]
#[cfg_attr(feature = "wincode", derive(wincode::SchemaWrite, wincode::SchemaRead))]
pub struct Descriptors {
    /// Layout of the whole-object descriptor.
    pub object_layout: DescriptorLayout,
    /// Layout of the region descriptors.
    pub region_layout: DescriptorLayout,
    /// The whole object's frame.
    pub frame: Frame,
    /// The whole object's histograms.
    pub object: Vec<f32>,
    /// Surface area, in squared file units.
    pub area: f64,
    /// Share of the edges on a boundary (0 for a closed surface): a fragment or partial scan
    /// is open.
    pub boundary_fraction: f64,
    /// One per region with area, by label.
    pub regions: Vec<RegionDescriptor>,
    /// Pairs `[a, b]`, `a < b`, of indices into `regions` that share an edge; sorted.
    pub adjacency: Vec<[u32; 2]>,
}

impl Descriptors {
    /// Checks every invariant a decoded value must hold before anyone uses it.
    pub fn validate(&self) -> Result<(), InvariantError> {
        self.object_layout.validate()?;
        self.region_layout.validate()?;
        self.object_layout
            .check("object descriptor", &self.object)?;
        let mut total = 0.0;
        for region in &self.regions {
            self.region_layout
                .check("region descriptor", &region.shape)?;
            if !(region.area_fraction.is_finite() && region.area_fraction >= 0.0) {
                return Err(InvariantError::Other(format!(
                    "region {}: area fraction {}",
                    region.label, region.area_fraction
                )));
            }
            total += region.area_fraction;
        }
        if !self.regions.is_empty() && (total - 1.0).abs() > 1e-6 {
            return Err(InvariantError::Other(format!(
                "region areas sum to {total} of the object's"
            )));
        }
        let n = self.regions.len() as u32;
        if self.adjacency.iter().any(|&[a, b]| a >= b || b >= n) || !self.adjacency.is_sorted() {
            return Err(InvariantError::Other(
                "region adjacency: pairs must be sorted, a < b < region count".into(),
            ));
        }
        if !(self.boundary_fraction.is_finite() && (0.0..=1.0).contains(&self.boundary_fraction)) {
            return Err(InvariantError::Other(format!(
                "boundary fraction {}",
                self.boundary_fraction
            )));
        }
        Ok(())
    }
}
