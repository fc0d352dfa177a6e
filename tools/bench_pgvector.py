#!/usr/bin/env python3
"""Starts PostgreSQL 16 + pgvector (pgserver) in a temporary folder and runs the pgvector
scale benchmark (`crates/pgindex/benches/scale.rs`) against it:

    tools/.venv/bin/python tools/bench_pgvector.py --objects 10000,100000
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--objects", default="10000,100000",
                        help="collection sizes, e.g. 10000,100000,1000000 (10^6 takes about 20 minutes)")
    parser.add_argument("--shared-buffers", default="6GB",
                        help="the server's shared_buffers: enough for the HNSW indexes of 10^6 "
                             "objects (1.6 GB), as a server sized for its collection would have")
    args = parser.parse_args()
    import pgserver

    with tempfile.TemporaryDirectory() as tmp:
        folder = os.path.join(tmp, "pg")
        server = pgserver.get_server(folder, cleanup_mode="stop")
        # shared_buffers takes effect at the next start.
        server.psql(f"ALTER SYSTEM SET shared_buffers = '{args.shared_buffers}'")
        server.cleanup()
        server = pgserver.get_server(folder, cleanup_mode="stop")
        try:
            env = dict(os.environ, MORPHOSEG_BENCH_DB=f"host={folder} user=postgres dbname=postgres",
                       MORPHOSEG_BENCH_OBJECTS=args.objects)
            return subprocess.run(["cargo", "bench", "--locked", "-p", "morphoseg-pgindex",
                                   "--bench", "scale"], env=env, check=False).returncode
        finally:
            server.cleanup()


if __name__ == "__main__":
    sys.exit(main())
