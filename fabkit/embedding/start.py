"""Starting positions of the embedding, in hyperbolic units.

:data:`STARTS` maps a name to ``start(mesh, rng) -> (n, 3) float64``:

* ``poincare``: the paper's start, the Poincaré disk scaled by 2 plus seeded
  noise (curvature 0 and +1: the model coordinates themselves);
* ``flat``: geodesic polar coordinates about the mesh's centre laid in the
  plane z = 0 (exact for curvature 0, nearly so for small regions);
* ``revolution``: for quotient surfaces, a surface of revolution that closes
  up: the tractricoid-like horn for ``translation_x`` periods in the
  half-plane (exact for the pseudosphere y >= 1), a tube around the axis for
  ``dilation`` periods (the band around a closed geodesic), a round cylinder
  for a Euclidean translation.
"""

from __future__ import annotations

from typing import Callable

import numpy as np

from fabkit.embedding.intrinsic import curvature_of, log_map, to_disk
from fabkit.mesh import IntrinsicMesh


def _noise(rng: np.random.Generator, n: int, sigma: float) -> np.ndarray:
    return rng.normal(0.0, sigma, size=(n, 3))


def median_edge(mesh: IntrinsicMesh) -> float:
    """Median intrinsic edge length, hyperbolic units."""
    from fabkit.mesh import EDGE

    return float(np.median(mesh.rest[mesh.spring_kind == EDGE]))


def poincare(mesh: IntrinsicMesh, rng: np.random.Generator, scale: float = 2.0, noise: float = 0.05) -> np.ndarray:
    """Model coordinates (Poincaré disk for hyperbolic models) times ``scale``, plus noise.

    ``noise`` is the standard deviation as a fraction of the median edge
    length of the scaled start.
    """
    if curvature_of(mesh.model) < 0:
        uv = to_disk(mesh.uv, mesh.model) * scale
    else:
        uv = np.array(mesh.uv, dtype=np.float64)
    x = np.column_stack([uv, np.zeros(len(uv))])
    e = mesh.edges
    h = float(np.median(np.linalg.norm(x[e[:, 0]] - x[e[:, 1]], axis=1)))
    return x + _noise(rng, len(x), noise * h)


def centre_uv(mesh: IntrinsicMesh) -> np.ndarray:
    """The model point of the vertex farthest (along edges) from the boundary, or vertex 0."""
    from fabkit.embedding.intrinsic import boundary_loops, graph_distance

    loops = boundary_loops(mesh.faces)
    if not loops:
        return mesh.uv[0]
    e = mesh.edges
    d = graph_distance(mesh.n_vertices, e, mesh.rest[mesh.spring_kind == 0], np.concatenate(loops))
    d[~np.isfinite(d)] = -1
    return mesh.uv[int(np.argmax(d))]


def flat(mesh: IntrinsicMesh, rng: np.random.Generator, centre: np.ndarray | None = None, noise: float = 0.0) -> np.ndarray:
    """Geodesic polar coordinates about ``centre`` (default :func:`centre_uv`), in the plane z = 0."""
    c = centre_uv(mesh) if centre is None else np.asarray(centre, dtype=np.float64)
    r, theta = log_map(mesh.uv, c, mesh.model)
    x = np.column_stack([r * np.cos(theta), r * np.sin(theta), np.zeros(len(r))])
    if noise:
        x += _noise(rng, len(x), noise * median_edge(mesh))
    return x


def _horn_height(y: np.ndarray, c: float) -> np.ndarray:
    """Height of the horn of radius c / y: tractrix z = arccosh(y/c) - sqrt(1 - (c/y)^2), continued
    below y = c by the (non-isometric) straight extension z = log(y / c)."""
    t = np.maximum(y / c, 1.0)
    z = np.arccosh(t) - np.sqrt(1.0 - 1.0 / t**2)
    low = y < c
    z[low] = np.log(y[low] / c)
    return z


def revolution(mesh: IntrinsicMesh, rng: np.random.Generator, noise: float = 0.01) -> np.ndarray:
    """A surface of revolution that closes up the quotient surface's period.

    Falls back to :func:`poincare` when the mesh has no period.
    """
    period = mesh.period
    if period is None:
        return poincare(mesh, rng)
    value = float(period["value"])
    u, v = mesh.uv[:, 0], mesh.uv[:, 1]
    if period["type"] == "translation_x" and mesh.model == "upper_half_plane":
        c = value / (2 * np.pi)
        angle = 2 * np.pi * u / value
        rho = c / v
        z = _horn_height(v, c)
    elif period["type"] == "translation_x" and mesh.model == "euclidean_plane":
        angle = 2 * np.pi * u / value
        rho = np.full(len(u), value / (2 * np.pi))
        z = v
    elif period["type"] == "dilation" and mesh.model == "upper_half_plane":
        length = np.log(value)
        t = np.log(np.hypot(u, v))
        s = np.arcsinh(u / v)  # signed distance from the closed geodesic (the imaginary axis)
        angle = 2 * np.pi * t / length
        a = length / (2 * np.pi)
        rho = a * np.cosh(s)
        # z' = sqrt(1 - rho'^2) where the profile can be isometric, else 0 (a flat flange).
        zs = np.linspace(0.0, float(np.abs(s).max()) + 1e-12, 2049)
        dz = np.sqrt(1.0 - np.clip(a * np.sinh(zs), 0.0, 1.0) ** 2)
        prof = np.concatenate([[0.0], np.cumsum(0.5 * (dz[1:] + dz[:-1]) * np.diff(zs))])
        z = np.sign(s) * np.interp(np.abs(s), zs, prof)
    else:
        return poincare(mesh, rng)
    x = np.column_stack([rho * np.cos(angle), rho * np.sin(angle), z])
    return x + _noise(rng, len(x), noise * median_edge(mesh))


STARTS: dict[str, Callable[[IntrinsicMesh, np.random.Generator], np.ndarray]] = {
    "poincare": poincare,
    "flat": flat,
    "revolution": revolution,
}
