"""Between numpy meshes and manifold3d for the support stage, and the cleaning an STL needs.

An STL stores float32 coordinates and readers weld equal ones; a mesh whose
distinct vertices coincide in float32 turns non-manifold there. The union of
model, base and struts can leave such pairs, joined by edges of nanometres:
:func:`float32_collisions` finds them and :func:`collapse_tiny_edges` merges
them.
"""

from __future__ import annotations

import numpy as np

from fabkit.errors import StageFailed

#: Edges shorter than this (mm) are collapsed by :func:`collapse_tiny_edges`.
TINY_EDGE_MM = 1e-6


def to_manifold(vertices: np.ndarray, faces: np.ndarray, original_id: int | None = None):
    """A ``manifold3d.Manifold`` of a closed mesh, each triangle's face id its index.

    Raises
    ------
    StageFailed
        When manifold3d refuses the mesh (open, non-manifold, unwelded).
    """
    from fabkit.meshops import manifold as m3

    man, status = m3.try_from_arrays(vertices, faces, face_ids=True, original_id=original_id)
    if status != m3.OK or man.is_empty():
        raise StageFailed(
            f"support: the input solid ({len(vertices)} vertices, {len(faces)} faces) is not a closed "
            f"manifold mesh (manifold3d status {status if status != m3.OK else 'empty'})",
            hint="simplify.max_faces (a milder reduction keeps the solid manifold)",
        )
    return man


def is_manifold(vertices: np.ndarray, faces: np.ndarray) -> bool:
    """Whether manifold3d accepts the mesh as a closed manifold (status NoError, not empty)."""
    from fabkit.meshops import manifold as m3

    return m3.is_solid(vertices, faces)


def float32_collisions(vertices: np.ndarray) -> np.ndarray:
    """Indices of vertices that share their float32 coordinates with another one.

    An STL stores float32 and readers weld equal coordinates, so such
    vertices would join and make edges non-manifold.
    """
    _, inv, cnt = np.unique(vertices.astype(np.float32), axis=0, return_inverse=True, return_counts=True)
    return np.flatnonzero(cnt[inv.reshape(-1)] > 1)


