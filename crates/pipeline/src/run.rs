//! Running the stage table: one generic cached step for every stage.
//!
//! A [`Run`] is one input (a mesh file, an artifact whose sections stand in for the stages that
//! wrote them, or a mesh in memory) with the parameters of every stage. Asking it for a stage's
//! output computes the stage's key from its parents' keys without loading anything, reuses the
//! stage's artifact from the work directory when its section carries that key and decodes and
//! validates, and otherwise gets the parents' outputs (the same way, recursively), computes,
//! stores and records why. So a stage whose output is not needed is never read, and changing a
//! parameter (or a stage's code) recomputes that stage and its descendants only.

use std::any::Any;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use morphoseg_artifact::{
    self as artifact, Artifact, ArtifactError, ArtifactFile, ArtifactKind, Bundle, CacheKey,
    MeshArtifact,
};
use morphoseg_io::Durability;
use morphoseg_mesh::params::StageParams;
use serde::Serialize;

use crate::error::{Error, Result};
use crate::table::{PipelineParams, StageId, stage};

/// A row of the stage table (implemented by the `stage_table!` macro, one type per row).
pub trait Stage: 'static {
    /// The row.
    const ID: StageId;
    /// Its parameter struct, as its stage crate declares it.
    type Params: StageParams;
    /// Its artifact (the default value stands in for it when the stage is off).
    type Output: Artifact + Default + Send + Sync + 'static;
    /// What it reads, as a tuple: row types (their outputs) and [`ParamsOf`] rows (their
    /// parameters alone).
    type Parents: Parents;
    /// Its parameters among all of them.
    fn params(all: &PipelineParams) -> &Self::Params;
    /// Computes the output from what its parents give.
    fn compute(
        source: &Source<'_>,
        parents: &<Self::Parents as Parents>::Outputs,
        params: &Self::Params,
    ) -> Result<Self::Output>;
}

