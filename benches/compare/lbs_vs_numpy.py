#!/usr/bin/env python3
"""Times one LBS frame with the identity prepared, and a batch of 64 frames: our
`meshlam bench lbs` against a float64 numpy reference, on the same FLAME-size model, in the
same run.

The model is built here with numpy the way `rig/src/synthetic.rs` builds its FLAME-size model
(5023 vertices, 300 + 100 components, 5 joints, the same SplitMix64 stream, seed 1) and written
in the open npz layout to a temporary directory; `meshlam bench lbs MODEL.npz` (and `--f32`,
the bases stored in single precision) poses that very file, so both sides read the same model.

The numpy reference frame follows the FLAME formulas (the `rig::lbs` module doc) with the identity prepared (shaped template and
joints computed once, not timed): joints `J = J_shaped + J_E psi`, Rodrigues, the lrotmin
feature, `v = v_shaped + expr_basis @ psi + posedirs @ feature`, the kinematic chain,
`T = W @ A`, `v' = T (v, 1)`. Several numpy formulations are timed and the fastest is the
reference (listed as `numpy frame`). The batch reference blends 64 frames with `np.einsum`
(the formulation network code uses) and, for comparison, with a BLAS matrix product, then skins them batched.
Our binary prints the time of a memcpy of the bytes a frame reads, measured in the same
process interleaved with the frames (its `lbs_memcpy` line).

Before timing, `meshlam pose` poses the file once with random parameters and the script checks
the vertices against the numpy forward pass (max difference, must be <= 1e-10).

Ratios: numpy / ours (ours is faster when > 1) and ours / memcpy (goal <= 1.5). A slow ratio is
reported, never a failure; the exit code is non-zero only on errors or a parity failure.

Usage (inside the repo-root .venv, see tests/oracles/setup_venv.sh):
    benches/compare/lbs_vs_numpy.py [--runs R] [--repeat N] [--batch-repeat M]
                                    [--blas-threads T] [--meshlam PATH] [--json OUT]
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
from pathlib import Path

from _common import default_binary, timed

N_VERTICES, N_SHAPE, N_EXPRESSION, N_JOINTS = 5023, 300, 100, 5
BATCH = 64
GAMMA = 0x9E3779B97F4A7C15
ROOT_PARENT = 4294967295


class SplitMix64:
    """rig::synthetic::SplitMix64, vectorised: draw k (1-based) mixes `seed + k * GAMMA`."""

    def __init__(self, seed: int):
        self.seed = seed
        self.drawn = 0

    def uniform(self, count: int):
        k = np.arange(self.drawn + 1, self.drawn + count + 1, dtype=np.uint64)
        self.drawn += count
        with np.errstate(over="ignore"):
            z = np.uint64(self.seed) + k * np.uint64(GAMMA)
            z = (z ^ (z >> np.uint64(30))) * np.uint64(0xBF58476D1CE4E5B9)
            z = (z ^ (z >> np.uint64(27))) * np.uint64(0x94D049BB133111EB)
        z = z ^ (z >> np.uint64(31))
        return (z >> np.uint64(11)).astype(np.float64) / float(1 << 53)

    def symmetric(self, a: float, count: int):
        return a * (2.0 * self.uniform(count) - 1.0)


def synthetic_model(seed: int = 1) -> dict:
    """The arrays of rig::synthetic::synthetic_model(SyntheticSize::FLAME, seed, false)."""
    n, k = N_VERTICES, N_JOINTS
    rng = SplitMix64(seed)
    i = np.arange(n, dtype=np.float64)
    t = (i + 0.5) / n
    z = 1.0 - 2.0 * t
    r = np.sqrt(np.maximum(1.0 - z * z, 0.0))
    phi = i * 2.399963229728653
    template = np.stack([0.1 * r * np.cos(phi), 0.1 * z, 0.1 * r * np.sin(phi)], axis=1)
    shape = rng.symmetric(1e-3, 3 * n * N_SHAPE).reshape(n, 3, N_SHAPE)
    expr = rng.symmetric(1e-3, 3 * n * N_EXPRESSION).reshape(n, 3, N_EXPRESSION)
    pose = rng.symmetric(1e-4, 3 * n * 9 * (k - 1)).reshape(n, 3, 9 * (k - 1))
    parents = [-1, 0] + [1] * (k - 2)
    reg = np.zeros((k, n))
    for j in range(k):
        for m in range(8):
            reg[j, (j * 997 + m * 131) % n] += 1.0 / 8.0
    abc = rng.uniform(3 * n).reshape(n, 3) + 0.1
    abc /= abc.sum(axis=1, keepdims=True)
    v = np.arange(n)
    weights = np.zeros((n, k))
    for col, joint in enumerate([v % k, (v // 7 + 1) % k, (v // 13 + 2) % k]):
        np.add.at(weights, (v, joint), abc[:, col])
    faces = np.stack([v[:-2], v[:-2] + 1, v[:-2] + 2], axis=1).astype(np.int64)
    return {
        "template": template,
        "shape": shape,
        "expr": expr,
        "pose": pose,
        "parents": parents,
        "reg": reg,
        "weights": weights,
        "faces": faces,
    }


def write_npz(path: Path, m: dict) -> None:
    k = N_JOINTS
    kintree = np.array([[ROOT_PARENT if p < 0 else p for p in m["parents"]], list(range(k))], dtype=np.int64)
    np.savez(
        path,
        v_template=m["template"],
        f=m["faces"],
        shapedirs=np.concatenate([m["shape"], m["expr"]], axis=2),
        posedirs=m["pose"],
        J_regressor=m["reg"],
        weights=m["weights"],
        kintree_table=kintree,
        J=m["reg"] @ m["template"],
        meshlam_layout_version=np.int64(1),
        meshlam_n_shape=np.int64(N_SHAPE),
        meshlam_n_expression=np.int64(N_EXPRESSION),
    )


def rodrigues(r):
    """(K, 3) axis-angles -> (K, 3, 3), theta = |r + 1e-8| as FLAME's lbs writes it."""
    theta = np.linalg.norm(r + 1e-8, axis=1, keepdims=True)
    kk = r / theta
    s, c = np.sin(theta)[:, :, None], np.cos(theta)[:, :, None]
    zero = np.zeros(len(r))
    kx = np.stack(
        [zero, -kk[:, 2], kk[:, 1], kk[:, 2], zero, -kk[:, 0], -kk[:, 1], kk[:, 0], zero], axis=1
    ).reshape(-1, 3, 3)
    return np.eye(3)[None] + s * kx + (1.0 - c) * (kx @ kx)