def collapse_tiny_edges(
    vertices: np.ndarray, faces: np.ndarray, tol_mm: float = TINY_EDGE_MM, frozen: np.ndarray | None = None
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Merge the ends of edges shorter than ``tol_mm`` and drop the faces that collapse.

    manifold3d's own ``simplify`` leaves some edges of a few nanometres where
    coplanar faces of the union meet (a strut's foot beside a pedestal's foot,
    both on z = 0); their ends coincide in float32. The caller checks that
    the result is still a valid manifold.

    Parameters
    ----------
    vertices : (n, 3) float64, mm
    faces : (m, 3) int64
    frozen : (n,) bool, optional
        Vertices to leave where they are: edges ending at one are kept.

    Returns
    -------
    vertices : (n', 3) float64, mm
    faces : (m', 3) int64
    kept : (m',) int64
        Index in ``faces`` of each face kept (to carry labels).
    """
    e = np.concatenate([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]]])
    short = e[np.linalg.norm(vertices[e[:, 0]] - vertices[e[:, 1]], axis=1) < tol_mm]
    return merge_edges(vertices, faces, short, frozen)


def merge_edges(
    vertices: np.ndarray, faces: np.ndarray, edges: np.ndarray, frozen: np.ndarray | None = None
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Merge the two ends of each of ``edges`` ((k, 2) vertex indices) and drop the faces that collapse.

    Each group of merged vertices keeps its lowest-index vertex, where it is.
    Returns vertices, faces and ``kept`` as :func:`collapse_tiny_edges`.
    """
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    short = np.asarray(edges, np.int64).reshape(-1, 2)
    if frozen is not None:
        short = short[~(frozen[short[:, 0]] | frozen[short[:, 1]])]
    if not len(short):
        return vertices, faces, np.arange(len(faces))
    n = len(vertices)
    graph = coo_matrix((np.ones(len(short)), (short[:, 0], short[:, 1])), shape=(n, n))
    _, comp = connected_components(graph, directed=False)
    # each group keeps its lowest-index vertex, in the original order
    rep = np.full(comp.max() + 1, n)
    np.minimum.at(rep, comp, np.arange(n))
    keep_v = np.zeros(n, bool)
    keep_v[rep] = True
    new_index = np.cumsum(keep_v) - 1
    remap = new_index[rep[comp]]
    F = remap[faces]
    ok = (F[:, 0] != F[:, 1]) & (F[:, 1] != F[:, 2]) & (F[:, 2] != F[:, 0])
    return vertices[keep_v], F[ok], np.flatnonzero(ok)


def needle_short_edges(vertices: np.ndarray, faces: np.ndarray, needles: np.ndarray, max_mm: float) -> np.ndarray:
    """(k, 2): the shortest edge of each needle face, where it is shorter than ``max_mm``."""
    tri = faces[needles]
    t = vertices[tri]
    lengths = np.linalg.norm(t - np.roll(t, -1, axis=1), axis=2)  # edge k runs from corner k to k + 1
    k = np.argmin(lengths, axis=1)
    short = lengths[np.arange(len(tri)), k] < max_mm
    rows = np.flatnonzero(short)
    return np.stack([tri[rows, k[rows]], tri[rows, (k[rows] + 1) % 3]], axis=1)


def needle_faces(vertices: np.ndarray, faces: np.ndarray, tol_mm: float) -> np.ndarray:
    """Faces whose height over their longest edge is at most ``tol_mm`` (slivers): indices."""
    t = vertices[faces]
    longest = np.linalg.norm(t - np.roll(t, -1, axis=1), axis=2).max(axis=1)
    double_area = np.linalg.norm(np.cross(t[:, 1] - t[:, 0], t[:, 2] - t[:, 0]), axis=1)
    return np.flatnonzero(double_area <= tol_mm * longest)


def _flip_needles(
    faces: np.ndarray, vertices: np.ndarray, needles: np.ndarray, tol_mm: float = 0.0, frozen: np.ndarray | None = None
) -> int:
    """Flip each needle's longest edge, in place (faces and vertices); returns the number of flips.

    A needle ``(a, b, c)`` with ``c`` within a hair of its longest edge
    ``a -> b`` and the face ``(b, a, d)`` beyond it become ``(c, a, d)`` and
    ``(d, b, c)``: the neighbour split at ``c``, the surface moved by at most
    the needle's height. ``c`` is first moved onto the edge, so that the two
    new faces tile the old neighbour exactly: left a hair off it, the faces
    round ``c`` can fold through each other by that hair.
    """
    n = len(vertices)
    e = np.concatenate([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]]])
    key = e[:, 0] * n + e[:, 1]
    order = np.argsort(key)
    keys, owner = key[order], np.tile(np.arange(len(faces)), 3)[order]
    undirected = set((np.minimum(e[:, 0], e[:, 1]) * n + np.maximum(e[:, 0], e[:, 1])).tolist())
    flat = faces.ravel()
    incident = np.argsort(flat, kind="stable") // 3  # faces round each vertex, grouped by vertex
    start = np.searchsorted(flat[np.argsort(flat, kind="stable")], np.arange(n + 1))
    touched: set[int] = set()
    flips = 0
    for f in needles.tolist():
        if f in touched:
            continue
        tri = faces[f]
        lengths = [np.linalg.norm(vertices[tri[(k + 1) % 3]] - vertices[tri[k]]) for k in range(3)]
        k = int(np.argmax(lengths))
        a, b, c = int(tri[k]), int(tri[(k + 1) % 3]), int(tri[(k + 2) % 3])
        i = int(np.searchsorted(keys, b * n + a))
        if i >= len(keys) or keys[i] != b * n + a:
            continue
        g = int(owner[i])
        if g in touched:
            continue
        d = [int(v) for v in faces[g] if v != a and v != b]
        if len(d) != 1 or min(c, d[0]) * n + max(c, d[0]) in undirected:
            continue
        d = d[0]
        if frozen is not None and frozen[[a, b, c, d]].any():
            continue
        faces[f] = (c, a, d)
        faces[g] = (d, b, c)
        ab = vertices[b] - vertices[a]
        before = vertices[c].copy()
        vertices[c] = vertices[a] + np.clip((vertices[c] - vertices[a]) @ ab / (ab @ ab), 0.0, 1.0) * ab
        around = np.concatenate([incident[start[c] : start[c + 1]], [f, g]])
        if len(needle_faces(vertices, faces[around], tol_mm)):
            vertices[c] = before  # the move would thin another face round c: flip only
        undirected.add(min(c, d) * n + max(c, d))
        touched.update((f, g))
        flips += 1
    return flips


def repair_slivers(
    vertices: np.ndarray, faces: np.ndarray, tol_mm: float, rounds: int = 64
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Remove edges shorter than ``tol_mm`` and faces thinner than ``tol_mm``, keeping the mesh manifold.

    Short edges are collapsed (:func:`collapse_tiny_edges`), needles have
    their longest edge flipped; up to ``rounds`` rounds, as one fix can expose
    another (a row of nearly collinear vertices, as a union leaves where a
    face tilted a few degrees crosses a flat one, takes a round per vertex or
    so; the rounds stop as soon as no needle is left);
    then the fins the collapses leave (:func:`back_to_back`) are dropped.
    Where a face the repair changed crosses another (a flip among nearly
    collinear vertices can fold a face through its neighbours), the repair
    is done again leaving the vertices round that place alone, up to
    :data:`ROLLBACKS` times. When the result is not a valid manifold, not
    free of float32 coincidences, or still crosses itself where it changed,
    the input is returned unchanged.

    Parameters
    ----------
    vertices : (n, 3) float64, mm
    faces : (m, 3) int64
    tol_mm : float, mm

    Returns
    -------
    vertices, faces, kept
        ``kept[i]`` is the input face the output face ``i`` came from
        (a flipped pair keeps its two faces' indices).
    """
    from scipy.spatial import cKDTree

    unchanged = vertices, faces, np.arange(len(faces))
    keep_out = np.zeros((0, 3))
    reach = 0.0
    for _ in range(ROLLBACKS + 1):
        frozen = None
        if len(keep_out):
            near, _ = cKDTree(keep_out).query(vertices, distance_upper_bound=reach)
            frozen = np.isfinite(near)
        V, F, kept = _repair_rounds(vertices, faces, tol_mm, rounds, frozen)
        if len(F) == len(faces) and np.array_equal(F, faces) and np.array_equal(V, vertices):
            return unchanged
        if not is_manifold(V, F) or len(float32_collisions(V)):
            return unchanged
        bad = np.unique(crossings_made(vertices, faces, V, F, kept).ravel())
        if not len(bad):
            return V, F, kept
        # undo the repair round the faces it folded through others, and try again
        T = V[F[bad]]
        keep_out = np.concatenate([keep_out, T.reshape(-1, 3)])
        reach = max(reach, float(np.linalg.norm(T - np.roll(T, -1, axis=1), axis=2).max()))
    return unchanged


#: How many times :func:`repair_slivers` leaves out the places where its
#: repair folded a face through another before it gives up.
ROLLBACKS = 3


#: A needle that flipping cannot remove (two needles that flip into each other, over a
#: quad of nearly collinear corners) has its shortest edge merged instead, when that edge
#: is shorter than this many times the repair's tolerance: a vertex moves by far less
#: than a print shows (0.01 mm at the support stage's tolerance).
NEEDLE_MERGE_FACTOR = 100.0


def _repair_rounds(vertices, faces, tol_mm: float, rounds: int, frozen: np.ndarray | None):
    V, F, kept = np.array(vertices, dtype=np.float64), faces.copy(), np.arange(len(faces))
    last = None
    for _ in range(rounds):
        before = F
        V, F, k = collapse_tiny_edges(V, F, tol_mm, frozen)
        if frozen is not None:
            frozen = _carry(frozen, before[k], F, len(V))
        kept = kept[k]
        needles = needle_faces(V, F, tol_mm)
        if not len(needles):
            break
        if last is not None and len(needles) >= last:  # flips go round in circles: merge instead
            before = F
            V, F, k = merge_edges(V, F, needle_short_edges(V, F, needles, NEEDLE_MERGE_FACTOR * tol_mm), frozen)
            if frozen is not None:
                frozen = _carry(frozen, before[k], F, len(V))
            kept = kept[k]
            needles = needle_faces(V, F, tol_mm)
            if not len(needles):
                break
        last = len(needles)
        if not _flip_needles(F, V, needles, tol_mm, frozen):
            break
    fin = back_to_back(F)
    if fin.any():
        V, F = compact(V, F[~fin])
        kept = kept[~fin]
    return V, F, kept


def compact(vertices: np.ndarray, faces: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The mesh without the vertices no face uses, faces renumbered in the same order."""
    used = np.unique(faces)
    lut = np.full(len(vertices), -1, np.int64)
    lut[used] = np.arange(len(used))
    return vertices[used], lut[faces]


def back_to_back(faces: np.ndarray) -> np.ndarray:
    """(m,) bool: faces that another face repeats with the other winding (a fin of no volume).

    Collapsing the short edges of a pocket of nanometres can leave one; its
    two faces share all their edges with each other only, so dropping both
    leaves the rest closed.
    """
    key = np.sort(faces, axis=1)
    _, inverse, count = np.unique(key, axis=0, return_inverse=True, return_counts=True)
    return count[inverse.reshape(-1)] == 2


def _carry(frozen: np.ndarray, old_faces: np.ndarray, new_faces: np.ndarray, n_new: int) -> np.ndarray:
    """The frozen mask after a collapse: a new vertex is frozen when a frozen old vertex maps to it.

    Frozen vertices are never merged, so each corner of a kept face maps one to one.
    """
    out = np.zeros(n_new, dtype=bool)
    out[new_faces.ravel()] = frozen[old_faces.ravel()]
    return out


def crossings_made(
    vertices: np.ndarray, faces: np.ndarray, new_vertices: np.ndarray, new_faces: np.ndarray, kept: np.ndarray
) -> np.ndarray:
    """Crossing face pairs of the repaired mesh that the repair made.

    A face is unchanged when its corners are where the corners of the input
    face it came from (``kept``) were. Pairs with a changed face are tested;
    those lying where the input's changed faces already crossed (within the
    size of the faces involved) were there before and are not counted.

    Returns
    -------
    (p, 2) int64
        Face indices in ``new_faces``.
    """
    from scipy.spatial import cKDTree

    from fabkit.meshops.intersect import intersecting_pairs

    none = np.zeros((0, 2), dtype=np.int64)
    changed = ~(new_vertices[new_faces] == vertices[faces[kept]]).all(axis=(1, 2))
    if not changed.any():
        return none
    pairs, points = intersecting_pairs(new_vertices, new_faces, involving=changed, return_points=True)
    if not len(pairs):
        return none
    touched = np.ones(len(faces), dtype=bool)
    touched[kept[~changed]] = False  # input faces removed or changed by the repair
    old, old_points = intersecting_pairs(vertices, faces, involving=touched, return_points=True)
    if not len(old):
        return pairs
    T = new_vertices[new_faces[pairs]]  # (p, 2, 3, 3)
    size = np.linalg.norm(T - np.roll(T, -1, axis=2), axis=3).max(axis=(1, 2))
    near, _ = cKDTree(old_points).query(points)
    return pairs[near > size]
