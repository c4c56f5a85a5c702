#!/usr/bin/env python3
"""Isotropic remeshing: our `meshlam remesh` / `meshlam bench remesh` against pymeshlab's
`meshing_isotropic_explicit_remeshing` with the same target length (absolute, given as
`pymeshlab.PureValue(L)`) and the same iterations, on the same inputs, in the same run.

Timing: closed tori of about 10K, 100K and 1M faces (as in build_vs_openmesh.py), L = their mean
edge length, both with feature angle 30 (pymeshlab's default, see below). Ours is `meshlam bench remesh MESH --target-edge L --iterations K --repeat N` (the
OBJ is imported once, one warm-up run, then the median of N timed runs of isotropic_remesh
only). pymeshlab: the mesh is loaded once as a `pymeshlab.Mesh`; each of N timed runs gets a
fresh MeshSet with that mesh added outside the timer, and only the filter call is timed. The
table prints both medians, the ratio pymeshlab / ours (the target: >= 2 at 100K and 1M)
and the seconds per million input faces (linear growth = a flat column).

Quality: on an icosphere (pymeshlab's `create_sphere(subdiv=5)`, 20480 faces, L = 1.5 x its mean
edge length), a noisy scan-like blob (the same sphere stretched, with smooth bumps and Gaussian
per-vertex noise of 0.1 mean edge lengths, L = 1.5 x its mean edge length; environment variables
REMESH_NOISE and REMESH_NOISY_L change the two factors) and, when FLAME_TEMPLATE_OBJ is set,
the FLAME template (L = its mean edge length), both remeshers run with the same L and K and the same
feature angle, in two configurations (column `feat`):
- `30`: feature edges above 30 degrees of dihedral angle are kept. 30 is pymeshlab's default
  `featuredeg` (`pymeshlab.print_filter_parameter_list('meshing_isotropic_explicit_remeshing')`
  lists `featuredeg : float = 30`); it is passed explicitly, and ours runs with
  `--feature-angle 30`;
- `off`: no feature edges: pymeshlab with `featuredeg=180` (no dihedral angle exceeds 180), ours
  without `--feature-angle`.
pymeshlab otherwise keeps its defaults (`checksurfdist` on with `maxsurfdist` 1 % of the bounding-box
diagonal; ours refuses moves that leave the surface by more than 0.1 L, its default).
For both outputs the script computes, in the same way:
- band: the fraction of (unique) edges with length in [4/5 L, 4/3 L] (higher is better);
- min angle: the smallest triangle angle in degrees (higher is better);
- Hausdorff: the symmetric Hausdorff distance to the input, from libigl's exact point-to-mesh
  distances of each mesh's vertices, edge midpoints and face centroids to the other mesh
  (lower is better), relative to the input's bounding-box diagonal.
With --check-quality the exit code is 1 when ours is worse than pymeshlab's on any measure of any
mesh (the CI oracle check); otherwise a worse result is reported, never a failure.

Usage (inside the repo-root .venv, see tests/oracles/setup_venv.sh):
    benches/compare/remesh_vs_pymeshlab.py [--meshlam PATH] [--sizes 10k,100k,1m] [--iterations K]
        [--repeat N] [--no-timing] [--no-quality] [--check-quality] [--json OUT]
The binary defaults to $MESHLAM_BIN, else target/release/meshlam under $CARGO_TARGET_DIR or the
repo root (build it with `cargo build --release -p netbridge --bin meshlam`).
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from _common import SIZES, binary_and_sizes, ratio, read_obj, stats, torus, write_obj

PROG = "remesh_vs_pymeshlab"
DEFAULT_REPEAT = {"10k": 5, "100k": 3, "1m": 1}
# The noisy blob: per-vertex Gaussian noise of NOISE mean edge lengths, remeshed at NOISY_L times
# its mean edge length (a scan is usually remeshed coarser than it was captured).
NOISE = float(os.environ.get("REMESH_NOISE", "0.1"))
NOISY_L = float(os.environ.get("REMESH_NOISY_L", "1.5"))


def sphere() -> tuple[np.ndarray, np.ndarray]:
    import pymeshlab

    ms = pymeshlab.MeshSet()
    ms.create_sphere(subdiv=5)
    m = ms.current_mesh()
    return np.array(m.vertex_matrix(), dtype=np.float64), np.array(m.face_matrix(), dtype=np.int64)


def noisy_blob() -> tuple[np.ndarray, np.ndarray]:
    """A scan-like surface: the sphere stretched, with smooth bumps and per-vertex noise."""
    v, f = sphere()
    rng = np.random.default_rng(4)
    x, y, z = v.T
    bumps = 0.08 * np.sin(3 * x + 1) * np.cos(2 * y) + 0.05 * np.sin(5 * z + 2 * x)
    v = v * (1 + bumps)[:, None] * np.array([1.4, 1.0, 0.8])
    noise = rng.normal(size=v.shape) * NOISE * mean_edge(v, f)
    return v + noise, f


def unique_edges(f: np.ndarray) -> np.ndarray:
    e = np.concatenate([f[:, [0, 1]], f[:, [1, 2]], f[:, [2, 0]]])
    return np.unique(np.sort(e, axis=1), axis=0)


def mean_edge(v: np.ndarray, f: np.ndarray) -> float:
    e = unique_edges(f)
    return float(np.linalg.norm(v[e[:, 0]] - v[e[:, 1]], axis=1).mean())


def run_json(cmd: list[str]) -> dict:
    r = subprocess.run(cmd, capture_output=True, text=True)
    if r.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd[:3])} failed ({r.returncode}): {r.stderr.strip()}")
    return json.loads(r.stdout.strip().splitlines()[-1])


# pymeshlab's default `featuredeg`, passed explicitly; ours gets the same `--feature-angle`.
PYMESHLAB_FEATURE_DEG = 30.0
# (label, feature angle or None for no features): the quality configurations.
FEATURE_CONFIGS = [("30", PYMESHLAB_FEATURE_DEG), ("off", None)]


def pymeshlab_remesh(v: np.ndarray, f: np.ndarray, L: float, iterations: int,
                     feature_deg: float | None = PYMESHLAB_FEATURE_DEG):
    """Runs the filter once on a fresh MeshSet; returns (seconds, V, F). `feature_deg` None turns
    feature preservation off (featuredeg = 180)."""
    import pymeshlab

    ms = pymeshlab.MeshSet()
    ms.add_mesh(pymeshlab.Mesh(v, f))
    t = time.perf_counter()
    ms.meshing_isotropic_explicit_remeshing(iterations=iterations, targetlen=pymeshlab.PureValue(L),
                                            featuredeg=180.0 if feature_deg is None else feature_deg)
    dt = time.perf_counter() - t
    m = ms.current_mesh()
    return dt, np.array(m.vertex_matrix(), dtype=np.float64), np.array(m.face_matrix(), dtype=np.int64)


def min_angle_deg(v: np.ndarray, f: np.ndarray) -> float:
    p = v[f]
    best = 180.0
    for k in range(3):
        a = p[:, (k + 1) % 3] - p[:, k]
        b = p[:, (k + 2) % 3] - p[:, k]
        ang = np.degrees(np.arctan2(np.linalg.norm(np.cross(a, b), axis=1), (a * b).sum(1)))
        best = min(best, float(ang.min()))
    return best


def samples(v: np.ndarray, f: np.ndarray) -> np.ndarray:
    e = unique_edges(f)
    return np.concatenate([v, 0.5 * (v[e[:, 0]] + v[e[:, 1]]), v[f].mean(axis=1)])


def hausdorff(va, fa, vb, fb) -> float:
    import igl

    d_ab = igl.point_mesh_squared_distance(samples(va, fa), vb, fb.astype(np.int64))[0]
    d_ba = igl.point_mesh_squared_distance(samples(vb, fb), va, fa.astype(np.int64))[0]
    return float(np.sqrt(max(d_ab.max(), d_ba.max())))


def quality(v0, f0, v, f, L: float) -> dict:
    e = unique_edges(f)
    l = np.linalg.norm(v[e[:, 0]] - v[e[:, 1]], axis=1)
    diag = float(np.linalg.norm(v0.max(0) - v0.min(0)))
    return {
        "faces": int(len(f)),
        "band": float(((l >= 0.8 * L) & (l <= 4.0 / 3.0 * L)).mean()),
        "min_angle": min_angle_deg(v, f),
        "hausdorff": hausdorff(v0, f0, v, f) / diag,
    }


def timing(binary: Path, labels: list[str], iterations: int, repeat_override: int | None, tmp: Path) -> list[dict]:
    rows = []
    for label in labels:
        v, f = torus(*SIZES[label])
        L = mean_edge(v, f)
        mesh = tmp / f"torus_{label}.obj"
        write_obj(mesh, v, f)
        repeat = repeat_override or DEFAULT_REPEAT[label]
        ours = run_json([str(binary), "bench", "remesh", str(mesh), "--target-edge", repr(L),
                         "--iterations", str(iterations), "--repeat", str(repeat),
                         "--feature-angle", repr(PYMESHLAB_FEATURE_DEG)])
        pymeshlab_remesh(v, f, L, iterations)  # warm-up, as ours
        times = [pymeshlab_remesh(v, f, L, iterations)[0] for _ in range(repeat)]
        theirs = {"repeat": repeat, **stats(times)}
        rows.append({"size": label, "faces": int(len(f)), "target_edge": L, "iterations": iterations,
                     "ours": ours, "pymeshlab": theirs, "ratio": ratio(theirs["median_seconds"], ours["median_seconds"])})
        mesh.unlink()
    return rows


def quality_cases(binary: Path, iterations: int, tmp: Path) -> list[dict]:
    cases = []
    v, f = sphere()
    cases.append(("sphere", v, f, 1.5 * mean_edge(v, f)))
    v, f = noisy_blob()
    cases.append(("noisy", v, f, NOISY_L * mean_edge(v, f)))
    flame = os.environ.get("FLAME_TEMPLATE_OBJ")
    if flame:
        v, f = read_obj(Path(flame))
        cases.append(("flame", v, f, mean_edge(v, f)))
    else:
        print("remesh_vs_pymeshlab: FLAME_TEMPLATE_OBJ not set, skipping the FLAME template", file=sys.stderr)
    rows = []
    for name, v, f, L in cases:
        src = tmp / f"{name}.obj"
        out = tmp / f"{name}_ours.obj"
        write_obj(src, v, f)
        # Ours reads the file back; compare against exactly what it read.
        v0, f0 = read_obj(src)
        for feat, deg in FEATURE_CONFIGS:
            extra = [] if deg is None else ["--feature-angle", repr(deg)]
            report = run_json([str(binary), "remesh", str(src), str(out), "--target-edge", repr(L),
                               "--iterations", str(iterations), "--json", *extra])
            vo, fo = read_obj(out)
            _, vp, fp = pymeshlab_remesh(v0, f0, L, iterations, deg)
            rows.append({"mesh": name, "features": feat, "faces_in": int(len(f0)), "target_edge": L,
                         "iterations": iterations, "ours": quality(v0, f0, vo, fo, L),
                         "pymeshlab": quality(v0, f0, vp, fp, L), "ours_seconds": report.get("seconds")})
    return rows


def worse(row: dict) -> list[str]:
    o, p = row["ours"], row["pymeshlab"]
    bad = []
    if o["band"] < p["band"]:
        bad.append("band")
    if o["min_angle"] < p["min_angle"]:
        bad.append("min_angle")
    if o["hausdorff"] > p["hausdorff"]:
        bad.append("hausdorff")
    return bad


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--meshlam", type=Path, default=None, help="our binary (default: see above)")
    ap.add_argument("--sizes", default="10k,100k,1m", help="comma-separated subset of " + ",".join(SIZES))
    ap.add_argument("--iterations", type=int, default=5, help="remeshing iterations for both (default 5)")
    ap.add_argument("--repeat", type=int, help="timed repetitions per size (default 5 / 3 / 1)")
    ap.add_argument("--no-timing", action="store_true", help="skip the timing table")
    ap.add_argument("--no-quality", action="store_true", help="skip the quality table")
    ap.add_argument("--check-quality", action="store_true", help="exit 1 when ours is worse on any quality measure")
    ap.add_argument("--json", type=Path, help="also write the results as JSON here")
    args = ap.parse_args()
    resolved = binary_and_sizes(args.meshlam, args.sizes, PROG)
    if resolved is None:
        return 2
    binary, labels = resolved
    result = {"timing": [], "quality": []}
    with tempfile.TemporaryDirectory() as tmpdir:
        tmp = Path(tmpdir)
        try:
            if not args.no_timing:
                result["timing"] = timing(binary, labels, args.iterations, args.repeat, tmp)
            if not args.no_quality:
                result["quality"] = quality_cases(binary, args.iterations, tmp)
        except (RuntimeError, OSError, json.JSONDecodeError) as e:
            print(f"remesh_vs_pymeshlab: {e}", file=sys.stderr)
            return 1
    if result["timing"]:
        print(f"{'size':>5} {'faces':>9} {'iters':>5} {'ours median s':>14} {'pymeshlab median s':>19} "
              f"{'ratio':>7} {'ours s/Mface':>13} {'pymeshlab s/Mface':>18}")
        for r in result["timing"]:
            o, p = r["ours"]["median_seconds"], r["pymeshlab"]["median_seconds"]
            print(f"{r['size']:>5} {r['faces']:>9} {r['iterations']:>5} {o:>14.4f} {p:>19.4f} {r['ratio']:>6.2f}x "
                  f"{o / r['faces'] * 1e6:>13.3f} {p / r['faces'] * 1e6:>18.3f}")
        print("ratio = pymeshlab median / ours median (ours faster when > 1; the goal is >= 2 at 100K and 1M)")
    failed = []
    if result["quality"]:
        print(f"{'mesh':>7} {'feat':>4} {'faces in':>9} {'L':>10} | {'ours: faces':>11} {'band':>6} {'min angle':>9} "
              f"{'hausdorff':>10} | {'pymeshlab: faces':>16} {'band':>6} {'min angle':>9} {'hausdorff':>10} | worse")
        for r in result["quality"]:
            o, p = r["ours"], r["pymeshlab"]
            bad = worse(r)
            r["ours_worse_on"] = bad
            if bad:
                failed.append((f"{r['mesh']} (features {r['features']})", bad))
            print(f"{r['mesh']:>7} {r['features']:>4} {r['faces_in']:>9} {r['target_edge']:>10.5f} | {o['faces']:>11} {o['band']:>6.3f} "
                  f"{o['min_angle']:>9.2f} {o['hausdorff']:>10.2e} | {p['faces']:>16} {p['band']:>6.3f} "
                  f"{p['min_angle']:>9.2f} {p['hausdorff']:>10.2e} | {','.join(bad) or '-'}")
        print("band: edges in [4/5 L, 4/3 L] (higher is better); min angle in degrees (higher is better); "
              "hausdorff: symmetric, relative to the input's bounding-box diagonal (lower is better)")
    if args.json:
        args.json.write_text(json.dumps(result, indent=1) + "\n")
    if failed and args.check_quality:
        for name, bad in failed:
            print(f"remesh_vs_pymeshlab: ours is worse than pymeshlab on {name}: {', '.join(bad)}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
