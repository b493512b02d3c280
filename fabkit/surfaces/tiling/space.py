"""The three planes of constant curvature as one linear model in R^3.

Tilings are built by reflection groups, which act linearly on a quadric of
R^3: points of the hyperbolic plane are ``(x1, x2, x0)`` on the upper sheet of
``x1^2 + x2^2 - x0^2 = -1`` (the hyperboloid of :mod:`fabkit.hyperbolic.models`),
points of the unit sphere are unit vectors, and points of the Euclidean plane
are homogeneous ``(x, y, 1)``. In all three an isometry is a 3x3 matrix, a
geodesic is the trace of a plane through 0 (a line ``l . X = 0`` for the
Euclidean plane), and the *chart* ``k = X[:2] / X[2]`` of a point near the
origin is the Klein disk, the gnomonic projection or the plane itself: in it
geodesics are straight lines, so a geodesic polygon is a Euclidean polygon.

The mesh's model of each curvature is fixed here: ``poincare_disk`` for -1,
``euclidean_plane`` for 0 and ``sphere_stereographic`` for +1 (projection from
``(0, 0, -1)``, so ``(0, 0, 1)`` goes to 0, as in :mod:`fabkit.hyperbolic.distance`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

#: curvature -> name of the model the mesh's uv are given in
MODEL_OF_CURVATURE = {-1: "poincare_disk", 0: "euclidean_plane", 1: "sphere_stereographic"}


@dataclass(frozen=True)
class Space:
    """The plane of constant curvature ``K`` in R^3 (see the module docstring)."""

    K: int

    # ------------------------------------------------------------------ products
    @property
    def form(self) -> np.ndarray:
        """(3, 3) float64: the bilinear form whose quadric holds the points."""
        return np.diag([1.0, 1.0, -1.0]) if self.K < 0 else np.eye(3)

    def dot(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """The form ``<a, b>`` of (..., 3) arrays (Minkowski for K = -1, Euclidean otherwise)."""
        s = a[..., 0] * b[..., 0] + a[..., 1] * b[..., 1]
        return s - a[..., 2] * b[..., 2] if self.K < 0 else s + a[..., 2] * b[..., 2]

    @property
    def origin(self) -> np.ndarray:
        return np.array([0.0, 0.0, 1.0])

    # ------------------------------------------------------------------ points
    def polar(self, r, theta) -> np.ndarray:
        """Point at distance ``r`` from the origin in direction ``theta``: (..., 3)."""
        r = np.asarray(r, dtype=np.float64)
        theta = np.asarray(theta, dtype=np.float64)
        if self.K < 0:
            s, c = np.sinh(r), np.cosh(r)
        elif self.K > 0:
            s, c = np.sin(r), np.cos(r)
        else:
            s, c = r, np.ones_like(r)
        return np.stack(np.broadcast_arrays(s * np.cos(theta), s * np.sin(theta), c), axis=-1)

    def distance(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """Intrinsic distance of (..., 3) points, full precision for near and far points."""
        if self.K == 0:
            return np.hypot(a[..., 0] - b[..., 0], a[..., 1] - b[..., 1])
        d = a - b
        chord = np.sqrt(np.maximum(self.dot(d, d), 0.0))
        if self.K < 0:
            return 2.0 * np.arcsinh(chord / 2.0)
        return 2.0 * np.arctan2(chord / 2.0, np.sqrt(np.maximum(1.0 - chord**2 / 4.0, 0.0)))

    def lerp(self, a: np.ndarray, b: np.ndarray, t: np.ndarray) -> np.ndarray:
        """Points at fractions ``t`` (k,) of the geodesic from ``a`` to ``b`` (3,): (k, 3)."""
        t = np.asarray(t, dtype=np.float64)[:, None]
        if self.K == 0:
            return (1.0 - t) * a + t * b
        d = float(self.distance(a, b))
        f = np.sinh if self.K < 0 else np.sin
        return (f((1.0 - t) * d) * a + f(t * d) * b) / f(d)

    # ------------------------------------------------------------------ lines
    def line(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """The geodesic through ``a`` and ``b`` as a covector ``l`` (3,), ``l . X = 0`` on it.

        Normalised so that ``l . X`` is ``sinh`` (K = -1), ``sin`` (K = +1) or
        the value (K = 0) of the signed distance of ``X`` from the line,
        positive to the left of ``a -> b``.
        """
        l = np.cross(a, b)
        if self.K == 0:
            return l / np.hypot(l[0], l[1])
        # the normal n = form @ l has <n, X> = l . X and <n, n> = <l, l>
        return l / np.sqrt(self.dot(l, l))

    def signed_distance(self, l: np.ndarray, X: np.ndarray) -> np.ndarray:
        """Signed distance (..,) of points ``X`` (..., 3) from the line ``l``."""
        s = X @ l
        if self.K < 0:
            return np.arcsinh(s)
        if self.K > 0:
            return np.arcsin(np.clip(s, -1.0, 1.0))
        return s

    def reflection(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """(3, 3) matrix of the reflection in the geodesic through ``a`` and ``b``."""
        l = self.line(a, b)
        n = np.array([l[0], l[1], 0.0]) if self.K == 0 else self.form @ l
        return np.eye(3) - 2.0 * np.outer(n, l)

    def rotation(self, theta: float) -> np.ndarray:
        """(3, 3) matrix of the rotation by ``theta`` about the origin."""
        c, s = np.cos(theta), np.sin(theta)
        return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])

    # ------------------------------------------------------------------ frames
    def to_origin(self, c: np.ndarray) -> np.ndarray:
        """(3, 3) isometry taking the point ``c`` to the origin (and fixing nothing else in particular)."""
        if self.K == 0:
            return np.array([[1.0, 0.0, -c[0]], [0.0, 1.0, -c[1]], [0.0, 0.0, 1.0]])
        if self.K < 0:
            s = c[:2]
            B = np.eye(3)
            B[:2, :2] += np.outer(s, s) / (1.0 + c[2])
            B[:2, 2] = s
            B[2, :2] = s
            B[2, 2] = c[2]
            return self.form @ B.T @ self.form  # the inverse boost
        a = np.eye(3)[int(np.argmin(np.abs(c)))]
        e1 = a - (a @ c) * c
        e1 /= np.linalg.norm(e1)
        e2 = np.cross(c, e1)
        return np.stack([e1, e2, c])

    def inverse(self, M: np.ndarray) -> np.ndarray:
        """Inverse of an isometry matrix."""
        if self.K == 0:
            return np.linalg.inv(M)
        return self.form @ M.T @ self.form

    def chart(self, X: np.ndarray) -> np.ndarray:
        """Klein / gnomonic / flat chart ``X[:2] / X[2]`` of (..., 3) points near the origin."""
        return X[..., :2] / X[..., 2:3]

    def unchart(self, k: np.ndarray) -> np.ndarray:
        """Inverse of :meth:`chart`: (..., 2) -> (..., 3)."""
        k = np.asarray(k, dtype=np.float64)
        q = k[..., 0] ** 2 + k[..., 1] ** 2
        w = np.ones_like(q) if self.K == 0 else 1.0 / np.sqrt(1.0 + self.K * q)
        return np.stack([k[..., 0] * w, k[..., 1] * w, w], axis=-1)

    def exp(self, w: np.ndarray) -> np.ndarray:
        """Exponential map at the origin of tangent vectors (..., 2): (..., 3)."""
        w = np.asarray(w, dtype=np.float64)
        return self.polar(np.hypot(w[..., 0], w[..., 1]), np.arctan2(w[..., 1], w[..., 0]))

    # ------------------------------------------------------------------ model
    @property
    def model(self) -> str:
        return MODEL_OF_CURVATURE[self.K]

    def to_model(self, X: np.ndarray) -> np.ndarray:
        """(..., 3) points to (..., 2) coordinates in :attr:`model`."""
        if self.K == 0:
            return X[..., :2] / X[..., 2:3]
        return X[..., :2] / (1.0 + X[..., 2:3])

    def from_model(self, uv: np.ndarray) -> np.ndarray:
        """(..., 2) coordinates in :attr:`model` to (..., 3) points."""
        uv = np.asarray(uv, dtype=np.float64)
        q = uv[..., 0] ** 2 + uv[..., 1] ** 2
        if self.K == 0:
            return np.stack([uv[..., 0], uv[..., 1], np.ones_like(q)], axis=-1)
        den = 1.0 + self.K * q  # 1 - |z|^2 or 1 + |z|^2
        return np.stack([2 * uv[..., 0] / den, 2 * uv[..., 1] / den, (1.0 - self.K * q) / den], axis=-1)

    # ------------------------------------------------------------------ triangles
    def triangle_area(self, a: np.ndarray, b: np.ndarray, c: np.ndarray) -> np.ndarray:
        """Area (...,) of geodesic triangles with vertices (..., 3).

        Sphere: Van Oosterom–Strackee, ``tan(E/2) = |det| / (1 + a.b + b.c + c.a)``;
        hyperbolic plane: its analogue with the Minkowski form,
        ``tan(A/2) = |det| / (1 - <a,b> - <b,c> - <c,a>)``.
        """
        if self.K == 0:
            u, v = b - a, c - a
            return 0.5 * np.abs(u[..., 0] * v[..., 1] - u[..., 1] * v[..., 0])
        det = np.abs(np.einsum("...i,...i->...", a, np.cross(b, c)))
        s = -1.0 if self.K < 0 else 1.0
        return 2.0 * np.arctan2(det, 1.0 + s * (self.dot(a, b) + self.dot(b, c) + self.dot(c, a)))


def law_of_cosines_angle(K: float, a, b, c) -> np.ndarray:
    """Angle (radians) opposite side ``a`` of a triangle with sides ``a, b, c`` in curvature ``K``.

    From the law of cosines written without cancellation for small triangles:
    ``1 - cos A = 2 (sinh^2(a/2) - sinh^2((b-c)/2)) / (sinh b sinh c)`` for
    K = -1 (``sin`` for +1; ``(a-b+c)(a+b-c) / 2bc`` for 0).

    Parameters
    ----------
    K : float, -1, 0 or +1
    a, b, c : float arrays, broadcastable, intrinsic units

    Returns
    -------
    float64 array, radians in [0, pi]
    """
    a, b, c = (np.asarray(x, dtype=np.float64) for x in (a, b, c))
    with np.errstate(invalid="ignore", divide="ignore"):
        if K < 0:
            one_minus = 2.0 * (np.sinh(a / 2) ** 2 - np.sinh((b - c) / 2) ** 2) / (np.sinh(b) * np.sinh(c))
        elif K > 0:
            one_minus = 2.0 * (np.sin(a / 2) ** 2 - np.sin((b - c) / 2) ** 2) / (np.sin(b) * np.sin(c))
        else:
            one_minus = (a - b + c) * (a + b - c) / (2.0 * b * c)
    return 2.0 * np.arcsin(np.sqrt(np.clip(one_minus / 2.0, 0.0, 1.0)))
