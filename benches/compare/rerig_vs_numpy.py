#!/usr/bin/env python3
"""Times one refinement step on a rig: our `meshlam bench rerig` (clip per part, topology
correction, carry every channel through P, refit the regressor exactly) against the same step
done the way LAM and SOAP do it, in numpy, on the same model and offsets in the same run.

The peer's step (LAM's `FlameHeadSubdivided` and SOAP's refit, as their published code
works):
  * the same per-part clipping of the offsets (per axis; hair 0.08, neck 0.02, eyes and eyelids
    0, face 0.003) and the deformation;
  * every per-vertex channel packed into one array `[v_template, shapedirs, posedirs, weights,
    J_regressor columns]` and carried by one round of midpoint subdivision (every edge split, a
    new vertex the mean of its edge's two ends; LAM's release subdivides once);
  * the regressor refitted by SOAP's dense `np.linalg.lstsq(v_shaped.T, joints.T)` (reproduces
    the current joints only).
Not timed: loading the files, building the edge list's inputs. Timed: everything from the
clipping to the fitted regressor.

Models: the built-in head (`meshlam convert-model builtin`) and the same head with FLAME's 300 +
100 components (its own padded with uniform noise of 1 mm), both written as open-layout npz
files that both sides read. Offsets: a 5 cm hair-like field over the scalp, written to an .npy
that both sides read.

Ratios are numpy / ours (ours is faster when > 1); the goal is >= 10. A slow ratio is reported,
never a failure; the exit code is non-zero only on errors.

Usage (inside the repo-root .venv, see tests/oracles/setup_venv.sh):
    benches/compare/rerig_vs_numpy.py [--repeat N] [--meshlam PATH] [--json OUT]
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

from _common import default_binary, have_binary, ratio, timed

LIMITS = [(["scalp"], 0.08), (["neck", "boundary"], 0.02),
          (["left_eyeball", "right_eyeball", "eyelids"], 0.0)]
FACE_LIMIT = 0.003


def vertex_normals(v, f):
    fn = np.cross(v[f[:, 1]] - v[f[:, 0]], v[f[:, 2]] - v[f[:, 0]])
    n = np.zeros_like(v)
    for k in range(3):
        np.add.at(n, f[:, k], fn)
    return n / np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-300)


def hair_field(z, amplitude=0.05):
    """Along the normals of the scalp, fading in over its lowest 30 %, half the amplitude at the
    front growing to the full amplitude at the back (rig::synthetic::hair_offsets without its
    fade at the scalp's border; both sides read the same .npy)."""
    v, f = z["v_template"], z["f"].astype(np.int64)
    s = z["region_scalp"]
    n = vertex_normals(v, f)
    y, zz = v[s, 1], v[s, 2]
    t = np.clip((y - y.min()) / (0.3 * (y.max() - y.min())), 0, 1)
    back = np.clip((zz.max() - zz) / (zz.max() - zz.min()), 0, 1)
    d = np.zeros_like(v)
    d[s] = (amplitude * t * t * (3 - 2 * t) * (0.5 + 0.5 * back))[:, None] * n[s]
    return d


def limits_per_vertex(z):
    n = z["v_template"].shape[0]
    lim = np.full(n, FACE_LIMIT)
    seen = np.zeros(n, bool)
    for regions, limit in LIMITS:
        for r in regions:
            key = f"region_{r}"
            if key in z:
                idx = z[key]
                lim[idx] = np.where(seen[idx], np.minimum(lim[idx], limit), limit)
                seen[idx] = True
    return lim


def peer_step(m, d, lim):
    """LAM / SOAP: clip, deform, pack, one midpoint subdivision, unpack, dense lstsq."""
    d = np.clip(d, -lim[:, None], lim[:, None])
    v = m["v_template"] + d
    n = v.shape[0]
    sd, pd = m["shapedirs"].reshape(n, -1), m["posedirs"].reshape(n, -1)
    w, jr = m["weights"], m["J_regressor"]
    packed = np.concatenate([v, sd, pd, w, jr.T], axis=1)
    f = m["f"]
    e = np.sort(np.concatenate([f[:, [0, 1]], f[:, [1, 2]], f[:, [2, 0]]]), axis=1)
    edges, inverse = np.unique(e, axis=0, return_inverse=True)
    mids = 0.5 * (packed[edges[:, 0]] + packed[edges[:, 1]])
    up = np.concatenate([packed, mids])
    nf = len(f)
    mid = n + inverse.reshape(3, nf).T  # mid of edges (0 1), (1 2), (2 0)
    faces = np.concatenate([
        np.stack([f[:, 0], mid[:, 0], mid[:, 2]], 1), np.stack([f[:, 1], mid[:, 1], mid[:, 0]], 1),
        np.stack([f[:, 2], mid[:, 2], mid[:, 1]], 1), mid])
    k = w.shape[1]
    v_up = up[:, :3]
    joints = jr @ v
    sol = np.linalg.lstsq(v_up.T, joints.T, rcond=None)[0]
    return {"v_template": v_up, "faces": faces, "J_regressor": sol.T,
            "shapedirs": up[:, 3:3 + sd.shape[1]], "weights": up[:, 3 + sd.shape[1] + pd.shape[1]:][:, :k]}


def flame_size(z, rng):
    out = dict(z)
    n = z["v_template"].shape[0]
    s, e = int(z["meshlam_n_shape"]), int(z["meshlam_n_expression"])
    sd = z["shapedirs"]
    out["shapedirs"] = np.concatenate([sd[:, :, :s], rng.uniform(-1e-3, 1e-3, (n, 3, 300 - s)),
                                       sd[:, :, 300:300 + e], rng.uniform(-1e-3, 1e-3, (n, 3, 100 - e))], 2)
    out["meshlam_n_shape"] = np.int64(300)
    out["meshlam_expression_offset"] = np.int64(300)
    out["meshlam_n_expression"] = np.int64(100)
    return out


def ours(binary, model, offsets, repeat):
    r = subprocess.run([str(binary), "bench", "rerig", str(model), "--offsets", str(offsets),
                        "--repeat", str(repeat)], capture_output=True, text=True)
    if r.returncode != 0:
        raise RuntimeError(r.stderr.strip())
    return json.loads(r.stdout)


def rerig_vertices(binary, model, offsets, tmp):
    out = tmp / "rig.npz"
    r = subprocess.run([str(binary), "rerig", str(model), "--offsets", str(offsets), "--out", str(out),
                        "--json"], capture_output=True, text=True)
    if r.returncode != 0:
        raise RuntimeError(r.stderr.strip())
    rep = json.loads(r.stdout)
    return rep["vertices_out"], rep["regressor_max_residual"], rep["steps"][0]["seconds"]


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--meshlam", type=Path)
    ap.add_argument("--json", type=Path)
    a = ap.parse_args()
    binary = a.meshlam or default_binary()
    if not have_binary(binary, "rerig_vs_numpy"):
        return 1
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        conv = tmp / "builtin.npz"
        r = subprocess.run([str(binary), "convert-model", "builtin", str(conv)], capture_output=True, text=True)
        if r.returncode != 0:
            print(r.stderr, file=sys.stderr)
            return 1
        z = dict(np.load(conv))
        models = [("builtin head (24 + 15 components)", conv, z)]
        big = flame_size(z, np.random.default_rng(1))
        big_path = tmp / "flame_size.npz"
        np.savez(big_path, **big)
        models.append(("FLAME-size head (300 + 100 components)", big_path, big))
        offsets = tmp / "hair.npy"
        d = hair_field(z)
        np.save(offsets, d)
        lim = limits_per_vertex(z)
        for label, path, m in models:
            mm = {k: np.asarray(m[k]) for k in ["v_template", "f", "shapedirs", "posedirs", "weights", "J_regressor"]}
            mm["f"] = mm["f"].astype(np.int64)
            peer = timed(lambda: peer_step(mm, d, lim), a.repeat)
            up = peer_step(mm, d, lim)
            mine = ours(binary, path, offsets, a.repeat)
            n_out, residual, phases = rerig_vertices(binary, path, offsets, tmp)
            row = {
                "model": label,
                "numpy_median_seconds": peer["median_seconds"],
                "ours_median_seconds": mine["median_seconds"],
                "ratio": ratio(peer["median_seconds"], mine["median_seconds"]),
                "numpy_vertices_out": int(up["v_template"].shape[0]),
                "ours_vertices_out": n_out,
                "ours_regressor_residual_m": residual,
                "ours_phase_seconds": phases,
            }
            rows.append(row)
            print(f"{label}: numpy (LAM/SOAP way) {peer['median_seconds'] * 1e3:.1f} ms, "
                  f"{row['numpy_vertices_out']} vertices; ours {mine['median_seconds'] * 1e3:.1f} ms, "
                  f"{n_out} vertices, regressor residual {residual:.1e} m; ratio {row['ratio']:.2f}x (goal >= 10)")
            print("    ours per phase (s): " + ", ".join(f"{k} {v:.4f}" for k, v in phases.items()))
    if a.json:
        a.json.write_text(json.dumps(rows, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
