"""The meshlam geometry engine on NumPy arrays (and anything with ``__dlpack__`` on the CPU).

Vertex-like arguments are ``(N, 3)`` float64 arrays (read in place, no copy) or float32 / float16
arrays (widened exactly); face arguments are ``(F, 3)`` integer arrays. Objects that are not NumPy
arrays but implement ``__dlpack__`` (torch, JAX, CuPy host arrays) are viewed through
``numpy.from_dlpack`` without a copy. Wrong shapes and dtypes raise ``ValueError`` naming the
argument; what the engine refuses raises a subclass of :class:`MeshlamError` (a ``ValueError``):
:class:`InputError` for a file, tensor or argument it cannot use, :class:`MeshError` for a refused
mesh, :class:`RigError` for a refused rig or a rig operation that failed. Outputs are
NumPy arrays that own the engine's buffers; sparse outputs are ``scipy.sparse.csr_matrix``.
The work runs with the GIL released, on float64 inputs read in place: do not modify an input
array from another thread while a call that reads it runs.

>>> import numpy as np, meshlam
>>> v = np.array([[0.0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]])
>>> f = np.array([[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]])
>>> L = meshlam.cotan_laplacian(v, f)
>>> bool(abs(L.sum()) < 1e-12)
True
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass
from typing import Any, Callable, Optional, Sequence, Union

import numpy as np
import scipy.sparse as sp

from . import _native
from ._native import InputError, MeshError, MeshlamError, RigError

__all__ = [
    "MeshlamError",
    "InputError",
    "MeshError",
    "RigError",
    "Correction",
    "correct_topology",
    "inspect",
    "repair",
    "Repaired",
    "isotropic_remesh",
    "Remeshed",
    "continuous_remesh_step",
    "ContinuousStep",
    "uniform_laplacian",
    "cotan_laplacian",
    "mass_matrix",
    "LaplacianLoss",
    "laplacian_loss",
    "closest_points",
    "ray_cast",
    "rasterize",
    "render",
    "unwrap",
    "sample_uv",
    "load_model",
    "Model",
    "Rerig",
]

ArrayLike = Any


def _numpy(x: ArrayLike, name: str) -> np.ndarray:
    """``x`` as a NumPy array without copying: a NumPy array as is, a DLPack producer viewed."""
    if isinstance(x, np.ndarray):
        return x
    if hasattr(x, "__dlpack__"):
        try:
            return np.from_dlpack(x)
        except (TypeError, RuntimeError, BufferError) as e:
            raise ValueError(f"{name}: cannot view this {type(x).__name__} on the CPU: {e}") from e
    if isinstance(x, (list, tuple)):
        return np.asarray(x)
    raise ValueError(f"{name}: expected a NumPy array or an object with __dlpack__, got {type(x).__name__}")


# A non-contiguous view is copied to C order; a view declaring more than this many bytes (a
# broadcast or strided view of a small buffer) is refused instead of allocated.
_MAX_COPY_BYTES = 1 << 33


def _contiguous(a: np.ndarray, name: str, dtype=None) -> np.ndarray:
    """``a`` as a C-contiguous, aligned, native-byte-order array of ``dtype`` (default: its
    own type in native order): itself when it already is one, else a copy, refused when the
    copy would exceed ``_MAX_COPY_BYTES``."""
    target = np.dtype(dtype) if dtype is not None else a.dtype.newbyteorder("=")
    if a.flags.c_contiguous and a.flags.aligned and a.dtype == target:
        return a
    nbytes = a.size * target.itemsize
    if nbytes > _MAX_COPY_BYTES:
        raise ValueError(f"{name}: refusing to copy a view of shape {a.shape} ({nbytes} bytes)")
    out = np.empty(a.shape, dtype=target)
    out[...] = a
    return out


def _points(x: ArrayLike, name: str, ndim: int = 2) -> np.ndarray:
    a = _numpy(x, name)
    if a.ndim != ndim or a.shape[-1] != 3:
        want = "(N, 3)" if ndim == 2 else "(B, N, 3)"
        raise ValueError(f"{name}: expected shape {want}, got {a.shape}")
    kind = a.dtype.newbyteorder("=")
    if kind == np.float16:
        return _contiguous(a, name, np.float32)
    if kind not in (np.float32, np.float64):
        raise ValueError(f"{name}: expected float64 or float32 values, got {a.dtype}")
    return _contiguous(a, name, kind)


def _faces(x: ArrayLike, name: str = "faces") -> np.ndarray:
    a = _numpy(x, name)
    if a.ndim != 2 or a.shape[1] != 3:
        raise ValueError(f"{name}: expected shape (F, 3), got {a.shape}")
    if a.dtype.kind not in "iu":
        raise ValueError(f"{name}: expected integer vertex indices, got {a.dtype}")
    if a.dtype.kind == "u" and a.size and int(a.max()) > np.iinfo(np.int64).max:
        raise ValueError(f"{name}: vertex index {int(a.max())} is out of range")
    return _contiguous(a, name, np.int64)


def _indices(x: ArrayLike, name: str) -> np.ndarray:
    a = _numpy(x, name)
    if a.ndim != 1:
        raise ValueError(f"{name}: expected a 1-D array of indices, got shape {a.shape}")
    if a.dtype.kind not in "iu":
        raise ValueError(f"{name}: expected integer indices, got {a.dtype}")
    return _contiguous(a, name, np.int64)


def _csr(parts) -> sp.csr_matrix:
    data, indices, indptr, shape = parts
    return sp.csr_matrix((data, indices, indptr), shape=shape, copy=False)


@dataclass
class Correction:
    """The result of :func:`correct_topology`."""

    vertices: np.ndarray
    """``(N_out, 3)`` float64."""
    faces: np.ndarray
    """``(F_out, 3)`` int64."""
    provenance: sp.csr_matrix
    """``P``, ``N_out x N_in``: ``vertices = P @ input_vertices``; rows sum to 1."""
    face_provenance: np.ndarray
    """``(F_out,)``: the input face each output face was cut from."""
    corner_provenance: sp.csr_matrix
    """``3 F_out x 3 F_in``: per-corner attributes (UVs) map through it exactly."""
    report: dict
    """What was done, as ``meshlam correct --json`` prints it."""


def correct_topology(
    vertices: ArrayLike,
    faces: ArrayLike,
    max_edge: float,
    reference: Optional[ArrayLike] = None,
    locked: Optional[ArrayLike] = None,
) -> Correction:
    """The paper's topology correction, as ``meshlam correct`` runs it: a repair-mode import,
    then edges longer than ``max_edge`` split, orientation fixed, folds (judged against
    ``reference``, the positions before the deformation) and tiny faces resolved. ``locked``
    lists vertices that must not move."""
    v = _points(vertices, "vertices")
    f = _faces(faces)
    r = None if reference is None else _points(reference, "reference")
    l = None if locked is None else _indices(locked, "locked")
    pos, tri, p, fp, cp, report = _native.correct_topology(v, f, float(max_edge), r, l)
    return Correction(pos, tri, _csr(p), fp, _csr(cp), json.loads(report))


def inspect(vertices: ArrayLike, faces: ArrayLike) -> dict:
    """The defect report of a raw face list, as ``meshlam inspect --json`` prints it: counts of
    non-manifold edges and vertices, degenerate and duplicate faces, orientation conflicts,
    out-of-range indices, ..., with the first offending elements under ``details``."""
    return json.loads(_native.inspect(_points(vertices, "vertices"), _faces(faces)))


@dataclass
class Repaired:
    """The result of :func:`repair`."""

    vertices: np.ndarray
    faces: np.ndarray
    vertex_map: np.ndarray
    """Output vertex -> the input vertex it comes from."""
    face_map: np.ndarray
    """Output face -> the input face it comes from."""
    report: dict
    """Every repair, as ``meshlam repair --json`` prints it."""


def repair(vertices: ArrayLike, faces: ArrayLike) -> Repaired:
    """Any raw face list into a valid, consistently oriented two-manifold, as ``meshlam repair``
    does it; every repair is reported."""
    v, f, vm, fm, report = _native.repair(_points(vertices, "vertices"), _faces(faces))
    return Repaired(v, f, vm, fm, json.loads(report))


@dataclass
class Remeshed:
    """The result of :func:`isotropic_remesh`."""

    vertices: np.ndarray
    faces: np.ndarray
    provenance: sp.csr_matrix
    """``N_out x N_in``: the barycentric location of every output vertex on the input."""
    report: dict


def isotropic_remesh(
    vertices: ArrayLike,
    faces: ArrayLike,
    target_edge: float,
    iterations: int = 10,
    feature_angle: Optional[float] = None,
    surface_tolerance: float = 0.1,
    keep_seams: bool = True,
) -> Remeshed:
    """Isotropic remeshing (Botsch and Kobbelt) projected onto the input surface, as
    ``meshlam remesh`` runs it (the same defaults): ``feature_angle`` keeps edges with a larger
    dihedral angle, ``surface_tolerance`` is a fraction of the target length (0: no check)."""
    v, f, p, report = _native.isotropic_remesh(
        _points(vertices, "vertices"),
        _faces(faces),
        float(target_edge),
        int(iterations),
        feature_angle,
        float(surface_tolerance),
        bool(keep_seams),
    )
    return Remeshed(v, f, _csr(p), json.loads(report))


@dataclass
class ContinuousStep:
    """The result of :func:`continuous_remesh_step`."""

    vertices: np.ndarray
    faces: np.ndarray
    provenance: sp.csr_matrix
    """``N_out x N_in``, rows summing to 1: ``vertices = P @ input_vertices``."""
    face_provenance: np.ndarray
    edge_length: np.ndarray
    """The reference edge length per output vertex (carried like the other attributes)."""
    report: dict


def continuous_remesh_step(
    vertices: ArrayLike,
    faces: ArrayLike,
    edge_length: Union[float, ArrayLike],
    locked: Optional[ArrayLike] = None,
    flip: bool = True,
) -> ContinuousStep:
    """One step of continuous remeshing (collapse edges shorter than 4/5 of the reference
    length, split those longer than 4/3, flip towards valence 6): ``edge_length`` is one value
    or one per vertex; ``locked`` vertices never move. Feed the result's ``edge_length`` to the
    next step."""
    lengths = np.atleast_1d(_numpy(edge_length, "edge_length") if not np.isscalar(edge_length) else np.asarray(edge_length))
    if lengths.ndim != 1 or lengths.dtype.kind not in "fiu":
        raise ValueError(f"edge_length: expected a number or a 1-D array, got shape {lengths.shape}")
    v, f, p, fp, el, report = _native.continuous_remesh_step(
        _points(vertices, "vertices"),
        _faces(faces),
        _contiguous(lengths, "edge_length", np.float64),
        None if locked is None else _indices(locked, "locked"),
        bool(flip),
    )
    return ContinuousStep(v, f, _csr(p), fp, el, json.loads(report))


def uniform_laplacian(n_vertices: int, faces: ArrayLike) -> sp.csr_matrix:
    """The uniform graph Laplacian ``A - D`` (``n_vertices x n_vertices``)."""
    return _csr(_native.uniform_laplacian(int(n_vertices), _faces(faces)))


def cotan_laplacian(vertices: ArrayLike, faces: ArrayLike) -> sp.csr_matrix:
    """The cotangent Laplacian in libigl's ``cotmatrix`` convention (negative semi-definite)."""
    parts, _report = _native.cotan_laplacian(_points(vertices, "vertices"), _faces(faces))
    return _csr(parts)