/// One thing a stage reads: a row's output (any [`Stage`]) or a row's parameters
/// ([`ParamsOf`]). Either way the reader's key derives from that row's key.
pub trait Parent {
    /// What the reader gets.
    type Value;
    /// The key it derives from.
    fn key(run: &mut Run<'_>) -> Result<CacheKey>;
    /// What the reader gets, computed or read from the cache when it is an output.
    fn value(run: &mut Run<'_>) -> Result<Self::Value>;
}

impl<S: Stage> Parent for S {
    type Value = Arc<S::Output>;
    fn key(run: &mut Run<'_>) -> Result<CacheKey> {
        run.key::<S>()
    }
    fn value(run: &mut Run<'_>) -> Result<Self::Value> {
        run.output::<S>()
    }
}

/// A row read for its parameters alone (as its own computation would see them), never
/// computed for the reader: the parts row takes the region count the watershed row would cut
/// to, not the cut itself. The reader's key still derives from the row's key, which holds
/// those parameters. When the input gives that row's output (an artifact holding its
/// section), the output stands in for the row, parameters and all, and the reader gets it.
pub struct ParamsOf<S>(std::marker::PhantomData<S>);

/// What a [`ParamsOf`] reader gets.
pub enum ParamsOrGiven<S: Stage> {
    /// The row's parameters.
    Params(S::Params),
    /// The row's output, given by the input.
    Given(Arc<S::Output>),
}

impl<S: Stage> Parent for ParamsOf<S> {
    type Value = ParamsOrGiven<S>;
    fn key(run: &mut Run<'_>) -> Result<CacheKey> {
        run.key::<S>()
    }
    fn value(run: &mut Run<'_>) -> Result<Self::Value> {
        Ok(if run.source.given(S::ID).is_some() {
            ParamsOrGiven::Given(run.output::<S>()?)
        } else {
            ParamsOrGiven::Params(S::params(run.params).clone())
        })
    }
}

/// A tuple of [`Parent`]s: their keys and values, obtained through a run.
pub trait Parents {
    /// The tuple of their values.
    type Outputs;
    /// Their keys, in order.
    fn keys(run: &mut Run<'_>) -> Result<Vec<CacheKey>>;
    /// Their values, in order.
    fn outputs(run: &mut Run<'_>) -> Result<Self::Outputs>;
}

macro_rules! parents_tuple {
    ($($p:ident),*) => {
        impl<$($p: Parent),*> Parents for ($($p,)*) {
            type Outputs = ($($p::Value,)*);
            #[allow(unused_variables)]
            fn keys(run: &mut Run<'_>) -> Result<Vec<CacheKey>> {
                Ok(vec![$($p::key(run)?),*])
            }
            #[allow(unused_variables, clippy::unused_unit)]
            fn outputs(run: &mut Run<'_>) -> Result<Self::Outputs> {
                Ok(($($p::value(run)?,)*))
            }
        }
    };
}
parents_tuple!();
parents_tuple!(A);
parents_tuple!(A, B);
parents_tuple!(A, B, C);
parents_tuple!(A, B, C, D);
parents_tuple!(A, B, C, D, E);

/// Where warnings go: a front end's printer (stderr unless `--quiet`, Python's `warnings`).
pub type Warn<'a> = &'a (dyn Fn(&str) + Sync);

/// Asked before every stage that is computed: an error stops the run there (a front end's
/// Ctrl-C; the error's kind is usually [`ErrorKind::Interrupted`](crate::ErrorKind)).
pub type Interrupt<'a> = &'a (dyn Fn() -> Result<()> + Sync);

/// Told the stage a run is about to compute (not one it reads from a cache or its input): a
/// front end's progress line.
pub type Progress<'a> = &'a (dyn Fn(StageId) + Sync);

/// What a run reads.
enum Input {
    /// A mesh file's bytes.
    Bytes(Vec<u8>),
    /// An artifact file whose sections are given stages.
    Artifact(Box<ArtifactFile>),
    /// A mesh in memory: the load stage's output, with the digest of its encoding.
    Mesh(Arc<MeshArtifact>, [u8; 32]),
}

/// The input of a run, with where its warnings go.
pub struct Source<'a> {
    /// The file, or the name of an in-memory mesh, for messages.
    pub path: &'a Path,
    input: Input,
    warn: Warn<'a>,
    warnings: Mutex<Vec<String>>,
}

impl<'a> Source<'a> {
    /// Reads `path`: an artifact is opened (its header only), a mesh file is read whole.
    pub fn open(path: &'a Path, warn: Warn<'a>) -> Result<Self> {
        let bytes = morphoseg_io::read_input(path, &artifact::is_artifact)?;
        refuse_misnamed_artifact(path, &bytes)?;
        let input = if artifact::is_artifact(&bytes) {
            drop(bytes);
            Input::Artifact(Box::new(ArtifactFile::open(path)?))
        } else {
            Input::Bytes(bytes)
        };
        Ok(Self::new(path, input, warn))
    }

    /// A mesh in memory (`name` for messages and the cache slot): the load stage is given (an
    /// `Arc` is shared, not copied, unless the load would renumber its vertices as it does a
    /// file's: [`MeshArtifact::renumbered_for_locality`]).
    pub fn mesh(
        name: &'a Path,
        mesh: impl Into<Arc<MeshArtifact>>,
        warn: Warn<'a>,
    ) -> Result<Self> {
        let mesh = mesh.into();
        mesh.validate()
            .map_err(|e| Error::input(format!("{}: {e}", name.display())))?;
        let bytes = artifact::encode(&*mesh, CacheKey::default())?;
        let digest = artifact::Digest::of_bytes(&bytes).0;
        drop(bytes);
        let mesh = if mesh.is_worth_renumbering() {
            Arc::new(Arc::unwrap_or_clone(mesh).renumbered_for_locality())
        } else {
            mesh
        };
        Ok(Self::new(name, Input::Mesh(mesh, digest), warn))
    }

    fn new(path: &'a Path, input: Input, warn: Warn<'a>) -> Self {
        Self {
            path,
            input,
            warn,
            warnings: Mutex::new(Vec::new()),
        }
    }

    /// The mesh file's bytes (not for an artifact or in-memory input, whose first stage is
    /// given).
    pub fn bytes(&self) -> Result<&[u8]> {
        match &self.input {
            Input::Bytes(bytes) => Ok(bytes),
            Input::Artifact(file) => Err(Error::input(format!(
                "{}: {}",
                self.path.display(),
                ArtifactError::MissingSection {
                    found: artifact::describe_kinds(&file.header.kinds()),
                    expected: ArtifactKind::Mesh,
                }
            ))),
            Input::Mesh(..) => Err(Error::input(format!(
                "{}: a mesh in memory has no file",
                self.path.display()
            ))),
        }
    }

    /// Passes a warning on to the front end and keeps it for the report.
    pub fn warn(&self, message: &str) {
        (self.warn)(message);
        if let Ok(mut warnings) = self.warnings.lock() {
            warnings.push(message.to_owned());
        }
    }

    /// The warnings so far.
    #[must_use]
    pub fn warnings(&self) -> Vec<String> {
        self.warnings.lock().map(|w| w.clone()).unwrap_or_default()
    }

    /// The key of the section stage `id` wrote into the input artifact, if it holds one.
    fn given(&self, id: StageId) -> Option<CacheKey> {
        match &self.input {
            Input::Artifact(file) => file
                .header
                .section_of_stage(id.code())
                .filter(|s| s.kind == id.kind())
                .map(|s| s.key),
            Input::Mesh(_, digest) if id == StageId::Load => Some(CacheKey {
                input: artifact::Digest(*digest),
                params: artifact::Digest::of_bytes(b"morphoseg in-memory mesh"),
            }),
            _ => None,
        }
    }

    /// The cache slot's name: the file's name (for people) and a digest of its absolute path
    /// (so two inputs of the same name in different folders keep separate artifacts); for an
    /// in-memory mesh, a digest of the mesh.
    fn slot(&self) -> String {
        let name = self
            .path
            .file_name()
            .map_or_else(|| "mesh".into(), |n| n.to_string_lossy().into_owned());
        let name: String = name
            .chars()
            .map(|c| {
                if c.is_alphanumeric() || "._-".contains(c) {
                    c
                } else {
                    '_'
                }
            })
            .collect();
        let digest = if let Input::Mesh(_, digest) = &self.input {
            artifact::Digest(*digest)
        } else {
            let absolute =
                std::path::absolute(self.path).unwrap_or_else(|_| self.path.to_path_buf());
            artifact::Digest::of_bytes(absolute.as_os_str().as_encoded_bytes())
        };
        format!("{name}.{}", &digest.to_hex()[..12])
    }
}

/// A file named `.art` must be an artifact (rather than be tried as a mesh of no format).
pub fn refuse_misnamed_artifact(path: &Path, bytes: &[u8]) -> Result<()> {
    let named_artifact = path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("art"));
    if named_artifact && !artifact::is_artifact(bytes) {
        return Err(Error::input(format!(
            "{}: not a morphoseg artifact ({})",
            path.display(),
            if bytes.is_empty() {
                "the file is empty".to_owned()
            } else {
                format!("{} bytes without the artifact signature", bytes.len())
            }
        )));
    }
    Ok(())
}

/// Why a stage was computed.
#[derive(Clone, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Reason {
    /// No work directory.
    NoCache,
    /// The work directory had no artifact for it.
    NotCached,
    /// Its cached artifact was made from other inputs, parameters or code.
    Changed,
    /// Its cached artifact could not be used (damaged, wrong version); see the notes.
    Damaged,
    /// Cached artifacts that each validated did not fit together; see the notes.
    Inconsistent,
    /// A work directory does not keep this stage (see [`crate::table::kept_in_work_dir`]).
    NotKept,
}

/// What a run did with a stage.
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case", tag = "status", content = "reason")]
pub enum Status {
    /// Not needed for the requested outputs, or its term is off: not even read.
    #[default]
    Unused,
    /// Taken from the input artifact (or the in-memory mesh).
    Given,
    /// Taken from the work directory.
    Cached,
    /// Computed now.
    Computed(Reason),
}

/// A stage's line in a run's record.
#[derive(Clone, Debug, Default, Serialize)]
pub struct Record {
    /// What happened.
    #[serde(flatten)]
    pub status: Status,
    /// Reading or computing it, milliseconds (parents excluded).
    pub ms: f64,
}

/// What one input keeps in a work directory (the report's `work`).
#[derive(Clone, Debug, PartialEq, Eq, Serialize)]
pub struct WorkUsage {
    /// The work directory.
    pub dir: String,
    /// This input's artifacts there.
    pub files: usize,
    /// Their total size.
    pub bytes: u64,
}

/// The work directory of a run: one artifact per kept stage, named after the input.
struct Cache {
    dir: PathBuf,
    slot: String,
}

impl Cache {
    fn new(dir: &Path, slot: String) -> Result<Self> {
        std::fs::create_dir_all(dir).map_err(|e| {
            Error::io(
                format!("cannot create the work directory {}", dir.display()),
                &e,
            )
        })?;
        // What a killed run left behind.
        morphoseg_io::remove_stale_temporaries(dir);
        Ok(Self {
            dir: dir.to_path_buf(),
            slot,
        })
    }