class Reference:
    """The float64 numpy forward pass with the identity prepared."""

    def __init__(self, m: dict, beta):
        n = N_VERTICES
        self.m = m
        self.parents = m["parents"]
        self.v_shaped = m["template"] + m["shape"] @ beta
        self.j_shaped = m["reg"] @ self.v_shaped
        # Joints are linear in the coefficients: J_E = J_regressor (x) expr_basis, (K, 3, E).
        self.j_expr = np.einsum("kn,nae->kae", m["reg"], m["expr"])
        self.expr2d = np.ascontiguousarray(m["expr"].reshape(3 * n, N_EXPRESSION))
        self.pose2d = np.ascontiguousarray(m["pose"].reshape(3 * n, -1))
        self.both2d = np.ascontiguousarray(np.concatenate([self.expr2d, self.pose2d], axis=1))
        self.vs_flat = self.v_shaped.reshape(-1)
        self.w = m["weights"]

    def transforms(self, psi, pose):
        """Relative transforms A (K, 4, 4) and the pose feature (36)."""
        k = N_JOINTS
        joints = self.j_shaped + self.j_expr @ psi
        rot = rodrigues(pose.reshape(k, 3))
        feature = (rot[1:] - np.eye(3)[None]).reshape(-1)
        g = np.zeros((k, 4, 4))
        for j in range(k):
            local = np.eye(4)
            local[:3, :3] = rot[j]
            p = self.parents[j]
            local[:3, 3] = joints[j] - (joints[p] if p >= 0 else 0.0)
            g[j] = local if p < 0 else g[p] @ local
        a = g.copy()
        a[:, :3, 3] -= np.einsum("kij,kj->ki", g[:, :3, :3], joints)
        return a, feature

    def frame_einsum(self, psi, pose, translation):
        a, feature = self.transforms(psi, pose)
        v = self.v_shaped + (self.expr2d @ psi + self.pose2d @ feature).reshape(-1, 3)
        t = (self.w @ a.reshape(N_JOINTS, 16)).reshape(-1, 4, 4)
        return np.einsum("nij,nj->ni", t[:, :3, :3], v) + t[:, :3, 3] + translation

    def frame_columns(self, psi, pose, translation):
        """The same, one matrix-vector product on the concatenated bases, skinning by columns."""
        a, feature = self.transforms(psi, pose)
        coef = np.concatenate([psi, feature])
        v = (self.vs_flat + self.both2d @ coef).reshape(-1, 3)
        t = self.w @ a[:, :3, :].reshape(N_JOINTS, 12)
        out = t[:, 3::4] + translation
        out += t[:, 0::4] * v[:, 0:1]
        out += t[:, 1::4] * v[:, 1:2]
        out += t[:, 2::4] * v[:, 2:3]
        return out

    def batch(self, psis, poses, translations, blend: str):
        """B frames: blend with `np.einsum` or a BLAS matrix product, then batched skinning."""
        at = [self.transforms(p, q) for p, q in zip(psis, poses)]
        a = np.stack([x[0] for x in at])
        coef = np.concatenate([psis, np.stack([x[1] for x in at])], axis=1)
        if blend == "einsum":
            off = np.einsum("rl,bl->br", self.both2d, coef)
        else:
            off = coef @ self.both2d.T
        v = (self.vs_flat[None] + off).reshape(len(psis), -1, 3)
        t = np.matmul(self.w, a[:, :, :3, :].reshape(len(psis), N_JOINTS, 12))
        out = t[:, :, 3::4] + translations[:, None, :]
        out += t[:, :, 0::4] * v[:, :, 0:1]
        out += t[:, :, 1::4] * v[:, :, 1:2]
        out += t[:, :, 2::4] * v[:, :, 2:3]
        return out


