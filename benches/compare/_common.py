"""Helpers shared by the comparison scripts in this directory (not a script itself): where our
binary is, the torus inputs and their sizes, OBJ writing and reading, and the timing statistics.

numpy is imported inside the functions that need it, never at import time: lbs_vs_numpy.py sets
the BLAS thread variables before numpy is first imported.
"""

from __future__ import annotations

import os
import statistics
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent.parent
# (label, tube segments n, ring segments m): 2 n m faces.
SIZES = {"10k": (100, 50), "100k": (316, 158), "1m": (1000, 500)}
BUILD_HINT = "run `cargo build --release -p netbridge --bin meshlam`"


def default_binary() -> Path:
    """$MESHLAM_BIN, else target/release/meshlam under $CARGO_TARGET_DIR (relative: to the repo
    root) or the repo root."""
    if os.environ.get("MESHLAM_BIN"):
        return Path(os.environ["MESHLAM_BIN"])
    target = Path(os.environ.get("CARGO_TARGET_DIR") or REPO / "target")
    if not target.is_absolute():
        target = REPO / target
    return target / "release" / "meshlam"


def have_binary(binary: Path, prog: str) -> bool:
    """False (after saying so on stderr, with how to build it) when `binary` is not a file."""
    if binary.is_file():
        return True
    print(f"{prog}: no binary at {binary}; {BUILD_HINT}", file=sys.stderr)
    return False


def parse_sizes(text: str, prog: str) -> list[str] | None:
    """The labels of a comma-separated --sizes value, or None (after saying so on stderr) when
    one is not in SIZES."""
    labels = [s.strip().lower() for s in text.split(",") if s.strip()]
    unknown = [s for s in labels if s not in SIZES]
    if unknown:
        print(f"{prog}: unknown sizes {unknown}; choose from {list(SIZES)}", file=sys.stderr)
        return None
    return labels


def binary_and_sizes(meshlam: Path | None, sizes: str, prog: str) -> tuple[Path, list[str]] | None:
    """Our binary (`--meshlam`, else `default_binary()`) and the size labels of `--sizes`, or None
    (after saying why on stderr) when the binary is missing or a size is unknown."""
    binary = meshlam or default_binary()
    if not have_binary(binary, prog):
        return None
    labels = parse_sizes(sizes, prog)
    if labels is None:
        return None
    return binary, labels


def torus(n: int, m: int):
    """A closed torus (R = 1, r = 0.3) with n x m quads split into 2 n m triangles."""
    import numpy as np

    u = 2 * np.pi * np.arange(n) / n
    w = 2 * np.pi * np.arange(m) / m
    uu, ww = np.meshgrid(u, w, indexing="ij")
    r = 1 + 0.3 * np.cos(ww)
    v = np.stack([r * np.cos(uu), r * np.sin(uu), 0.3 * np.sin(ww)], axis=-1).reshape(-1, 3)
    return v.astype(np.float64), torus_faces(n, m)


def torus_faces(n: int, m: int):
    """The 2 n m triangles (int64) of n x m quads closed in both directions, vertex (i, j) at
    index i m + j."""
    import numpy as np

    i, j = np.meshgrid(np.arange(n), np.arange(m), indexing="ij")
    a = i * m + j
    b = ((i + 1) % n) * m + j
    c = ((i + 1) % n) * m + (j + 1) % m
    d = i * m + (j + 1) % m
    f = np.concatenate([np.stack([a, b, c], -1).reshape(-1, 3), np.stack([a, c, d], -1).reshape(-1, 3)])
    return f.astype(np.int64)


def write_obj(path: Path, v, f) -> None:
    """Positions with 17 significant digits (exact round trip) and 1-based triangles."""
    import numpy as np

    with open(path, "w") as out:
        np.savetxt(out, v, fmt="v %.17g %.17g %.17g")
        np.savetxt(out, f + 1, fmt="f %d %d %d")


def read_obj(path: Path):
    """Positions (float64, N x 3) and fan-triangulated faces (int64, 0-based, F x 3) of an OBJ
    file: the oracles' reader (`tests/oracles/_fixtures.py`), so benches and oracles read a
    file alike."""
    sys.path.insert(0, str(REPO / "tests" / "oracles"))
    from _fixtures import read_obj as oracle_read_obj

    return oracle_read_obj(Path(path))


def stats(times: list[float]) -> dict:
    """Median and minimum of measured seconds."""
    return {"median_seconds": statistics.median(times), "min_seconds": min(times)}


def timed(fn, repeat: int) -> dict:
    """One warm-up call of `fn`, then `repeat` timed calls: their `stats`."""
    fn()
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return stats(times)


def ratio(theirs: float, ours: float) -> float:
    """theirs / ours (ours is faster when > 1); infinite when ours took no time."""
    return theirs / ours if ours > 0 else float("inf")
