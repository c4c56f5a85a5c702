#!/usr/bin/env python3
"""Times building a half-edge mesh from arrays: our `meshlam bench build` against OpenMesh's
`openmesh.TriMesh(V, F)`, on the same meshes, in the same run.

The meshes are closed tori (every vertex of valence 6) of about 10K, 100K and 1M faces,
generated with numpy and written as OBJ to a temporary directory. For each, our release binary
runs `meshlam bench build MESH --repeat N` (it parses the OBJ once, then times only the build;
JSON on stdout), and this script times `openmesh.TriMesh(V, F)` N times on the same arrays
(also after one warm-up call). The table gives both medians and the ratio
openmesh / ours (ours is faster when > 1). A slow ratio is reported, never a failure: the exit
code is non-zero only on errors.

Usage (inside the repo-root .venv, see tests/oracles/setup_venv.sh):
    benches/compare/build_vs_openmesh.py [--sizes 10k,100k,1m] [--repeat N] [--meshlam PATH] [--json OUT]
The binary defaults to $MESHLAM_BIN, else target/release/meshlam under $CARGO_TARGET_DIR or the
repo root (build it with `cargo build --release -p netbridge --bin meshlam`).
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from _common import SIZES, binary_and_sizes, ratio, stats, torus, write_obj

PROG = "build_vs_openmesh"
DEFAULT_REPEAT = {"10k": 20, "100k": 10, "1m": 5}


def time_ours(binary: Path, mesh: Path, repeat: int) -> dict:
    r = subprocess.run([str(binary), "bench", "build", str(mesh), "--repeat", str(repeat)], capture_output=True, text=True)
    if r.returncode != 0:
        raise RuntimeError(f"meshlam bench build failed ({r.returncode}): {r.stderr.strip()}")
    out = json.loads(r.stdout.strip().splitlines()[-1])
    for key in ("op", "repeat", "median_seconds", "min_seconds"):
        if key not in out:
            raise RuntimeError(f"meshlam bench build printed no {key!r}: {r.stdout!r}")
    return out


def time_openmesh(v: np.ndarray, f: np.ndarray, repeat: int) -> dict:
    import openmesh

    mesh = openmesh.TriMesh(v, f)  # warm-up, and a sanity check of the input
    if mesh.n_faces() != len(f):
        raise RuntimeError(f"OpenMesh kept {mesh.n_faces()} of {len(f)} faces")
    times = []
    for _ in range(repeat):
        t = time.perf_counter()
        mesh = openmesh.TriMesh(v, f)
        times.append(time.perf_counter() - t)
        del mesh
    return {"repeat": repeat, **stats(times)}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--sizes", default="10k,100k,1m", help="comma-separated subset of " + ",".join(SIZES))
    ap.add_argument("--repeat", type=int, help="timed repetitions per size (default 20 / 10 / 5)")
    ap.add_argument("--meshlam", type=Path, default=None, help="our binary (default: see above)")
    ap.add_argument("--json", type=Path, help="also write the results as JSON here")
    args = ap.parse_args()
    resolved = binary_and_sizes(args.meshlam, args.sizes, PROG)
    if resolved is None:
        return 2
    binary, labels = resolved
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for label in labels:
            v, f = torus(*SIZES[label])
            mesh = Path(tmp) / f"torus_{label}.obj"
            write_obj(mesh, v, f)
            repeat = args.repeat or DEFAULT_REPEAT[label]
            try:
                ours = time_ours(binary, mesh, repeat)
                theirs = time_openmesh(v, f, repeat)
            except (RuntimeError, OSError, json.JSONDecodeError) as e:
                print(f"build_vs_openmesh: {label}: {e}", file=sys.stderr)
                return 1
            rows.append({"size": label, "vertices": len(v), "faces": len(f), "repeat": repeat, "ours": ours,
                         "openmesh": theirs, "ratio": ratio(theirs["median_seconds"], ours["median_seconds"])})
            mesh.unlink()
    print(f"{'size':>5} {'faces':>9} {'repeat':>6} {'ours median s':>14} {'openmesh median s':>18} {'ratio':>7}")
    for r in rows:
        print(f"{r['size']:>5} {r['faces']:>9} {r['repeat']:>6} {r['ours']['median_seconds']:>14.6f} "
              f"{r['openmesh']['median_seconds']:>18.6f} {r['ratio']:>6.2f}x")
    print("ratio = openmesh median / ours median (ours faster when > 1; the goal is >= 2 at 1M faces)")
    if args.json:
        args.json.write_text(json.dumps(rows, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
