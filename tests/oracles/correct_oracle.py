#!/usr/bin/env python3
"""Topology-correction oracle: deformed meshes (grids with holes, icospheres, tori under smooth
and spiky fields, and the built-in head under the hair-like deformation), and for each what
pymeshlab's midpoint subdivision with the same edge threshold gives: its vertex count and the
topology measures of input and output. `correct_topology` must end with no more vertices and
the same topology (tests/tests/oracle_correct.rs).

Usage (inside the repo-root .venv, see setup_venv.sh):
    correct_oracle.py [--out DIR] [--meshlam BIN]
                                  write NAME.correct.json (default tests/fixtures/correct)
    correct_oracle.py --check DIR [--meshlam BIN]
                                  regenerate into a temp dir and compare with DIR (drift check)
    correct_oracle.py --check-ours BIN [--fixtures DIR]
                                  run `BIN correct IN OUT --max-edge EPS --reference REF --json
                                  --provenance P.npz` on every input and measure OUR output with
                                  pymeshlab (two-manifold, genus, components, holes as the input),
                                  trimesh (winding consistent; closed components `is_volume`,
                                  i.e. outward), numpy (max edge <= eps, V_out = P V_in, P rows sum
                                  to 1) and against the fixture (no more vertices than pymeshlab)

The head input needs `meshlam convert-model builtin OUT.npz`: BIN from --meshlam, else
$MESHLAM_BIN, else meshlam built by `cargo build --workspace --profile test --bins --tests` (the
build of `cargo test --workspace`, reused).

pymeshlab's `meshing_surface_subdivision_midpoint(threshold=PureValue(eps), iterations=k)`, as
measured here (pymeshlab 2025.7.post1, double precision):
- it splits an edge when its length is strictly greater than the threshold (a unit square cut by
  its diagonal: threshold 1.0 splits only the diagonal, 0.999999 every edge);
- one iteration splits every edge that is too long at its start, all at once, at the midpoint
  (one face becomes 2, 3 or 4); new edges can still be too long, so it must be iterated;
- extra iterations once no edge is too long change nothing (`iterations=20` gives the same mesh
  as the smallest sufficient count), so "iterate until no edge is longer than eps" is one call
  with a large enough `iterations`. The script finds the smallest sufficient count by calling it
  with iterations=1 repeatedly, checks that one call with that count gives the same mesh, and
  records the count (`pymeshlab.iterations`).

Schema of NAME.correct.json:
    name, description, kind             kind "arrays" (positions in the file) or "builtin_head_hair"
    max_edge                            eps, as a string (str::parse is exact)
    positions_micro, reference_micro    (kind "arrays") integer micrometres: coordinate = n / 1e6,
                                        exact in both languages; reference null: none given
    faces                               M x 3, 0-based
    input                               pymeshlab measures of the deformed input, euler, what the
                                        deformation did (folded faces against the reference,
                                        largest stretch of an edge, edges longer than eps)
    head                                (kind "builtin_head_hair") digest of the generated input,
                                        so the Rust test knows it rebuilt the same arrays
    pymeshlab                           iterations, vertices, faces, max_edge, measures of its output
"""

from __future__ import annotations

import argparse
import json
import math
import os
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

import _fixtures  # noqa: E402
from _fixtures import compare, pymeshlab_measures, read_obj  # noqa: E402

REPO = HERE.parent.parent
DEFAULT_OUT = REPO / "tests" / "fixtures" / "correct"
SCHEMA = 1
MICRO = 1e6
HAIR_EPS = 0.01
MAX_PYMESHLAB_ITERATIONS = 64


# ----------------------------------------------------------------------------------------------
# Meshes (our own generators; consistently oriented, outward for closed ones)


def grid(n: int) -> tuple[np.ndarray, np.ndarray]:
    """n x n quads over [0, 1]^2 in z = 0, each cut into two triangles, normals +z."""
    xs = np.linspace(0.0, 1.0, n + 1)
    xx, yy = np.meshgrid(xs, xs, indexing="xy")
    v = np.stack([xx.ravel(), yy.ravel(), np.zeros(xx.size)], axis=1)
    i, j = np.meshgrid(np.arange(n), np.arange(n), indexing="xy")
    a = (j * (n + 1) + i).ravel()
    b, c, d = a + 1, a + n + 2, a + n + 1
    f = np.stack([np.stack([a, b, c], 1), np.stack([a, c, d], 1)], 1).reshape(-1, 3)
    return v, f


