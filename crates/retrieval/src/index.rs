//! Building, extending and searching an index.
//!
//! A search scores every object row (rayon over the rows; a bounded search only the rows whose
//! lower bound can compete, see [`crate::bounds`]), keeps the best candidates, asks
//! the caller for their region blocks and re-ranks them with the region-set distance. Ties
//! are broken by index order, so results do not depend on the thread count.

use crate::sections::{
    INDEX_VERSION, IndexCatalog, IndexEntry, IndexObjects, IndexRegions, block_digest,
};
use morphoseg_mesh::descriptors::{DescriptorLayout, Descriptors, RegionDescriptor};
use rayon::prelude::*;

use crate::bounds::RowBounds;
use crate::distance::{
    Geometry, Prepared, QueryRegions, RegionSetDistance, Ways, Weights, region_set, weigh,
};
use crate::encode::{Block, EncodedRegion, MAX_REGIONS, MAX_VIEWS, View, quantise};

/// Why an index could not be built, extended or searched.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum SearchError {
    /// The descriptors were measured with other bins than the index's.
    #[error("descriptors of layout {found:?} cannot join an index of layout {expected:?}")]
    Layout {
        /// The index's layout.
        expected: DescriptorLayout,
        /// The descriptors'.
        found: DescriptorLayout,
    },
    /// The index has no object.
    #[error("the index is empty: add meshes with `morphoseg index add`")]
    Empty,
    /// `--regions` named a label the query does not have.
    #[error("the query has no region {label} (its regions: {available})")]
    UnknownRegion {
        /// The label asked for.
        label: u32,
        /// The labels it has, in words.
        available: String,
    },
    /// A region block is damaged or does not match the catalogue.
    #[error("index entry {entry} ({path}): {message}")]
    Block {
        /// Its position.
        entry: usize,
        /// Its path.
        path: String,
        /// What is wrong.
        message: String,
    },
    /// The sections do not agree with each other.
    #[error("damaged index: {0}")]
    Inconsistent(String),
    /// An object with more views than its index takes, or indexes of other view counts
    /// joined.
    #[error("{found} views per object where the index has {expected} (at most {MAX_VIEWS})")]
    Views {
        /// The index's directions per object.
        expected: u16,
        /// The views found.
        found: usize,
    },
}

/// Accumulates objects into the three sections of an index.
#[derive(Clone, Debug)]
pub struct IndexBuilder {
    catalog: IndexCatalog,
    rows: Vec<u8>,
    blocks: Vec<u8>,
}

impl IndexBuilder {
    /// An empty index of objects processed with `pipeline` (parameter text) into `layouts`
    /// (object, region), each seen from `views` directions (at most [`MAX_VIEWS`], which [`IndexBuilder::add`] checks).
    #[must_use]
    pub fn new(
        pipeline: String,
        object_layout: DescriptorLayout,
        region_layout: DescriptorLayout,
        views: u16,
    ) -> Self {
        Self {
            catalog: IndexCatalog {
                version: INDEX_VERSION,
                pipeline,
                object_layout,
                region_layout,
                views,
                entries: Vec::new(),
            },
            rows: Vec::new(),
            blocks: Vec::new(),
        }
    }

    /// Continues an existing index (its sections as read).
    pub fn from_sections(
        catalog: IndexCatalog,
        objects: IndexObjects,
        regions: IndexRegions,
    ) -> Result<Self, SearchError> {
        check_sections(&catalog, &objects)?;
        let blocks_len: u64 = catalog.entries.iter().map(IndexEntry::stored_len).sum();
        if blocks_len != regions.blocks.len() as u64 {
            return Err(SearchError::Inconsistent(format!(
                "the catalogue's region blocks take {blocks_len} bytes, the region table has {}",
                regions.blocks.len()
            )));
        }
        Ok(Self {
            catalog,
            rows: objects.rows,
            blocks: regions.blocks,
        })
    }

    /// Objects so far.
    #[must_use]
    pub fn len(&self) -> usize {
        self.catalog.entries.len()
    }

