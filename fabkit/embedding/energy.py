"""Energy terms of the embedding and their analytic gradients.

The energy of positions ``x`` (n, 3), in hyperbolic units, is a sum of terms:

* :class:`Springs`: Hookean springs ``1/2 sum k_s (|x_i - x_j| - l_s)^2``
  (stretch, bending and shear springs alike, each with its own stiffness);
* :class:`Gravity`: ``sum m_i g z_i``;
* :class:`Floor`: a one-sided penalty ``1/2 w sum max(0, z0 - z_i)^2``
  (the solvers also keep ``z >= z0`` as a hard bound);
* the repulsion terms of :mod:`fabkit.embedding.repulsion`.

Pins are not a term: pinned vertices are left out of the solvers' variables.
Every term has ``value_grad(x) -> (E, G)`` with ``G`` of the shape of ``x``,
and the cheap ones a ``value(x) -> E`` that gives the same number;
:class:`Energy` adds them up.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


def dot(a: np.ndarray, b: np.ndarray) -> float:
    """Inner product of two 1-d arrays without BLAS.

    numpy's ``dot`` goes to a multi-threaded BLAS, whose threads cost far
    more than the sum itself on a busy machine; einsum's loop is serial and
    sums in a fixed order.
    """
    return float(np.einsum("i,i->", a, b))


def cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Row-wise cross product of (k, 3) arrays (faster than numpy.cross on small rows)."""
    out = np.empty_like(a)
    out[:, 0] = a[:, 1] * b[:, 2] - a[:, 2] * b[:, 1]
    out[:, 1] = a[:, 2] * b[:, 0] - a[:, 0] * b[:, 2]
    out[:, 2] = a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]
    return out


#: Hessian blocks of a term: (rows, cols, blocks), vertex indices (k,) int64 each and (k, 3, 3) float64,
#: the 3x3 block of second derivatives between vertex rows[q] and vertex cols[q] (repeated pairs add up).
Blocks = tuple[np.ndarray, np.ndarray, np.ndarray]


def pair_blocks(i: np.ndarray, j: np.ndarray, b: np.ndarray) -> Blocks:
    """The Hessian blocks of energies of ``d = x_i - x_j`` whose Hessian in ``d`` is ``b`` (k, 3, 3)."""
    return np.concatenate([i, j, i, j]), np.concatenate([i, j, j, i]), np.concatenate([b, b, -b, -b])


def radial_blocks(d: np.ndarray, r: np.ndarray, radial: np.ndarray, transverse: np.ndarray) -> np.ndarray:
    """(k, 3, 3) ``radial u u^T + transverse (I - u u^T)``, ``u = d / r``: the Hessian in ``d`` of a function of ``r = |d|``
    (``radial`` its second derivative, ``transverse`` its first over ``r``)."""
    u = d / np.maximum(r, 1e-300)[:, None]
    uu = u[:, :, None] * u[:, None, :]
    return (radial - transverse)[:, None, None] * uu + transverse[:, None, None] * np.eye(3)[None]


def _scatter(n: int, idx: np.ndarray, f: np.ndarray) -> np.ndarray:
    """Sum rows of ``f`` (k, 3) into an (n, 3) array at rows ``idx`` (deterministic)."""
    out = np.empty((n, 3))
    for c in range(3):
        out[:, c] = np.bincount(idx, weights=f[:, c], minlength=n)
    return out


@dataclass
class Springs:
    """Hookean springs.

    Attributes
    ----------
    i, j : (k,) int64
        End vertices.
    rest : (k,) float64, hyperbolic units
        Target lengths.
    stiffness : (k,) float64, energy per hyperbolic unit^2
    """

    i: np.ndarray
    j: np.ndarray
    rest: np.ndarray
    stiffness: np.ndarray
    name: str = "springs"

    def lengths(self, x: np.ndarray) -> np.ndarray:
        d = x[self.i] - x[self.j]
        return np.sqrt(np.einsum("ij,ij->i", d, d))

    def value(self, x: np.ndarray) -> float:
        e = self.lengths(x) - self.rest
        return 0.5 * dot(self.stiffness, e * e)

    def value_grad(self, x: np.ndarray) -> tuple[float, np.ndarray]:
        d = x[self.i] - x[self.j]
        length = np.sqrt(np.einsum("ij,ij->i", d, d))
        e = length - self.rest
        energy = 0.5 * dot(self.stiffness, e * e)
        coef = self.stiffness * e / np.maximum(length, 1e-300)
        f = coef[:, None] * d
        n = len(x)
        return energy, _scatter(n, self.i, f) - _scatter(n, self.j, f)

    def hessian_blocks(self, x: np.ndarray) -> Blocks:
        """The Hessian, each spring's block projected to be positive semi-definite.

        A spring's Hessian in ``d = x_i - x_j`` is ``k (u u^T + (1 - l/r)(I - u u^T))``;
        a compressed spring (``r < l``) has a negative transverse part, which is dropped.
        """
        d = x[self.i] - x[self.j]
        r = np.sqrt(np.einsum("ij,ij->i", d, d))
        transverse = self.stiffness * np.maximum(1.0 - self.rest / np.maximum(r, 1e-300), 0.0)
        return pair_blocks(self.i, self.j, radial_blocks(d, r, self.stiffness, transverse))

    def subset(self, mask: np.ndarray) -> "Springs":
        """The springs where ``mask`` (k,) bool is true."""
        return Springs(self.i[mask], self.j[mask], self.rest[mask], self.stiffness[mask], self.name)


