"""The topology quantities of `meshlam inspect --json`, computed directly from the definitions
below, in plain Python/numpy, on the RAW face list.

This is the "definition" oracle: every value is also computed by libigl / OpenMesh / pymeshlab /
trimesh where they compute the same thing (see topology_oracle.py, which records agreement and
explains every disagreement).

Conventions:
- A face is *index-valid* when its three indices are in [0, V). Faces that are not are listed in
  `out_of_range_indices` (as [face, corner]) and ignored by everything else.
- A face is *topological* when it is index-valid and its three indices are distinct. Faces
  repeating a vertex are listed in `repeated_vertex_faces` (and so `degenerate_faces`) and are
  ignored by the topology (edges, components, loops, Euler, manifoldness, orientation).
- Zero-area faces, faces on non-finite vertices and duplicate faces stay in the topology (the
  report is computed on the raw face list).
- `euler_characteristic` = V - E + F with V = every vertex of the file, E = unique undirected
  edges of the topological faces, F = number of topological faces.
- `components`: connected components of the topological faces, two faces being connected when
  they share a vertex (unreferenced vertices are not components).
- `boundary_loops`: boundary edges are undirected edges with exactly one topological face; the
  loops are the connected components of the boundary-edge graph. `boundary_loops_simple` says
  whether every boundary vertex has exactly two boundary edges; when not (a bowtie on the
  boundary), walking the loops has no unique answer and the libraries differ.
- `non_manifold_edges`: undirected edges [a, b] (a < b) with more than two topological faces
  (`non_manifold_edge_face_counts`: how many faces each has).
- `non_manifold_vertices`: vertices whose incident topological faces form more than one fan
  (faces around v are linked when they share an edge at v).
- `duplicate_faces`: topological faces whose vertex set equals that of an earlier face (either
  winding); the first occurrence is not listed.
- `orientation_conflicts`: undirected edges [a, b] (a < b) with exactly two topological faces that
  traverse the edge in the same direction.
- `unreferenced_vertices`: vertices named by no in-range index of any face.
- `nonfinite_vertices`: vertices with a NaN or infinite coordinate.
- `zero_area_faces`: topological faces with finite coordinates and area <= tolerance (absolute).
- `flat_faces`: topological faces with finite coordinates and area <= 1e-12 times their longest
  edge squared: the scale-free default degeneracy test of `meshcore::degeneracy`, which
  `inspect` (and so `inspect --json`'s `degenerate_faces`) uses without options.
- `degenerate_faces` = sorted union of repeated_vertex_faces and zero_area_faces.
"""

from __future__ import annotations

from collections import defaultdict

import numpy as np


class UnionFind:
    def __init__(self, n: int):
        self.parent = list(range(n))

    def find(self, x: int) -> int:
        while self.parent[x] != x:
            self.parent[x] = self.parent[self.parent[x]]
            x = self.parent[x]
        return x

    def union(self, a: int, b: int) -> None:
        ra, rb = self.find(a), self.find(b)
        if ra != rb:
            self.parent[max(ra, rb)] = min(ra, rb)


def face_area(p: np.ndarray, face) -> float:
    a, b, c = (p[i] for i in face)
    return float(0.5 * np.linalg.norm(np.cross(b - a, c - a)))


RELATIVE_AREA_TOLERANCE = 1e-12


def face_area_ratio(p: np.ndarray, face) -> float:
    """Area over the longest edge squared (0 when the corners coincide)."""
    a, b, c = (p[i] for i in face)
    longest = max(float(np.dot(e, e)) for e in (b - a, c - a, c - b))
    return face_area(p, face) / longest if longest > 0 else 0.0


def topological_faces(n_vertices: int, faces: np.ndarray) -> list[int]:
    """Indices of the faces with three distinct in-range indices."""
    out = []
    for i, f in enumerate(faces):
        if all(0 <= x < n_vertices for x in f) and len(set(int(x) for x in f)) == 3:
            out.append(i)
    return out


def edge_faces(faces: np.ndarray, topo: list[int]) -> dict[tuple[int, int], list[tuple[int, int, int]]]:
    """Undirected edge (a < b) -> list of (face, from, to) directed uses."""
    ef: dict[tuple[int, int], list[tuple[int, int, int]]] = defaultdict(list)
    for i in topo:
        f = [int(x) for x in faces[i]]
        for k in range(3):
            u, w = f[k], f[(k + 1) % 3]
            ef[(min(u, w), max(u, w))].append((i, u, w))
    return ef


