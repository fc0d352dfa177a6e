//! The whole segmentation, mesh to labels, with an optional make-style stage cache: every
//! stage's artifact is kept in the work directory under its cache key (input digest chained
//! from the mesh file's bytes, parameter digest), so a re-run recomputes only the stages whose
//! key changed, and a corrupted or stale artifact is detected by its header and checksum and
//! recomputed, never trusted.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use anyhow::{Context, Result};
use morphoseg_comptree::{Selection, TreeParams};
use morphoseg_core::artifact::{
    self, Artifact, CurvatureArtifact, Digest, DualGraph, SegmentationArtifact, TreeArtifact,
};
use morphoseg_core::maps::CurvatureMap;
use morphoseg_graph::GraphParams;
use morphoseg_watershed::{Algorithm, watershed_cut};
use serde::Serialize;

use crate::input::parse_input;
use crate::stages::{AttributeName, CurvatureOptions, LOAD_PARAMS, StageKey, WATERSHED_PARAMS};

/// How many regions to cut.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum RegionCount {
    /// Exactly this many (all minima when there are fewer).
    Exact(u32),
    /// Chosen from the tree: minima whose extinction value is at least this fraction of the
    /// largest finite one.
    Auto(f64),
}

/// Every parameter of the pipeline.
#[derive(Clone, Copy, Debug)]
pub struct SegmentParams {
    pub curvature: CurvatureOptions,
    pub map: CurvatureMap,
    pub smooth: u32,
    pub dihedral: f64,
    pub attribute: AttributeName,
    pub regions: RegionCount,
}

impl SegmentParams {
    fn graph_params(&self) -> String {
        format!(
            "morphoseg graph v1 map={} smooth={} dihedral={:e}",
            self.map.name(),
            self.smooth,
            self.dihedral
        )
    }

    fn tree_params(&self) -> String {
        let regions = match self.regions {
            RegionCount::Exact(n) => format!("regions={n}"),
            RegionCount::Auto(f) => format!("auto={f:e}"),
        };
        format!(
            "morphoseg tree v1 attribute={} {regions}",
            self.attribute.attribute().name()
        )
    }
}

/// Milliseconds per stage (0 for a stage taken from the cache).
#[derive(Clone, Copy, Debug, Default, Serialize)]
pub struct StageTimings {
    pub load: f64,
    pub curvature: f64,
    pub graph: f64,
    pub tree: f64,
    pub watershed: f64,
}

/// What the pipeline produced.
pub struct Segmented {
    /// The mesh (loaded, or from the curvature artifact; empty when not needed).
    pub mesh: morphoseg_core::Mesh,
    pub polygon_of_face: Vec<u32>,
    pub graph: DualGraph,
    pub labels: Vec<u32>,
    pub regions: u32,
    pub minima: u32,
    pub timings: StageTimings,
    /// Stages not recomputed: taken from the work directory, or not needed at all.
    pub cached: Vec<&'static str>,
    /// Problems with cached artifacts that were therefore recomputed.
    pub notes: Vec<String>,
}

/// One stage's artifact in the work directory: reused when its key matches and it decodes.
struct CacheSlot {
    path: Option<PathBuf>,
}

impl CacheSlot {
    fn new(work: Option<&Path>, stem: &str, stage: &str) -> Self {
        Self {
            path: work.map(|w| w.join(format!("{stem}.{stage}.art"))),
        }
    }

    fn load<A: Artifact>(&self, key: StageKey, notes: &mut Vec<String>) -> Option<A> {
        let path = self.path.as_ref()?;
        let header = artifact::read_header(path).ok()?;
        if header.input_digest != key.input || header.params_digest != key.params {
            return None; // stale: another input or other parameters
        }
        match artifact::read::<A>(path) {
            Ok((_, value)) => Some(value),
            Err(error) => {
                notes.push(format!("{error:#}; recomputed"));
                None
            }
        }
    }

    fn store<A: Artifact>(&self, value: &A, key: StageKey) -> Result<()> {
        if let Some(path) = &self.path {
            artifact::write_cache(path, value, key.input, key.params)?;
        }
        Ok(())
    }
}

fn ms(d: Duration) -> f64 {
    d.as_secs_f64() * 1e3
}

