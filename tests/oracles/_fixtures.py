"""Helpers shared by the oracle scripts (not a script itself): OBJ writing and reading that keep
every float exact and the file's vertex numbering, pymeshlab's topological measures, the
drift comparison of a regenerated fixture with the committed one, and the cargo commands that
reuse the build of `cargo test --workspace`.
"""

from __future__ import annotations

import math
import os
import subprocess
from pathlib import Path

import numpy as np


ROOT = Path(__file__).resolve().parent.parent.parent

# Cargo resolves the dependencies' features per invocation: `-p PACKAGE` takes that package's
# features only, and `--bins` alone leaves out the dev-dependencies' ones. Either compiles every
# dependency again after `cargo test --workspace`; `--workspace` with the tests reuses its build.
CARGO_TEST_BUILD = ["cargo", "build", "-q", "--workspace", "--profile", "test", "--bins", "--tests"]


def cargo_test(test: str) -> list[str]:
    """`cargo test` of one integration test, on the build of `cargo test --workspace`."""
    return ["cargo", "test", "-q", "--workspace", "--test", test]


def meshlam_binary(binary: str | None = None) -> Path:
    """BINARY, else $MESHLAM_BIN, else meshlam built in the test profile on the tests' build."""
    if binary:
        return Path(binary)
    if os.environ.get("MESHLAM_BIN"):
        return Path(os.environ["MESHLAM_BIN"])
    subprocess.run(CARGO_TEST_BUILD, cwd=ROOT, check=True)
    target = Path(os.environ.get("CARGO_TARGET_DIR", "target"))
    if not target.is_absolute():
        target = ROOT / target
    return target / "debug" / "meshlam"


def fmt_float(x: float) -> str:
    """Python's shortest round-trip repr; "nan", "inf", "-inf" for non-finite values."""
    if math.isnan(x):
        return "nan"
    if math.isinf(x):
        return "inf" if x > 0 else "-inf"
    return repr(float(x))


def write_obj(path: Path, positions: np.ndarray, faces: np.ndarray, header: list[str]) -> None:
    """OBJ with the `header` lines as comments, then the positions (`fmt_float`, exact) and the
    faces with 1-based indices. A raw index r < 0 is written as the relative index r - V, which
    an OBJ reader resolves (all vertices come first) to the same invalid 0-based index r."""
    n = len(positions)
    lines = [f"# {h}" for h in header]
    lines += ["v " + " ".join(fmt_float(c) for c in p) for p in positions]
    for f in faces:
        lines.append("f " + " ".join(str(int(r) + 1 if r >= 0 else int(r) - n) for r in f))
    path.write_text("\n".join(lines) + "\n")


def read_obj(path: Path, face_dtype=np.int64) -> tuple[np.ndarray, np.ndarray]:
    """Positions and fan-triangulated faces of an OBJ (file numbering kept, unlike loaders that
    merge or renumber vertices; `f a/b/c` tokens and relative indices allowed)."""
    v, f = [], []
    for line in path.read_text().splitlines():
        tok = line.split("#")[0].split()
        if not tok:
            continue
        if tok[0] == "v":
            v.append([float(x) for x in tok[1:4]])
        elif tok[0] == "f":
            idx = [int(t.split("/")[0]) for t in tok[1:]]
            idx = [i - 1 if i > 0 else len(v) + i for i in idx]
            f += [[idx[0], idx[k], idx[k + 1]] for k in range(1, len(idx) - 1)]
    return np.array(v, dtype=np.float64).reshape(-1, 3), np.array(f, dtype=face_dtype).reshape(-1, 3)


def pymeshlab_measures(v: np.ndarray, f: np.ndarray) -> dict:
    """pymeshlab's `get_topological_measures` of the mesh, with plain bools and ints."""
    import pymeshlab

    ms = pymeshlab.MeshSet()
    ms.add_mesh(pymeshlab.Mesh(vertex_matrix=np.ascontiguousarray(v, np.float64),
                               face_matrix=np.ascontiguousarray(f, np.int32)))
    m = ms.get_topological_measures()
    return {k: (bool(x) if isinstance(x, bool) else int(x)) for k, x in sorted(m.items())}


def numbers_close(a: float, b: float, rel: float = 1e-12, abs_tol: float = 0.0) -> bool:
    """Whether two numbers agree within `rel` relative or `abs_tol` absolute (equal infinities
    and, for NaN, both NaN count as agreeing). The one tolerance rule of every drift check."""
    if a == b or (math.isnan(a) and math.isnan(b)):
        return True
    return abs(a - b) <= max(rel * max(abs(a), abs(b)), abs_tol)


def arrays_close(x: np.ndarray, y: np.ndarray, rel: float = 1e-12, abs_tol: float = 0.0) -> bool:
    """`numbers_close` for arrays: the same dtype and shape, floats within the tolerance
    elementwise, everything else exactly equal."""
    if x.dtype != y.dtype or x.shape != y.shape:
        return False
    if np.issubdtype(x.dtype, np.floating):
        return bool(np.allclose(x, y, rtol=rel, atol=abs_tol, equal_nan=True))
    return bool(np.array_equal(x, y))


def compare(a, b, path="", rel: float = 1e-12, abs_tol: float = 0.0) -> list[str]:
    """Differences between two JSON trees; numbers by `numbers_close`."""
    if isinstance(a, dict) and isinstance(b, dict):
        out = []
        for k in sorted(set(a) | set(b)):
            if k not in a or k not in b:
                out.append(f"{path}/{k}: only in {'new' if k in a else 'committed'}")
            else:
                out += compare(a[k], b[k], f"{path}/{k}", rel, abs_tol)
        return out
    if isinstance(a, list) and isinstance(b, list):
        if len(a) != len(b):
            return [f"{path}: length {len(a)} != {len(b)}"]
        out = []
        for k, (x, y) in enumerate(zip(a, b)):
            out += compare(x, y, f"{path}[{k}]", rel, abs_tol)
        return out
    num = (int, float)
    if isinstance(a, num) and isinstance(b, num) and not isinstance(a, bool) and not isinstance(b, bool):
        if numbers_close(a, b, rel, abs_tol):
            return []
        return [f"{path}: {a} != {b}"]
    return [] if a == b else [f"{path}: {a!r} != {b!r}"]