def mass_matrix(vertices: ArrayLike, faces: ArrayLike, kind: str = "voronoi") -> sp.csr_matrix:
    """The diagonal mass matrix, ``kind`` ``"voronoi"`` or ``"barycentric"`` (libigl's)."""
    return _csr(_native.mass_matrix(_points(vertices, "vertices"), _faces(faces), kind))


class LaplacianLoss:
    """The Laplacian regularisation loss ``sum_i |v_i - mean of neighbours|^2`` (``"uniform"``,
    the paper's) or its cotangent-weighted variant (``"cotangent"``, weights from
    ``reference``), bound to one topology so a training loop builds it once.

    >>> import numpy as np, meshlam
    >>> loss = meshlam.LaplacianLoss(np.array([[0, 1, 2]]), n_vertices=3)
    >>> value, grad = loss(np.zeros((3, 3)))
    >>> value, grad.shape
    (0.0, (3, 3))
    """

    def __init__(
        self,
        faces: ArrayLike,
        n_vertices: Optional[int] = None,
        reference: Optional[ArrayLike] = None,
        kind: str = "uniform",
    ):
        r = None if reference is None else _points(reference, "reference")
        self._loss = _native.LaplacianLoss(_faces(faces), n_vertices, r, kind)

    @property
    def n_vertices(self) -> int:
        return self._loss.n_vertices

    def __call__(self, vertices: ArrayLike):
        """``(value, gradient)`` for ``(N, 3)`` vertices, or ``(values (B,), gradient)`` for a
        ``(B, N, 3)`` batch; the gradient has the input's shape and dtype (float32 for float16
        input, which is widened)."""
        a = _numpy(vertices, "vertices")
        a = _points(a, "vertices", ndim=3 if a.ndim == 3 else 2)
        return self._loss.value_and_grad(a)


