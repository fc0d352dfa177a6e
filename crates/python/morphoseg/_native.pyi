"""Type stubs of morphoseg's native module (checked by mypy and stubtest in CI)."""

import os
import pathlib
from typing import Any, Optional, Protocol, Sequence, Tuple, Union, final

import numpy as np
import numpy.typing as npt

__all__ = [
    "__version__",
    "Curvature",
    "Index",
    "Mesh",
    "Segmentation",
    "curvature",
    "defaults",
    "describe",
    "evaluate",
    "graph_watershed",
    "info",
    "load",
    "repair",
    "save",
    "segment",
]

__version__: str

class _HasVerticesAndFaces(Protocol):
    @property
    def vertices(self) -> Any: ...
    @property
    def faces(self) -> Any: ...

_Path = Union[str, "os.PathLike[str]"]
_MeshLike = Union["Mesh", _Path, _HasVerticesAndFaces]
_Value = Union[int, float, str, bool, None]

@final
class Mesh:
    """A triangle mesh: vertices (n, 3) float64 and faces (m, 3) int64, with the polygon of
    the file each triangle comes from."""

    def __new__(cls, vertices: npt.ArrayLike, faces: npt.ArrayLike) -> "Mesh": ...
    @property
    def vertices(self) -> npt.NDArray[np.float64]: ...
    @property
    def faces(self) -> npt.NDArray[np.int64]: ...
    @property
    def polygons(self) -> int: ...
    @property
    def polygon_of_face(self) -> npt.NDArray[np.int64]: ...

@final
class Curvature:
    """Principal curvatures and directions per vertex of `mesh`."""

    @property
    def kmax(self) -> npt.NDArray[np.float64]: ...
    @property
    def kmin(self) -> npt.NDArray[np.float64]: ...
    @property
    def dir_max(self) -> npt.NDArray[np.float64]: ...
    @property
    def dir_min(self) -> npt.NDArray[np.float64]: ...
    @property
    def normals(self) -> npt.NDArray[np.float64]: ...
    @property
    def method(self) -> str: ...
    @property
    def mesh(self) -> Mesh: ...

@final
class Segmentation:
    """A segmentation: labels per polygon of the input, the report and the stages' outputs."""

    @property
    def labels(self) -> npt.NDArray[np.int64]: ...
    @property
    def triangle_labels(self) -> npt.NDArray[np.int64]: ...
    @property
    def regions(self) -> int: ...
    @property
    def report(self) -> dict[str, Any]: ...
    @property
    def mesh(self) -> Mesh: ...
    @property
    def working_mesh(self) -> Mesh: ...
    @property
    def working_labels(self) -> npt.NDArray[np.int64]: ...
    @property
    def curvature(self) -> Optional[Curvature]: ...
    @property
    def graph(self) -> Optional[Tuple[npt.NDArray[np.int64], npt.NDArray[np.float64]]]: ...

@final
class Index:
    """A retrieval index file: many meshes' descriptors, queried by mesh."""

    @staticmethod
    def open(path: _Path) -> "Index": ...
    @staticmethod
    def build(
        paths: Sequence[_Path],
        path: _Path,
        *,
        cache_dir: Optional[_Path] = None,
        views: Optional[int] = None,
        **params: _Value,
    ) -> "Index": ...
    def query(
        self,
        mesh: _MeshLike,
        k: int = 10,
        mode: str = "auto",
        regions: Optional[Sequence[int]] = None,
        cache_dir: Optional[_Path] = None,
    ) -> list[Tuple[int, str, float]]: ...
    @property
    def paths(self) -> list[str]: ...
    @property
    def parameters(self) -> dict[str, Any]: ...
    @property
    def path(self) -> pathlib.Path: ...
    def __len__(self) -> int: ...

def load(path: _Path) -> Mesh: ...
def save(mesh: _MeshLike, path: _Path, labels: Optional[npt.ArrayLike] = None) -> None: ...
def info(mesh: _MeshLike) -> dict[str, Any]: ...
def repair(
    mesh: _MeshLike, method: str = "auto", **params: _Value
) -> Tuple[Mesh, npt.NDArray[np.int64]]: ...
def curvature(mesh: _MeshLike, method: Optional[str] = None, **params: _Value) -> Curvature: ...
def segment(
    mesh: _MeshLike,
    *,
    regions: Union[int, str, None] = None,
    cache_dir: Optional[_Path] = None,
    **params: _Value,
) -> Segmentation: ...
def graph_watershed(
    edges: npt.ArrayLike,
    weights: npt.ArrayLike,
    *,
    vertices: Optional[int] = None,
    **params: _Value,
) -> npt.NDArray[np.int64]: ...
def describe(mesh: _MeshLike, labels: npt.ArrayLike, **params: _Value) -> dict[str, Any]: ...
def evaluate(
    labels: npt.ArrayLike,
    human_labels: Union[npt.ArrayLike, Sequence[npt.ArrayLike]],
    mesh: _MeshLike,
) -> dict[str, Any]: ...
def defaults() -> dict[str, Any]: ...
