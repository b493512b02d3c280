"""The data that flows between stages.

Three kinds of geometry pass down the pipeline:

* :class:`IntrinsicMesh` (surface stage): a triangulated region of a model of
  the plane of constant curvature, with springs and their exact target lengths.
* :class:`Embedding` (embed stage): positions in R^3 for those vertices, in
  hyperbolic units (curvature -1, so lengths compare directly with the targets).
* :class:`Solid` (thicken, simplify, support): a closed triangle mesh in
  millimetres.

Each converts to and from an :class:`~fabkit.artifact.Artifact` (named numpy
arrays plus a JSON-able ``info`` dict), which is what the runner caches.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, cast

import numpy as np

from fabkit.artifact import Artifact

# Spring kinds (IntrinsicMesh.spring_kind).
EDGE = 0  #: a mesh edge
BEND = 1  #: joins the two opposite vertices of two adjacent triangles (or quad bend spring)
SHEAR = 2  #: a quad's diagonal

#: Models the intrinsic coordinates ``uv`` may be given in.
MODELS = ("poincare_disk", "upper_half_plane", "euclidean_plane", "sphere_stereographic")


@dataclass
class IntrinsicMesh:
    """A meshed region of a surface of constant curvature.

    Attributes
    ----------
    uv : (n, 2) float64
        Vertex coordinates in ``model``.
    faces : (m, 3) int64
        Triangles, counter-clockwise in the model's (u, v) orientation.
    springs : (k, 2) int64
        Vertex pairs joined by a spring; every mesh edge appears exactly once
        with kind EDGE (for quad meshes, the quad sides; the diagonal each
        quad is split along is a SHEAR spring).
    rest : (k,) float64, hyperbolic units
        Exact intrinsic distance between the spring's ends (the target length).
    spring_kind : (k,) int8
        EDGE, BEND or SHEAR.
    model : str
        One of MODELS.
    curvature : float
        -1 (hyperbolic), 0 (Euclidean) or +1 (sphere).
    period : dict or None
        None, or ``{"type": "translation_x" | "dilation", "value": float}``
        for quotient surfaces; an edge between vertices on either side of the
        seam then has its length measured with one end moved by the period.
    face_labels : (m,) int32
        Region label per face (disk ring, tile, ...); 0 where unlabelled.
    label_names : list of str
        Name of each label value.
    info : dict
        Facts about the region: exact ``area``, ``boundary_length``,
        ``euler_characteristic`` and the mesh-quality figures.
    """

    uv: np.ndarray
    faces: np.ndarray
    springs: np.ndarray
    rest: np.ndarray
    spring_kind: np.ndarray
    model: str
    curvature: float = -1.0
    period: dict | None = None
    face_labels: np.ndarray | None = None
    label_names: list[str] = field(default_factory=lambda: ["surface"])
    info: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        self.uv = np.ascontiguousarray(self.uv, dtype=np.float64)
        self.faces = np.ascontiguousarray(self.faces, dtype=np.int64).reshape(-1, 3)
        self.springs = np.ascontiguousarray(self.springs, dtype=np.int64).reshape(-1, 2)
        self.rest = np.ascontiguousarray(self.rest, dtype=np.float64)
        self.spring_kind = np.ascontiguousarray(self.spring_kind, dtype=np.int8)
        if self.face_labels is None:
            self.face_labels = np.zeros(len(self.faces), dtype=np.int32)
        self.face_labels = np.ascontiguousarray(self.face_labels, dtype=np.int32)

    @property
    def n_vertices(self) -> int:
        return len(self.uv)

    @property
    def edges(self) -> np.ndarray:
        """(e, 2) int64: the springs of kind EDGE."""
        return self.springs[self.spring_kind == EDGE]

    def to_artifact(self) -> Artifact:
        return Artifact(
            arrays={
                "uv": self.uv,
                "faces": self.faces,
                "springs": self.springs,
                "rest": self.rest,
                "spring_kind": self.spring_kind,
                "face_labels": cast(np.ndarray, self.face_labels),  # never None after __post_init__
            },
            info={
                "model": self.model,
                "curvature": float(self.curvature),
                "period": self.period,
                "label_names": list(self.label_names),
                **self.info,
            },
        )

    @classmethod
    def from_artifact(cls, art: Artifact) -> "IntrinsicMesh":
        info = dict(art.info)
        return cls(
            uv=art.arrays["uv"],
            faces=art.arrays["faces"],
            springs=art.arrays["springs"],
            rest=art.arrays["rest"],
            spring_kind=art.arrays["spring_kind"],
            face_labels=art.arrays["face_labels"],
            model=info.pop("model"),
            curvature=info.pop("curvature"),
            period=info.pop("period"),
            label_names=info.pop("label_names"),
            info=info,
        )


@dataclass
class Embedding:
    """Positions in R^3 of an intrinsic mesh's vertices.

    Attributes
    ----------
    positions : (n, 3) float64, hyperbolic units
    residual : (k,) float64
        Relative length error (|x_i - x_j| - rest) / rest per spring of the
        intrinsic mesh, in the same order.
    info : dict
        ``residual_rms``, ``residual_max`` (over EDGE springs), ``seconds``,
        ``iterations``, ``stop_reason``, ``min_clearance`` and solver figures.
    """

    positions: np.ndarray
    residual: np.ndarray
    info: dict[str, Any] = field(default_factory=dict)

    def to_artifact(self) -> Artifact:
        return Artifact(
            arrays={"positions": np.asarray(self.positions, np.float64), "residual": np.asarray(self.residual, np.float64)},
            info=dict(self.info),
        )

    @classmethod
    def from_artifact(cls, art: Artifact) -> "Embedding":
        return cls(positions=art.arrays["positions"], residual=art.arrays["residual"], info=dict(art.info))


@dataclass
class Solid:
    """A closed, consistently wound triangle mesh in millimetres.

    Attributes
    ----------
    vertices : (n, 3) float64, mm
    faces : (m, 3) int64, outward-facing (counter-clockwise seen from outside)
    face_labels : (m,) int32
        Region label per face, carried from IntrinsicMesh.face_labels where the
        stage can (0 elsewhere: base, supports, rims).
    info : dict
        Stage figures (``scale_mm``, ``thickness_mm``, ``volume_mm3``, ...).
    """

    vertices: np.ndarray
    faces: np.ndarray
    face_labels: np.ndarray | None = None
    info: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        self.vertices = np.ascontiguousarray(self.vertices, dtype=np.float64).reshape(-1, 3)
        self.faces = np.ascontiguousarray(self.faces, dtype=np.int64).reshape(-1, 3)
        if self.face_labels is None:
            self.face_labels = np.zeros(len(self.faces), dtype=np.int32)
        self.face_labels = np.ascontiguousarray(self.face_labels, dtype=np.int32)

    def to_artifact(self) -> Artifact:
        return Artifact(
            # face_labels is never None after __post_init__
            arrays={"vertices": self.vertices, "faces": self.faces, "face_labels": cast(np.ndarray, self.face_labels)},
            info=dict(self.info),
        )

    @classmethod
    def from_artifact(cls, art: Artifact) -> "Solid":
        return cls(
            vertices=art.arrays["vertices"],
            faces=art.arrays["faces"],
            face_labels=art.arrays.get("face_labels"),
            info=dict(art.info),
        )
