//! The pipeline as a library: a mesh in memory segments as its file does, stage artifacts
//! name their stages, and the report says what ran.

use std::collections::BTreeSet;
use std::path::Path;

use morphoseg_artifact::{ArtifactFile, ArtifactKind, MeshArtifact};
use morphoseg_pipeline::{PipelineParams, Report, Run, Segmented, StageId, Status, stage};

fn figure() -> std::path::PathBuf {
    morphoseg_test_support::repo_testdata("meshes/figure.obj")
}

#[test]
fn a_mesh_in_memory_segments_as_its_file_does() {
    let params = PipelineParams {
        cut: morphoseg_comptree::CutParams::exact(4),
        ..PipelineParams::default()
    };
    let warn = |_: &str| {};
    let path = figure();
    let mut from_file = Run::open(&path, &params, None, &warn).unwrap();
    let file_labels = Segmented::of(&mut from_file).unwrap().per_input_face();
    let loaded = morphoseg_io::read_mesh(&path).unwrap();
    let mut in_memory = Run::of_mesh(
        Path::new("figure"),
        MeshArtifact::from(loaded),
        &params,
        None,
        &warn,
    )
    .unwrap();
    let result = Segmented::of(&mut in_memory).unwrap();
    assert_eq!(result.per_input_face(), file_labels);
    assert_eq!(result.regions(), 4, "the figure's four parts");
    assert_eq!(
        in_memory.records[StageId::Load.index()].status,
        Status::Given
    );
    // Its cache slot is the mesh's: a second run reuses every stage.
    let dir = tempfile::tempdir().unwrap();
    for expected_cached in [false, true] {
        let loaded = morphoseg_io::read_mesh(&path).unwrap();
        let mut run = Run::of_mesh(
            Path::new("figure"),
            MeshArtifact::from(loaded),
            &params,
            Some(dir.path()),
            &warn,
        )
        .unwrap();
        Segmented::of(&mut run).unwrap();
        assert_eq!(
            run.records[StageId::Parts.index()].status == Status::Cached,
            expected_cached
        );
    }
}

#[test]
fn stage_artifacts_hold_the_mesh_and_name_each_section_by_its_stage() {
    let params = PipelineParams::default();
    let warn = |_: &str| {};
    let path = figure();
    let mut run = Run::open(&path, &params, None, &warn).unwrap();
    let bytes = run.stage_artifact::<stage::Graph>().unwrap();
    let dir = tempfile::tempdir().unwrap();
    let artifact = dir.path().join("graph.art");
    std::fs::write(&artifact, &bytes).unwrap();
    let header = ArtifactFile::open(&artifact).unwrap().header;
    let sections: Vec<(ArtifactKind, Option<StageId>)> = header
        .sections
        .iter()
        .map(|s| (s.kind, StageId::from_code(s.stage)))
        .collect();
    assert_eq!(
        sections,
        [
            (ArtifactKind::Mesh, Some(StageId::Load)),
            (ArtifactKind::Repair, Some(StageId::Repair)),
            (ArtifactKind::Graph, Some(StageId::Graph)),
        ]
    );
    // The artifact stands in for its stages: only the later ones run.
    let mut again = Run::open(&artifact, &params, None, &warn).unwrap();
    assert_eq!(
        again.given(),
        [StageId::Load, StageId::Repair, StageId::Graph]
    );
    Segmented::of(&mut again).unwrap();
    assert_eq!(
        again.records[StageId::Curvature.index()].status,
        Status::Unused
    );
    assert_eq!(again.records[StageId::Graph.index()].status, Status::Given);
}

#[test]
fn the_report_says_what_ran_with_which_parameters() {
    let params = PipelineParams::default();
    let warn = |_: &str| {};
    let path = figure();
    let mut run = Run::open(&path, &params, None, &warn).unwrap();
    run.output::<stage::Curvature>().unwrap();
    let report = Report::of_run("curvature", &run, &StageId::Curvature.with_ancestors());
    let json: serde_json::Value = serde_json::from_str(&report.to_json()).unwrap();
    assert_eq!(json["command"], "curvature");
    assert_eq!(json["parameters"]["method"], "rusinkiewicz");
    assert!(
        json["parameters"].get("map").is_none(),
        "not a stage it ran"
    );
    assert_eq!(json["stages"]["curvature"]["status"], "computed");
    assert_eq!(json["stages"]["curvature"]["reason"], "no_cache");
    assert_eq!(json["stages"]["graph"]["status"], "unused");
    assert!(json["timings_ms"]["curvature"].as_f64().unwrap() >= 0.0);
    assert_eq!(json["warnings"], serde_json::json!([]));
}

