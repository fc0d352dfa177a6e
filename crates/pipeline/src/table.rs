//! The per-mesh pipeline, declared once as a table of stages.
//!
//! A row names the stage (its id, its name in reports, the stem of its cache file, the stable
//! code its artifact sections carry), its parent stages, its parameter struct (declared by the
//! stage crate; the row names the field of [`PipelineParams`] that holds it), its artifact type,
//! the function that computes it from its parents' outputs, and the crates whose code that is
//! (their build-time digests are part of its cache key). Everything else is derived from the
//! rows: [`PipelineParams`] and its keys, the command-line options of every stage command, the
//! DAG ([`StageId::parents`], [`StageId::ancestors`], [`StageId::descendants`]), keys, records
//! and reports. The compute functions below only convert between the stages' outputs and call
//! a stage crate.

use std::path::Path;
use std::sync::Arc;

use morphoseg_artifact::{
    Artifact, ArtifactKind, CacheKey, CurvatureArtifact, MeshArtifact, RepairArtifact,
    SegmentationArtifact,
};
use morphoseg_comptree::{
    CutParams, HierarchyParams, MergeThickness, Ranking, Regions, Selection, region_count_warning,
};
use morphoseg_curvature::CurvatureParams;
use morphoseg_descriptors::DescribeParams;
use morphoseg_graph::GraphParams;
use morphoseg_io::LoadParams;
use morphoseg_mesh::Mesh;
use morphoseg_mesh::descriptors::Descriptors;
use morphoseg_mesh::geometry::FaceAreas;
use morphoseg_mesh::graph::DualGraph;
use morphoseg_mesh::mesh::power_of_two;
use morphoseg_mesh::params::StageParams;
use morphoseg_mesh::provenance::VertexOrder;
use morphoseg_mesh::thickness::Thickness;
use morphoseg_mesh::tree::Hierarchy;
use morphoseg_mesh_repair::RepairParams;
use morphoseg_regions::{EdgeCues, FaceAdjacency, MergeParams, PartParams, Sight, SightSurface};
use morphoseg_thickness::ThicknessParams;

use crate::error::{Error, Result};
use crate::params::field_names;
use crate::run::{ParamsOf, ParamsOrGiven, Parents, Run, Source, Stage};

