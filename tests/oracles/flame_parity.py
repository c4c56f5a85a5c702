#!/usr/bin/env python3
"""LBS parity on the synthetic FLAME files: float64 numpy (the FLAME formulas, as smplx's
lbs.py computes them), the body-models package (float32), and `meshlam pose`.

    flame_parity.py --out DIR [--synth SYNTH]   pose, compare, and write params.npz,
                                                expected_numpy.npy, expected_body_models.npy
                                                into DIR. Without --synth a FLAME-size (5023 v)
                                                synthetic model is generated into DIR first
                                                (CI's live run); the committed set is
                                                --out tests/fixtures/flame/parity
                                                --synth tests/fixtures/flame/synthetic
    flame_parity.py --check DIR                 recompute DIR's expectations from the committed
                                                synthetic model and compare (drift check)

Checks, each printed: zero parameters give the template; body-models (reading the pickle) vs
numpy f64 <= 1e-5; our `meshlam convert-model` npz holds the pickle's exact arrays under
FLAME's keys and body-models loads it to the same arrays (posed within 1e-6, its f32 rounding); `meshlam pose MODEL --params P.npz --out POSED.npy` vs numpy f64 <= 1e-10 and vs
body-models <= 1e-5 (skipped, and said so, while this meshlam has no `pose` subcommand); and
body-models reading `meshlam convert-model builtin` poses the built-in head like `meshlam pose
builtin` (<= 1e-5).
tests/tests/flame_parity.rs checks rig::lbs against the written expectations offline
(MESHLAM_FLAME_PARITY=DIR; DIR/py2_p2.pkl is the model when present). Prints
'N passed, M failed'. The meshlam binary is $MESHLAM_BIN if set, else built with
`cargo build --workspace --profile test --bins --tests` (the build of `cargo test --workspace`).
"""
import argparse
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent.parent
sys.path.insert(0, str(HERE))
from _fixtures import meshlam_binary  # noqa: E402

SYNTH = ROOT / "tests" / "fixtures" / "flame" / "synthetic"
TOL_NUMPY = 1e-10
TOL_BODY_MODELS = 1e-5


def rodrigues(r):
    theta = np.linalg.norm(r + 1e-8)
    k = r / theta
    K = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
    return np.eye(3) + np.sin(theta) * K + (1.0 - np.cos(theta)) * (K @ K)


def lbs_numpy(m, shape, expression, pose, translation):
    """One parameter set, float64, exactly the FLAME formulas."""
    T = m["v_template"]
    S = m["shapedirs"]
    n_shape = 300
    beta = np.zeros(S.shape[2])
    beta[: len(shape)] = shape
    beta[n_shape : n_shape + len(expression)] = expression
    v_shaped = T + S @ beta
    J = m["J_regressor"] @ v_shaped
    parents = m["kintree_table"][0].astype(np.int64)
    K = J.shape[0]
    R = [rodrigues(pose[3 * k : 3 * k + 3]) for k in range(K)]
    feat = np.concatenate([(R[k] - np.eye(3)).reshape(-1) for k in range(1, K)])
    P = m["posedirs"].reshape(-1, feat.shape[0]).T
    v_posed = v_shaped + (feat @ P).reshape(-1, 3)
    G = [None] * K
    for k in range(K):
        local = np.eye(4)
        local[:3, :3] = R[k]
        if k == 0:
            local[:3, 3] = J[0]
            G[k] = local
        else:
            p = parents[k]
            local[:3, 3] = J[k] - J[p]
            G[k] = G[p] @ local
    A = np.stack(G)
    A[:, :3, 3] -= np.einsum("kij,kj->ki", A[:, :3, :3], J)
    W = m["weights"]
    Tv = np.einsum("vk,kij->vij", W, A)
    vh = np.concatenate([v_posed, np.ones((v_posed.shape[0], 1))], axis=1)
    out = np.einsum("vij,vj->vi", Tv, vh)[:, :3]
    return out + translation