    /// True before the first object.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.catalog.entries.is_empty()
    }

    /// The catalogue so far.
    #[must_use]
    pub fn catalog(&self) -> &IndexCatalog {
        &self.catalog
    }

    /// Appends one object, with its views (as many as the index's directions saw something
    /// of it, at most [`IndexCatalog::views`]).
    pub fn add(
        &mut self,
        path: String,
        source: [u8; 32],
        descriptors: &Descriptors,
        views: &[Descriptors],
    ) -> Result<(), SearchError> {
        for described in std::iter::once(descriptors).chain(views) {
            for (expected, found) in [
                (self.catalog.object_layout, described.object_layout),
                (self.catalog.region_layout, described.region_layout),
            ] {
                if expected != found {
                    return Err(SearchError::Layout { expected, found });
                }
            }
        }
        if views.len() > usize::from(self.catalog.views).min(MAX_VIEWS) {
            return Err(SearchError::Views {
                expected: self.catalog.views,
                found: views.len(),
            });
        }
        let count = views.len() as u16;
        let block = Block::with_views(descriptors, views);
        let (views, block) = (block.views_to_bytes(), block.to_bytes());
        self.catalog.entries.push(IndexEntry {
            path,
            source,
            regions: descriptors.regions.len().min(MAX_REGIONS) as u32,
            views: count,
            block_offset: self.blocks.len() as u64,
            block_len: block.len() as u32,
            block_digest: block_digest(&block),
            views_len: views.len() as u32,
            views_digest: block_digest(&views),
            boundary_fraction: descriptors.boundary_fraction as f32,
        });
        self.rows.extend(quantise(&descriptors.object));
        self.blocks.extend(block);
        self.blocks.extend(views);
        Ok(())
    }

    /// Appends every object of `other` after this index's, as if each had been added here in
    /// its order: the merged sections are those of one build over both lists of meshes. Both
    /// must have the same layouts (and, checked by the caller, parameters).
    pub fn append(&mut self, other: Self) -> Result<(), SearchError> {
        if self.catalog.views != other.catalog.views {
            return Err(SearchError::Views {
                expected: self.catalog.views,
                found: usize::from(other.catalog.views),
            });
        }
        for (expected, found) in [
            (self.catalog.object_layout, other.catalog.object_layout),
            (self.catalog.region_layout, other.catalog.region_layout),
        ] {
            if expected != found {
                return Err(SearchError::Layout { expected, found });
            }
        }
        let shift = self.blocks.len() as u64;
        self.catalog
            .entries
            .extend(other.catalog.entries.into_iter().map(|entry| IndexEntry {
                block_offset: entry.block_offset + shift,
                ..entry
            }));
        self.rows.extend(other.rows);
        self.blocks.extend(other.blocks);
        Ok(())
    }

    /// The objects whose path `keep` accepts, in order, and the paths of the others.
    pub fn retain(self, keep: impl Fn(&str) -> bool) -> Result<(Self, Vec<String>), SearchError> {
        if self.catalog.entries.iter().all(|e| keep(&e.path)) {
            return Ok((self, Vec::new()));
        }
        let Self {
            catalog,
            rows,
            blocks,
        } = self;
        let IndexCatalog {
            version,
            pipeline,
            object_layout,
            region_layout,
            views,
            entries,
        } = catalog;
        let row_len = object_layout.len();
        let mut kept = Self::new(pipeline, object_layout, region_layout, views);
        kept.catalog.version = version;
        let mut dropped = Vec::new();
        for (i, entry) in entries.into_iter().enumerate() {
            if !keep(&entry.path) {
                dropped.push(entry.path);
                continue;
            }
            let start = usize::try_from(entry.block_offset).unwrap_or(usize::MAX);
            let block = usize::try_from(entry.stored_len())
                .ok()
                .and_then(|len| start.checked_add(len))
                .and_then(|end| blocks.get(start..end));
            let row = rows.get(i * row_len..(i + 1) * row_len);
            let (Some(block), Some(row)) = (block, row) else {
                return Err(SearchError::Inconsistent(format!(
                    "entry {i} ({}) lies outside the tables",
                    entry.path
                )));
            };
            kept.rows.extend_from_slice(row);
            kept.catalog.entries.push(IndexEntry {
                block_offset: kept.blocks.len() as u64,
                ..entry
            });
            kept.blocks.extend_from_slice(block);
        }
        Ok((kept, dropped))
    }

    /// The three sections.
    #[must_use]
    pub fn finish(self) -> (IndexCatalog, IndexObjects, IndexRegions) {
        let row_len = self.catalog.object_layout.len() as u32;
        (
            self.catalog,
            IndexObjects {
                row_len,
                rows: self.rows,
            },
            IndexRegions {
                blocks: self.blocks,
            },
        )
    }
}

