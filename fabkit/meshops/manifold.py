"""manifold3d behind one interface: the only module that knows which release is installed.

fabkit supports manifold3d 3.5 and 4.x. Between them the library changed
what a failure looks like (3.5 returns a Manifold whose ``status()`` is an
error; 4.x raises ``ManifoldError`` from the constructor and from any call
that reads an invalid Manifold), how a fill rule is chosen (3.5's
``FillRule`` argument, 4.x's ``CrossSection.even_odd`` / ``non_zero``),
dropped ``Manifold.compose``, renamed the keyword of circle resolution
(``circular_segments`` became ``quality``) and made ``decompose`` volumetric
(4.x keeps a void inside the body around it; 3.5 returns each closed shell).
Everything fabkit does that touches one of those goes through a function
here, so the next change of the library is a change of this file.

Every function that returns a Manifold returns the library's own object.
Methods that mean the same in every supported release are called on it
directly: ``translate``, ``rotate``, ``transform``, ``bounding_box``,
``volume``, ``surface_area``, ``genus``, ``ray_cast``, ``slice``,
``project``, ``min_gap``, ``as_original``, ``original_id``, the operators
``+ - ^``, and on a CrossSection ``area``, ``to_polygons``, ``extrude``,
``simplify``, ``decompose`` and its operators. The tests run against both
releases (``.ci/run``), so a method whose meaning drifts shows there.

Meshes cross this boundary as numpy arrays in millimetres: vertices ``(n, 3)
float64``, faces ``(m, 3) int64`` wound outward.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np

#: manifold3d's status name of a valid Manifold.
OK = "NoError"


class NotASolid(Exception):
    """manifold3d refused a mesh or an operation; ``status`` is its error name (``NotManifold``, ...)."""

    def __init__(self, status: str, what: str = "mesh"):
        self.status = status
        super().__init__(f"manifold3d refused the {what} ({status})")


def _lib():
    import manifold3d

    return manifold3d


@lru_cache(maxsize=1)
def version() -> tuple[int, ...]:
    """The installed manifold3d release as (major, minor, patch)."""
    m3 = _lib()
    if hasattr(m3, "version"):
        return tuple(int(x) for x in m3.version())
    from importlib.metadata import version as dist_version

    parts = (dist_version("manifold3d").split(".") + ["0", "0"])[:3]
    return tuple(int("".join(ch for ch in p if ch.isdigit()) or 0) for p in parts)


def _errors() -> tuple[type[BaseException], ...]:
    """The exceptions a manifold3d call raises instead of returning an error status (none before 4.0)."""
    err = getattr(_lib(), "ManifoldError", None)
    return (err,) if err is not None else ()


def _status_of_exception(exc: BaseException) -> str:
    code = getattr(exc, "code", None)
    return getattr(code, "name", None) or "NotManifold"


def status(manifold) -> str:
    """manifold3d's status name of ``manifold`` (``"NoError"`` when valid); never raises."""
    return manifold.status().name


# ---------------------------------------------------------------- arrays <-> Manifold


def from_arrays(
    vertices: np.ndarray,
    faces: np.ndarray,
    *,
    precision: str = "float64",
    face_ids: bool = False,
    original_id: int | None = None,
):
    """A Manifold of a closed mesh whose shared vertex indices make it a 2-manifold.

    Parameters
    ----------
    vertices : (n, 3) float64, mm
    faces : (m, 3) int64, outward
    precision : 'float64' or 'float32'
        The vertex type handed over (``Mesh64`` or ``Mesh``). float32 is
        what an STL keeps; float64 keeps what a stage computed.
    face_ids : bool
        Give each triangle its index as face id, so that :func:`labelled_arrays`
        of a boolean's result tells which input triangle each output one came from.
    original_id : int, optional
        The mesh's id (from :func:`reserve_ids`), so that faces from it can be
        told apart after a boolean.

    Raises
    ------
    NotASolid
        manifold3d does not accept the mesh (open, non-manifold, unwelded,
        non-finite or out-of-range coordinates).
    """
    m3 = _lib()
    wide = precision == "float64"
    fdt, idt = (np.float64, np.uint64) if wide else (np.float32, np.uint32)
    V = np.array(vertices, dtype=fdt, order="C", copy=True).reshape(-1, 3)
    F = np.array(faces, dtype=idt, order="C", copy=True).reshape(-1, 3)
    kw = {}
    if face_ids:
        kw["face_id"] = np.arange(len(F), dtype=idt)
    if original_id is not None:
        kw["run_index"] = np.array([0, 3 * len(F)], dtype=idt)
        kw["run_original_id"] = np.array([original_id], dtype=np.uint32)
    mesh_type = m3.Mesh64 if wide else m3.Mesh
    try:
        man = m3.Manifold(mesh_type(vert_properties=V, tri_verts=F, **kw))
    except _errors() as exc:
        raise NotASolid(_status_of_exception(exc)) from None
    if status(man) != OK:
        raise NotASolid(status(man))
    return man


