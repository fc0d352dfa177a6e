//! Descriptors as index bytes: quantised histograms and per-object region blocks.
//!
//! A region block, little endian: region count `n` (u16), adjacent pair count `m` (u16); then
//! per region its area fraction (f32), its mean cord over the object's (f32), its centroid
//! relative to the object's centroid in object mean cords (3 × f32) and its quantised
//! histograms (the region layout's length in bytes); then `m` pairs of region positions (u8,
//! u8). Regions are the object's largest, at most [`MAX_REGIONS`], largest first.
//!
//! The object's views (what the object looks like from one side, for fragment queries) are
//! stored apart, after the block, so that a whole-object query need not read them: per view
//! its quantised object row (the object layout's length in bytes), its region count (u16) and
//! its regions as above; their count is the catalogue's.

use morphoseg_mesh::descriptors::{Descriptors, Frame, RegionDescriptor};

/// Regions kept per object: the largest by area (the rest are small and their share of the
/// area is left unmatched).
pub const MAX_REGIONS: usize = 32;

/// Views kept per object.
pub const MAX_VIEWS: usize = 64;

const REGION_HEADER: usize = 20;

/// `round(255·√h)` per bin.
#[must_use]
pub fn quantise(values: &[f32]) -> Vec<u8> {
    values
        .iter()
        .map(|&v| (255.0 * v.clamp(0.0, 1.0).sqrt()).round() as u8)
        .collect()
}

/// One region as indexed.
#[derive(Clone, Debug, PartialEq)]
pub struct EncodedRegion {
    /// Share of the object's area.
    pub area_fraction: f32,
    /// Its mean cord over the object's.
    pub scale: f32,
    /// Its centroid minus the object's, over the object's mean cord (file axes).
    pub centroid: [f32; 3],
    /// Quantised histograms in the region layout.
    pub shape: Vec<u8>,
}

impl EncodedRegion {
    /// The indexed form of `region` of an object whose frame is `object`.
    #[must_use]
    pub fn of(region: &RegionDescriptor, object: &Frame) -> Self {
        Self {
            area_fraction: region.area_fraction as f32,
            scale: (region.frame.scale / object.scale) as f32,
            centroid: std::array::from_fn(|k| {
                ((region.frame.centroid[k] - object.centroid[k]) / object.scale) as f32
            }),
            shape: quantise(&region.shape),
        }
    }
}

/// The regions of one object as indexed.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Block {
    /// Largest first.
    pub regions: Vec<EncodedRegion>,
    /// Pairs of positions in `regions` that share an edge, sorted, `a < b`.
    pub adjacency: Vec<[u8; 2]>,
    /// The object seen from some sides (each a partial scan of it, segmented and described
    /// on its own): a fragment query's distance to the object is the least of its distances
    /// to the object and to these.
    pub views: Vec<View>,
}

/// One view of an object as indexed: its quantised object row, and its regions as a block
/// (without adjacency or views of its own).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct View {
    /// The view's whole-view histograms, quantised (the object layout).
    pub row: Vec<u8>,
    /// Its regions.
    pub block: Block,
}

impl View {
    /// The indexed form of a view's descriptors.
    #[must_use]
    pub fn of(descriptors: &Descriptors) -> Self {
        let mut block = Block::of(descriptors);
        block.adjacency.clear();
        Self {
            row: quantise(&descriptors.object),
            block,
        }
    }
}

impl Block {
    /// The indexed form of a descriptor artifact's regions, and of its views (at most
    /// [`MAX_VIEWS`]).
    #[must_use]
    pub fn with_views(descriptors: &Descriptors, views: &[Descriptors]) -> Self {
        Self {
            views: views.iter().take(MAX_VIEWS).map(View::of).collect(),
            ..Self::of(descriptors)
        }
    }

    /// The indexed form of a descriptor artifact's regions.
    #[must_use]
    pub fn of(descriptors: &Descriptors) -> Self {
        let mut order: Vec<usize> = (0..descriptors.regions.len()).collect();
        order.sort_by(|&a, &b| {
            let (ra, rb) = (&descriptors.regions[a], &descriptors.regions[b]);
            rb.area_fraction
                .total_cmp(&ra.area_fraction)
                .then(ra.label.cmp(&rb.label))
        });
        order.truncate(MAX_REGIONS);
        let mut position = vec![u8::MAX; descriptors.regions.len()];
        for (p, &r) in order.iter().enumerate() {
            position[r] = p as u8;
        }
        let regions = order
            .iter()
            .map(|&r| {
                let region = &descriptors.regions[r];
                EncodedRegion::of(region, &descriptors.frame)
            })
            .collect();
        let mut adjacency: Vec<[u8; 2]> = descriptors
            .adjacency
            .iter()
            .filter_map(|&[a, b]| {
                let (pa, pb) = (position[a as usize], position[b as usize]);
                (pa != u8::MAX && pb != u8::MAX).then(|| [pa.min(pb), pa.max(pb)])
            })
            .collect();
        adjacency.sort_unstable();
        Self {
            regions,
            adjacency,
            views: Vec::new(),
        }
    }