def laplacian_loss(vertices: ArrayLike, faces: ArrayLike, kind: str = "uniform", reference: Optional[ArrayLike] = None):
    """One-off :class:`LaplacianLoss`: ``(value, gradient)`` of ``vertices``."""
    v = _numpy(vertices, "vertices")
    n = v.shape[-2] if v.ndim >= 2 else None
    return LaplacianLoss(faces, n_vertices=n, reference=reference, kind=kind)(v)


def closest_points(vertices: ArrayLike, faces: ArrayLike, points: ArrayLike) -> dict:
    """Closest points on the mesh to each query: ``face`` (Q,), ``barycentric`` (Q, 3),
    ``point`` (Q, 3), ``sqr_distance`` (Q,)."""
    face, bary, point, d2 = _native.closest_points(_points(vertices, "vertices"), _faces(faces), _points(points, "points"))
    return {"face": face, "barycentric": bary, "point": point, "sqr_distance": d2}


def ray_cast(vertices: ArrayLike, faces: ArrayLike, origins: ArrayLike, directions: ArrayLike) -> dict:
    """First hits of rays ``origin + t direction`` (t >= 0): ``hit`` (R,) bool, ``face`` (R,)
    (-1 on a miss), ``t`` (R,) (inf on a miss), ``barycentric`` (R, 3) (NaN on a miss)."""
    hit, face, t, bary = _native.ray_cast(
        _points(vertices, "vertices"), _faces(faces), _points(origins, "origins"), _points(directions, "directions")
    )
    return {"hit": hit, "face": face, "t": t, "barycentric": bary}