/// Checks that the object table has one row of the catalogue's layout per entry.
pub fn check_sections(catalog: &IndexCatalog, objects: &IndexObjects) -> Result<(), SearchError> {
    let row_len = catalog.object_layout.len();
    if objects.row_len as usize != row_len || objects.rows.len() != row_len * catalog.entries.len()
    {
        return Err(SearchError::Inconsistent(format!(
            "{} objects in the catalogue, {} bytes of {}-byte rows in the object table",
            catalog.entries.len(),
            objects.rows.len(),
            objects.row_len
        )));
    }
    Ok(())
}

/// How a query is compared.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Mode {
    /// Regions when the query is open (a fragment or a partial scan) or restricted to some
    /// regions, else object.
    #[default]
    Auto,
    /// Whole object against whole object: object distance plus the symmetric region-set
    /// distance.
    Object,
    /// The query's regions matched into each object's (a part finds the whole).
    Regions,
}

impl Mode {
    /// The mode's name (`auto`, `object`, `regions`), as the CLI and the Python package take it.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Self::Auto => "auto",
            Self::Object => "object",
            Self::Regions => "regions",
        }
    }

    /// The mode named `name` (as [`Mode::name`] gives it).
    #[must_use]
    pub fn from_name(name: &str) -> Option<Self> {
        [Self::Auto, Self::Object, Self::Regions]
            .into_iter()
            .find(|m| m.name() == name)
    }
}

/// A query: a described mesh, optionally restricted to some of its region labels.
#[derive(Clone, Copy, Debug)]
pub struct Query<'a> {
    /// Its descriptors.
    pub descriptors: &'a Descriptors,
    /// Region labels to match (regions mode); `None`: all.
    pub regions: Option<&'a [u32]>,
    /// How to compare.
    pub mode: Mode,
}

/// The weights of each mode: whole objects and queries compared region by region are weighed
/// apart, each set chosen by cross-validation on its own kind of query.
#[derive(Clone, Debug, PartialEq)]
pub struct ModeWeights {
    /// Whole objects ([`Mode::Object`]).
    pub object: Weights,
    /// Queries compared region by region ([`Mode::Regions`]: fragments, scans).
    pub regions: Weights,
}

impl ModeWeights {
    /// The same weights in both modes.
    #[must_use]
    pub fn same(weights: Weights) -> Self {
        Self {
            object: weights.clone(),
            regions: weights,
        }
    }

    /// The weights of `mode` (resolved; `Auto` counts as the object mode).
    #[must_use]
    pub fn of(&self, mode: Mode) -> &Weights {
        match mode {
            Mode::Regions => &self.regions,
            Mode::Object | Mode::Auto => &self.object,
        }
    }
}

impl Default for ModeWeights {
    fn default() -> Self {
        Self {
            object: Weights::default(),
            regions: Weights::fragments(),
        }
    }
}

/// Search settings.
#[derive(Clone, Debug, PartialEq)]
pub struct SearchParams {
    /// Results wanted.
    pub k: usize,
    /// Objects re-ranked with their region blocks (at least `k`).
    pub candidates: usize,
    /// Weights of the distances, per mode.
    pub weights: ModeWeights,
    /// In auto mode, a query with more than this share of boundary edges is open.
    pub open_boundary: f32,
}

impl Default for SearchParams {
    fn default() -> Self {
        Self {
            k: 10,
            candidates: 256,
            weights: ModeWeights::default(),
            open_boundary: 0.0,
        }
    }
}

