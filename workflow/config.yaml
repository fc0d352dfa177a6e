# Defaults of the morphoseg workflow; override any of them on the command line:
#   snakemake --cores 2 --config meshes=DIR output=DIR [shard_size=N] [KEY=VALUE ...]
# where each extra KEY is a pipeline parameter (the keys of `morphoseg segment --help`,
# with underscores: merge_thickness=2, regions=12, sharp=0.5).

# The folder of meshes (searched recursively for .obj .ply .off .stl, optionally .gz).
meshes: ../testdata/meshes
# Where the per-mesh outputs, the shards and the merged index go.
output: ../target/workflow-output
# The morphoseg binary (a path, or a name on PATH).
morphoseg: morphoseg
# Objects per index shard (one job each).
shard_size: 50