macro_rules! stage_table {
    ($(
        $id:ident: $name:literal, $stem:literal, code $code:literal,
        [$($parent:ident),* $(; params of $read:ident)?], $field:ident: $params:ty => $output:ty,
        $compute:path,
        [$($implementation:path),*];
    )*) => {
        /// Every stage of the per-mesh pipeline, in pipeline order.
        #[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
        pub enum StageId {
            $(
                #[doc = concat!("The `", $name, "` stage.")]
                $id,
            )*
        }

        impl StageId {
            /// Every stage, in pipeline order (parents before their stages).
            pub const ALL: &'static [StageId] = &[$(StageId::$id),*];

            /// The stage's name in reports (`stages`, `timings_ms`, `cached_stages`).
            #[must_use]
            pub fn name(self) -> &'static str {
                match self { $(StageId::$id => $name),* }
            }

            /// The stem of its cache file in a work directory (`<mesh>.<stem>.art`).
            #[must_use]
            pub fn file_stem(self) -> &'static str {
                match self { $(StageId::$id => $stem),* }
            }

            /// The code its artifact sections carry (stable: it is written into files).
            #[must_use]
            pub fn code(self) -> u32 {
                match self { $(StageId::$id => $code),* }
            }

            /// The stages it reads: their outputs, and (after `params of` in the table) one
            /// whose parameters alone it reads, which is not computed for it. What it depends
            /// on, for keys, options and the stages a command involves.
            #[must_use]
            pub fn parents(self) -> &'static [StageId] {
                match self { $(StageId::$id => &[$(StageId::$parent,)* $(StageId::$read)?]),* }
            }

            /// The rows among [`parents`](Self::parents) whose parameters alone it reads.
            #[must_use]
            pub fn reads_params_of(self) -> &'static [StageId] {
                match self { $(StageId::$id => &[$(StageId::$read)?]),* }
            }

            /// The kind of its artifact section.
            #[must_use]
            pub fn kind(self) -> ArtifactKind {
                match self { $(StageId::$id => <$output as Artifact>::KIND),* }
            }

            /// The keys of its parameters (`--key` on the command line, `key =` in a file).
            #[must_use]
            pub fn param_keys(self) -> &'static [&'static str] {
                match self { $(StageId::$id => field_names::<$params>()),* }
            }

            /// The code it runs, as its cache key names it: each crate's version and source
            /// digest, and this table's (the compute functions are glue, but glue too).
            #[must_use]
            pub fn implementation(self) -> String {
                let crates: &[&str] = match self {
                    $(StageId::$id => &[$($implementation),*]),*
                };
                let mut text = crates.join(" ");
                text.push(' ');
                text.push_str(crate::IMPLEMENTATION);
                text
            }
        }

        /// One type per row, implementing [`Stage`].
        pub mod stage {
            $(
                #[doc = concat!("The `", $name, "` stage.")]
                pub struct $id;
            )*
        }

        $(
            impl Stage for stage::$id {
                const ID: StageId = StageId::$id;
                type Params = $params;
                type Output = $output;
                type Parents = ($(stage::$parent,)* $(ParamsOf<stage::$read>,)?);

                fn params(all: &PipelineParams) -> &$params {
                    &all.$field
                }

                fn compute(
                    source: &Source<'_>,
                    parents: &<Self::Parents as Parents>::Outputs,
                    params: &$params,
                ) -> Result<$output> {
                    $compute(source, parents, params)
                }
            }
        )*

        /// Every parameter of the pipeline: the parameter struct of each stage, as the stage
        /// crate declares it, one field per row. Keys are flat (`--rings`, `rings = 6`) and
        /// unique across stages (a test checks).
        #[derive(Clone, Debug, Default, PartialEq)]
        #[cfg_attr(feature = "clap", derive(clap::Args))]
        pub struct PipelineParams {
            $(
                #[doc = concat!("The `", $name, "` stage's parameters.")]
                #[cfg_attr(feature = "clap", command(flatten))]
                pub $field: $params,
            )*
        }

        impl PipelineParams {
            /// The effective parameters of stage `id` as a JSON object.
            pub(crate) fn effective_json(&self, id: StageId) -> serde_json::Value {
                match id {
                    $(StageId::$id => {
                        serde_json::to_value(self.$field.effective()).unwrap_or_default()
                    })*
                }
            }

            /// Stage `id`'s rules that involve two of its options.
            pub(crate) fn check_stage(&self, id: StageId) -> Result<(), String> {
                match id {
                    $(StageId::$id => self.$field.check()),*
                }
            }

            /// Stage `id`'s options that are set but have no effect with its others.
            pub(crate) fn ignored_of_stage(&self, id: StageId) -> Vec<&'static str> {
                match id {
                    $(StageId::$id => self.$field.ignored()),*
                }
            }

            /// Stage `id`'s own label, when it has one.
            pub(crate) fn stage_label(&self, id: StageId) -> Option<String> {
                match id {
                    $(StageId::$id => self.$field.label()),*
                }
            }

            /// Moves the keys of stage `id` out of `table` into its parameters.
            pub(crate) fn take_stage(
                &mut self,
                id: StageId,
                table: &mut toml::de::DeTable<'_>,
                table_span: &std::ops::Range<usize>,
            ) -> Result<(), crate::params::TableError> {
                match id {
                    $(StageId::$id => {
                        self.$field = crate::params::take_stage(table, table_span)?;
                    })*
                }
                Ok(())
            }

            /// Reads stage `id`'s parameters from a JSON object of its keys.
            pub(crate) fn set_stage_json(
                &mut self,
                id: StageId,
                value: serde_json::Value,
            ) -> Result<(), serde_json::Error> {
                match id {
                    $(StageId::$id => {
                        self.$field = serde_json::from_value(value)?;
                    })*
                }
                Ok(())
            }
        }

        /// The cache key of stage `id`'s output in `run` (computed from keys alone).
        pub fn key_of(run: &mut Run<'_>, id: StageId) -> Result<CacheKey> {
            match id {
                $(StageId::$id => run.key::<stage::$id>()),*
            }
        }

        /// Stage `id`'s output in `run`, untyped.
        pub(crate) fn output_of(
            run: &mut Run<'_>,
            id: StageId,
        ) -> Result<Arc<dyn std::any::Any + Send + Sync>> {
            match id {
                $(StageId::$id => Ok(run.output::<stage::$id>()?)),*
            }
        }

        /// Adds stage `id`'s options to `command`.
        #[cfg(feature = "clap")]
        pub(crate) fn augment_stage(id: StageId, command: clap::Command) -> clap::Command {
            match id {
                $(StageId::$id => <$params as clap::Args>::augment_args(command)),*
            }
        }

        /// Reads stage `id`'s options from `matches` into `params`.
        #[cfg(feature = "clap")]
        pub(crate) fn stage_from_matches(
            id: StageId,
            matches: &clap::ArgMatches,
            params: &mut PipelineParams,
        ) -> Result<(), clap::Error> {
            match id {
                $(StageId::$id => {
                    params.$field = <$params as clap::FromArgMatches>::from_arg_matches(matches)?;
                })*
            }
            Ok(())
        }
    };
}