    /// The block's bytes, without its views ([`Block::views_to_bytes`]).
    #[must_use]
    pub fn to_bytes(&self) -> Vec<u8> {
        let mut bytes = Vec::new();
        bytes.extend_from_slice(&(self.regions.len() as u16).to_le_bytes());
        bytes.extend_from_slice(&(self.adjacency.len() as u16).to_le_bytes());
        write_regions(&mut bytes, &self.regions);
        for pair in &self.adjacency {
            bytes.extend_from_slice(pair);
        }
        bytes
    }

    /// The bytes of the block's views, stored after the block (none without views).
    #[must_use]
    pub fn views_to_bytes(&self) -> Vec<u8> {
        let mut bytes = Vec::new();
        for view in &self.views {
            bytes.extend_from_slice(&view.row);
            bytes.extend_from_slice(&(view.block.regions.len() as u16).to_le_bytes());
            write_regions(&mut bytes, &view.block.regions);
        }
        bytes
    }

    /// Parses a block (without views) whose regions have `shape_len` histogram bytes each.
    pub fn parse(bytes: &[u8], shape_len: usize) -> Result<Self, String> {
        let mut reader = Reader { bytes, at: 0 };
        let damaged = || format!("region block of {} bytes is damaged", bytes.len());
        let n = reader.count(MAX_REGIONS).ok_or_else(damaged)?;
        let m = usize::from(reader.u16().ok_or_else(damaged)?);
        let regions = reader.regions(n, shape_len).ok_or_else(damaged)?;
        let adjacency: Vec<[u8; 2]> = reader
            .take(2 * m)
            .ok_or_else(damaged)?
            .chunks_exact(2)
            .map(|p| [p[0], p[1]])
            .collect();
        if adjacency
            .iter()
            .any(|&[a, b]| a >= b || usize::from(b) >= n)
        {
            return Err("region block: adjacency names a region it does not hold".into());
        }
        if reader.at != bytes.len() {
            return Err(damaged());
        }
        check_finite(&regions)?;
        Ok(Self {
            regions,
            adjacency,
            views: Vec::new(),
        })
    }

    /// Parses the bytes of `count` views (at most [`MAX_VIEWS`]) whose rows are `row_len`
    /// bytes and whose regions have `shape_len` histogram bytes each.
    pub fn parse_views(
        bytes: &[u8],
        count: usize,
        shape_len: usize,
        row_len: usize,
    ) -> Result<Vec<View>, String> {
        let damaged = || format!("views of {} bytes are damaged", bytes.len());
        if count > MAX_VIEWS {
            return Err(format!("{count} views, at most {MAX_VIEWS} are read"));
        }
        let mut reader = Reader { bytes, at: 0 };
        let mut views = Vec::with_capacity(count);
        for _ in 0..count {
            let row = reader.take(row_len).ok_or_else(damaged)?.to_vec();
            let n = reader.count(MAX_REGIONS).ok_or_else(damaged)?;
            let regions = reader.regions(n, shape_len).ok_or_else(damaged)?;
            check_finite(&regions)?;
            views.push(View {
                row,
                block: Self {
                    regions,
                    ..Self::default()
                },
            });
        }
        if reader.at != bytes.len() {
            return Err(damaged());
        }
        Ok(views)
    }
}

fn check_finite(regions: &[EncodedRegion]) -> Result<(), String> {
    if regions.iter().any(|r| {
        !(r.area_fraction.is_finite()
            && r.area_fraction >= 0.0
            && r.scale.is_finite()
            && r.centroid.iter().all(|c| c.is_finite()))
    }) {
        return Err("region block: a region's area or scale is not a finite number".into());
    }
    Ok(())
}

fn write_regions(bytes: &mut Vec<u8>, regions: &[EncodedRegion]) {
    for region in regions {
        bytes.extend_from_slice(&region.area_fraction.to_le_bytes());
        bytes.extend_from_slice(&region.scale.to_le_bytes());
        for c in region.centroid {
            bytes.extend_from_slice(&c.to_le_bytes());
        }
        bytes.extend_from_slice(&region.shape);
    }
}

/// Reads a block front to back; `None` when the bytes end early.
struct Reader<'a> {
    bytes: &'a [u8],
    at: usize,
}