impl SearchParams {
    /// The part weights the first pass ranks every object by in `mode` (resolved):
    /// [`ranking_weights`] of that mode's own weights.
    #[must_use]
    pub fn ranking_weights(&self, mode: Mode) -> &[f32; 6] {
        ranking_weights(mode, self.weights.of(mode))
    }
}

/// One result.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hit {
    /// Position in the index.
    pub entry: usize,
    /// Distance to the query (smaller is closer).
    pub distance: f32,
}

/// The mode a query runs in.
#[must_use]
pub fn resolve_mode(query: &Query<'_>, params: &SearchParams) -> Mode {
    match query.mode {
        Mode::Auto if query.regions.is_some() => Mode::Regions,
        Mode::Auto if query.descriptors.boundary_fraction as f32 > params.open_boundary => {
            Mode::Regions
        }
        Mode::Auto => Mode::Object,
        mode => mode,
    }
}

/// The query's regions with the labels asked for (all by default), at most [`MAX_REGIONS`],
/// largest first, ready to be matched: a region with an edge on the query's open boundary
/// (the edge of a fragment or scan) weighs [`Weights::cut`] times its area share.
pub fn query_regions(
    geometry: &Geometry,
    descriptors: &Descriptors,
    labels: Option<&[u32]>,
    weights: &Weights,
) -> Result<QueryRegions, SearchError> {
    let (block, cut) = query_parts(descriptors, labels)?;
    Ok(QueryRegions::with_cut(geometry, &block, &cut, weights.cut))
}

/// The regions of [`query_regions`] as a block, and for each whether it touches the query's
/// open boundary.
pub(crate) fn query_parts(
    descriptors: &Descriptors,
    labels: Option<&[u32]>,
) -> Result<(Block, Vec<bool>), SearchError> {
    let chosen = chosen_regions(descriptors, labels)?;
    let cut = chosen.iter().map(|r| r.boundary_edges > 0).collect();
    Ok((block_of(descriptors, &chosen), cut))
}

fn block_of(descriptors: &Descriptors, chosen: &[&RegionDescriptor]) -> Block {
    Block {
        regions: chosen
            .iter()
            .map(|r| EncodedRegion::of(r, &descriptors.frame))
            .collect(),
        ..Block::default()
    }
}

/// The regions with `labels` (all when `None`), largest first, at most [`MAX_REGIONS`].
fn chosen_regions<'a>(
    descriptors: &'a Descriptors,
    labels: Option<&[u32]>,
) -> Result<Vec<&'a RegionDescriptor>, SearchError> {
    let mut chosen: Vec<&RegionDescriptor> = match labels {
        None => descriptors.regions.iter().collect(),
        Some(labels) => labels
            .iter()
            .map(|&label| {
                descriptors
                    .regions
                    .iter()
                    .find(|r| r.label == label)
                    .ok_or_else(|| SearchError::UnknownRegion {
                        label,
                        available: describe_labels(descriptors),
                    })
            })
            .collect::<Result<_, _>>()?,
    };
    chosen.sort_by(|a, b| {
        b.area_fraction
            .total_cmp(&a.area_fraction)
            .then(a.label.cmp(&b.label))
    });
    chosen.dedup_by_key(|r| r.label);
    chosen.truncate(MAX_REGIONS);
    Ok(chosen)
}

fn describe_labels(descriptors: &Descriptors) -> String {
    let labels: Vec<u32> = descriptors.regions.iter().map(|r| r.label).collect();
    match labels.as_slice() {
        [] => "none".into(),
        [only] => only.to_string(),
        [first, .., last] if labels.windows(2).all(|w| w[1] == w[0] + 1) => {
            format!("{first} to {last}")
        }
        _ => labels
            .iter()
            .map(u32::to_string)
            .collect::<Vec<_>>()
            .join(", "),
    }
}

/// The weights of the object descriptors' parts in `mode` (resolved).
#[must_use]
pub fn part_weights(mode: Mode, weights: &Weights) -> &[f32; 6] {
    match mode {
        Mode::Regions => &weights.partial,
        Mode::Object | Mode::Auto => &weights.object,
    }
}