    fn path(&self, id: StageId) -> PathBuf {
        self.dir
            .join(format!("{}.{}.art", self.slot, id.file_stem()))
    }

    /// The cached artifact of `id` when it was made with `key`.
    fn load<A: Artifact>(&self, id: StageId, key: CacheKey) -> Result<A, (Reason, String)> {
        let path = self.path(id);
        let mut file = match ArtifactFile::open(&path) {
            Ok(file) => file,
            Err(error) if matches!(&error.kind, ArtifactError::Io(_)) && !path.exists() => {
                return Err((Reason::NotCached, String::new()));
            }
            // Written by another build's container format or with a retired section kind: out
            // of date, not damaged.
            Err(error)
                if matches!(
                    &error.kind,
                    ArtifactError::VersionMismatch { .. } | ArtifactError::RetiredKind { .. }
                ) =>
            {
                return Err((Reason::Changed, String::new()));
            }
            Err(error) => return Err((Reason::Damaged, error.to_string())),
        };
        match file.header.section_of_stage(id.code()) {
            Some(section) if section.key == key => {}
            Some(_) => return Err((Reason::Changed, String::new())),
            None => {
                return Err((
                    Reason::Damaged,
                    format!("{}: no {} section", path.display(), id.name()),
                ));
            }
        }
        file.read_of_stage::<A>(id.code())
            .map(|(_, value)| value)
            .map_err(|error| (Reason::Damaged, error.to_string()))
    }

