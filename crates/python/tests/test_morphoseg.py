"""The Python package against the command line (same labels, same face maps, same index
answers), against Higra (graph watersheds), and on bad input (the right exception, the
CLI's message).

The CLI binary is $MORPHOSEG_BIN, else target/debug/morphoseg (built by `cargo test`); the
shared meshes are in $MORPHOSEG_TESTDATA, else ../shared/testdata; tests that need them skip
with a reason (shown by `pytest -rs`).
"""

import json
import os
import signal
import subprocess
import sys
import threading
import _thread
from pathlib import Path

import numpy as np
import pytest

import morphoseg as ms

ROOT = Path(__file__).resolve().parents[3]
CLI = Path(os.environ.get("MORPHOSEG_BIN", ROOT / "target" / "debug" / "morphoseg"))
SHARED = Path(os.environ.get("MORPHOSEG_TESTDATA", ROOT.parent / "shared" / "testdata"))
FIGURE = ROOT / "testdata" / "meshes" / "figure.obj"
CUBE_QUADS = ROOT / "testdata" / "meshes" / "cube_quads.obj"


def cli(*args: object) -> subprocess.CompletedProcess[str]:
    if not CLI.exists():
        pytest.skip(f"no morphoseg binary at {CLI} (run `cargo build` or set MORPHOSEG_BIN)")
    return subprocess.run(
        [str(CLI), "--quiet", *map(str, args)], capture_output=True, text=True, check=False
    )


def shared(*parts: str) -> Path:
    path = SHARED.joinpath(*parts)
    if not path.exists():
        pytest.skip(f"{path} is absent (the shared test data)")
    return path


def read_seg(path: Path) -> np.ndarray:
    return np.loadtxt(path, dtype=np.int64, ndmin=1)


def sphere(subdivisions: int) -> tuple[np.ndarray, np.ndarray]:
    """An icosphere with a bump, as arrays."""
    t = (1 + 5**0.5) / 2
    v = [[-1, t, 0], [1, t, 0], [-1, -t, 0], [1, -t, 0], [0, -1, t], [0, 1, t],
         [0, -1, -t], [0, 1, -t], [t, 0, -1], [t, 0, 1], [-t, 0, -1], [-t, 0, 1]]
    f = [[0, 11, 5], [0, 5, 1], [0, 1, 7], [0, 7, 10], [0, 10, 11], [1, 5, 9], [5, 11, 4],
         [11, 10, 2], [10, 7, 6], [7, 1, 8], [3, 9, 4], [3, 4, 2], [3, 2, 6], [3, 6, 8],
         [3, 8, 9], [4, 9, 5], [2, 4, 11], [6, 2, 10], [8, 6, 7], [9, 8, 1]]
    vertices = [np.array(p, float) / np.linalg.norm(p) for p in v]
    faces = f
    for _ in range(subdivisions):
        cache: dict[tuple[int, int], int] = {}

        def middle(a: int, b: int) -> int:
            key = (min(a, b), max(a, b))
            if key not in cache:
                m = vertices[a] + vertices[b]
                vertices.append(m / np.linalg.norm(m))
                cache[key] = len(vertices) - 1
            return cache[key]

        new = []
        for a, b, c in faces:
            ab, bc, ca = middle(a, b), middle(b, c), middle(c, a)
            new += [[a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca]]
        faces = new
    points = np.array(vertices)
    points *= (1 + 0.3 * np.exp(-20 * ((points - [0, 0, 1]) ** 2).sum(axis=1)))[:, None]
    return points, np.array(faces, dtype=np.int64)


# --- the same numbers as the CLI -------------------------------------------------------------


def psb_models() -> list[Path]:
    folder = SHARED / "psb" / "data" / "off"
    return sorted(folder.glob("*.off")) if folder.exists() else []


def test_labels_equal_the_cli_seg_on_the_shared_psb_models(tmp_path: Path) -> None:
    models = psb_models()
    if not models:
        pytest.skip("the shared PSB models are absent")
    assert len(models) == 38
    for model in models:
        seg = tmp_path / (model.stem + ".seg")
        done = cli("segment", model, "--seg", seg)
        assert done.returncode == 0, done.stderr
        expected = read_seg(seg)
        from_path = ms.segment(model)
        assert np.array_equal(from_path.labels, expected), model.name
        from_memory = ms.segment(ms.load(model))
        assert np.array_equal(from_memory.labels, expected), model.name
        assert from_path.regions == expected.max() + 1