/// The part weights [`search`]'s first pass ranks every object by in `mode` (resolved): the
/// mode's own, or the object weights when the mode gives the parts none.
#[must_use]
pub fn ranking_weights(mode: Mode, weights: &Weights) -> &[f32; 6] {
    let own = part_weights(mode, weights);
    if own.iter().all(|w| *w == 0.0) {
        &weights.object
    } else {
        own
    }
}

/// The ways [`combine`] reads a region-set distance in `mode` (resolved).
fn ways_read_by(mode: Mode) -> Ways {
    match mode {
        Mode::Regions => Ways::QueryToObject,
        Mode::Object | Mode::Auto => Ways::Both,
    }
}

/// A query's distance to one object in `mode` (resolved), from the distances of their object
/// descriptors' parts and their region-set distances: object mode weighs the parts and adds
/// the symmetric region-set distance; regions mode matches the query's regions into the
/// object's and adds the parts with the partial-query weights (the parts a fragment shares
/// with its whole, such as the shape-index histogram).
#[must_use]
pub fn combine(mode: Mode, weights: &Weights, parts: &[f32; 6], set: RegionSetDistance) -> f32 {
    let object = weigh(parts, part_weights(mode, weights));
    match mode {
        Mode::Regions => object + set.query_to_object,
        Mode::Object | Mode::Auto => {
            object + weights.region_set * 0.5 * (set.query_to_object + set.object_to_query)
        }
    }
}

/// The best `params.k` objects for `query`, best first. `fetch(entry, with_views)` returns the
/// [`IndexEntry::read_len`] bytes at the entry's block offset: its region block, then its views
/// when `with_views` (asked for fragment queries only); both are checked here against the
/// catalogue's digests.
///
/// Scores every row; [`search_bounded`] answers the queries of a large index faster, with the
/// same results.
pub fn search(
    catalog: &IndexCatalog,
    objects: &IndexObjects,
    query: &Query<'_>,
    params: &SearchParams,
    fetch: impl FnMut(usize, bool) -> Result<Vec<u8>, String>,
) -> Result<Vec<Hit>, SearchError> {
    search_rows(catalog, objects, None, query, params, fetch)
}

/// [`search`] with the lower bounds of `bounds` (made once per index, [`RowBounds::new`]):
/// the exact first-pass distance is computed only for the rows whose bound could put them
/// among the candidates; the results are [`search`]'s.
pub fn search_bounded(
    catalog: &IndexCatalog,
    objects: &IndexObjects,
    bounds: &RowBounds,
    query: &Query<'_>,
    params: &SearchParams,
    fetch: impl FnMut(usize, bool) -> Result<Vec<u8>, String>,
) -> Result<Vec<Hit>, SearchError> {
    search_rows(catalog, objects, Some(bounds), query, params, fetch)
}

/// One first-pass candidate: its ranking distance, entry and part distances.
pub(crate) type Candidate = (f32, usize, [f32; 6]);

/// Row `entry` (its bytes `row`) as a candidate: its exact part distances and their weighted
/// sum.
pub(crate) fn score(
    geometry: &Geometry,
    query: &Prepared,
    weights: &[f32; 6],
    entry: usize,
    row: &[u8],
) -> Candidate {
    let parts = geometry.parts(query, row);
    (weigh(&parts, weights), entry, parts)
}

fn by_rank(a: &Candidate, b: &Candidate) -> std::cmp::Ordering {
    a.0.total_cmp(&b.0).then(a.1.cmp(&b.1))
}

/// The `candidates` best rows by their ranking distance (ties by entry), best first.
pub(crate) fn keep_best(mut scored: Vec<Candidate>, candidates: usize) -> Vec<Candidate> {
    if candidates < scored.len() {
        scored.select_nth_unstable_by(candidates, by_rank);
        scored.truncate(candidates);
    }
    scored.sort_by(by_rank);
    scored
}