@dataclass
class Gravity:
    """Potential energy ``sum m_i g z_i``.

    Attributes
    ----------
    weight : (n,) float64
        ``m_i g`` per vertex (energy per hyperbolic unit of height).
    """

    weight: np.ndarray
    name: str = "gravity"

    def value(self, x: np.ndarray) -> float:
        return dot(self.weight, np.ascontiguousarray(x[:, 2]))

    def value_grad(self, x: np.ndarray) -> tuple[float, np.ndarray]:
        g = np.zeros_like(x)
        g[:, 2] = self.weight
        return self.value(x), g


@dataclass
class Floor:
    """One-sided quadratic penalty below the plane ``z = z0``.

    Attributes
    ----------
    z0 : float, hyperbolic units
    weight : float, energy per hyperbolic unit^2 per vertex
    """

    z0: float
    weight: float = 1.0
    name: str = "floor"

    def value(self, x: np.ndarray) -> float:
        depth = np.maximum(self.z0 - x[:, 2], 0.0)
        return 0.5 * self.weight * dot(depth, depth)

    def value_grad(self, x: np.ndarray) -> tuple[float, np.ndarray]:
        depth = np.maximum(self.z0 - x[:, 2], 0.0)
        g = np.zeros_like(x)
        g[:, 2] = -self.weight * depth
        return 0.5 * self.weight * dot(depth, depth), g

    def hessian_blocks(self, x: np.ndarray) -> Blocks:
        below = np.nonzero(x[:, 2] < self.z0)[0]
        b = np.zeros((len(below), 3, 3))
        b[:, 2, 2] = self.weight
        return below, below, b


class Energy:
    """A sum of terms, each with ``value_grad(x) -> (float, (n, 3) array)``."""

    def __init__(self, terms: list):
        self.terms = list(terms)
        self.evaluations = 0
        #: sum of the terms' absolute values at the last evaluation: the energy's size without the
        #: cancellation of gravity (negative below the pins) against the springs
        self.magnitude = 0.0

    def value_grad(self, x: np.ndarray) -> tuple[float, np.ndarray]:
        self.evaluations += 1
        total = 0.0
        magnitude = 0.0
        grad = np.zeros_like(x)
        for term in self.terms:
            e, g = term.value_grad(x)
            total += e
            magnitude += abs(e)
            grad += g
        self.magnitude = magnitude
        return total, grad

    def value(self, x: np.ndarray) -> float:
        """The energy alone, summed as :meth:`value_grad` sums it (the same number to the last bit): a line
        search's trial points, most of them rejected, need no gradient. Terms without a ``value`` of their
        own give ``value_grad``'s."""
        total = 0.0
        for term in self.terms:
            total += term.value(x) if hasattr(term, "value") else term.value_grad(x)[0]
        return total

    def max_step(self, x: np.ndarray, dx: np.ndarray, t_max: float = 1.0) -> float:
        """Largest ``t`` up to ``t_max`` for which the step from ``x`` to ``x + t dx`` is allowed: the least bound of
        the terms that set one (a barrier's collision-free step, :class:`fabkit.embedding.repulsion.BarrierRepulsion`),
        else inf."""
        return min((term.max_step(x, dx, t_max) for term in self.terms if hasattr(term, "max_step")), default=float("inf"))

    def hessian_blocks(self, x: np.ndarray) -> list[Blocks]:
        """The blocks of the terms that give them (springs, floor, barrier), each positive semi-definite:
        the Hessian of those terms, a preconditioner for the others (see :func:`fabkit.embedding.solvers.hessian_solver`)."""
        return [term.hessian_blocks(x) for term in self.terms if hasattr(term, "hessian_blocks")]

    def parts(self, x: np.ndarray) -> dict[str, float]:
        """Energy of each term by name (for reports)."""
        out: dict[str, float] = {}
        for term in self.terms:
            out[term.name] = out.get(term.name, 0.0) + term.value_grad(x)[0]
        return out


