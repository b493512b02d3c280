"""Simplify: fewer faces, still one valid closed body, deviation measured."""

from __future__ import annotations

import numpy as np
import pytest

from fabkit.meshops.distance import hausdorff, points_to_mesh
from fabkit.fab.simplify import simplify_solid
from fabkit.meshops.solidify import inspect_solid
from thicken_samples import as_pipeline, spherical_cap
from fabkit.fab.thicken.stage import thicken_surface


@pytest.fixture(scope="module")
def cap_solid():
    V, F = spherical_cap(20.0, 0.9, rings=30)
    s, e = as_pipeline(V, F)
    return thicken_surface(s, e, thickness_mm=1.6, scale_mm=1.0, rim="round")


def test_reduces_and_stays_manifold(cap_solid):
    before = cap_solid.vertices.copy()
    out = simplify_solid(cap_solid, max_faces=3000)
    np.testing.assert_array_equal(cap_solid.vertices, before)  # input untouched
    assert out.info["faces"] <= 3000 < out.info["faces_before"]
    rep = inspect_solid(out.vertices, out.faces)
    assert rep.ok and rep.genus == 0
    dev = out.info["deviation_mm"]
    assert 0 < dev < 0.5
    # The reported deviation agrees with an independent sampling.
    assert hausdorff(cap_solid.vertices, cap_solid.faces, out.vertices, out.faces, samples=5000) <= dev * 1.5 + 1e-6
    np.testing.assert_allclose(out.info["volume_mm3"], cap_solid.info["volume_mm3"], rtol=0.02)
    assert len(out.face_labels) == len(out.faces)
    # Walls re-measured on the reduced mesh: thinner by at most about the deviation.
    assert out.info["wall_min_mm"] >= 1.6 - 2 * dev - 0.1


def test_small_solid_passes_through(cap_solid):
    out = simplify_solid(cap_solid, max_faces=10**6)
    assert out.info["method"] == "none"
    np.testing.assert_array_equal(out.faces, cap_solid.faces)
    assert out.info["deviation_mm"] == 0.0


def test_broken_reduction_falls_back(cap_solid, monkeypatch):
    import fast_simplification

    real = fast_simplification.simplify

    def tearing(points, triangles, **kw):
        v, f = real(points, triangles, **kw)
        return v, f[1:]  # a hole: not closed

    monkeypatch.setattr(fast_simplification, "simplify", tearing)
    out = simplify_solid(cap_solid, max_faces=3000)
    assert out.info["method"] in ("manifold3d", "none")
    assert all(not a["ok"] for a in out.info["attempts"] if a["method"] == "fast-simplification")
    assert inspect_solid(out.vertices, out.faces).ok


def test_tolerance_first(cap_solid):
    out = simplify_solid(cap_solid, max_faces=10**6, tolerance_mm=0.05)
    assert out.info["method"] == "manifold3d"
    assert out.info["faces"] < cap_solid.info["faces"]
    assert out.info["deviation_mm"] <= 0.05 * 1.5
    assert inspect_solid(out.vertices, out.faces).ok


def test_point_to_mesh_distance_closed_form():
    # Unit square in z = 0 as two triangles; points above, beside and at a corner.
    V = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], float)
    F = np.array([[0, 1, 2], [0, 2, 3]])
    P = np.array([[0.5, 0.5, 2.0], [2.0, 0.5, 0.0], [-1.0, -1.0, 1.0]])
    np.testing.assert_allclose(points_to_mesh(P, V, F), [2.0, 1.0, np.sqrt(3.0)])


def test_faces_kept_round_a_crossing_come_back_unchanged(cap_solid):
    """The region left alone is in the output face for face; the rest is reduced; the whole stays one closed body."""
    from fabkit.fab.simplify import _fast_simplify, _faces_near

    V, F = np.asarray(cap_solid.vertices), np.asarray(cap_solid.faces)
    top = V[np.argmax(V[:, 2])]
    keep = _faces_near(V, F, top[None, :], 4.0)
    assert 10 < keep.sum() < len(F) // 4
    Vs, Fs = _fast_simplify(V, F, 3000, keep)
    assert len(Fs) < len(F) // 2

    def tri(V, F):
        return {tuple(np.round(V[f], 12).ravel()) for f in F}

    assert tri(V, F[keep]) <= tri(Vs, Fs)  # every kept face, corner for corner
    rep = inspect_solid(Vs, Fs)
    assert rep.ok and rep.bodies == 1 and rep.genus == 0
    assert rep.volume_mm3 == pytest.approx(inspect_solid(V, F).volume_mm3, rel=0.02)
