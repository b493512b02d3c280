"""Meshing by rows: vertices on curves of constant distance, zipped into triangles.

Every generator here places vertices on a family of curves that foliate its
region (circles about a centre, hypercycles about a geodesic, horocycles),
spaced ``h = edge * sqrt(3) / 2`` apart in distance, each row holding
``round(row length / edge)`` vertices equally spaced in its own arclength.
Cells therefore have the same hyperbolic size everywhere; two consecutive rows
are then "zipped" into a band of triangles by merging their vertices in the
order of the row parameter. The first and last rows lie exactly on the
region's boundary curves.
"""

from __future__ import annotations

import numpy as np

SQRT3_2 = np.sqrt(3.0) / 2.0

#: Refuse (before allocating) meshes with more vertices than this.
MAX_VERTICES = 20_000_000


def check_size(n_vertices: float, edge: float) -> None:
    """Refuse, before allocating, a mesh of more than :data:`MAX_VERTICES` vertices."""
    if not n_vertices < MAX_VERTICES:
        from fabkit.errors import StageFailed

        raise StageFailed(
            f"the mesh would have about {n_vertices:.3g} vertices at edge length {edge:g}; the generators stop at {MAX_VERTICES:.0e}",
            hint="surface.edge_length (larger) or a smaller region",
        )


def row_positions(breaks, edge: float) -> np.ndarray:
    """Distances of the rows: each interval of ``breaks`` split into steps near ``edge * sqrt(3)/2``.

    Parameters
    ----------
    breaks : increasing sequence of float, hyperbolic units
        Distances that must be rows (boundaries, ring radii).
    edge : float
        Target edge length.

    Returns
    -------
    (k,) float64, increasing, containing every value of ``breaks``
    """
    breaks = np.asarray(breaks, dtype=np.float64)
    check_size((breaks[-1] - breaks[0]) / (edge * SQRT3_2), edge)
    out = [breaks[:1]]
    for r0, r1 in zip(breaks[:-1], breaks[1:]):
        m = max(1, int(round((r1 - r0) / (edge * SQRT3_2))))
        out.append(r0 + (r1 - r0) * np.arange(1, m + 1) / m)
    return np.concatenate(out)


def zip_open(a: np.ndarray, ta: np.ndarray, b: np.ndarray, tb: np.ndarray) -> np.ndarray:
    """Triangulate the band between two open rows.

    Parameters
    ----------
    a, b : (na,), (nb,) int64
        Vertex indices of the rows, in order; both start and end on the same
        transversal curves.
    ta, tb : (na,), (nb,) float64
        Row parameters (increasing, same range), which decide the merge order.

    Returns
    -------
    (na + nb - 2, 3) int64 faces (orientation not yet fixed)
    """
    mid_a = 0.5 * (ta[:-1] + ta[1:])
    mid_b = 0.5 * (tb[:-1] + tb[1:])
    mids = np.concatenate([mid_a, mid_b])
    is_a = np.concatenate([np.ones(len(mid_a), bool), np.zeros(len(mid_b), bool)])
    order = np.argsort(mids, kind="stable")
    is_a = is_a[order]
    i = np.concatenate([[0], np.cumsum(is_a)[:-1]])  # a-steps before each step
    j = np.concatenate([[0], np.cumsum(~is_a)[:-1]])  # b-steps before each step
    faces = np.empty((len(order), 3), np.int64)
    fa = is_a
    faces[fa] = np.stack([a[i[fa]], a[i[fa] + 1], b[j[fa]]], -1)
    fb = ~is_a
    faces[fb] = np.stack([b[j[fb]], b[j[fb] + 1], a[i[fb]]], -1)
    return faces


def zip_closed(a: np.ndarray, ta: np.ndarray, b: np.ndarray, tb: np.ndarray) -> np.ndarray:
    """Triangulate the band between two closed rows (parameters in [0, 1), cyclic).

    A row of one vertex (a disk's centre) gives a fan.

    Returns
    -------
    (na + nb, 3) int64 faces (orientation not yet fixed); ``nb`` faces for a fan
    """
    if len(a) == 1 or len(b) == 1:
        c, ring = (a[0], b) if len(a) == 1 else (b[0], a)
        return np.stack([np.full(len(ring), c), ring, np.roll(ring, -1)], -1)
    # Start b at the vertex nearest (cyclically) to a[0], then close both rows.
    t0 = ta[0]
    k = int(np.argmin(np.abs(((tb - t0 + 0.5) % 1.0) - 0.5)))
    b = np.roll(b, -k)
    tb = np.roll(tb, -k)
    tb = t0 + ((tb - t0 + 0.5) % 1.0) - 0.5
    tb = np.concatenate([tb[:1], tb[0] + ((tb[1:] - tb[0]) % 1.0)])
    ta = t0 + ((ta - t0) % 1.0)
    a2 = np.concatenate([a, a[:1]])
    b2 = np.concatenate([b, b[:1]])
    ta2 = np.concatenate([ta, [ta[0] + 1.0]])
    tb2 = np.concatenate([tb, [tb[0] + 1.0]])
    return zip_open(a2, ta2, b2, tb2)