def test_parameters_reach_the_pipeline_as_the_cli_gives_them(tmp_path: Path) -> None:
    seg = tmp_path / "f.seg"
    done = cli("segment", FIGURE, "--regions", "7", "--map", "k", "--smooth", "0", "--seg", seg)
    assert done.returncode == 0, done.stderr
    result = ms.segment(FIGURE, regions=7, map="k", smooth=0)
    assert np.array_equal(result.labels, read_seg(seg))
    assert result.regions == 7
    assert result.report["parameters"]["map"] == "k"


def test_the_report_has_the_cli_schema(tmp_path: Path) -> None:
    report = tmp_path / "r.json"
    assert cli("segment", FIGURE, "--regions", "4", "--report", report).returncode == 0
    expected = json.loads(report.read_text())
    ours = ms.segment(FIGURE, regions=4).report
    assert set(ours) >= set(expected) - {"timings_ms"}
    assert ours["counts"] == expected["counts"]
    assert ours["parameters"] == expected["parameters"]
    assert ours["region_stats"] == expected["region_stats"]


def test_labels_are_per_polygon_and_per_triangle() -> None:
    mesh = ms.load(CUBE_QUADS)
    assert (mesh.polygons, len(mesh.faces)) == (6, 12)
    result = ms.segment(mesh, regions=6, repair="none")
    assert result.labels.shape == (6,)
    assert result.triangle_labels.shape == (12,)
    assert np.array_equal(result.triangle_labels, result.labels[mesh.polygon_of_face])


def test_repair_face_maps_equal_the_cli(tmp_path: Path) -> None:
    broken = shared("broken")
    for name, method in [
        ("joined_tetrahedra.obj", "auto"),
        ("soup.stl", "auto"),
        ("angle_block.stl", "local"),
        ("planar_mesh.ply", "local"),
        ("chair-shapenet.off", "voxel"),
    ]:
        face_map = tmp_path / (name + ".map")
        out = tmp_path / (name + ".ply")
        done = cli("repair", broken / name, "--method", method, "-o", out,
                   "--face-map", face_map)
        assert done.returncode == 0, done.stderr
        mesh, ours = ms.repair(broken / name, method=method)
        assert np.array_equal(ours, read_seg(face_map)), name
        assert len(mesh.faces) == len(ours)
        written = ms.load(out)
        assert np.array_equal(written.faces, mesh.faces), name


def test_info_has_the_cli_keys() -> None:
    done = cli("info", CUBE_QUADS, "--json")
    assert done.returncode == 0, done.stderr
    assert ms.info(CUBE_QUADS) == json.loads(done.stdout)
    in_memory = ms.info(ms.load(CUBE_QUADS))
    assert in_memory["polygons"] == 6 and in_memory["format"] is None
    assert in_memory["closed"] and in_memory["genus"] == 0


def test_curvature_equals_the_cli_tsv(tmp_path: Path) -> None:
    tsv = tmp_path / "c.tsv"
    assert cli("curvature", FIGURE, "--method", "quadric", "--export-tsv", tsv).returncode == 0
    table = np.loadtxt(tsv, skiprows=1)
    field = ms.curvature(FIGURE, method="quadric")
    assert np.array_equal(field.kmax, table[:, 0])
    assert np.array_equal(field.kmin, table[:, 1])
    assert np.array_equal(field.dir_max, table[:, 2:5])
    assert np.array_equal(field.normals, table[:, 8:11])
    assert field.method.startswith("quadric")