stage_table! {
    // id:     name,        stem,     code,   parents,                 params field => artifact,         compute,   crates
    Load:      "load",      "mesh",   code 1, [],                      load: LoadParams => MeshArtifact,  load,
        [morphoseg_io::IMPLEMENTATION, morphoseg_mesh::IMPLEMENTATION];
    Repair:    "repair",    "repair", code 2, [Load],                  repair: RepairParams => RepairArtifact, repair,
        [morphoseg_mesh_repair::IMPLEMENTATION, morphoseg_mesh::IMPLEMENTATION];
    Curvature: "curvature", "curv",   code 3, [Load, Repair],          curvature: CurvatureParams => CurvatureArtifact, curvature,
        [morphoseg_curvature::IMPLEMENTATION, morphoseg_mesh::IMPLEMENTATION];
    Graph:     "graph",     "graph",  code 4, [Load, Repair, Curvature], graph: GraphParams => DualGraph, graph,
        [morphoseg_graph::IMPLEMENTATION, morphoseg_mesh::IMPLEMENTATION];
    Thickness: "thickness", "sdf",    code 5, [Load, Repair],          thickness: ThicknessParams => Thickness, thickness,
        [morphoseg_thickness::IMPLEMENTATION, morphoseg_mesh::IMPLEMENTATION];
    Hierarchy: "tree",      "hier",   code 6, [Graph, Thickness],      hierarchy: HierarchyParams => Hierarchy, hierarchy,
        [morphoseg_comptree::IMPLEMENTATION, morphoseg_mesh::IMPLEMENTATION];
    Cut:       "watershed", "seg",    code 7, [Hierarchy],             cut: CutParams => SegmentationArtifact, cut,
        [morphoseg_comptree::IMPLEMENTATION, morphoseg_mesh::IMPLEMENTATION];
    Parts:     "parts",     "parts",  code 10, [Load, Repair, Hierarchy; params of Cut], parts: PartParams => SegmentationArtifact, parts,
        [morphoseg_regions::IMPLEMENTATION, morphoseg_comptree::IMPLEMENTATION, morphoseg_mesh::IMPLEMENTATION];
    Merge:     "merge",     "merged", code 9, [Graph, Parts],          merge: MergeParams => SegmentationArtifact, merge,
        [morphoseg_regions::IMPLEMENTATION, morphoseg_mesh::IMPLEMENTATION];
    Describe:  "describe",  "desc",   code 8, [Load, Repair, Curvature, Merge], describe: DescribeParams => Descriptors, describe,
        [morphoseg_descriptors::IMPLEMENTATION, morphoseg_mesh::IMPLEMENTATION];
}

/// The row whose output is the segmentation every consumer reads (the per-face outputs, the
/// report, the descriptors): an alternative segmentation method is one more row, and this
/// alias names the one in use.
pub type Segmentation = stage::Merge;

