"""The Snakemake workflow on a real run: a collection of tens of meshes (the bundled samples and
generated tori), its merged index against one `index build` over the same meshes, a second run
with nothing to do, and a run killed in the middle that finishes, started again, with the same
outputs. Run from the repository root with the tools venv:

    MORPHOSEG_BIN=target/debug/morphoseg tools/.venv/bin/python -m pytest -q workflow
"""

from __future__ import annotations

import math
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
BIN = str((ROOT / os.environ.get("MORPHOSEG_BIN", "target/debug/morphoseg")).resolve())
SNAKEMAKE = [sys.executable, "-m", "snakemake"]


def torus(path: Path, major: float, minor: float, rings: int, sides: int) -> None:
    """A closed torus as an OFF file."""
    points = []
    for i in range(rings):
        for j in range(sides):
            u, v = 2 * math.pi * i / rings, 2 * math.pi * j / sides
            r = major + minor * math.cos(v)
            points.append((r * math.cos(u), r * math.sin(u), minor * math.sin(v)))
    faces = []
    for i in range(rings):
        for j in range(sides):
            a, b = i * sides + j, ((i + 1) % rings) * sides + j
            c, d = ((i + 1) % rings) * sides + (j + 1) % sides, i * sides + (j + 1) % sides
            faces += [(a, b, c), (a, c, d)]
    lines = ["OFF", f"{len(points)} {len(faces)} 0"]
    lines += [f"{x:.9g} {y:.9g} {z:.9g}" for x, y, z in points]
    lines += [f"3 {a} {b} {c}" for a, b, c in faces]
    path.write_text("\n".join(lines) + "\n")


@pytest.fixture(scope="module")
def collection(tmp_path_factory: pytest.TempPathFactory) -> Path:
    meshes = tmp_path_factory.mktemp("collection")
    for sample in sorted((ROOT / "testdata" / "meshes").iterdir()):
        shutil.copy(sample, meshes / sample.name)
    generated = meshes / "generated"
    generated.mkdir()
    for k in range(24):
        torus(generated / f"torus_{k:02}.off", 3.0 + 0.1 * k, 0.4 + 0.05 * k, 24, 12)
    return meshes


def snakemake(output: Path, meshes: Path, *extra: str, **popen: object) -> subprocess.Popen[str]:
    command = [
        *SNAKEMAKE, "--cores", "2", "--config", f"meshes={meshes}", f"output={output}",
        f"morphoseg={BIN}", "shard_size=8", *extra,
    ]
    return subprocess.Popen(command, cwd=HERE, text=True, stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, **popen)  # type: ignore[call-overload]


def finished(process: subprocess.Popen[str]) -> str:
    out, _ = process.communicate(timeout=900)
    assert process.returncode == 0, out
    return out


def mesh_paths(meshes: Path) -> list[str]:
    """The meshes in the workflow's order (sorted relative paths), as it names them."""
    names = sorted(str(p.relative_to(meshes)) for p in meshes.rglob("*") if p.is_file())
    return [f"{meshes}/{name}" for name in names]


def outputs(output: Path) -> dict[str, bytes]:
    files = [output / "index.idx", *sorted((output / "segments").rglob("*.seg"))]
    return {str(f.relative_to(output)): f.read_bytes() for f in files}


@pytest.fixture(scope="module")
def first_run(collection: Path, tmp_path_factory: pytest.TempPathFactory) -> Path:
    output = tmp_path_factory.mktemp("output")
    finished(snakemake(output, collection))
    return output


def test_the_merged_index_is_the_index_of_one_build(collection: Path, first_run: Path,
                                                    tmp_path: Path) -> None:
    paths = mesh_paths(collection)
    assert len(paths) >= 30
    direct = tmp_path / "direct.idx"
    subprocess.run([BIN, "--quiet", "index", "build", *paths, "-o", str(direct)], check=True)
    assert (first_run / "index.idx").read_bytes() == direct.read_bytes()
    assert len(list((first_run / "shards").glob("*.idx"))) == math.ceil(len(paths) / 8)
    seg = first_run / "segments" / "generated" / "torus_00.off.seg"
    assert len(seg.read_text().split()) == 2 * 24 * 12


def test_a_second_run_has_nothing_to_do(collection: Path, first_run: Path) -> None:
    out = finished(snakemake(first_run, collection))
    assert "Nothing to be done" in out, out


def test_a_killed_run_started_again_gives_the_same_outputs(collection: Path, first_run: Path,
                                                          tmp_path: Path) -> None:
    output = tmp_path / "killed"
    process = snakemake(output, collection, start_new_session=True)
    deadline = time.monotonic() + 300
    while time.monotonic() < deadline and process.poll() is None:
        if len(list((output / "objects").rglob("*.idx"))) >= 3:
            break
        time.sleep(0.05)
    assert process.poll() is None, "the run finished before it could be killed"
    os.killpg(process.pid, signal.SIGKILL)
    process.communicate()
    assert not (output / "index.idx").exists()
    # What a user does after a crash: release Snakemake's lock, rerun what was cut off.
    finished(snakemake(output, collection, "--unlock"))
    finished(snakemake(output, collection, "--rerun-incomplete"))
    assert outputs(output) == outputs(first_run)