def test_evaluate_equals_the_cli(tmp_path: Path) -> None:
    model = shared("psb", "data", "off", "1.off")
    truths = sorted((SHARED / "psb" / "data" / "seg" / "Benchmark" / "1").glob("*.seg"))
    if not truths:
        pytest.skip("no human segmentations of model 1")
    seg = tmp_path / "1.seg"
    assert cli("segment", model, "--seg", seg).returncode == 0
    done = cli("eval", "--mesh", model, "--seg", seg, "--truth", *truths, "--json")
    assert done.returncode == 0, done.stderr
    expected = json.loads(done.stdout)
    ours = ms.evaluate(read_seg(seg), [read_seg(t) for t in truths], model)
    assert ours["mean"] == expected["mean"]
    assert [t["metrics"] for t in ours["truths"]] == [t["metrics"] for t in expected["truths"]]
    one = ms.evaluate(read_seg(seg), read_seg(truths[0]), model)
    assert one["truths"][0] == ours["truths"][0]


def test_an_index_answers_as_the_cli_does(tmp_path: Path) -> None:
    off = shared("retrieval", "psb-seg-subset", "off")
    meshes = sorted(off.glob("*.off.gz"))[:6]
    index = ms.Index.build(meshes, tmp_path / "py.idx")
    assert len(index) == 6 and index.paths == [str(m) for m in meshes]
    assert index.parameters["sharp"] == 0 and index.parameters["part_merge"] == 0
    assert cli("index", "build", *meshes, "-o", tmp_path / "cli.idx").returncode == 0
    assert (tmp_path / "py.idx").read_bytes() == (tmp_path / "cli.idx").read_bytes()
    # Without views, as `--views 0`: a smaller file, the same one the CLI writes.
    ms.Index.build(meshes, tmp_path / "py0.idx", views=0)
    assert cli("index", "build", *meshes, "-o", tmp_path / "cli0.idx", "--views", "0").returncode == 0
    assert (tmp_path / "py0.idx").read_bytes() == (tmp_path / "cli0.idx").read_bytes()
    assert (tmp_path / "py0.idx").stat().st_size * 3 < (tmp_path / "py.idx").stat().st_size
    with pytest.raises(ValueError, match="views"):
        ms.Index.build(meshes, tmp_path / "bad.idx", views=65)
    done = cli("query", tmp_path / "cli.idx", meshes[2], "-k", "3", "--json")
    assert done.returncode == 0, done.stderr
    expected = [(r["rank"], r["path"], r["distance"]) for r in json.loads(done.stdout)[0]["results"]]
    found = ms.Index.open(tmp_path / "cli.idx").query(meshes[2], k=3)
    assert [(r, p) for r, p, _ in found] == [(r, p) for r, p, _ in expected]
    assert np.allclose([d for *_, d in found], [d for *_, d in expected], rtol=1e-6)
    assert found[0][1] == str(meshes[2])
    assert index.query(ms.load(meshes[2]), k=1)[0][1] == str(meshes[2])


def test_describe_gives_one_descriptor_per_region() -> None:
    result = ms.segment(FIGURE, regions=4)
    described = ms.describe(result.mesh, result.labels)
    assert sorted(r["label"] for r in described["regions"]) == [0, 1, 2, 3]
    assert abs(sum(r["area_fraction"] for r in described["regions"]) - 1) < 1e-9
    assert described["boundary_fraction"] == 0
    assert described["object"].dtype == np.float32


# --- graphs, against Higra -------------------------------------------------------------------


def test_graph_watershed_on_higras_own_vector() -> None:
    path = SHARED.parent / "guides" / "higra_vectors.json"
    if not path.exists():
        pytest.skip(f"{path} is absent")
    vector = next(v for v in json.loads(path.read_text())["vectors"]
                  if v["name"] == "watershed_cut_4x4")
    edges = np.stack([vector["sources"], vector["targets"]], axis=1)
    labels = ms.graph_watershed(edges, np.array(vector["edge_weights"], float),
                                vertices=vector["num_vertices"])
    assert same_partition(labels, np.array(vector["expected_labels"]))


def same_partition(a: np.ndarray, b: np.ndarray) -> bool:
    x, y = np.asarray(a).ravel().tolist(), np.asarray(b).ravel().tolist()
    return len(set(zip(x, y))) == len(set(x)) == len(set(y))