/// A row that is off unless an option turns it on: never read or computed, its status
/// `unused`. Its output is then the artifact type's empty value and its key a constant (a row
/// that only feeds an optional term of a later stage), or, when it `passes_on` a parent, that
/// parent's output and key (a row that refines its parent's output, off by default). `switch`
/// is the key of the option that turns it on; a command whose input cannot provide the row (a
/// plain graph has no thickness) does not accept that option.
pub struct OptionalRow {
    /// The row.
    pub id: StageId,
    /// The option that turns it on.
    pub switch: &'static str,
    /// The parent whose output and key it passes on while off (`None`: empty, constant).
    pub passes_on: Option<StageId>,
    /// Whether it is on.
    pub on: fn(&PipelineParams) -> bool,
    /// Turns it off (for inputs that cannot provide it).
    pub off: fn(&mut PipelineParams),
}

/// The optional rows.
pub const OPTIONAL_ROWS: &[OptionalRow] = &[
    OptionalRow {
        id: StageId::Thickness,
        switch: HierarchyParams::CONTRAST_KEY,
        passes_on: None,
        on: |params| params.hierarchy.contrast_weight().is_some(),
        off: |params| params.hierarchy.merge_thickness = MergeThickness::OFF,
    },
    OptionalRow {
        id: StageId::Parts,
        switch: PartParams::SWITCH,
        passes_on: Some(StageId::Cut),
        on: |params| params.parts.is_on(),
        off: |params| params.parts = PartParams::off(),
    },
    OptionalRow {
        id: StageId::Merge,
        switch: MergeParams::SWITCH,
        passes_on: Some(StageId::Parts),
        on: |params| params.merge.is_on(),
        off: |params| params.merge = MergeParams::default(),
    },
];

/// Whether a work directory keeps stage `id`'s output for `source`. It keeps what is slow to
/// redo and what the usual re-runs read: the repair, the thickness, the hierarchy (a new
/// region count is cut from it alone), the segmentations and the descriptors. It does not keep
/// the curvature field and the dual graph, full-size intermediates that only a changed graph,
/// tree or merge parameter needs again (recomputed then, in about the time reading them back
/// took: 150 MB for the 1.31M-face bumpy sphere), nor the load of a binary PLY, which parses
/// about as fast as its artifact reads back.
#[must_use]
pub fn kept_in_work_dir(id: StageId, source: &Source<'_>) -> bool {
    match id {
        StageId::Curvature | StageId::Graph => false,
        StageId::Load => !source.bytes().is_ok_and(morphoseg_io::is_binary_ply),
        _ => true,
    }
}

impl StageId {
    /// Whether the stage is needed with `params` (see [`OptionalRow`]).
    #[must_use]
    pub fn is_on(self, params: &PipelineParams) -> bool {
        OPTIONAL_ROWS
            .iter()
            .find(|row| row.id == self)
            .is_none_or(|row| (row.on)(params))
    }

    /// The parent whose output this stage passes on while it is off, if it does.
    #[must_use]
    pub fn passes_on(self) -> Option<Self> {
        OPTIONAL_ROWS
            .iter()
            .find(|row| row.id == self)
            .and_then(|row| row.passes_on)
    }

    /// The stage with the given section code.
    #[must_use]
    pub fn from_code(code: u32) -> Option<Self> {
        Self::ALL.iter().copied().find(|id| id.code() == code)
    }

    /// Position in [`StageId::ALL`].
    #[must_use]
    pub fn index(self) -> usize {
        self as usize
    }

    /// Every stage whose output this one reads, directly or not, in pipeline order.
    #[must_use]
    pub fn ancestors(self) -> Vec<Self> {
        let mut found = vec![false; Self::ALL.len()];
        let mut stack = self.parents().to_vec();
        while let Some(id) = stack.pop() {
            if !found[id.index()] {
                found[id.index()] = true;
                stack.extend_from_slice(id.parents());
            }
        }
        Self::ALL
            .iter()
            .copied()
            .filter(|id| found[id.index()])
            .collect()
    }

    /// Every stage that reads this one's output, directly or not, in pipeline order.
    #[must_use]
    pub fn descendants(self) -> Vec<Self> {
        Self::ALL
            .iter()
            .copied()
            .filter(|id| id.ancestors().contains(&self))
            .collect()
    }

    /// This stage and its ancestors, in pipeline order: what a command that asks for its
    /// output runs.
    #[must_use]
    pub fn with_ancestors(self) -> Vec<Self> {
        let mut stages = self.ancestors();
        stages.push(self);
        stages
    }
}

