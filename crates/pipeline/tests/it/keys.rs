//! Cache keys: computed from keys alone, changed by a stage's parameters and code for that
//! stage and its descendants only; the thickness stage off without its term.

use std::path::{Path, PathBuf};

use morphoseg_artifact::CacheKey;
use morphoseg_comptree::{Attribute, CutParams, HierarchyParams, MergeThickness};
use morphoseg_curvature::{CurvatureParams, Method};
use morphoseg_graph::GraphParams;
use morphoseg_graph::maps::CurvatureMap;
use morphoseg_mesh_repair::{RepairMode, RepairParams};
use morphoseg_pipeline::table::{kept_in_work_dir, key_of};
use morphoseg_pipeline::{PipelineParams, Reason, Run, StageId, Status, stage};
use morphoseg_regions::PartParams;
use morphoseg_thickness::ThicknessParams;

/// Every stage's key, in table order, computed without running anything.
fn all_keys(path: &Path, params: &PipelineParams) -> Vec<CacheKey> {
    let warn = |_: &str| {};
    let mut run = Run::open(path, params, None, &warn).unwrap();
    let keys: Vec<CacheKey> = StageId::ALL
        .iter()
        .map(|&id| key_of(&mut run, id).unwrap())
        .collect();
    assert!(run.records.iter().all(|r| r.status == Status::Unused));
    keys
}

