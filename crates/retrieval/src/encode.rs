//! Descriptors as index bytes: quantised histograms and per-object region blocks.
//!
//! A region block, little endian: region count `n` (u16), adjacent pair count `m` (u16); then
//! per region its area fraction (f32), its mean cord over the object's (f32), its centroid
//! relative to the object's centroid in object mean cords (3 × f32) and its quantised
//! histograms (the region layout's length in bytes); then `m` pairs of region positions (u8,
//! u8). Regions are the object's largest, at most [`MAX_REGIONS`], largest first.

use morphoseg_mesh::descriptors::{Descriptors, Frame, RegionDescriptor};

/// Regions kept per object: the largest by area (the rest are small and their share of the
/// area is left unmatched).
pub const MAX_REGIONS: usize = 32;

const BLOCK_HEADER: usize = 4;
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
}

impl Block {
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
        Self { regions, adjacency }
    }

    /// The block's bytes.
    #[must_use]
    pub fn to_bytes(&self) -> Vec<u8> {
        let mut bytes = Vec::new();
        bytes.extend_from_slice(&(self.regions.len() as u16).to_le_bytes());
        bytes.extend_from_slice(&(self.adjacency.len() as u16).to_le_bytes());
        for region in &self.regions {
            bytes.extend_from_slice(&region.area_fraction.to_le_bytes());
            bytes.extend_from_slice(&region.scale.to_le_bytes());
            for c in region.centroid {
                bytes.extend_from_slice(&c.to_le_bytes());
            }
            bytes.extend_from_slice(&region.shape);
        }
        for pair in &self.adjacency {
            bytes.extend_from_slice(pair);
        }
        bytes
    }

    /// Parses a block whose regions have `shape_len` histogram bytes each.
    pub fn parse(bytes: &[u8], shape_len: usize) -> Result<Self, String> {
        if bytes.len() < BLOCK_HEADER {
            return Err(format!("region block of {} bytes", bytes.len()));
        }
        let n = usize::from(u16::from_le_bytes([bytes[0], bytes[1]]));
        let m = usize::from(u16::from_le_bytes([bytes[2], bytes[3]]));
        let expected = BLOCK_HEADER + n * (REGION_HEADER + shape_len) + 2 * m;
        if n > MAX_REGIONS || bytes.len() != expected {
            return Err(format!(
                "region block of {} bytes for {n} regions and {m} pairs",
                bytes.len()
            ));
        }
        let f32_at =
            |o: usize| f32::from_le_bytes([bytes[o], bytes[o + 1], bytes[o + 2], bytes[o + 3]]);
        let mut regions = Vec::with_capacity(n);
        let mut o = BLOCK_HEADER;
        for _ in 0..n {
            regions.push(EncodedRegion {
                area_fraction: f32_at(o),
                scale: f32_at(o + 4),
                centroid: std::array::from_fn(|k| f32_at(o + 8 + 4 * k)),
                shape: bytes[o + REGION_HEADER..o + REGION_HEADER + shape_len].to_vec(),
            });
            o += REGION_HEADER + shape_len;
        }
        let adjacency: Vec<[u8; 2]> = bytes[o..].chunks_exact(2).map(|p| [p[0], p[1]]).collect();
        if adjacency
            .iter()
            .any(|&[a, b]| a >= b || usize::from(b) >= n)
        {
            return Err("region block: adjacency names a region it does not hold".into());
        }
        if regions.iter().any(|r| {
            !(r.area_fraction.is_finite()
                && r.area_fraction >= 0.0
                && r.scale.is_finite()
                && r.centroid.iter().all(|c| c.is_finite()))
        }) {
            return Err("region block: a region's area or scale is not a finite number".into());
        }
        Ok(Self { regions, adjacency })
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
    }
}
