//! A retrieval index in PostgreSQL with pgvector, for collections that outgrow one file.
//!
//! `push` writes an index's objects into `<table>_objects` — per object its catalogue entry,
//! its quantised row and region block (as bytes), and two ranking vectors
//! ([`Geometry::ranking_vector`] under the object mode's and the regions mode's part weights)
//! each under an HNSW index — and the index's parameters into `<table>_meta`; the rows go in
//! by one binary `COPY`, and the HNSW indexes are built after them. `search` asks the database
//! for the nearest rows of the query's ranking vector (four times as many as the search
//! re-ranks, at most 1,000), runs the exact first pass on those rows and hands the objects it
//! keeps to the file index's own [`search`]: the same distances,
//! the same order, and the same results as the file whenever the rows the database returned
//! hold the file search's first-pass candidates (95 of 95 rankings on the labelled subset; the
//! HNSW recall decides it on large collections).
//!
//! Owns the SQL and nothing else: it depends on the model and the retrieval crate, never on the
//! pipeline or a front end; it touches no file.

use std::fmt::Write as _;
use std::io::Write as _;

use morphoseg_mesh::descriptors::DescriptorLayout;
use morphoseg_retrieval::distance::Geometry;
use morphoseg_retrieval::encode::quantise;
use morphoseg_retrieval::index::{SearchParams, resolve_mode};
use morphoseg_retrieval::sections::{
    INDEX_VERSION, IndexCatalog, IndexEntry, IndexObjects, IndexRegions,
};
use morphoseg_retrieval::{Mode, Query, SearchError, search};
use postgres::error::SqlState;
use postgres::{Client, NoTls};

/// Why the database could not be written or searched.
#[derive(Debug, thiserror::Error)]
pub enum DbError {
    /// The connection or a statement failed.
    #[error("database: {0}")]
    Postgres(#[from] postgres::Error),
    /// A table name that is not a plain identifier.
    #[error(
        "table name {0:?}: use lower-case letters, digits and underscores, starting with a letter (at most 40)"
    )]
    TableName(String),
    /// The tables hold an index of other parameters, layouts or weights.
    #[error(
        "table {table}: {what} differ from the index pushed before ({found} there, {expected} here)"
    )]
    Mismatch {
        /// The table prefix.
        table: String,
        /// What differs.
        what: &'static str,
        /// This index's.
        expected: String,
        /// The database's.
        found: String,
    },
    /// No index was pushed under that name.
    #[error("table {0}: no index here (push one with `morphoseg index push INDEX --db URL`)")]
    Missing(String),
    /// Tables written by a build of another index version.
    #[error(
        "table {table}: written by index version {found}, this build reads version {expected}: push the index again under another --table, or drop these tables"
    )]
    Version {
        /// The table prefix.
        table: String,
        /// The tables' version.
        found: i32,
        /// [`INDEX_VERSION`].
        expected: u32,
    },
    /// A row that does not read back.
    #[error("table {table}: entry {entry}: {message}")]
    Damaged {
        /// The table prefix.
        table: String,
        /// The entry.
        entry: i32,
        /// What is wrong.
        message: String,
    },
    /// Writing rows into the database failed.
    #[error("database: {0}")]
    Copy(#[from] std::io::Error),
    /// The search itself refused.
    #[error(transparent)]
    Search(#[from] SearchError),
}

/// Rows asked of the database per query vector, over the candidates the search re-ranks.
const OVERSAMPLE: usize = 4;

/// pgvector's largest `hnsw.ef_search`.
const MAX_EF_SEARCH: usize = 1000;

/// The most memory asked for an HNSW build (MB): what a graph of 1.4 million objects needs.
const MAX_BUILD_MEMORY_MB: u64 = 2048;

/// Bytes of `COPY` data sent at a time.
const COPY_BUFFER: usize = 1 << 20;

/// The start of PostgreSQL's binary `COPY` format: signature, flags, header extension.
const COPY_HEADER: &[u8] = b"PGCOPY\n\xff\r\n\0\0\0\0\0\0\0\0\0";

/// One row of a binary `COPY`, written field by field.
struct Tuple<'a> {
    buffer: &'a mut Vec<u8>,
}

