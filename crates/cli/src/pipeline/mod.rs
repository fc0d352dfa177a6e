//! Running the stage table: one generic cached step for every stage.
//!
//! A [`Run`] is one input file (a mesh, or an artifact whose sections stand in for the stages
//! that wrote them) with the parameters of every stage. Asking it for a stage's output computes
//! the stage's key from its parents' keys without loading anything, reuses the stage's artifact
//! from the work directory when its section carries that key and decodes and validates, and
//! otherwise gets the parents' outputs (the same way, recursively), computes, stores and
//! records why. So a stage whose output is not needed is never read, and changing a parameter
//! recomputes that stage and its descendants only.

pub mod table;

use std::any::Any;
use std::path::{Path, PathBuf};
use std::rc::Rc;
use std::time::{Duration, Instant};

use anyhow::{Context, Result, anyhow, bail};
use morphoseg_artifact::{Artifact, ArtifactError, ArtifactFile, ArtifactKind, Bundle, CacheKey};
use morphoseg_io::Durability;
use serde::Serialize;

use crate::params::{SegmentParams, StageParams};
pub use table::{StageId, stage};

/// A row of the stage table (implemented by the `stage_table!` macro, one type per row).
pub trait Stage: 'static {
    /// The row.
    const ID: StageId;
    /// Its parameter struct.
    type Params: StageParams;
    /// Its artifact (the default value stands in for it when the stage is off).
    type Output: Artifact + Default + 'static;
    /// The stages whose outputs it reads, as a tuple of row types.
    type Parents: Parents;
    /// Its parameters among all of them.
    fn params(all: &SegmentParams) -> &Self::Params;
    /// Computes the output from the parents' outputs.
    fn compute(
        source: &Source<'_>,
        parents: &<Self::Parents as Parents>::Outputs,
        params: &Self::Params,
    ) -> Result<Self::Output>;
}

/// A tuple of stages: their keys and outputs, obtained through a run.
pub trait Parents {
    /// The tuple of their outputs.
    type Outputs;
    /// Their keys, in order.
    fn keys(run: &mut Run<'_>) -> Result<Vec<CacheKey>>;
    /// Their outputs, in order.
    fn outputs(run: &mut Run<'_>) -> Result<Self::Outputs>;
}

macro_rules! parents_tuple {
    ($($p:ident),*) => {
        impl<$($p: Stage),*> Parents for ($($p,)*) {
            type Outputs = ($(Rc<$p::Output>,)*);
            #[allow(unused_variables)]
            fn keys(run: &mut Run<'_>) -> Result<Vec<CacheKey>> {
                Ok(vec![$(run.key::<$p>()?),*])
            }
            #[allow(unused_variables, clippy::unused_unit)]
            fn outputs(run: &mut Run<'_>) -> Result<Self::Outputs> {
                Ok(($(run.output::<$p>()?,)*))
            }
        }
    };
}
parents_tuple!();
parents_tuple!(A);
parents_tuple!(A, B);
parents_tuple!(A, B, C);
parents_tuple!(A, B, C, D);

/// The input of a run: a mesh file's bytes, or an artifact file whose sections are given.
pub struct Source<'a> {
    /// The file, for messages.
    pub path: &'a Path,
    bytes: Option<Vec<u8>>,
    artifact: Option<ArtifactFile>,
    warn: &'a dyn Fn(&str),
}

impl<'a> Source<'a> {
    /// Reads `path`: an artifact is opened (its header only), a mesh file is read whole.
    pub fn open(path: &'a Path, warn: &'a dyn Fn(&str)) -> Result<Self> {
        let bytes =
            std::fs::read(path).with_context(|| format!("cannot read {}", path.display()))?;
        refuse_misnamed_artifact(path, &bytes)?;
        if morphoseg_artifact::is_artifact(&bytes) {
            drop(bytes);
            let file = ArtifactFile::open(path)?;
            return Ok(Self {
                path,
                bytes: None,
                artifact: Some(file),
                warn,
            });
        }
        Ok(Self {
            path,
            bytes: Some(bytes),
            artifact: None,
            warn,
        })
    }