    /// Removes what an earlier build that kept stage `id` left (so the folder shrinks).
    fn forget(&self, id: StageId) {
        let _ = std::fs::remove_file(self.path(id));
    }

    /// The files of this slot and their total size in bytes.
    fn usage(&self) -> (usize, u64) {
        StageId::ALL
            .iter()
            .filter_map(|&id| std::fs::symlink_metadata(self.path(id)).ok())
            .filter(std::fs::Metadata::is_file)
            .fold((0, 0), |(files, bytes), m| (files + 1, bytes + m.len()))
    }

    fn store<A: Artifact>(&self, id: StageId, value: &A, key: CacheKey) -> Result<()> {
        let mut bundle = Bundle::new();
        bundle.add_of_stage(id.code(), value, key)?;
        bundle.write(&self.path(id), Durability::Unsynced)?;
        Ok(())
    }
}

const STAGES: usize = StageId::ALL.len();

/// One input through the stage table.
pub struct Run<'a> {
    source: Source<'a>,
    params: &'a PipelineParams,
    cache: Option<Cache>,
    implementations: [String; STAGES],
    keys: [Option<CacheKey>; STAGES],
    outputs: [Option<Arc<dyn Any + Send + Sync>>; STAGES],
    /// What happened to each stage, in table order.
    pub records: [Record; STAGES],
    /// Problems with cached artifacts, which were therefore recomputed.
    pub notes: Vec<String>,
    /// False after [`Run::recompute_without_cache`]: the work directory is written, not read.
    reads_cache: bool,
    interrupt: Option<Interrupt<'a>>,
    progress: Option<Progress<'a>>,
}