def _camera(camera: dict) -> str:
    """A camera dict (the keys of a camera file: ``fx fy cx cy width height R t`` and optional
    ``convention``, ``projection``, ``near``) as the JSON the engine reads; arrays allowed."""
    if not isinstance(camera, dict):
        raise ValueError(f"camera: expected a dict with the keys of a camera file, got {type(camera).__name__}")
    plain = {k: (np.asarray(v).tolist() if not isinstance(v, str) else v) for k, v in camera.items()}
    return json.dumps(plain)


def _uv_table(x: ArrayLike) -> np.ndarray:
    a = _numpy(x, "uvs")
    if a.ndim != 2 or a.shape[1] != 2:
        raise ValueError(f"uvs: expected shape (T, 2), got {a.shape}")
    return _contiguous(a, "uvs", np.float64)


def _image(x: ArrayLike, name: str) -> np.ndarray:
    a = _numpy(x, name)
    if a.ndim == 2:
        a = a[:, :, None]
    if a.ndim != 3:
        raise ValueError(f"{name}: expected shape (H, W) or (H, W, C), got {a.shape}")
    if a.dtype == np.uint8:
        a = a.astype(np.float32) / 255.0
    return _contiguous(a, name, np.float32)


def rasterize(vertices: ArrayLike, faces: ArrayLike, camera: dict, cull_back_faces: bool = False) -> dict:
    """The paper's R operator, the buffers nvdiffrast's ``rasterize`` returns: ``face_id``
    (H, W) int32, -1 where no face; ``barycentric`` (H, W, 3) float64, the weights of the face's
    corners in ``faces`` order (perspective-correct); ``depth`` (H, W) float64, camera z, inf
    where no face. Pixel (row, col) has its centre at (col + 0.5, row + 0.5); ``camera`` holds the
    keys of a camera file (OpenCV convention unless ``"convention": "opengl"``).

    >>> import numpy as np, meshlam
    >>> v = np.array([[-1.0, -1, 5], [1, -1, 5], [0, 1, 5]])
    >>> cam = dict(fx=100, fy=100, cx=32, cy=32, width=64, height=64, R=np.eye(3), t=[0, 0, 0])
    >>> r = meshlam.rasterize(v, [[0, 1, 2]], cam)
    >>> int(r["face_id"][32, 32]), float(r["depth"][32, 32])
    (0, 5.0)
    """
    cam = _camera(camera)
    ids, bary, depth = _native.rasterize(_points(vertices, "vertices"), _faces(faces), cam, bool(cull_back_faces))
    h, w = int(camera["height"]), int(camera["width"])
    return {"face_id": ids.reshape(h, w), "barycentric": bary.reshape(h, w, 3), "depth": depth.reshape(h, w)}