def try_from_arrays(vertices: np.ndarray, faces: np.ndarray, **kw):
    """``(Manifold, "NoError")``, or ``(None, status)`` where :func:`from_arrays` would raise."""
    try:
        return from_arrays(vertices, faces, **kw), OK
    except NotASolid as exc:
        return None, exc.status


def is_solid(vertices: np.ndarray, faces: np.ndarray, **kw) -> bool:
    """Whether manifold3d accepts the mesh as a closed manifold, and it is not empty."""
    man, st = try_from_arrays(vertices, faces, **kw)
    return st == OK and not man.is_empty()


def to_arrays(manifold, precision: str = "float64") -> tuple[np.ndarray, np.ndarray]:
    """(vertices (n, 3) float64 mm, faces (m, 3) int64) of a valid Manifold.

    ``precision`` 'float32' rounds the vertices to float32 first (as an STL
    keeps them), 'float64' keeps what manifold3d computed.
    """
    mesh = manifold.to_mesh64() if precision == "float64" else manifold.to_mesh()
    V = np.array(mesh.vert_properties, dtype=np.float64)[:, :3].copy()
    F = np.array(mesh.tri_verts, dtype=np.int64).reshape(-1, 3)
    return V, F


@dataclass
class LabelledArrays:
    """A Manifold's mesh with, per triangle, where it came from."""

    vertices: np.ndarray  #: (n, 3) float64, mm
    faces: np.ndarray  #: (m, 3) int64
    face_id: np.ndarray  #: (m,) int64: the face id of the input triangle it is part of
    source_id: np.ndarray  #: (m,) int64: the original id of the mesh it came from


def labelled_arrays(manifold) -> LabelledArrays:
    """The mesh of a valid Manifold with each triangle's face id and source mesh id (-1 where none was given)."""
    mesh = manifold.to_mesh64()
    V = np.array(mesh.vert_properties, dtype=np.float64)[:, :3].copy()
    F = np.array(mesh.tri_verts, dtype=np.int64).reshape(-1, 3)
    run = np.array(mesh.run_index, dtype=np.int64) // 3
    source = np.repeat(np.array(mesh.run_original_id, dtype=np.int64), np.diff(run)) if len(run) > 1 else np.zeros(0)
    face_id = np.array(mesh.face_id, dtype=np.int64)
    if len(source) != len(F):
        source = np.full(len(F), -1, np.int64)
    if len(face_id) != len(F):
        face_id = np.full(len(F), -1, np.int64)
    return LabelledArrays(V, F, face_id, source)


def reserve_ids(n: int = 1) -> int:
    """The first of ``n`` fresh original ids for :func:`from_arrays`."""
    return int(_lib().Manifold.reserve_ids(int(n)))


# ---------------------------------------------------------------- booleans and pieces


def _op(name: str):
    return getattr(_lib().OpType, name)


def union(parts):
    """The boolean union of the Manifolds in ``parts`` (one batch); check :func:`status`."""
    parts = list(parts)
    if not parts:
        return _lib().Manifold()
    if len(parts) == 1:
        return parts[0]
    return _lib().Manifold.batch_boolean(parts, _op("Add"))


def intersection(parts):
    """The boolean intersection of the Manifolds in ``parts``; check :func:`status`."""
    parts = list(parts)
    return parts[0] if len(parts) == 1 else _lib().Manifold.batch_boolean(parts, _op("Intersect"))


def compose(parts):
    """One Manifold of parts that do not overlap (3.5's lazy ``compose``; a union where it is gone)."""
    m3 = _lib()
    if hasattr(m3.Manifold, "compose"):
        return m3.Manifold.compose(list(parts))
    return union(parts)


def simplify(manifold, tolerance_mm: float):
    """``manifold.simplify(tolerance_mm)``; an invalid Manifold is returned as it is, to be told by its status."""
    if status(manifold) != OK:
        return manifold
    return manifold.simplify(float(tolerance_mm))