/// One pipeline run: its keys, cache slots and bookkeeping.
struct Run<'a> {
    path: &'a Path,
    params: &'a SegmentParams,
    warn: &'a dyn Fn(&str),
    bytes: Vec<u8>,
    keys: [StageKey; 4],
    /// Cache files of curvature, graph and segmentation (the tree slot stays unused).
    slots: [CacheSlot; 4],
    notes: Vec<String>,
    cached: Vec<&'static str>,
    timings: StageTimings,
    curvature: Option<CurvatureArtifact>,
}

const CURVATURE: usize = 0;
const GRAPH: usize = 1;
const WATERSHED: usize = 3;

impl Run<'_> {
    /// The curvature artifact: from the cache, or computed (parsing the mesh). Loaded at most
    /// once, and only when a later stage or the caller needs it.
    fn curvature(&mut self) -> Result<&CurvatureArtifact> {
        if self.curvature.is_none() {
            let started = Instant::now();
            let art = if let Some(c) =
                self.slots[CURVATURE].load(self.keys[CURVATURE], &mut self.notes)
            {
                self.cached.push("curvature");
                self.timings.load += ms(started.elapsed());
                c
            } else {
                let input = parse_input(self.path, &self.bytes, Duration::ZERO, self.warn)?;
                self.timings.load += ms(started.elapsed());
                let computed = Instant::now();
                let field = morphoseg_curvature::compute_curvature(
                    &input.mesh,
                    &self.params.curvature.params(),
                )
                .with_context(|| format!("{}: curvature", self.path.display()))?;
                let art = CurvatureArtifact {
                    mesh: input.mesh,
                    field,
                    method: self.params.curvature.describe(),
                    polygon_of_face: input.polygon_of_face,
                };
                self.slots[CURVATURE].store(&art, self.keys[CURVATURE])?;
                self.timings.curvature = ms(computed.elapsed());
                art
            };
            self.curvature = Some(art);
        }
        self.curvature
            .as_ref()
            .context("curvature stage produced nothing")
    }

    fn graph(&mut self) -> Result<DualGraph> {
        if let Some(g) = self.slots[GRAPH].load::<DualGraph>(self.keys[GRAPH], &mut self.notes) {
            self.cached.push("graph");
            return Ok(g);
        }
        let params = GraphParams {
            map: self.params.map,
            smoothing_passes: self.params.smooth,
            concave_dihedral: self.params.dihedral,
        };
        let path = self.path;
        let curvature = self.curvature()?;
        let computed = Instant::now();
        let mut g = morphoseg_graph::dual_graph(&curvature.mesh, &curvature.field, &params)
            .with_context(|| format!("{}: dual graph", path.display()))?;
        g.polygon_of_face.clone_from(&curvature.polygon_of_face);
        self.slots[GRAPH].store(&g, self.keys[GRAPH])?;
        self.timings.graph = ms(computed.elapsed());
        Ok(g)
    }

    /// The filtered tree. Not cached: its key includes the region count, so whenever it would
    /// be reused the segmentation after it is reused too (and writing it costs as much as
    /// computing it).
    fn tree(&mut self, graph: &DualGraph) -> Result<TreeArtifact> {
        let computed = Instant::now();
        let selection = match self.params.regions {
            RegionCount::Exact(n) => Selection::Regions(n),
            RegionCount::Auto(f) => Selection::Relative(f),
        };
        let tree_params = TreeParams {
            attribute: self.params.attribute.attribute(),
            selection,
        };
        let filtered =
            morphoseg_comptree::component_tree(&graph.graph, Some(&graph.face_areas), &tree_params)
                .with_context(|| format!("{}: component tree", self.path.display()))?;
        if let RegionCount::Exact(n) = self.params.regions {
            let minima = filtered.minima.len() as u32;
            if n > minima {
                (self.warn)(&format!(
                    "{}: --regions {n}, but the map has only {minima} minima: {minima} regions",
                    self.path.display()
                ));
            } else if n < filtered.kept {
                (self.warn)(&format!(
                    "{}: --regions {n}, but the mesh has {} connected components, each keeps a region",
                    self.path.display(),
                    filtered.components
                ));
            }
        }
        let tree = TreeArtifact {
            graph: morphoseg_core::graph::EdgeWeightedGraph::default(),
            vertex_areas: Vec::new(),
            tree: filtered.tree,
            attribute: tree_params.attribute.name().to_owned(),
            minima: filtered.minima.len() as u32,
            kept_minima: filtered.kept,
            filtered_weights: filtered.filtered_weights,
        };
        self.timings.tree = ms(computed.elapsed());
        Ok(tree)
    }

    fn watershed(
        &mut self,
        graph: &DualGraph,
        tree: &TreeArtifact,
    ) -> Result<SegmentationArtifact> {
        let computed = Instant::now();
        let cut = watershed_cut(
            &graph.graph,
            &tree.filtered_weights,
            Algorithm::SpanningForest,
        )
        .with_context(|| format!("{}: watershed", self.path.display()))?;
        let s = SegmentationArtifact {
            segmentation: cut.segmentation,
            minima_before_filtering: tree.minima,
            polygon_of_face: graph.polygon_of_face.clone(),
        };
        self.slots[WATERSHED].store(&s, self.keys[WATERSHED])?;
        self.timings.watershed = ms(computed.elapsed());
        Ok(s)
    }
}