def grid_with_holes(n: int, holes: list[tuple[int, int, int, int]]) -> tuple[np.ndarray, np.ndarray]:
    """`grid(n)` without the quads in each window (i0, i1, j0, j1) (half-open quad ranges), the
    vertices left unreferenced removed. Windows must be interior and apart: each is one hole."""
    v, f = grid(n)
    quad = np.arange(len(f)) // 2
    qi, qj = quad % n, quad // n
    keep = np.ones(len(f), bool)
    for i0, i1, j0, j1 in holes:
        keep &= ~((qi >= i0) & (qi < i1) & (qj >= j0) & (qj < j1))
    return compact(v, f[keep])


def compact(v: np.ndarray, f: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    used = np.unique(f)
    remap = -np.ones(len(v), np.int64)
    remap[used] = np.arange(len(used))
    return v[used], remap[f]


def icosphere(level: int) -> tuple[np.ndarray, np.ndarray]:
    t = (1.0 + 5.0**0.5) / 2.0
    v = [[-1, t, 0], [1, t, 0], [-1, -t, 0], [1, -t, 0], [0, -1, t], [0, 1, t], [0, -1, -t], [0, 1, -t],
         [t, 0, -1], [t, 0, 1], [-t, 0, -1], [-t, 0, 1]]
    v = [list(np.asarray(p, float) / np.linalg.norm(p)) for p in v]
    f = [[0, 11, 5], [0, 5, 1], [0, 1, 7], [0, 7, 10], [0, 10, 11], [1, 5, 9], [5, 11, 4], [11, 10, 2],
         [10, 7, 6], [7, 1, 8], [3, 9, 4], [3, 4, 2], [3, 2, 6], [3, 6, 8], [3, 8, 9], [4, 9, 5],
         [2, 4, 11], [6, 2, 10], [8, 6, 7], [9, 8, 1]]
    for _ in range(level):
        mid: dict[tuple[int, int], int] = {}

        def m(a: int, b: int) -> int:
            key = (min(a, b), max(a, b))
            if key not in mid:
                p = np.add(v[a], v[b])
                v.append(list(p / np.linalg.norm(p)))
                mid[key] = len(v) - 1
            return mid[key]

        nf = []
        for a, b, c in f:
            ab, bc, ca = m(a, b), m(b, c), m(c, a)
            nf += [[a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca]]
        f = nf
    return np.array(v, float), np.array(f, np.int64)


def torus(n: int, m: int, big: float = 1.0, small: float = 0.35) -> tuple[np.ndarray, np.ndarray]:
    """n x m quads, outward oriented, genus 1."""
    u = 2 * np.pi * np.arange(n) / n
    w = 2 * np.pi * np.arange(m) / m
    uu, ww = np.meshgrid(u, w, indexing="ij")
    r = big + small * np.cos(ww)
    v = np.stack([r * np.cos(uu), r * np.sin(uu), small * np.sin(ww)], axis=-1).reshape(-1, 3)
    i, j = np.meshgrid(np.arange(n), np.arange(m), indexing="ij")
    a = i * m + j
    b = ((i + 1) % n) * m + j
    c = ((i + 1) % n) * m + (j + 1) % m
    d = i * m + (j + 1) % m
    f = np.stack([np.stack([a, b, c], -1).reshape(-1, 3), np.stack([a, c, d], -1).reshape(-1, 3)])
    return v, f.reshape(-1, 3)


# ----------------------------------------------------------------------------------------------
# Deformations


def unique_edges(f: np.ndarray) -> np.ndarray:
    e = np.concatenate([f[:, [0, 1]], f[:, [1, 2]], f[:, [2, 0]]])
    return np.unique(np.sort(e, axis=1), axis=0)


def edge_lengths(v: np.ndarray, e: np.ndarray) -> np.ndarray:
    return np.linalg.norm(v[e[:, 0]] - v[e[:, 1]], axis=1)


def face_area_vectors(v: np.ndarray, f: np.ndarray) -> np.ndarray:
    return np.cross(v[f[:, 1]] - v[f[:, 0]], v[f[:, 2]] - v[f[:, 0]])


def vertex_normals(v: np.ndarray, f: np.ndarray) -> np.ndarray:
    """Normalised sums of the unnormalised face normals (cross products) of incident faces."""
    fn = face_area_vectors(v, f)
    n = np.zeros_like(v)
    for k in range(3):
        np.add.at(n, f[:, k], fn)
    return n / np.linalg.norm(n, axis=1, keepdims=True)


def smooth_field(v: np.ndarray, rng: np.random.Generator, amplitude: float, size: float) -> np.ndarray:
    """A sum of three plane waves of random direction, frequency and phase: smooth stretches."""
    d = np.zeros_like(v)
    for _ in range(3):
        k = rng.normal(size=3)
        k *= rng.uniform(1.0, 2.0) * 2 * np.pi / size / np.linalg.norm(k)
        axis = rng.normal(size=3)
        axis /= np.linalg.norm(axis)
        d += amplitude * np.sin(v @ k + rng.uniform(0, 2 * np.pi))[:, None] * axis
    return d


def spikes(v: np.ndarray, rng: np.random.Generator, count: int, h: float) -> np.ndarray:
    """`count` distinct vertices pulled 10 to 20 mean edge lengths `h` along random directions:
    the tangential part folds the faces around them, every edge at them is stretched >= 9x."""
    d = np.zeros_like(v)
    for i in rng.choice(len(v), size=count, replace=False):
        axis = rng.normal(size=3)
        d[i] = rng.uniform(10.0, 20.0) * h * axis / np.linalg.norm(axis)
    return d


def to_micro(x: np.ndarray) -> np.ndarray:
    return np.rint(x * MICRO).astype(np.int64)


def from_micro(x) -> np.ndarray:
    return np.asarray(x, dtype=np.int64).astype(np.float64) / MICRO


def hair_like(rest: np.ndarray, faces: np.ndarray, scalp: np.ndarray) -> np.ndarray:
    """The hair-like deformation: every scalp vertex is pushed along its rest normal by
    0.05 w, w = smoothstep(t), t = clamp((y - y_min) / (0.3 (y_max - y_min)), 0, 1) over the
    scalp's y range; the other vertices stay."""
    n = vertex_normals(rest, faces)[scalp]
    y = rest[scalp, 1]
    t = np.clip((y - y.min()) / (0.3 * (y.max() - y.min())), 0.0, 1.0)
    w = t * t * (3.0 - 2.0 * t)
    out = rest.copy()
    out[scalp] += 0.05 * w[:, None] * n
    return out


class Case:
    def __init__(self, name, description, positions, faces, reference, max_edge, kind="arrays", head=None):
        self.name, self.description, self.kind, self.head = name, description, kind, head
        self.positions, self.faces, self.reference, self.max_edge = positions, faces, reference, max_edge


def synthetic_cases() -> list[Case]:
    out = []
    specs = [
        # name, mesh, size (for the waves), amplitude / size, spike count, eps / mean rest edge, reference
        ("grid_holes_smooth", grid_with_holes(16, [(3, 6, 3, 7), (10, 13, 9, 12)]), 1.0, 0.08, 0, 1.3, True),
        ("grid_holes_spiky", grid_with_holes(16, [(3, 6, 3, 7), (10, 13, 9, 12)]), 1.0, 0.05, 6, 1.5, True),
        ("icosphere_smooth", icosphere(2), 2.0, 0.12, 0, 1.2, True),
        ("icosphere_spiky", icosphere(2), 2.0, 0.05, 5, 1.5, True),
        ("icosphere_spiky_noref", icosphere(2), 2.0, 0.05, 5, 1.5, False),
        ("torus_smooth", torus(24, 10), 2.7, 0.1, 0, 1.2, True),
        ("torus_spiky", torus(24, 10), 2.7, 0.04, 6, 1.5, True),
    ]
    for seed, (name, (v, f), size, amp, n_spikes, eps_factor, with_ref) in enumerate(specs):
        rng = np.random.default_rng(1000 + seed)
        rest = from_micro(to_micro(v))
        h = float(edge_lengths(rest, unique_edges(f)).mean())
        d = smooth_field(rest, rng, amp * size, size)
        if n_spikes:
            d += spikes(rest, rng, n_spikes, h)
        deformed = from_micro(to_micro(rest + d))
        eps = float(f"{eps_factor * h:.6g}")
        desc = (f"{len(rest)} v, {len(f)} f; smooth waves of amplitude {amp} x size"
                + (f" plus {n_spikes} spikes of 10-20 mean edge lengths" if n_spikes else "")
                + f"; eps = {eps_factor} x mean rest edge" + ("" if with_ref else "; no reference"))
        out.append(Case(name, desc, deformed, f, rest if with_ref else None, eps))
    return out


# ----------------------------------------------------------------------------------------------
# The built-in head


def meshlam_command(binary: str | None) -> list[str]:
    return [str(_fixtures.meshlam_binary(binary))]


def builtin_head(binary: str | None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(rest positions, faces, scalp vertex indices) of `meshlam convert-model builtin`."""
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "head.npz"
        cmd = meshlam_command(binary) + ["convert-model", "builtin", str(path)]
        r = subprocess.run(cmd, capture_output=True, text=True, cwd=REPO)
        if r.returncode != 0:
            raise RuntimeError(f"{' '.join(cmd)} failed ({r.returncode}): {r.stderr.strip()[-2000:]}")
        with np.load(path) as d:
            return (np.array(d["v_template"], np.float64), np.array(d["f"], np.int64),
                    np.array(d["region_scalp"], np.int64))


def head_case(binary: str | None) -> Case:
    rest, faces, scalp = builtin_head(binary)
    deformed = hair_like(rest, faces, scalp)
    e = unique_edges(faces)
    long_edges = int((edge_lengths(deformed, e) > HAIR_EPS).sum())
    head = {
        # What the Rust test recomputes from rig::procedural::builtin_head() (floats to 1e-9).
        "vertices": len(rest),
        "faces": len(faces),
        "scalp_vertices": len(scalp),
        "long_edges": long_edges,
        "long_edges_before": int((edge_lengths(rest, e) > HAIR_EPS).sum()),
        "max_edge": repr(float(edge_lengths(deformed, e).max())),
        "position_sum": repr(float(deformed.sum())),
        "displacement_sum": repr(float(np.linalg.norm(deformed - rest, axis=1).sum())),
    }
    desc = ("the built-in procedural head (meshlam convert-model builtin) with the hair-like "
            f"deformation (scalp pushed along its rest normals by up to 0.05): {long_edges} edges "
            f"longer than eps = {HAIR_EPS}")
    return Case("head_hair", desc, deformed, faces, rest, HAIR_EPS, kind="builtin_head_hair", head=head)


# ----------------------------------------------------------------------------------------------
# Measures


def euler(v: np.ndarray, f: np.ndarray) -> int:
    return int(len(v) - len(unique_edges(f)) + len(f))


def midpoint(v: np.ndarray, f: np.ndarray, eps: float, iterations: int):
    import pymeshlab

    ms = pymeshlab.MeshSet()
    ms.add_mesh(pymeshlab.Mesh(vertex_matrix=np.ascontiguousarray(v, np.float64),
                               face_matrix=np.ascontiguousarray(f, np.int32)))
    ms.meshing_surface_subdivision_midpoint(threshold=pymeshlab.PureValue(eps), iterations=iterations)
    m = ms.current_mesh()
    return np.array(m.vertex_matrix()), np.array(m.face_matrix(), np.int64)


def pymeshlab_until_short(v: np.ndarray, f: np.ndarray, eps: float) -> tuple[dict, np.ndarray, np.ndarray]:
    """Midpoint subdivision with threshold eps, iterated until no edge is longer than eps."""
    import pymeshlab

    ms = pymeshlab.MeshSet()
    ms.add_mesh(pymeshlab.Mesh(vertex_matrix=np.ascontiguousarray(v, np.float64),
                               face_matrix=np.ascontiguousarray(f, np.int32)))
    iterations = 0
    while True:
        m = ms.current_mesh()
        mv, mf = np.array(m.vertex_matrix()), np.array(m.face_matrix(), np.int64)
        if edge_lengths(mv, unique_edges(mf)).max() <= eps:
            break
        if iterations == MAX_PYMESHLAB_ITERATIONS:
            raise RuntimeError(f"pymeshlab midpoint: edges longer than {eps} after {iterations} iterations")
        ms.meshing_surface_subdivision_midpoint(threshold=pymeshlab.PureValue(eps), iterations=1)
        iterations += 1
    # One call with that many iterations, and one with many more, give the same mesh.
    for k in (iterations, iterations + 10):
        ov, of = midpoint(v, f, eps, k)
        if len(ov) != len(mv) or len(of) != len(mf) or not np.array_equal(ov, mv):
            raise RuntimeError(f"pymeshlab midpoint with iterations={k} differs from {iterations} single iterations")
    return {
        "iterations": iterations,
        "vertices": int(len(mv)),
        "faces": int(len(mf)),
        "max_edge": repr(float(edge_lengths(mv, unique_edges(mf)).max())),
        "euler_characteristic": euler(mv, mf),
        "measures": pymeshlab_measures(mv, mf),
    }, mv, mf


def input_stats(case: Case) -> dict:
    v, f = case.positions, case.faces
    e = unique_edges(f)
    lengths = edge_lengths(v, e)
    out = {
        "vertices": int(len(v)),
        "faces": int(len(f)),
        "edges": int(len(e)),
        "euler_characteristic": euler(v, f),
        "measures": pymeshlab_measures(v, f),
        "long_edges": int((lengths > case.max_edge).sum()),
        "max_edge": repr(float(lengths.max())),
    }
    if case.reference is not None:
        rest = edge_lengths(case.reference, e)
        out["max_stretch"] = round(float((lengths / rest).max()), 6)
        dots = np.einsum("ij,ij->i", face_area_vectors(v, f), face_area_vectors(case.reference, f))
        out["folded_faces"] = int((dots < 0).sum())
    else:
        out["max_stretch"] = None
        out["folded_faces"] = None
    return out


def build_case(case: Case) -> dict:
    pm, _, _ = pymeshlab_until_short(case.positions, case.faces, case.max_edge)
    data = {
        "schema": SCHEMA,
        "name": case.name,
        "description": case.description,
        "kind": case.kind,
        "max_edge": repr(float(case.max_edge)),
        "input": input_stats(case),
        "pymeshlab": pm,
    }
    if case.kind == "arrays":
        data["positions_micro"] = to_micro(case.positions).tolist()
        data["reference_micro"] = None if case.reference is None else to_micro(case.reference).tolist()
        data["faces"] = case.faces.tolist()
    else:
        data["head"] = case.head
    return data


def dumps(data: dict) -> str:
    """JSON with one line per key and per array row (compact and diffable)."""
    lines = ["{"]
    keys = sorted(data)
    for n, k in enumerate(keys):
        x = data[k]
        comma = "," if n + 1 < len(keys) else ""
        if isinstance(x, list) and x and isinstance(x[0], list):
            rows = [json.dumps(r, separators=(",", ":")) for r in x]
            lines.append(f" {json.dumps(k)}: [\n  " + ",\n  ".join(rows) + f"\n ]{comma}")
        else:
            lines.append(f" {json.dumps(k)}: {json.dumps(x, sort_keys=True)}{comma}")
    lines.append("}")
    return "\n".join(lines) + "\n"


def all_cases(binary: str | None) -> list[Case]:
    return synthetic_cases() + [head_case(binary)]


def generate(out: Path, binary: str | None, quiet: bool = False) -> list[str]:
    out.mkdir(parents=True, exist_ok=True)
    names = []
    for case in all_cases(binary):
        data = build_case(case)
        (out / f"{case.name}.correct.json").write_text(dumps(data))
        names.append(case.name)
        if not quiet:
            i, p = data["input"], data["pymeshlab"]
            print(f"{case.name}: {i['vertices']} v, {i['long_edges']} edges > eps {data['max_edge']}, "
                  f"folded {i['folded_faces']}, stretch {i['max_stretch']}; pymeshlab: {p['iterations']} iterations "
                  f"-> {p['vertices']} v")
    return names


# ----------------------------------------------------------------------------------------------
# Drift check


def check(committed: Path, binary: str | None) -> int:
    with tempfile.TemporaryDirectory() as tmp:
        names = generate(Path(tmp), binary, quiet=True)
        problems = []
        have = sorted(p.name[: -len(".correct.json")] for p in committed.glob("*.correct.json"))
        if have != sorted(names):
            problems.append(f"fixture sets differ: committed {have}, generated {sorted(names)}")
        for name in names:
            old = committed / f"{name}.correct.json"
            if not old.exists():
                problems.append(f"{old.name}: missing")
                continue
            new = Path(tmp) / f"{name}.correct.json"
            diffs = compare(json.loads(new.read_text()), json.loads(old.read_text()))
            problems += [f"{name}: {d}" for d in diffs[:10]]
    for p in problems:
        print("DRIFT", p, file=sys.stderr)
    print(f"correct_oracle --check: {len(names)} fixtures, {len(problems)} difference(s)")
    return 1 if problems else 0


# ----------------------------------------------------------------------------------------------
# Our outputs, measured


def write_obj(path: Path, v: np.ndarray, f: np.ndarray) -> None:
    _fixtures.write_obj(path, v, f, ["written by tests/oracles/correct_oracle.py"])


def face_components(nv: int, f: np.ndarray) -> np.ndarray:
    """A component label per face (faces linked through shared vertices)."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    nf = len(f)
    rows = np.repeat(np.arange(nf), 3)
    # Nodes: faces 0..nf, then vertices nf..nf + nv.
    graph = coo_matrix((np.ones(3 * nf), (rows, nf + f.ravel())), shape=(nf + nv, nf + nv))
    _, labels = connected_components(graph, directed=False)
    return labels[:nf]


def closed_components_outward(v: np.ndarray, f: np.ndarray) -> tuple[list[str], int]:
    """Problems of the closed components: trimesh `is_volume` (watertight, winding consistent,
    positive volume, i.e. outward); and how many closed components there are."""
    import trimesh

    problems = []
    closed = 0
    labels = face_components(len(v), f)
    for c in np.unique(labels):
        sub = f[labels == c]
        e = np.sort(np.concatenate([sub[:, [0, 1]], sub[:, [1, 2]], sub[:, [2, 0]]]), axis=1)
        _, counts = np.unique(e, axis=0, return_counts=True)
        if np.all(counts == 2):
            closed += 1
            m = trimesh.Trimesh(vertices=v, faces=sub, process=False, validate=False)
            if not m.is_volume:
                problems.append(f"closed component {c} ({len(sub)} faces) is not a trimesh volume "
                                f"(winding consistent {m.is_winding_consistent}, volume {m.volume:.4g})")
    return problems, closed


def case_from_fixture(data: dict, binary: str) -> Case:
    eps = float(data["max_edge"])
    if data["kind"] == "builtin_head_hair":
        case = head_case(binary)
        if case.head != data["head"]:
            raise RuntimeError(f"{data['name']}: the regenerated head differs from the fixture: {case.head}")
        return case
    ref = data["reference_micro"]
    return Case(data["name"], data["description"], from_micro(data["positions_micro"]),
                np.array(data["faces"], np.int64), None if ref is None else from_micro(ref), eps)


def check_ours(binary: str, fixtures: Path) -> int:
    import scipy.sparse
    import trimesh

    failures = 0
    files = sorted(fixtures.glob("*.correct.json"))
    if not files:
        print(f"correct_oracle --check-ours: no fixtures in {fixtures}", file=sys.stderr)
        return 1
    for js in files:
        data = json.loads(js.read_text())
        name = data["name"]
        case = case_from_fixture(data, binary)
        eps = case.max_edge
        problems = []
        with tempfile.TemporaryDirectory() as tmp:
            tmp = Path(tmp)
            write_obj(tmp / "in.obj", case.positions, case.faces)
            cmd = [binary, "correct", str(tmp / "in.obj"), str(tmp / "out.obj"), "--max-edge", data["max_edge"],
                   "--provenance", str(tmp / "p.npz"), "--json"]
            if case.reference is not None:
                write_obj(tmp / "ref.obj", case.reference, case.faces)
                cmd += ["--reference", str(tmp / "ref.obj")]
            r = subprocess.run(cmd, capture_output=True, text=True)
            if r.returncode != 0:
                print(f"FAIL {name}: meshlam correct exited {r.returncode}: {r.stderr.strip()[:300]}")
                failures += 1
                continue
            report = json.loads(r.stdout.strip().splitlines()[-1])
            v, f = read_obj(tmp / "out.obj")
            p = scipy.sparse.load_npz(tmp / "p.npz").tocsr()
        want = data["input"]["measures"]
        meas = pymeshlab_measures(v, f)
        if not meas["is_mesh_two_manifold"]:
            problems.append("pymeshlab: not two-manifold")
        for key in ("genus", "connected_components_number", "number_holes"):
            if meas[key] != want[key]:
                problems.append(f"pymeshlab {key}: ours {meas[key]}, input {want[key]}")
        if meas["unreferenced_vertices"]:
            problems.append(f"{meas['unreferenced_vertices']} unreferenced vertices")
        if euler(v, f) != data["input"]["euler_characteristic"]:
            problems.append(f"euler characteristic {euler(v, f)}, input {data['input']['euler_characteristic']}")
        if not trimesh.Trimesh(vertices=v, faces=f, process=False, validate=False).is_winding_consistent:
            problems.append("trimesh: winding not consistent")
        outward, n_closed = closed_components_outward(v, f)
        problems += outward
        longest = float(edge_lengths(v, unique_edges(f)).max())
        if longest > eps:
            problems.append(f"longest edge {longest!r} > eps {eps!r}")
        if len(v) > data["pymeshlab"]["vertices"]:
            problems.append(f"{len(v)} vertices, pymeshlab's midpoint subdivision {data['pymeshlab']['vertices']}")
        if report.get("vertices_out") != len(v) or report.get("faces_out") != len(f):
            problems.append(f"--json says {report.get('vertices_out')} v / {report.get('faces_out')} f, "
                            f"the OBJ has {len(v)} / {len(f)}")
        if p.shape != (len(v), len(case.positions)):
            problems.append(f"P has shape {p.shape}, expected {(len(v), len(case.positions))}")
        else:
            if p.data.size and p.data.min() < 0:
                problems.append("P has a negative weight")
            rows = np.asarray(p.sum(axis=1)).ravel()
            if np.abs(rows - 1).max() > 1e-12:
                problems.append(f"P rows sum to 1 only within {np.abs(rows - 1).max():.3g}")
            scale = max(1.0, float(np.abs(case.positions).max()))
            err = float(np.abs(p @ case.positions - v).max())
            # The OBJ holds shortest round-trip floats, so P V_in must match to rounding.
            if err > 1e-12 * scale:
                problems.append(f"V_out != P V_in: max error {err:.3g}")
        brief = (f"{len(v)} v (pymeshlab {data['pymeshlab']['vertices']}), max edge {longest:.6g} <= {eps:.6g}, "
                 f"genus {meas['genus']}, components {meas['connected_components_number']}, "
                 f"holes {meas['number_holes']}, {n_closed} closed component(s) outward, "
                 f"folds left {report.get('folds_remaining')}")
        print(f"{'FAIL' if problems else 'ok  '} {name}: {'; '.join(problems) if problems else brief}")
        failures += bool(problems)
    print(f"correct_oracle --check-ours: {len(files)} inputs, {failures} failure(s)")
    return 1 if failures else 0


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", type=Path, default=DEFAULT_OUT)
    ap.add_argument("--check", type=Path, metavar="DIR")
    ap.add_argument("--check-ours", metavar="MESHLAM")
    ap.add_argument("--fixtures", type=Path, default=DEFAULT_OUT)
    ap.add_argument("--meshlam", help="binary for `convert-model builtin` (default: $MESHLAM_BIN, else cargo run)")
    args = ap.parse_args()
    try:
        if args.check:
            return check(args.check, args.meshlam)
        if args.check_ours:
            return check_ours(args.check_ours, args.fixtures)
        names = generate(args.out, args.meshlam)
    except RuntimeError as e:
        print(f"correct_oracle: {e}", file=sys.stderr)
        return 1
    print(f"correct_oracle: wrote {len(names)} fixtures to {os.path.relpath(args.out)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