def render(
    vertices: ArrayLike,
    faces: ArrayLike,
    camera: dict,
    uvs: Optional[ArrayLike] = None,
    uv_faces: Optional[ArrayLike] = None,
    texture: Optional[ArrayLike] = None,
) -> dict:
    """The mesh seen by ``camera``: with ``uvs`` (T, 2), ``uv_faces`` (F, 3) and ``texture``
    (H, W, C; float in [0, 1] or uint8; OBJ convention, v up) the textured image, else flat
    shading (one grey channel, ``|cos|`` of each face's normal to the view ray). Returns
    ``image`` (H, W, C) float32, zero where no face, and ``mask`` (H, W) bool."""
    cam = _camera(camera)
    args = [None, None, None]
    if texture is not None or uvs is not None or uv_faces is not None:
        if texture is None or uvs is None or uv_faces is None:
            raise ValueError("uvs, uv_faces and texture go together: give all three or none")
        args = [_uv_table(uvs), _faces(uv_faces, "uv_faces"), _image(texture, "texture")]
    img, channels, covered = _native.render(_points(vertices, "vertices"), _faces(faces), cam, *args)
    h, w = int(camera["height"]), int(camera["width"])
    return {"image": img.reshape(h, w, channels), "mask": covered.reshape(h, w)}


def unwrap(
    vertices: ArrayLike,
    faces: ArrayLike,
    uvs: ArrayLike,
    uv_faces: ArrayLike,
    camera: dict,
    image: ArrayLike,
    size: int = 1024,
    dilation: int = 2,
    depth_tolerance: float = 1e-3,
) -> dict:
    """The paper's U operator: ``image`` (H, W, C; float in [0, 1] or uint8), taken by
    ``camera``, baked into the ``size`` x ``size`` UV atlas (OBJ convention: v up, rows down).
    Returns ``texture`` (size, size, C) float32, ``seen`` (size, size) bool (the texels the
    camera saw, visibility against the raster with ``depth_tolerance`` a fraction of the depth),
    ``weight`` (size, size) float32 (``|cos|`` of the view angle on the texels seen) and
    ``texels_on_faces``; ``dilation`` passes fill a margin around the texels seen."""
    cam = _camera(camera)
    img = _image(image, "image")
    tex, seen, weight, on_faces = _native.unwrap(
        _points(vertices, "vertices"), _faces(faces), _uv_table(uvs), _faces(uv_faces, "uv_faces"),
        cam, img, int(size), int(dilation), float(depth_tolerance),
    )
    s = int(size)
    return {"texture": tex.reshape(s, s, img.shape[2]), "seen": seen.reshape(s, s),
            "weight": weight.reshape(s, s), "texels_on_faces": on_faces}


