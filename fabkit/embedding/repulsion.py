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

from fabkit.embedding.energy import _scatter, dot

#: (a, b) -> intrinsic distance of vertex pairs, (k,) int64 each -> (k,) float64
PairDistance = Callable[[np.ndarray, np.ndarray], np.ndarray]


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
        from scipy.spatial import cKDTree

        idx = np.arange(len(x)) if self.active is None else self.active
        tree = cKDTree(x[idx])
        pairs = tree.query_pairs(self.cutoff + self.skin, output_type="ndarray")
        pairs = idx[pairs] if len(pairs) else np.zeros((0, 2), dtype=np.int64)
        if len(pairs):
            far = self.pair_distance(pairs[:, 0], pairs[:, 1]) >= self.exclusion
            pairs = pairs[far]
        # query_pairs' order depends on the tree only; sort for a fixed summation order.
        if len(pairs):
            pairs = pairs[np.lexsort((pairs[:, 1], pairs[:, 0]))]
        self._pairs = pairs
        self._anchor = x[idx].copy()
        self.rebuilds += 1

    def _stale(self, x: np.ndarray) -> bool:
        if self._anchor is None:
            return True
        idx = slice(None) if self.active is None else self.active
        moved = x[idx] - self._anchor
        return float(np.max(np.einsum("ij,ij->i", moved, moved), initial=0.0)) > (self.skin / 2) ** 2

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