def face_areas(rest_edge_of_face: np.ndarray, curvature: float) -> np.ndarray:
    """Intrinsic area of each triangle from its side lengths (hyperbolic units^2).

    Parameters
    ----------
    rest_edge_of_face : (m, 3) float64, hyperbolic units
        Intrinsic side lengths of each face (in any fixed order).
    curvature : float
        -1, 0 or +1: triangles' areas are their angle excess/defect off the
        Euclidean case, by the laws of cosines.
    """
    a, b, c = rest_edge_of_face.T
    if curvature == 0:
        s = 0.5 * (a + b + c)
        return np.sqrt(np.maximum(s * (s - a) * (s - b) * (s - c), 0.0))
    ch, sh = (np.cosh, np.sinh) if curvature < 0 else (np.cos, np.sin)

    def angle(opp, s1, s2):
        cos = (ch(s1) * ch(s2) - ch(opp)) / (sh(s1) * sh(s2)) if curvature < 0 else (ch(opp) - ch(s1) * ch(s2)) / (sh(s1) * sh(s2))
        return np.arccos(np.clip(cos, -1.0, 1.0))

    total = angle(a, b, c) + angle(b, c, a) + angle(c, a, b)
    return np.abs(np.pi - total)


def vertex_areas(n: int, faces: np.ndarray, rest_edge_of_face: np.ndarray, curvature: float) -> np.ndarray:
    """Intrinsic area per vertex: a third of each incident triangle's area (:func:`face_areas`).

    Returns
    -------
    (n,) float64, hyperbolic units^2
    """
    area = face_areas(rest_edge_of_face, curvature)
    out = np.zeros(n)
    for k in range(3):
        out += np.bincount(faces[:, k], weights=area / 3.0, minlength=n)
    return out


def _skew(a: np.ndarray) -> np.ndarray:
    """(k, 3, 3) matrices ``[a]x`` with ``[a]x b = a x b``."""
    out = np.zeros((len(a), 3, 3))
    out[:, 0, 1], out[:, 0, 2] = -a[:, 2], a[:, 1]
    out[:, 1, 0], out[:, 1, 2] = a[:, 2], -a[:, 0]
    out[:, 2, 0], out[:, 2, 1] = -a[:, 1], a[:, 0]
    return out


def _unit_normals(x: np.ndarray, faces: np.ndarray, eps: float):
    """Edge vectors ``u = b - a``, ``v = c - a``, ``s = sqrt(|N|^2 + eps^2)`` and ``n = N / s`` of every face (``N = u x v``)."""
    a, b, c = x[faces[:, 0]], x[faces[:, 1]], x[faces[:, 2]]
    u, v = b - a, c - a
    N = cross(u, v)
    norm = np.sqrt(np.einsum("ij,ij->i", N, N) + eps**2)
    return u, v, norm, N / norm[:, None]


def _through_normals(u: np.ndarray, v: np.ndarray, norm: np.ndarray, nrm: np.ndarray, dn: np.ndarray) -> tuple[np.ndarray, ...]:
    """Per-face gradients at the three corners of a function of the normals, given ``dn`` = its gradient in ``n``.

    Through ``n = N / s`` (``(I - n n^T) dn / s``) and ``N = u x v``.
    """
    gN = (dn - np.einsum("ij,ij->i", dn, nrm)[:, None] * nrm) / norm[:, None]
    gb = cross(v, gN)
    gc = cross(gN, u)
    return -(gb + gc), gb, gc