def run_meshlam(binary: Path, args: list[str]) -> list[dict]:
    r = subprocess.run([str(binary), *args], capture_output=True, text=True)
    if r.returncode != 0:
        raise RuntimeError(f"meshlam {' '.join(args)} failed ({r.returncode}): {r.stderr.strip()}")
    return [json.loads(line) for line in r.stdout.strip().splitlines()]


def bench_ours(binary: Path, model: Path, f32: bool, batch: int, repeat: int) -> dict:
    args = ["bench", "lbs", str(model), "--repeat", str(repeat), "--batch", str(batch)]
    if f32:
        args.append("--f32")
    lines = run_meshlam(binary, args)
    ours = next(x for x in lines if x.get("op") == "lbs")
    memcpy = next((x for x in lines if x.get("op") == "lbs_memcpy"), None)
    return {"frame": ours, "memcpy": memcpy}


def parity(binary: Path, model: Path, m: dict, tmp: Path) -> float:
    rng = np.random.default_rng(3)
    p = {
        "shape": rng.uniform(-1, 1, N_SHAPE),
        "expression": rng.uniform(-1, 1, N_EXPRESSION),
        "pose": rng.uniform(-0.3, 0.3, 3 * N_JOINTS),
        "translation": rng.uniform(-0.1, 0.1, 3),
    }
    np.savez(tmp / "params.npz", **p)
    out = tmp / "posed.npy"
    run_meshlam(binary, ["pose", str(model), "--params", str(tmp / "params.npz"), "--out", str(out)])
    ref = Reference(m, p["shape"]).frame_einsum(p["expression"], p["pose"], p["translation"])
    return float(np.abs(np.load(out) - ref).max())


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--runs", type=int, default=3, help="whole measurements, for the spread (default 3)")
    ap.add_argument("--repeat", type=int, default=200, help="timed single frames per run (default 200)")
    ap.add_argument("--batch-repeat", type=int, default=10, help="timed batches per run (default 10)")
    ap.add_argument("--blas-threads", type=int, help="OPENBLAS_NUM_THREADS for numpy (default: numpy's own)")
    ap.add_argument("--meshlam", type=Path, default=None)
    ap.add_argument("--json", type=Path, help="write the rows as JSON")
    args = ap.parse_args()
    if args.blas_threads:
        for var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
            os.environ[var] = str(args.blas_threads)
    global np
    import numpy as np  # noqa: E402  (after the thread variables are set)

    binary = args.meshlam or default_binary()
    if not binary.exists():
        print(f"meshlam binary not found at {binary}; build it with "
              "`cargo build --release -p netbridge --bin meshlam` or pass --meshlam", file=sys.stderr)
        return 2
    m = synthetic_model(1)
    rng = np.random.default_rng(7)
    beta = rng.uniform(-1, 1, N_SHAPE)
    ref = Reference(m, beta)
    psis = rng.uniform(-1, 1, (BATCH, N_EXPRESSION))
    poses = rng.uniform(-0.2, 0.2, (BATCH, 3 * N_JOINTS))
    trans = np.zeros((BATCH, 3))
    a, b = ref.frame_einsum(psis[0], poses[0], trans[0]), ref.frame_columns(psis[0], poses[0], trans[0])
    if np.abs(a - b).max() > 1e-12:
        raise RuntimeError("the numpy formulations disagree")

    rows = []
    with tempfile.TemporaryDirectory() as tmpdir:
        tmp = Path(tmpdir)
        model = tmp / "synthetic_flame.npz"
        write_npz(model, m)
        diff = parity(binary, model, m, tmp)
        print(f"parity on the benchmark model: max |meshlam pose - numpy| = {diff:.3g} (limit 1e-10)")
        if not diff <= 1e-10:
            print("parity failed", file=sys.stderr)
            return 1
        for run in range(args.runs):
            np_frame = min(
                (timed(lambda: ref.frame_einsum(psis[0], poses[0], trans[0]), args.repeat), "einsum"),
                (timed(lambda: ref.frame_columns(psis[0], poses[0], trans[0]), args.repeat), "columns"),
                key=lambda x: x[0]["median_seconds"],
            )
            np_einsum = timed(lambda: ref.batch(psis, poses, trans, "einsum"), args.batch_repeat)
            np_matmul = timed(lambda: ref.batch(psis, poses, trans, "matmul"), args.batch_repeat)
            row = {"run": run, "numpy_frame": np_frame[0], "numpy_frame_form": np_frame[1],
                   "numpy_batch_einsum": np_einsum, "numpy_batch_matmul": np_matmul}
            for label, f32 in (("f64", False), ("f32", True)):
                row[f"ours_frame_{label}"] = bench_ours(binary, model, f32, 1, args.repeat)
                row[f"ours_batch_{label}"] = bench_ours(binary, model, f32, BATCH, args.batch_repeat)
            rows.append(row)
            print_run(row)
    print_summary(rows)
    if args.json:
        args.json.write_text(json.dumps(rows, indent=2))
    return 0