/// Refuses parents' outputs that each validated but were made for different meshes (sections
/// of a forged or spliced artifact, or a cache slot of another input): `what` has `found`
/// entries where this mesh has `expected`. Checked before anything is sized by them.
fn of_one_mesh(source: &Source<'_>, what: &str, expected: usize, found: usize) -> Result<()> {
    if expected == found {
        return Ok(());
    }
    Err(Error::input(format!(
        "{}: the {what} has {found} entries for a mesh of {expected} (its sections are not of one mesh)",
        source.path.display()
    )))
}

/// The mesh the geometric stages compute on: the working mesh itself, or, when its
/// coordinates are so large or small (beyond 2^±400, about 10^±120) that squared lengths and
/// areas would overflow or underflow, the same mesh at its unit scale — an exact power of two,
/// so the labels are those of the mesh at any ordinary scale. (Lengths and areas the stages
/// report, and `--threshold` on an area, are then in the units of that scale.)
fn computed_on(mesh: &Mesh) -> std::borrow::Cow<'_, Mesh> {
    let scale = mesh.unit_scale();
    let ordinary = power_of_two(-400)..=power_of_two(400);
    if ordinary.contains(&scale) {
        std::borrow::Cow::Borrowed(mesh)
    } else {
        std::borrow::Cow::Owned(mesh.scaled(scale))
    }
}

/// Parses the source file (a mesh file in any supported format), its vertices renumbered when
/// they are scattered ([`MeshArtifact::renumbered_for_locality`]).
#[allow(clippy::trivially_copy_pass_by_ref)] // every compute function takes its parents by reference
fn load(source: &Source<'_>, (): &(), _: &LoadParams) -> Result<MeshArtifact> {
    let mut loaded = morphoseg_io::parse_mesh_file(source.path, source.bytes()?)?;
    for warning in std::mem::take(&mut loaded.warnings) {
        source.warn(&format!("{}: {warning}", source.path.display()));
    }
    Ok(MeshArtifact::from(loaded).renumbered_for_locality())
}

/// The repair stage's row.
fn repair(
    source: &Source<'_>,
    (load,): &(Arc<MeshArtifact>,),
    params: &RepairParams,
) -> Result<RepairArtifact> {
    Ok(repair_mesh(source.path, load, params)?.0)
}

/// Repairs a loaded mesh as asked, composing the repair's face map onto the load's; also
/// returns the repair's own report (counts and step timings, which the artifact leaves out so
/// that it stays the same from run to run). `path` names the file in errors.
pub fn repair_mesh(
    path: &Path,
    load: &MeshArtifact,
    params: &RepairParams,
) -> Result<(RepairArtifact, morphoseg_mesh_repair::RepairReport)> {
    let outcome = morphoseg_mesh_repair::repair(&load.mesh, params)
        .map_err(|e| Error::stage(path, "repair", e))?;
    let artifact = RepairArtifact {
        method: outcome.method.to_owned(),
        reason: outcome.reason,
        repaired: outcome.repaired.map(|(mesh, provenance)| MeshArtifact {
            mesh,
            provenance: load.provenance.then(&provenance),
            welded_vertices: load.welded_vertices,
            vertex_order: VertexOrder::default(),
        }),
    };
    Ok((artifact, outcome.report))
}

fn curvature(
    source: &Source<'_>,
    (load, repair): &(Arc<MeshArtifact>, Arc<RepairArtifact>),
    params: &CurvatureParams,
) -> Result<CurvatureArtifact> {
    if let Some(repaired) = &repair.repaired {
        let (expected, found) = (load.provenance.input_faces, repaired.provenance.input_faces);
        of_one_mesh(
            source,
            "repair's face map",
            expected as usize,
            found as usize,
        )?;
    }
    let mesh = repair.working(load);
    let field = morphoseg_curvature::compute_curvature(&computed_on(&mesh.mesh), params)
        .map_err(|e| Error::stage(source.path, "curvature", e))?;
    Ok(CurvatureArtifact {
        field,
        method: params.label().unwrap_or_default(),
    })
}

