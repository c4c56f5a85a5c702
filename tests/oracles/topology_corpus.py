"""Deterministic generation of the topology corpus: small clean meshes and one mesh per defect
class that `meshlam inspect` reports. Pure numpy, no external data, no randomness.

Every coordinate is rounded to float32 and then kept as float64, so the OBJ text (written with
Python's shortest round-trip repr of the float64 value) parses to the same value whether a reader
uses f32 or f64.

Each generator returns a `Case`: name, description, the defect classes it is meant to contain,
positions (N x 3 float64, may hold NaN/inf) and raw faces (M x 3 int64, may hold negative or
out-of-range indices).
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass, field

import numpy as np


@dataclass
class Case:
    name: str
    description: str
    positions: np.ndarray
    faces: np.ndarray
    defects: list[str] = field(default_factory=list)


def _f32(points) -> np.ndarray:
    """Rounds to float32 precision, returned as float64."""
    return np.asarray(points, dtype=np.float64).astype(np.float32).astype(np.float64)


def _orient_convex_outward(positions: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """Winds every face of a convex closed mesh (centred anywhere) so its normal points away
    from the mesh centroid."""
    centre = positions.mean(axis=0)
    out = faces.copy()
    for i, (a, b, c) in enumerate(faces):
        n = np.cross(positions[b] - positions[a], positions[c] - positions[a])
        if np.dot(n, positions[a] + positions[b] + positions[c] - 3 * centre) < 0:
            out[i] = [a, c, b]
    return out


def tetrahedron() -> tuple[np.ndarray, np.ndarray]:
    v = _f32([[1, 1, 1], [1, -1, -1], [-1, 1, -1], [-1, -1, 1]])
    f = np.array([[0, 1, 2], [0, 3, 1], [0, 2, 3], [1, 3, 2]], dtype=np.int64)
    return v, _orient_convex_outward(v, f)


def icosphere(levels: int) -> tuple[np.ndarray, np.ndarray]:
    """Unit icosphere: the icosahedron (faces = all vertex triples at mutual edge length, in
    lexicographic order) refined `levels` times by midpoint subdivision projected on the sphere."""
    p = (1 + 5**0.5) / 2
    v = []
    for s1, s2 in itertools.product((-1, 1), repeat=2):
        v += [[0, s1, s2 * p], [s1, s2 * p, 0], [s2 * p, 0, s1]]
    v = np.array(v, dtype=np.float64)
    v /= np.linalg.norm(v, axis=1, keepdims=True)
    edge = min(np.linalg.norm(v[i] - v[j]) for i in range(12) for j in range(i + 1, 12))
    faces = [
        t
        for t in itertools.combinations(range(12), 3)
        if all(abs(np.linalg.norm(v[a] - v[b]) - edge) < 1e-9 for a, b in itertools.combinations(t, 2))
    ]
    f = _orient_convex_outward(v, np.array(faces, dtype=np.int64))
    verts = [tuple(x) for x in v]
    for _ in range(levels):
        cache: dict[tuple[int, int], int] = {}

        def mid(a: int, b: int) -> int:
            key = (min(a, b), max(a, b))
            if key not in cache:
                m = (np.array(verts[a]) + np.array(verts[b])) / 2
                verts.append(tuple(m / np.linalg.norm(m)))
                cache[key] = len(verts) - 1
            return cache[key]

        nf = []
        for a, b, c in f:
            ab, bc, ca = mid(a, b), mid(b, c), mid(c, a)
            nf += [[a, ab, ca], [ab, b, bc], [ca, bc, c], [ab, bc, ca]]
        f = np.array(nf, dtype=np.int64)
    return _f32(verts), f


def grid(nx: int, ny: int, holes=(), offset=(0.0, 0.0, 0.0)) -> tuple[np.ndarray, np.ndarray]:
    """An open (nx x ny)-quad grid in the z = 0 plane with spacing 1/8, each quad split along its
    diagonal, counter-clockwise seen from +z. `holes` lists (i, j) quads left out."""
    v = _f32([[i / 8 + offset[0], j / 8 + offset[1], offset[2]] for j in range(ny + 1) for i in range(nx + 1)])
    f = []
    for j in range(ny):
        for i in range(nx):
            if (i, j) in holes:
                continue
            a = j * (nx + 1) + i
            b, c, d = a + 1, a + nx + 2, a + nx + 1
            f += [[a, b, c], [a, c, d]]
    return v, np.array(f, dtype=np.int64)


def torus(n: int, m: int) -> tuple[np.ndarray, np.ndarray]:
    """A closed genus-1 torus (R = 1, r = 0.375), n segments around, m around the tube, outward."""
    v = []
    for i in range(n):
        u = 2 * np.pi * i / n
        for j in range(m):
            w = 2 * np.pi * j / m
            v.append([(1 + 0.375 * np.cos(w)) * np.cos(u), (1 + 0.375 * np.cos(w)) * np.sin(u), 0.375 * np.sin(w)])
    f = []
    for i in range(n):
        for j in range(m):
            a = i * m + j
            b = ((i + 1) % n) * m + j
            c = ((i + 1) % n) * m + (j + 1) % m
            d = i * m + (j + 1) % m
            f += [[a, b, c], [a, c, d]]
    return _f32(v), np.array(f, dtype=np.int64)


def moebius(n: int) -> tuple[np.ndarray, np.ndarray]:
    """A Moebius strip of n quads (2n triangles): two rails joined with a half twist."""
    v = []
    for i in range(n):
        t = 2 * np.pi * i / n
        for s in (-0.25, 0.25):
            r = 1 + s * np.cos(t / 2)
            v.append([r * np.cos(t), r * np.sin(t), s * np.sin(t / 2)])
    f = []
    for i in range(n):
        a, b = 2 * i, 2 * i + 1
        if i + 1 < n:
            c, d = 2 * i + 2, 2 * i + 3
        else:  # the half twist: the rails swap
            c, d = 1, 0
        f += [[a, b, d], [a, d, c]]
    return _f32(v), np.array(f, dtype=np.int64)


def _concat(*parts):
    vs, fs, n = [], [], 0
    for v, f in parts:
        vs.append(v)
        fs.append(f + n)
        n += len(v)
    return np.vstack(vs), np.vstack(fs)


def _shift(vf, d):
    v, f = vf
    return _f32(v + np.asarray(d, dtype=np.float64)), f


def corpus() -> list[Case]:
    """All cases, in a fixed order."""
    cases = []
    add = lambda name, desc, vf, defects=(): cases.append(Case(name, desc, vf[0], vf[1], list(defects)))

    # Clean meshes.
    add("tetrahedron", "closed outward tetrahedron", tetrahedron())
    add("icosahedron", "closed outward icosahedron (icosphere level 0)", icosphere(0))
    add("icosphere_2", "closed outward icosphere, 2 subdivision levels (320 faces)", icosphere(2))
    add("grid_4x3", "open planar 4 x 3 quad grid, 24 triangles", grid(4, 3))
    add("grid_holes", "open 6 x 6 grid with two separate one-quad holes", grid(6, 6, holes={(1, 1), (4, 3)}))
    add("torus", "closed outward torus, genus 1", torus(8, 6))
    multi = _concat(tetrahedron(), _shift(icosphere(1), (3, 0, 0)), grid(3, 2, offset=(0, 3, 0)))
    add("multi_component", "tetrahedron + icosphere level 1 + open grid, disjoint", multi)

    # One mesh per defect class.
    v, f = tetrahedron()
    add("defect_out_of_range", "tetrahedron plus a face whose index is past the vertex count",
        (v, np.vstack([f, [[0, 1, 7]]])), ["out_of_range_index"])
    add("defect_negative_index", "tetrahedron plus a face with index -1",
        (v, np.vstack([f, [[2, -1, 3]]])), ["negative_index"])

    v, f = grid(3, 3)
    v = v.copy()
    v[5] = [np.nan, v[5][1], 0.0]
    v[10] = [v[10][0], np.inf, 0.0]
    add("defect_nonfinite", "3 x 3 grid with one NaN and one +inf coordinate", (v, f), ["nonfinite_coordinate"])

    v, f = grid(3, 2)
    add("defect_repeated_vertex", "3 x 2 grid plus two faces repeating a vertex",
        (v, np.vstack([f, [[1, 1, 5], [6, 2, 6]]])), ["repeated_vertex"])

    v, f = grid(3, 2)
    # A sliver on the bottom boundary edge (0, 1): vertex 12 at its midpoint, face (1, 0, 12)
    # wound against the grid face that owns the edge, so it is a collinear (zero-area) face.
    v = np.vstack([v, _f32([[1 / 16, 0, 0]])])
    add("defect_zero_area", "3 x 2 grid plus a collinear face on a boundary edge",
        (v, np.vstack([f, [[1, 0, 12]]])), ["zero_area"])

    # A face 2e6 long and 1e-7 high (area 0.1, 2.5e-14 of its longest edge squared) next to a
    # plain one: flat for the scale-free default, not for the absolute tolerance.
    v = _f32([[-1e6, 0, 0], [1e6, 0, 0], [0, 1e-7, 0], [0, -1e6, 0]])
    add("defect_flat_long", "a long flat face (relative area 2.5e-14) beside a plain one",
        (v, np.array([[0, 1, 2], [1, 0, 3]])), ["zero_area_relative"])

    # A clean icosphere at 1e-7: every face is below the absolute tolerance, none is flat.
    v, f = icosphere(1)
    add("tiny_icosphere", "icosphere level 1 scaled by 1e-7 (faces of area about 1e-15)",
        (_f32(v * 1e-7), f), ["zero_area_absolute"])

    v, f = grid(3, 2)
    add("defect_duplicate_same", "3 x 2 grid plus an exact copy of a corner face",
        (v, np.vstack([f, [f[0]]])), ["duplicate_face"])
    add("defect_duplicate_opposite", "3 x 2 grid plus a corner face with the opposite winding",
        (v, np.vstack([f, [f[0][::-1]]])), ["duplicate_face"])

    v, f = grid(3, 2)
    # Interior edge (5, 9) (a quad diagonal) gets a third face: a fin standing up in z.
    v = np.vstack([v, _f32([[0.1875, 0.125, 0.25]])])
    add("defect_nonmanifold_edge", "3 x 2 grid plus a fin: a third face on an interior edge",
        (v, np.vstack([f, [[5, 10, 12]]])), ["non_manifold_edge"])

    # Two grids touching at one corner vertex: (2,2)-grid corner (2,2) = grid2 corner (0,0).
    v1, f1 = grid(2, 2)
    v2, f2 = grid(2, 2, offset=(0.25, 0.25, 0))
    # Glue grid2's vertex 0 onto grid1's vertex 8 (same position).
    f2 = f2 + len(v1) - 1
    f2[f2 == len(v1) - 1] = 8
    v2 = v2[1:]
    add("defect_bowtie", "two 2 x 2 grids sharing exactly one corner vertex",
        (np.vstack([v1, v2]), np.vstack([f1, f2])), ["non_manifold_vertex"])

    v, f = icosphere(1)
    f = f.copy()
    f[5] = f[5][::-1]
    add("defect_flipped_sphere", "icosphere level 1 with face 5 wound inward", (v, f), ["orientation"])

    v, f = grid(4, 3)
    f = f.copy()
    f[9] = f[9][::-1]
    add("defect_flipped_grid", "4 x 3 grid with interior face 9 flipped", (v, f), ["orientation"])

    add("defect_moebius", "Moebius strip of 9 quads (non-orientable)", moebius(9), ["orientation", "non_orientable"])

    v, f = tetrahedron()
    v = np.vstack([v, _f32([[2, 2, 2], [3, 3, 3]])])
    add("defect_unreferenced", "tetrahedron plus two vertices no face uses", (v, f), ["unreferenced_vertex"])

    v, f = icosphere(1)
    add("defect_inward_sphere", "icosphere level 1, every face wound inward", (v, f[:, ::-1].copy()), ["orientation_inward"])

    mixed = _concat(tetrahedron(), _shift((icosphere(1)[0], icosphere(1)[1][:, ::-1].copy()), (3, 0, 0)),
                    grid(3, 2, offset=(0, 3, 0)))
    add("defect_mixed_components", "outward tetrahedron + inward icosphere + open grid", mixed, ["orientation_inward"])
    return cases