impl<'a> Run<'a> {
    /// A run of the file at `path` (a mesh or an artifact) with `params`, caching every stage
    /// in `work` when given.
    pub fn open(
        path: &'a Path,
        params: &'a PipelineParams,
        work: Option<&Path>,
        warn: Warn<'a>,
    ) -> Result<Self> {
        let started = Instant::now();
        params.check()?;
        let source = Source::open(path, warn)?;
        let mut run = Self::new(source, params, work)?;
        run.records[StageId::Load.index()].ms = ms(started.elapsed());
        Ok(run)
    }

    /// A run of a mesh in memory (`name` for messages and the cache slot).
    pub fn of_mesh(
        name: &'a Path,
        mesh: impl Into<Arc<MeshArtifact>>,
        params: &'a PipelineParams,
        work: Option<&Path>,
        warn: Warn<'a>,
    ) -> Result<Self> {
        params.check()?;
        let source = Source::mesh(name, mesh, warn)?;
        Self::new(source, params, work)
    }

    fn new(source: Source<'a>, params: &'a PipelineParams, work: Option<&Path>) -> Result<Self> {
        let cache = work.map(|dir| Cache::new(dir, source.slot())).transpose()?;
        let mut run = Self {
            source,
            params,
            cache,
            implementations: std::array::from_fn(|i| StageId::ALL[i].implementation()),
            keys: [None; STAGES],
            outputs: std::array::from_fn(|_| None),
            records: std::array::from_fn(|_| Record::default()),
            notes: Vec::new(),
            reads_cache: true,
            interrupt: None,
            progress: None,
        };
        if let Input::Mesh(mesh, _) = &run.source.input {
            let mesh = Arc::clone(mesh);
            run.outputs[StageId::Load.index()] = Some(mesh);
            run.records[StageId::Load.index()].status = Status::Given;
        }
        Ok(run)
    }

    /// Pretends stage `id` runs other code (`implementation` in its key, as a new build of its
    /// crate would): for tests of the keys.
    pub fn pretend_implementation(&mut self, id: StageId, implementation: &str) {
        implementation.clone_into(&mut self.implementations[id.index()]);
        self.keys = [None; STAGES];
    }

    /// Asks `interrupt` before computing each stage, and stops with its error.
    pub fn set_interrupt(&mut self, interrupt: Interrupt<'a>) {
        self.interrupt = Some(interrupt);
    }

    /// Tells `progress` each stage before it is computed.
    pub fn set_progress(&mut self, progress: Progress<'a>) {
        self.progress = Some(progress);
    }

