"""``mesh``: a user's own triangle mesh (OBJ, PLY or OFF), with target lengths from the metric or the file.

The file's vertex ``x, y`` are coordinates in ``model`` (``z`` is ignored);
the region is the union of the mesh's geodesic triangles.

* ``lengths: metric``: every spring's target is the distance in ``model``
  between its ends; with ``edge_length``, every triangle is split in four
  (at the geodesic midpoints of its sides, so the region is unchanged) until
  no edge is longer.
* ``lengths: file``: the targets of the mesh edges come from a PLY ``edge``
  element (``vertex1``, ``vertex2`` and the property ``length_property``);
  every mesh edge must be listed. Bending springs get the distance of the two
  triangles laid out side by side in the curvature (law of cosines across the
  shared edge). ``uv`` is then only a starting picture: recomputing lengths
  from it does not give the targets.

A relative ``path`` is read from ``base_dir``, the recipe's folder (the
runner passes it; ``generate(section, base_dir)``). Broken input is refused
before meshing, with one line naming the problem: a missing file or an
unknown extension (:class:`~fabkit.errors.RecipeError`), an unreadable file,
NaN or infinite coordinates, vertices outside the model, repeated vertices in
a face, duplicate faces, edges shared by more than two faces, vertices where
two sheets touch, zero-length edges, zero-area or folded-over faces, missing
or impossible file lengths (:class:`~fabkit.errors.StageFailed`).
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Literal

import numpy as np
from pydantic import Field, model_validator

from fabkit.errors import RecipeError, StageFailed
from fabkit.io.obj import ObjError, read_obj
from fabkit.surfaces._common import MODEL_OF_CURVATURE, CommonSection
from fabkit.surfaces._usermesh_checks import check_domain, check_faces, check_oriented, check_topology, fail

if TYPE_CHECKING:
    from fabkit.surfaces.tiling.space import Space

KIND = "mesh"
SUFFIXES = (".obj", ".ply", ".off")
_MODEL_CURVATURE = {"poincare_disk": -1, "upper_half_plane": -1, "euclidean_plane": 0, "sphere_stereographic": 1}
#: at most this many 1-to-4 splits (4**12 = 16.8 million faces per triangle of the file, past any face budget;
#: the recipe's face budget refuses a finer edge_length before meshing)
MAX_LEVELS = 12


class Section(CommonSection):
    """Recipe section of ``surface: {kind: mesh}``."""

    kind: Literal["mesh"] = Field(default="mesh", description="a user's own triangle mesh file")
    path: str | None = Field(
        default=None, description="OBJ, PLY or OFF file (required; an OBJ's v and f lines are read, its texture coordinates, normals and "
        "materials ignored, polygons split into fans); a relative path is read from the recipe's folder"
    )
    model: Literal["poincare_disk", "upper_half_plane", "euclidean_plane", "sphere_stereographic"] | None = Field(
        default=None,
        description="model of the file's x, y coordinates (z is ignored); null: poincare_disk, euclidean_plane "
        "or sphere_stereographic for curvature -1, 0, +1",
    )
    lengths: Literal["metric", "file"] = Field(
        default="metric",
        description="metric: targets are the model's distances between the vertices; "
        "file: the edges' targets come from the PLY file's edge element, and the vertices' x, y only draw the mesh "
        "(any drawing will do: the embedding measures the surface along its edges)",
    )
    length_property: str = Field(
        default="length", description="lengths: file: the property of the PLY edge element that holds each edge's length (intrinsic units)"
    )
    edge_length: float | None = Field(
        default=None,
        gt=0,
        description="lengths: metric only: split every triangle in four until no edge is longer than this "
        "(intrinsic units); null: the file's mesh as it is",
    )

    @model_validator(mode="after")
    def _consistent(self):
        if self.model is not None and _MODEL_CURVATURE[self.model] != self.curvature:
            raise ValueError(
                f"model {self.model} has curvature {_MODEL_CURVATURE[self.model]}, not {self.curvature}; "
                f"set curvature: {_MODEL_CURVATURE[self.model]}"
            )
        if self.lengths == "file" and self.edge_length is not None:
            raise ValueError("edge_length splits triangles by the metric; it cannot be used with lengths: file")
        return self


def model_of(section: Section) -> str:
    return section.model or MODEL_OF_CURVATURE[section.curvature]


def resolve_path(section: Section, base_dir=None, source: str = "recipe") -> Path:
    """The file ``section.path`` names, relative paths taken from ``base_dir`` (the recipe's folder).

    Raises
    ------
    RecipeError
        Naming ``source`` (the recipe file): no path, not an OBJ, PLY or OFF
        name, no such file, a folder, or not a regular file (a FIFO would
        block the read).
    """
    if not section.path:
        raise RecipeError(source, "surface.path", "is required for kind mesh (an OBJ, PLY or OFF file)")
    p = Path(section.path).expanduser()
    if not p.is_absolute() and base_dir is not None:
        p = Path(base_dir) / p
    if p.suffix.lower() not in SUFFIXES:
        raise RecipeError(source, "surface.path", f"{section.path!r}: expected an OBJ, PLY or OFF file (suffix {', '.join(SUFFIXES)})")
    if p.is_dir():
        raise RecipeError(source, "surface.path", f"{section.path!r}: is a folder, not a mesh file ({p})")
    if not p.exists():
        raise RecipeError(source, "surface.path", f"{section.path!r}: no such file ({p})")
    if not p.is_file():
        raise RecipeError(source, "surface.path", f"{section.path!r}: not a regular file ({p})")
    return p


def check_recipe(section: Section, base_dir, source: str) -> None:
    """The recipe-time check of the kind: the file must be there (its content is the surface stage's to judge)."""
    resolve_path(section, base_dir, source)


def file_digest(section: Section, base_dir=None) -> str:
    """sha256 of the mesh file: what a cache key must include besides the section."""
    return hashlib.sha256(resolve_path(section, base_dir).read_bytes()).hexdigest()


@dataclass
class _Input:
    path: Path
    z: np.ndarray  # (n,) complex, model coordinates
    faces: np.ndarray  # (m, 3) int64
    edge_lengths: dict | None  # sorted (i, j) -> length, lengths: file
    unused: int
    number: np.ndarray  # (n,) int64, each vertex's number in the file (from 1 in an OBJ, from 0 in a PLY or OFF)


def _load(section: Section, base_dir=None) -> _Input:
    path = resolve_path(section, base_dir)
    obj = path.suffix.lower() == ".obj"
    loaded = None
    if obj:  # its vertices as its v lines list them (fabkit.io.obj says why not trimesh)
        try:
            vertices, faces = read_obj(path)
        except (ObjError, OSError) as exc:
            raise StageFailed(f"{path.name}: cannot read the file as a mesh ({exc})", hint="surface.path") from None
    else:
        import trimesh

        try:
            loaded = trimesh.load(str(path), process=False, force="mesh")
        except Exception as exc:  # trimesh raises many types for malformed files
            raise StageFailed(f"{path.name}: cannot read the file as a mesh ({type(exc).__name__}: {exc})", hint="surface.path") from None
        faces = np.asarray(getattr(loaded, "faces", np.zeros((0, 3))), dtype=np.int64).reshape(-1, 3)
        vertices = np.asarray(getattr(loaded, "vertices", np.zeros((0, 3))), dtype=np.float64)
    if len(faces) == 0:
        raise fail(path, "the file holds no triangles")
    if faces.min() < 0 or faces.max() >= len(vertices):
        raise fail(path, f"a face refers to vertex {int(faces.max()) + obj}, but there are {len(vertices)} vertices")
    bad = ~np.isfinite(vertices).all(axis=1)
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        raise fail(path, f"{int(bad.sum())} vertices have NaN or infinite coordinates (first: vertex {i + obj}, {vertices[i].tolist()})")
    edge_lengths = None
    if section.lengths == "file":
        edge_lengths = _file_lengths(path, loaded, section.length_property)
    # drop vertices no face uses
    used = np.unique(faces)
    number = used + int(obj)
    unused = len(vertices) - len(used)
    if unused:
        remap = -np.ones(len(vertices), np.int64)
        remap[used] = np.arange(len(used))
        faces = remap[faces]
        vertices = vertices[used]
        if edge_lengths is not None:
            edge_lengths = {
                tuple(sorted((int(remap[a]), int(remap[b])))): v for (a, b), v in edge_lengths.items() if remap[a] >= 0 and remap[b] >= 0
            }
    z = vertices[:, 0] + 1j * vertices[:, 1]
    check_topology(path, faces, number)
    check_domain(path, z, model_of(section), number)
    return _Input(path, z, faces, edge_lengths, int(unused), number)


def _file_lengths(path: Path, loaded, prop: str) -> dict:
    raw = (getattr(loaded, "metadata", {}) or {}).get("_ply_raw")
    if path.suffix.lower() != ".ply" or not raw or "edge" not in raw:
        raise fail(path, "lengths: file needs a PLY file with an 'edge' element (vertex1, vertex2, length)")
    data = raw["edge"]["data"]
    missing = [k for k in ("vertex1", "vertex2", prop) if k not in data]
    if missing:
        raise fail(path, f"the PLY edge element lacks the properties {missing} (it has {sorted(data)})")
    a = np.asarray(data["vertex1"]).ravel().astype(np.int64)
    b = np.asarray(data["vertex2"]).ravel().astype(np.int64)
    ell = np.asarray(data[prop]).ravel().astype(np.float64)
    bad = ~np.isfinite(ell) | (ell <= 0)
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        raise fail(path, f"{int(bad.sum())} edge lengths are not positive finite numbers (first: edge {a[i]}-{b[i]}: {ell[i]})")
    out: dict[tuple[int, int], float] = {}
    for i, j, v in zip(a.tolist(), b.tolist(), ell.tolist()):
        key = (min(i, j), max(i, j))
        if key in out and out[key] != v:
            raise fail(path, f"edge {key[0]}-{key[1]} is listed twice with lengths {out[key]} and {v}")
        out[key] = v
    return out


def _to_ambient(model: str, z: np.ndarray) -> tuple[Space, np.ndarray]:
    from fabkit.hyperbolic import halfplane_to_poincare
    from fabkit.surfaces.tiling.space import Space

    K = _MODEL_CURVATURE[model]
    if model == "upper_half_plane":
        z = halfplane_to_poincare(z)
    return Space(K), Space(K).from_model(np.stack([z.real, z.imag], -1))


def _from_ambient(model: str, space, X: np.ndarray) -> np.ndarray:
    from fabkit.hyperbolic import poincare_to_halfplane

    uv = space.to_model(X)
    z = uv[:, 0] + 1j * uv[:, 1]
    return poincare_to_halfplane(z) if model == "upper_half_plane" else z


def _split(model: str, z: np.ndarray, faces: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Split every triangle in four at the geodesic midpoints of its sides."""
    from fabkit.surfaces._common import unique_edges

    edges, _, edge_of_he = unique_edges(faces)
    space, X = _to_ambient(model, z)
    a, b = X[edges[:, 0]], X[edges[:, 1]]
    if space.K == 0:
        mid = 0.5 * (a + b)
    else:
        s = a + b
        mid = s / np.sqrt(np.abs(space.dot(s, s)))[:, None]
    zm = _from_ambient(model, space, mid)
    n = len(z)
    m = (edge_of_he + n).reshape(-1, 3)  # midpoint of side k (vertex k -> k + 1)
    v0, v1, v2 = faces[:, 0], faces[:, 1], faces[:, 2]
    new = np.concatenate(
        [
            np.stack([v0, m[:, 0], m[:, 2]], -1),
            np.stack([v1, m[:, 1], m[:, 0]], -1),
            np.stack([v2, m[:, 2], m[:, 1]], -1),
            m,
        ]
    )
    return np.concatenate([z, zm]), new


def _levels(model: str, curvature: int, z: np.ndarray, faces: np.ndarray, edge_length: float | None) -> int:
    """Splits needed until no edge is longer than ``edge_length``, at least (the estimate's; generate verifies)."""
    if edge_length is None:
        return 0
    from fabkit.hyperbolic import distance
    from fabkit.surfaces._common import unique_edges

    edges, _, _ = unique_edges(faces)
    longest = float(distance(model, z[edges[:, 0]], z[edges[:, 1]], curvature).max())
    # each split halves the longest edge at most (a bit less in curvature -1)
    return max(0, int(np.ceil(np.log2(longest / edge_length))))


def exact_area(section: Section, base_dir=None) -> float:
    """Area of the file's mesh: its geodesic triangles in ``model`` (lengths: metric) or from the file's lengths."""
    inp = _load(section, base_dir)
    if section.lengths == "file":
        la, lb, lc = _face_sides(inp)
        return float(_area_from_sides(section.curvature, la, lb, lc).sum())
    from fabkit.hyperbolic import triangle_area

    f = inp.faces
    return float(triangle_area(model_of(section), inp.z[f[:, 0]], inp.z[f[:, 1]], inp.z[f[:, 2]], section.curvature).sum())


def estimate_faces(section: Section, base_dir=None) -> int:
    """Faces of the mesh to be made, before any split: the file's, times 4 per split level needed.

    At least the region's area over that of an equilateral triangle of side
    ``edge_length`` too, as no triangle with shorter sides is larger. 0 if
    the file cannot be read yet (the surface stage then says why).
    """
    try:
        inp = _load(section, base_dir)
    except StageFailed:
        return 0
    lv = _levels(model_of(section), section.curvature, inp.z, inp.faces, section.edge_length)
    count = len(inp.faces) * 4**lv
    if section.edge_length is not None and section.lengths == "metric":
        from fabkit.hyperbolic import equilateral_triangle_area

        tri = float(equilateral_triangle_area(section.edge_length, section.curvature))
        area = exact_area_of(model_of(section), int(section.curvature), inp.z, inp.faces)
        count = max(count, int(area / tri) if tri > 0 else count)
    return count


def _face_sides(inp: _Input) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Side lengths (opposite vertex 0, 1, 2) of every face from the file's edge lengths."""
    f = inp.faces
    out = []
    missing: list[tuple[int, int]] = []
    for i, j in ((1, 2), (2, 0), (0, 1)):
        a, b = np.minimum(f[:, i], f[:, j]), np.maximum(f[:, i], f[:, j])
        # called with lengths: file only, where _load read the file's edge lengths
        vals = np.array([inp.edge_lengths.get((int(x), int(y)), np.nan) for x, y in zip(a, b)])  # type: ignore[union-attr]
        missing.extend((int(x), int(y)) for x, y, v in zip(a, b, vals) if not np.isfinite(v))
        out.append(vals)
    if missing:
        missing = sorted(set(missing))
        raise fail(inp.path, f"{len(missing)} mesh edges have no length in the PLY edge element (first: edge {inp.number[missing[0][0]]}-{inp.number[missing[0][1]]})")
    return out[0], out[1], out[2]


def _area_from_sides(K: int, la, lb, lc) -> np.ndarray:
    from fabkit.surfaces.tiling.space import law_of_cosines_angle

    A = law_of_cosines_angle(K, la, lb, lc)
    B = law_of_cosines_angle(K, lb, lc, la)
    C = law_of_cosines_angle(K, lc, la, lb)
    if K == 0:
        return 0.5 * lb * lc * np.sin(A)
    return np.abs(np.pi - (A + B + C))


def _third_side(K: int, b, c, theta) -> np.ndarray:
    """Side opposite the angle ``theta`` between sides ``b`` and ``c``, without cancellation."""
    s2 = np.sin(theta / 2) ** 2
    if K < 0:
        return 2 * np.arcsinh(np.sqrt(np.sinh((b - c) / 2) ** 2 + np.sinh(b) * np.sinh(c) * s2))
    if K > 0:
        return 2 * np.arcsin(np.sqrt(np.clip(np.sin((b - c) / 2) ** 2 + np.sin(b) * np.sin(c) * s2, 0, 1)))
    return np.sqrt((b - c) ** 2 + 4 * b * c * s2)


def generate(section: Section, base_dir=None):
    """Load, check and (lengths: metric) refine the user's mesh.

    Parameters
    ----------
    section : Section
    base_dir : str or Path or None
        The recipe's folder; a relative ``path`` is read from it (from the
        working directory when None).

    Returns
    -------
    IntrinsicMesh
        ``model`` as the section says; ``info`` holds the common figures and
        ``source`` (the file name), ``source_sha256``, ``split_levels``,
        ``unused_vertices`` (dropped), ``lengths``.
    """
    from fabkit.surfaces._common import finish, require_triangle

    require_triangle(section, KIND)
    inp = _load(section, base_dir)
    model = model_of(section)
    K = int(section.curvature)
    z, faces = inp.z, inp.faces
    check_faces(inp.path, model, K, z, faces, inp.number)
    digest = hashlib.sha256(inp.path.read_bytes()).hexdigest()
    extra = {"kind": KIND, "source": inp.path.name, "source_sha256": digest, "unused_vertices": inp.unused, "lengths": section.lengths}
    if section.lengths == "file":
        return _with_file_lengths(section, inp, extra)
    area = exact_area_of(model, K, z, faces)
    levels = 0
    if section.edge_length is not None:
        from fabkit.hyperbolic import distance
        from fabkit.surfaces._common import unique_edges

        while True:
            e, _, _ = unique_edges(faces)
            longest = float(distance(model, z[e[:, 0]], z[e[:, 1]], K).max())
            if longest <= section.edge_length * (1 + 1e-9):
                break
            if levels == MAX_LEVELS:
                raise StageFailed(
                    f"{inp.path.name}: {MAX_LEVELS} splits of every triangle in four ({len(faces):,} faces) leave edges "
                    f"of {longest:.3g}, longer than edge_length {section.edge_length:g}",
                    hint="surface.edge_length (raise it)",
                )
            z, faces = _split(model, z, faces)
            levels += 1
    boundary = _boundary_length(model, K, inp.z, inp.faces)
    target = section.edge_length if section.edge_length is not None else _median_edge(model, K, z, faces)
    mesh = finish(z, faces, model=model, curvature=K, edge_length=target, area=area, boundary_length=boundary, extra_info={**extra, "split_levels": levels})
    check_oriented(inp.path, mesh.faces)
    return mesh


def exact_area_of(model: str, K: int, z: np.ndarray, faces: np.ndarray) -> float:
    from fabkit.hyperbolic import triangle_area

    return float(triangle_area(model, z[faces[:, 0]], z[faces[:, 1]], z[faces[:, 2]], K).sum())


def _median_edge(model: str, K: int, z: np.ndarray, faces: np.ndarray) -> float:
    from fabkit.hyperbolic import distance
    from fabkit.surfaces._common import unique_edges

    e, _, _ = unique_edges(faces)
    return float(np.median(distance(model, z[e[:, 0]], z[e[:, 1]], K)))


def _boundary_length(model: str, K: int, z: np.ndarray, faces: np.ndarray) -> float:
    from fabkit.hyperbolic import distance
    from fabkit.surfaces._common import unique_edges

    e, _, inv = unique_edges(faces)
    b = e[np.bincount(inv, minlength=len(e)) == 1]
    return float(distance(model, z[b[:, 0]], z[b[:, 1]], K).sum())


def _with_file_lengths(section: Section, inp: _Input, extra: dict):
    from fabkit.mesh import BEND, EDGE, IntrinsicMesh
    from fabkit.surfaces._common import unique_edges
    from fabkit.surfaces.tiling.space import law_of_cosines_angle

    K = int(section.curvature)
    model = model_of(section)
    z, faces = inp.z, inp.faces.copy()
    a, b, c = z[faces[:, 0]], z[faces[:, 1]], z[faces[:, 2]]
    flip = ((b - a) * np.conj(c - a)).imag > 0
    faces[flip] = faces[flip][:, [0, 2, 1]]
    check_oriented(inp.path, faces)
    inp = _Input(inp.path, z, faces, inp.edge_lengths, inp.unused, inp.number)
    la, lb, lc = _face_sides(inp)
    # the triangle inequality (and, on the unit sphere, perimeter below 2 pi)
    s = np.stack([la, lb, lc], -1)
    bad = (2 * s.max(axis=1) >= s.sum(axis=1)) | ((K > 0) & (s.sum(axis=1) >= 2 * np.pi))
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        raise fail(inp.path, f"{int(bad.sum())} faces have side lengths that make no triangle (first: the face on vertices {inp.number[faces[i]].tolist()}, sides {s[i].round(6).tolist()})")
    edges, _, edge_of_he = unique_edges(faces)
    counts = np.bincount(edge_of_he, minlength=len(edges))
    le = np.array([inp.edge_lengths[(int(i), int(j))] for i, j in edges])  # type: ignore[index]  # lengths: file
    # bending targets: the two triangles at each interior edge laid out side by side
    opposite = np.roll(faces, -2, axis=1).ravel()
    he = np.stack([faces, np.roll(faces, -1, axis=1)], -1).reshape(-1, 2)
    order = np.argsort(edge_of_he, kind="stable")
    starts = np.searchsorted(edge_of_he[order], np.flatnonzero(counts == 2))
    h1, h2 = order[starts], order[starts + 1]
    i, j = he[h1, 0], he[h1, 1]  # h2 runs j -> i
    k, l = opposite[h1], opposite[h2]

    def L(x, y):
        return np.array([inp.edge_lengths[(int(min(p, q)), int(max(p, q)))] for p, q in zip(x, y)])

    lij, lik, ljk, lil, ljl = L(i, j), L(i, k), L(j, k), L(i, l), L(j, l)
    ai = law_of_cosines_angle(K, ljk, lij, lik) + law_of_cosines_angle(K, ljl, lij, lil)
    aj = law_of_cosines_angle(K, lik, lij, ljk) + law_of_cosines_angle(K, lil, lij, ljl)
    bend_len = np.where(ai <= np.pi, _third_side(K, lik, lil, ai), _third_side(K, ljk, ljl, aj))
    bends = np.stack([k, l], -1)
    springs = np.concatenate([edges, bends])
    kinds = np.concatenate([np.full(len(edges), EDGE, np.int8), np.full(len(bends), BEND, np.int8)])
    rest = np.concatenate([le, bend_len])
    ang = np.degrees(np.stack([law_of_cosines_angle(K, la, lb, lc), law_of_cosines_angle(K, lb, lc, la), law_of_cosines_angle(K, lc, la, lb)], -1))
    area = float(_area_from_sides(K, la, lb, lc).sum())
    target = float(np.median(le))
    chi = len(z) - len(edges) + len(faces)
    info = {
        "area": area,
        "boundary_length": float(le[counts == 1].sum()),
        "mesh_area": area,
        "mesh_boundary_length": float(le[counts == 1].sum()),
        "euler_characteristic": int(chi),
        "edge_length": target,
        "edge_ratio_min": float(le.min() / target),
        "edge_ratio_max": float(le.max() / target),
        "min_angle_deg": float(ang.min()),
        "max_angle_deg": float(ang.max()),
        "n_vertices": int(len(z)),
        "n_faces": int(len(faces)),
        "n_edges": int(len(edges)),
        "n_boundary_edges": int((counts == 1).sum()),
        "split_levels": 0,
        **extra,
    }
    return IntrinsicMesh(
        uv=np.stack([z.real, z.imag], -1),
        faces=faces,
        springs=springs,
        rest=rest,
        spring_kind=kinds,
        model=model,
        curvature=float(K),
        info=info,
    )
