"""The mesh the printability checks look at, with the derived data they share.

:class:`PrintMesh` holds an indexed triangle mesh in millimetres and computes,
once and on demand, what several checks need: face areas and normals, the
edge incidence, the trimesh and manifold3d views of it. The manifold3d view
exists only for a closed, edge-manifold mesh; checks that cast rays or slice
layers report "not checked" otherwise.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
import numpy as np


@dataclass
class EdgeIncidence:
    """Undirected edges and how the faces use them.

    Attributes
    ----------
    edges : (e, 2) int64
        Vertex pairs, smaller index first.
    count : (e,) int64
        Number of faces using each edge (1: open, 2: manifold, > 2: non-manifold).
    inconsistent : (e,) bool
        Edges used by exactly two faces that traverse it in the same direction
        (one of the two faces is wound the wrong way).
    """

    edges: np.ndarray
    count: np.ndarray
    inconsistent: np.ndarray


@dataclass
class PrintMesh:
    """An indexed triangle mesh in millimetres, the input of the checks.

    Attributes
    ----------
    vertices : (n, 3) float64, mm
    faces : (m, 3) int64
        Counter-clockwise seen from outside.
    name : str
        Shown in messages (the file or the stage).
    anchors : (k, 3) float64, mm, optional
        Points of support struts (their faces' vertices): an overhang within
        ``anchor_reach_mm`` of one, horizontally, and no more than that above
        it, is held up by the strut.
    anchor_reach_mm : float, mm
    strut_faces : (s,) int64, optional
        Faces of support struts: thin by design (they break off), so the
        thickness check does not sample them; the renders draw them apart.
    """

    vertices: np.ndarray
    faces: np.ndarray
    name: str = "print"
    anchors: np.ndarray | None = None
    anchor_reach_mm: float = 0.0
    strut_faces: np.ndarray | None = None

    def __post_init__(self) -> None:
        self.vertices = np.ascontiguousarray(self.vertices, dtype=np.float64).reshape(-1, 3)
        self.faces = np.ascontiguousarray(self.faces, dtype=np.int64).reshape(-1, 3)

    # -- per-face geometry -------------------------------------------------
    @cached_property
    def triangles(self) -> np.ndarray:
        """(m, 3, 3) float64, mm: the corners of every face."""
        return self.vertices[self.faces]

    @cached_property
    def cross(self) -> np.ndarray:
        """(m, 3) float64, mm^2: (b - a) x (c - a), twice the area along the normal."""
        t = self.triangles
        return np.cross(t[:, 1] - t[:, 0], t[:, 2] - t[:, 0])

    @cached_property
    def face_areas(self) -> np.ndarray:
        """(m,) float64, mm^2."""
        return 0.5 * np.linalg.norm(self.cross, axis=1)

    @cached_property
    def face_normals(self) -> np.ndarray:
        """(m, 3) float64: unit outward normals (zero for zero-area faces)."""
        n = np.linalg.norm(self.cross, axis=1, keepdims=True)
        return np.divide(self.cross, n, out=np.zeros_like(self.cross), where=n > 0)

    @cached_property
    def centroids(self) -> np.ndarray:
        """(m, 3) float64, mm."""
        return self.triangles.mean(axis=1)

    @cached_property
    def signed_volume(self) -> float:
        """mm^3, by the divergence theorem (meaningful for closed meshes)."""
        t = self.triangles
        return float(np.einsum("ij,ij->i", t[:, 0], np.cross(t[:, 1], t[:, 2])).sum() / 6.0)

    @property
    def z_min(self) -> float:
        return float(self.vertices[:, 2].min())

    @property
    def bounds(self) -> np.ndarray:
        """(2, 3) float64, mm: lower and upper corner."""
        return np.array([self.vertices.min(axis=0), self.vertices.max(axis=0)])

    # -- topology ------------------------------------------------------------
    @cached_property
    def _edge_index(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Unique undirected edges (e, 2), the edge of every directed face edge (3m,), and their direction (3m,) bool."""
        directed = np.concatenate([self.faces[:, [0, 1]], self.faces[:, [1, 2]], self.faces[:, [2, 0]]])
        forward = directed[:, 0] < directed[:, 1]
        lo = np.minimum(directed[:, 0], directed[:, 1])
        hi = np.maximum(directed[:, 0], directed[:, 1])
        n = max(int(self.vertices.shape[0]), 1)
        keys, inverse = np.unique(lo * n + hi, return_inverse=True)
        edges = np.stack([keys // n, keys % n], axis=1)
        return edges, inverse.reshape(-1), forward

    @cached_property
    def incidence(self) -> EdgeIncidence:
        edges, inverse, forward = self._edge_index
        count = np.bincount(inverse, minlength=len(edges))
        n_forward = np.bincount(inverse, weights=forward, minlength=len(edges))
        inconsistent = (count == 2) & (n_forward != 1)
        return EdgeIncidence(edges=edges, count=count, inconsistent=inconsistent)

    @cached_property
    def body_labels(self) -> np.ndarray:
        """(m,) int64: connected component (faces sharing an edge) of every face."""
        from scipy.sparse import coo_matrix
        from scipy.sparse.csgraph import connected_components

        m = len(self.faces)
        _, inverse, _ = self._edge_index
        face_of = np.tile(np.arange(m), 3)
        # faces joined through the edge node: a bipartite face-edge graph
        n_edges = int(inverse.max()) + 1 if m else 0
        graph = coo_matrix((np.ones(3 * m), (face_of, m + inverse)), shape=(m + n_edges, m + n_edges))
        _, labels = connected_components(graph, directed=False)
        labels = labels[:m]
        _, labels = np.unique(labels, return_inverse=True)
        return labels.reshape(-1).astype(np.int64)

    @property
    def n_bodies(self) -> int:
        return int(self.body_labels.max()) + 1 if len(self.faces) else 0

    @property
    def is_closed(self) -> bool:
        inc = self.incidence
        return bool(len(inc.count) and np.all(inc.count == 2) and not inc.inconsistent.any())

    # -- library views -------------------------------------------------------
    @cached_property
    def trimesh(self):
        """A ``trimesh.Trimesh`` of the same vertices and faces (not re-processed)."""
        import trimesh

        return trimesh.Trimesh(self.vertices, self.faces, process=False, validate=False)

    @cached_property
    def manifold(self):
        """A ``manifold3d.Manifold``, or None when the mesh is not a closed manifold."""
        from fabkit.meshops import manifold as m3

        if not self.is_closed or self.signed_volume <= 0:
            return None
        man, status = m3.try_from_arrays(self.vertices, self.faces, precision="float32")
        if status != m3.OK or man.is_empty():
            return None
        return man

    @classmethod
    def from_arrays(cls, vertices: np.ndarray, faces: np.ndarray, name: str = "print") -> "PrintMesh":
        return cls(vertices=vertices, faces=faces, name=name)


def fmt_count(n: int, noun: str, plural: str | None = None) -> str:
    """``1 open edge``, ``2 open edges``: a count and its noun, singular for one (``plural`` default: noun + s)."""
    return f"{n} {noun if n == 1 else (plural or noun + 's')}"


def fmt_point(p) -> str:
    """``(x, y, z)`` in mm with one decimal."""
    return "(" + ", ".join(f"{float(c) + 0.0:.1f}".replace("-0.0", "0.0") for c in p) + ")"