    /// The mesh file's bytes (not for an artifact input, whose first stage is given).
    pub fn bytes(&self) -> Result<&[u8]> {
        match (&self.bytes, &self.artifact) {
            (Some(bytes), _) => Ok(bytes),
            (None, Some(file)) => Err(anyhow!(
                "{}: {}",
                self.path.display(),
                ArtifactError::MissingSection {
                    found: morphoseg_artifact::describe_kinds(&file.header.kinds()),
                    expected: ArtifactKind::Mesh,
                }
            )),
            (None, None) => bail!("{}: nothing to read", self.path.display()),
        }
    }

    /// Passes a warning on (stderr unless `--quiet`).
    pub fn warn(&self, message: &str) {
        (self.warn)(message);
    }

    /// The key of the section of `kind` the input artifact holds, if any.
    fn given(&self, kind: ArtifactKind) -> Option<CacheKey> {
        self.artifact
            .as_ref()
            .and_then(|f| f.header.section(kind))
            .map(|s| s.key)
    }
}

/// Why a stage was computed.
#[derive(Clone, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Reason {
    /// No work directory.
    NoCache,
    /// The work directory had no artifact for it.
    NotCached,
    /// Its cached artifact was made from other inputs or parameters.
    Changed,
    /// Its cached artifact could not be used (damaged, wrong version); see the notes.
    Damaged,
    /// Cached artifacts that each validated did not fit together; see the notes.
    Inconsistent,
}

/// What a run did with a stage.
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case", tag = "status", content = "reason")]
pub enum Status {
    /// Not needed for the requested outputs, or its term is off: not even read.
    #[default]
    Unused,
    /// Taken from the input artifact.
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

/// The work directory of a run: one artifact per stage, named after the input's path.
struct Cache {
    dir: PathBuf,
    slot: String,
}

impl Cache {
    /// The slot of `input` in `dir`: its file name (for people) and a digest of its absolute
    /// path (so two inputs of the same name in different folders keep separate artifacts).
    fn new(dir: &Path, input: &Path) -> Result<Self> {
        std::fs::create_dir_all(dir)
            .with_context(|| format!("cannot create the work directory {}", dir.display()))?;
        // What a killed run left behind.
        morphoseg_io::remove_stale_temporaries(dir);
        let absolute = std::path::absolute(input).unwrap_or_else(|_| input.to_path_buf());
        let path_digest =
            morphoseg_artifact::Digest::of_bytes(absolute.as_os_str().as_encoded_bytes());
        let name = input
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
        Ok(Self {
            dir: dir.to_path_buf(),
            slot: format!("{name}.{}", &path_digest.to_hex()[..12]),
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
            Err(error) => return Err((Reason::Damaged, error.to_string())),
        };
        match file.header.section(A::KIND) {
            Some(section) if section.key == key => {}
            Some(_) => return Err((Reason::Changed, String::new())),
            None => {
                return Err((
                    Reason::Damaged,
                    format!("{}: no {}", path.display(), A::KIND.name()),
                ));
            }
        }
        file.read::<A>()
            .map(|(_, value)| value)
            .map_err(|error| (Reason::Damaged, error.to_string()))
    }

    fn store<A: Artifact>(&self, id: StageId, value: &A, key: CacheKey) -> Result<()> {
        let mut bundle = Bundle::new();
        bundle.add(value, key)?;
        bundle.write(&self.path(id), Durability::Unsynced)?;
        Ok(())
    }
}

const STAGES: usize = StageId::ALL.len();

/// One input through the stage table.
pub struct Run<'a> {
    source: Source<'a>,
    params: &'a SegmentParams,
    cache: Option<Cache>,
    keys: [Option<CacheKey>; STAGES],
    outputs: [Option<Rc<dyn Any>>; STAGES],
    /// What happened to each stage, in table order.
    pub records: [Record; STAGES],
    /// Problems with cached artifacts, which were therefore recomputed.
    pub notes: Vec<String>,
    /// False after [`Run::recompute_without_cache`]: the work directory is written, not read.
    reads_cache: bool,
}

/// A file named `.art` must be an artifact (rather than be tried as a mesh of no format).
pub fn refuse_misnamed_artifact(path: &Path, bytes: &[u8]) -> Result<()> {
    let named_artifact = path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("art"));
    if named_artifact && !morphoseg_artifact::is_artifact(bytes) {
        bail!(
            "{}: not a morphoseg artifact ({})",
            path.display(),
            if bytes.is_empty() {
                "the file is empty".to_owned()
            } else {
                format!("{} bytes without the artifact signature", bytes.len())
            }
        );
    }
    Ok(())
}