def make_params(batch=4, seed=7):
    rng = np.random.default_rng(seed)
    p = {
        "shape": rng.normal(0.0, 1.0, size=(batch, 300)),
        "expression": rng.normal(0.0, 1.0, size=(batch, 100)),
        "pose": rng.uniform(-0.4, 0.4, size=(batch, 15)),
        "translation": rng.uniform(-0.05, 0.05, size=(batch, 3)),
    }
    for v in p.values():
        v[0] = 0.0
    return p


def numpy_batch(m, p):
    return np.stack(
        [lbs_numpy(m, p["shape"][b], p["expression"][b], p["pose"][b], p["translation"][b]) for b in range(len(p["pose"]))]
    )


def body_models_batch(model_path, p):
    from body_models.flame.numpy import FLAME

    flame = FLAME(model_path=str(model_path))
    out = flame.forward_vertices(
        p["pose"][:, 3:].reshape(-1, 4, 3).astype(np.float32),
        head_rotation=p["pose"][:, :3].astype(np.float32),
        shape=p["shape"].astype(np.float32),
        expression=p["expression"].astype(np.float32),
        global_translation=p["translation"].astype(np.float32),
    )
    return np.asarray(out, dtype=np.float64)


def meshlam_checks(pkl, p, ref, bm, check):
    exe = meshlam_binary()
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        conv = tmp / "model.npz"
        r = subprocess.run([str(exe), "convert-model", str(pkl), str(conv)], capture_output=True, text=True)
        check("meshlam convert-model", r.returncode == 0, r.stderr.strip())
        if r.returncode == 0:
            # Our npz holds FLAME's keys with exactly the pickle's values ...
            ours = np.load(conv)
            exp = np.load(pkl.parent / "model_expected.npz")
            same = all(k in ours.files and np.array_equal(ours[k], exp[k]) for k in exp.files)
            check("convert-model npz has FLAME's keys with the pickle's exact values", same)
            # ... body-models loads it unchanged: the same model inputs as from the pickle ...
            from body_models.flame._io import load_model_data

            a, b = load_model_data(pkl), load_model_data(conv)
            keys = ["v_template", "faces", "lbs_weights", "shapedirs", "exprdirs", "posedirs", "j_shapedirs", "j_exprdirs"]
            same = all(np.array_equal(getattr(a, k), getattr(b, k)) for k in keys)
            check("body-models loads our npz to the same arrays as the pickle", same)
            # ... and poses it the same up to its own float32 rounding (its csc.toarray() is
            # Fortran-ordered, so its float32 J_regressor @ v_template rounds differently).
            bm2 = body_models_batch(conv, p)
            d = np.abs(bm2 - bm).max()
            check("body-models on our npz vs on the pkl", d <= 1e-6, f"max diff {d:.3e} (<= 1e-6)")
        if subprocess.run([str(exe), "help", "pose"], capture_output=True).returncode != 0:
            print("skip meshlam pose: this meshlam has no pose subcommand yet")
            return
        params = tmp / "params.npz"
        np.savez(params, **p)
        posed = tmp / "posed.npy"
        r = subprocess.run(
            [str(exe), "pose", str(pkl), "--params", str(params), "--out", str(posed)], capture_output=True, text=True
        )
        check("meshlam pose", r.returncode == 0, r.stderr.strip())
        if r.returncode == 0:
            ours = np.load(posed)
            ok_shape = ours.shape == ref.shape
            d = np.abs(ours - ref).max() if ok_shape else float("inf")
            check("meshlam pose vs numpy f64", ok_shape and d <= TOL_NUMPY, f"max diff {d:.3e} (<= {TOL_NUMPY}), shape {ours.shape}")
            d = np.abs(ours - bm).max() if ok_shape else float("inf")
            check("meshlam pose vs body-models", ok_shape and d <= TOL_BODY_MODELS, f"max diff {d:.3e} (<= {TOL_BODY_MODELS})")