/// The first pass over every row.
fn scan_all(
    geometry: &Geometry,
    rows: &[u8],
    row_len: usize,
    query: &Prepared,
    weights: &[f32; 6],
    candidates: usize,
) -> Vec<Candidate> {
    let scored: Vec<Candidate> = rows
        .par_chunks_exact(row_len)
        .enumerate()
        .map(|(entry, row)| score(geometry, query, weights, entry, row))
        .collect();
    keep_best(scored, candidates)
}

/// Entry `entry`'s block as `fetch` returns it, checked against its digests, with its views
/// when `with_views`.
fn read_block(
    catalog: &IndexCatalog,
    entry: usize,
    with_views: bool,
    row_len: usize,
    fetch: &mut impl FnMut(usize, bool) -> Result<Vec<u8>, String>,
) -> Result<Block, String> {
    let info = &catalog.entries[entry];
    let bytes = fetch(entry, with_views)?;
    if bytes.len() as u64 != info.read_len(with_views) {
        return Err(format!(
            "{} bytes read where the catalogue says {}",
            bytes.len(),
            info.read_len(with_views)
        ));
    }
    let (block, views) = bytes.split_at(info.block_len as usize);
    if block_digest(block) != info.block_digest {
        return Err("region block checksum mismatch".into());
    }
    let shape_len = catalog.region_layout.len();
    let mut parsed = Block::parse(block, shape_len)?;
    if with_views {
        if info.views > catalog.views {
            return Err(format!(
                "{} views, the index has {} directions",
                info.views, catalog.views
            ));
        }
        if block_digest(views) != info.views_digest {
            return Err("views checksum mismatch".into());
        }
        parsed.views = Block::parse_views(views, usize::from(info.views), shape_len, row_len)?;
    }
    Ok(parsed)
}

/// What the second pass compares each candidate with.
struct SecondPass<'a> {
    mode: Mode,
    weights: &'a Weights,
    ways: Ways,
    /// Whether no region-set distance can be negative (with these weights).
    sets_never_negative: bool,
    object_geometry: &'a Geometry,
    region_geometry: &'a Geometry,
    query_row: &'a Prepared,
    regions: &'a QueryRegions,
}

impl SecondPass<'_> {
    /// The query's distance to a candidate of part distances `parts` and block `block`.
    fn distance(&self, parts: &[f32; 6], block: &Block) -> f32 {
        let (mode, weights) = (self.mode, self.weights);
        let to = |parts: &[f32; 6], block: &Block| {
            let set = region_set(
                self.region_geometry,
                weights,
                self.regions,
                block,
                self.ways,
            );
            combine(mode, weights, parts, set)
        };
        let whole = to(parts, block);
        if mode != Mode::Regions {
            return whole;
        }
        // A part of an object may look more like one side of it than like the whole. A view's
        // distance is at least that of its parts (when the region-set term is never
        // negative): one whose parts alone come to the nearest distance so far cannot be
        // nearer, and is not matched. Nearest bounds first.
        let mut views: Vec<(f32, [f32; 6], &View)> = block
            .views
            .iter()
            .map(|view| {
                let parts = self.object_geometry.parts(self.query_row, &view.row);
                let bound = combine(mode, weights, &parts, RegionSetDistance::ZERO);
                (bound, parts, view)
            })
            .collect();
        views.sort_by(|a, b| a.0.total_cmp(&b.0));
        views
            .into_iter()
            .fold(whole, |nearest, (bound, parts, view)| {
                if self.sets_never_negative && bound >= nearest {
                    nearest
                } else {
                    nearest.min(to(&parts, &view.block))
                }
            })
    }
}