def ms(x: dict) -> str:
    return f"{1e3 * x['median_seconds']:8.3f} ms (min {1e3 * x['min_seconds']:.3f})"


def print_run(row: dict) -> None:
    nf = row["numpy_frame"]["median_seconds"]
    print(f"\nrun {row['run']}: numpy frame ({row['numpy_frame_form']}) {ms(row['numpy_frame'])}")
    for label in ("f64", "f32"):
        o = row[f"ours_frame_{label}"]
        t = o["frame"]["median_seconds"]
        mc = o["memcpy"]
        line = f"  ours frame, {label} bases {ms(o['frame'])}   numpy / ours {nf / t:5.2f}x"
        if mc:
            line += f"   memcpy of {mc['bytes'] / 1e6:.1f} MB {ms(mc)}   ours / memcpy {t / mc['median_seconds']:5.2f}"
        print(line)
    ne, nm = row["numpy_batch_einsum"]["median_seconds"], row["numpy_batch_matmul"]["median_seconds"]
    print(f"  numpy batch {BATCH}, einsum {ms(row['numpy_batch_einsum'])}, matmul {ms(row['numpy_batch_matmul'])}")
    for label in ("f64", "f32"):
        o = row[f"ours_batch_{label}"]["frame"]
        t = o["median_seconds"]
        print(f"  ours batch {BATCH}, {label} bases {ms(o)}   numpy einsum / ours {ne / t:5.2f}x"
              f"   numpy matmul / ours {nm / t:5.2f}x")


def print_summary(rows: list[dict]) -> None:
    def spread(values: list[float]) -> str:
        return f"{min(values):.2f}x .. {max(values):.2f}x (median {statistics.median(values):.2f}x)"

    print(f"\nsummary over {len(rows)} runs (ratios of medians):")
    for label in ("f64", "f32"):
        frame = [r["numpy_frame"]["median_seconds"] / r[f"ours_frame_{label}"]["frame"]["median_seconds"] for r in rows]
        print(f"  frame, {label} bases: numpy / ours {spread(frame)}")
        mc = [r[f"ours_frame_{label}"]["frame"]["median_seconds"] / r[f"ours_frame_{label}"]["memcpy"]["median_seconds"]
              for r in rows if r[f"ours_frame_{label}"]["memcpy"]]
        if mc:
            print(f"  frame, {label} bases: ours / memcpy {spread(mc)}")
        for blend in ("einsum", "matmul"):
            b = [r[f"numpy_batch_{blend}"]["median_seconds"] / r[f"ours_batch_{label}"]["frame"]["median_seconds"]
                 for r in rows]
            print(f"  batch {BATCH}, {label} bases: numpy {blend} / ours {spread(b)}")


if __name__ == "__main__":
    sys.exit(main())
