"""Type stubs of the extension module; the documented API is the `meshlam` package."""

from typing import Any, Callable, Optional, Sequence

import numpy as np

CsrParts = tuple[np.ndarray, np.ndarray, np.ndarray, tuple[int, int]]

class MeshlamError(ValueError):
    """An input the engine refused, or an operation that could not complete."""

class InputError(MeshlamError):
    """A file, tensor or argument the engine cannot use (unreadable, wrong format, shape or value)."""

class MeshError(MeshlamError):
    """A mesh the engine refused, or a mesh operation that could not complete."""

class RigError(MeshlamError):
    """A rig the engine refused, or a rig operation (posing, the refinement loop, the transfer,
    the glTF export) that could not complete."""

def correct_topology(
    vertices: np.ndarray,
    faces_in: np.ndarray,
    max_edge: float,
    reference: Optional[np.ndarray] = None,
    locked: Optional[np.ndarray] = None,
) -> tuple[np.ndarray, np.ndarray, CsrParts, np.ndarray, CsrParts, str]: ...
def inspect(vertices: np.ndarray, faces_in: np.ndarray) -> str: ...
def repair(
    vertices: np.ndarray, faces_in: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, str]: ...
def isotropic_remesh(
    vertices: np.ndarray,
    faces_in: np.ndarray,
    target_edge: float,
    iterations: int = 10,
    feature_angle: Optional[float] = None,
    surface_tolerance: float = 0.1,
    keep_seams: bool = True,
) -> tuple[np.ndarray, np.ndarray, CsrParts, str]: ...
def continuous_remesh_step(
    vertices: np.ndarray,
    faces_in: np.ndarray,
    edge_length: np.ndarray,
    locked: Optional[np.ndarray] = None,
    flip: bool = True,
) -> tuple[np.ndarray, np.ndarray, CsrParts, np.ndarray, np.ndarray, str]: ...
def uniform_laplacian(n_vertices: int, faces_in: np.ndarray) -> CsrParts: ...
def cotan_laplacian(vertices: np.ndarray, faces_in: np.ndarray) -> tuple[CsrParts, str]: ...
def mass_matrix(vertices: np.ndarray, faces_in: np.ndarray, kind: str = "voronoi") -> CsrParts: ...
def closest_points(
    vertices: np.ndarray, faces_in: np.ndarray, queries: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]: ...
def ray_cast(
    vertices: np.ndarray, faces_in: np.ndarray, origins: np.ndarray, directions: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]: ...
def rasterize(
    vertices: np.ndarray, faces_in: np.ndarray, camera_json: str, cull_back_faces: bool
) -> tuple[np.ndarray, np.ndarray, np.ndarray]: ...
def unwrap(
    vertices: np.ndarray,
    faces_in: np.ndarray,
    uvs: np.ndarray,
    uv_faces: np.ndarray,
    camera_json: str,
    photo: np.ndarray,
    size: int,
    dilation: int,
    depth_tolerance: float,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, int]: ...
def render(
    vertices: np.ndarray,
    faces_in: np.ndarray,
    camera_json: str,
    uvs: Optional[np.ndarray] = None,
    uv_faces: Optional[np.ndarray] = None,
    texture: Optional[np.ndarray] = None,
) -> tuple[np.ndarray, int, np.ndarray]: ...
def sample_uv(
    feature_map: np.ndarray, faces_in: np.ndarray, uvs: np.ndarray, uv_faces: np.ndarray, n_vertices: int
) -> np.ndarray: ...
def passthrough(vertices: np.ndarray) -> np.ndarray: ...
def bench_correct_topology(
    vertices: np.ndarray,
    faces_in: np.ndarray,
    max_edge: float,
    reference: Optional[np.ndarray] = None,
    repeat: int = 10,
) -> list[float]: ...

class LaplacianLoss:
    def __init__(
        self,
        faces_in: np.ndarray,
        n_vertices: Optional[int] = None,
        reference: Optional[np.ndarray] = None,
        kind: str = "uniform",
    ) -> None: ...
    @property
    def n_vertices(self) -> int: ...
    def value_and_grad(self, vertices: np.ndarray) -> tuple[Any, np.ndarray]: ...

class Model:
    n_vertices: int
    n_faces: int
    n_joints: int
    n_shape: int
    n_expression: int
    template: np.ndarray
    faces: np.ndarray
    uv_layout: Optional[tuple[np.ndarray, np.ndarray]]
    parents: list[int]
    skin_weights: CsrParts
    joint_regressor: CsrParts
    regions: dict[str, np.ndarray]
    def pose(
        self,
        shape: Optional[np.ndarray] = None,
        expression: Optional[np.ndarray] = None,
        pose: Optional[np.ndarray] = None,
        translation: Optional[np.ndarray] = None,
        eyelids: Optional[np.ndarray] = None,
    ) -> np.ndarray: ...
    def synthetic_hair_offsets(self, amplitude: float) -> np.ndarray: ...
    def save(self, path: str) -> None: ...
    def rerig_fields(
        self, fields: Sequence[np.ndarray], iterations: Optional[int] = None, max_edge: float = 0.01
    ) -> tuple["Model", CsrParts, list[np.ndarray], str]: ...
    def rerig_callback(
        self, offsets_for: Callable[[int, np.ndarray], Any], iterations: int, max_edge: float = 0.01
    ) -> tuple["Model", CsrParts, list[np.ndarray], str]: ...
    def export_gltf(
        self,
        path: str,
        identity: Optional[Sequence[float]] = None,
        texture: Optional[str] = None,
        animation: Optional[str] = None,
        max_influences: int = 4,
    ) -> str: ...

def load_model(
    spec: str,
    masks: str | None = None,
    uvs: str | None = None,
    eyelids: tuple[str, str] | None = None,
) -> Model: ...