fn graph(
    source: &Source<'_>,
    (load, repair, curvature): &(
        Arc<MeshArtifact>,
        Arc<RepairArtifact>,
        Arc<CurvatureArtifact>,
    ),
    params: &GraphParams,
) -> Result<DualGraph> {
    let mesh = repair.working(load);
    let vertices = mesh.mesh.positions.len();
    of_one_mesh(source, "curvature field", vertices, curvature.field.len())?;
    morphoseg_graph::dual_graph(&computed_on(&mesh.mesh), &curvature.field, params)
        .map_err(|e| Error::stage(source.path, "dual graph", e))
}

/// The shape diameter at a sample of faces, when a term reads it.
fn thickness(
    source: &Source<'_>,
    (load, repair): &(Arc<MeshArtifact>, Arc<RepairArtifact>),
    params: &ThicknessParams,
) -> Result<Thickness> {
    let mesh = repair.working(load);
    morphoseg_thickness::shape_diameter(&computed_on(&mesh.mesh), params)
        .map_err(|e| Error::stage(source.path, "thickness", e))
}

fn hierarchy(
    source: &Source<'_>,
    (graph, thickness): &(Arc<DualGraph>, Arc<Thickness>),
    params: &HierarchyParams,
) -> Result<Hierarchy> {
    let weight = params.contrast_weight();
    if weight.is_some() {
        let faces = graph.graph.vertex_count as usize;
        of_one_mesh(source, "thickness", faces, thickness.face_count as usize)?;
    }
    let log_thickness = match weight {
        Some(_) => thickness.log_diameter_per_face(),
        None => Vec::new(),
    };
    let ranking = Ranking {
        attribute: params.attribute,
        contrast: weight.map(|w| (log_thickness.as_slice(), w)),
    };
    morphoseg_comptree::hierarchy(&graph.graph, Some(&graph.face_areas), &ranking)
        .map_err(|e| Error::stage(source.path, "component tree", e))
}

/// Keeps the requested minima and cuts the watershed of F′ straight from the hierarchy (the
/// edges off the spanning forest are +∞ in F′ and never join two regions).
#[allow(clippy::unnecessary_wraps)] // every compute function returns a `Result`
fn cut(
    source: &Source<'_>,
    (hierarchy,): &(Arc<Hierarchy>,),
    params: &CutParams,
) -> Result<SegmentationArtifact> {
    let (segmentation, kept) = morphoseg_comptree::cut(hierarchy, params.selection());
    warn_of_region_count(source, hierarchy, params, kept);
    Ok(SegmentationArtifact {
        segmentation,
        minima_before_filtering: hierarchy.minima.len() as u32,
    })
}

/// How many regions the watershed row's cut has with `params`, warning as that row does.
fn region_count(source: &Source<'_>, hierarchy: &Hierarchy, params: &CutParams) -> u32 {
    let kept = morphoseg_comptree::kept(hierarchy, params.selection()) as u32;
    warn_of_region_count(source, hierarchy, params, kept);
    kept
}

/// Warns when an exact region count cannot be met (see [`region_count_warning`]).
fn warn_of_region_count(source: &Source<'_>, hierarchy: &Hierarchy, params: &CutParams, kept: u32) {
    let minima = hierarchy.minima.len() as u32;
    if let Some(Regions::Exact(n)) = params.regions
        && let Some(warning) = region_count_warning(n, minima, kept, hierarchy.components)
    {
        source.warn(&format!("{}: {warning}", source.path.display()));
    }
}

/// What the parts row reads: the mesh (its faces' adjacency and the cues), the hierarchy (cut
/// to the over-segmentation, and counted at the watershed row's parameters, which is all it
/// needs of that row unless the input gives that row's cut). Neither the dual graph nor the
/// watershed row's cut: a new region count then reads only what the work directory keeps, and
/// computes one cut.
type PartsParents = (
    Arc<MeshArtifact>,
    Arc<RepairArtifact>,
    Arc<Hierarchy>,
    ParamsOrGiven<stage::Cut>,
);