def shell_labels(faces: np.ndarray) -> np.ndarray:
    """(m,) int64: the closed shell (connected piece of surface, through shared vertices) of each face."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    F = np.asarray(faces, np.int64).reshape(-1, 3)
    if len(F) == 0:
        return np.zeros(0, np.int64)
    n = int(F.max()) + 1
    rows = np.repeat(np.arange(len(F)), 3)
    incidence = coo_matrix((np.ones(3 * len(F)), (rows, F.ravel())), shape=(len(F), n)).tocsr()
    _, labels = connected_components(incidence @ incidence.T, directed=False)
    return labels.astype(np.int64)


def shells(manifold) -> list:
    """Each closed shell of a valid Manifold as a Manifold of its own, voids included (negative volume).

    This is 3.5's ``decompose``: a void inside a body is a shell of its own,
    so a sealed air pocket counts as a second body. (4.x's ``decompose``
    keeps voids with the body around them.) Face ids and source ids carry
    over, so :func:`labelled_arrays` of a shell still tells where its faces came from.
    """
    if version() < (4, 0, 0):  # decompose still splits by shell
        return list(manifold.decompose())
    mesh = manifold.to_mesh64()
    F = np.array(mesh.tri_verts, dtype=np.int64).reshape(-1, 3)
    labels = shell_labels(F)
    if len(F) == 0 or labels.max() == 0:
        return [manifold] if len(F) else []
    m3 = _lib()
    V = np.array(mesh.vert_properties, dtype=np.float64)[:, :3]
    run = np.array(mesh.run_index, dtype=np.int64) // 3
    run_ids = np.array(mesh.run_original_id, dtype=np.uint32)
    face_id = np.array(mesh.face_id, dtype=np.uint64)
    out = []
    for k in range(int(labels.max()) + 1):
        pick = np.flatnonzero(labels == k)  # in order, so each run stays one contiguous block
        used, Fk = np.unique(F[pick], return_inverse=True)
        counts = np.diff(np.searchsorted(pick, run))
        keep = counts > 0
        kw = {"run_index": np.r_[0, 3 * np.cumsum(counts[keep])].astype(np.uint64), "run_original_id": run_ids[keep]}
        if len(face_id) == len(F):
            kw["face_id"] = np.ascontiguousarray(face_id[pick])
        sub = m3.Mesh64(
            vert_properties=np.ascontiguousarray(V[used]),
            tri_verts=np.ascontiguousarray(Fk.reshape(-1, 3), dtype=np.uint64),
            **kw,
        )
        try:
            out.append(m3.Manifold(sub))
        except _errors() as exc:
            raise NotASolid(_status_of_exception(exc), "shell of a solid") from None
    return out


# ---------------------------------------------------------------- primitives and cross-sections


def cube(size, center: bool = False):
    """A box of ``size`` (3,) mm, from the origin (or centred on it)."""
    return _lib().Manifold.cube(tuple(float(s) for s in size), center)


def cylinder(height_mm: float, radius_mm: float, radius_top_mm: float | None = None, segments: int = 0, center: bool = False):
    """A (truncated) cone standing on z = 0 (or centred on it), as a polygon of ``segments`` sides (0: the library's default)."""
    top = radius_mm if radius_top_mm is None else radius_top_mm
    return _lib().Manifold.cylinder(float(height_mm), float(radius_mm), float(top), int(segments), center)


def sphere(radius_mm: float, segments: int = 0):
    """A sphere about the origin, ``segments`` round its equator (0: the library's default)."""
    return _lib().Manifold.sphere(float(radius_mm), int(segments))


def revolve(section, segments: int):
    """A CrossSection in the (r, z) half-plane revolved about the z axis, as ``segments`` sides."""
    return _lib().Manifold.revolve(section, int(segments))


def hull(points: np.ndarray):
    """The convex hull of (k, 3) points, mm, as a Manifold."""
    return _lib().Manifold.hull_points(np.ascontiguousarray(points, dtype=np.float64))


#: Fill rules for :func:`cross_section`: which regions of overlapping contours are inside.
FILL_RULES = ("positive", "even_odd", "non_zero")


def cross_section(contours, fill: str = "positive"):
    """A CrossSection of closed 2-d contours ((k, 2) arrays, mm) under a fill rule.

    ``positive``: inside where the contours wind counter-clockwise at least
    once (the default); ``even_odd``: inside where an odd number of contours
    surround the point; ``non_zero``: where any do.
    """
    m3 = _lib()
    polys = [np.ascontiguousarray(c, dtype=np.float64).reshape(-1, 2) for c in contours]
    if fill not in FILL_RULES:
        raise ValueError(f"unknown fill rule {fill!r}; expected one of {FILL_RULES}")
    if hasattr(m3, "FillRule"):  # 3.x
        rule = {"positive": "Positive", "even_odd": "EvenOdd", "non_zero": "NonZero"}[fill]
        return m3.CrossSection(polys, getattr(m3.FillRule, rule))
    if fill == "positive":
        return m3.CrossSection(polys)
    return getattr(m3.CrossSection, fill)(polys)


def circle(radius_mm: float, segments: int = 0):
    """A circle about the origin as a CrossSection, a polygon of ``segments`` sides (0: the library's default)."""
    return _lib().CrossSection.circle(float(radius_mm), int(segments))


def union_2d(sections):
    """The union of CrossSections in one batch."""
    sections = list(sections)
    if len(sections) == 1:
        return sections[0]
    return _lib().CrossSection.batch_boolean(sections, _op("Add"))


def hull_2d(points: np.ndarray):
    """The convex hull of (k, 2) points, mm, as a CrossSection."""
    return _lib().CrossSection.hull_points(np.ascontiguousarray(points, dtype=np.float64).reshape(-1, 2))


def offset_round(section, delta_mm: float, segments: int = 0):
    """``section`` grown by ``delta_mm`` (shrunk when negative) with round joins of ``segments`` per circle."""
    m3 = _lib()
    return section.offset(float(delta_mm), m3.JoinType.Round, 2.0, int(segments))
