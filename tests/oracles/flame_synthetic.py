#!/usr/bin/env python3
"""Synthetic FLAME-format files with the real structure, and hostile pickles.

    flame_synthetic.py --out DIR [--vertices N]   write the files into DIR
    flame_synthetic.py --check DIR                regenerate (same vertex count) into a
                                                  temporary folder and compare with DIR

The committed set is `--out tests/fixtures/flame/synthetic --vertices 6`; the default vertex
count, 5023, is FLAME's (CI's live run; never committed). tests/tests/flame_pickle.rs reads DIR
through MESHLAM_FLAME_SYNTH. Files written:

* py2_p2.pkl: the way the published generic_model.pkl was written by Python 2 with protocol 2:
  every byte string and ASCII str as BINSTRING / SHORT_BINSTRING (a pickle._Pickler subclass),
  old module paths (numpy.core.multiarray._reconstruct, scipy.sparse.csc.csc_matrix,
  __builtin__.set, copy_reg), stub classes named chumpy.ch.Ch whose state dict holds 'x' and an
  empty '_dirty_vars' set, a real scipy csc J_regressor, kintree root 4294967295, the real key
  names and shapes: shapedirs (N, 3, 400), posedirs (N, 3, 36), J_regressor (5, N), weights
  (N, 5), f (F, 3) uint32, J (5, 3), bs_style 'lbs', bs_type 'lrotmin'.
* py3_p2.pkl, py3_p4.pkl, py3_p5.pkl: Python 3 re-saves of the same dict with the standard
  pickler (protocol 2: bytes as _codecs.encode(str, 'latin1'); protocol 4: BINBYTES;
  protocol 5: numpy's _frombuffer with an in-band BYTEARRAY8 buffer), numpy._core /
  scipy.sparse._csc paths, plain ndarrays instead of Ch for some keys.
* <name>.npz: every array of the model as numpy sees it after `pickle.load(encoding='latin1')`,
  keys prefixed by nothing (J_regressor stored dense).
* masks.pkl (Python 2 style dict region -> index array), texture.npz (vt, ft), l_eyelid.npy,
  r_eyelid.npy.
* hostile/*.pkl and hostile/expected.json: each forbidden global, truncated files, absurd
  declared sizes, deep nesting; expected.json names the error each must produce.

Random bases (fixed seeds) of the real FLAME shapes.
"""
import argparse
import io
import json
import pickle
import struct
import sys
import types
import warnings
from pathlib import Path

import numpy as np
import scipy.sparse as sp

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _fixtures import arrays_close  # noqa: E402

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent.parent
DEFAULT_OUT = ROOT / "tests" / "fixtures" / "flame" / "synthetic"

N_SHAPE, N_EXPR, N_JOINTS = 300, 100, 5
PARENTS = [4294967295, 0, 1, 1, 1]
REGIONS = ["face", "neck", "scalp", "boundary", "right_eyeball", "left_eyeball", "lips"]


# ---- stub chumpy classes, importable by name like the real ones --------------------------------
def _install_chumpy_stubs():
    chumpy = types.ModuleType("chumpy")
    ch = types.ModuleType("chumpy.ch")
    reordering = types.ModuleType("chumpy.reordering")

    class Ch(object):
        def __init__(self, x):
            self.__dict__["x"] = x
            self.__dict__["_dirty_vars"] = set()

    class Select(object):
        pass

    Ch.__module__ = "chumpy.ch"
    Ch.__qualname__ = Ch.__name__ = "Ch"
    Select.__module__ = "chumpy.reordering"
    Select.__qualname__ = Select.__name__ = "Select"
    ch.Ch = Ch
    reordering.Select = Select
    chumpy.ch = ch
    chumpy.reordering = reordering
    sys.modules.update({"chumpy": chumpy, "chumpy.ch": ch, "chumpy.reordering": reordering})
    return Ch


Ch = _install_chumpy_stubs()

# Module paths as Python 2 era numpy / scipy named them.
OLD_MODULES = {
    "numpy._core.multiarray": "numpy.core.multiarray",
    "numpy.core.multiarray": "numpy.core.multiarray",
    "scipy.sparse._csc": "scipy.sparse.csc",
    "builtins": "__builtin__",
    "copyreg": "copy_reg",
}