@dataclass
class Hinge:
    """Bending at interior edges: ``w sum (1 - cos theta_e)`` over pairs of adjacent faces.

    ``theta_e`` is the angle between the unit normals of the two faces; the
    energy is about ``w theta^2 / 2`` for small angles, so unlike bending
    springs (whose lengths change only to second order in a fold) it resists
    small creases linearly, and its sum over a mesh approximates
    ``w/2 integral kappa_n^2`` independently of the edge length.

    Attributes
    ----------
    faces : (m, 3) int64, consistently oriented
    fa, fb : (e,) int64
        The two faces of each interior edge (see :func:`fabkit.embedding.quality.interior_edges`).
    weight : float
    eps : float, hyperbolic units^2
        Regularisation of the normal ``N / sqrt(|N|^2 + eps^2)`` (``|N|`` is
        twice the face area): negligible on good faces, smooth on degenerate ones.
    """

    faces: np.ndarray
    fa: np.ndarray
    fb: np.ndarray
    weight: float
    eps: float = 0.0
    name: str = "hinge"

    def value(self, x: np.ndarray) -> float:
        nrm = _unit_normals(x, self.faces, self.eps)[3]
        diff = nrm[self.fa] - nrm[self.fb]
        return 0.5 * self.weight * float(np.einsum("ij,ij->", diff, diff))

    def value_grad(self, x: np.ndarray) -> tuple[float, np.ndarray]:
        f = self.faces
        # n = N / sqrt(|N|^2 + eps^2): the unit normal, kept smooth through degenerate faces.
        u, v, norm, nrm = _unit_normals(x, f, self.eps)
        diff = nrm[self.fa] - nrm[self.fb]
        energy = 0.5 * self.weight * float(np.einsum("ij,ij->", diff, diff))
        # dE/dn per face, then through n = N/|N| and N = u x v.
        m = len(f)
        dn = np.empty((m, 3))
        for k in range(3):
            dn[:, k] = self.weight * (np.bincount(self.fa, weights=diff[:, k], minlength=m) - np.bincount(self.fb, weights=diff[:, k], minlength=m))
        ga, gb, gc = _through_normals(u, v, norm, nrm, dn)
        n = len(x)
        grad = _scatter(n, f[:, 0], ga) + _scatter(n, f[:, 1], gb) + _scatter(n, f[:, 2], gc)
        return energy, grad

    def hessian_blocks(self, x: np.ndarray) -> Blocks:
        """The Gauss-Newton Hessian ``w J^T J`` of the residuals ``n_a - n_b`` (positive semi-definite).

        A bent sheet's only quadratic stiffness is here: a bending spring's
        length changes to second order in the fold, so its energy is quartic.
        """
        f = self.faces
        u, v, norm, nrm = _unit_normals(x, f, self.eps)
        # dn/dN = (I - n n^T) / s; dN = -[v]x du + [u]x dv with du = db - da, dv = dc - da
        proj = (np.eye(3)[None] - nrm[:, :, None] * nrm[:, None, :]) / norm[:, None, None]
        jb = -proj @ _skew(v)
        jc = proj @ _skew(u)
        jac = np.stack([-(jb + jc), jb, jc], axis=1)  # (m, 3 corners, 3, 3): dn_f / dx_corner
        m = len(f)
        own = (self.weight * (np.bincount(self.fa, minlength=m) + np.bincount(self.fb, minlength=m)))[:, None, None]
        ja, jb_, fa, fb = jac[self.fa], jac[self.fb], f[self.fa], f[self.fb]
        rows, cols, blocks = [], [], []
        for p in range(3):
            for q in range(3):
                # sum over a face's hinges of w J_p^T J_q: the face's own blocks, once per hinge it is in
                rows.append(f[:, p])
                cols.append(f[:, q])
                blocks.append(own * np.einsum("mki,mkj->mij", jac[:, p], jac[:, q]))
                cross_pq = -self.weight * np.einsum("eki,ekj->eij", ja[:, p], jb_[:, q])
                rows += [fa[:, p], fb[:, q]]
                cols += [fb[:, q], fa[:, p]]
                blocks += [cross_pq, cross_pq.transpose(0, 2, 1)]
        return np.concatenate(rows), np.concatenate(cols), np.concatenate(blocks)

    def subset(self, keep: np.ndarray) -> "Hinge":
        """The hinges where ``keep`` (e,) bool is true, on only the faces they use."""
        fa, fb = self.fa[keep], self.fb[keep]
        used, inverse = np.unique(np.concatenate([fa, fb]), return_inverse=True)
        return Hinge(self.faces[used], inverse[: len(fa)], inverse[len(fa) :], self.weight, self.eps, self.name)

    def subset_faces(self, face_mask: np.ndarray, vertex_mask: np.ndarray | None = None) -> "Hinge":
        """The hinges whose two faces both satisfy ``face_mask`` (m,) bool and, when given, that
        touch a vertex of ``vertex_mask`` (n,) bool."""
        keep = face_mask[self.fa] & face_mask[self.fb]
        if vertex_mask is not None:
            keep &= vertex_mask[self.faces[self.fa]].any(axis=1) | vertex_mask[self.faces[self.fb]].any(axis=1)
        return self.subset(keep)


