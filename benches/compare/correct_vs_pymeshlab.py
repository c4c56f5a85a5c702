#!/usr/bin/env python3
"""Times the topology correction (`meshlam bench correct`) against pymeshlab's midpoint
subdivision with the same edge threshold (`meshing_surface_subdivision_midpoint`), on the same
inputs, in the same run, and compares the output vertex counts.

1. The hair-like head (the benchmark input): the built-in procedural head from
   `meshlam convert-model builtin OUT.npz` (`v_template`, `f`, `region_scalp`), every scalp vertex
   pushed along its rest normal by 0.05 w (w = smoothstep of the height over the lowest 30 % of
   the scalp's y range; see `hair_like` in tests/oracles/correct_oracle.py), eps = 0.01, the rest
   positions as the reference. Deformed mesh and reference are written as OBJ to a temp dir.
2. With FLAME_TEMPLATE_OBJ set (the FLAME template OBJ), the same deformation applied to its
   top. Scalp = the vertices of its largest connected component (so not the eyeballs) whose y
   is above y_min + 0.75 (y_max - y_min) of that component (the top quarter of the head's height,
   above the eyeballs: crown, back and top of the forehead); eps = 0.01.
3. Scaling: closed tori of 10K, 100K and 1M faces (as in build_vs_openmesh.py) under the same
   kind of deformation: scalp = the vertices in the upper half of the y range, pushed along their
   normals by 10 mean rest edge lengths times the same smoothstep; eps = the edge length
   quantile that leaves the same fraction of edges longer than eps as on the head (rounded to 4
   digits and moved off any edge length, so no edge is within rounding of eps).
   Prints seconds per face for ours and pymeshlab's: linear growth means a flat column.

Timing: ours is `meshlam bench correct MESH --max-edge EPS --reference REF --repeat N` (the OBJ is
parsed and imported once, one warm-up run, then the median of N timed runs of correct_topology
only). pymeshlab: the mesh is loaded once as a `pymeshlab.Mesh`; each of N timed runs gets a
fresh MeshSet with that mesh added outside the timer, and only the filter call is timed, with
`threshold=PureValue(eps)` and `iterations=K`, K the smallest count after which no edge is
longer than eps (found beforehand; extra iterations change nothing, see correct_oracle.py).
Output vertex counts: ours from `meshlam correct ... --json` (`vertices_out`), pymeshlab's from
the mesh its filter returns. On the heads both are timed in R alternating rounds (--rounds, default
5: pymeshlab's N runs, then ours), each round gives a ratio of its two medians, and the ratio
reported is the median of the round ratios (the range is printed too): on a machine whose speed
drifts, two medians taken seconds apart compare better than two taken a minute apart. The tori
get one round. Ratio = pymeshlab / ours (the target: >= 20 on the head, with fewer output
vertices). A slow ratio is reported, never a failure: the exit code
is non-zero only on errors.

Usage (inside the repo-root .venv, see tests/oracles/setup_venv.sh):
    benches/compare/correct_vs_pymeshlab.py [--meshlam PATH] [--repeat N] [--rounds R]
                                            [--sizes 10k,100k,1m] [--scaling-repeat N] [--json OUT]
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

from _common import REPO, SIZES, binary_and_sizes, ratio, read_obj, stats, write_obj

sys.path.insert(0, str(REPO / "tests" / "oracles"))

import correct_oracle as co  # noqa: E402

PROG = "correct_vs_pymeshlab"
HEAD_EPS = 0.01
FLAME_SCALP_HEIGHT = 0.75
TORUS_PUSH_EDGES = 10.0


def smoothstep_push(rest: np.ndarray, faces: np.ndarray, scalp: np.ndarray, amount: float) -> np.ndarray:
    """The hair-like deformation with a push of `amount` (0.05 on the heads)."""
    n = co.vertex_normals(rest, faces)[scalp]
    y = rest[scalp, 1]
    t = np.clip((y - y.min()) / (0.3 * (y.max() - y.min())), 0.0, 1.0)
    w = t * t * (3.0 - 2.0 * t)
    out = rest.copy()
    out[scalp] += amount * w[:, None] * n
    return out


def run_json(cmd: list[str]) -> dict:
    r = subprocess.run(cmd, capture_output=True, text=True)
    if r.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd[:3])} ... failed ({r.returncode}): {r.stderr.strip()[-500:]}")
    return json.loads(r.stdout.strip().splitlines()[-1])


def time_ours(binary: Path, mesh: Path, ref: Path, eps: float, repeat: int) -> dict:
    out = run_json([str(binary), "bench", "correct", str(mesh), "--max-edge", repr(eps), "--reference", str(ref),
                    "--repeat", str(repeat)])
    for key in ("op", "repeat", "median_seconds", "min_seconds"):
        if key not in out:
            raise RuntimeError(f"meshlam bench correct printed no {key!r}: {out!r}")
    return out


def correct_ours(binary: Path, mesh: Path, ref: Path, eps: float, out: Path) -> dict:
    return run_json([str(binary), "correct", str(mesh), str(out), "--max-edge", repr(eps), "--reference", str(ref),
                     "--json"])


def time_pymeshlab(v: np.ndarray, f: np.ndarray, eps: float, repeat: int, iterations: int | None = None) -> dict:
    import pymeshlab

    mesh = pymeshlab.Mesh(vertex_matrix=np.ascontiguousarray(v, np.float64),
                          face_matrix=np.ascontiguousarray(f, np.int32))
    if iterations is None:
        iterations = smallest_iterations(mesh, eps)
    times = []
    result = None
    for _ in range(repeat + 1):  # the first run is a warm-up
        ms = pymeshlab.MeshSet()
        ms.add_mesh(mesh)
        t = time.perf_counter()
        ms.meshing_surface_subdivision_midpoint(threshold=pymeshlab.PureValue(eps), iterations=iterations)
        times.append(time.perf_counter() - t)
        result = ms.current_mesh()
    times = times[1:]
    rv, rf = result.vertex_matrix(), result.face_matrix()
    longest = float(co.edge_lengths(rv, co.unique_edges(rf)).max())
    if longest > eps:
        raise RuntimeError(f"pymeshlab left an edge of {longest} > {eps} after {iterations} iterations")
    return {"repeat": repeat, "iterations": iterations, **stats(times), "vertices_out": int(result.vertex_number())}


def smallest_iterations(mesh, eps: float) -> int:
    import pymeshlab

    ms = pymeshlab.MeshSet()
    ms.add_mesh(mesh)
    for k in range(co.MAX_PYMESHLAB_ITERATIONS + 1):
        m = ms.current_mesh()
        if co.edge_lengths(m.vertex_matrix(), co.unique_edges(m.face_matrix())).max() <= eps:
            return k
        ms.meshing_surface_subdivision_midpoint(threshold=pymeshlab.PureValue(eps), iterations=1)
    raise RuntimeError(f"pymeshlab midpoint: edges longer than {eps} after {co.MAX_PYMESHLAB_ITERATIONS} iterations")


def compare_one(label: str, binary: Path, tmp: Path, rest: np.ndarray, deformed: np.ndarray, faces: np.ndarray,
                eps: float, repeat: int, rounds: int = 1) -> dict:
    """Times both in `rounds` alternating rounds of `repeat` runs each (pymeshlab, then ours).
    Each round's ratio compares two medians taken a few seconds apart, so a machine that speeds
    up or slows down between rounds moves both; the reported ratio is the median of the round
    ratios, the reported times the medians of the round medians."""
    mesh, ref = tmp / f"{label}_deformed.obj", tmp / f"{label}_rest.obj"
    write_obj(mesh, deformed, faces)
    write_obj(ref, rest, faces)
    lengths = co.edge_lengths(deformed, co.unique_edges(faces))
    iterations = None
    theirs_rounds, ours_rounds = [], []
    for _ in range(max(1, rounds)):
        t = time_pymeshlab(deformed, faces, eps, repeat, iterations)
        iterations = t["iterations"]
        theirs_rounds.append(t)
        ours_rounds.append(time_ours(binary, mesh, ref, eps, repeat))
    report = correct_ours(binary, mesh, ref, eps, tmp / f"{label}_corrected.obj")
    for p in (mesh, ref, tmp / f"{label}_corrected.obj"):
        p.unlink(missing_ok=True)
    round_ratios = [ratio(t["median_seconds"], o["median_seconds"]) for t, o in zip(theirs_rounds, ours_rounds)]
    theirs = {**theirs_rounds[-1],
              "median_seconds": statistics.median(t["median_seconds"] for t in theirs_rounds),
              "min_seconds": min(t["min_seconds"] for t in theirs_rounds)}
    ours = {**ours_rounds[-1],
            "median_seconds": statistics.median(o["median_seconds"] for o in ours_rounds),
            "min_seconds": min(o["min_seconds"] for o in ours_rounds)}
    return {"input": label, "vertices": int(len(deformed)), "faces": int(len(faces)), "eps": eps,
            "long_edges": int((lengths > eps).sum()), "long_fraction": float((lengths > eps).mean()),
            "ours": ours, "pymeshlab": theirs, "ours_vertices_out": int(report["vertices_out"]),
            "ours_max_edge_out": float(report["max_edge_out"]),
            "rounds": len(round_ratios), "round_ratios": round_ratios,
            "ratio": statistics.median(round_ratios)}


def builtin_head(binary: Path):
    rest, faces, scalp = co.builtin_head(str(binary))
    return rest, co.hair_like(rest, faces, scalp), faces


def flame_head(path: Path):
    rest, faces = read_obj(path)
    labels = co.face_components(len(rest), faces)
    biggest = np.bincount(labels).argmax()
    head_vertices = np.unique(faces[labels == biggest])
    y = rest[head_vertices, 1]
    cut = y.min() + FLAME_SCALP_HEIGHT * (y.max() - y.min())
    scalp = head_vertices[rest[head_vertices, 1] > cut]
    return rest, smoothstep_push(rest, faces, scalp, 0.05), faces, len(scalp)


def torus_input(label: str, fraction: float):
    rest, faces = co.torus(*SIZES[label])
    h = float(co.edge_lengths(rest, co.unique_edges(faces)).mean())
    y = rest[:, 1]
    scalp = np.nonzero(y > 0.5 * (y.min() + y.max()))[0]
    deformed = smoothstep_push(rest, faces, scalp, TORUS_PUSH_EDGES * h)
    lengths = co.edge_lengths(deformed, co.unique_edges(faces))
    # Rounded to 4 digits and kept clear of every edge length: tori have many edges of the same
    # length, and one at eps (to rounding) would be "too long" in one library and not the other.
    eps = float(f"{np.quantile(lengths, 1.0 - fraction):.4g}")
    while np.any(np.abs(lengths - eps) <= 1e-9 * eps):
        eps = float(f"{eps * (1 + 1e-4):.6g}")
    return rest, deformed, faces, eps


def print_row(r: dict) -> None:
    o, p = r["ours"]["median_seconds"], r["pymeshlab"]["median_seconds"]
    print(f"{r['input']:>10} {r['faces']:>8} {r['long_edges']:>7} {r['eps']:>9.5g} {p:>12.5f} {o:>12.5f} "
          f"{r['ratio']:>7.2f}x {r['pymeshlab']['vertices_out']:>9} {r['ours_vertices_out']:>9}")


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--meshlam", type=Path, default=None, help="our binary (default: see above)")
    ap.add_argument("--repeat", type=int, default=10, help="timed runs per round on the heads (default 10)")
    ap.add_argument("--rounds", type=int, default=5,
                    help="alternating rounds of pymeshlab and ours on the heads (default 5)")
    ap.add_argument("--sizes", default="10k,100k,1m", help="torus sizes for the scaling table ('' for none)")
    ap.add_argument("--scaling-repeat", type=int, default=3, help="timed runs per torus size (default 3)")
    ap.add_argument("--json", type=Path, help="also write the results as JSON here")
    args = ap.parse_args()
    resolved = binary_and_sizes(args.meshlam, args.sizes, PROG)
    if resolved is None:
        return 2
    binary, labels = resolved
    rows, scaling = [], []
    try:
        with tempfile.TemporaryDirectory() as tmp:
            tmp = Path(tmp)
            rest, deformed, faces = builtin_head(binary)
            head = compare_one("head", binary, tmp, rest, deformed, faces, HEAD_EPS, args.repeat, args.rounds)
            rows.append(head)
            flame = os.environ.get("FLAME_TEMPLATE_OBJ")
            if flame:
                rest, deformed, faces, n_scalp = flame_head(Path(flame))
                r = compare_one("flame", binary, tmp, rest, deformed, faces, HEAD_EPS, args.repeat, args.rounds)
                r["scalp_vertices"] = n_scalp
                rows.append(r)
            for label in labels:
                rest, deformed, faces, eps = torus_input(label, head["long_fraction"])
                scaling.append(compare_one(f"torus_{label}", binary, tmp, rest, deformed, faces, eps,
                                           args.scaling_repeat))
    except (RuntimeError, OSError, ValueError, json.JSONDecodeError) as e:
        print(f"correct_vs_pymeshlab: {e}", file=sys.stderr)
        return 1
    header = (f"{'input':>10} {'faces':>8} {'> eps':>7} {'eps':>9} {'pymeshlab s':>12} {'ours s':>12} {'ratio':>8} "
              f"{'pml v out':>9} {'our v out':>9}")
    print("topology correction vs pymeshlab midpoint subdivision (medians; ratio = pymeshlab / ours, the median of "
          "the rounds' ratios)")
    print(header)
    for r in rows:
        print_row(r)
    if not os.environ.get("FLAME_TEMPLATE_OBJ"):
        print("(FLAME template: set FLAME_TEMPLATE_OBJ to include it)")
    h = rows[0]
    rr = h["round_ratios"]
    print(f"head: ratio {h['ratio']:.2f}x (median of {len(rr)} rounds, {min(rr):.2f}x to {max(rr):.2f}x; goal >= 20), "
          f"output vertices ours {h['ours_vertices_out']} vs pymeshlab "
          f"{h['pymeshlab']['vertices_out']} (goal: fewer), pymeshlab iterations {h['pymeshlab']['iterations']}, "
          f"{h['long_edges']} edges > eps ({100 * h['long_fraction']:.1f} %)")
    for r in rows[1:]:
        print(f"flame: scalp = {r['scalp_vertices']} vertices above {FLAME_SCALP_HEIGHT} of the head's height, "
              f"ratio {r['ratio']:.2f}x, output vertices ours {r['ours_vertices_out']} vs pymeshlab "
              f"{r['pymeshlab']['vertices_out']}, pymeshlab iterations {r['pymeshlab']['iterations']}, "
              f"{r['long_edges']} edges > eps ({100 * r['long_fraction']:.1f} %)")
    if scaling:
        print()
        print(f"scaling on tori, {100 * h['long_fraction']:.1f} % of the edges longer than eps:")
        print(header)
        for r in scaling:
            print_row(r)
        for r in scaling:
            print(f"  {r['input']:>10}: ours {r['ours']['median_seconds'] / r['faces']:.3e} s/face, pymeshlab "
                  f"{r['pymeshlab']['median_seconds'] / r['faces']:.3e} s/face")
    if args.json:
        args.json.write_text(json.dumps({"heads": rows, "scaling": scaling}, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