impl<'a> Tuple<'a> {
    fn new(buffer: &'a mut Vec<u8>, fields: i16) -> Self {
        buffer.extend_from_slice(&fields.to_be_bytes());
        Self { buffer }
    }

    /// A field in its binary form (big-endian numbers, raw bytes for text and bytea).
    fn field(&mut self, bytes: &[u8]) {
        let len = i32::try_from(bytes.len()).unwrap_or(i32::MAX);
        self.buffer.extend_from_slice(&len.to_be_bytes());
        self.buffer.extend_from_slice(bytes);
    }

    /// A pgvector `vector` in its binary form: dimensions, a zero, the values.
    fn vector(&mut self, values: &[f32]) {
        let dims = i16::try_from(values.len()).unwrap_or(i16::MAX);
        let len = 4 + 4 * i32::from(dims);
        self.buffer.extend_from_slice(&len.to_be_bytes());
        self.buffer.extend_from_slice(&dims.to_be_bytes());
        self.buffer.extend_from_slice(&0i16.to_be_bytes());
        for v in values {
            self.buffer.extend_from_slice(&v.to_be_bytes());
        }
    }
}

/// What [`Database::push`] did.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Pushed {
    /// Objects written.
    pub added: usize,
    /// Objects skipped: their path was in the table already.
    pub skipped: usize,
    /// Objects in the table now.
    pub objects: usize,
}

/// The parameters a table's objects were processed and vectorised with.
#[derive(Clone, Debug, PartialEq)]
struct Meta {
    version: i32,
    pipeline: String,
    object_layout: String,
    region_layout: String,
    views: i32,
    weights: String,
}

/// A connection and the prefix of the index's tables.
pub struct Database {
    client: Client,
    table: String,
}

fn layout_text(layout: &DescriptorLayout) -> String {
    format!(
        "alpha {} beta {} rho {} egi_level {} shape_index {} d2 {}",
        layout.alpha, layout.beta, layout.rho, layout.egi_level, layout.shape_index, layout.d2
    )
}

/// The weights the ranking vectors were made with (and what they hold), as text.
fn weights_text(params: &SearchParams) -> String {
    format!(
        "object {:?} partial {:?}, histograms without the EGI",
        params.ranking_weights(Mode::Object),
        params.ranking_weights(Mode::Regions)
    )
}

/// pgvector's text form of a vector.
fn vector_text(vector: &[f32]) -> String {
    let mut text = String::with_capacity(vector.len() * 10 + 2);
    text.push('[');
    for (i, x) in vector.iter().enumerate() {
        if i > 0 {
            text.push(',');
        }
        let _ = write!(text, "{x}");
    }
    text.push(']');
    text
}

/// The ranking vector column of a (resolved) mode.
fn column(mode: Mode) -> &'static str {
    match mode {
        Mode::Regions => "partial",
        Mode::Object | Mode::Auto => "object",
    }
}

/// Refuses to extend tables made from an index of other parameters, layouts or weights.
fn same_meta(table: &str, ours: &Meta, theirs: &Meta) -> Result<(), DbError> {
    for (what, expected, found) in [
        (
            "versions",
            ours.version.to_string(),
            theirs.version.to_string(),
        ),
        (
            "pipeline parameters",
            ours.pipeline.clone(),
            theirs.pipeline.clone(),
        ),
        (
            "object layouts",
            ours.object_layout.clone(),
            theirs.object_layout.clone(),
        ),
        (
            "region layouts",
            ours.region_layout.clone(),
            theirs.region_layout.clone(),
        ),
        (
            "views per object",
            ours.views.to_string(),
            theirs.views.to_string(),
        ),
        (
            "ranking weights",
            ours.weights.clone(),
            theirs.weights.clone(),
        ),
    ] {
        if expected != found {
            // Multi-line values (the pipeline text): the first line that differs.
            let (expected, found) = expected
                .lines()
                .zip(found.lines())
                .find(|(a, b)| a != b)
                .map_or((expected.clone(), found.clone()), |(a, b)| {
                    (a.to_owned(), b.to_owned())
                });
            return Err(DbError::Mismatch {
                table: table.to_owned(),
                what,
                expected,
                found,
            });
        }
    }
    Ok(())
}

