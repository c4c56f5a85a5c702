#!/usr/bin/env python3
"""Live check of `meshlam rerig` and `meshlam transfer` from the outside: numpy recomputes the
defining property of a carried rig from the files alone, and body-models (FLAME code) animates
the output.

    rerig_check.py [--meshlam BIN]

Cases:
  * the built-in head, 2 iterations of a hair-like field small enough that nothing is clipped;
  * a synthetic FLAME pickle (Python-2 protocol-2 layout, chumpy stubs, 300 + 100 components:
    the built-in head's own padded with noise, see flame_synthetic.py) with a 5 cm hair-like
    field and a limits file, 1 iteration;
  * `meshlam transfer` of the built-in rig onto an isotropic remeshing of its template.

For each rerig output (npz, open layout + provenance_* + clipped_offsets) it checks, in numpy:
P has rows summing to 1 and no negative entry; v_template = P (T + D); shapedirs, posedirs and
weights are P times the input's; for random identity and expression coefficients the joints
J' (T' + S' beta) equal J (T + S beta) within 1e-9; the numpy LBS of the new rig equals
skinning with P W and the original joints applied to P times the old unposed mesh within 1e-9;
`meshlam pose` on the output equals the numpy LBS within 1e-10 and body-models within 1e-5
(its float32). Prints one line per check and a closing `N passed, M failed`.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np
import scipy.sparse as sp

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _fixtures import meshlam_binary  # noqa: E402
from flame_parity import body_models_batch, lbs_numpy, rodrigues  # noqa: E402
from flame_synthetic import Ch, py2_dumps  # noqa: E402

RESULTS = {"passed": 0, "failed": 0}


def check(name: str, ok: bool, detail: str = "") -> None:
    RESULTS["passed" if ok else "failed"] += 1
    print(f"{'ok  ' if ok else 'FAIL'} {name}" + (f": {detail}" if detail else ""))


def run(exe: Path, *args: str) -> subprocess.CompletedProcess:
    return subprocess.run([str(exe), *args], capture_output=True, text=True)


def vertex_normals(v: np.ndarray, f: np.ndarray) -> np.ndarray:
    fn = np.cross(v[f[:, 1]] - v[f[:, 0]], v[f[:, 2]] - v[f[:, 0]])
    n = np.zeros_like(v)
    for k in range(3):
        np.add.at(n, f[:, k], fn)
    return n / np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-300)


def hair_field(v: np.ndarray, f: np.ndarray, scalp: np.ndarray, amplitude: float) -> np.ndarray:
    """Outward along the normals of the scalp vertices, fading in over its lowest 30 %."""
    n = vertex_normals(v, f)
    y = v[scalp, 1]
    t = np.clip((y - y.min()) / (0.3 * (y.max() - y.min())), 0.0, 1.0)
    d = np.zeros_like(v)
    d[scalp] = amplitude * (t * t * (3 - 2 * t))[:, None] * n[scalp]
    return d


def provenance(z) -> sp.csr_matrix:
    shape = tuple(int(x) for x in z["provenance_shape"])
    return sp.csr_matrix((z["provenance_data"], z["provenance_indices"], z["provenance_indptr"]), shape=shape)


def model_arrays(z) -> dict:
    return {k: np.asarray(z[k]) for k in ["v_template", "f", "shapedirs", "posedirs", "J_regressor", "weights", "kintree_table"]}


def carried_skinning(old: dict, offsets: np.ndarray, P, new: dict, shape, expression, pose, translation):
    """Skinning with P W and the original joints of P times the old rig's unposed mesh."""
    S = old["shapedirs"]
    beta = np.zeros(S.shape[2])
    beta[: len(shape)] = shape
    beta[300 : 300 + len(expression)] = expression
    v_shaped = old["v_template"] + S @ beta
    J = old["J_regressor"] @ v_shaped
    K = J.shape[0]
    R = [rodrigues(pose[3 * k : 3 * k + 3]) for k in range(K)]
    feat = np.concatenate([(R[k] - np.eye(3)).reshape(-1) for k in range(1, K)])
    unposed = v_shaped + offsets + (feat @ old["posedirs"].reshape(-1, feat.shape[0]).T).reshape(-1, 3)
    parents = old["kintree_table"][0].astype(np.int64)
    G = [None] * K
    for k in range(K):
        local = np.eye(4)
        local[:3, :3] = R[k]
        local[:3, 3] = J[k] - (J[parents[k]] if k else 0.0)
        G[k] = local if k == 0 else G[parents[k]] @ local
    A = np.stack(G)
    A[:, :3, 3] -= np.einsum("kij,kj->ki", A[:, :3, :3], J)
    x = P @ unposed
    W = P @ old["weights"]
    Tv = np.einsum("vk,kij->vij", W, A)
    out = np.einsum("vij,vj->vi", Tv, np.c_[x, np.ones(len(x))])[:, :3]
    return out + translation


