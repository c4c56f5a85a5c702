#!/usr/bin/env python3
"""Robust skin-weight transfer oracle: the algorithm of Abdrashitov et al. 2023 computed with
libigl on small cases built in code, one JSON file per case. tests/tests/oracle_transfer.rs runs
rig::transfer on the same inputs and compares.

Usage (inside the repo-root .venv, see setup_venv.sh):
    transfer_oracle.py [--out DIR]     write NAME.json (default tests/fixtures/transfer)
    transfer_oracle.py --check DIR     regenerate into a temp dir and compare with DIR

The algorithm, as libigl computes it here:
  * normals: igl.per_vertex_normals (angle weighting) on both meshes;
  * match: igl.point_mesh_squared_distance from every target vertex to the source, then
    igl.barycentric_coordinates of the closest point; matched when the distance is at most
    0.05 x the target's bounding-box diagonal and the target normal is within 30 degrees of the
    barycentric interpolation of the source normals;
  * values at matched vertices: barycentric interpolation of the source weights;
  * a connected component (igl.vertex_components) with no matched vertex: the same
    interpolation at every vertex (nearest values);
  * inpainting: Q = -L + L M^-1 L with L = igl.cotmatrix, M = igl.massmatrix (Voronoi),
    igl.min_quad_with_fixed(Q, 0, known, known values) with every vertex outside the inpainted
    set known;
  * weights clamped to >= 0 and renormalised.

Schema of NAME.json:
    name, description
    source_positions (N x 3), source_faces (M x 3), source_weights (N x K)
    target_positions, target_faces
    max_distance                     the threshold used
    matched                          N_t booleans
    weights                          N_t x K, the transferred weights
    margins {distance, angle_deg}    the smallest distance of any target vertex from the two
                                     thresholds (so the cases stay far from knife edges)
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import tempfile
from pathlib import Path

import igl
import numpy as np
import scipy.sparse as sp

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _fixtures import compare  # noqa: E402

HERE = Path(__file__).resolve().parent
REPO = HERE.parent.parent
DEFAULT_OUT = REPO / "tests" / "fixtures" / "transfer"

DISTANCE_RATIO = 0.05
ANGLE_DEG = 30.0


def icosphere(level: int, radius: float = 1.0):
    t = (1.0 + math.sqrt(5.0)) / 2.0
    v = [[-1, t, 0], [1, t, 0], [-1, -t, 0], [1, -t, 0], [0, -1, t], [0, 1, t], [0, -1, -t],
         [0, 1, -t], [t, 0, -1], [t, 0, 1], [-t, 0, -1], [-t, 0, 1]]
    f = [[0, 11, 5], [0, 5, 1], [0, 1, 7], [0, 7, 10], [0, 10, 11], [1, 5, 9], [5, 11, 4],
         [11, 10, 2], [10, 7, 6], [7, 1, 8], [3, 9, 4], [3, 4, 2], [3, 2, 6], [3, 6, 8],
         [3, 8, 9], [4, 9, 5], [2, 4, 11], [6, 2, 10], [8, 6, 7], [9, 8, 1]]
    v = [np.array(p, float) / np.linalg.norm(p) for p in v]
    for _ in range(level):
        cache = {}
        nf = []

        def mid(a, b):
            key = (min(a, b), max(a, b))
            if key not in cache:
                m = v[a] + v[b]
                v.append(m / np.linalg.norm(m))
                cache[key] = len(v) - 1
            return cache[key]

        for a, b, c in f:
            ab, bc, ca = mid(a, b), mid(b, c), mid(c, a)
            nf += [[a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca]]
        f = nf
    return radius * np.array(v), np.array(f, dtype=np.int64)


def grid(nx: int, ny: int, size: float = 1.0):
    xs = np.linspace(0.0, size, nx + 1)
    ys = np.linspace(0.0, size, ny + 1)
    v = np.array([[x, y, 0.0] for y in ys for x in xs])
    f = []
    for j in range(ny):
        for i in range(nx):
            a = j * (nx + 1) + i
            b, c, d = a + 1, a + nx + 1, a + nx + 2
            f += [[a, b, d], [a, d, c]]
    return v, np.array(f, dtype=np.int64)


def smooth_weights(v: np.ndarray, anchors: np.ndarray, sharpness: float) -> np.ndarray:
    d2 = ((v[:, None, :] - anchors[None, :, :]) ** 2).sum(-1)
    w = np.exp(-sharpness * d2)
    return w / w.sum(1, keepdims=True)


def cases():
    rng = np.random.default_rng(20261220)
    out = []
    # 1. A sphere onto a finer, slightly larger sphere with a cap pushed far out (unmatched by
    #    distance) and a small closed component far away (no matched vertex: nearest values).
    sv, sf = icosphere(2)
    anchors = np.array([[0.0, 1.0, 0.0], [1.0, -0.3, 0.2], [-0.8, -0.4, -0.5]])
    sw = smooth_weights(sv, anchors, 2.0)
    tv, tf = icosphere(3, 1.01)
    cap = tv[:, 1] > 0.8
    tv = tv.copy()
    tv[cap] *= 1.35
    ov, of = icosphere(0, 0.2)
    ov = ov + np.array([3.0, 0.0, 0.0])
    tv2 = np.vstack([tv, ov])
    tf2 = np.vstack([tf, of + len(tv)])
    out.append(("sphere_cap_island", "icosphere 2 -> icosphere 3 with a pushed cap and an island",
                sv, sf, sw, tv2, tf2))
    # 2. A grid onto a finer, jittered grid with a steep ridge along its middle: the ridge's
    #    flanks (45 degrees) are close in distance but unmatched by the normal test.
    sv, sf = grid(10, 10)
    sw = smooth_weights(sv, np.array([[0.0, 0.0, 0.0], [1.0, 0.2, 0.0], [0.3, 1.0, 0.0]]), 3.0)
    tv, tf = grid(17, 15)
    tv = tv + np.c_[rng.uniform(-0.004, 0.004, (len(tv), 2)), np.zeros(len(tv))]
    tv[:, 2] = np.maximum(0.0, 0.1 - np.abs(tv[:, 0] - 0.5))
    out.append(("grid_ridge", "grid 10 -> jittered grid 17 x 15 with a 45-degree ridge",
                sv, sf, sw, tv, tf))
    return out


def record(name, desc, sv, sf, sw, tv, tf):
    sn = igl.per_vertex_normals(sv, sf, igl.PER_VERTEX_NORMALS_WEIGHTING_TYPE_ANGLE)
    tn = igl.per_vertex_normals(tv, tf, igl.PER_VERTEX_NORMALS_WEIGHTING_TYPE_ANGLE)
    sqr_d, fid, c = igl.point_mesh_squared_distance(tv, sv, sf)
    fid = np.asarray(fid).ravel().astype(np.int64)
    tri = sf[fid]
    bary = igl.barycentric_coordinates(np.ascontiguousarray(c), sv[tri[:, 0]], sv[tri[:, 1]],
                                       sv[tri[:, 2]])
    diag = float(np.linalg.norm(tv.max(0) - tv.min(0)))
    max_distance = DISTANCE_RATIO * diag
    dist = np.sqrt(np.asarray(sqr_d).ravel())
    ni = (bary[:, :, None] * sn[tri]).sum(1)
    cosang = (ni * tn).sum(1) / (np.linalg.norm(ni, axis=1) * np.linalg.norm(tn, axis=1))
    angle = np.degrees(np.arccos(np.clip(cosang, -1.0, 1.0)))
    matched = (dist <= max_distance) & (angle <= ANGLE_DEG)
    interp = (bary[:, :, None] * sw[tri]).sum(1)
    comp = np.asarray(igl.vertex_components(tf)).ravel()
    has_match = np.zeros(comp.max() + 1, bool)
    has_match[comp[matched]] = True
    nearest = ~has_match[comp]
    known = matched | nearest
    L = igl.cotmatrix(tv, tf)
    M = igl.massmatrix(tv, tf, igl.MASSMATRIX_TYPE_VORONOI)
    Minv = sp.diags(1.0 / M.diagonal())
    Q = (-L + L @ Minv @ L).tocsc()
    w = interp.copy()
    kidx = np.flatnonzero(known).astype(np.int64)
    if (~known).any():
        k = sw.shape[1]
        z = igl.min_quad_with_fixed(Q, np.zeros((len(tv), k)), kidx,
                                    np.ascontiguousarray(interp[kidx]),
                                    sp.csc_matrix((0, len(tv))), np.zeros((0, k)), True)
        w = np.asarray(z)
        if w.shape != interp.shape or not np.isfinite(w).all():
            raise RuntimeError(f"{name}: min_quad_with_fixed failed")
    w = np.maximum(w, 0.0)
    w = w / w.sum(1, keepdims=True)
    return {
        "name": name,
        "description": desc,
        "source_positions": sv.tolist(),
        "source_faces": sf.tolist(),
        "source_weights": sw.tolist(),
        "target_positions": tv.tolist(),
        "target_faces": tf.tolist(),
        "max_distance": max_distance,
        "matched": matched.tolist(),
        "weights": w.tolist(),
        "margins": {
            "distance": float(np.abs(dist - max_distance).min()),
            "angle_deg": float(np.abs(angle - ANGLE_DEG).min()),
        },
        "counts": {
            "matched": int(matched.sum()),
            "inpainted": int((~known).sum()),
            "nearest": int(nearest.sum()),
        },
    }


def generate(out_dir: Path) -> list[str]:
    out_dir.mkdir(parents=True, exist_ok=True)
    names = []
    for name, desc, sv, sf, sw, tv, tf in cases():
        data = record(name, desc, sv, sf, sw, tv, tf)
        m = data["margins"]
        print(f"transfer_oracle: {name}: {data['counts']}, margins {m}")
        if m["distance"] < 1e-6 or m["angle_deg"] < 1e-3:
            raise RuntimeError(f"{name}: a target vertex sits on a threshold: {m}")
        (out_dir / f"{name}.json").write_text(json.dumps(data, separators=(",", ":")))
        names.append(name)
    return names


def check(committed: Path) -> int:
    with tempfile.TemporaryDirectory() as tmp:
        names = generate(Path(tmp))
        errors = []
        for name in names:
            old = json.loads((committed / f"{name}.json").read_text())
            new = json.loads((Path(tmp) / f"{name}.json").read_text())
            errors += compare(old, new, name, rel=1e-9, abs_tol=1e-12)
        for e in errors[:50]:
            print("drift:", e)
        print(f"transfer_oracle --check: {len(errors)} differences")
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