/// Runs mesh → curvature → dual graph → component tree + filter → watershed on `path`.
/// `need_geometry`: whether the caller needs the mesh and the graph (outputs other than labels);
/// without it, cached stages upstream of the first stage to run are not even read.
pub fn segment(
    path: &Path,
    params: &SegmentParams,
    work: Option<&Path>,
    need_geometry: bool,
    warn: &dyn Fn(&str),
) -> Result<Segmented> {
    if let Some(dir) = work {
        std::fs::create_dir_all(dir)
            .with_context(|| format!("cannot create the work directory {}", dir.display()))?;
    }
    let stem = path
        .file_name()
        .map_or_else(|| "mesh".into(), |n| n.to_string_lossy().into_owned());
    let started = Instant::now();
    let bytes = std::fs::read(path).with_context(|| format!("cannot read {}", path.display()))?;
    let load_key = StageKey {
        input: Digest::of_bytes(&bytes),
        params: Digest::of_bytes(LOAD_PARAMS.as_bytes()),
    };
    let curvature_key = load_key.then(&crate::stages::curvature_params(params.curvature));
    let graph_key = curvature_key.then(&params.graph_params());
    let tree_key = graph_key.then(&params.tree_params());
    let watershed_key = tree_key.then(WATERSHED_PARAMS);
    let mut run = Run {
        path,
        params,
        warn,
        bytes,
        keys: [curvature_key, graph_key, tree_key, watershed_key],
        slots: ["curv", "graph", "tree", "seg"].map(|stage| CacheSlot::new(work, &stem, stage)),
        notes: Vec::new(),
        cached: Vec::new(),
        timings: StageTimings {
            load: ms(started.elapsed()),
            ..StageTimings::default()
        },
        curvature: None,
    };

    let cached_segmentation =
        run.slots[WATERSHED].load::<SegmentationArtifact>(run.keys[WATERSHED], &mut run.notes);
    let (graph, segmentation) = if let Some(s) = cached_segmentation {
        run.cached.extend(["tree", "watershed"]);
        if need_geometry {
            (Some(run.graph()?), s)
        } else {
            // Nothing upstream is needed: not even read.
            run.cached.extend(["curvature", "graph"]);
            (None, s)
        }
    } else {
        let graph = run.graph()?;
        let tree = run.tree(&graph)?;
        let segmentation = run.watershed(&graph, &tree)?;
        (Some(graph), segmentation)
    };
    if need_geometry {
        run.curvature()?;
    }
    let order = ["curvature", "graph", "tree", "watershed"];
    run.cached
        .sort_by_key(|stage| order.iter().position(|s| s == stage));
    run.cached.dedup();
    let mesh = run.curvature.take().map(|c| c.mesh).unwrap_or_default();
    let polygon_of_face = segmentation.polygon_of_face;
    Ok(Segmented {
        polygon_of_face,
        mesh,
        regions: segmentation.segmentation.region_count,
        minima: segmentation.minima_before_filtering,
        labels: segmentation.segmentation.labels,
        graph: graph.unwrap_or_default(),
        timings: run.timings,
        cached: run.cached,
        notes: run.notes,
    })
}
