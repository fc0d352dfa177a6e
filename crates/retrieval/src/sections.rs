//! A retrieval index: one artifact file with three sections, so that a query reads the
//! catalogue and the object table whole and then only the region blocks of its candidates.
//!
//! - [`IndexCatalog`]: what was indexed, how (the pipeline's parameter text and the descriptor
//!   layouts), and where each object's region block lies;
//! - [`IndexObjects`]: one fixed-length row of quantised whole-object histograms per object;
//! - [`IndexRegions`]: each object's region block and then its views, back to back, each part
//!   checked by its own digest (they are read by byte range, which the section checksum cannot
//!   cover; a whole-object query reads the blocks alone).
//!
//! The byte layouts of rows and blocks are [`crate::encode`]'s; the artifact container stores
//! these sections (their encodings come with the `wincode` feature) and [`check_sections`]
//! checks them together after [`IndexCatalog::validate`] and [`IndexObjects::validate`] checked
//! each alone.
//!
//! [`check_sections`]: crate::index::check_sections

use morphoseg_mesh::InvariantError;
use morphoseg_mesh::descriptors::DescriptorLayout;

/// Version of the index content (rows, blocks, quantisation, and what the stored segment
/// parameters mean); an index of another version is refused with a request to rebuild it.
/// 2: the segment parameters gained the thickness contrast, on by default, which a version-1
/// index's parameter text (written without it) would now read as on. 3: the region blocks
/// end with the object's views, and the catalogue says how many directions they were seen
/// from. 4: the views follow the block with a digest of their own, so that a whole-object
/// query reads the blocks alone.
pub const INDEX_VERSION: u32 = 4;

/// One indexed object.
#[derive(Clone, Debug, Default, PartialEq)]
#[cfg_attr(feature = "wincode", derive(wincode::SchemaWrite, wincode::SchemaRead))]
pub struct IndexEntry {
    /// The mesh path as given when it was indexed.
    pub path: String,
    /// Digest of the mesh file's bytes.
    pub source: [u8; 32],
    /// Regions in its block.
    pub regions: u32,
    /// Views in its block.
    pub views: u16,
    /// Offset of its block in the region section's bytes.
    pub block_offset: u64,
    /// Length of its block.
    pub block_len: u32,
    /// First 16 bytes of the block's BLAKE3 digest.
    pub block_digest: [u8; 16],
    /// Length of its views, stored right after its block (0 without views).
    pub views_len: u32,
    /// First 16 bytes of the views' BLAKE3 digest.
    pub views_digest: [u8; 16],
    /// Share of the object's edges on a boundary (0: closed).
    pub boundary_fraction: f32,
}

/// The index's table of contents.
#[derive(Clone, Debug, Default, PartialEq)]
#[cfg_attr(feature = "wincode", derive(wincode::SchemaWrite, wincode::SchemaRead))]
pub struct IndexCatalog {
    /// [`INDEX_VERSION`] of the writer.
    pub version: u32,
    /// The parameters every object was segmented and described with, as pipeline-file text:
    /// queries and additions are processed the same way.
    pub pipeline: String,
    /// Layout of the object rows.
    pub object_layout: DescriptorLayout,
    /// Layout of the region descriptors in the blocks.
    pub region_layout: DescriptorLayout,
    /// Directions each object was seen from for its views (0: no views); an object has one
    /// view per direction that sees some of it.
    pub views: u16,
    /// The objects, in index order.
    pub entries: Vec<IndexEntry>,
}

/// Quantised whole-object descriptors, one row per entry.
#[derive(Clone, Debug, Default, PartialEq)]
#[cfg_attr(feature = "wincode", derive(wincode::SchemaWrite, wincode::SchemaRead))]
pub struct IndexObjects {
    /// Bytes per row.
    pub row_len: u32,
    /// Rows back to back.
    pub rows: Vec<u8>,
}

/// The region blocks, each followed by its object's views, back to back.
#[derive(Clone, Debug, Default, PartialEq)]
#[cfg_attr(feature = "wincode", derive(wincode::SchemaWrite, wincode::SchemaRead))]
pub struct IndexRegions {
    /// The blocks and views.
    pub blocks: Vec<u8>,
}

impl IndexRegions {
    /// Where byte `offset` of [`IndexRegions::blocks`] lies in the section's payload (after the
    /// sequence's length prefix), for range reads.
    pub const PAYLOAD_PREFIX: u64 = 8;

    /// What a search reads of `entry` ([`IndexEntry::read_len`] bytes at its offset); `None`
    /// when they lie outside the blocks.
    #[must_use]
    pub fn read(&self, entry: &IndexEntry, with_views: bool) -> Option<&[u8]> {
        let start = usize::try_from(entry.block_offset).ok()?;
        let len = usize::try_from(entry.read_len(with_views)).ok()?;
        self.blocks.get(start..start.checked_add(len)?)
    }
}

impl IndexEntry {
    /// Bytes the object takes in [`IndexRegions::blocks`]: its block, then its views.
    #[must_use]
    pub fn stored_len(&self) -> u64 {
        u64::from(self.block_len) + u64::from(self.views_len)
    }

    /// Length of what a search reads from [`IndexEntry::block_offset`]: the block, and the
    /// views after it when `with_views`.
    #[must_use]
    pub fn read_len(&self, with_views: bool) -> u64 {
        if with_views {
            self.stored_len()
        } else {
            u64::from(self.block_len)
        }
    }
}

/// The first 16 bytes of a block's (or views') digest.
#[must_use]
pub fn block_digest(block: &[u8]) -> [u8; 16] {
    let digest = blake3::hash(block);
    std::array::from_fn(|i| digest.as_bytes()[i])
}

impl IndexCatalog {
    /// Checks the version, the layouts, the view counts and that the blocks follow each other.
    pub fn validate(&self) -> Result<(), InvariantError> {
        if self.version != INDEX_VERSION {
            // Reported by the reader, which knows to ask for a rebuild; here only a guard.
            return Err(InvariantError::Other(format!(
                "index content version {}, this build reads version {INDEX_VERSION}",
                self.version
            )));
        }
        self.object_layout.validate()?;
        self.region_layout.validate()?;
        if usize::from(self.views) > crate::encode::MAX_VIEWS {
            return Err(InvariantError::Other(format!(
                "{} views per object, at most {} are read",
                self.views,
                crate::encode::MAX_VIEWS
            )));
        }
        let mut next = 0u64;
        for (i, entry) in self.entries.iter().enumerate() {
            if entry.block_offset != next {
                return Err(InvariantError::Other(format!(
                    "index entry {i} ({}): its region block starts at {}, expected {next}",
                    entry.path, entry.block_offset
                )));
            }
            if entry.views > self.views {
                return Err(InvariantError::Other(format!(
                    "index entry {i} ({}): {} views, the index has {} directions",
                    entry.path, entry.views, self.views
                )));
            }
            if entry.views == 0 && entry.views_len != 0 {
                return Err(InvariantError::Other(format!(
                    "index entry {i} ({}): {} bytes of views where it has none",
                    entry.path, entry.views_len
                )));
            }
            next += entry.stored_len();
        }
        Ok(())
    }
}

impl IndexObjects {
    /// Checks that the rows are whole.
    pub fn validate(&self) -> Result<(), InvariantError> {
        if self.row_len == 0 || !self.rows.len().is_multiple_of(self.row_len as usize) {
            return Err(InvariantError::Other(format!(
                "object table: {} bytes is not a whole number of {}-byte rows",
                self.rows.len(),
                self.row_len
            )));
        }
        Ok(())
    }
}