/// The two HNSW indexes, built after the rows are in (faster than growing the graphs row by
/// row) and with the graph in memory (pgvector's advice): the build's `maintenance_work_mem`
/// is raised, for this transaction only, to what the graph needs (never lowered). A parallel
/// build keeps that memory in shared memory, which a container may not have (Docker gives
/// 64 MB): when it runs out, the build is made again without parallel workers.
fn build_hnsw(
    tx: &mut postgres::Transaction<'_>,
    t: &str,
    objects: usize,
    dims: usize,
) -> Result<(), DbError> {
    // About 1.1 kB per object at 128 dimensions (the build overflowed 976 MB at 870,000
    // objects): each vector, its neighbour lists and their bookkeeping; with a margin.
    let graph_bytes = (objects as u64).saturating_mul(dims as u64 * 4 + 1024);
    let wanted = (graph_bytes >> 20).min(MAX_BUILD_MEMORY_MB);
    let current: i64 = tx
        .query_one(
            "SELECT pg_size_bytes(current_setting('maintenance_work_mem'))",
            &[],
        )?
        .get(0);
    if wanted > u64::try_from(current).unwrap_or(0) >> 20 {
        tx.batch_execute(&format!("SET LOCAL maintenance_work_mem = '{wanted}MB'"))?;
    }
    let create = format!(
        "CREATE INDEX {t}_objects_object ON {t}_objects USING hnsw (object vector_l2_ops);
         CREATE INDEX {t}_objects_partial ON {t}_objects USING hnsw (partial vector_l2_ops);"
    );
    let mut attempt = tx.transaction()?;
    match attempt.batch_execute(&create) {
        Ok(()) => attempt.commit()?,
        Err(e)
            if e.code() == Some(&SqlState::DISK_FULL)
                || e.code() == Some(&SqlState::OUT_OF_MEMORY) =>
        {
            attempt.rollback()?;
            tx.batch_execute("SET LOCAL max_parallel_maintenance_workers = 0")?;
            tx.batch_execute(&create)?;
        }
        Err(e) => return Err(e.into()),
    }
    Ok(())
}

/// The index's two tables (and the extension), and its parameters in the first.
fn create_tables(
    tx: &mut postgres::Transaction<'_>,
    t: &str,
    dims: usize,
    meta: &Meta,
) -> Result<(), DbError> {
    tx.batch_execute(&format!(
        "CREATE EXTENSION IF NOT EXISTS vector;
         CREATE TABLE {t}_meta (version integer NOT NULL, pipeline text NOT NULL,
             object_layout text NOT NULL, region_layout text NOT NULL,
             views integer NOT NULL, weights text NOT NULL);
         CREATE TABLE {t}_objects (entry integer PRIMARY KEY, path text NOT NULL UNIQUE,
             source bytea NOT NULL, regions integer NOT NULL, views integer NOT NULL,
             boundary_fraction real NOT NULL, block_digest bytea NOT NULL,
             row_bytes bytea NOT NULL, block bytea NOT NULL,
             views_digest bytea NOT NULL, views_bytes bytea NOT NULL,
             object vector({dims}) NOT NULL, partial vector({dims}) NOT NULL);"
    ))?;
    tx.execute(
        &format!("INSERT INTO {t}_meta VALUES ($1, $2, $3, $4, $5, $6)"),
        &[
            &meta.version,
            &meta.pipeline,
            &meta.object_layout,
            &meta.region_layout,
            &meta.views,
            &meta.weights,
        ],
    )?;
    Ok(())
}