def test_graph_watershed_equals_higra_on_random_graphs() -> None:
    hg = pytest.importorskip("higra")
    # The reference harness's cut into exactly n regions by merge rank, with its tie check.
    sys.path.insert(0, str(ROOT / "tools"))
    from higra_reference import exact_k  # type: ignore[import-not-found]
    rng = np.random.default_rng(7)
    compared = 0
    for size in [(5, 7), (20, 30), (64, 64)]:
        graph = hg.get_4_adjacency_graph(size)
        sources, targets = graph.edge_list()
        weights = rng.random(graph.num_edges())
        edges = np.stack([sources, targets], axis=1)
        ours = ms.graph_watershed(edges, weights, vertices=graph.num_vertices())
        assert same_partition(ours, hg.labelisation_watershed(graph, weights)), size
        for attribute in ["area", "volume"]:
            for n in [1, 3, 8]:
                cut = ms.graph_watershed(edges, weights, vertices=graph.num_vertices(),
                                         regions=n, attribute=attribute)
                assert cut.max() + 1 == n
                theirs, ambiguous = exact_k(graph, weights, attribute, n)
                if not ambiguous:
                    compared += 1
                    assert same_partition(cut, theirs), (size, attribute, n)
    assert compared >= 6


# --- meshes from numpy and trimesh -----------------------------------------------------------


def test_a_mesh_from_arrays_segments_as_its_file(tmp_path: Path) -> None:
    vertices, faces = sphere(3)
    for v, f in [(vertices, faces), (vertices.astype(np.float32), faces.astype(np.int32)),
                 (vertices.tolist(), faces.astype(np.uint32))]:
        mesh = ms.Mesh(v, f)
        assert mesh.vertices.dtype == np.float64 and mesh.faces.dtype == np.int64
    mesh = ms.Mesh(vertices, faces)
    ms.save(mesh, tmp_path / "s.ply")
    assert np.array_equal(ms.segment(mesh).labels, ms.segment(tmp_path / "s.ply").labels)


def test_a_scattered_mesh_is_shown_in_its_own_vertex_order(tmp_path: Path) -> None:
    # 81,920 faces written by subdivision: the stages run on its vertices renumbered, and
    # every mesh and per-vertex array shown is in the file's order, from a file or from arrays.
    path = tmp_path / "s.ply"
    ms.save(ms.Mesh(*sphere(6)), path)
    vertices, faces = ms.load(path).vertices, ms.load(path).faces
    tsv = tmp_path / "c.tsv"
    assert cli("curvature", path, "--export-tsv", tsv).returncode == 0
    table = np.loadtxt(tsv, skiprows=1)
    inputs: list[Path | ms.Mesh] = [path, ms.Mesh(vertices, faces)]
    for given in inputs:
        field = ms.curvature(given)
        assert np.array_equal(field.mesh.vertices, vertices)
        assert np.array_equal(field.mesh.faces, faces)
        assert np.array_equal(field.kmax, table[:, 0]) and np.array_equal(field.kmin, table[:, 1])
        result = ms.segment(given)
        assert np.array_equal(result.working_mesh.vertices, vertices)
        assert result.curvature is None or np.array_equal(result.curvature.kmax, table[:, 0])
        repaired, _ = ms.repair(given)
        assert np.array_equal(repaired.faces, faces)
    assert np.array_equal(ms.segment(path).labels, ms.segment(ms.Mesh(vertices, faces)).labels)


def test_trimesh_meshes_are_accepted() -> None:
    trimesh = pytest.importorskip("trimesh")
    vertices, faces = sphere(3)
    tm = trimesh.Trimesh(vertices=vertices, faces=faces, process=False)
    assert np.array_equal(ms.segment(tm).labels, ms.segment(ms.Mesh(vertices, faces)).labels)
    assert ms.info(tm)["faces"] == len(faces)


def test_save_colours_the_regions(tmp_path: Path) -> None:
    result = ms.segment(FIGURE, regions=4)
    out = tmp_path / "figure.ply"
    ms.save(result.mesh, out, labels=result.labels)
    seg_out = tmp_path / "cli.ply"
    assert cli("segment", FIGURE, "--regions", "4", "-o", seg_out).returncode == 0
    assert out.read_bytes() == seg_out.read_bytes()


