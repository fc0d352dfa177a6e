# Snakemake profile for a Slurm cluster (needs the snakemake-executor-plugin-slurm package):
#   snakemake --profile profiles/slurm --config meshes=DIR output=DIR
# One Slurm job per mesh job; morphoseg must be on PATH on the compute nodes (or set
# `morphoseg` in the config to its path on the shared file system).
executor: slurm
jobs: 200
latency-wait: 60
retries: 1
default-resources:
  slurm_partition: "normal"
  runtime: 30
  mem_mb: 4000
  cpus_per_task: 1