impl<'a> Run<'a> {
    /// A run of `path` with `params`, caching every stage in `work` when given.
    pub fn new(
        path: &'a Path,
        params: &'a SegmentParams,
        work: Option<&Path>,
        warn: &'a dyn Fn(&str),
    ) -> Result<Self> {
        let started = Instant::now();
        params.check().map_err(anyhow::Error::msg)?;
        let source = Source::open(path, warn)?;
        let cache = work.map(|dir| Cache::new(dir, path)).transpose()?;
        let mut run = Self {
            source,
            params,
            cache,
            keys: [None; STAGES],
            outputs: std::array::from_fn(|_| None),
            records: std::array::from_fn(|_| Record::default()),
            notes: Vec::new(),
            reads_cache: true,
        };
        run.records[StageId::Load.index()].ms = ms(started.elapsed());
        Ok(run)
    }

    /// The input.
    pub fn source(&self) -> &Source<'a> {
        &self.source
    }

    /// The stages the input artifact gives (none for a mesh file).
    pub fn given(&self) -> Vec<StageId> {
        StageId::ALL
            .iter()
            .copied()
            .filter(|id| self.source.given(id.kind()).is_some())
            .collect()
    }

    /// The cache key of `S`'s output, computed from the parents' keys without reading them.
    pub fn key<S: Stage>(&mut self) -> Result<CacheKey> {
        let i = S::ID.index();
        if let Some(key) = self.keys[i] {
            return Ok(key);
        }
        let key = if let Some(key) = self.source.given(S::Output::KIND) {
            key
        } else if !table::needed(S::ID, self.params) {
            CacheKey::derive(&[], &format!("morphoseg {} off", S::ID.name()))
        } else {
            let text = format!(
                "morphoseg {} v{} {}",
                S::ID.name(),
                S::ID.version(),
                S::params(self.params).key_text()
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
    pub fn output<S: Stage>(&mut self) -> Result<Rc<S::Output>> {
        let i = S::ID.index();
        if let Some(value) = &self.outputs[i] {
            return Rc::clone(value)
                .downcast::<S::Output>()
                .map_err(|_| anyhow!("stage {} stored another type", S::ID.name()));
        }
        let started = Instant::now();
        let (value, status) = if !table::needed(S::ID, self.params) {
            (S::Output::default(), Status::Unused)
        } else if self.source.given(S::Output::KIND).is_some() {
            let file = self
                .source
                .artifact
                .as_mut()
                .context("an artifact input has no file")?;
            (file.read::<S::Output>()?.1, Status::Given)
        } else {
            let key = self.key::<S>()?;
            let cached = self
                .cache
                .as_ref()
                .map(|c| c.load::<S::Output>(S::ID, key))
                .filter(|_| self.reads_cache);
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
                    let computed = Instant::now();
                    let value = S::compute(&self.source, &parents, S::params(self.params))?;
                    debug_assert!(value.validate().is_ok(), "{}", S::ID.name());
                    if let Some(cache) = &self.cache {
                        cache.store(S::ID, &value, key)?;
                    }
                    self.records[i].ms += ms(computed.elapsed());
                    let value = Rc::new(value);
                    self.outputs[i] = Some(Rc::clone(&value) as Rc<dyn Any>);
                    self.records[i].status = Status::Computed(reason);
                    return Ok(value);
                }
            }
        };
        self.records[i].ms += ms(started.elapsed());
        self.records[i].status = status;
        let value = Rc::new(value);
        self.outputs[i] = Some(Rc::clone(&value) as Rc<dyn Any>);
        Ok(value)
    }

    /// Whether any stage came from the work directory.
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
    pub fn peek<S: Stage>(&self) -> Option<Rc<S::Output>> {
        self.outputs[S::ID.index()]
            .as_ref()
            .and_then(|value| Rc::clone(value).downcast::<S::Output>().ok())
    }

    /// Adds `S`'s output to `bundle` under its key (computing it if needed).
    pub fn add_to<S: Stage>(&mut self, bundle: &mut Bundle) -> Result<()> {
        let value = self.output::<S>()?;
        let key = self.key::<S>()?;
        bundle.add(value.as_ref(), key)?;
        Ok(())
    }

    /// Names of the stages up to the last one this run used that it did not compute (taken
    /// from the work directory or the input, or not needed for what was asked), in table
    /// order. Stages past the last one used (descriptors, for a segmentation) are left out.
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

    /// Milliseconds per stage, by stage name.
    pub fn timings(&self) -> serde_json::Map<String, serde_json::Value> {
        StageId::ALL
            .iter()
            .map(|id| (id.name().to_owned(), self.records[id.index()].ms.into()))
            .collect()
    }

    /// Every stage's record, by stage name.
    pub fn stage_records(&self) -> serde_json::Map<String, serde_json::Value> {
        StageId::ALL
            .iter()
            .map(|id| {
                let record = serde_json::to_value(&self.records[id.index()]).unwrap_or_default();
                (id.name().to_owned(), record)
            })
            .collect()
    }
}