class Py2Pickler(pickle._Pickler):
    """Protocol 2 the way Python 2 wrote it: str and bytes as BINSTRING / SHORT_BINSTRING."""

    dispatch = pickle._Pickler.dispatch.copy()

    def _binstring(self, raw):
        n = len(raw)
        if n < 256:
            self.write(pickle.SHORT_BINSTRING + bytes([n]) + raw)
        else:
            self.write(pickle.BINSTRING + struct.pack("<i", n) + raw)

    def save_py2_bytes(self, obj):
        self._binstring(obj)
        self.memoize(obj)

    def save_py2_str(self, obj):
        if obj.isascii():
            self._binstring(obj.encode("latin1"))
            self.memoize(obj)
        else:
            raw = obj.encode("utf-8")
            self.write(pickle.BINUNICODE + struct.pack("<I", len(raw)) + raw)
            self.memoize(obj)

    dispatch[bytes] = save_py2_bytes
    dispatch[str] = save_py2_str

    def save_global(self, obj, name=None):
        if name is None:
            name = getattr(obj, "__qualname__", None) or obj.__name__
        module = pickle.whichmodule(obj, name)
        module = OLD_MODULES.get(module, module)
        self.write(pickle.GLOBAL + module.encode() + b"\n" + name.encode() + b"\n")
        self.memoize(obj)

    dispatch[type] = save_global
    dispatch[types.FunctionType] = save_global


def py2_dumps(obj):
    buf = io.BytesIO()
    Py2Pickler(buf, protocol=2).dump(obj)
    return buf.getvalue()