def verify_rerig(tag: str, exe: Path, old: dict, out: Path, total_offsets: np.ndarray | None, tmp: Path) -> None:
    z = np.load(out)
    new = model_arrays(z)
    P = provenance(z)
    n_in = old["v_template"].shape[0]
    check(f"{tag}: P is N_out x N_in", P.shape == (new["v_template"].shape[0], n_in), f"{P.shape}")
    rows = np.asarray(P.sum(1)).ravel()
    check(f"{tag}: rows of P sum to 1, no negative entry",
          np.abs(rows - 1).max() <= 1e-12 and (P.data >= 0).all(), f"max |sum - 1| {np.abs(rows - 1).max():.2e}")
    offsets = total_offsets if total_offsets is not None else z["clipped_offsets"]
    d = np.abs(new["v_template"] - P @ (old["v_template"] + offsets)).max()
    check(f"{tag}: v_template = P (T + D)", d <= 1e-12, f"max diff {d:.2e}")
    for key in ["shapedirs", "posedirs"]:
        a = new[key].reshape(new[key].shape[0], -1)
        b = P @ old[key].reshape(n_in, -1)
        d = np.abs(a - b).max() if a.shape == b.shape else float("inf")
        check(f"{tag}: {key} = P {key}", d <= 1e-12, f"max diff {d:.2e}")
    d = np.abs(new["weights"] - P @ old["weights"]).max()
    check(f"{tag}: weights = P W", d <= 1e-12, f"max diff {d:.2e}")
    rng = np.random.default_rng(11)
    n_shape = int(z["meshlam_n_shape"]) if "meshlam_n_shape" in z.files else 300
    n_expr = new["shapedirs"].shape[2] - 300 if new["shapedirs"].shape[2] > 300 else 0
    worst_j, worst_p = 0.0, 0.0
    params = []
    for _ in range(3):
        p = {
            "shape": rng.uniform(-1, 1, n_shape),
            "expression": rng.uniform(-1, 1, n_expr),
            "pose": rng.uniform(-0.3, 0.3, 15),
            "translation": rng.uniform(-0.05, 0.05, 3),
        }
        params.append(p)
        for m_old, m_new in [(old, new)]:
            beta = np.zeros(m_old["shapedirs"].shape[2])
            beta[:n_shape] = p["shape"]
            beta[300 : 300 + n_expr] = p["expression"]
            j_old = m_old["J_regressor"] @ (m_old["v_template"] + m_old["shapedirs"] @ beta)
            j_new = m_new["J_regressor"] @ (m_new["v_template"] + m_new["shapedirs"] @ beta)
            worst_j = max(worst_j, np.abs(j_old - j_new).max())
        ours = lbs_numpy(new, p["shape"], p["expression"], p["pose"], p["translation"])
        hand = carried_skinning(old, offsets, P, new, p["shape"], p["expression"], p["pose"], p["translation"])
        worst_p = max(worst_p, np.abs(ours - hand).max())
    check(f"{tag}: joints of the new rig are the original ones", worst_j <= 1e-9, f"max diff {worst_j:.2e} m")
    check(f"{tag}: posed = skinning with P W and the original joints of P x old", worst_p <= 1e-9,
          f"max diff {worst_p:.2e} m")
    batch = {k: np.stack([p[k] for p in params]) for k in params[0]}
    pf = tmp / f"{tag}-params.npz"
    np.savez(pf, **batch)
    posed = tmp / f"{tag}-posed.npy"
    r = run(exe, "pose", str(out), "--params", str(pf), "--out", str(posed))
    check(f"{tag}: meshlam pose on the output", r.returncode == 0, r.stderr.strip())
    if r.returncode == 0:
        ref = np.stack([lbs_numpy(new, p["shape"], p["expression"], p["pose"], p["translation"]) for p in params])
        got = np.load(posed)
        d = np.abs(got - ref).max() if got.shape == ref.shape else float("inf")
        check(f"{tag}: meshlam pose = numpy LBS of the output", d <= 1e-10, f"max diff {d:.2e}")
        padded = dict(batch)
        padded["shape"] = np.concatenate([batch["shape"], np.zeros((len(params), 300 - n_shape))], axis=1)
        bm = body_models_batch(out, padded)
        d = np.abs(bm - ref).max() if bm.shape == ref.shape else float("inf")
        check(f"{tag}: body-models animates the output (float32)", d <= 1e-5, f"max diff {d:.2e}")


