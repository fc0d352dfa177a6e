//! Issue 10: both repairs on the real defective meshes of `../shared/testdata/broken` and the
//! clean controls (skipped with a message when the shared data is absent).

#![allow(clippy::unwrap_used, clippy::expect_used)]

use morphoseg_mesh::Mesh;
use morphoseg_mesh::geometry::component_volumes;
use morphoseg_mesh::topology::{EdgeTable, analyze};
use morphoseg_mesh_repair::{RepairParams, auto, check_manifold, local, voxel};

const BROKEN: [&str; 15] = [
    "StanfordBunny.ply",
    "angle_block.stl",
    "bathtub.obj",
    "bed.obj",
    "beetle.obj",
    "bunny-trimesh.ply",
    "capsule.obj",
    "chair-shapenet.off",
    "chair_model.obj",
    "cycloidal.ply",
    "joined_tetrahedra.obj",
    "planar_mesh.ply",
    "soup.stl",
    "teapot.obj",
    "truck.obj",
];

const CLEAN: [&str; 4] = ["spot.obj", "fandisk.obj", "armadillo.obj", "3holes.off"];

fn load(relative: &str) -> Mesh {
    let path = morphoseg_test_support::shared_testdata(relative);
    morphoseg_io::read_mesh(&path).unwrap().mesh
}

#[test]
#[ignore = "needs ../shared/testdata: cargo xtask test runs it (its shared-data suite)"]
fn local_repair_makes_every_broken_file_a_manifold_by_index_and_keeps_clean_ones() {
    for name in BROKEN {
        let mesh = load(&format!("broken/{name}"));
        let out = local(&mesh, &RepairParams::default()).unwrap();
        let t = analyze(&out.mesh);
        assert!(t.manifold && t.oriented, "{name}: {t:?}");
        assert_eq!(t.degenerate_faces + t.duplicate_faces, 0, "{name}");
        // Every output face is one input face, in input order (twice for a face split to
        // mend a needle).
        out.provenance.validate(out.mesh.faces.len()).unwrap();
        let sources = &out.provenance.input_of_face;
        assert!(sources.windows(2).all(|w| w[0] <= w[1]), "{name}");
    }
    for name in CLEAN {
        let mesh = load(&format!("models/{name}"));
        let out = local(&mesh, &RepairParams::default()).unwrap();
        assert_eq!(out.mesh.faces, mesh.faces, "{name}: same faces, same order");
        assert!(out.provenance.is_identity(), "{name}");
        let (_, reason) = auto(&mesh, &RepairParams::default()).unwrap();
        assert!(reason.starts_with("none needed"), "{name}: {reason}");
    }
}

#[test]
#[ignore = "needs ../shared/testdata: cargo xtask test runs it (its shared-data suite)"]
fn voxel_repair_closes_every_broken_file() {
    // A coarse grid keeps the debug-build test short; tools/repair_reference.py checks the
    // acceptance at 256 against trimesh and manifold3d.
    let params = RepairParams {
        resolution: 64.try_into().unwrap(),
        ..RepairParams::default()
    };
    for name in BROKEN {
        let mesh = load(&format!("broken/{name}"));
        let out = voxel(&mesh, &params).unwrap();
        let check = check_manifold(&out.mesh);
        assert!(check.is_closed_manifold(), "{name}: {check:?}");
        out.provenance.validate(out.mesh.faces.len()).unwrap();
        assert_eq!(out.provenance.input_faces as usize, mesh.faces.len());
        // Issue 20, case 23: the chair's 4 closed parts and the bunny scan have no part under
        // 10⁻⁴ of the volume, so neither may their repairs (the chair had 2 such bits at 64).
        if matches!(name, "chair_model.obj" | "StanfordBunny.ply") {
            let (labels, count) = EdgeTable::new(&out.mesh).face_components();
            let volumes = component_volumes(&out.mesh, &labels, count);
            let total: f64 = volumes.iter().sum();
            let debris = volumes.iter().filter(|&&v| v < 1e-4 * total).count();
            assert_eq!(debris, 0, "{name}: {volumes:?}");
        }
    }
}
