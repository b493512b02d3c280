"""Cut an intrinsic mesh into pieces: bands of rows split into segments, or the tiles of a tiling.

A piece is a set of faces of the mesh that is a topological disk (one
boundary loop, Euler characteristic 1), so that it can be laid flat. Bands
are cut along rows, so their long edges are whole rows of mesh edges (the
circles, equidistant curves or horocycles the surface was meshed on); the
segments of a band are cut across at equal steps of ``along`` (faces by
their centroid), the steps of neighbouring bands offset by half a segment,
like courses of bricks.
"""

from __future__ import annotations

import numpy as np

from fabkit.paper.coords import Bands, face_along, rows


def band_cuts(across: np.ndarray, strip_width: float) -> np.ndarray:
    """The rows the bands are cut along: first and last row, and between them the rows nearest to equal steps
    of at most ``strip_width``.

    Returns
    -------
    (b + 1,) float64, strictly increasing ``across`` values of rows
    """
    values = rows(across)
    lo, hi = float(values[0]), float(values[-1])
    n = max(1, int(np.ceil((hi - lo) / strip_width - 1e-9)))
    ideal = lo + (hi - lo) * np.arange(n + 1) / n
    idx = np.unique(np.abs(values[None, :] - ideal[:, None]).argmin(axis=1))
    return values[idx]


def face_bands(bands: Bands, faces: np.ndarray, cuts: np.ndarray) -> np.ndarray:
    """Band index of each face: between which cut rows its corners lie (a face spans two consecutive rows).

    Returns
    -------
    (m,) int64 in ``[0, len(cuts) - 2]``
    """
    mean = bands.across[faces].mean(axis=1)
    return np.clip(np.searchsorted(cuts, mean, side="right") - 1, 0, len(cuts) - 2)


def row_length(mesh, bands: Bands, value: float) -> float:
    """Length of the row at ``across == value``: the sum of its edges' target lengths (hyperbolic units)."""
    edges = mesh.edges
    rest = mesh.rest[mesh.spring_kind == 0]
    tol = 1e-9 * max(1.0, abs(value))
    on = np.abs(bands.across - value) <= tol
    return float(rest[on[edges[:, 0]] & on[edges[:, 1]]].sum())


def segment_labels(bands: Bands, faces: np.ndarray, band_of_face: np.ndarray, segments: dict[int, int],
                   lengths: dict[int, float] | None = None) -> np.ndarray:
    """Segment index of each face within its band.

    Parameters
    ----------
    segments : band -> number of segments
    lengths : band -> extent of ``along`` covered by the band (open rows); None: from the faces

    Returns
    -------
    (m,) int64
    """
    along = face_along(bands, faces)
    out = np.zeros(len(faces), dtype=np.int64)
    for b, n in segments.items():
        sel = band_of_face == b
        if n <= 1 or not sel.any():
            continue
        a = along[sel]
        if bands.period is not None:
            step = bands.period / n
            phase = 0.5 * step * (b % 2)
            out[sel] = np.floor(np.mod(a - phase, bands.period) / step).astype(np.int64) % n
        else:
            lo, hi = float(a.min()), float(a.max())
            out[sel] = np.clip(np.floor((a - lo) / max(hi - lo, 1e-300) * n), 0, n - 1).astype(np.int64)
    return out


def face_adjacency(faces: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Pairs of faces sharing an edge.

    Returns
    -------
    pairs : (k, 2) int64, face indices
    edge_vertices : (k, 2) int64, the shared edge (sorted)
    boundary : (e, 2) int64, edges of one face only (sorted)
    """
    m = len(faces)
    he = np.stack([faces, np.roll(faces, -1, axis=1)], -1).reshape(-1, 2)
    key = np.sort(he, axis=1)
    face = np.repeat(np.arange(m), 3)
    order = np.lexsort((key[:, 1], key[:, 0]))
    key, face = key[order], face[order]
    same = np.all(key[1:] == key[:-1], axis=1)
    first = np.flatnonzero(same)
    pairs = np.stack([face[first], face[first + 1]], -1)
    single = np.ones(len(key), dtype=bool)
    single[first] = False
    single[first + 1] = False
    return pairs, key[first], key[single]


def split_components(faces: np.ndarray, labels: np.ndarray) -> np.ndarray:
    """Relabel so that each label is one edge-connected set of faces (pieces in label order, then by first face).

    Returns
    -------
    (m,) int64, 0 .. pieces - 1
    """
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    pairs, _, _ = face_adjacency(faces)
    keep = labels[pairs[:, 0]] == labels[pairs[:, 1]]
    p = pairs[keep]
    m = len(faces)
    graph = coo_matrix((np.ones(len(p)), (p[:, 0], p[:, 1])), shape=(m, m))
    _, comp = connected_components(graph, directed=False)
    # number the components by (label, first face)
    first = np.full(comp.max() + 1, m, dtype=np.int64)
    np.minimum.at(first, comp, np.arange(m))
    order = np.lexsort((first, labels[first]))
    rank = np.empty_like(order)
    rank[order] = np.arange(len(order))
    return rank[comp]


def disk_like(faces: np.ndarray) -> bool:
    """Whether the faces form a topological disk: Euler characteristic 1 and one boundary loop."""
    from fabkit.paper.seams import boundary_loops

    verts = np.unique(faces)
    _, shared, boundary = face_adjacency(faces)
    chi = len(verts) - (len(shared) + len(boundary)) + len(faces)
    return chi == 1 and len(boundary_loops(faces)) == 1
