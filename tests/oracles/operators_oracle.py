#!/usr/bin/env python3
"""Operators oracle: builds a small corpus of meshes in code and records what libigl computes
on each (cotangent Laplacian, intrinsic-Delaunay cotangent Laplacian, mass matrices, normals,
double areas, internal angles, Gaussian curvature, closest points), one JSON file per mesh.
tests/tests/oracle_operators.rs compares meshcore::ops / meshcore::spatial against them.

Usage (inside the repo-root .venv, see setup_venv.sh):
    operators_oracle.py [--out DIR]     write NAME.json (default tests/fixtures/operators)
    operators_oracle.py --check DIR     regenerate into a temp dir and compare with DIR

The FLAME template is added when the environment variable FLAME_TEMPLATE_OBJ names its OBJ,
but only into a directory other than the committed fixtures (it is licensed data; its
derived numbers are not committed either).

Schema of NAME.json:
    name, description
    positions            N x 3 floats, faces M x 3 (0-based)
    cotmatrix            {"rows", "cols", "vals"} COO of igl.cotmatrix (explicit zeros kept)
    intrinsic_cotmatrix  same for igl.intrinsic_delaunay_cotmatrix (null if it failed)
    mass_barycentric, mass_voronoi   diagonals of igl.massmatrix
    doublearea, internal_angles (M x 3), gaussian_curvature
    face_normals (M x 3), vertex_normals_{uniform,area,angle} (N x 3)
    queries (Q x 3), closest_sqr_distance, closest_face, closest_point (Q x 3)
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import tempfile
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _fixtures import compare, numbers_close, read_obj  # noqa: E402

HERE = Path(__file__).resolve().parent
REPO = HERE.parent.parent
DEFAULT_OUT = REPO / "tests" / "fixtures" / "operators"


# ----------------------------------------------------------------------------------------------
# Corpus


def tetrahedron():
    v = np.array([[1, 1, 1], [1, -1, -1], [-1, 1, -1], [-1, -1, 1]], dtype=float)
    f = np.array([[0, 1, 2], [0, 2, 3], [0, 3, 1], [1, 3, 2]])
    return v, f


def icosphere(level):
    t = (1.0 + math.sqrt(5.0)) / 2.0
    v = [[-1, t, 0], [1, t, 0], [-1, -t, 0], [1, -t, 0], [0, -1, t], [0, 1, t], [0, -1, -t],
         [0, 1, -t], [t, 0, -1], [t, 0, 1], [-t, 0, -1], [-t, 0, 1]]
    f = [[0, 11, 5], [0, 5, 1], [0, 1, 7], [0, 7, 10], [0, 10, 11], [1, 5, 9], [5, 11, 4],
         [11, 10, 2], [10, 7, 6], [7, 1, 8], [3, 9, 4], [3, 4, 2], [3, 2, 6], [3, 6, 8],
         [3, 8, 9], [4, 9, 5], [2, 4, 11], [6, 2, 10], [8, 6, 7], [9, 8, 1]]
    v = [list(np.array(p, dtype=float) / np.linalg.norm(p)) for p in v]
    for _ in range(level):
        mid = {}
        nf = []

        def m(a, b):
            key = (min(a, b), max(a, b))
            if key not in mid:
                p = np.array(v[a]) + np.array(v[b])
                v.append(list(p / np.linalg.norm(p)))
                mid[key] = len(v) - 1
            return mid[key]

        for a, b, c in f:
            ab, bc, ca = m(a, b), m(b, c), m(c, a)
            nf += [[a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca]]
        f = nf
    return np.array(v, dtype=float), np.array(f)


def grid(nx, ny, jitter, rng, sx=1.0, sy=1.0, z_wave=0.0):
    xs, ys = np.meshgrid(np.linspace(0, 1, nx + 1), np.linspace(0, 1, ny + 1), indexing="ij")
    v = np.stack([xs.ravel() * sx, ys.ravel() * sy, np.zeros(xs.size)], axis=1)
    if jitter:
        interior = (xs.ravel() > 0) & (xs.ravel() < 1) & (ys.ravel() > 0) & (ys.ravel() < 1)
        v[interior, :2] += rng.uniform(-jitter, jitter, size=(interior.sum(), 2)) * [sx / nx, sy / ny]
    if z_wave:
        v[:, 2] = z_wave * np.sin(3 * v[:, 0]) * np.cos(2 * v[:, 1])
    f = []
    for i in range(nx):
        for j in range(ny):
            a = i * (ny + 1) + j
            b, c, d = a + ny + 1, a + 1, a + ny + 2
            f += [[a, b, c], [c, b, d]]
    return v, np.array(f)


def obtuse_fan():
    # A vertex surrounded by obtuse triangles (an open fan with a flat, wide rim).
    n = 7
    rim = [[math.cos(2 * math.pi * k / n), 0.35 * math.sin(2 * math.pi * k / n), 0.0] for k in range(n)]
    v = np.array([[0.05, 0.02, 0.1]] + rim)
    f = np.array([[0, 1 + k, 1 + (k + 1) % n] for k in range(n)])
    return v, f


def corpus(rng):
    meshes = []
    v, f = tetrahedron()
    meshes.append(("tetrahedron", "regular tetrahedron", v, f))
    for lvl in range(3):
        v, f = icosphere(lvl)
        meshes.append((f"icosphere{lvl}", f"unit icosphere, {lvl} subdivisions", v, f))
    v, f = grid(6, 5, 0.0, rng)
    meshes.append(("grid_right", "open grid of right triangles (explicit zero entries)", v, f))
    v, f = grid(7, 6, 0.3, rng, z_wave=0.2)
    meshes.append(("grid_jitter", "open jittered wavy grid", v, f))
    v = np.array([[0.0, 0.0, 0.0], [4.0, 0.0, 0.0], [2.0, 0.5, 0.0]])
    meshes.append(("obtuse_triangle", "one obtuse triangle of area 1", v, np.array([[0, 1, 2]])))
    v, f = obtuse_fan()
    meshes.append(("obtuse_fan", "fan of obtuse triangles", v, f))
    v, f = grid(5, 4, 0.2, rng, sx=1.0, sy=0.01)
    meshes.append(("skinny_grid", "grid squashed 100x: skinny triangles", v, f))
    v = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.5, 1e-4, 0.0], [0.5, -0.8, 0.1]])
    meshes.append(("needle", "a needle triangle next to a fat one", v, np.array([[0, 1, 2], [1, 0, 3]])))
    va, fa = tetrahedron()
    vb, fb = icosphere(1)
    vc, fc = grid(3, 3, 0.25, rng)
    v = np.concatenate([va, vb * 0.7 + [3.0, 0.0, 0.0], vc + [0.0, 3.0, 0.0], [[9.0, 9.0, 9.0]]])
    f = np.concatenate([fa, fb + len(va), fc + len(va) + len(vb)])
    meshes.append(("multi_component", "tetrahedron + icosphere + grid + one unreferenced vertex", v, f))
    return meshes


# ----------------------------------------------------------------------------------------------
# Oracle


def finite_or_none(x):
    """JSON has no NaN: non-finite numbers are written as null (the Rust test reads NaN)."""
    if isinstance(x, float):
        return x if math.isfinite(x) else None
    if isinstance(x, list):
        return [finite_or_none(y) for y in x]
    if isinstance(x, dict):
        return {k: finite_or_none(y) for k, y in x.items()}
    return x


def coo(m):
    m = m.tocoo()
    order = np.lexsort((m.col, m.row))
    return {"rows": m.row[order].tolist(), "cols": m.col[order].tolist(), "vals": m.data[order].tolist()}


def queries_for(v, rng, n=40):
    lo, hi = v.min(0), v.max(0)
    pad = 0.3 * (hi - lo).max() + 1e-3
    return rng.uniform(lo - pad, hi + pad, size=(n, 3))


def record(name, description, v, f, rng):
    import igl

    v = np.ascontiguousarray(v, dtype=np.float64)
    f = np.ascontiguousarray(f, dtype=np.int64)
    out = {"name": name, "description": description, "positions": v.tolist(), "faces": f.tolist()}
    out["cotmatrix"] = coo(igl.cotmatrix(v, f))
    try:
        out["intrinsic_cotmatrix"] = coo(igl.intrinsic_delaunay_cotmatrix(v, f)[0])
    except Exception as e:  # noqa: BLE001 (recorded, the test skips it)
        print(f"{name}: intrinsic_delaunay_cotmatrix failed: {e}", file=sys.stderr)
        out["intrinsic_cotmatrix"] = None
    out["mass_barycentric"] = igl.massmatrix(v, f, igl.MASSMATRIX_TYPE_BARYCENTRIC).diagonal().tolist()
    out["mass_voronoi"] = igl.massmatrix(v, f, igl.MASSMATRIX_TYPE_VORONOI).diagonal().tolist()
    out["doublearea"] = igl.doublearea(v, f).tolist()
    out["internal_angles"] = igl.internal_angles(v, f).tolist()
    out["gaussian_curvature"] = igl.gaussian_curvature(v, f).tolist()
    out["face_normals"] = igl.per_face_normals(v, f, np.zeros(3)).tolist()
    for key, w in [("uniform", igl.PER_VERTEX_NORMALS_WEIGHTING_TYPE_UNIFORM),
                   ("area", igl.PER_VERTEX_NORMALS_WEIGHTING_TYPE_AREA),
                   ("angle", igl.PER_VERTEX_NORMALS_WEIGHTING_TYPE_ANGLE)]:
        out[f"vertex_normals_{key}"] = igl.per_vertex_normals(v, f, w).tolist()
    q = queries_for(v, rng)
    sqr_d, fid, c = igl.point_mesh_squared_distance(q, v, f)
    out["queries"] = q.tolist()
    out["closest_sqr_distance"] = np.asarray(sqr_d).ravel().tolist()
    out["closest_face"] = np.asarray(fid).ravel().astype(int).tolist()
    out["closest_point"] = np.asarray(c).tolist()
    return out


def generate(out_dir: Path) -> list[str]:
    out_dir.mkdir(parents=True, exist_ok=True)
    rng = np.random.default_rng(20261215)
    items = corpus(rng)
    flame = os.environ.get("FLAME_TEMPLATE_OBJ")
    if flame:
        if out_dir.resolve() == DEFAULT_OUT.resolve():
            print("FLAME_TEMPLATE_OBJ set, but not writing licensed-data results into the committed fixtures")
        elif Path(flame).is_file():
            v, f = read_obj(Path(flame))
            items.append(("flame_template", "FLAME head template (from FLAME_TEMPLATE_OBJ)", v, f))
    names = []
    for name, desc, v, f in items:
        data = record(name, desc, v, f, rng)
        text = json.dumps(finite_or_none(data), separators=(",", ":"), allow_nan=False)
        (out_dir / f"{name}.json").write_text(text)
        names.append(name)
    print(f"operators_oracle: wrote {len(names)} meshes to {out_dir}")
    return names


def check(committed: Path) -> int:
    with tempfile.TemporaryDirectory() as tmp:
        names = generate(Path(tmp))
        errors = []
        for name in names:
            have = committed / f"{name}.json"
            if not have.exists():
                print(f"operators_oracle: {name}: not among the committed fixtures (skipped)")
                continue
            old = json.loads(have.read_text())
            new = json.loads((Path(tmp) / f"{name}.json").read_text())
            # A query whose closest point is shared by several faces (a vertex or an edge) may
            # get any of them: a different face with the same closest point is not a drift.
            for i, (fo, fn) in enumerate(zip(old["closest_face"], new["closest_face"])):
                same_point = all(
                    numbers_close(x, y, rel=1e-12, abs_tol=1e-12)
                    for x, y in zip(old["closest_point"][i], new["closest_point"][i])
                )
                if fo != fn and same_point:
                    new["closest_face"][i] = fo
            # Values here are of order 1: a zero that comes out as 1e-17 on another CPU's SIMD
            # path is the same zero.
            errors += compare(old, new, name, rel=1e-12, abs_tol=1e-15)
        for e in errors[:50]:
            print("drift:", e)
        print(f"operators_oracle --check: {len(errors)} differences")
        return 1 if errors else 0


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", type=Path, default=DEFAULT_OUT)
    ap.add_argument("--check", type=Path)
    a = ap.parse_args()
    if a.check:
        return check(a.check)
    generate(a.out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