#[test]
fn a_cache_file_of_another_container_version_is_out_of_date_not_damaged() {
    let params = PipelineParams::default();
    let warn = |_: &str| {};
    let path = figure();
    let work = tempfile::tempdir().unwrap();
    let mut run = Run::open(&path, &params, Some(work.path()), &warn).unwrap();
    Segmented::of(&mut run).unwrap();
    let cut = std::fs::read_dir(work.path())
        .unwrap()
        .map(|e| e.unwrap().path())
        .find(|p| p.to_string_lossy().ends_with(".parts.art"))
        .unwrap();
    let mut bytes = std::fs::read(&cut).unwrap();
    bytes[8..12].copy_from_slice(&2u32.to_le_bytes());
    std::fs::write(&cut, bytes).unwrap();
    let mut again = Run::open(&path, &params, Some(work.path()), &warn).unwrap();
    Segmented::of(&mut again).unwrap();
    assert_eq!(
        again.records[StageId::Parts.index()].status,
        Status::Computed(morphoseg_pipeline::Reason::Changed)
    );
    assert!(again.notes.is_empty(), "{:?}", again.notes);
}

/// Issue 20 (cases 4 and 5): sections that each validate but were made for different meshes,
/// or a thickness that claims 2³²−1 faces, are refused with a message, before anything is
/// sized by them.
#[test]
fn sections_of_two_meshes_are_refused_not_trusted() {
    let dir = tempfile::tempdir().unwrap();
    // With the thickness contrast (off by default), so the tree reads a thickness.
    let mut params = PipelineParams::default();
    params.hierarchy.merge_thickness = 2.0.try_into().unwrap();
    let warn = |_: &str| {};
    let figure = figure();
    let torus = morphoseg_test_support::repo_testdata("meshes/wavy_torus.obj");
    let mut of_figure = Run::open(&figure, &params, None, &warn).unwrap();
    let mut of_torus = Run::open(&torus, &params, None, &warn).unwrap();
    let splice = |bundle: morphoseg_artifact::Bundle, name: &str| {
        let path = dir.path().join(name);
        std::fs::write(&path, bundle.encode()).unwrap();
        path
    };
    // The figure's mesh with the torus's curvature field: the graph is refused.
    let mut bundle = morphoseg_artifact::Bundle::new();
    of_figure.add_to::<stage::Load>(&mut bundle).unwrap();
    of_figure.add_to::<stage::Repair>(&mut bundle).unwrap();
    of_torus.add_to::<stage::Curvature>(&mut bundle).unwrap();
    let path = splice(bundle, "curvature.art");
    let mut run = Run::open(&path, &params, None, &warn).unwrap();
    let error = run.output::<stage::Graph>().err().unwrap();
    assert!(
        error.message.contains("not of one mesh"),
        "{}",
        error.message
    );
    // The figure's graph with a thickness of 2³²−1 faces: the tree is refused.
    let mut bundle = morphoseg_artifact::Bundle::new();
    of_figure.add_to::<stage::Load>(&mut bundle).unwrap();
    of_figure.add_to::<stage::Repair>(&mut bundle).unwrap();
    of_figure.add_to::<stage::Graph>(&mut bundle).unwrap();
    let forged = morphoseg_mesh::thickness::Thickness {
        faces: Vec::new(),
        diameter: Vec::new(),
        face_count: u32::MAX,
    };
    let key = of_figure.key::<stage::Thickness>().unwrap();
    bundle
        .add_of_stage(StageId::Thickness.code(), &forged, key)
        .unwrap();
    let path = splice(bundle, "thickness.art");
    let mut run = Run::open(&path, &params, None, &warn).unwrap();
    let error = run.output::<stage::Hierarchy>().err().unwrap();
    assert!(error.message.contains("thickness"), "{}", error.message);
    // The figure's mesh with the torus's segmentation: refused by the per-face outputs.
    let mut bundle = morphoseg_artifact::Bundle::new();
    of_figure.add_to::<stage::Load>(&mut bundle).unwrap();
    of_figure.add_to::<stage::Repair>(&mut bundle).unwrap();
    of_torus.add_to::<stage::Parts>(&mut bundle).unwrap();
    let path = splice(bundle, "segmentation.art");
    let mut run = Run::open(&path, &params, None, &warn).unwrap();
    let error = Segmented::of(&mut run).err().unwrap();
    assert!(
        error.message.contains("not of this mesh"),
        "{}",
        error.message
    );
}