# --- bad input: the right exception, the CLI's message ----------------------------------------


def test_an_unknown_keyword_is_a_type_error_naming_it() -> None:
    with pytest.raises(TypeError, match="'colour'"):
        ms.segment(FIGURE, colour=3)
    with pytest.raises(TypeError, match="'regions'"):
        ms.repair(FIGURE, regions=3)


def test_a_value_outside_its_rule_is_a_value_error_with_the_cli_message() -> None:
    done = cli("segment", FIGURE, "--dihedral", "200", "--seg", "-")
    assert done.returncode != 0
    with pytest.raises(ValueError) as raised:
        ms.segment(FIGURE, dihedral=200)
    rule = str(raised.value).split(": ", 1)[1]
    assert rule in done.stderr, (rule, done.stderr)
    with pytest.raises(ValueError, match="regions"):
        ms.segment(FIGURE, regions="many")
    with pytest.raises(ValueError, match="`magic`, expected one of `auto`"):
        ms.repair(FIGURE, method="magic")


def test_bad_arrays_raise_value_errors() -> None:
    with pytest.raises(ValueError, match="not finite"):
        ms.Mesh(np.array([[0, 0, np.nan], [1, 0, 0], [0, 1, 0]]), [[0, 1, 2]])
    with pytest.raises(ValueError, match="refers to vertex 5"):
        ms.Mesh(np.zeros((3, 3)), [[0, 1, 5]])
    with pytest.raises(ValueError, match="refers to vertex -1"):
        ms.Mesh(np.zeros((3, 3)), [[0, 1, -1]])
    with pytest.raises(ValueError, match=r"shape \(n, 3\)"):
        ms.Mesh(np.zeros((3, 2)), [[0, 1, 2]])
    with pytest.raises(TypeError, match="integers"):
        ms.Mesh(np.zeros((3, 3)), np.array([[0.0, 1.0, 2.0]]))
    with pytest.raises(ValueError, match="not finite"):
        ms.graph_watershed(np.array([[0, 1]]), np.array([np.inf]))
    with pytest.raises(ValueError, match="labels"):
        ms.save(ms.load(FIGURE), "/tmp/never-written.ply", labels=[0, 1])


def test_a_missing_file_is_an_os_error_with_the_cli_message() -> None:
    done = cli("info", "/no/such/mesh.obj")
    with pytest.raises(OSError) as raised:
        ms.load("/no/such/mesh.obj")
    assert str(raised.value) in done.stderr


def test_a_malformed_file_is_a_value_error() -> None:
    bad = ROOT / "testdata" / "bad-input" / "bad_ascii.ply"
    with pytest.raises(ValueError, match="bad_ascii.ply"):
        ms.load(bad)


def test_other_objects_are_type_errors() -> None:
    with pytest.raises(TypeError, match="morphoseg.Mesh"):
        ms.segment(42)  # type: ignore[arg-type]


# --- threads and Ctrl-C ----------------------------------------------------------------------


def test_threads_segment_side_by_side_with_the_same_labels() -> None:
    vertices, faces = sphere(4)
    mesh = ms.Mesh(vertices, faces)
    alone = ms.segment(mesh).labels
    results: list[np.ndarray] = []
    threads = [threading.Thread(target=lambda: results.append(ms.segment(mesh).labels))
               for _ in range(3)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert len(results) == 3 and all(np.array_equal(r, alone) for r in results)


def test_ctrl_c_interrupts_a_segmentation_between_stages() -> None:
    vertices, faces = sphere(7)  # 327,680 faces: the quadric fit alone takes seconds
    mesh = ms.Mesh(vertices, faces)
    # A process started in the background (CI) inherits SIGINT ignored, and then Python installs
    # no handler and interrupt_main does nothing: install Python's own for this test.
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    timer = threading.Timer(0.1, _thread.interrupt_main)
    try:
        timer.start()
        # "interrupted" is the pipeline's own message: the interrupt was seen between its stages.
        with pytest.raises(KeyboardInterrupt, match="^interrupted$"):
            ms.segment(mesh, repair="local", method="quadric")
    finally:
        timer.cancel()
        signal.signal(signal.SIGINT, previous)