def builtin_case(exe: Path, tmp: Path) -> dict:
    conv = tmp / "builtin.npz"
    r = run(exe, "convert-model", "builtin", str(conv))
    check("convert-model builtin", r.returncode == 0, r.stderr.strip())
    z = np.load(conv)
    old = model_arrays(z)
    d = hair_field(old["v_template"], old["f"].astype(np.int64), z["region_scalp"], 0.01)
    offsets = tmp / "hair.npy"
    np.save(offsets, d.astype(np.float32))
    d = np.load(offsets).astype(np.float64)
    out = tmp / "builtin-rig.npz"
    r = run(exe, "rerig", "builtin", "--offsets", str(offsets), "--iterations", "2", "--max-edge", "0.006",
            "--out", str(out), "--json")
    check("rerig builtin, 2 iterations", r.returncode == 0, r.stderr.strip())
    if r.returncode != 0:
        return {}
    rep = json.loads(r.stdout)
    check("rerig builtin: nothing clipped, splits made, regressor exact",
          rep["clipped"] == 0 and rep["steps"][0]["correction"]["splits"] > 0 and rep["regressor_exact"],
          f"clipped {rep['clipped']}, vertices {rep['vertices_in']} -> {rep['vertices_out']}")
    verify_rerig("builtin", exe, old, out, d, tmp)
    return z


def flame_pickle_case(exe: Path, tmp: Path, builtin: dict) -> tuple | None:
    rng = np.random.default_rng(5)
    n = builtin["v_template"].shape[0]
    s, e = int(builtin["meshlam_n_shape"]), int(builtin["meshlam_n_expression"])
    sd = builtin["shapedirs"]
    shapedirs = np.concatenate([sd[:, :, :s], rng.uniform(-1e-3, 1e-3, (n, 3, 300 - s)),
                                sd[:, :, 300:300 + e], rng.uniform(-1e-3, 1e-3, (n, 3, 100 - e))], axis=2)
    reg = builtin["J_regressor"]
    model = {
        "v_template": builtin["v_template"],
        "f": builtin["f"].astype(np.uint32),
        "shapedirs": shapedirs,
        "posedirs": builtin["posedirs"].astype(np.float64),
        "J_regressor": sp.csc_matrix(reg),
        "weights": builtin["weights"],
        "kintree_table": np.array([[4294967295, 0, 1, 1, 1], [0, 1, 2, 3, 4]], dtype=np.int64),
        "J": reg @ builtin["v_template"],
        "bs_style": "lbs",
        "bs_type": "lrotmin",
    }
    d = dict(model)
    for k in ["v_template", "shapedirs", "posedirs", "weights", "J"]:
        d[k] = Ch(model[k])
    pkl = tmp / "flame_synthetic.pkl"
    pkl.write_bytes(py2_dumps(d))
    field = hair_field(model["v_template"], model["f"].astype(np.int64), builtin["region_scalp"], 0.05)
    offsets = tmp / "flame-hair.npz"
    np.savez(offsets, offsets=field)
    limits = tmp / "limits.json"
    limits.write_text(json.dumps({"mode": "per-axis", "default": 0.03, "groups": []}))
    out = tmp / "flame-rig.npz"
    r = run(exe, "rerig", str(pkl), "--offsets", str(offsets), "--limits", str(limits), "--out", str(out), "--json")
    check("rerig of a synthetic FLAME pickle (400 components)", r.returncode == 0, r.stderr.strip())
    old = {k: (v.toarray() if sp.issparse(v) else np.asarray(v)) for k, v in model.items() if k not in ("bs_style", "bs_type")}
    if r.returncode != 0:
        return pkl, old
    rep = json.loads(r.stdout)
    check("rerig FLAME pickle: offsets clipped to 3 cm, splits made, regressor exact",
          rep["clipped"] > 0 and rep["steps"][0]["correction"]["splits"] > 0 and rep["regressor_exact"],
          f"clipped {rep['clipped']}, vertices {rep['vertices_in']} -> {rep['vertices_out']}, "
          f"residual {rep['regressor_max_residual']:.2e} m, {rep['seconds']:.2f} s")
    verify_rerig("flame-pickle", exe, old, out, None, tmp)
    return pkl, old