/// The part-level merge: off with `part_merge` 0 (the segmentation is the cut's), and on (the
/// default) it over-cuts the same hierarchy and merges back to the cut's region count, each
/// over-cut region inside one final region.
#[test]
fn the_parts_row_merges_an_over_cut_back_to_the_asked_count() {
    let warn = |_: &str| {};
    let figure = figure();
    let mut params = PipelineParams {
        cut: morphoseg_comptree::CutParams::exact(4),
        parts: morphoseg_regions::PartParams::off(),
        ..PipelineParams::default()
    };
    let mut plain = Run::open(&figure, &params, None, &warn).unwrap();
    let cut = plain.output::<stage::Cut>().unwrap();
    let segmentation = Segmented::of(&mut plain).unwrap().segmentation;
    assert_eq!(segmentation.segmentation, cut.segmentation);
    assert_eq!(plain.records[StageId::Parts.index()].status, Status::Unused);

    params.parts = morphoseg_regions::PartParams {
        part_merge: 3.0.try_into().unwrap(),
        ..morphoseg_regions::PartParams::default()
    };
    params.parts.part_sight = 0.0.try_into().unwrap();
    let mut merged = Run::open(&figure, &params, None, &warn).unwrap();
    let parts = Segmented::of(&mut merged).unwrap().segmentation;
    assert!(matches!(
        merged.records[StageId::Parts.index()].status,
        Status::Computed(_)
    ));
    assert_eq!(parts.segmentation.region_count, 4);
    let hierarchy = merged.output::<stage::Hierarchy>().unwrap();
    let (over, _) = morphoseg_comptree::cut(&hierarchy, morphoseg_comptree::Selection::Regions(12));
    assert!(over.region_count > 4);
    let nested = |labels: &[u32]| {
        let mut image = vec![u32::MAX; over.region_count as usize];
        for (&o, &p) in over.labels.iter().zip(labels) {
            assert!(image[o as usize] == u32::MAX || image[o as usize] == p);
            image[o as usize] = p;
        }
    };
    nested(&parts.segmentation.labels);

    // With the lines of sight: the same over-cut, merged to the same count, the row computed
    // again (its key holds the weight).
    let merged_key = merged.key::<stage::Parts>().unwrap();
    let mut params = params.clone();
    params.parts.part_sight = 1.0.try_into().unwrap();
    let mut sighted = Run::open(&figure, &params, None, &warn).unwrap();
    let seen = Segmented::of(&mut sighted).unwrap().segmentation;
    assert_eq!(seen.segmentation.region_count, 4);
    nested(&seen.segmentation.labels);
    assert_ne!(sighted.key::<stage::Parts>().unwrap(), merged_key);
}

#[test]
fn the_regions_do_not_depend_on_the_order_the_file_lists_faces_and_vertices_in() {
    let mut mesh = morphoseg_io::read_mesh(&figure()).unwrap().mesh;
    // Jittered a little (a fixed pseudo-random offset per vertex): the figure's mirror-image
    // limbs would otherwise tie exactly, and a tie may go either way.
    for (v, p) in mesh.positions.iter_mut().enumerate() {
        for (k, x) in p.iter_mut().enumerate() {
            let hash = (v as u64 * 3 + k as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15) >> 40;
            *x += 1e-3 * (hash as f64 / f64::from(1u32 << 24) - 0.5);
        }
    }
    for asked in [4, 7, 8] {
        assert_order_free(&mesh, &morphoseg_comptree::CutParams::exact(asked));
    }
}

#[test]
#[ignore = "needs ../shared/testdata: cargo xtask test runs it (its shared-data suite)"]
fn benchmark_models_segment_the_same_whatever_their_file_order() {
    // The lines of sight once sampled each region in file order: a shuffle moved 7.5 % of
    // model 1's faces, 7.6 % of 124's and 2.5 % of 142's to other regions.
    for model in [1, 124, 142] {
        let path = morphoseg_test_support::shared_testdata(&format!("psb/data/off/{model}.off"));
        let mesh = morphoseg_io::read_mesh(&path).unwrap().mesh;
        assert_order_free(&mesh, &morphoseg_comptree::CutParams::default());
    }
}

