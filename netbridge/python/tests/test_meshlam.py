"""The meshlam Python package: results equal the `meshlam` command line's and libigl's, outputs
own the engine's buffers, DLPack producers are viewed without a copy, and hostile arrays raise
Python exceptions.

The CLI comparisons run the binary named by MESHLAM_BIN (default: target/release/meshlam of the
repository); they are skipped when it is missing, unless MESHLAM_REQUIRE_CLI=1 (CI).
"""

from __future__ import annotations

import json
import os
import subprocess
import threading
from pathlib import Path

import numpy as np
import pytest
import scipy.sparse as sp

import meshlam

ROOT = Path(__file__).resolve().parents[3]


def meshlam_bin() -> Path:
    b = Path(os.environ.get("MESHLAM_BIN", ROOT / "target" / "release" / "meshlam"))
    if not b.is_file():
        if os.environ.get("MESHLAM_REQUIRE_CLI") == "1":
            pytest.fail(f"the meshlam binary {b} is missing")
        pytest.skip(f"the meshlam binary {b} is not built")
    return b


def run(*args) -> str:
    r = subprocess.run([str(meshlam_bin()), *map(str, args)], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    return r.stdout


def write_obj(path: Path, v, f) -> None:
    with open(path, "w") as fh:
        for p in v:
            fh.write("v %.17g %.17g %.17g\n" % (p[0], p[1], p[2]))
        for t in f:
            fh.write(f"f {t[0] + 1} {t[1] + 1} {t[2] + 1}\n")


def read_obj(path: Path):
    v, f = [], []
    for line in open(path):
        parts = line.split()
        if parts and parts[0] == "v":
            v.append([float(x) for x in parts[1:4]])
        elif parts and parts[0] == "f":
            f.append([int(x.split("/")[0]) - 1 for x in parts[1:4]])
    return np.array(v), np.array(f)


@pytest.fixture(scope="module")
def head():
    return meshlam.load_model("builtin")


@pytest.fixture(scope="module")
def hair(head):
    return head.synthetic_hair_offsets(0.05)


class DLPackOnly:
    """A CPU tensor that is not a NumPy array, only a DLPack producer (as torch or JAX)."""

    def __init__(self, a: np.ndarray):
        self._a = a

    def __dlpack__(self, **kwargs):
        return self._a.__dlpack__(**kwargs)

    def __dlpack_device__(self):
        return self._a.__dlpack_device__()


# ---------------------------------------------------------------- equal to the command line


def test_correct_topology_equals_meshlam_correct(tmp_path, head, hair):
    v, f = head.template, head.faces
    deformed = v + hair
    write_obj(tmp_path / "in.obj", deformed, f)
    write_obj(tmp_path / "ref.obj", v, f)
    report = json.loads(
        run("correct", tmp_path / "in.obj", tmp_path / "out.obj", "--max-edge", 0.01,
            "--reference", tmp_path / "ref.obj", "--provenance", tmp_path / "p.npz", "--json")
    )
    c = meshlam.correct_topology(deformed, f, 0.01, reference=v)
    cv, cf = read_obj(tmp_path / "out.obj")
    # The OBJ holds 17 significant digits (repr), so positions match to the last bit.
    np.testing.assert_array_equal(c.vertices, cv)
    np.testing.assert_array_equal(c.faces, cf)
    p = sp.load_npz(tmp_path / "p.npz")
    assert (abs(c.provenance - p) > 0).nnz == 0
    for k, val in report.items():
        if k != "seconds":
            assert c.report[k] == val, k
    # P reproduces the output from the input, and face / corner provenance are consistent.
    np.testing.assert_allclose(c.provenance @ deformed, c.vertices, atol=1e-12)
    assert c.face_provenance.shape == (len(c.faces),)
    assert c.corner_provenance.shape == (3 * len(c.faces), 3 * len(f))
    np.testing.assert_allclose(np.asarray(c.corner_provenance.sum(axis=1)).ravel(), 1.0)


def test_inspect_and_repair_equal_the_command_line(tmp_path):
    # A bowtie (non-manifold vertex), a duplicate face, a flipped face and an out-of-range index.
    v = np.array([[0.0, 0, 0], [1, 0, 0], [0.5, 1, 0], [0, 2, 0], [1, 2, 0], [2, 0, 0]])
    f = np.array([[0, 1, 2], [2, 4, 3], [1, 2, 0], [1, 5, 2], [0, 1, 9]])
    write_obj(tmp_path / "bad.obj", v, f)
    want = json.loads(run("inspect", tmp_path / "bad.obj", "--json"))
    got = meshlam.inspect(v, f)
    assert got == want
    assert got["out_of_range_indices"] == 1 and not got["clean"]
    want = json.loads(run("repair", tmp_path / "bad.obj", tmp_path / "fixed.obj", "--json"))
    r = meshlam.repair(v, f)
    assert r.report == want
    rv, rf = read_obj(tmp_path / "fixed.obj")
    np.testing.assert_array_equal(r.vertices, rv)
    np.testing.assert_array_equal(r.faces, rf)
    np.testing.assert_array_equal(r.vertices, v[r.vertex_map])
    # Negative indices are reported and dropped, not refused.
    assert meshlam.repair(v, np.array([[0, 1, 2], [0, -1, 2]])).report["repaired"]["dropped_faces"] == 1


def test_isotropic_remesh_equals_meshlam_remesh(tmp_path, head):
    v, f = head.template, head.faces
    write_obj(tmp_path / "h.obj", v, f)
    want = json.loads(run("remesh", tmp_path / "h.obj", tmp_path / "r.obj", "--target-edge", 0.01,
                          "--iterations", 3, "--provenance", tmp_path / "p.npz", "--json"))
    got = meshlam.isotropic_remesh(v, f, 0.01, iterations=3)
    rv, rf = read_obj(tmp_path / "r.obj")
    np.testing.assert_array_equal(got.vertices, rv)
    np.testing.assert_array_equal(got.faces, rf)
    assert (abs(got.provenance - sp.load_npz(tmp_path / "p.npz")) > 0).nnz == 0
    for k, val in want.items():
        if k != "seconds":
            assert got.report[k] == val, k


def test_continuous_steps_compose_and_carry_the_edge_length(head):
    v, f = head.template, head.faces
    lengths = np.full(len(v), 0.008)
    s1 = meshlam.continuous_remesh_step(v, f, lengths, locked=head.regions["left_eyeball"])
    np.testing.assert_allclose(s1.provenance @ v, s1.vertices, atol=1e-12)
    np.testing.assert_allclose(np.asarray(s1.provenance.sum(axis=1)).ravel(), 1.0, atol=1e-12)
    assert s1.report["splits"] + s1.report["collapses"] > 0
    assert s1.edge_length.shape == (len(s1.vertices),)
    # Locked vertices are kept exactly.
    eye = head.regions["left_eyeball"]
    kept = {tuple(p) for p in s1.vertices}
    assert all(tuple(p) in kept for p in v[eye])
    s2 = meshlam.continuous_remesh_step(s1.vertices, s1.faces, s1.edge_length)
    total = s2.provenance @ s1.provenance
    np.testing.assert_allclose(total @ v, s2.vertices, atol=1e-12)
    with pytest.raises(meshlam.MeshlamError, match="edge_length"):
        meshlam.continuous_remesh_step(v, f, np.ones(3))
    with pytest.raises(meshlam.MeshlamError):
        meshlam.continuous_remesh_step(v, f, -1.0)


def test_pose_equals_meshlam_pose(tmp_path, head):
    rng = np.random.default_rng(3)
    params = {
        "shape": rng.normal(size=(3, head.n_shape)),
        "expression": rng.normal(size=(3, head.n_expression)),
        "pose": 0.2 * rng.normal(size=(3, 3 * head.n_joints)),
        "translation": rng.normal(size=(3, 3)) * 0.01,
    }
    np.savez(tmp_path / "p.npz", **params)
    run("pose", "builtin", "--params", tmp_path / "p.npz", "--out", tmp_path / "posed.npy")
    want = np.load(tmp_path / "posed.npy")
    got = head.pose(**params)
    assert got.shape == want.shape == (3, head.n_vertices, 3)
    np.testing.assert_allclose(got, want, rtol=0, atol=1e-6 if want.dtype == np.float32 else 1e-12)


def test_closest_points_equal_meshlam_closest(tmp_path, head):
    v, f = head.template, head.faces
    q = v[::97] + 0.003
    write_obj(tmp_path / "m.obj", v, f)
    np.save(tmp_path / "q.npy", q)
    run("closest", tmp_path / "m.obj", "--points", tmp_path / "q.npy", "--out", tmp_path / "c.npz")
    want = np.load(tmp_path / "c.npz")
    got = meshlam.closest_points(v, f, q)
    for k in ["face", "barycentric", "point", "sqr_distance"]:
        np.testing.assert_array_equal(got[k], want[k], err_msg=k)


def test_rerig_equals_meshlam_rerig(tmp_path, head, hair):
    np.save(tmp_path / "d.npy", hair)
    report = json.loads(run("rerig", "builtin", "--offsets", tmp_path / "d.npy", "--iterations", 2,
                            "--out", tmp_path / "rig.npz", "--json"))
    r = head.rerig(hair, iterations=2)
    z = np.load(tmp_path / "rig.npz")
    np.testing.assert_array_equal(r.model.template, z["v_template"])
    p = sp.csr_matrix((z["provenance_data"], z["provenance_indices"], z["provenance_indptr"]),
                      shape=tuple(z["provenance_shape"]))
    assert (abs(r.provenance - p) > 0).nnz == 0
    assert r.report["steps"][0]["vertices_out"] == report["steps"][0]["vertices_out"]
    assert r.report["regressor_exact"] and report["regressor_exact"]
    np.testing.assert_array_equal(r.clipped_offsets[0], z["clipped_offsets"])


def test_a_callable_supplies_each_iterations_offsets(head, hair):
    seen = []

    def network(iteration, template):
        seen.append((iteration, template.shape))
        return np.zeros_like(template) if iteration > 1 else hair

    r = head.rerig(network, iterations=2)
    assert [s[0] for s in seen] == [1, 2]
    assert seen[0][1] == (head.n_vertices, 3) and seen[1][1][0] > head.n_vertices
    assert r.provenance.shape == (r.model.n_vertices, head.n_vertices)
    np.testing.assert_allclose(np.asarray(r.provenance.sum(axis=1)).ravel(), 1.0, atol=1e-12)
    # A failing callable raises its own exception, not a crash.
    with pytest.raises(ZeroDivisionError):
        head.rerig(lambda i, t: 1 / 0, iterations=1)
    with pytest.raises(meshlam.MeshlamError):
        head.rerig(lambda i, t: np.full_like(t, np.nan), iterations=1)


def test_the_avatar_export_writes_a_glb(tmp_path, head):
    rep = head.export_gltf(tmp_path / "a.glb", animation="demo")
    data = (tmp_path / "a.glb").read_bytes()
    assert data[:4] == b"glTF" and rep["morph_targets"] > 0 and rep["frames"] > 0


# ---------------------------------------------------------------- against libigl


def test_operators_equal_libigl(head):
    igl = pytest.importorskip("igl")
    v, f = head.template, head.faces
    np.testing.assert_allclose(meshlam.cotan_laplacian(v, f).toarray(), igl.cotmatrix(v, f).toarray(), atol=1e-10)
    m = meshlam.mass_matrix(v, f, "voronoi").diagonal()
    mi = igl.massmatrix(v, f, igl.MASSMATRIX_TYPE_VORONOI).diagonal()
    np.testing.assert_allclose(m, mi, rtol=1e-10, atol=1e-16)
    a = meshlam.uniform_laplacian(len(v), f)
    adj = igl.adjacency_matrix(f)
    want = adj - sp.diags(np.asarray(adj.sum(axis=1), dtype=np.float64).ravel())
    assert abs(a - want).max() == 0


def test_laplacian_loss_is_the_papers_formula_with_its_exact_gradient(head):
    v, f = head.template, head.faces
    n = len(v)
    adj = sp.csr_matrix((np.ones(3 * len(f) * 2), (np.r_[f[:, 0], f[:, 1], f[:, 2], f[:, 1], f[:, 2], f[:, 0]],
                                                   np.r_[f[:, 1], f[:, 2], f[:, 0], f[:, 0], f[:, 1], f[:, 2]])),
                        shape=(n, n))
    adj.data[:] = 1.0
    adj.sum_duplicates()
    adj.data[:] = 1.0
    deg = np.asarray(adj.sum(axis=1)).ravel()
    k = sp.eye(n) - sp.diags(1.0 / deg) @ adj
    loss = meshlam.LaplacianLoss(f, n_vertices=n)
    value, grad = loss(v)
    want = float(np.sum((k @ v) ** 2))
    assert abs(value - want) <= 1e-12 * max(1.0, want)
    np.testing.assert_allclose(grad, 2 * (k.T @ (k @ v)), atol=1e-12)
    values, g = loss(np.stack([v, 2 * v]).astype(np.float32))
    assert g.dtype == np.float32 and g.shape == (2, n, 3)
    np.testing.assert_allclose(values, [want, 4 * want], rtol=1e-5)


# ---------------------------------------------------------------- zero copy


def owner(a: np.ndarray) -> str:
    """The type of the object that owns an array's memory (through any chain of views)."""
    while isinstance(a.base, np.ndarray):
        a = a.base
    return type(a.base).__name__


def test_outputs_own_rust_buffers_and_inputs_are_not_copied(head):
    v = head.template
    assert owner(v) == "PySliceContainer"
    c = meshlam.correct_topology(v, head.faces, 0.02)
    for a in [c.vertices, c.faces, c.face_provenance, c.provenance.data, c.provenance.indices]:
        assert owner(a) == "PySliceContainer", a
    assert owner(head.pose(expression=np.ones(2))) == "PySliceContainer"
    # The wrapper hands a contiguous float64 array through as is, and a DLPack producer as a
    # view of the same memory.
    from meshlam import _points

    assert _points(v, "v") is v
    view = meshlam._numpy(DLPackOnly(v), "v")
    assert np.shares_memory(view, v)
    np.testing.assert_array_equal(
        meshlam.closest_points(DLPackOnly(v), DLPackOnly(head.faces), DLPackOnly(v[:3]))["point"], v[:3]
    )


def test_jax_arrays_are_used_through_dlpack(head, hair):
    jax = pytest.importorskip("jax")
    jnp = jax.numpy
    v32 = jnp.asarray(head.template + hair, dtype=jnp.float32)  # JAX's default precision
    f = jnp.asarray(head.faces, dtype=jnp.int32)
    view = meshlam._numpy(v32, "v")
    assert np.shares_memory(view, np.from_dlpack(v32))
    got = meshlam.correct_topology(v32, f, 0.01, reference=jnp.asarray(head.template, dtype=jnp.float32))
    want = meshlam.correct_topology(np.asarray(v32), np.asarray(f), 0.01,
                                    reference=np.asarray(head.template, dtype=np.float32))
    np.testing.assert_array_equal(got.vertices, want.vertices)
    assert (abs(got.provenance - want.provenance) > 0).nnz == 0
    value, grad = meshlam.LaplacianLoss(f, n_vertices=head.n_vertices)(v32[None])
    assert grad.dtype == np.float32 and grad.shape == (1, head.n_vertices, 3)
    assert np.isfinite(value).all()


def test_the_gil_is_released_during_the_work(head):
    # While one long call runs, a Python thread keeps counting; with the GIL held it could not.
    v, f = head.template, head.faces
    count = [0]
    running = threading.Event()
    done = threading.Event()

    def counter():
        running.set()
        while not done.is_set():
            count[0] += 1

    t = threading.Thread(target=counter)
    t.start()
    running.wait()
    before = count[0]
    meshlam.isotropic_remesh(v, f, 0.006, iterations=4)
    during = count[0] - before
    done.set()
    t.join()
    assert during > 1000, during


def test_calls_from_threads_give_the_same_results(head):
    v, f = head.template, head.faces
    want = meshlam.correct_topology(v, f, 0.01).vertices
    out = [None] * 4

    def work(i):
        out[i] = meshlam.correct_topology(v, f, 0.01).vertices

    threads = [threading.Thread(target=work, args=(i,)) for i in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    for o in out:
        np.testing.assert_array_equal(o, want)


def test_a_callback_may_call_the_engine_again_and_its_exception_propagates(head, hair):
    inner = []

    def network(iteration, template):
        inner.append(head.rerig(hair, iterations=1).model.n_vertices)  # re-entrant, same model
        return np.zeros_like(template)

    r = head.rerig(network, iterations=1)
    assert inner and r.model.n_vertices > 0

    class Stop(Exception):
        pass

    def stop(iteration, template):
        raise Stop("from the callback")

    with pytest.raises(Stop, match="from the callback"):
        head.rerig(stop, iterations=2)
    with pytest.raises(KeyboardInterrupt):
        head.rerig(lambda i, t: (_ for _ in ()).throw(KeyboardInterrupt()), iterations=1)
    with pytest.raises(ValueError, match="iterations"):
        head.rerig(hair, iterations=0)
    with pytest.raises(ValueError, match="no field"):
        head.rerig([])


# ---------------------------------------------------------------- hostile arrays


def test_wrong_shapes_and_dtypes_raise_value_errors_naming_the_argument(head):
    v, f = head.template, head.faces
    with pytest.raises(ValueError, match="vertices"):
        meshlam.correct_topology(v[:, :2], f, 0.01)
    with pytest.raises(ValueError, match="vertices"):
        meshlam.correct_topology(v.astype(np.int64), f, 0.01)
    with pytest.raises(ValueError, match="faces"):
        meshlam.correct_topology(v, f.astype(np.float64), 0.01)
    with pytest.raises(ValueError, match="faces"):
        meshlam.cotan_laplacian(v, f[:, :2])
    with pytest.raises(ValueError, match="points"):
        meshlam.closest_points(v, f, "not an array")
    with pytest.raises(ValueError, match="kind"):
        meshlam.mass_matrix(v, f, "lumped")
    with pytest.raises(ValueError, match="shape"):
        head.pose(shape=np.zeros((2, head.n_shape + 1)))
    with pytest.raises(ValueError, match="rows"):
        head.pose(shape=np.zeros((2, 3)), expression=np.zeros((3, 3)))


def test_engine_errors_are_meshlam_error_subclasses_by_kind(head):
    for kind in (meshlam.InputError, meshlam.MeshError, meshlam.RigError):
        assert issubclass(kind, meshlam.MeshlamError) and issubclass(kind, ValueError)
    v, f = head.template, head.faces
    # A refused mesh, a refused rig, an unreadable file: one subclass each, not another.
    with pytest.raises(meshlam.MeshError, match="max_edge"):
        meshlam.correct_topology(v, f, -1.0)
    with pytest.raises(meshlam.RigError, match="5 rows"):
        head.rerig(np.zeros((5, 3)))
    with pytest.raises(meshlam.InputError, match="no_such_model"):
        meshlam.load_model("no_such_model.npz")
    bad = f.copy()
    bad[7, 1] = len(v) + 5
    with pytest.raises(meshlam.MeshError):
        meshlam.cotan_laplacian(v, bad)


def test_engine_refusals_raise_meshlam_errors(head):
    v, f = head.template, head.faces
    bad = f.copy()
    bad[7, 1] = len(v) + 5
    with pytest.raises(meshlam.MeshlamError):
        meshlam.cotan_laplacian(v, bad)
    neg = f.copy()
    neg[3, 0] = -1
    with pytest.raises(ValueError, match="face 3"):
        meshlam.mass_matrix(v, neg)
    # A non-finite vertex is repaired as the command line repairs it: its faces are dropped,
    # and the report says so.
    nan = v.copy()
    nan[11, 2] = np.nan
    c = meshlam.correct_topology(nan, f, 0.01)
    assert c.report["import_dropped_faces"] > 0 and np.isfinite(c.vertices).all()
    with pytest.raises(meshlam.MeshlamError):
        meshlam.correct_topology(v, f, -1.0)
    with pytest.raises(meshlam.MeshlamError):
        meshlam.load_model("no_such_model.npz")
    with pytest.raises(ValueError):
        head.pose(expression=np.full(3, np.inf))


def test_non_contiguous_empty_and_huge_declared_arrays_never_crash(head):
    v, f = head.template, head.faces
    # Non-contiguous views are copied to C order: same result as the contiguous arrays.
    wide = np.zeros((len(v), 6))
    wide[:, ::2] = v
    np.testing.assert_array_equal(
        meshlam.closest_points(wide[:, ::2], np.asfortranarray(f), v[:4])["point"],
        meshlam.closest_points(v, f, v[:4])["point"],
    )
    # Empty inputs give empty results, or an error when there is nothing to query.
    e3, ef = np.zeros((0, 3)), np.zeros((0, 3), dtype=np.int64)
    c = meshlam.correct_topology(e3, ef, 0.01)
    assert c.vertices.shape == (0, 3) and c.provenance.shape == (0, 0)
    assert meshlam.cotan_laplacian(e3, ef).shape == (0, 0)
    with pytest.raises(meshlam.MeshlamError, match="no faces"):
        meshlam.closest_points(e3, ef, v[:2])
    assert meshlam.closest_points(v, f, np.zeros((0, 3)))["face"].shape == (0,)
    # A broadcast view declaring terabytes is refused without allocating them.
    huge = np.broadcast_to(np.zeros(3), (1 << 40, 3))
    with pytest.raises(ValueError, match="refusing"):
        meshlam.closest_points(v, f, huge)
    huge_f = np.broadcast_to(np.zeros(3, dtype=np.int32), (1 << 40, 3))
    with pytest.raises(ValueError, match="refusing"):
        meshlam.mass_matrix(v, huge_f)
    # float16 input is widened exactly, not refused; integer indices of any width are accepted.
    v16 = v.astype(np.float16)
    h = meshlam.closest_points(v16, f.astype(np.uint16), v16[:2])
    np.testing.assert_array_equal(h["point"], v16[:2].astype(np.float64))
    # Unaligned and big-endian buffers are copied to aligned native arrays, not misread.
    raw = b"\0" + v[:4].tobytes()
    unaligned = np.frombuffer(raw, dtype=np.float64, offset=1).reshape(4, 3)
    assert not unaligned.flags.aligned
    np.testing.assert_array_equal(meshlam.closest_points(v, f, unaligned)["point"],
                                  meshlam.closest_points(v, f, v[:4])["point"])
    big = v[:4].astype(">f8")
    np.testing.assert_array_equal(meshlam.closest_points(v, f, big)["point"],
                                  meshlam.closest_points(v, f, v[:4])["point"])
    # The native layer refuses what it cannot read instead of reading it as empty.
    with pytest.raises(ValueError, match="aligned"):
        meshlam._native.passthrough(unaligned)
    # Declared sizes the inputs do not back are refused before allocating.
    with pytest.raises(ValueError, match="limit"):
        meshlam.uniform_laplacian(2**32 - 1, np.zeros((0, 3), dtype=np.int64))
    with pytest.raises(ValueError, match="limit"):
        meshlam.LaplacianLoss(np.array([[0, 1, 4294967294]]))
    with pytest.raises(ValueError, match="limit"):
        head.pose(shape=np.zeros((2**40, 0)))
    loss = meshlam.LaplacianLoss(f, n_vertices=len(v))
    with pytest.raises(ValueError, match="shape"):
        loss(np.zeros((2, 2, 3)))
    with pytest.raises(ValueError, match="1-D"):
        meshlam.correct_topology(v, f, 0.01, locked=np.zeros((2, 2), dtype=np.int64))


# ---------------------------------------------------------------- rasterization and texture space


def front_camera(size: int = 128) -> dict:
    # 0.6 m in front of the built-in head, looking back along -z (OpenCV: R flips y and z).
    return dict(fx=size * 2.5, fy=size * 2.5, cx=size / 2, cy=size / 2, width=size, height=size,
                R=np.diag([1.0, -1.0, -1.0]), t=[0.0, 0.0, 0.6])


def test_rasterize_equals_ray_casting_and_meshlam_rasterize(tmp_path, head):
    cam = front_camera()
    v, f = head.template, head.faces
    r = meshlam.rasterize(v, f, cam)
    assert r["face_id"].shape == (128, 128) and r["barycentric"].shape == (128, 128, 3)
    # Pixel-centre rays through the package's own BVH (an independent intersector).
    cols, rows = np.meshgrid(np.arange(128) + 0.5, np.arange(128) + 0.5)
    d_cam = np.stack([(cols - 64) / cam["fx"], (rows - 64) / cam["fy"], np.ones_like(cols)], -1).reshape(-1, 3)
    rot = np.asarray(cam["R"])
    d = d_cam @ rot
    o = np.broadcast_to(-rot.T @ np.asarray(cam["t"]), d.shape).copy()
    hits = meshlam.ray_cast(v, f, o, d)
    ids = r["face_id"].reshape(-1)
    same = (ids == hits["face"]) & (ids >= 0)
    assert same.sum() > 0.98 * (ids >= 0).sum()
    assert np.abs(r["barycentric"].reshape(-1, 3)[same] - hits["barycentric"][same]).max() < 1e-9
    assert np.allclose(r["depth"].reshape(-1)[same], hits["t"][same], rtol=1e-9)
    # The same buffers as the command line's.
    obj = tmp_path / "head.obj"
    write_obj(obj, v, f)
    (tmp_path / "cam.json").write_text(json.dumps({k: np.asarray(x).tolist() for k, x in cam.items()}))
    run("rasterize", str(obj), "--camera", str(tmp_path / "cam.json"), "--out", str(tmp_path / "r.npz"))
    z = np.load(tmp_path / "r.npz")
    assert np.array_equal(z["face_id"], r["face_id"])
    assert np.array_equal(z["barycentric"], r["barycentric"])


def test_unwrap_then_render_gives_back_the_photo_and_sample_uv_reads_the_atlas(head):
    cam = front_camera()
    v, f = head.template, head.faces
    uvs, uv_faces = head.uv_layout
    flat = meshlam.render(v, f, cam)
    photo = np.repeat(flat["image"], 3, axis=2)
    baked = meshlam.unwrap(v, f, uvs, uv_faces, cam, photo, size=512)
    assert baked["texture"].shape == (512, 512, 3) and baked["seen"].sum() > 5000
    assert baked["seen"].sum() <= baked["texels_on_faces"]
    back = meshlam.render(v, f, cam, uvs, uv_faces, baked["texture"])
    mask = back["mask"] & flat["mask"]
    err = np.abs(back["image"][..., 0] - flat["image"][..., 0])[mask]
    assert np.median(err) < 0.02, np.median(err)
    # A feature map equal to u everywhere samples to each vertex's mean u.
    u_map = np.tile(((np.arange(64) + 0.5) / 64).astype(np.float32), (64, 1))[:, :, None]
    s = meshlam.sample_uv(u_map, f, uvs, uv_faces, head.n_vertices)
    corner_u = uvs[uv_faces.reshape(-1), 0].clip(0.5 / 64, 1 - 0.5 / 64)
    want = np.zeros(head.n_vertices)
    count = np.zeros(head.n_vertices)
    np.add.at(want, f.reshape(-1), corner_u)
    np.add.at(count, f.reshape(-1), 1)
    used = count > 0
    assert np.abs(s[used, 0] - want[used] / count[used]).max() < 1e-5
    with pytest.raises(ValueError, match="go together"):
        meshlam.render(v, f, cam, uvs, None, None)
    with pytest.raises(ValueError, match="camera"):
        meshlam.rasterize(v, f, {"fx": 1})
    with pytest.raises(meshlam.MeshlamError):
        meshlam.unwrap(v, f, uvs, uv_faces[:10], cam, photo, size=64)



FLAME_SYNTH = ROOT / "tests" / "fixtures" / "flame" / "synthetic"


def test_load_model_takes_flames_side_files():
    pkl = FLAME_SYNTH / "py2_p2.pkl"
    bare = meshlam.load_model(pkl)
    assert bare.regions == {} and bare.uv_layout is None
    full = meshlam.load_model(
        pkl,
        masks=FLAME_SYNTH / "masks.pkl",
        uvs=FLAME_SYNTH / "texture.npz",
        eyelids=(FLAME_SYNTH / "l_eyelid.npy", FLAME_SYNTH / "r_eyelid.npy"),
    )
    assert len(full.regions) == 7 and full.uv_layout is not None
    # The eyelid blendshapes move the posed mesh; the bare model has none to apply.
    assert not np.array_equal(full.pose(eyelids=[1.0, 0.0]), full.pose())
    with pytest.raises(ValueError):
        bare.pose(eyelids=[1.0, 0.0])
    # Offsets on a model without regions are refused, not clipped at the face limit.
    d = np.tile([0.0, 0.06, 0.0], (bare.n_vertices, 1))
    with pytest.raises(meshlam.RigError, match="no part regions"):
        bare.rerig(d, iterations=1, max_edge=10.0)
    assert full.rerig(d, iterations=1, max_edge=10.0).model.n_vertices >= full.n_vertices
    with pytest.raises(meshlam.InputError):
        meshlam.load_model(pkl, eyelids=FLAME_SYNTH / "l_eyelid.npy")
    with pytest.raises(meshlam.InputError):
        meshlam.load_model(pkl, masks=FLAME_SYNTH / "no_such_masks.pkl")
