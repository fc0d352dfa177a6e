"""morphoseg: segment 3D triangle meshes into meaningful regions with mathematical morphology,
and index the regions for content-based retrieval — numpy arrays in, numpy arrays out.

Every function runs the same pipeline as the ``morphoseg`` command line (the Rust library
``morphoseg-pipeline``), with the same parameters (keywords named as a pipeline file's
``[segment]`` keys, see :func:`defaults`) and the same results. Computations release the GIL.
"""

from morphoseg._native import *  # noqa: F403 (the native module's names, listed once there)
from morphoseg._native import __all__ as __all__
