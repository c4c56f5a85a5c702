#!/usr/bin/env python3
"""Times meshcore's operators against libigl on the same input, in the same run:

    cotan   igl.cotmatrix(V, F)                            vs `meshlam bench cotan MESH`
    mass    igl.massmatrix(V, F, MASSMATRIX_TYPE_VORONOI)  vs `meshlam bench mass MESH`
    closest igl.point_mesh_squared_distance(P, V, F)       vs `meshlam bench closest MESH --queries P.npy`
            (tree build included on both sides)

The mesh is a closed bumpy torus of about 1M faces (--faces), generated with numpy and written
as OBJ to a temporary directory; P holds 100K query points (--queries) in its padded bounding
box. Both sides parse nothing inside the timed region. Each configuration runs once per thread
count (--threads, default 1,2): ours with RAYON_NUM_THREADS=t, libigl in a child interpreter
with IGL_NUM_THREADS=t and OMP_NUM_THREADS=t. The table gives both medians and the ratio
libigl / ours (ours is faster when > 1); "cotan+mass" is the sum of the two medians. A slow
ratio is reported, never a failure: the exit code is non-zero only on errors.

Usage (inside the repo-root .venv, see tests/oracles/setup_venv.sh):
    benches/compare/operators_vs_libigl.py [--faces N] [--queries Q] [--repeat R] [--threads 1,2]
                                            [--meshlam PATH] [--json OUT]
The binary defaults to $MESHLAM_BIN, else target/release/meshlam under $CARGO_TARGET_DIR or the
repo root (build it with `cargo build --release -p netbridge --bin meshlam`).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

from _common import default_binary, timed, torus_faces, write_obj


def bumpy_torus(faces: int) -> tuple[np.ndarray, np.ndarray]:
    """A closed torus with n x m quads (2 n m ~ faces triangles) and a radial bump pattern."""
    m = max(3, int(round(math.sqrt(faces / 4))))
    n = max(3, int(round(faces / (2 * m))))
    u = 2 * np.pi * np.arange(n) / n
    w = 2 * np.pi * np.arange(m) / m
    uu, ww = np.meshgrid(u, w, indexing="ij")
    r_tube = 0.3 * (1 + 0.15 * np.sin(7 * uu) * np.cos(5 * ww))
    r = 1 + r_tube * np.cos(ww)
    v = np.stack([r * np.cos(uu), r * np.sin(uu), r_tube * np.sin(ww)], axis=-1).reshape(-1, 3)
    return v, torus_faces(n, m)


def ours(meshlam: Path, args: list[str], threads: int) -> float:
    env = dict(os.environ, RAYON_NUM_THREADS=str(threads))
    out = subprocess.run([str(meshlam), "bench", *args], env=env, check=True, capture_output=True, text=True)
    return float(json.loads(out.stdout.strip().splitlines()[-1])["median_seconds"])


def igl_worker(data: Path, repeat: int) -> None:
    """Child mode: times libigl on the saved arrays and prints JSON medians."""
    import igl

    z = np.load(data)
    v, f, p = z["v"], z["f"], z["p"]
    ops = {
        "cotan": lambda: igl.cotmatrix(v, f),
        "mass": lambda: igl.massmatrix(v, f, igl.MASSMATRIX_TYPE_VORONOI),
        "closest": lambda: igl.point_mesh_squared_distance(p, v, f),
    }
    res = {}
    for name, fn in ops.items():
        res[name] = timed(fn, repeat)["median_seconds"]
    print(json.dumps(res))


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--faces", type=int, default=1_000_000)
    ap.add_argument("--queries", type=int, default=100_000)
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--threads", default="1,2")
    ap.add_argument("--meshlam")
    ap.add_argument("--json", type=Path)
    ap.add_argument("--igl-worker", type=Path, help=argparse.SUPPRESS)
    a = ap.parse_args()
    if a.igl_worker:
        igl_worker(a.igl_worker, a.repeat)
        return 0
    meshlam = Path(a.meshlam) if a.meshlam else default_binary()
    if not meshlam.is_file():
        print(f"operators_vs_libigl: no meshlam binary at {meshlam}", file=sys.stderr)
        return 2
    v, f = bumpy_torus(a.faces)
    rng = np.random.default_rng(7)
    lo, hi = v.min(0), v.max(0)
    pad = 0.1 * (hi - lo)
    p = rng.uniform(lo - pad, hi + pad, size=(a.queries, 3))
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        obj, npy, data = tmp / "mesh.obj", tmp / "queries.npy", tmp / "data.npz"
        write_obj(obj, v, f)
        np.save(npy, p)
        np.savez(data, v=v, f=f, p=p)
        print(f"mesh: {len(v)} vertices, {len(f)} faces; {len(p)} queries; repeat {a.repeat}")
        for t in [int(x) for x in a.threads.split(",")]:
            env = dict(os.environ, IGL_NUM_THREADS=str(t), OMP_NUM_THREADS=str(t))
            out = subprocess.run([sys.executable, __file__, "--igl-worker", str(data), "--repeat", str(a.repeat)],
                                 env=env, check=True, capture_output=True, text=True)
            igl_t = json.loads(out.stdout.strip().splitlines()[-1])
            our_t = {
                "cotan": ours(meshlam, ["cotan", str(obj), "--repeat", str(a.repeat)], t),
                "mass": ours(meshlam, ["mass", str(obj), "--repeat", str(a.repeat)], t),
                "closest": ours(meshlam, ["closest", str(obj), "--queries", str(npy), "--repeat", str(a.repeat)], t),
            }
            our_t["cotan+mass"] = our_t["cotan"] + our_t["mass"]
            igl_t["cotan+mass"] = igl_t["cotan"] + igl_t["mass"]
            for op in ["cotan", "mass", "cotan+mass", "closest"]:
                rows.append({"op": op, "threads": t, "ours_s": our_t[op], "libigl_s": igl_t[op],
                             "ratio": igl_t[op] / our_t[op]})
    print(f"{'op':<12}{'threads':>8}{'ours (s)':>12}{'libigl (s)':>12}{'libigl/ours':>13}")
    for r in rows:
        print(f"{r['op']:<12}{r['threads']:>8}{r['ours_s']:>12.4f}{r['libigl_s']:>12.4f}{r['ratio']:>13.2f}")
    if a.json:
        a.json.write_text(json.dumps(rows, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