/// The defaults with the thickness contrast on (it is off by default), so that every row
/// has a key of its own.
fn with_contrast() -> PipelineParams {
    PipelineParams {
        hierarchy: HierarchyParams {
            merge_thickness: 2.0.try_into().unwrap(),
            ..HierarchyParams::default()
        },
        ..PipelineParams::default()
    }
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

#[test]
fn the_table_lists_parents_before_their_stages_and_walks_both_ways() {
    for &id in StageId::ALL {
        assert!(
            id.parents().iter().all(|p| p.index() < id.index()),
            "{id:?}"
        );
        assert_eq!(StageId::ALL[id.index()], id);
        assert_eq!(StageId::from_code(id.code()), Some(id));
        for ancestor in id.ancestors() {
            assert!(ancestor.descendants().contains(&id), "{ancestor:?} {id:?}");
        }
    }
    assert_eq!(
        StageId::Hierarchy.ancestors(),
        [
            StageId::Load,
            StageId::Repair,
            StageId::Curvature,
            StageId::Graph,
            StageId::Thickness
        ]
    );
    let readers = StageId::Thickness.descendants();
    assert!(
        [StageId::Hierarchy, StageId::Cut, StageId::Describe]
            .iter()
            .all(|id| readers.contains(id))
    );
    assert!(!readers.contains(&StageId::Graph));
}

#[test]
fn a_parameter_changes_the_keys_of_its_stage_and_descendants_only() {
    let dir = tempfile::tempdir().unwrap();
    let mesh = tetrahedron_file(dir.path());
    let base = with_contrast();
    let base_keys = all_keys(&mesh, &base);
    let variations = [
        (
            StageId::Repair,
            PipelineParams {
                repair: RepairParams::mode(RepairMode::Voxel),
                ..base.clone()
            },
        ),
        (
            StageId::Curvature,
            PipelineParams {
                curvature: CurvatureParams {
                    method: Method::Quadric,
                    ..CurvatureParams::default()
                },
                ..base.clone()
            },
        ),
        (
            StageId::Graph,
            PipelineParams {
                graph: GraphParams {
                    map: CurvatureMap::InverseMean,
                    ..GraphParams::default()
                },
                ..base.clone()
            },
        ),
        (
            StageId::Thickness,
            PipelineParams {
                thickness: ThicknessParams {
                    sdf_rays: 8.try_into().unwrap(),
                    ..ThicknessParams::default()
                },
                ..base.clone()
            },
        ),
        (
            StageId::Hierarchy,
            PipelineParams {
                hierarchy: HierarchyParams {
                    attribute: Attribute::Area,
                    ..base.hierarchy.clone()
                },
                ..base.clone()
            },
        ),
        (
            StageId::Cut,
            PipelineParams {
                cut: CutParams::exact(3),
                ..base.clone()
            },
        ),
        (
            StageId::Parts,
            PipelineParams {
                parts: PartParams {
                    part_merge: 3.0.try_into().unwrap(),
                    ..PartParams::default()
                },
                ..base.clone()
            },
        ),
    ];
    for (changed, params) in &variations {
        let keys = all_keys(&mesh, params);
        let affected = changed.descendants();
        for &id in StageId::ALL {
            assert_eq!(
                keys[id.index()] != base_keys[id.index()],
                id == *changed || affected.contains(&id),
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
    let base = with_contrast();
    let base_keys = all_keys(&mesh, &base);
    // Its parameters change no key, and it is never computed.
    let off = PipelineParams {
        hierarchy: HierarchyParams {
            merge_thickness: MergeThickness::OFF,
            ..HierarchyParams::default()
        },
        ..base.clone()
    };
    let off_rays = PipelineParams {
        thickness: ThicknessParams {
            sdf_rays: 8.try_into().unwrap(),
            ..ThicknessParams::default()
        },
        ..off.clone()
    };
    assert_eq!(all_keys(&mesh, &off), all_keys(&mesh, &off_rays));
    assert_ne!(
        all_keys(&mesh, &off)[StageId::Thickness.index()],
        base_keys[StageId::Thickness.index()]
    );
    let warn = |_: &str| {};
    let mut run = Run::open(&mesh, &off, None, &warn).unwrap();
    assert!(run.output::<stage::Thickness>().unwrap().faces.is_empty());
    run.output::<stage::Cut>().unwrap();
    assert_eq!(
        run.records[StageId::Thickness.index()].status,
        Status::Unused
    );
}

/// Issue 18: keys name the code of a stage; a new build of one stage's crate recomputes that
/// stage and its descendants, and the work directory serves the rest.
#[test]
fn changed_code_recomputes_the_stage_and_its_descendants_only() {
    let dir = tempfile::tempdir().unwrap();
    let mesh = morphoseg_test_support::repo_testdata("meshes/figure.obj");
    let work = dir.path().join("work");
    let params = PipelineParams::default();
    let warn = |_: &str| {};
    let statuses = |pretend: Option<(StageId, &str)>| {
        let mut run = Run::open(&mesh, &params, Some(&work), &warn).unwrap();
        if let Some((id, implementation)) = pretend {
            run.pretend_implementation(id, implementation);
        }
        run.output::<stage::Describe>().unwrap();
        run.records.map(|r| r.status)
    };
    let source = Run::open(&mesh, &params, None, &warn).unwrap();
    let kept = |id: StageId| kept_in_work_dir(id, source.source());
    // The curvature and the graph are not kept; a text mesh's load is.
    assert!(kept(StageId::Load) && !kept(StageId::Graph) && kept(StageId::Hierarchy));
    // The watershed row: the parts row reads its parameters (the region count) alone, so
    // with the parts row on, nothing computes or reads it.
    assert_eq!(StageId::Parts.reads_params_of(), [StageId::Cut]);
    let not_read =
        |id: StageId| !id.is_on(&params) || (id == StageId::Cut && StageId::Parts.is_on(&params));
    let first = statuses(None);
    for &id in StageId::ALL {
        let expected = if not_read(id) {
            Status::Unused
        } else if kept(id) {
            Status::Computed(Reason::NotCached)
        } else {
            Status::Computed(Reason::NotKept)
        };
        assert_eq!(first[id.index()], expected, "{id:?}");
    }
    // Unchanged: the asked-for stage comes from the cache, and nothing is computed.
    let again = statuses(None);
    assert_eq!(again[StageId::Describe.index()], Status::Cached);
    assert!(again.iter().all(|s| !matches!(s, Status::Computed(_))));
    let changed = statuses(Some((
        StageId::Graph,
        "morphoseg-graph 9.9.9+0123456789abcdef",
    )));
    for &id in StageId::ALL {
        let recomputed = id == StageId::Graph || StageId::Graph.descendants().contains(&id);
        let expected = if not_read(id) {
            Status::Unused
        } else if !kept(id) {
            Status::Computed(Reason::NotKept)
        } else if recomputed {
            Status::Computed(Reason::Changed)
        } else {
            Status::Cached
        };
        assert_eq!(changed[id.index()], expected, "{id:?}");
    }
    // Every row's key names its crates' build-time digests.
    for &id in StageId::ALL {
        let implementation = id.implementation();
        assert!(
            implementation.contains("morphoseg-mesh 0."),
            "{implementation}"
        );
        assert!(
            implementation.contains("morphoseg-pipeline"),
            "{implementation}"
        );
    }
    assert!(
        StageId::Curvature
            .implementation()
            .contains("morphoseg-curvature")
    );
}
