"""Repulsion between parts of the surface that are far apart on the surface.

Two vertices whose intrinsic distance is at least ``exclusion`` are "far
apart"; the repulsion pushes such pairs to at least ``cutoff`` apart in R^3.

* :class:`CutoffRepulsion` (default): ``1/2 w sum ((d0 - r) / d0)^2`` over far
  pairs closer than ``d0``; zero and with zero slope at ``r = d0``. The pairs
  come from a :class:`scipy.spatial.cKDTree` neighbour list built with a skin
  and rebuilt once any vertex has moved more than half the skin, so each
  evaluation costs O(n log n) at most and the energy is exact.
* :class:`CoulombRepulsion`: the paper's all-pairs ``w sum d0 / r`` over far
  pairs, O(n^2): kept for small meshes and comparison.
"""

from __future__ import annotations

from typing import Callable

import numpy as np

from fabkit.embedding.energy import Blocks, _scatter, dot, pair_blocks, radial_blocks

#: (a, b) -> intrinsic distance of vertex pairs, (k,) int64 each -> (k,) float64
PairDistance = Callable[[np.ndarray, np.ndarray], np.ndarray]


def far_pairs_within(x: np.ndarray, active: np.ndarray | None, radius: float, exclusion: float, pair_distance: PairDistance) -> np.ndarray:
    """(p, 2) int64, i < j, sorted: the ``active`` vertex pairs (None: all) closer than ``radius``
    in space and at least ``exclusion`` apart on the surface (a neighbour list's pairs)."""
    return pairs_within(x, active, radius, exclusion, pair_distance)[0]


def pairs_within(
    x: np.ndarray, active: np.ndarray | None, radius: float, exclusion: float, pair_distance: PairDistance
) -> tuple[np.ndarray, np.ndarray]:
    """:func:`far_pairs_within`'s pairs and their distances on the surface, (p,) float64."""
    from scipy.spatial import cKDTree

    idx = np.arange(len(x)) if active is None else active
    pairs = cKDTree(x[idx]).query_pairs(radius, output_type="ndarray")
    if not len(pairs):
        return np.zeros((0, 2), dtype=np.int64), np.zeros(0)
    pairs = idx[pairs]
    apart = pair_distance(pairs[:, 0], pairs[:, 1])
    keep = apart >= exclusion
    pairs, apart = pairs[keep], apart[keep]
    # query_pairs' order depends on the tree only; sort for a fixed summation order.
    order = np.lexsort((pairs[:, 1], pairs[:, 0]))
    return pairs[order], apart[order]


def largest_move(x: np.ndarray, anchor: np.ndarray, active: np.ndarray | None) -> float:
    """Largest distance an ``active`` vertex (None: all) has moved from ``anchor`` (their positions then)."""
    idx = slice(None) if active is None else active
    moved = x[idx] - anchor
    return float(np.sqrt(np.max(np.einsum("ij,ij->i", moved, moved), initial=0.0)))


