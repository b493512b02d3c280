"""Orientation: rotations, overhang/contact figures against closed forms, auto-orientation."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from fabkit.fab.support.orient import (
    auto_orientation,
    candidate_directions,
    euler_deg_from_rotation,
    figures,
    fibonacci_directions,
    flat_directions,
    rotation_down_to,
    rotation_from_euler_deg,
    score_directions,
)


def _mesh(man):
    from fabkit.meshops import manifold as m3

    return m3.to_arrays(man, precision="float32")


angles = st.tuples(*[st.floats(-179, 179, allow_nan=False)] * 3)


@settings(max_examples=40, deadline=None)
@given(angles)
def test_euler_rotation_is_proper_and_inverts(a):
    R = rotation_from_euler_deg(a)
    np.testing.assert_allclose(R @ R.T, np.eye(3), atol=1e-12)
    assert np.linalg.det(R) == pytest.approx(1.0)
    np.testing.assert_allclose(rotation_from_euler_deg(euler_deg_from_rotation(R)), R, atol=1e-9)


def test_euler_axes_and_order():
    np.testing.assert_allclose(rotation_from_euler_deg([0, 0, 90]) @ [1, 0, 0], [0, 1, 0], atol=1e-12)
    np.testing.assert_allclose(rotation_from_euler_deg([90, 0, 0]) @ [0, 1, 0], [0, 0, 1], atol=1e-12)
    # x first, then z: the y axis goes to z (rx), which z leaves alone
    np.testing.assert_allclose(rotation_from_euler_deg([90, 0, 90]) @ [0, 1, 0], [0, 0, 1], atol=1e-12)


@settings(max_examples=40, deadline=None)
@given(st.tuples(*[st.floats(-1, 1, allow_nan=False)] * 3).filter(lambda v: np.linalg.norm(v) > 1e-3))
def test_rotation_down_to_sends_the_direction_down(v):
    v = np.asarray(v)
    R = rotation_down_to(v)
    np.testing.assert_allclose(R @ (v / np.linalg.norm(v)), [0, 0, -1], atol=1e-9)
    np.testing.assert_allclose(R @ R.T, np.eye(3), atol=1e-12)
    assert np.linalg.det(R) == pytest.approx(1.0)


def test_fibonacci_directions_are_unit_and_spread():
    D = fibonacci_directions(200)
    np.testing.assert_allclose(np.linalg.norm(D, axis=1), 1.0)
    np.testing.assert_allclose(D.mean(axis=0), 0.0, atol=0.02)


def test_cube_figures():
    from fabkit.meshops import manifold as m3

    V, F = _mesh(m3.cube((10, 20, 30)))
    f = figures(V, F, 45.0)
    assert f.overhang_area_mm2 == pytest.approx(0.0)
    assert f.contact_area_mm2 == pytest.approx(200.0)
    # stood on an edge (45 degrees about x): no contact; with a 30 degree limit the two
    # lower faces (10 x 20 and 10 x 30) lean 45 degrees from the vertical and overhang
    R = rotation_from_euler_deg([45, 0, 0])
    f = figures(V @ R.T, F, 30.0)
    assert f.contact_area_mm2 == pytest.approx(0.0)
    assert f.overhang_area_mm2 == pytest.approx(200.0 + 300.0)
    # with the 60 degree limit nothing overhangs
    assert figures(V @ R.T, F, 60.0).overhang_area_mm2 == pytest.approx(0.0)


def test_overhang_of_a_mushroom_is_the_cap_annulus():
    from fabkit.meshops import manifold as m3

    n = 64
    cap = m3.cylinder(4, 15, 15, n).translate((0, 0, 12))
    stem = m3.cylinder(13, 4, 4, n)
    V, F = _mesh(cap + stem)
    polygon = 0.5 * n * np.sin(2 * np.pi / n)  # area of the unit n-gon
    f = figures(V, F, 45.0)
    assert f.overhang_area_mm2 == pytest.approx(polygon * (15**2 - 4**2), rel=1e-6)
    assert f.contact_area_mm2 == pytest.approx(polygon * 4**2, rel=1e-6)


def test_scores_match_figures_for_each_direction():
    from fabkit.meshops import manifold as m3

    V, F = _mesh(m3.cube((10, 20, 30)) + m3.sphere(6, 24).translate((5, 10, 30)))
    D = candidate_directions(V, n_sphere=20)
    over, cont, _ = score_directions(V, F, D, 45.0)
    for k in range(0, len(D), 7):
        f = figures(V @ rotation_down_to(D[k]).T, F, 45.0)
        assert over[k] == pytest.approx(f.overhang_area_mm2, rel=1e-9, abs=1e-9)
        assert cont[k] == pytest.approx(f.contact_area_mm2, rel=1e-9, abs=1e-9)


def test_auto_turns_a_mushroom_onto_its_cap():
    from fabkit.meshops import manifold as m3

    cap = m3.cylinder(4, 15, 15, 48).translate((0, 0, 12))
    stem = m3.cylinder(13, 4, 4, 32)
    # tilt it so that no candidate is the identity by luck
    man = (cap + stem).rotate((20, -35, 10))
    V, F = _mesh(man)
    R = auto_orientation(V, F, 45.0)
    up = rotation_from_euler_deg([20, -35, 10]) @ [0, 0, 1]  # the stem's direction
    np.testing.assert_allclose(R @ up, [0, 0, -1], atol=1e-6)
    f = figures(V @ R.T, F, 45.0)
    assert f.overhang_area_mm2 == pytest.approx(0.0, abs=1e-6)


def test_auto_lays_a_half_cylinder_on_its_flat_face():
    from fabkit.meshops import manifold as m3

    cyl = m3.cylinder(40, 10, 10, 64).rotate((0, 90, 0))  # axis along x
    half = cyl ^ m3.cube((100, 100, 100)).translate((-50, -50, 0))  # flat face at z = 0, round side up
    V, F = _mesh(half.rotate((180, 0, 0)))  # now flat side up, resting on the curve
    R = auto_orientation(V, F, 45.0)
    np.testing.assert_allclose(R @ [0, 0, 1], [0, 0, -1], atol=1e-6)


def test_auto_leaves_a_well_standing_model_alone():
    from fabkit.meshops import manifold as m3

    V, F = _mesh(m3.cube((10, 10, 10)))
    np.testing.assert_allclose(auto_orientation(V, F, 45.0), np.eye(3))


def test_flat_directions_lie_along_the_thinnest_width():
    from fabkit.meshops import manifold as m3

    slab = m3.cube((40, 30, 3), True).rotate((30, 20, 0))
    V, F = _mesh(slab)
    D = flat_directions(V)
    n = rotation_from_euler_deg([30, 20, 0]) @ [0, 0, 1]  # the slab's thin axis
    np.testing.assert_allclose(np.abs(D @ n), 1.0, atol=1e-6)
    np.testing.assert_allclose(D[0], -D[1])