def sample_uv(feature_map: ArrayLike, faces: ArrayLike, uvs: ArrayLike, uv_faces: ArrayLike, n_vertices: int) -> np.ndarray:
    """The paper's F_{d->v}: a UV feature map (H, W, C) sampled bilinearly at every corner's UV
    and averaged over each vertex's corners (seams): (n_vertices, C) float32."""
    m = _image(feature_map, "feature_map")
    out = _native.sample_uv(m, _faces(faces), _uv_table(uvs), _faces(uv_faces, "uv_faces"), int(n_vertices))
    return out.reshape(int(n_vertices), m.shape[2])


def _table(x: Optional[ArrayLike], name: str) -> Optional[np.ndarray]:
    if x is None:
        return None
    a = _numpy(x, name)
    if a.dtype.kind not in "fiu":
        raise ValueError(f"{name}: expected numbers, got {a.dtype}")
    if a.ndim == 1:
        a = a[None, :]
    if a.ndim != 2:
        raise ValueError(f"{name}: expected shape (k,) or (B, k), got {a.shape}")
    return _contiguous(a, name, np.float64)


@dataclass
class Rerig:
    """The result of :meth:`Model.rerig`."""

    model: "Model"
    """The carried rig on the corrected mesh."""
    provenance: sp.csr_matrix
    """``P_total``, ``N_out x N_0``: every output vertex as a combination of the original's."""
    clipped_offsets: list
    """Per iteration, the offsets actually applied, on that iteration's input mesh."""
    report: dict
    """Per-step reports, as ``meshlam rerig --json`` prints them."""