fn search_rows(
    catalog: &IndexCatalog,
    objects: &IndexObjects,
    bounded: Option<&RowBounds>,
    query: &Query<'_>,
    params: &SearchParams,
    mut fetch: impl FnMut(usize, bool) -> Result<Vec<u8>, String>,
) -> Result<Vec<Hit>, SearchError> {
    check_sections(catalog, objects)?;
    for (expected, found) in [
        (catalog.object_layout, query.descriptors.object_layout),
        (catalog.region_layout, query.descriptors.region_layout),
    ] {
        if expected != found {
            return Err(SearchError::Layout { expected, found });
        }
    }
    if catalog.entries.is_empty() {
        return Err(SearchError::Empty);
    }
    let mode = resolve_mode(query, params);
    let weights = params.weights.of(mode);
    let object_geometry = Geometry::new(&catalog.object_layout);
    let region_geometry = Geometry::new(&catalog.region_layout);
    let query_bytes = quantise(&query.descriptors.object);
    let query_row = object_geometry.prepare(&query_bytes);
    let regions = query_regions(&region_geometry, query.descriptors, query.regions, weights)?;

    // First pass: candidates by the weighted part distances (by the object weights when the
    // mode gives the parts none). Bounds hold for finite weights that are not negative.
    let row_len = objects.row_len as usize;
    let ranking_weights = params.ranking_weights(mode);
    let candidates = params.candidates.max(params.k).min(catalog.entries.len());
    let weights_bound = ranking_weights.iter().all(|w| w.is_finite() && *w >= 0.0);
    let order = match bounded {
        Some(bounds) if (1..catalog.entries.len()).contains(&candidates) && weights_bound => {
            bounds.check(catalog)?;
            bounds.first_pass(
                &object_geometry,
                &objects.rows,
                &query_bytes,
                &query_row,
                ranking_weights,
                candidates,
            )
        }
        _ => scan_all(
            &object_geometry,
            &objects.rows,
            row_len,
            &query_row,
            ranking_weights,
            candidates,
        ),
    };

    // Second pass: re-rank the candidates with their regions (and views, for a fragment).
    let with_views = mode == Mode::Regions;
    let blocks = order
        .iter()
        .map(|&(_, entry, _)| {
            read_block(catalog, entry, with_views, row_len, &mut fetch).map_err(|message| {
                SearchError::Block {
                    entry,
                    path: catalog.entries[entry].path.clone(),
                    message,
                }
            })
        })
        .collect::<Result<Vec<Block>, SearchError>>()?;
    let second = SecondPass {
        mode,
        weights,
        ways: ways_read_by(mode),
        sets_never_negative: weights
            .region
            .iter()
            .chain([&weights.unmatched, &weights.cut])
            .all(|w| w.is_finite() && *w >= 0.0),
        object_geometry: &object_geometry,
        region_geometry: &region_geometry,
        query_row: &query_row,
        regions: &regions,
    };
    let mut hits: Vec<Hit> = order
        .par_iter()
        .zip(&blocks)
        .map(|(&(_, entry, parts), block)| Hit {
            entry,
            distance: second.distance(&parts, block),
        })
        .collect();
    hits.sort_by(|a, b| {
        a.distance
            .total_cmp(&b.distance)
            .then(a.entry.cmp(&b.entry))
    });
    hits.truncate(params.k);
    Ok(hits)
}

#[cfg(test)]
mod tests {
    use super::*;
    use morphoseg_mesh::descriptors::Frame;

    fn region(label: u32, area_fraction: f64, boundary_edges: u32) -> RegionDescriptor {
        RegionDescriptor {
            label,
            area_fraction,
            boundary_edges,
            frame: Frame {
                scale: 1.0,
                ..Frame::default()
            },
            shape: Vec::new(),
        }
    }

    #[test]
    fn query_regions_are_largest_first_and_know_which_are_cut() {
        let descriptors = Descriptors {
            frame: Frame {
                scale: 1.0,
                ..Frame::default()
            },
            regions: vec![region(0, 0.2, 3), region(1, 0.5, 0), region(2, 0.3, 1)],
            ..Descriptors::default()
        };
        let (block, cut) = query_parts(&descriptors, None).unwrap();
        let areas: Vec<f32> = block.regions.iter().map(|r| r.area_fraction).collect();
        assert_eq!(areas, [0.5, 0.3, 0.2]);
        assert_eq!(cut, [false, true, true]);
        let (block, cut) = query_parts(&descriptors, Some(&[0, 1])).unwrap();
        assert_eq!(block.regions.len(), 2);
        assert_eq!(cut, [false, true]);
        assert!(matches!(
            query_parts(&descriptors, Some(&[7])),
            Err(SearchError::UnknownRegion { label: 7, .. })
        ));
    }
}
