//! The per-mesh pipeline, declared once as a table of stages.
//!
//! A row names the stage (its id, name and cache file stem), the version of its key text, its
//! parent stages, its parameter struct (a field of [`SegmentParams`]), its artifact type and the
//! function that computes it from its parents' outputs. [`super::Run`] runs any row the same
//! way: key = combine(every parent's key, this stage's parameter digest); reuse the artifact
//! when its section carries that key and decodes and validates, else compute, store and record
//! why. Adding a stage is one crate, one row, one parameter struct and its compute function here.

use std::path::Path;
use std::rc::Rc;

use anyhow::{Context, Result};
use morphoseg_artifact::{
    Artifact, ArtifactKind, CurvatureArtifact, MeshArtifact, RepairArtifact, SegmentationArtifact,
};
use morphoseg_mesh::descriptors::Descriptors;
use morphoseg_mesh::graph::DualGraph;
use morphoseg_mesh::thickness::Thickness;
use morphoseg_mesh::tree::Hierarchy;
use morphoseg_watershed::{Algorithm, watershed_cut};

use super::{Parents, Source, Stage};
use crate::params::{
    CurvatureParams, CutParams, DescribeParams, GraphParams, HierarchyParams, LoadParams, Regions,
    RepairMode, RepairParams, SegmentParams, StageParams, ThicknessParams, field_names,
};

macro_rules! stage_table {
    ($(
        $id:ident: $name:literal, $stem:literal, $version:literal,
        [$($parent:ident),*], $field:ident: $params:ty, $output:ty, $compute:path;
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
            /// Every stage, in pipeline order.
            pub const ALL: &'static [StageId] = &[$(StageId::$id),*];

            /// The stage's name in reports (`timings_ms`, `cached_stages`).
            pub fn name(self) -> &'static str {
                match self { $(StageId::$id => $name),* }
            }

            /// The stem of its cache file in a work directory (`<mesh>.<stem>.art`).
            pub fn file_stem(self) -> &'static str {
                match self { $(StageId::$id => $stem),* }
            }

            /// The version of its key text: bump it when the stage's output changes for the
            /// same parameters, so stale cache entries are recomputed.
            pub fn version(self) -> u32 {
                match self { $(StageId::$id => $version),* }
            }

            /// The stages whose outputs it reads.
            #[cfg(test)]
            pub fn parents(self) -> &'static [StageId] {
                match self { $(StageId::$id => &[$(StageId::$parent),*]),* }
            }

            /// The kind of its artifact section.
            pub fn kind(self) -> ArtifactKind {
                match self { $(StageId::$id => <$output as Artifact>::KIND),* }
            }

            /// The keys of its parameters (`--key` on the command line, `key =` in a file).
            pub fn param_keys(self) -> &'static [&'static str] {
                match self { $(StageId::$id => field_names::<$params>()),* }
            }

            /// Position in [`StageId::ALL`].
            pub fn index(self) -> usize {
                self as usize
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
                type Parents = ($(stage::$parent,)*);

                fn params(all: &SegmentParams) -> &$params {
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
    };
}

stage_table! {
    // id        name         stem    key  parents                   params                      artifact              compute
    Load:      "load",      "mesh",   1, [],                        load: LoadParams,           MeshArtifact,         load;
    Repair:    "repair",    "repair", 1, [Load],                    repair: RepairParams,       RepairArtifact,       repair;
    Curvature: "curvature", "curv",   1, [Load, Repair],            curvature: CurvatureParams, CurvatureArtifact,    curvature;
    Graph:     "graph",     "graph",  1, [Load, Repair, Curvature], graph: GraphParams,         DualGraph,            graph;
    Thickness: "thickness", "sdf",    1, [Load, Repair],            thickness: ThicknessParams, Thickness,    thickness;
    Hierarchy: "tree",      "hier",   2, [Graph, Thickness],        hierarchy: HierarchyParams, Hierarchy,    hierarchy;
    Cut:       "watershed", "seg",    1, [Hierarchy],               cut: CutParams,             SegmentationArtifact, cut;
    Describe:  "describe",  "desc",   1, [Load, Repair, Curvature, Cut], describe: DescribeParams, Descriptors, describe;
}

