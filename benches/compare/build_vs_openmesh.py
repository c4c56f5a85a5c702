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
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parent.parent.parent
# (label, tube segments n, ring segments m): 2 n m faces.
SIZES = {"10k": (100, 50), "100k": (316, 158), "1m": (1000, 500)}
DEFAULT_REPEAT = {"10k": 20, "100k": 10, "1m": 5}


def torus(n: int, m: int) -> tuple[np.ndarray, np.ndarray]:
    """A closed torus (R = 1, r = 0.3) with n x m quads split into 2 n m triangles."""
    u = 2 * np.pi * np.arange(n) / n
    w = 2 * np.pi * np.arange(m) / m
    uu, ww = np.meshgrid(u, w, indexing="ij")
    r = 1 + 0.3 * np.cos(ww)
    v = np.stack([r * np.cos(uu), r * np.sin(uu), 0.3 * np.sin(ww)], axis=-1).reshape(-1, 3)
    i, j = np.meshgrid(np.arange(n), np.arange(m), indexing="ij")
    a = i * m + j
    b = ((i + 1) % n) * m + j
    c = ((i + 1) % n) * m + (j + 1) % m
    d = i * m + (j + 1) % m
    f = np.concatenate([np.stack([a, b, c], -1).reshape(-1, 3), np.stack([a, c, d], -1).reshape(-1, 3)])
    return v.astype(np.float64), f.astype(np.int64)


def write_obj(path: Path, v: np.ndarray, f: np.ndarray) -> None:
    with open(path, "w") as out:
        np.savetxt(out, v, fmt="v %.17g %.17g %.17g")
        np.savetxt(out, f + 1, fmt="f %d %d %d")


def default_binary() -> Path:
    if os.environ.get("MESHLAM_BIN"):
        return Path(os.environ["MESHLAM_BIN"])
    target = Path(os.environ.get("CARGO_TARGET_DIR") or REPO / "target")
    if not target.is_absolute():
        target = REPO / target
    return target / "release" / "meshlam"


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
    return {"repeat": repeat, "median_seconds": statistics.median(times), "min_seconds": min(times)}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--sizes", default="10k,100k,1m", help="comma-separated subset of " + ",".join(SIZES))
    ap.add_argument("--repeat", type=int, help="timed repetitions per size (default 20 / 10 / 5)")
    ap.add_argument("--meshlam", type=Path, default=None, help="our binary (default: see above)")
    ap.add_argument("--json", type=Path, help="also write the results as JSON here")
    args = ap.parse_args()
    binary = args.meshlam or default_binary()
    if not binary.is_file():
        print(f"build_vs_openmesh: no binary at {binary}; run `cargo build --release -p netbridge --bin meshlam`",
              file=sys.stderr)
        return 2
    labels = [s.strip().lower() for s in args.sizes.split(",") if s.strip()]
    unknown = [s for s in labels if s not in SIZES]
    if unknown:
        print(f"build_vs_openmesh: unknown sizes {unknown}; choose from {list(SIZES)}", file=sys.stderr)
        return 2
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
            ratio = theirs["median_seconds"] / ours["median_seconds"] if ours["median_seconds"] > 0 else float("inf")
            rows.append({"size": label, "vertices": len(v), "faces": len(f), "repeat": repeat, "ours": ours,
                         "openmesh": theirs, "ratio": ratio})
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