/// Candidate rows read back as a small index in entry order (ties then break as in the
/// file), with each one's region block followed by its views (empty when they were not
/// read: a whole-object query does not ask for them).
fn small_index(
    table: &str,
    rows: &[postgres::Row],
    meta: Meta,
    object_layout: DescriptorLayout,
    region_layout: DescriptorLayout,
) -> Result<(IndexCatalog, IndexObjects, Vec<Vec<u8>>), DbError> {
    let mut catalog = IndexCatalog {
        version: u32::try_from(meta.version).unwrap_or(0),
        pipeline: meta.pipeline,
        object_layout,
        region_layout,
        views: u16::try_from(meta.views).unwrap_or(0),
        entries: Vec::with_capacity(rows.len()),
    };
    let mut objects = IndexObjects {
        row_len: object_layout.len() as u32,
        rows: Vec::with_capacity(rows.len() * object_layout.len()),
    };
    let mut blocks: Vec<Vec<u8>> = Vec::with_capacity(rows.len());
    for row in rows {
        let entry: i32 = row.get(0);
        let damaged = |message: &str| DbError::Damaged {
            table: table.to_owned(),
            entry,
            message: message.to_owned(),
        };
        let source: Vec<u8> = row.get(2);
        let digest: Vec<u8> = row.get(6);
        let row_bytes: Vec<u8> = row.get(7);
        let mut block: Vec<u8> = row.get(8);
        let views_digest: Vec<u8> = row.get(9);
        let views: &[u8] = row.get(10);
        if row_bytes.len() != object_layout.len() {
            return Err(damaged("its row is not of the table's layout"));
        }
        catalog.entries.push(IndexEntry {
            path: row.get(1),
            source: source
                .try_into()
                .map_err(|_| damaged("its source digest is not 32 bytes"))?,
            regions: u32::try_from(row.get::<_, i32>(3)).unwrap_or(0),
            views: u16::try_from(row.get::<_, i32>(4)).unwrap_or(u16::MAX),
            block_offset: 0,
            block_len: u32::try_from(block.len()).unwrap_or(u32::MAX),
            block_digest: digest
                .try_into()
                .map_err(|_| damaged("its block digest is not 16 bytes"))?,
            views_len: u32::try_from(views.len()).unwrap_or(u32::MAX),
            views_digest: views_digest
                .try_into()
                .map_err(|_| damaged("its views digest is not 16 bytes"))?,
            boundary_fraction: row.get(5),
        });
        objects.rows.extend_from_slice(&row_bytes);
        block.extend_from_slice(views);
        blocks.push(block);
    }
    Ok((catalog, objects, blocks))
}

impl Database {
    /// Connects to `url` (a `postgresql://` URL or a `key=value` string) for the index whose
    /// tables start with `table`.
    pub fn connect(url: &str, table: &str) -> Result<Self, DbError> {
        let plain = table.len() <= 40
            && table.starts_with(|c: char| c.is_ascii_lowercase())
            && table
                .chars()
                .all(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || c == '_');
        if !plain {
            return Err(DbError::TableName(table.to_owned()));
        }
        let client = Client::connect(url, NoTls)?;
        Ok(Self {
            client,
            table: table.to_owned(),
        })
    }