@dataclass
class Steepness:
    """Walls that print without support: ``w/2 sum a_f s(z_f) max(0, n_z^2 - c^2)^2`` over faces.

    A face prints without support when its unit normal's vertical component
    ``n_z`` (either side of the sheet faces down) is at most ``c = sin(limit)``
    in size, the limit being the printer's overhang angle from vertical. The
    term pushes every face steeper than that up towards the limit. Faces on
    the floor rest on the bed: ``s`` rises smoothly from 0 at ``floor`` to 1
    at ``floor + band`` (face centroid height), so they are left alone.

    Attributes
    ----------
    faces : (m, 3) int64
    area : (m,) float64, hyperbolic units^2
        Intrinsic face areas (the weight of each face; fixed, so that shrinking a face earns nothing).
    c : float
        ``sin`` of the overhang limit (0.707 for 45 degrees from vertical).
    floor, band : float, hyperbolic units
    weight : float
    eps : float, hyperbolic units^2
        Regularisation of the normal, as in :class:`Hinge`.
    """

    faces: np.ndarray
    area: np.ndarray
    c: float
    floor: float
    band: float
    weight: float
    eps: float = 0.0
    name: str = "steepness"

    def value_grad(self, x: np.ndarray) -> tuple[float, np.ndarray]:
        f = self.faces
        u, v, norm, nrm = _unit_normals(x, f, self.eps)
        nz = nrm[:, 2]
        p = np.maximum(nz * nz - self.c * self.c, 0.0)
        if self.band > 0:
            t = np.clip((x[f, 2].mean(axis=1) - self.floor) / self.band, 0.0, 1.0)
            s = t * t * (3.0 - 2.0 * t)  # smoothstep
            ds = np.where((t > 0) & (t < 1), 6.0 * t * (1.0 - t) / self.band, 0.0)
        else:
            s, ds = np.ones(len(f)), np.zeros(len(f))
        wa = self.weight * self.area
        energy = 0.5 * dot(wa * s, p * p)
        dnz = wa * s * p * 2.0 * nz  # dE/dn_z
        dn = np.zeros_like(nrm)
        dn[:, 2] = dnz
        ga, gb, gc = _through_normals(u, v, norm, nrm, dn)
        dz = 0.5 * wa * p * p * ds / 3.0  # through the centroid's height
        for g in (ga, gb, gc):
            g[:, 2] += dz
        n = len(x)
        grad = _scatter(n, f[:, 0], ga) + _scatter(n, f[:, 1], gb) + _scatter(n, f[:, 2], gc)
        return energy, grad

    def subset_faces(self, face_mask: np.ndarray) -> "Steepness":
        """The term on the faces where ``face_mask`` (m,) bool is true."""
        return Steepness(self.faces[face_mask], self.area[face_mask], self.c, self.floor, self.band, self.weight, self.eps, self.name)


@dataclass
class Rising:
    """No hanging edges: ``w/2 sum max(0, z_i - z_j + slope (d_j - d_i))^2 / l^2`` over edges with ``d_j > d_i``.

    ``d`` is an intrinsic distance from where the surface rests on the floor
    (the crease of a folded start). Every vertex then has a neighbour nearer
    the floor that is lower than it, so no part of the surface starts in mid
    air: the slicer's layers all grow from the bed, as coral grows from its
    foot.

    Attributes
    ----------
    i, j : (k,) int64
        Edges, ``j`` the end farther from the floor.
    rise : (k,) float64, hyperbolic units
        ``slope (d_j - d_i)``: how much higher ``j`` must be.
    weight : (k,) float64
        Per edge, ``w / l^2``.
    """

    i: np.ndarray
    j: np.ndarray
    rise: np.ndarray
    weight: np.ndarray
    name: str = "rising"

    def value_grad(self, x: np.ndarray) -> tuple[float, np.ndarray]:
        short = np.maximum(x[self.i, 2] - x[self.j, 2] + self.rise, 0.0)
        energy = 0.5 * dot(self.weight, short * short)
        f = self.weight * short
        n = len(x)
        g = np.zeros((n, 3))
        g[:, 2] = np.bincount(self.i, weights=f, minlength=n) - np.bincount(self.j, weights=f, minlength=n)
        return energy, g

    def subset(self, mask: np.ndarray) -> "Rising":
        return Rising(self.i[mask], self.j[mask], self.rise[mask], self.weight[mask], self.name)