def row_counts(lengths: np.ndarray, edge: float, minimum: int, stagger: bool) -> np.ndarray:
    """Number of edges of each row: ``round(length / edge)``, at least ``minimum``.

    With ``stagger`` a row whose count equals its predecessor's gets one more
    edge, so that consecutive rows of an open strip are offset by about half an
    edge in the middle (near-equilateral triangles rather than right ones).
    """
    lengths = np.asarray(lengths, np.float64)
    check_size(float(np.sum(lengths) / edge), edge)
    n = np.maximum(minimum, np.round(lengths / edge).astype(np.int64))
    if stagger:
        for k in range(1, len(n)):
            if n[k] == n[k - 1]:
                n[k] += 1
    return n


def mesh_closed_rows(params: list[np.ndarray]) -> tuple[np.ndarray, np.ndarray, list[np.ndarray]]:
    """Zip consecutive closed rows given by their parameters in [0, 1).

    Returns
    -------
    row_of_vertex : (n,) int64
    faces : (m, 3) int64
    rows : list of (n_k,) int64 vertex indices
    """
    rows, start = [], 0
    for p in params:
        rows.append(np.arange(start, start + len(p)))
        start += len(p)
    faces = [zip_closed(rows[k], params[k], rows[k + 1], params[k + 1]) for k in range(len(rows) - 1)]
    row_of_vertex = np.concatenate([np.full(len(p), k) for k, p in enumerate(params)])
    return row_of_vertex, np.concatenate(faces), rows


def mesh_open_rows(params: list[np.ndarray]) -> tuple[np.ndarray, np.ndarray, list[np.ndarray]]:
    """Zip consecutive open rows given by their parameters in [0, 1] (ends included)."""
    rows, start = [], 0
    for p in params:
        rows.append(np.arange(start, start + len(p)))
        start += len(p)
    faces = [zip_open(rows[k], params[k], rows[k + 1], params[k + 1]) for k in range(len(rows) - 1)]
    row_of_vertex = np.concatenate([np.full(len(p), k) for k, p in enumerate(params)])
    return row_of_vertex, np.concatenate(faces), rows


def closed_row_params(counts: np.ndarray) -> list[np.ndarray]:
    """Equally spaced parameters in [0, 1) for each closed row, each row turned by half
    a step of the previous one (so consecutive rows interleave)."""
    out, phase = [], 0.0
    for k, n in enumerate(counts):
        if k > 0:
            phase = (phase + 0.5 / max(int(counts[k - 1]), 1)) % 1.0
        out.append((phase + np.arange(n) / n) % 1.0 if n > 1 else np.zeros(1))
    return out


def grid_quads(n_rows: int, n_cols: int, closed: bool) -> np.ndarray:
    """Quads of a grid of ``n_rows`` rows of ``n_cols`` vertices (vertex ``i * n_cols + j``).

    Parameters
    ----------
    closed : bool
        Rows are closed (column ``n_cols - 1`` joins column 0).

    Returns
    -------
    (q, 4) int64, corners in cyclic order (orientation not yet fixed)
    """
    idx = np.arange(n_rows * n_cols).reshape(n_rows, n_cols)
    right = np.roll(idx, -1, axis=1) if closed else idx[:, 1:]
    left = idx if closed else idx[:, :-1]
    q = np.stack([left[:-1], right[:-1], right[1:], left[1:]], -1)
    return q.reshape(-1, 4)


def grid_bends(n_rows: int, n_cols: int, closed: bool) -> np.ndarray:
    """Bending springs of a grid: vertex pairs two steps apart along rows and along columns.

    Returns
    -------
    (b, 2) int64
    """
    idx = np.arange(n_rows * n_cols).reshape(n_rows, n_cols)
    along = np.stack([idx, np.roll(idx, -2, axis=1)], -1) if closed and n_cols > 4 else np.stack([idx[:, :-2], idx[:, 2:]], -1)
    across = np.stack([idx[:-2], idx[2:]], -1)
    return np.concatenate([along.reshape(-1, 2), across.reshape(-1, 2)])