# ---- the synthetic model ----------------------------------------------------------------------
def grid_mesh(n):
    """A strip of triangles over n vertices (n >= 3), FLAME-like coordinates in metres."""
    k = max(2, n // 2)
    faces = []
    for i in range(k - 1):
        a, b, c, d = i, i + 1, k + i, k + i + 1
        if d < n:
            faces.append([a, c, b])
            faces.append([b, c, d])
    return np.array(faces, dtype=np.uint32)


def make_model(n, seed=5):
    rng = np.random.default_rng(seed)
    v_template = rng.uniform(-0.1, 0.1, size=(n, 3))
    v_template[:, 1] += 0.02
    shapedirs = rng.normal(0.0, 1e-3, size=(n, 3, N_SHAPE + N_EXPR))
    posedirs = rng.normal(0.0, 1e-3, size=(n, 3, 9 * (N_JOINTS - 1)))
    w = rng.uniform(0.0, 1.0, size=(n, N_JOINTS)) ** 3
    weights = w / w.sum(axis=1, keepdims=True)
    reg = np.zeros((N_JOINTS, n))
    for j in range(N_JOINTS):
        idx = rng.choice(n, size=min(4, n), replace=False)
        vals = rng.uniform(0.1, 1.0, size=len(idx))
        reg[j, idx] = vals / vals.sum()
    J_regressor = sp.csc_matrix(reg)
    kintree = np.array([PARENTS, list(range(N_JOINTS))], dtype=np.int64)
    f = grid_mesh(n)
    return {
        "v_template": v_template,
        "f": f,
        "shapedirs": shapedirs,
        "posedirs": posedirs,
        "J_regressor": J_regressor,
        "weights": weights,
        "kintree_table": kintree,
        "J": J_regressor @ v_template,
        "bs_style": "lbs",
        "bs_type": "lrotmin",
    }


def as_py2_file(model):
    """Chumpy objects where the published files have them."""
    d = dict(model)
    for k in ["v_template", "shapedirs", "posedirs", "weights", "J"]:
        d[k] = Ch(model[k])
    return d


def as_py3_file(model):
    d = dict(model)
    d["shapedirs"] = Ch(model["shapedirs"])
    return d


def expected_npz(path, model):
    arrays = {k: np.asarray(v) for k, v in model.items() if isinstance(v, np.ndarray)}
    arrays["J_regressor"] = model["J_regressor"].toarray()
    np.savez_compressed(path, **arrays)


def write_side_files(out, model, rng):
    n = model["v_template"].shape[0]
    masks = {}
    for i, name in enumerate(REGIONS):
        masks[name] = np.array(sorted({(i * 3 + k * 5) % n for k in range(4)}), dtype=np.int64)
    masks["lips"] = np.concatenate([masks["lips"], masks["lips"][:1]])  # repeats an index
    (out / "masks.pkl").write_bytes(py2_dumps(masks))
    np.savez(out / "masks_expected.npz", **masks)
    nf = model["f"].shape[0]
    vt = rng.uniform(0.0, 1.0, size=(n + 3, 2))
    ft = model["f"].astype(np.int64).copy()
    ft[0] = [n, n + 1, n + 2]  # a seam: the first face has UVs of its own
    np.savez(out / "texture.npz", vt=vt, ft=ft, mean=np.zeros((4, 4, 3)))
    np.save(out / "l_eyelid.npy", rng.normal(0.0, 1e-3, size=(n, 3)))
    np.save(out / "r_eyelid.npy", rng.normal(0.0, 1e-3, size=(n, 3)))
    assert nf == ft.shape[0]


# ---- hostile pickles --------------------------------------------------------------------------
def hostile(out, good):
    h = out / "hostile"
    h.mkdir(parents=True, exist_ok=True)
    expected = []

    def put(name, data, error, contains=""):
        (h / name).write_bytes(data)
        expected.append({"file": name, "error": error, "contains": contains})

    for module, name in [
        ("os", "system"),
        ("posix", "system"),
        ("builtins", "eval"),
        ("__builtin__", "eval"),
        ("builtins", "exec"),
        ("builtins", "getattr"),
        ("subprocess", "Popen"),
        ("numpy", "load"),
        ("numpy.core.multiarray", "scalar"),
        ("pickle", "loads"),
    ]:
        data = b"\x80\x02c" + module.encode() + b"\n" + name.encode() + b"\nX\x04\x00\x00\x00echo\x85R."
        put(f"global_{module}_{name}.pkl", data, "ForbiddenGlobal", f"{module}.{name}")
    # STACK_GLOBAL (protocol 4) spelling of os.system.
    data = b"\x80\x04\x8c\x02os\x8c\x06system\x93\x8c\x04echo\x85R."
    put("stack_global_os_system.pkl", data, "ForbiddenGlobal", "os.system")
    # _codecs.encode with a codec other than latin1.
    data = b"\x80\x02c_codecs\nencode\nX\x01\x00\x00\x00aX\x05\x00\x00\x00rot13\x86R."
    put("codecs_rot13.pkl", data, "Invalid", "latin1")
    # Truncated copies of the good file.
    for frac in [0.1, 0.5, 0.9, 0.999]:
        cut = int(len(good) * frac)
        put(f"truncated_{int(frac * 1000)}.pkl", good[:cut], "Truncated|DeclaredLength", "")
    put("truncated_no_stop.pkl", good[:-1], "Truncated", "")
    # Absurd declared sizes.
    put("binstring_2gb.pkl", b"\x80\x02T\xff\xff\xff\x7fabc.", "DeclaredLength", "BINSTRING")
    put("binbytes8_huge.pkl", b"\x80\x04\x8e" + struct.pack("<Q", 1 << 62) + b"abc.", "DeclaredLength", "BINBYTES8")
    put("binunicode_4gb.pkl", b"\x80\x02X\xff\xff\xff\xffabc.", "DeclaredLength", "BINUNICODE")
    put("long4_huge.pkl", b"\x80\x02\x8b\xff\xff\xff\x7f\x01.", "DeclaredLength", "LONG4")
    # An ndarray declaring 10^12 elements with a 16-byte payload.
    arr = np.zeros(2)
    raw = pickle.dumps(arr, protocol=2)
    fake = raw.replace(b"K\x02\x85", b"\x8a\x06\x00\x10\xa5\xd4\xe8\x00\x85")  # shape (2,) -> (10^12,)
    assert fake != raw
    put("ndarray_shape_huge.pkl", fake, "BadObject", "ndarray")
    # Deep nesting: 5000 nested lists.
    deep = b"\x80\x02" + b"]" * 5000 + b"a" * 4999 + b"."
    put("deep_nesting.pkl", deep, "Limit", "nesting depth")
    # Exponential sharing: a list containing itself twice, repeated.
    blow = b"\x80\x02K\x01" + b"2\x86" * 200 + b"."  # ((1,1),(1,1))... 2^200 leaves
    put("exponential_sharing.pkl", blow, "Limit", "values")
    # A list that contains itself.
    cyc = b"\x80\x02]q\x00h\x00a."
    put("self_reference.pkl", cyc, "Limit|BadObject", "")
    # Persistent ids and extension codes.
    put("persid.pkl", b"\x80\x02X\x01\x00\x00\x00xQ.", "Unsupported", "BINPERSID")
    put("ext1.pkl", b"\x80\x02\x82\x01.", "Unsupported", "EXT1")
    put("memo_missing.pkl", b"\x80\x02h\x07.", "Invalid", "memo")
    put("stack_underflow.pkl", b"\x80\x02a.", "Invalid", "underflow")
    (h / "expected.json").write_text(json.dumps(expected, indent=1) + "\n")
    return len(expected)


def write_all(out, n, py3_variants=True):
    """Writes every file (the Python 3 re-saves only if `py3_variants`); returns the number of
    hostile pickles."""
    out.mkdir(parents=True, exist_ok=True)
    model = make_model(n)
    good = py2_dumps(as_py2_file(model))
    (out / "py2_p2.pkl").write_bytes(good)
    expected_npz(out / "model_expected.npz", model)
    py3 = as_py3_file(model)
    for proto in [2, 4, 5] if py3_variants else []:
        (out / f"py3_p{proto}.pkl").write_bytes(pickle.dumps(py3, protocol=proto))
    write_side_files(out, model, np.random.default_rng(11))
    small = make_model(4)
    small["shapedirs"] = small["shapedirs"][:, :, :6]
    return hostile(out, py2_dumps(as_py2_file(small)))


PICKLES = ["py2_p2.pkl", "py3_p2.pkl", "py3_p4.pkl", "py3_p5.pkl"]


def load_variant(path):
    """What Python itself reads from a variant, chumpy objects replaced by their x."""
    d = pickle.loads(path.read_bytes(), encoding="latin1")
    out = {}
    for k, v in d.items():
        v = v.x if isinstance(v, Ch) else v
        out[k] = v.toarray() if sp.issparse(v) else v
    return out


def check(committed):
    results = []

    def case(name, ok):
        results.append(bool(ok))
        print(f"{'ok  ' if ok else 'FAIL'} {name}")

    exp = np.load(committed / "model_expected.npz")
    n = exp["v_template"].shape[0]
    import tempfile

    def same(x, y):
        # Floats within 1e-12 relative or 1e-15 absolute: another CPU's SIMD path may round
        # the normalised weights differently in the last bit. Everything else exactly.
        return arrays_close(x, y, rel=1e-12, abs_tol=1e-15)

    with tempfile.TemporaryDirectory() as tmp:
        fresh = Path(tmp)
        write_all(fresh, n)
        for name in ["model_expected.npz", "masks_expected.npz", "texture.npz"]:
            a, b = np.load(fresh / name), np.load(committed / name)
            case(f"{name} unchanged", sorted(a.files) == sorted(b.files) and all(same(a[k], b[k]) for k in a.files))
        for name in ["l_eyelid.npy", "r_eyelid.npy"]:
            case(f"{name} unchanged", same(np.load(fresh / name), np.load(committed / name)))
        a = json.loads((fresh / "hostile" / "expected.json").read_text())
        b = json.loads((committed / "hostile" / "expected.json").read_text())
        case("hostile/expected.json unchanged", a == b)
        for h in b:
            case(f"hostile/{h['file']} present", (committed / "hostile" / h["file"]).is_file())
    for name in PICKLES:
        d = load_variant(committed / name)
        same = all(
            np.array_equal(np.asarray(d[k]), exp[k]) and np.asarray(d[k]).dtype == exp[k].dtype for k in exp.files
        )
        case(f"{name}: Python's pickle reads exactly model_expected.npz", same)
        case(f"{name}: kintree root is 4294967295", int(d["kintree_table"][0, 0]) == 4294967295)
    py2 = (committed / "py2_p2.pkl").read_bytes()
    import pickletools

    ops = {op.name for op, _, _ in pickletools.genops(py2)}
    case(
        "py2_p2.pkl is Python-2 style (BINSTRING, no BINUNICODE / BINBYTES / _codecs)",
        {"BINSTRING", "SHORT_BINSTRING", "GLOBAL", "NEWOBJ", "BUILD"} <= ops
        and not ops & {"BINUNICODE", "SHORT_BINUNICODE", "BINBYTES", "SHORT_BINBYTES", "STACK_GLOBAL"}
        and b"_codecs" not in py2,
    )
    globals_ = {arg for op, arg, _ in pickletools.genops(py2) if op.name == "GLOBAL"}
    case(
        "py2_p2.pkl uses the old module paths",
        {"numpy.core.multiarray _reconstruct", "scipy.sparse.csc csc_matrix", "chumpy.ch Ch", "__builtin__ set"} <= globals_,
    )
    p2 = (committed / "py3_p2.pkl").read_bytes()
    case("py3_p2.pkl carries bytes as _codecs.encode", b"_codecs" in p2 and b"numpy._core" in p2)
    failed = results.count(False)
    print(f"{len(results) - failed} passed, {failed} failed")
    return 1 if failed else 0


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    g = ap.add_mutually_exclusive_group(required=True)
    g.add_argument("--out", type=Path)
    g.add_argument("--check", type=Path)
    ap.add_argument("--vertices", type=int, default=5023)
    args = ap.parse_args()
    warnings.filterwarnings("ignore", category=DeprecationWarning)
    if args.check is not None:
        return check(args.check)
    n_hostile = write_all(args.out, args.vertices)
    print(f"wrote {args.vertices}-vertex synthetic FLAME files and {n_hostile} hostile pickles to {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