class CutoffRepulsion:
    """Short-range repulsion with a KD-tree neighbour list.

    Parameters
    ----------
    cutoff : float, hyperbolic units
        ``d0``: far pairs closer than this repel.
    exclusion : float, hyperbolic units
        Pairs closer than this on the surface never repel.
    weight : float
        ``w``, in the units of the relative spring energy.
    pair_distance : PairDistance
        Intrinsic distance of vertex pairs.
    active : (a,) int64 or None
        Vertices taking part (None: all).
    skin : float, hyperbolic units, optional
        Extra radius of the neighbour list (default ``cutoff / 2``).
    """

    name = "repulsion"

    def __init__(
        self,
        cutoff: float,
        exclusion: float,
        weight: float,
        pair_distance: PairDistance,
        active: np.ndarray | None = None,
        skin: float | None = None,
    ):
        self.cutoff = float(cutoff)
        self.exclusion = float(exclusion)
        self.weight = float(weight)
        self.pair_distance = pair_distance
        self.active = None if active is None else np.asarray(active, dtype=np.int64)
        self.skin = self.cutoff / 2 if skin is None else float(skin)
        self._pairs = np.zeros((0, 2), dtype=np.int64)
        self._anchor: np.ndarray | None = None
        self.rebuilds = 0

    def _rebuild(self, x: np.ndarray) -> None:
        self._pairs = far_pairs_within(x, self.active, self.cutoff + self.skin, self.exclusion, self.pair_distance)
        self._anchor = x[slice(None) if self.active is None else self.active].copy()
        self.rebuilds += 1

    def _stale(self, x: np.ndarray) -> bool:
        return self._anchor is None or largest_move(x, self._anchor, self.active) > self.skin / 2

    def pairs(self, x: np.ndarray) -> np.ndarray:
        """(p, 2) int64: far pairs closer than ``cutoff`` at positions ``x``."""
        if self._stale(x):
            self._rebuild(x)
        p = self._pairs
        if len(p) == 0:
            return p
        d = x[p[:, 0]] - x[p[:, 1]]
        return p[np.einsum("ij,ij->i", d, d) < self.cutoff**2]

    def value_grad(self, x: np.ndarray) -> tuple[float, np.ndarray]:
        if self.weight == 0:
            return 0.0, np.zeros_like(x)
        if self._stale(x):
            self._rebuild(x)
        p = self._pairs
        if len(p) == 0:
            return 0.0, np.zeros_like(x)
        d = x[p[:, 0]] - x[p[:, 1]]
        r = np.sqrt(np.einsum("ij,ij->i", d, d))
        close = r < self.cutoff
        if not np.any(close):
            return 0.0, np.zeros_like(x)
        p, d, r = p[close], d[close], r[close]
        gap = (self.cutoff - r) / self.cutoff
        energy = 0.5 * self.weight * dot(gap, gap)
        coef = -self.weight * gap / self.cutoff / np.maximum(r, 1e-12)
        f = coef[:, None] * d
        n = len(x)
        return energy, _scatter(n, p[:, 0], f) - _scatter(n, p[:, 1], f)


class CoulombRepulsion:
    """The paper's all-pairs repulsion ``w sum d0 / r`` over far pairs (O(n^2) memory per block).

    Parameters as for :class:`CutoffRepulsion` (``cutoff`` is the charge scale ``d0``).
    """

    name = "repulsion"

    def __init__(self, cutoff: float, exclusion: float, weight: float, pair_distance: PairDistance, active=None, block: int = 2048):
        self.cutoff = float(cutoff)
        self.exclusion = float(exclusion)
        self.weight = float(weight)
        self.pair_distance = pair_distance
        self.active = None if active is None else np.asarray(active, dtype=np.int64)
        self.block = int(block)
        self._pairs: np.ndarray | None = None

    def _far_pairs(self, n: int) -> np.ndarray:
        if self._pairs is None:
            idx = np.arange(n) if self.active is None else self.active
            a, b = np.triu_indices(len(idx), k=1)
            a, b = idx[a], idx[b]
            keep = self.pair_distance(a, b) >= self.exclusion
            self._pairs = np.column_stack([a[keep], b[keep]])
        return self._pairs

    def pairs(self, x: np.ndarray) -> np.ndarray:
        p = self._far_pairs(len(x))
        d = x[p[:, 0]] - x[p[:, 1]]
        return p[np.einsum("ij,ij->i", d, d) < self.cutoff**2]

    def value_grad(self, x: np.ndarray) -> tuple[float, np.ndarray]:
        p = self._far_pairs(len(x))
        energy = 0.0
        grad = np.zeros_like(x)
        for s in range(0, len(p), self.block * 64):
            q = p[s : s + self.block * 64]
            d = x[q[:, 0]] - x[q[:, 1]]
            r = np.sqrt(np.einsum("ij,ij->i", d, d))
            energy += self.weight * self.cutoff * float(np.sum(1.0 / r))
            coef = -self.weight * self.cutoff / r**3
            f = coef[:, None] * d
            grad += _scatter(len(x), q[:, 0], f) - _scatter(len(x), q[:, 1], f)
        return energy, grad