    fn meta(&mut self) -> Result<Option<Meta>, DbError> {
        let exists: bool = self
            .client
            .query_one(
                "SELECT to_regclass($1) IS NOT NULL",
                &[&format!("{}_meta", self.table)],
            )?
            .get(0);
        if !exists {
            return Ok(None);
        }
        // The version first: the other columns are those of its own version.
        let version = self
            .client
            .query_opt(&format!("SELECT version FROM {}_meta", self.table), &[])?;
        if let Some(found) = version.map(|row| row.get::<_, i32>(0))
            && i64::from(found) != i64::from(INDEX_VERSION)
        {
            return Err(DbError::Version {
                table: self.table.clone(),
                found,
                expected: INDEX_VERSION,
            });
        }
        let row = self.client.query_opt(
            &format!(
                "SELECT version, pipeline, object_layout, region_layout, views, weights FROM {}_meta",
                self.table
            ),
            &[],
        )?;
        Ok(row.map(|row| Meta {
            version: row.get(0),
            pipeline: row.get(1),
            object_layout: row.get(2),
            region_layout: row.get(3),
            views: row.get(4),
            weights: row.get(5),
        }))
    }

    /// Writes the objects of an index (its three sections) into the tables, creating them
    /// (with their HNSW indexes) on first use; objects whose path is there already are
    /// skipped. Refused when the tables hold an index of other parameters, layouts or
    /// ranking weights. One transaction: all or nothing.
    pub fn push(
        &mut self,
        catalog: &IndexCatalog,
        objects: &IndexObjects,
        regions: &IndexRegions,
        params: &SearchParams,
    ) -> Result<Pushed, DbError> {
        let t = self.table.clone();
        let ours = Meta {
            version: i32::try_from(catalog.version).unwrap_or(i32::MAX),
            pipeline: catalog.pipeline.clone(),
            object_layout: layout_text(&catalog.object_layout),
            region_layout: layout_text(&catalog.region_layout),
            views: i32::from(catalog.views),
            weights: weights_text(params),
        };
        let existing = self.meta()?;
        if let Some(theirs) = &existing {
            same_meta(&t, &ours, theirs)?;
        }
        let geometry = Geometry::new(&catalog.object_layout);
        let dims = geometry.ranking_len();
        let object_weights = params.ranking_weights(Mode::Object);
        let partial_weights = params.ranking_weights(Mode::Regions);
        let mut tx = self.client.transaction()?;
        if existing.is_none() {
            create_tables(&mut tx, &t, dims, &ours)?;
        }
        let known: std::collections::BTreeSet<String> = tx
            .query(&format!("SELECT path FROM {t}_objects"), &[])?
            .iter()
            .map(|row| row.get(0))
            .collect();
        let mut next: i32 = tx
            .query_one(
                &format!("SELECT COALESCE(MAX(entry) + 1, 0) FROM {t}_objects"),
                &[],
            )?
            .get(0);
        let row_len = objects.row_len as usize;
        let (mut added, mut skipped) = (0, 0);
        let mut copy = tx.copy_in(&format!("COPY {t}_objects FROM STDIN (FORMAT binary)"))?;
        let mut buffer = Vec::with_capacity(COPY_BUFFER + 16 * 1024);
        buffer.extend_from_slice(COPY_HEADER);
        for (i, entry) in catalog.entries.iter().enumerate() {
            if known.contains(&entry.path) {
                skipped += 1;
                continue;
            }
            let damaged = |message: &str| DbError::Damaged {
                table: t.clone(),
                entry: i32::try_from(i).unwrap_or(i32::MAX),
                message: message.to_owned(),
            };
            let row = objects
                .rows
                .get(i * row_len..(i + 1) * row_len)
                .ok_or_else(|| damaged("its row lies outside the object table"))?;
            let stored = regions
                .read(entry, true)
                .ok_or_else(|| damaged("its block lies outside the region table"))?;
            let (block, views) = stored.split_at(entry.block_len as usize);
            let mut tuple = Tuple::new(&mut buffer, 13);
            tuple.field(&next.to_be_bytes());
            tuple.field(entry.path.as_bytes());
            tuple.field(&entry.source);
            tuple.field(
                &i32::try_from(entry.regions)
                    .unwrap_or(i32::MAX)
                    .to_be_bytes(),
            );
            tuple.field(&i32::from(entry.views).to_be_bytes());
            tuple.field(&entry.boundary_fraction.to_be_bytes());
            tuple.field(&entry.block_digest);
            tuple.field(row);
            tuple.field(block);
            tuple.field(&entry.views_digest);
            tuple.field(views);
            tuple.vector(&geometry.ranking_vector(row, object_weights));
            tuple.vector(&geometry.ranking_vector(row, partial_weights));
            if buffer.len() >= COPY_BUFFER {
                copy.write_all(&buffer)?;
                buffer.clear();
            }
            next += 1;
            added += 1;
        }
        buffer.extend_from_slice(&(-1i16).to_be_bytes());
        copy.write_all(&buffer)?;
        copy.finish()?;
        if existing.is_none() {
            build_hnsw(&mut tx, &t, added, dims)?;
        }
        let objects: i64 = tx
            .query_one(&format!("SELECT COUNT(*) FROM {t}_objects"), &[])?
            .get(0);
        tx.commit()?;
        Ok(Pushed {
            added,
            skipped,
            objects: usize::try_from(objects).unwrap_or(0),
        })
    }