def transfer_check(tag: str, exe: Path, source: str, old: dict, n_shape: int, target: Path, tmp: Path) -> None:
    out = tmp / f"{tag}-transferred.npz"
    r = run(exe, "transfer", source, str(target), "--out", str(out), "--json")
    check(f"{tag}: transfer onto the remeshed template", r.returncode == 0, r.stderr.strip())
    if r.returncode != 0:
        return
    rep = json.loads(r.stdout)
    check(f"{tag}: transfer: most vertices matched, regressor exact",
          rep["matched"] >= 0.9 * rep["vertices"] and rep["regressor_exact"],
          f"{rep['matched']} of {rep['vertices']} matched, {rep['inpainted']} inpainted, "
          f"residual {rep['regressor_max_residual']:.2e} m, {rep['seconds']:.2f} s")
    new = model_arrays(np.load(out))
    rng = np.random.default_rng(3)
    beta = np.zeros(old["shapedirs"].shape[2])
    beta[:n_shape] = rng.uniform(-1, 1, n_shape)
    beta[300:] = rng.uniform(-1, 1, old["shapedirs"].shape[2] - 300)
    j_old = old["J_regressor"] @ (old["v_template"] + old["shapedirs"] @ beta)
    j_new = new["J_regressor"] @ (new["v_template"] + new["shapedirs"] @ beta)
    d = np.abs(j_old - j_new).max()
    check(f"{tag}: transfer: the skeleton is the source's", d <= 1e-9, f"max diff {d:.2e} m")
    w = new["weights"]
    check(f"{tag}: transfer: weights non-negative, rows sum to 1",
          (w >= 0).all() and np.abs(w.sum(1) - 1).max() <= 1e-12)


def transfer_case(exe: Path, tmp: Path, builtin: dict, flame: tuple | None) -> None:
    head = tmp / "head.obj"
    r = run(exe, "pose", "builtin", "--out", str(head))
    check("pose builtin -> OBJ", r.returncode == 0, r.stderr.strip())
    target = tmp / "remeshed.obj"
    r = run(exe, "remesh", str(head), str(target), "--target-edge", "0.008")
    check("remesh the template", r.returncode == 0, r.stderr.strip())
    transfer_check("builtin", exe, "builtin", model_arrays(builtin), int(builtin["meshlam_n_shape"]), target, tmp)
    if flame is not None:
        pkl, model = flame
        transfer_check("flame-pickle", exe, str(pkl), model, 300, target, tmp)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--meshlam", type=Path)
    a = ap.parse_args()
    exe = a.meshlam or meshlam_binary()
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        builtin = builtin_case(exe, tmp)
        if builtin:
            flame = flame_pickle_case(exe, tmp, builtin)
            transfer_case(exe, tmp, builtin, flame)
    print(f"{RESULTS['passed']} passed, {RESULTS['failed']} failed")
    return 1 if RESULTS["failed"] else 0


if __name__ == "__main__":
    sys.exit(main())