class BarrierRepulsion:
    """A barrier between far-apart vertex pairs: no iterate brings a pair closer than its floor.

    The Incremental Potential Contact scheme (Li et al. 2020) on vertex
    pairs: a pair whose distance ``r`` is within ``width`` of its floor ``m``
    costs ``-w (s - 1)^2 ln s`` with ``s = (r - m) / width`` (zero, with zero
    slope, from ``s = 1`` on, and unbounded as ``r`` falls to ``m``), and
    :meth:`max_step` bounds each line search so that no pair reaches its
    floor along the step (point-point continuous collision detection, in
    closed form). Every iterate therefore keeps every far pair above its floor.

    A pair counts when its intrinsic distance is at least ``exclusion``, and
    its floor is the gap. (With ``exclusion`` at least two gaps, a pair at its
    floor is then also far apart by the check stage's rule, twice as far
    apart on the surface as in space: :mod:`fabkit.fab.check.clearance`.) A
    pair that starts below its floor (a vertex the growth schedule has just
    placed, a gap raised since the last relaxation) gets ``shrink`` times its
    starting distance as floor instead and is pushed out from there.

    With ``fold`` > 0, pairs nearer on the surface, from ``fold_min`` up to
    ``exclusion``, are held too, with the floor ``fold`` times their distance
    on the surface (at most the gap): a sheet then cannot fold so tight that
    two of its points, a few edges apart on it, touch, or pass through each
    other (at ``fold`` 0.5, the check stage's rule for far apart: twice as far
    apart on the surface as in space). Two faces cross only where a pair of
    their vertices comes within two circumradii, so faces whose vertex pairs
    are all held at a floor at least that cannot cross; nearer pairs, and
    faces that share a vertex, are left to the hinge and the check stage.

    Every point of a face lies within its circumradius of one of its
    vertices, so two far-apart faces that crossed would bring two vertices
    within two circumradii: with the faces' circumradius under 0.42 gaps (a
    gap of at least one edge length, which the embed stage keeps), no
    iterate crosses itself between far-apart parts, nor does any step pass
    one sheet through another (:meth:`max_step`).

    Parameters
    ----------
    gap : float, hyperbolic units
    exclusion : float, hyperbolic units
    weight : float
        ``w``, in the units of the relative spring energy.
    pair_distance : PairDistance
    x0 : (n, 3) float64
        Positions at the start: they set the floors of pairs already too close.
    active : (a,) int64 or None
        Vertices taking part (None: all).
    width : float
        The barrier acts within ``width`` times the floor above it.
    shrink : float
    fold : float
        Floor of the pairs nearer than ``exclusion`` on the surface, as a
        fraction of that distance (0: those pairs are not held).
    fold_min : float, hyperbolic units
        Nearest pairs on the surface held with ``fold``.
    """

    name = "repulsion"
    #: Largest move of a vertex in one step, in gaps (see :meth:`max_step`).
    MOVE = 0.4

    def __init__(
        self,
        gap: float,
        exclusion: float,
        weight: float,
        pair_distance: PairDistance,
        x0: np.ndarray,
        active: np.ndarray | None = None,
        width: float = 0.5,
        shrink: float = 0.9,
        fold: float = 0.0,
        fold_min: float = 0.0,
    ):
        self.gap = float(gap)
        self.fold = float(fold)
        self.fold_min = float(fold_min)
        self.exclusion = float(exclusion)
        self.weight = float(weight)
        self.pair_distance = pair_distance
        self.active = None if active is None else np.asarray(active, dtype=np.int64)
        self.width = float(width)
        self.shrink = float(shrink)
        self.reach = self.gap * (1.0 + self.width)
        # The list reaches 2.5 gaps: short of the far pairs' least distance on the surface (the driver's
        # exclusion, 3 gaps), so a smooth sheet's own pairs (about as far apart in space as on it) stay out
        # of it and it holds the close parts only. The skin of a gap lets a vertex move half a gap before
        # the list is built again: a line search's long first trials then seldom rebuild it (a coral's
        # settle: 1 101 rebuilds where a skin of 0.4 gaps made 3 328, and the same energies to the bit).
        self.skin = 1.0 * self.gap
        self.rebuilds = 0
        self._n = len(x0)
        self._anchor = np.zeros((0, 3))  # set by the first rebuild, below
        self._pairs = np.zeros((0, 2), dtype=np.int64)
        self._floor = np.zeros(0)
        self._lowered_keys = np.zeros(0, dtype=np.int64)
        self._lowered = np.zeros(0)
        self._rebuild(x0)
        r = self._distances(x0, self._pairs)
        low = r < self._floor
        self.lowered = int(np.count_nonzero(low))
        if self.lowered:
            keys = self._keys(self._pairs[low])
            order = np.argsort(keys)
            self._lowered_keys, self._lowered = keys[order], (self.shrink * r[low])[order]
            self._floor[low] = self.shrink * r[low]

    def _keys(self, pairs: np.ndarray) -> np.ndarray:
        return pairs[:, 0] * self._n + pairs[:, 1]

    @staticmethod
    def _distances(x: np.ndarray, pairs: np.ndarray) -> np.ndarray:
        d = x[pairs[:, 0]] - x[pairs[:, 1]]
        return np.sqrt(np.einsum("ij,ij->i", d, d))

    def _rebuild(self, x: np.ndarray) -> None:
        nearest = min(self.fold_min, self.exclusion) if self.fold > 0 else self.exclusion
        pairs, apart = pairs_within(x, self.active, self.reach + self.skin, nearest, self.pair_distance)
        near = apart < self.exclusion
        floor = np.full(len(apart), self.gap)
        floor[near] = np.minimum(self.gap, self.fold * apart[near])  # a far pair may be infinitely far (beyond a reach)
        if np.any(near):  # a near pair is listed only while it could come within its band before the next rebuild
            d = x[pairs[near, 0]] - x[pairs[near, 1]]
            keep = ~near
            keep[near] = np.einsum("ij,ij->i", d, d) < (floor[near] * (1.0 + self.width) + self.skin) ** 2
            pairs, floor = pairs[keep], floor[keep]
        if len(self._lowered_keys) and len(pairs):
            keys = self._keys(pairs)
            at = np.clip(np.searchsorted(self._lowered_keys, keys), 0, len(self._lowered_keys) - 1)
            hit = self._lowered_keys[at] == keys
            floor[hit] = np.minimum(floor[hit], self._lowered[at[hit]])
        self._pairs, self._floor = pairs, floor
        self._anchor = x[slice(None) if self.active is None else self.active].copy()
        self.rebuilds += 1

    def _drift(self, x: np.ndarray) -> float:
        """Largest move of a vertex since the neighbour list was built."""
        return largest_move(x, self._anchor, self.active)

    def _in_band(self, x: np.ndarray) -> tuple[np.ndarray, ...]:
        """The listed pairs within their band of the floor at ``x`` (the list rebuilt first if it has drifted):
        pairs (k, 2), ``d = x_i - x_j`` (k, 3), distances, floors and band widths (k,)."""
        if self._drift(x) > 0.5 * self.skin:
            self._rebuild(x)
        p, m = self._pairs, self._floor
        d = x[p[:, 0]] - x[p[:, 1]]
        r = np.sqrt(np.einsum("ij,ij->i", d, d))
        band = self.width * m
        near = r < m + band
        return p[near], d[near], r[near], m[near], band[near]

    def value(self, x: np.ndarray) -> float:
        if self.weight == 0:
            return 0.0
        p, d, r, m, band = self._in_band(x)
        if len(p) == 0:
            return 0.0
        if np.any(r <= m):
            return float("inf")
        s = (r - m) / band
        return float(-self.weight * np.einsum("i,i->", (s - 1.0) ** 2, np.log(s)))

    def value_grad(self, x: np.ndarray) -> tuple[float, np.ndarray]:
        if self.weight == 0:
            return 0.0, np.zeros_like(x)
        p, d, r, m, band = self._in_band(x)
        if len(p) == 0:
            return 0.0, np.zeros_like(x)
        if np.any(r <= m):
            return float("inf"), np.zeros_like(x)
        s = (r - m) / band
        log_s = np.log(s)
        energy = float(-self.weight * np.einsum("i,i->", (s - 1.0) ** 2, log_s))
        de_dr = -self.weight * (2.0 * (s - 1.0) * log_s + (s - 1.0) ** 2 / s) / band
        f = (de_dr / r)[:, None] * d
        n = len(x)
        return energy, _scatter(n, p[:, 0], f) - _scatter(n, p[:, 1], f)

    def hessian_blocks(self, x: np.ndarray) -> Blocks:
        """The Hessian's convex part: the barrier's second derivative along each pair (its transverse part,
        ``b'(r) / r``, is negative: the barrier pushes apart)."""
        p, d, r, m, band = self._in_band(x)
        above = r > m
        p, d, r, m, band = p[above], d[above], r[above], m[above], band[above]
        s = (r - m) / band
        d2e = -self.weight * (2.0 * np.log(s) + 4.0 * (s - 1.0) / s - (s - 1.0) ** 2 / s**2) / band**2
        return pair_blocks(p[:, 0], p[:, 1], radial_blocks(d, r, np.maximum(d2e, 0.0), np.zeros(len(r))))

    def max_step(self, x: np.ndarray, dx: np.ndarray, t_max: float = 1.0) -> float:
        """Largest ``t`` up to ``t_max`` such that no far pair reaches its floor on the way from ``x`` to ``x + t dx``.

        The step is walked in pieces along which no vertex moves more than
        ``MOVE`` gaps. In each, the pairs of a neighbour list built at its
        start are tested in closed form. A pair outside the list could only
        reach its floor by a vertex passing through a far-apart sheet; within
        a piece that short, such a pass would end within the gap of a vertex of
        the face it went through (as long as the faces' circumradius is under
        0.42 gaps), which the next piece's start (or :meth:`value_grad` at the
        step's end, exact at every point it is asked about) sees: the step is
        then cut back to the start of the piece the pass was in.
        """
        idx = slice(None) if self.active is None else self.active
        speed = float(np.sqrt(np.max(np.einsum("ij,ij->i", dx[idx], dx[idx]), initial=0.0)))
        if speed == 0:
            return float("inf")
        piece = self.MOVE * self.gap / speed
        t0 = 0.0
        while True:
            here = x if t0 == 0.0 else x + t0 * dx
            if self._drift(here) > 0.5 * self.skin:
                self._rebuild(here)
            hit = self._first_contact(here, dx, check_floor=t0 > 0.0)
            if hit < 0.0:  # below a floor at this piece's start: something passed in the piece before
                return t0 - piece
            if hit < piece:
                return t0 + hit
            if t0 + piece >= t_max:
                return float("inf")
            t0 += piece

    def _first_contact(self, x: np.ndarray, dx: np.ndarray, check_floor: bool) -> float:
        """First ``t >= 0`` at which a listed pair reaches its floor along ``x + t dx`` (inf: none does);
        -1 when, with ``check_floor``, a pair is at or below its floor at ``x``."""
        p, m = self._pairs, self._floor
        if len(p) == 0:
            return float("inf")
        p0 = x[p[:, 0]] - x[p[:, 1]]
        c = np.einsum("ij,ij->i", p0, p0) - m**2
        if check_floor and np.any(c <= 0.0):
            return -1.0
        v = dx[p[:, 0]] - dx[p[:, 1]]
        a = np.einsum("ij,ij->i", v, v)
        b = np.einsum("ij,ij->i", p0, v)
        disc = b * b - a * c
        closing = (b < 0) & (disc >= 0) & (a > 0)
        if not np.any(closing):
            return float("inf")
        t = (-b[closing] - np.sqrt(disc[closing])) / a[closing]
        return float(np.min(np.maximum(t, 0.0)))