def builtin_head_checks(check):
    """The built-in head through FLAME code: `meshlam convert-model builtin` pads its 24 identity
    components to FLAME's 300 so body-models splits shape and expression right; body-models posing
    that file must match `meshlam pose builtin` within its float32 rounding."""
    exe = meshlam_binary()
    rng = np.random.default_rng(7)
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        conv = tmp / "builtin.npz"
        r = subprocess.run([str(exe), "convert-model", "builtin", str(conv)], capture_output=True, text=True)
        check("meshlam convert-model builtin", r.returncode == 0, r.stderr.strip())
        if r.returncode != 0:
            return
        z = np.load(conv)
        s, e = int(z["meshlam_n_shape"]), int(z["meshlam_n_expression"])
        check("builtin npz: expression components start at column 300", z["shapedirs"].shape[2] == 300 + e)
        b = 3
        p = {
            "shape": rng.normal(size=(b, s)),
            "expression": rng.normal(size=(b, e)) * 0.8,
            "pose": rng.normal(size=(b, 15)) * 0.1,
            "translation": rng.normal(size=(b, 3)) * 0.01,
        }
        params = tmp / "params.npz"
        np.savez(params, **p)
        posed = tmp / "posed.npy"
        r = subprocess.run(
            [str(exe), "pose", "builtin", "--params", str(params), "--out", str(posed)], capture_output=True, text=True
        )
        check("meshlam pose builtin", r.returncode == 0, r.stderr.strip())
        if r.returncode != 0:
            return
        padded = dict(p)
        padded["shape"] = np.concatenate([p["shape"], np.zeros((b, 300 - s))], axis=1)
        bm = body_models_batch(conv, padded)
        ours = np.load(posed)
        d = np.abs(ours - bm).max() if ours.shape == bm.shape else float("inf")
        check("body-models on the builtin npz vs meshlam pose builtin", d <= TOL_BODY_MODELS, f"max diff {d:.3e}")


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    g = ap.add_mutually_exclusive_group(required=True)
    g.add_argument("--out", type=Path)
    g.add_argument("--check", type=Path)
    ap.add_argument("--synth", type=Path, default=None)
    ap.add_argument("--no-meshlam", action="store_true")
    args = ap.parse_args()

    if args.check is not None:
        synth = args.synth or SYNTH
    elif args.synth is not None:
        synth = args.synth
    else:
        sys.path.insert(0, str(HERE))
        import flame_synthetic

        synth = args.out
        flame_synthetic.write_all(synth, 5023, py3_variants=False)
        print(f"generated a 5023-vertex synthetic FLAME model in {synth}")

    z = np.load(synth / "model_expected.npz")
    m = {k: z[k] for k in z.files}
    p = make_params()
    ref = numpy_batch(m, p)
    results = []

    def check(name, ok, detail=""):
        results.append(bool(ok))
        print(f"{'ok  ' if ok else 'FAIL'} {name} {detail}")

    check("numpy: zero parameters give v_template", np.abs(ref[0] - m["v_template"]).max() < 1e-12)
    pkl = synth / "py2_p2.pkl"
    bm = body_models_batch(pkl, p)
    d = np.abs(bm - ref).max()
    check("body-models(pkl) vs numpy f64", d <= TOL_BODY_MODELS, f"max diff {d:.3e} (<= {TOL_BODY_MODELS})")
    if not args.no_meshlam:
        meshlam_checks(pkl, p, ref, bm, check)
        builtin_head_checks(check)

    if args.check is not None:
        d = args.check
        old = np.load(d / "params.npz")
        check("params.npz unchanged", all(np.array_equal(old[k], p[k]) for k in p))
        e = np.load(d / "expected_numpy.npy")
        diff = np.abs(e - ref).max() if e.shape == ref.shape else float("inf")
        check("expected_numpy.npy unchanged", diff <= 1e-12, f"max diff {diff:.3e}")
        e = np.load(d / "expected_body_models.npy")
        diff = np.abs(e - bm).max() if e.shape == bm.shape else float("inf")
        check("expected_body_models.npy unchanged", diff <= 1e-6, f"max diff {diff:.3e}")
    else:
        out = args.out
        out.mkdir(parents=True, exist_ok=True)
        np.savez(out / "params.npz", **p)
        np.save(out / "expected_numpy.npy", ref)
        np.save(out / "expected_body_models.npy", bm)
        print(f"wrote parity fixtures to {out}")

    failed = results.count(False)
    print(f"{len(results) - failed} passed, {failed} failed")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
