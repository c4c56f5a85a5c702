#!/usr/bin/env python3
"""The cost of the Python bridge (the `meshlam` package, netbridge/python): the same work called
from Python and timed inside Rust, in the same run.

  * `correct_topology` on the hair-like head (the built-in head plus a 5 cm field over the
    scalp, eps 0.01, folds judged against the template): `meshlam.correct_topology` from Python
    (argument checks, the GIL released, NumPy / SciPy outputs) against the identical Rust call
    (`correct_arrays`: import, correction, provenance mapped back) timed in Rust by
    `meshlam._native.bench_correct_topology`. Goal: Python costs at most 10 % more.
  * Handing a 5023 x 3 float64 array to the engine and getting a new one back
    (`meshlam._native.passthrough`; the copy inside is part of the cost). Goal: under 20 us.

Needs the package installed in the running interpreter (`pip install ./netbridge/python`).
Prints the figures (and writes them with --json); a missed goal is reported, never a failure.

    benches/compare/python_overhead.py [--repeat N] [--json OUT]
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import timeit

import numpy as np

try:
    import meshlam
    from meshlam import _native
except ImportError as e:  # pragma: no cover
    print(f"python_overhead: the meshlam package is not installed ({e})", file=sys.stderr)
    sys.exit(1)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--repeat", type=int, default=20)
    ap.add_argument("--json", type=str)
    args = ap.parse_args()

    head = meshlam.load_model("builtin")
    template, faces = head.template, head.faces
    deformed = template + head.synthetic_hair_offsets(0.05)

    def from_python():
        meshlam.correct_topology(deformed, faces, 0.01, reference=template)

    from_python()
    py_times = []
    rust_times = []
    # Interleave the two so drift (frequency, caches) hits both alike.
    for _ in range(args.repeat):
        t = timeit.default_timer()
        from_python()
        py_times.append(timeit.default_timer() - t)
        rust_times += _native.bench_correct_topology(deformed, faces, 0.01, template, 1)
    py_med, rust_med = statistics.median(py_times), statistics.median(rust_times)
    overhead = py_med / rust_med - 1.0

    a = np.random.default_rng(0).random((5023, 3))
    _native.passthrough(a)
    number = 2000
    per_call = min(timeit.repeat(lambda: _native.passthrough(a), number=number, repeat=5)) / number

    out = {
        "correct_topology_python_median_seconds": py_med,
        "correct_topology_rust_median_seconds": rust_med,
        "correct_topology_overhead": overhead,
        "correct_topology_goal": 0.10,
        "passthrough_5023x3_seconds": per_call,
        "passthrough_goal_seconds": 20e-6,
    }
    print(
        f"correct_topology on the hair-like head ({len(template)} v): Python {py_med * 1e3:.2f} ms, "
        f"Rust {rust_med * 1e3:.2f} ms, overhead {overhead * 100:+.1f} % (goal <= 10 %)"
        f"{'' if overhead <= 0.10 else '  MISSED'}"
    )
    print(
        f"a 5023 x 3 float64 array in and out: {per_call * 1e6:.1f} us (goal < 20 us)"
        f"{'' if per_call < 20e-6 else '  MISSED'}"
    )
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(out, fh, indent=2)
    return 0


if __name__ == "__main__":
    sys.exit(main())