class Model:
    """A head rig: FLAME-compatible bases, joints and skin weights. Load one with
    :func:`load_model`.

    >>> import meshlam
    >>> head = meshlam.load_model("builtin")
    >>> head.pose().shape == (1, head.n_vertices, 3)
    True
    """

    def __init__(self, native: "_native.Model"):
        self._m = native

    n_vertices = property(lambda self: self._m.n_vertices, doc="Vertices N.")
    n_faces = property(lambda self: self._m.n_faces, doc="Faces.")
    n_joints = property(lambda self: self._m.n_joints, doc="Joints K.")
    n_shape = property(lambda self: self._m.n_shape, doc="Identity components.")
    n_expression = property(lambda self: self._m.n_expression, doc="Expression components.")
    template = property(lambda self: self._m.template, doc="The rest template (N, 3).")
    faces = property(lambda self: self._m.faces, doc="The faces (F, 3) int64.")
    uv_layout = property(
        lambda self: self._m.uv_layout,
        doc="``(uvs (T, 2), uv_faces (F, 3))``, the per-corner texture coordinates, or None.",
    )
    parents = property(lambda self: self._m.parents, doc="Joint parents, -1 for a root.")
    regions = property(lambda self: self._m.regions, doc="Named vertex regions.")

    @property
    def skin_weights(self) -> sp.csr_matrix:
        """``N x K`` skin weights."""
        return _csr(self._m.skin_weights)

    @property
    def joint_regressor(self) -> sp.csr_matrix:
        """``K x N`` joint regressor."""
        return _csr(self._m.joint_regressor)

    def pose(self, shape=None, expression=None, pose=None, translation=None, eyelids=None) -> np.ndarray:
        """Linear blend skinning of a batch: each argument ``(k,)`` or ``(B, k)``, a table with
        one row broadcast over the batch. ``shape`` and ``expression`` may have fewer
        coefficients than the model (the rest zero); ``pose`` has 3 axis-angle values per joint
        (all of them), ``translation`` 3 and ``eyelids`` 2 (fewer: the rest zero). Returns
        ``(B, N, 3)`` float64."""
        return self._m.pose(
            _table(shape, "shape"),
            _table(expression, "expression"),
            _table(pose, "pose"),
            _table(translation, "translation"),
            _table(eyelids, "eyelids"),
        )

    def synthetic_hair_offsets(self, amplitude: float = 0.05) -> np.ndarray:
        """A hair-like ``(N, 3)`` offset field: ``amplitude`` along the normals over the scalp
        region, fading in at its border (what the benchmarks and ``meshlam demo`` use)."""
        return self._m.synthetic_hair_offsets(float(amplitude))

    def save(self, path: str) -> None:
        """Writes the open layout (``.npz``, or ``.safetensors`` by the extension)."""
        self._m.save(str(path))

    def rerig(
        self,
        offsets: Union[ArrayLike, Sequence[ArrayLike], Callable[[int, np.ndarray], ArrayLike]],
        iterations: Optional[int] = None,
        max_edge: float = 0.01,
    ) -> Rerig:
        """The paper's refinement loop on the rig: clip the offsets per part, deform, correct
        the topology, carry every rig channel and refit the joint regressor.

        ``offsets`` is an ``(N, 3)`` field (split into ``iterations`` equal steps), an
        ``(I, N, 3)`` array or a list of fields (one per iteration), or a callable
        ``offsets(iteration, template) -> (N_t, 3)`` asked at every iteration (a network in
        the loop; ``(N_0, 3)`` offsets on the original vertices are accepted too). The
        regressor factorisations of this model are kept, so later calls are faster.

        Where a field's row count equals the original model's it is read as on the original
        vertices (as ``meshlam rerig`` reads its file); a callable's result is read as on the
        current mesh when its row count fits that mesh, else as on the original vertices."""
        if iterations is not None and not 1 <= int(iterations) <= 1000:
            raise ValueError(f"iterations: must be in 1..=1000, got {iterations}")
        if callable(offsets):
            if iterations is None:
                raise ValueError("iterations: required with a callable")
            out = self._m.rerig_callback(offsets, int(iterations), float(max_edge))
        else:
            if isinstance(offsets, (list, tuple)):
                fields = [_points(o, f"offsets[{i}]") for i, o in enumerate(offsets)]
            else:
                a = _numpy(offsets, "offsets")
                if a.ndim == 3:
                    fields = [_points(a[i], f"offsets[{i}]") for i in range(a.shape[0])]
                else:
                    fields = [_points(a, "offsets")]
            if not fields:
                raise ValueError("offsets: no field given")
            fields = [_contiguous(f, f"offsets[{i}]", np.float64) for i, f in enumerate(fields)]
            out = self._m.rerig_fields(fields, iterations, float(max_edge))
        model, p, clipped, report = out
        return Rerig(Model(model), _csr(p), list(clipped), json.loads(report))

    def export_gltf(
        self,
        path: str,
        identity: Optional[Sequence[float]] = None,
        texture: Optional[str] = None,
        animation: Optional[str] = None,
        max_influences: int = 4,
    ) -> dict:
        """Writes an animatable glTF avatar (``.glb``, or ``.gltf`` with a ``.bin``): the rest
        mesh with ``identity`` baked in, skin, expression and pose-corrective morph targets,
        ``texture`` (a PNG / JPEG file) and ``animation`` (``"demo"`` or a clip file with
        per-frame ``pose``, ``expression``, ``translation``, ``eyelids`` and ``fps``).
        Returns the export report."""
        ident = None if identity is None else [float(x) for x in np.asarray(identity).reshape(-1)]
        report = self._m.export_gltf(
            str(path), ident, None if texture is None else str(texture), animation, int(max_influences)
        )
        return json.loads(report)

    def __repr__(self) -> str:
        return (
            f"Model({self.n_vertices} vertices, {self.n_faces} faces, {self.n_shape} + "
            f"{self.n_expression} components, {self.n_joints} joints)"
        )


def load_model(spec: str, masks=None, uvs=None, eyelids=None) -> Model:
    """``"builtin"`` (the procedural head), a FLAME ``.pkl`` (read without Python pickle
    execution) or the open layout (``.npz`` / ``.safetensors``).

    FLAME's side files, when given, replace what the model has for those parts: ``masks`` a
    ``FLAME_masks.pkl`` (the part regions the offset limits name; a FLAME pickle has none),
    ``uvs`` a ``FLAME_texture.npz`` (``vt``, ``ft``), ``eyelids`` a pair of ``.npy`` files
    (left, right)."""
    if eyelids is not None:
        if isinstance(eyelids, (str, bytes, os.PathLike)) or len(eyelids) != 2:
            raise InputError("eyelids: expected two paths (left, right)")
        eyelids = (str(eyelids[0]), str(eyelids[1]))
    return Model(_native.load_model(
        str(spec),
        None if masks is None else str(masks),
        None if uvs is None else str(uvs),
        eyelids,
    ))