def component_labels(n_vertices: int, faces: np.ndarray, topo: list[int]) -> dict[int, int]:
    """Face -> component id (ids 0.. in order of first face), faces linked through vertices."""
    uf = UnionFind(n_vertices)
    for i in topo:
        a, b, c = (int(x) for x in faces[i])
        uf.union(a, b)
        uf.union(a, c)
    ids: dict[int, int] = {}
    out = {}
    for i in topo:
        r = uf.find(int(faces[i][0]))
        out[i] = ids.setdefault(r, len(ids))
    return out


def non_manifold_vertices(n_vertices: int, faces: np.ndarray, topo: list[int]) -> list[int]:
    around: dict[int, list[int]] = defaultdict(list)
    for i in topo:
        for x in faces[i]:
            around[int(x)].append(i)
    out = []
    for v, fl in sorted(around.items()):
        # Faces around v linked when they share another vertex u (i.e. the edge (v, u)).
        uf = UnionFind(len(fl))
        seen: dict[int, int] = {}
        for k, fi in enumerate(fl):
            for u in faces[fi]:
                u = int(u)
                if u == v:
                    continue
                if u in seen:
                    uf.union(k, seen[u])
                else:
                    seen[u] = k
        if len({uf.find(k) for k in range(len(fl))}) > 1:
            out.append(v)
    return out


def boundary_loop_count(ef) -> tuple[int, bool]:
    """(components of the boundary-edge graph, whether every boundary vertex has exactly two
    boundary edges, i.e. the loops are simple and their count is unambiguous)."""
    bedges = [e for e, uses in ef.items() if len(uses) == 1]
    deg: dict[int, int] = defaultdict(int)
    for a, b in bedges:
        deg[a] += 1
        deg[b] += 1
    simple = all(d == 2 for d in deg.values())
    verts = sorted(deg)
    index = {v: k for k, v in enumerate(verts)}
    uf = UnionFind(len(verts))
    for a, b in bedges:
        uf.union(index[a], index[b])
    return len({uf.find(k) for k in range(len(verts))}), simple


def definitions(positions: np.ndarray, faces: np.ndarray, zero_area_tolerance: float) -> dict:
    """Every key of the `inspect --json` object, with element lists."""
    nv, nf = len(positions), len(faces)
    out_of_range = [[i, k] for i, f in enumerate(faces) for k in range(3) if not 0 <= f[k] < nv]
    index_valid = [i for i, f in enumerate(faces) if all(0 <= x < nv for x in f)]
    topo = topological_faces(nv, faces)
    topo_set = set(topo)
    repeated = [i for i in index_valid if i not in topo_set]
    finite = np.all(np.isfinite(positions), axis=1) if nv else np.zeros(0, dtype=bool)
    nonfinite = [int(v) for v in np.nonzero(~finite)[0]]
    zero_area = [
        i for i in topo if all(finite[int(x)] for x in faces[i]) and face_area(positions, faces[i]) <= zero_area_tolerance
    ]
    flat = [
        i
        for i in topo
        if all(finite[int(x)] for x in faces[i]) and face_area_ratio(positions, faces[i]) <= RELATIVE_AREA_TOLERANCE
    ]
    ef = edge_faces(faces, topo)
    seen_sets: dict[frozenset, int] = {}
    duplicates = []
    for i in topo:
        key = frozenset(int(x) for x in faces[i])
        if key in seen_sets:
            duplicates.append(i)
        else:
            seen_sets[key] = i
    referenced = set(int(x) for f in faces for x in f if 0 <= x < nv)
    conflicts = [list(e) for e, uses in sorted(ef.items()) if len(uses) == 2 and uses[0][1:] == uses[1][1:]]
    labels = component_labels(nv, faces, topo)
    loops, simple_loops = boundary_loop_count(ef)
    return {
        "vertices": nv,
        "faces": nf,
        "edges": len(ef),
        "components": len(set(labels.values())),
        "boundary_loops": loops,
        "boundary_loops_simple": simple_loops,
        "boundary_edges": sum(1 for uses in ef.values() if len(uses) == 1),
        "euler_characteristic": nv - len(ef) + len(topo),
        "non_manifold_edges": [list(e) for e, uses in sorted(ef.items()) if len(uses) > 2],
        "non_manifold_edge_face_counts": [len(uses) for _, uses in sorted(ef.items()) if len(uses) > 2],
        "non_manifold_vertices": non_manifold_vertices(nv, faces, topo),
        "repeated_vertex_faces": repeated,
        "zero_area_faces": zero_area,
        "flat_faces": flat,
        "degenerate_faces": sorted(set(repeated) | set(zero_area)),
        "duplicate_faces": duplicates,
        "orientation_conflicts": conflicts,
        "unreferenced_vertices": [v for v in range(nv) if v not in referenced],
        "nonfinite_vertices": nonfinite,
        "out_of_range_indices": out_of_range,
    }
