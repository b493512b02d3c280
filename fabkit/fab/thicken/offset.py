"""Thicken a surface in mm into one closed solid: offset sheets that stay valid where the surface is tight.

Method ("offset, split by curvature"). Every vertex p with unit normal n gets
a total wall T (the thickness, divided by the smallest cosine between n and
its faces' normals, so that the wall measured along each face's normal is at
least the thickness; the factor is capped at ``MITRE_CAP``) and a split
alpha in [0, 1]: the outer sheet is at p + alpha T n, the inner at
p - (1 - alpha) T n. The rim joins the two sheets along the surface's
boundary, flat or as a half-round.

Symmetric offsets (alpha = 1/2) are only valid where the surface's
curvature radius exceeds T/2 on both sides. Where an offset sheet folds over
(an offset triangle turns over against its face) or the shell
self-intersects (found by :func:`fabkit.meshops.intersect.intersecting_pairs`),
the wall is moved to the other side: alpha's upper bound shrinks at the
vertices of a bad outer face and its lower bound grows at those of a bad
inner face, and alpha is refitted as a smooth field within the bounds
(screened-Poisson smoothing over ``SMOOTH_WIDTH`` walls). Where alpha
changes, both sheets lean by the same angle beta and the wall between them
thins to T cos beta, so T is lengthened by 1 / cos beta there (at most
``TILT_CAP``). The wall thus stays as thick as asked. This always has a solution on a smooth surface of curvature -1/s^2
at scale s mm: the principal curvature radii satisfy r1 r2 = s^2, so
r1 + r2 >= 2 s, and the wall fits whenever 2 s > T. Crumpled places where
both sheets fold (or far parts of the surface closer than the wall) are
refused with a clear error rather than shipped.

Wall thickness is the surface's own; a round rim adds half a wall beyond
the boundary.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from fabkit.fab.thicken import geometry as geo

#: Largest factor by which a vertex's wall is lengthened for its faces' tilt.
MITRE_CAP = 2.0

#: An offset triangle whose signed area (seen along its face's normal) falls
#: below this fraction of the face's own counts as folded over.
FOLD_RATIO = 0.3

#: Factor applied to a folding sheet's share of the wall each round.
SHIFT = 0.7

#: The wall is lengthened where the sheets lean (see _tilt_factor), at most by this factor.
TILT_CAP = 1.5

#: Changes of the split spread over this many wall thicknesses.
SMOOTH_WIDTH = 2.0

#: Rounds without fewer bad faces before a vertex folding on both sides is given up.
STUCK_ROUNDS = 8

#: Segments of a round rim's half-circle.
RIM_SEGMENTS = 8


class ThickenError(ValueError):
    """The surface cannot be thickened as asked (both sides fold, or parts too close)."""


@dataclass
class Shell:
    """A closed solid made from a surface: vertices, faces and where each face came from."""

    vertices: np.ndarray  #: (k, 3) float64, mm
    faces: np.ndarray  #: (f, 3) int64, outward
    source_face: np.ndarray  #: (f,) int64: the surface face each face belongs to (rims: the boundary face)
    sheet: np.ndarray  #: (f,) int8: 0 outer sheet, 1 inner sheet, 2 rim
    info: dict = field(default_factory=dict)


def build_shell(
    V: np.ndarray,
    F: np.ndarray,
    vn: np.ndarray,
    h_out: np.ndarray,
    h_in: np.ndarray,
    boundary: np.ndarray,
    rim: str,
) -> Shell:
    """The closed shell of offset sheets p + h_out n, p - h_in n and the rim.

    Parameters
    ----------
    V : (n, 3) float64, mm
    F : (m, 3) int64
    vn : (n, 3) float64 unit vertex normals
    h_out, h_in : (n,) float64, mm
    boundary : (b, 3) int64 directed boundary edges (i, j, face), see :func:`geo.directed_boundary`
    rim : "round" or "flat"
    """
    n, m = len(V), len(F)
    top = V + h_out[:, None] * vn
    bot = V - h_in[:, None] * vn
    verts = [top, bot]
    faces = [F, F[:, ::-1] + n]
    src = [np.arange(m), np.arange(m)]
    sheet = [np.zeros(m, np.int8), np.ones(m, np.int8)]
    if len(boundary):
        i, j, f = boundary[:, 0], boundary[:, 1], boundary[:, 2]
        bv = np.unique(boundary[:, :2])
        # Rings of rim vertex ids, from the outer sheet (ring 0) to the inner (the last).
        if rim == "round":
            out_dir = geo.rim_directions(V, vn, boundary)
            centre = V[bv] + (0.5 * (h_out[bv] - h_in[bv]))[:, None] * vn[bv]
            radius = 0.5 * (h_out[bv] + h_in[bv])
            ids = [np.arange(n)]
            base = 2 * n
            for k in range(1, RIM_SEGMENTS):
                phi = np.pi * k / RIM_SEGMENTS
                pts = centre + radius[:, None] * (np.cos(phi) * vn[bv] + np.sin(phi) * out_dir[bv])
                lut = np.full(n, -1, np.int64)
                lut[bv] = base + np.arange(len(bv))
                base += len(bv)
                verts.append(pts)
                ids.append(lut)
            ids.append(np.arange(n) + n)
        else:
            ids = [np.arange(n), np.arange(n) + n]
        for r in range(len(ids) - 1):
            a, b = ids[r], ids[r + 1]
            ti, tj, bi, bj = a[i], a[j], b[i], b[j]
            faces.append(np.column_stack([tj, ti, bi]))
            faces.append(np.column_stack([tj, bi, bj]))
            src += [f, f]
            sheet += [np.full(len(f), 2, np.int8)] * 2
    return Shell(
        vertices=np.concatenate(verts),
        faces=np.concatenate(faces).astype(np.int64),
        source_face=np.concatenate(src).astype(np.int64),
        sheet=np.concatenate(sheet),
    )


def _folded(V: np.ndarray, F: np.ndarray, fn: np.ndarray, area: np.ndarray, P: np.ndarray, ratio: float | None = None) -> np.ndarray:
    """(m,) bool: offset triangles P[F] that turned over (or nearly: below ``ratio``, default FOLD_RATIO) against their face."""
    T = P[F]
    c = np.cross(T[:, 1] - T[:, 0], T[:, 2] - T[:, 0])
    signed = 0.5 * np.einsum("ij,ij->i", c, fn)
    return signed < (FOLD_RATIO if ratio is None else ratio) * area


def _tilt_factor(V, F, fn, area, h, n_vertices: int) -> np.ndarray:
    """(n,) float64 >= 1: how much to lengthen each vertex's wall for the sheets' tilt.

    Where the split changes along the surface, both sheets lean by the same
    angle beta against the surface (tan beta = |grad h|, h the outer
    offset), and the wall between them, measured square to them, is T cos beta.
    """
    T = V[F]
    g = np.zeros((len(F), 3))
    for k in range(3):
        e = T[:, (k + 2) % 3] - T[:, (k + 1) % 3]  # edge opposite corner k
        g += h[F[:, k]][:, None] * np.cross(fn, e)
    g /= (2.0 * area)[:, None]
    factor_f = np.sqrt(1.0 + np.einsum("ij,ij->i", g, g))
    out = np.ones(n_vertices)
    for k in range(3):
        np.maximum.at(out, F[:, k], factor_f)
    return out


class _Smoother:
    """Screened-Poisson smoothing on the mesh graph: solve (I + lam L) y = x, L the graph Laplacian.

    ``lam`` = (width / edge)^2 spreads a change over about ``width``.
    """

    def __init__(self, A, width_edges: float):
        from scipy.sparse import diags, identity
        from scipy.sparse.linalg import factorized

        deg = np.asarray(A.sum(axis=1)).ravel()
        L = diags(deg) - A
        self.solve = factorized((identity(A.shape[0]) + (width_edges**2) * L).tocsc())

    def __call__(self, x: np.ndarray) -> np.ndarray:
        return self.solve(np.ascontiguousarray(x, np.float64))


def _fit_within(smooth: _Smoother, lo: np.ndarray, hi: np.ndarray, rounds: int = 8) -> np.ndarray:
    """A smooth split, as near 1/2 as the bounds allow: smooth, then push the target where bounds are broken."""
    target = np.clip(0.5, lo, hi)
    alpha = smooth(target)
    for _ in range(rounds):
        over = np.maximum(alpha - hi, 0.0)
        under = np.maximum(lo - alpha, 0.0)
        if not over.any() and not under.any():
            break
        target = target - 2.0 * over + 2.0 * under
        alpha = smooth(target)
    return np.clip(alpha, lo, hi)


def thicken_offset(
    vertices_mm: np.ndarray,
    faces: np.ndarray,
    thickness_mm: float,
    *,
    rim: str = "round",
    max_rounds: int = 60,
    check_intersections: bool = True,
    progress=None,
) -> Shell:
    """Thicken a surface given in mm into a closed shell of wall ``thickness_mm``.

    Parameters
    ----------
    vertices_mm : (n, 3) float64, mm
    faces : (m, 3) int64, consistently oriented
    thickness_mm : float
    rim : "round" or "flat"
    max_rounds : int
        Rounds of moving the wall away from folds before giving up.
    check_intersections : bool
        Run the global self-intersection test on the shell (skip only in tests of the local steps).

    Returns
    -------
    Shell
        ``info`` has ``rounds``, ``moved_vertices`` (split away from 1/2), ``alpha_min``,
        ``alpha_max``, ``mitre_max`` and ``self_intersecting_pairs`` (0).

    Raises
    ------
    ThickenError
        Both sheets fold at the same place, or the shell still self-intersects.
    ValueError
        The surface is not consistently oriented.
    """
    from fabkit.meshops.intersect import intersecting_pairs

    V = np.asarray(vertices_mm, np.float64)
    F = np.asarray(faces, np.int64)
    used = np.unique(F)
    n = len(V)
    t = float(thickness_mm)
    boundary = geo.directed_boundary(F)
    fn, area = geo.face_normals(V, F)
    if np.any(area <= 0):
        raise ThickenError(f"{int(np.sum(area <= 0))} faces have zero area; the embedding is degenerate there")
    vn = geo.vertex_normals(V, F, fn)
    A = geo.vertex_neighbours(F, n)
    edge = float(np.median(np.linalg.norm(V[F[:, 0]] - V[F[:, 1]], axis=1)))
    cmin = geo.min_face_cosine(F, fn, vn, n)
    mitre = 1.0 / np.clip(cmin, 1.0 / MITRE_CAP, 1.0)
    total = t * mitre
    alpha = np.full(n, 0.5)
    lo, hi = np.zeros(n), np.ones(n)
    smoother = None
    rounds = 0
    stuck, best_bad = 0, np.inf
    accepted_folds = 0
    pairs = np.zeros((0, 2), np.int64)
    for rounds in range(1, max_rounds + 1):
        top = V + (alpha * total)[:, None] * vn
        bot = V - ((1 - alpha) * total)[:, None] * vn
        bad_top = _folded(V, F, fn, area, top)
        bad_bot = _folded(V, F, fn, area, bot)
        shell = None
        if not bad_top.any() and not bad_bot.any():
            if not check_intersections:
                break
            shell = build_shell(V, F, vn, alpha * total, (1 - alpha) * total, boundary, rim)
            pairs = intersecting_pairs(shell.vertices, shell.faces)
            if progress is not None:
                progress.update(f"thicken round {rounds}: {len(pairs)} crossing pairs")
            if len(pairs) == 0:
                break
            hit = np.unique(pairs.ravel())
            s = shell.sheet[hit]
            bad_top = np.zeros(len(F), bool)
            bad_bot = np.zeros(len(F), bool)
            bad_top[shell.source_face[hit[s == 0]]] = True
            bad_bot[shell.source_face[hit[s == 1]]] = True
            if not bad_top.any() and not bad_bot.any():
                raise ThickenError(
                    f"the rim crosses itself ({len(pairs)} face pairs): the boundary turns tighter than "
                    f"the wall of {t:.2f} mm"
                )
        vt = np.zeros(n, bool)
        vb = np.zeros(n, bool)
        vt[F[bad_top].ravel()] = True
        vb[F[bad_bot].ravel()] = True
        # A vertex of bad faces on both sides this round keeps its bounds: its
        # neighbours' moves may free it. Bounds only tighten, so the split
        # converges; smoothing moves within them.
        both = vt & vb
        hi = np.where(vt & ~both, np.minimum(hi, alpha * SHIFT), hi)
        lo = np.where(vb & ~both, np.maximum(lo, 1.0 - (1.0 - alpha) * SHIFT), lo)
        bad_now = int(bad_top.sum() + bad_bot.sum())
        stuck = stuck + 1 if bad_now >= best_bad else 0
        best_bad = min(best_bad, bad_now)
        clash = (lo > hi) | (both & (stuck >= STUCK_ROUNDS))
        if np.any(clash) and shell is None and check_intersections:
            # The nearly-folded faces may still be fine: accept the sheets if
            # no offset face is turned over and the shell does not cross itself.
            if not (_folded(V, F, fn, area, top, 0.0).any() or _folded(V, F, fn, area, bot, 0.0).any()):
                trial = build_shell(V, F, vn, alpha * total, (1 - alpha) * total, boundary, rim)
                trial_pairs = intersecting_pairs(trial.vertices, trial.faces)
                if len(trial_pairs) == 0:
                    pairs = trial_pairs
                    accepted_folds = int(bad_top.sum() + bad_bot.sum())
                    break
        if np.any(clash):
            where = V[np.flatnonzero(clash)[0]]
            raise ThickenError(
                f"both sides of the surface fold within the wall at {int(clash.sum())} vertices, e.g. at "
                f"({where[0]:.1f}, {where[1]:.1f}, {where[2]:.1f}) mm: the surface bends tighter than "
                f"the {t:.2f} mm wall allows on both sides there"
            )
        if smoother is None:
            smoother = _Smoother(A, SMOOTH_WIDTH * t / max(edge, 1e-12))
        alpha = _fit_within(smoother, lo, hi)
        tilt = _tilt_factor(V, F, fn, area, alpha * total, n)
        total = t * mitre * np.clip(smoother(tilt), 1.0, TILT_CAP)
    else:
        raise ThickenError(
            f"the offset sheets still fold or cross after {max_rounds} rounds "
            f"({len(pairs)} crossing pairs): the surface is too tight for a {t:.2f} mm wall"
        )
    shell = build_shell(V, F, vn, alpha * total, (1 - alpha) * total, boundary, rim)
    moved = np.abs(alpha[used] - 0.5) > 1e-3
    shell.info = {
        "rounds": int(rounds),
        "moved_vertices": int(moved.sum()),
        "alpha_min": float(alpha[used].min()),
        "alpha_max": float(alpha[used].max()),
        "mitre_max": float(mitre[used].max()),
        "mitre_capped_vertices": int(np.sum(cmin[used] < 1.0 / MITRE_CAP)),
        "self_intersecting_pairs": int(len(pairs)) if check_intersections else -1,
        "nearly_folded_faces": int(accepted_folds),
    }
    return shell
