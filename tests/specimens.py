"""Known-good and known-bad prints, built with manifold3d, for trying the checks.

Each function returns ``(vertices (n, 3) float64 mm, faces (m, 3) int64)``,
the part standing on z = 0 unless its defect is floating. The checks are
tested on them, and ``fabkit check`` can be shown them:

=====================  ==========================================
specimen               what is wrong
=====================  ==========================================
:func:`box`            nothing (a closed 20 mm box)
:func:`cylinder`       nothing
:func:`open_box`       its top is missing (open edges)
:func:`overlapping`    two boxes that pass through each other
:func:`thin_wall`      a 0.3 mm wall on a base
:func:`floating_part`  a second box hovering above the first
:func:`mushroom`       a wide flat cap on a thin stem
=====================  ==========================================
"""

from __future__ import annotations

import numpy as np


def _arrays(man) -> tuple[np.ndarray, np.ndarray]:
    from fabkit.meshops import manifold as m3

    return m3.to_arrays(man, precision="float32")


def _cube(size, at=(0.0, 0.0, 0.0)):
    from fabkit.meshops import manifold as m3

    return m3.cube(size).translate(tuple(float(a) for a in at))


def box(size=(20.0, 20.0, 20.0)) -> tuple[np.ndarray, np.ndarray]:
    """A closed box with a corner at the origin, on the bed."""
    return _arrays(_cube(size))


def cylinder(radius: float = 10.0, height: float = 20.0, segments: int = 64) -> tuple[np.ndarray, np.ndarray]:
    """A closed cylinder standing on the bed around the z axis."""
    from fabkit.meshops import manifold as m3

    return _arrays(m3.cylinder(height, radius, radius, segments))


def open_box(size=(20.0, 20.0, 20.0)) -> tuple[np.ndarray, np.ndarray]:
    """A box without its top faces."""
    v, f = box(size)
    top = np.all(np.isclose(v[f][:, :, 2], size[2]), axis=1)
    return v, f[~top]


def overlapping(size: float = 20.0, shift: float = 10.0) -> tuple[np.ndarray, np.ndarray]:
    """Two closed boxes in one mesh, the second shifted by ``shift`` mm in x and y: they cross."""
    v1, f1 = box((size, size, size))
    v2, f2 = box((size, size, size))
    v2 = v2 + [shift, shift, 0.0]
    return np.concatenate([v1, v2]), np.concatenate([f1, f2 + len(v1)])


def thin_wall(wall: float = 0.3, length: float = 30.0, height: float = 20.0) -> tuple[np.ndarray, np.ndarray]:
    """A ``wall`` mm thick wall standing on a 30 x 10 x 3 mm base (one body)."""
    from fabkit.meshops import manifold as m3

    base = _cube((length, 10.0, 3.0))
    fin = _cube((length, wall, height), at=(0.0, 5.0 - wall / 2, 2.0))
    return _arrays(m3.union([base, fin]))


def floating_part(gap: float = 5.0) -> tuple[np.ndarray, np.ndarray]:
    """A 20 mm box on the bed and a 10 mm box hovering ``gap`` mm above it (two bodies)."""
    from fabkit.meshops import manifold as m3

    low = _cube((20.0, 20.0, 20.0))
    high = _cube((10.0, 10.0, 10.0), at=(5.0, 5.0, 20.0 + gap))
    return _arrays(m3.compose([low, high]))


def mushroom(stem_radius: float = 4.0, stem_height: float = 20.0, cap_radius: float = 15.0, cap_height: float = 5.0) -> tuple[np.ndarray, np.ndarray]:
    """A stem with a flat, wide cap on top: the cap's underside hangs in the air."""
    from fabkit.meshops import manifold as m3

    stem = m3.cylinder(stem_height + 0.5, stem_radius, stem_radius, 48)
    cap = m3.cylinder(cap_height, cap_radius, cap_radius, 96).translate((0.0, 0.0, stem_height))
    return _arrays(m3.union([stem, cap]))


def lifted(vertices: np.ndarray, faces: np.ndarray, dz: float = 3.0) -> tuple[np.ndarray, np.ndarray]:
    """The same mesh moved ``dz`` mm up (it no longer stands on the bed)."""
    return np.asarray(vertices) + [0.0, 0.0, dz], faces