/// Whether stage `id` is needed with `params`: a stage that only feeds an optional term is
/// off (its output is the empty artifact, its key a constant) while that term is off.
pub fn needed(id: StageId, params: &SegmentParams) -> bool {
    match id {
        StageId::Thickness => params.needs_thickness(),
        _ => true,
    }
}

fn in_file(path: &Path, what: &str) -> String {
    format!("{}: {what}", path.display())
}

/// Parses the source file (a mesh file in any supported format).
#[allow(clippy::trivially_copy_pass_by_ref)] // every compute function takes its parents by reference
fn load(source: &Source<'_>, (): &(), _: &LoadParams) -> Result<MeshArtifact> {
    let mut loaded = morphoseg_io::parse_mesh_file(source.path, source.bytes()?)?;
    for warning in std::mem::take(&mut loaded.warnings) {
        source.warn(&format!("{}: {warning}", source.path.display()));
    }
    Ok(MeshArtifact::from(loaded))
}

/// The repair stage's row.
fn repair(
    source: &Source<'_>,
    (load,): &(Rc<MeshArtifact>,),
    params: &RepairParams,
) -> Result<RepairArtifact> {
    Ok(repair_mesh(source.path, load, params)?.0)
}

/// Repairs a loaded mesh as asked, composing the repair's face map onto the load's; also
/// returns the repair's own report (counts and timings, which the artifact leaves out so that
/// it stays the same from run to run). `path` names the file in errors.
pub fn repair_mesh(
    path: &Path,
    load: &MeshArtifact,
    params: &RepairParams,
) -> Result<(RepairArtifact, Option<morphoseg_mesh_repair::RepairReport>)> {
    let mesh = &load.mesh;
    let diagonal = mesh.bounding_box().map_or(0.0, |(lo, hi)| {
        morphoseg_mesh::mesh::norm(morphoseg_mesh::mesh::sub(hi, lo))
    });
    let (local, voxel) = params.stage(diagonal);
    let context = || in_file(path, "repair");
    let (repaired, reason) = match params.repair {
        RepairMode::None => {
            let artifact = RepairArtifact {
                repaired: None,
                method: "none".into(),
                reason: "not asked for (--repair none)".into(),
            };
            return Ok((artifact, None));
        }
        RepairMode::Local => (
            morphoseg_mesh_repair::local(mesh, &local).with_context(context)?,
            "local: asked for".to_owned(),
        ),
        RepairMode::Voxel => (
            morphoseg_mesh_repair::voxel(mesh, &voxel).with_context(context)?,
            "voxel: asked for".to_owned(),
        ),
        RepairMode::Auto => {
            morphoseg_mesh_repair::auto(mesh, &local, &voxel).with_context(context)?
        }
    };
    let unchanged = repaired.provenance.is_identity() && repaired.mesh == *mesh;
    let artifact = RepairArtifact {
        method: if unchanged {
            "none"
        } else {
            repaired.report.method
        }
        .to_owned(),
        reason,
        repaired: (!unchanged).then(|| MeshArtifact {
            mesh: repaired.mesh,
            provenance: load.provenance.then(&repaired.provenance),
            welded_vertices: load.welded_vertices,
        }),
    };
    Ok((artifact, Some(repaired.report)))
}

fn curvature(
    source: &Source<'_>,
    (load, repair): &(Rc<MeshArtifact>, Rc<RepairArtifact>),
    params: &CurvatureParams,
) -> Result<CurvatureArtifact> {
    let mesh = repair.working(load);
    let field = morphoseg_curvature::compute_curvature(&mesh.mesh, &params.stage())
        .with_context(|| in_file(source.path, "curvature"))?;
    Ok(CurvatureArtifact {
        field,
        method: params.describe(),
    })
}