impl<'a> Reader<'a> {
    fn take(&mut self, len: usize) -> Option<&'a [u8]> {
        let taken = self.bytes.get(self.at..self.at.checked_add(len)?)?;
        self.at += len;
        Some(taken)
    }

    fn u16(&mut self) -> Option<u16> {
        self.take(2).map(|b| u16::from_le_bytes([b[0], b[1]]))
    }

    /// A count of at most `max`.
    fn count(&mut self, max: usize) -> Option<usize> {
        self.u16().map(usize::from).filter(|&n| n <= max)
    }

    fn regions(&mut self, n: usize, shape_len: usize) -> Option<Vec<EncodedRegion>> {
        (0..n)
            .map(|_| {
                let b = self.take(REGION_HEADER + shape_len)?;
                let f32_at = |o: usize| f32::from_le_bytes([b[o], b[o + 1], b[o + 2], b[o + 3]]);
                Some(EncodedRegion {
                    area_fraction: f32_at(0),
                    scale: f32_at(4),
                    centroid: std::array::from_fn(|k| f32_at(8 + 4 * k)),
                    shape: b[REGION_HEADER..].to_vec(),
                })
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quantisation_is_the_rounded_square_root() {
        assert_eq!(
            quantise(&[0.0, 1.0, 0.25, 1e-4, 2.0, -1.0]),
            vec![0, 255, 128, 3, 255, 0]
        );
    }

    #[test]
    fn blocks_keep_the_largest_regions_and_round_trip() {
        let region = |label: u32, area: f64| RegionDescriptor {
            label,
            boundary_edges: 0,
            area_fraction: area,
            frame: Frame {
                scale: 2.0,
                ..Frame::default()
            },
            shape: vec![0.25; 4],
        };
        let mut artifact = Descriptors {
            frame: Frame {
                scale: 4.0,
                ..Frame::default()
            },
            ..Descriptors::default()
        };
        let n = MAX_REGIONS + 3;
        for r in 0..n {
            artifact.regions.push(region(r as u32, (r + 1) as f64));
        }
        artifact.adjacency = vec![[0, 1], [n as u32 - 2, n as u32 - 1], [3, n as u32 - 1]];
        let block = Block::of(&artifact);
        assert_eq!(block.regions.len(), MAX_REGIONS);
        assert_eq!(block.regions[0].area_fraction, n as f32);
        assert_eq!(block.regions[0].scale, 0.5);
        // Regions 0, 1 and 2 are the smallest: dropped, and the pair of 0 and 1 with them.
        assert_eq!(block.adjacency, vec![[0, 1], [0, (n - 4) as u8]]);
        let bytes = block.to_bytes();
        assert_eq!(Block::parse(&bytes, 4).unwrap(), block);
        assert!(Block::parse(&bytes[..bytes.len() - 1], 4).is_err());
        assert!(Block::parse(&bytes, 5).is_err());
        let mut extra = bytes.clone();
        extra.push(0);
        assert!(Block::parse(&extra, 4).is_err());

        // With views: each keeps its row and its largest regions, the block's bytes are the
        // same, and the views' bytes round-trip on their own.
        let mut view = artifact.clone();
        view.object = vec![0.25, 1.0, 0.0];
        view.regions.truncate(2);
        view.adjacency.clear();
        let with_views = Block::with_views(&artifact, &[view.clone(), view]);
        assert_eq!(with_views.regions, block.regions);
        assert_eq!(with_views.views.len(), 2);
        assert_eq!(with_views.views[0].row, vec![128, 255, 0]);
        assert_eq!(with_views.views[0].block.regions.len(), 2);
        assert!(with_views.views[0].block.adjacency.is_empty());
        assert_eq!(with_views.to_bytes(), bytes);
        assert!(block.views_to_bytes().is_empty());
        let views = with_views.views_to_bytes();
        assert_eq!(
            Block::parse_views(&views, 2, 4, 3).unwrap(),
            with_views.views
        );
        assert_eq!(Block::parse_views(&[], 0, 4, 3).unwrap(), vec![]);
        for len in [views.len() - 1, views.len() / 2] {
            assert!(
                Block::parse_views(&views[..len], 2, 4, 3).is_err(),
                "cut at {len}"
            );
        }
        assert!(Block::parse_views(&views, 1, 4, 3).is_err());
        assert!(Block::parse_views(&views, 3, 4, 3).is_err());
        assert!(Block::parse_views(&views, 2, 4, 4).is_err());
        assert!(Block::parse_views(&views, MAX_VIEWS + 1, 4, 3).is_err());
        let mut extra = views;
        extra.push(0);
        assert!(Block::parse_views(&extra, 2, 4, 3).is_err());
    }
}