/// Segments `mesh` with the defaults and `cut`, then the same mesh with its vertices and faces
/// shuffled, and asserts that the same faces end up together.
fn assert_order_free(mesh: &morphoseg_mesh::Mesh, cut: &morphoseg_comptree::CutParams) {
    let warn = |_: &str| {};
    let shuffle = |n: usize| -> Vec<u32> {
        let step = (7919..7919 + n.max(1)).find(|s| gcd(*s, n) == 1).unwrap();
        (0..n).map(|i| ((i * step + 13) % n) as u32).collect()
    };
    let (old_vertex, old_face) = (shuffle(mesh.positions.len()), shuffle(mesh.faces.len()));
    let mut new_vertex = vec![0u32; old_vertex.len()];
    for (new, &old) in old_vertex.iter().enumerate() {
        new_vertex[old as usize] = new as u32;
    }
    let shuffled = morphoseg_mesh::Mesh {
        positions: old_vertex
            .iter()
            .map(|&v| mesh.positions[v as usize])
            .collect(),
        faces: old_face
            .iter()
            .map(|&f| mesh.faces[f as usize].map(|v| new_vertex[v as usize]))
            .collect(),
    };
    let labels = |mesh: &morphoseg_mesh::Mesh| {
        let artifact = MeshArtifact {
            provenance: morphoseg_mesh::provenance::FaceProvenance::identity(mesh.faces.len()),
            mesh: mesh.clone(),
            welded_vertices: 0,
            vertex_order: morphoseg_mesh::provenance::VertexOrder::default(),
        };
        let params = PipelineParams {
            cut: cut.clone(),
            ..PipelineParams::default()
        };
        let mut run = Run::of_mesh(Path::new("mesh"), artifact, &params, None, &warn).unwrap();
        Segmented::of(&mut run).unwrap().per_input_face()
    };
    let (original, moved) = (labels(mesh), labels(&shuffled));
    // Labels are numbered by first face, so compare partitions: as many distinct pairs of labels
    // as regions on either side.
    let pairs: BTreeSet<(u32, u32)> = old_face
        .iter()
        .zip(&moved)
        .map(|(&f, &label)| (original[f as usize], label))
        .collect();
    let regions = original.iter().collect::<BTreeSet<_>>().len();
    assert!(regions > 1, "{cut:?}: one region");
    assert_eq!(
        moved.iter().collect::<BTreeSet<_>>().len(),
        regions,
        "{cut:?}"
    );
    assert_eq!(pairs.len(), regions, "{cut:?}: {pairs:?}");
}

fn gcd(a: usize, b: usize) -> usize {
    if b == 0 { a } else { gcd(b, a % b) }
}

/// The parts row reads the watershed row's parameters alone, but a cut the input gives stands
/// in for that row, parameters and all: its region count is the one merged back to.
#[test]
fn a_given_cut_sets_the_parts_row_s_region_count() {
    let warn = |_: &str| {};
    let path = figure();
    let with_regions = |n| PipelineParams {
        cut: morphoseg_comptree::CutParams::exact(n),
        ..PipelineParams::default()
    };
    let (three, six) = (with_regions(3), with_regions(6));
    let mut run = Run::open(&path, &three, None, &warn).unwrap();
    let bytes = run.stage_artifact::<stage::Cut>().unwrap();
    let dir = tempfile::tempdir().unwrap();
    let artifact = dir.path().join("cut.art");
    std::fs::write(&artifact, &bytes).unwrap();
    let mut given = Run::open(&artifact, &six, None, &warn).unwrap();
    assert!(given.given().contains(&StageId::Cut));
    assert_eq!(Segmented::of(&mut given).unwrap().regions(), 3);
    assert_eq!(given.records[StageId::Cut.index()].status, Status::Given);
    // From the mesh itself, the asked count.
    let mut plain = Run::open(&path, &six, None, &warn).unwrap();
    assert_eq!(Segmented::of(&mut plain).unwrap().regions(), 6);
    assert_eq!(plain.records[StageId::Cut.index()].status, Status::Unused);
}