    /// Removes the index's tables (nothing when there are none).
    pub fn drop_tables(&mut self) -> Result<(), DbError> {
        let t = &self.table;
        self.client.batch_execute(&format!(
            "DROP TABLE IF EXISTS {t}_objects; DROP TABLE IF EXISTS {t}_meta;"
        ))?;
        Ok(())
    }

    /// Bytes the index's tables and their indexes take in the database.
    pub fn size_in_bytes(&mut self) -> Result<u64, DbError> {
        let t = &self.table;
        let bytes: i64 = self
            .client
            .query_one(
                &format!(
                    "SELECT pg_total_relation_size('{t}_objects') + pg_total_relation_size('{t}_meta')"
                ),
                &[],
            )?
            .get(0);
        Ok(u64::try_from(bytes).unwrap_or(0))
    }

    /// The pipeline parameters (as pipeline-file text) the table's objects were processed
    /// with: queries must be described the same way.
    pub fn pipeline(&mut self) -> Result<String, DbError> {
        Ok(self
            .meta()?
            .ok_or_else(|| DbError::Missing(self.table.clone()))?
            .pipeline)
    }

    /// The `params.k` nearest objects to `query`, best first, as `(path, distance)`, with the
    /// mode it resolved to: the database's HNSW candidates re-ranked by the file index's
    /// search.
    pub fn search(
        &mut self,
        query: &Query<'_>,
        params: &SearchParams,
    ) -> Result<(Mode, Vec<(String, f32)>), DbError> {
        let t = self.table.clone();
        let meta = self.meta()?.ok_or_else(|| DbError::Missing(t.clone()))?;
        let ours = Meta {
            object_layout: layout_text(&query.descriptors.object_layout),
            region_layout: layout_text(&query.descriptors.region_layout),
            weights: weights_text(params),
            ..meta.clone()
        };
        same_meta(&t, &ours, &meta)?;
        let mode = resolve_mode(query, params);
        let layout = query.descriptors.object_layout;
        let geometry = Geometry::new(&layout);
        let weights = params.ranking_weights(mode);
        let query_bytes = quantise(&query.descriptors.object);
        let prepared = geometry.prepare(&query_bytes);
        let vector = geometry.ranking_vector(&query_bytes, weights);
        // The ranking vector orders by L2 without the EGI, the first pass by a weighted L1
        // with it: ask for OVERSAMPLE times the candidates the first pass keeps, so that they
        // hold its choice. HNSW returns at most ef_search rows, and pgvector allows at most
        // 1,000.
        let wanted = (OVERSAMPLE * params.candidates.max(params.k)).min(MAX_EF_SEARCH);
        let limit = i64::try_from(wanted).unwrap_or(i64::MAX);
        self.client
            .batch_execute(&format!("SET hnsw.ef_search = {}", wanted.max(40)))?;
        let nearest = self.client.prepare(&format!(
            "SELECT entry FROM {t}_objects ORDER BY {} <-> $1::text::vector LIMIT $2",
            column(mode)
        ))?;
        let mut entries: Vec<i32> = self
            .client
            .query(&nearest, &[&vector_text(&vector), &limit])?
            .iter()
            .map(|row| row.get(0))
            .collect();
        entries.sort_unstable();
        let ranked = self.client.query(
            &format!("SELECT entry, row_bytes FROM {t}_objects WHERE entry = ANY($1)"),
            &[&entries],
        )?;
        let mut first: Vec<(f32, i32)> = ranked
            .iter()
            .filter_map(|row| {
                let bytes: &[u8] = row.get(1);
                (bytes.len() == layout.len())
                    .then(|| (geometry.weighted(weights, &prepared, bytes), row.get(0)))
            })
            .collect();
        first.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        first.truncate(params.candidates.max(params.k));
        let entries: Vec<i32> = first.into_iter().map(|(_, entry)| entry).collect();
        // A whole-object query reads no views: the database leaves their bytes in TOAST.
        let views = match mode {
            Mode::Regions => "views_bytes",
            Mode::Object | Mode::Auto => "''::bytea",
        };
        let rows = self.client.query(
            &format!(
                "SELECT entry, path, source, regions, views, boundary_fraction, block_digest,
                     row_bytes, block, views_digest, {views}
                 FROM {t}_objects WHERE entry = ANY($1) ORDER BY entry"
            ),
            &[&entries],
        )?;
        let (catalog, objects, blocks) =
            small_index(&t, &rows, meta, layout, query.descriptors.region_layout)?;
        let hits = search(&catalog, &objects, query, params, |entry, with_views| {
            let len = catalog.entries[entry].read_len(with_views);
            blocks[entry]
                .get(..usize::try_from(len).unwrap_or(usize::MAX))
                .map(<[u8]>::to_vec)
                .ok_or_else(|| "fewer bytes than the table says".to_owned())
        })?;
        Ok((
            mode,
            hits.into_iter()
                .map(|hit| (catalog.entries[hit.entry].path.clone(), hit.distance))
                .collect(),
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::{COPY_HEADER, Database, DbError, Tuple, vector_text};

    #[test]
    fn copy_rows_are_written_in_postgres_binary_form() {
        // Signature (11 bytes), flags, header extension length.
        assert_eq!(COPY_HEADER.len(), 19);
        assert_eq!(&COPY_HEADER[..11], b"PGCOPY\n\xff\r\n\0");
        let mut buffer = Vec::new();
        let mut tuple = Tuple::new(&mut buffer, 2);
        tuple.field(&7i32.to_be_bytes());
        tuple.vector(&[1.0, -2.0]);
        let expected: Vec<u8> = [
            &[0, 2][..],                        // two fields
            &[0, 0, 0, 4, 0, 0, 0, 7],          // int4 7
            &[0, 0, 0, 12, 0, 2, 0, 0],         // a vector of 12 bytes: 2 dimensions, unused 0
            &[0x3f, 0x80, 0, 0, 0xc0, 0, 0, 0], // 1.0, -2.0
        ]
        .concat();
        assert_eq!(buffer, expected);
    }

    #[test]
    fn vectors_are_written_as_pgvector_reads_them() {
        assert_eq!(vector_text(&[0.5, 1.0, 0.0]), "[0.5,1,0]");
        assert_eq!(vector_text(&[]), "[]");
    }

    #[test]
    fn table_names_that_are_not_plain_identifiers_are_refused_before_connecting() {
        for name in [
            "",
            "1abc",
            "Objects",
            "a-b",
            "a; DROP TABLE x",
            &"a".repeat(41),
        ] {
            let error = Database::connect("host=/nonexistent", name).err();
            assert!(matches!(error, Some(DbError::TableName(_))), "{name:?}");
        }
    }
}