/// Milliseconds.
pub fn ms(d: Duration) -> f64 {
    d.as_secs_f64() * 1e3
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::{AttributeName, CurvatureParams, CutParams, GraphParams, Method};

    /// Every stage's key, in table order, computed without running anything.
    fn all_keys(path: &Path, params: &SegmentParams) -> Vec<CacheKey> {
        let warn = |_: &str| {};
        let mut run = Run::new(path, params, None, &warn).unwrap();
        let keys = vec![
            run.key::<stage::Load>().unwrap(),
            run.key::<stage::Repair>().unwrap(),
            run.key::<stage::Curvature>().unwrap(),
            run.key::<stage::Graph>().unwrap(),
            run.key::<stage::Thickness>().unwrap(),
            run.key::<stage::Hierarchy>().unwrap(),
            run.key::<stage::Cut>().unwrap(),
            run.key::<stage::Describe>().unwrap(),
        ];
        assert_eq!(keys.len(), StageId::ALL.len(), "a stage is missing here");
        assert!(run.records.iter().all(|r| r.status == Status::Unused));
        keys
    }

    /// A tetrahedron as an OBJ file in `dir`.
    fn tetrahedron_file(dir: &Path) -> PathBuf {
        let mesh = dir.join("tet.obj");
        std::fs::write(
            &mesh,
            "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n",
        )
        .unwrap();
        mesh
    }

    /// `id` and every stage that reads it, directly or not.
    fn with_descendants(id: StageId) -> Vec<StageId> {
        let mut out = vec![id];
        for &other in StageId::ALL {
            if other.parents().iter().any(|p| out.contains(p)) {
                out.push(other);
            }
        }
        out
    }

    #[test]
    fn the_table_lists_parents_before_their_stages() {
        for &id in StageId::ALL {
            assert!(
                id.parents().iter().all(|p| p.index() < id.index()),
                "{id:?}"
            );
            assert_eq!(StageId::ALL[id.index()], id);
        }
    }

    #[test]
    fn a_parameter_changes_the_keys_of_its_stage_and_descendants_only() {
        let dir = tempfile::tempdir().unwrap();
        let mesh = tetrahedron_file(dir.path());
        let base = SegmentParams::default();
        let base_keys = all_keys(&mesh, &base);
        let variations = [
            (
                StageId::Repair,
                SegmentParams {
                    repair: crate::params::RepairParams {
                        repair: crate::params::RepairMode::Voxel,
                        ..crate::params::RepairParams::default()
                    },
                    ..base.clone()
                },
            ),
            (
                StageId::Curvature,
                SegmentParams {
                    curvature: CurvatureParams {
                        method: Method::Quadric,
                        ..CurvatureParams::default()
                    },
                    ..base.clone()
                },
            ),
            (
                StageId::Graph,
                SegmentParams {
                    graph: GraphParams {
                        map: morphoseg_graph::maps::CurvatureMap::InverseMean,
                        ..GraphParams::default()
                    },
                    ..base.clone()
                },
            ),
            (
                StageId::Thickness,
                SegmentParams {
                    thickness: crate::params::ThicknessParams {
                        sdf_rays: 8.try_into().unwrap(),
                        ..crate::params::ThicknessParams::default()
                    },
                    ..base.clone()
                },
            ),
            (
                StageId::Hierarchy,
                SegmentParams {
                    hierarchy: crate::params::HierarchyParams {
                        attribute: AttributeName::Area,
                        ..crate::params::HierarchyParams::default()
                    },
                    ..base.clone()
                },
            ),
            (
                StageId::Cut,
                SegmentParams {
                    cut: CutParams::exact(3),
                    ..base.clone()
                },
            ),
        ];
        for (changed, params) in &variations {
            let keys = all_keys(&mesh, params);
            let affected = with_descendants(*changed);
            for &id in StageId::ALL {
                assert_eq!(
                    keys[id.index()] != base_keys[id.index()],
                    affected.contains(&id),
                    "changing {changed:?} and {id:?}"
                );
            }
        }
        // The load stage has no parameters: its input is the file, and a new file changes
        // every key.
        assert!(StageId::Load.param_keys().is_empty());
        std::fs::write(
            &mesh,
            "v 0 0 0\nv 2 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n",
        )
        .unwrap();
        let keys = all_keys(&mesh, &base);
        assert!(keys.iter().zip(&base_keys).all(|(a, b)| a != b));
    }

    #[test]
    fn the_thickness_stage_is_off_without_the_contrast() {
        let dir = tempfile::tempdir().unwrap();
        let mesh = tetrahedron_file(dir.path());
        let base = SegmentParams::default();
        let base_keys = all_keys(&mesh, &base);
        // Its parameters change no key, and it is never computed.
        let off = SegmentParams {
            hierarchy: crate::params::HierarchyParams {
                merge_thickness: 0.0.try_into().unwrap(),
                ..crate::params::HierarchyParams::default()
            },
            ..base.clone()
        };
        let off_rays = SegmentParams {
            thickness: crate::params::ThicknessParams {
                sdf_rays: 8.try_into().unwrap(),
                ..crate::params::ThicknessParams::default()
            },
            ..off.clone()
        };
        assert_eq!(all_keys(&mesh, &off), all_keys(&mesh, &off_rays));
        assert_ne!(
            all_keys(&mesh, &off)[StageId::Thickness.index()],
            base_keys[StageId::Thickness.index()]
        );
        let warn = |_: &str| {};
        let mut run = Run::new(&mesh, &off, None, &warn).unwrap();
        assert!(run.output::<stage::Thickness>().unwrap().faces.is_empty());
        run.output::<stage::Cut>().unwrap();
        assert_eq!(
            run.records[StageId::Thickness.index()].status,
            Status::Unused
        );
    }
}