    /// The input.
    #[must_use]
    pub fn source(&self) -> &Source<'a> {
        &self.source
    }

    /// The parameters.
    #[must_use]
    pub fn params(&self) -> &'a PipelineParams {
        self.params
    }

    /// The stages the input gives (none for a mesh file).
    #[must_use]
    pub fn given(&self) -> Vec<StageId> {
        StageId::ALL
            .iter()
            .copied()
            .filter(|&id| self.source.given(id).is_some())
            .collect()
    }

    /// The cache key of `S`'s output, computed from the parents' keys without reading them.
    pub fn key<S: Stage>(&mut self) -> Result<CacheKey> {
        let i = S::ID.index();
        if let Some(key) = self.keys[i] {
            return Ok(key);
        }
        let key = if let Some(key) = self.source.given(S::ID) {
            key
        } else if !S::ID.is_on(self.params) {
            match S::ID.passes_on() {
                Some(parent) => crate::table::key_of(self, parent)?,
                None => CacheKey::derive(&[], &format!("morphoseg {} off", S::ID.name())),
            }
        } else {
            let text = format!(
                "morphoseg {} [{}] {}",
                S::ID.name(),
                self.implementations[i],
                self.params.key_text(S::ID)
            );
            let parents = S::Parents::keys(self)?;
            if parents.is_empty() {
                CacheKey::of_source(self.source.bytes()?, &text)
            } else {
                CacheKey::derive(&parents, &text)
            }
        };
        self.keys[i] = Some(key);
        Ok(key)
    }

    /// `S`'s output: given by the input, cached, or computed (once per run).
    pub fn output<S: Stage>(&mut self) -> Result<Arc<S::Output>> {
        let i = S::ID.index();
        if let Some(value) = &self.outputs[i] {
            return Arc::clone(value)
                .downcast::<S::Output>()
                .map_err(|_| Error::input(format!("stage {} stored another type", S::ID.name())));
        }
        let started = Instant::now();
        if !S::ID.is_on(self.params)
            && let Some(parent) = S::ID.passes_on()
        {
            let value = crate::table::output_of(self, parent)?
                .downcast::<S::Output>()
                .map_err(|_| {
                    Error::input(format!(
                        "stage {} passes on {}, of another type",
                        S::ID.name(),
                        parent.name()
                    ))
                })?;
            self.outputs[i] = Some(Arc::clone(&value) as Arc<dyn Any + Send + Sync>);
            return Ok(value);
        }
        let (value, status) = if !S::ID.is_on(self.params) {
            (S::Output::default(), Status::Unused)
        } else if self.source.given(S::ID).is_some() {
            let Input::Artifact(file) = &mut self.source.input else {
                return Err(Error::input("only an artifact input gives stages"));
            };
            (
                file.read_of_stage::<S::Output>(S::ID.code())?.1,
                Status::Given,
            )
        } else {
            let key = self.key::<S>()?;
            let kept = crate::table::kept_in_work_dir(S::ID, &self.source);
            let cached = self.cache.as_ref().map(|c| {
                if kept {
                    c.load::<S::Output>(S::ID, key)
                } else {
                    Err((Reason::NotKept, String::new()))
                }
            });
            let cached = cached.filter(|_| self.reads_cache);
            match cached {
                Some(Ok(value)) => (value, Status::Cached),
                cached => {
                    let reason = match cached {
                        Some(Err((reason, note))) => {
                            if !note.is_empty() {
                                self.notes.push(format!("{note}; recomputed"));
                            }
                            reason
                        }
                        _ if !self.reads_cache => Reason::Inconsistent,
                        _ => Reason::NoCache,
                    };
                    let parents = S::Parents::outputs(self)?;
                    if let Some(interrupt) = self.interrupt {
                        interrupt()?;
                    }
                    if let Some(progress) = self.progress {
                        progress(S::ID);
                    }
                    let computed = Instant::now();
                    let value = S::compute(&self.source, &parents, S::params(self.params))?;
                    debug_assert!(value.validate().is_ok(), "{}", S::ID.name());
                    if let Some(cache) = &self.cache {
                        if kept {
                            cache.store(S::ID, &value, key)?;
                        } else {
                            cache.forget(S::ID);
                        }
                    }
                    self.records[i].ms += ms(computed.elapsed());
                    let value = Arc::new(value);
                    self.outputs[i] = Some(Arc::clone(&value) as Arc<dyn Any + Send + Sync>);
                    self.records[i].status = Status::Computed(reason);
                    return Ok(value);
                }
            }
        };
        self.records[i].ms += ms(started.elapsed());
        self.records[i].status = status;
        let value = Arc::new(value);
        self.outputs[i] = Some(Arc::clone(&value) as Arc<dyn Any + Send + Sync>);
        Ok(value)
    }

    /// The work directory, with the number of this input's files there and their total size
    /// in bytes (`None` without a work directory).
    #[must_use]
    pub fn work_usage(&self) -> Option<WorkUsage> {
        self.cache.as_ref().map(|cache| {
            let (files, bytes) = cache.usage();
            WorkUsage {
                dir: cache.dir.display().to_string(),
                files,
                bytes,
            }
        })
    }

    /// Whether any stage came from the work directory.
    #[must_use]
    pub fn used_cache(&self) -> bool {
        self.records.iter().any(|r| r.status == Status::Cached)
    }

    /// Forgets what the work directory gave: cached artifacts that each validated but do not
    /// fit together (`problem`) are recomputed (and stored again) instead of failing every
    /// later run.
    pub fn recompute_without_cache(&mut self, problem: &str) {
        self.notes.push(format!(
            "{problem} (cached artifacts); recomputed without the cache"
        ));
        self.reads_cache = false;
        for (i, record) in self.records.iter_mut().enumerate() {
            if record.status != Status::Given {
                *record = Record::default();
                self.outputs[i] = None;
            }
        }
    }

    /// `S`'s output if this run already has it (never computes or reads anything).
    #[must_use]
    pub fn peek<S: Stage>(&self) -> Option<Arc<S::Output>> {
        self.outputs[S::ID.index()]
            .as_ref()
            .and_then(|value| Arc::clone(value).downcast::<S::Output>().ok())
    }

    /// Adds `S`'s output to `bundle` as its stage's section, under its key (computing it if
    /// needed).
    pub fn add_to<S: Stage>(&mut self, bundle: &mut Bundle) -> Result<()> {
        let value = self.output::<S>()?;
        let key = self.key::<S>()?;
        bundle.add_of_stage(S::ID.code(), value.as_ref(), key)?;
        Ok(())
    }

    /// An artifact file of stage `S`'s output with the mesh it refers to (as loaded, and as
    /// repaired), so the next stage (and every per-face export) needs this one file.
    pub fn stage_artifact<S: Stage>(&mut self) -> Result<Vec<u8>> {
        let mut bundle = Bundle::new();
        self.add_to::<stage::Load>(&mut bundle)?;
        self.add_to::<stage::Repair>(&mut bundle)?;
        self.add_to::<S>(&mut bundle)?;
        Ok(bundle.encode())
    }

    /// Names of the stages up to the last one this run used that it did not compute (taken
    /// from the work directory or the input, or not needed for what was asked), in table
    /// order. Stages past the last one used (descriptors, for a segmentation) are left out.
    #[must_use]
    pub fn reused_stages(&self) -> Vec<&'static str> {
        let last_used = StageId::ALL
            .iter()
            .rposition(|id| self.records[id.index()].status != Status::Unused)
            .unwrap_or(0);
        StageId::ALL[..=last_used]
            .iter()
            .filter(|id| !matches!(self.records[id.index()].status, Status::Computed(_)))
            .map(|id| id.name())
            .collect()
    }

    /// The stages this run read, computed or was given, in table order.
    #[must_use]
    pub fn stages_used(&self) -> Vec<StageId> {
        StageId::ALL
            .iter()
            .copied()
            .filter(|id| self.records[id.index()].status != Status::Unused)
            .collect()
    }

    /// Milliseconds per stage, by stage name (every stage of the table).
    #[must_use]
    pub fn timings(&self) -> serde_json::Map<String, serde_json::Value> {
        StageId::ALL
            .iter()
            .map(|id| (id.name().to_owned(), self.records[id.index()].ms.into()))
            .collect()
    }

    /// Every stage's record, by stage name.
    #[must_use]
    pub fn stage_records(&self) -> serde_json::Map<String, serde_json::Value> {
        StageId::ALL
            .iter()
            .map(|id| {
                let record = serde_json::to_value(&self.records[id.index()]).unwrap_or_default();
                (id.name().to_owned(), record)
            })
            .collect()
    }

    /// The warnings so far: the stages' and the notes on the cache.
    #[must_use]
    pub fn warnings(&self) -> Vec<String> {
        let mut warnings = self.source.warnings();
        warnings.extend(self.notes.iter().cloned());
        warnings
    }
}

/// Milliseconds.
#[must_use]
pub fn ms(d: Duration) -> f64 {
    d.as_secs_f64() * 1e3
}
