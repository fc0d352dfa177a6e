//! The whole segmentation, mesh to labels, with an optional make-style stage cache: every
//! stage's artifact is kept in the work directory under its cache key (input digest chained
//! from the mesh file's bytes, parameter digest), so a re-run recomputes only the stages whose
//! key changed, and a corrupted or stale artifact is detected by its header and checksum and
//! recomputed, never trusted.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use anyhow::{Context, Result, bail};
use morphoseg_comptree::Selection;
use morphoseg_core::artifact::{
    self, Artifact, CurvatureArtifact, Digest, DualGraph, HierarchyArtifact, SegmentationArtifact,
};
use morphoseg_core::graph::EdgeWeightedGraph;
use morphoseg_core::maps::CurvatureMap;
use morphoseg_graph::GraphParams;
use morphoseg_watershed::{Algorithm, watershed_cut};
use serde::Serialize;

use crate::input::parse_input;
use crate::stages::{AttributeName, CurvatureOptions, LOAD_PARAMS, StageKey, region_count_warning};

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

    fn hierarchy_params(&self) -> String {
        format!(
            "morphoseg hierarchy v1 attribute={}",
            self.attribute.attribute().name()
        )
    }

    fn selection_params(&self) -> String {
        match self.regions {
            RegionCount::Exact(n) => format!("morphoseg select+watershed v1 regions={n}"),
            RegionCount::Auto(f) => format!("morphoseg select+watershed v1 auto={f:e}"),
        }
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
    /// Cache files of curvature, graph, hierarchy and segmentation.
    slots: [CacheSlot; 4],
    notes: Vec<String>,
    cached: Vec<&'static str>,
    timings: StageTimings,
    curvature: Option<CurvatureArtifact>,
}

const CURVATURE: usize = 0;
const GRAPH: usize = 1;
const HIERARCHY: usize = 2;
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

    /// The component tree and ranked minima for the attribute: cached, since it does not
    /// depend on the region count.
    fn hierarchy(&mut self, graph: &mut Option<DualGraph>) -> Result<HierarchyArtifact> {
        if let Some(h) =
            self.slots[HIERARCHY].load::<HierarchyArtifact>(self.keys[HIERARCHY], &mut self.notes)
        {
            self.cached.push("tree");
            return Ok(h);
        }
        if graph.is_none() {
            *graph = Some(self.graph()?);
        }
        let Some(graph) = graph.as_ref() else {
            bail!("graph stage produced nothing");
        };
        let computed = Instant::now();
        let attribute = self.params.attribute.attribute();
        let h = morphoseg_comptree::hierarchy(&graph.graph, Some(&graph.face_areas), attribute)
            .with_context(|| format!("{}: component tree", self.path.display()))?;
        let art = HierarchyArtifact {
            attribute: attribute.name().to_owned(),
            forest_edges: h
                .forest_edges
                .iter()
                .map(|&e| graph.graph.edges[e as usize])
                .collect(),
            forest_nodes: h.forest_nodes,
            tree: h.tree,
            minima: h.minima,
            extinction: h.extinction,
            components: h.components,
            polygon_of_face: graph.polygon_of_face.clone(),
        };
        self.slots[HIERARCHY].store(&art, self.keys[HIERARCHY])?;
        self.timings.tree = ms(computed.elapsed());
        Ok(art)
    }

    /// Keeps the requested minima and cuts the watershed of F′ on the spanning forest (the
    /// edges off it are +∞ in F′ and never join two regions).
    fn cut(&mut self, art: HierarchyArtifact) -> Result<SegmentationArtifact> {
        let started = Instant::now();
        let selection = match self.params.regions {
            RegionCount::Exact(n) => Selection::Regions(n),
            RegionCount::Auto(f) => Selection::Relative(f),
        };
        let leaf_count = art.tree.leaf_count;
        let minima = art.minima.len() as u32;
        let hierarchy = morphoseg_comptree::Hierarchy {
            tree: art.tree,
            minima: art.minima,
            extinction: art.extinction,
            components: art.components,
            forest_edges: Vec::new(),
            forest_nodes: art.forest_nodes,
        };
        let selected = hierarchy.select(selection);
        if let RegionCount::Exact(n) = self.params.regions
            && let Some(warning) =
                region_count_warning(n, minima, selected.kept, hierarchy.components)
        {
            (self.warn)(&format!("{}: {warning}", self.path.display()));
        }
        self.timings.tree += ms(started.elapsed());
        let computed = Instant::now();
        let forest =
            EdgeWeightedGraph::from_edges(leaf_count, art.forest_edges, selected.forest_weights)
                .map_err(|e| anyhow::anyhow!("{}: spanning forest: {e}", self.path.display()))?;
        let cut = watershed_cut(&forest, &forest.weights, Algorithm::SpanningForest)
            .with_context(|| format!("{}: watershed", self.path.display()))?;
        let s = SegmentationArtifact {
            segmentation: cut.segmentation,
            minima_before_filtering: minima,
            polygon_of_face: art.polygon_of_face,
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
    let hierarchy_key = graph_key.then(&params.hierarchy_params());
    let watershed_key = hierarchy_key.then(&params.selection_params());
    let mut run = Run {
        path,
        params,
        warn,
        bytes,
        keys: [curvature_key, graph_key, hierarchy_key, watershed_key],
        slots: ["curv", "graph", "hier", "seg"].map(|stage| CacheSlot::new(work, &stem, stage)),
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
        let mut graph = None;
        let hierarchy = run.hierarchy(&mut graph)?;
        let segmentation = run.cut(hierarchy)?;
        if graph.is_none() {
            if need_geometry {
                graph = Some(run.graph()?);
            } else {
                // The cached hierarchy was enough: nothing upstream was read.
                run.cached.extend(["curvature", "graph"]);
            }
        }
        (graph, segmentation)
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