fn graph(
    source: &Source<'_>,
    (load, repair, curvature): &(Rc<MeshArtifact>, Rc<RepairArtifact>, Rc<CurvatureArtifact>),
    params: &GraphParams,
) -> Result<DualGraph> {
    let mesh = repair.working(load);
    morphoseg_graph::dual_graph(&mesh.mesh, &curvature.field, &params.stage())
        .with_context(|| in_file(source.path, "dual graph"))
}

/// The shape diameter at a sample of faces, when a term reads it.
fn thickness(
    source: &Source<'_>,
    (load, repair): &(Rc<MeshArtifact>, Rc<RepairArtifact>),
    params: &ThicknessParams,
) -> Result<Thickness> {
    let mesh = repair.working(load);
    morphoseg_thickness::shape_diameter(&mesh.mesh, &params.stage())
        .with_context(|| in_file(source.path, "thickness"))
}

fn hierarchy(
    source: &Source<'_>,
    (graph, thickness): &(Rc<DualGraph>, Rc<Thickness>),
    params: &HierarchyParams,
) -> Result<Hierarchy> {
    let weight = params.merge_thickness.get();
    let log_thickness = if weight == 0.0 {
        Vec::new()
    } else {
        thickness.log_diameter_per_face()
    };
    let ranking = morphoseg_comptree::Ranking {
        attribute: params.attribute.attribute(),
        contrast: (weight != 0.0).then_some((log_thickness.as_slice(), weight)),
    };
    morphoseg_comptree::hierarchy(&graph.graph, Some(&graph.face_areas), &ranking)
        .with_context(|| in_file(source.path, "component tree"))
}

/// Keeps the requested minima and cuts the watershed of F′ on the spanning forest (the edges
/// off it are +∞ in F′ and never join two regions).
fn cut(
    source: &Source<'_>,
    (hierarchy,): &(Rc<Hierarchy>,),
    params: &CutParams,
) -> Result<SegmentationArtifact> {
    let selected = morphoseg_comptree::select(hierarchy, params.selection());
    let minima = hierarchy.minima.len() as u32;
    if let Some(Regions::Exact(n)) = params.regions
        && let Some(warning) = region_count_warning(n, minima, selected.kept, hierarchy.components)
    {
        source.warn(&format!("{}: {warning}", source.path.display()));
    }
    let forest = hierarchy
        .forest_graph(selected.forest_weights)
        .with_context(|| in_file(source.path, "spanning forest"))?;
    let cut = watershed_cut(&forest, &forest.weights, Algorithm::SpanningForest)
        .with_context(|| in_file(source.path, "watershed"))?;
    Ok(SegmentationArtifact {
        segmentation: cut.segmentation,
        minima_before_filtering: minima,
    })
}

/// Why `--regions n` did not give n regions: fewer minima than asked, or more connected
/// components than asked (each keeps a region). `None` when it did.
pub fn region_count_warning(n: u32, minima: u32, kept: u32, components: u32) -> Option<String> {
    if n > minima {
        Some(format!(
            "--regions {n}: the map has only {minima} minima, so {minima} regions"
        ))
    } else if n < kept {
        Some(format!(
            "--regions {n}: the graph has {components} connected components, each keeps a region"
        ))
    } else {
        None
    }
}

/// Shape descriptors of the object and of each region, on the working mesh.
fn describe(
    source: &Source<'_>,
    (load, repair, curvature, cut): &(
        Rc<MeshArtifact>,
        Rc<RepairArtifact>,
        Rc<CurvatureArtifact>,
        Rc<SegmentationArtifact>,
    ),
    _: &DescribeParams,
) -> Result<Descriptors> {
    let mesh = repair.working(load);
    morphoseg_descriptors::describe(
        &mesh.mesh,
        &curvature.field,
        &cut.segmentation.labels,
        cut.segmentation.region_count,
        &morphoseg_descriptors::Params::default(),
    )
    .with_context(|| in_file(source.path, "descriptors"))
}