/// The watershed cut again to more regions than asked, merged back to the asked count by how
/// much the union of two regions stops being one part.
fn parts(
    source: &Source<'_>,
    (load, repair, hierarchy, cut): &PartsParents,
    params: &PartParams,
) -> Result<SegmentationArtifact> {
    let mesh = repair.working(load);
    let faces = mesh.mesh.faces.len();
    of_one_mesh(
        source,
        "hierarchy",
        faces,
        hierarchy.tree.leaf_count as usize,
    )?;
    let asked = match cut {
        // The count the watershed row's cut would have (the kept minima: a property test
        // checks), and its warning, since that row is not run.
        ParamsOrGiven::Params(cut_params) => region_count(source, hierarchy, cut_params),
        ParamsOrGiven::Given(cut) => {
            of_one_mesh(source, "segmentation", faces, cut.segmentation.labels.len())?;
            cut.segmentation.region_count
        }
    };
    let over = params.over_segmentation(asked);
    let computed = computed_on(&mesh.mesh);
    let with_sight = params.part_sight.get() > 0.0;
    // The over-segmentation is cut on one thread while the areas and the surface the lines of
    // sight are tested on (neither depends on the regions) are made beside it.
    let ((over, _), (areas, surface)) = rayon::join(
        || morphoseg_comptree::cut(hierarchy, Selection::Regions(over)),
        || {
            let areas = FaceAreas::new(&computed);
            let surface = with_sight.then(|| SightSurface::new(&computed, areas.total));
            (areas, surface)
        },
    );
    let failed = |e| Error::stage(source.path, "parts", e);
    let adjacency =
        FaceAdjacency::between_regions(&computed, &over.labels, areas).map_err(failed)?;
    let cues = EdgeCues::new(&computed, &adjacency);
    let mut sight = surface.and_then(|surface| {
        Sight::new(
            &surface,
            &over.labels,
            over.region_count as usize,
            params.part_samples.get() as usize,
        )
    });
    let segmentation =
        morphoseg_regions::merge_parts(&adjacency, &cues, sight.as_mut(), &over, asked, params)
            .map_err(failed)?;
    Ok(SegmentationArtifact {
        segmentation,
        minima_before_filtering: hierarchy.minima.len() as u32,
    })
}

/// Regions too small to be parts folded into their neighbours.
fn merge(
    source: &Source<'_>,
    (graph, cut): &(Arc<DualGraph>, Arc<SegmentationArtifact>),
    params: &MergeParams,
) -> Result<SegmentationArtifact> {
    let faces = graph.graph.vertex_count as usize;
    of_one_mesh(source, "segmentation", faces, cut.segmentation.labels.len())?;
    let segmentation = morphoseg_regions::merge_small_regions(graph, &cut.segmentation, params)
        .map_err(|e| Error::stage(source.path, "merge", e))?;
    Ok(SegmentationArtifact {
        segmentation,
        minima_before_filtering: cut.minima_before_filtering,
    })
}

/// Shape descriptors of the object and of each region, on the working mesh.
fn describe(
    source: &Source<'_>,
    (load, repair, curvature, cut): &(
        Arc<MeshArtifact>,
        Arc<RepairArtifact>,
        Arc<CurvatureArtifact>,
        Arc<SegmentationArtifact>,
    ),
    params: &DescribeParams,
) -> Result<Descriptors> {
    let mesh = repair.working(load);
    let vertices = mesh.mesh.positions.len();
    of_one_mesh(source, "curvature field", vertices, curvature.field.len())?;
    let faces = mesh.mesh.faces.len();
    of_one_mesh(source, "segmentation", faces, cut.segmentation.labels.len())?;
    describe_segmentation(
        source.path,
        &mesh.mesh,
        &curvature.field,
        &cut.segmentation,
        params,
    )
}

/// Shape descriptors of `mesh` (the file at `path`, for messages) segmented by
/// `segmentation` (one label per face), with its curvature field: the descriptor stage's
/// computation, for a segmentation from elsewhere too.
pub fn describe_segmentation(
    path: &Path,
    mesh: &Mesh,
    curvature: &morphoseg_mesh::curvature::CurvatureField,
    segmentation: &morphoseg_mesh::tree::Segmentation,
    params: &DescribeParams,
) -> Result<Descriptors> {
    morphoseg_descriptors::describe(
        &computed_on(mesh),
        curvature,
        &segmentation.labels,
        segmentation.region_count,
        params,
    )
    .map_err(|e| Error::stage(path, "descriptors", e))
}
