"""Models of the hyperbolic plane: distances agree across models, conversions round-trip,
isometries preserve distance, the triangle inequality holds."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import fabkit.hyperbolic as hb


def random_disk_points(rng, n, rmax=0.95):
    return np.sqrt(rng.uniform(0, rmax**2, n)) * np.exp(2j * np.pi * rng.uniform(size=n))


@pytest.fixture
def pts():
    rng = np.random.default_rng(1)
    return random_disk_points(rng, 200), random_disk_points(rng, 200)


def test_distance_agrees_across_models(pts):
    z, w = pts
    d = hb.poincare_distance(z, w)
    np.testing.assert_allclose(hb.halfplane_distance(hb.poincare_to_halfplane(z), hb.poincare_to_halfplane(w)), d, rtol=1e-12)
    np.testing.assert_allclose(hb.hyperboloid_distance(hb.poincare_to_hyperboloid(z), hb.poincare_to_hyperboloid(w)), d, rtol=1e-9)
    np.testing.assert_allclose(hb.klein_distance(hb.poincare_to_klein(z), hb.poincare_to_klein(w)), d, rtol=1e-10)
    # the arccosh closed form of the field notes
    ref = np.arccosh(1 + 2 * np.abs(z - w) ** 2 / ((1 - np.abs(z) ** 2) * (1 - np.abs(w) ** 2)))
    np.testing.assert_allclose(d, ref, rtol=1e-9)


def test_distance_from_origin_closed_form():
    r = np.linspace(0.0, 12.0, 50)
    np.testing.assert_allclose(hb.poincare_distance(0j, np.tanh(r / 2) + 0j), r, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(hb.halfplane_distance(1j, 1j * np.exp(r)), r, rtol=1e-12, atol=1e-15)


def test_tiny_distances_keep_relative_precision():
    z = 0.3 + 0.4j
    for eps in (1e-6, 1e-9, 1e-12):
        w = np.complex128(z + eps)
        d = hb.poincare_distance(np.complex128(z), w)
        np.testing.assert_allclose(d, 2 * abs(w - z) / (1 - abs(z) ** 2), rtol=1e-6)
        # hyperboloid coordinates carry absolute rounding ~1e-16, so ~1e-9 apart is the limit
        if eps >= 1e-9:
            p = hb.poincare_to_hyperboloid(np.complex128(z))
            q = hb.poincare_to_hyperboloid(w)
            np.testing.assert_allclose(hb.hyperboloid_distance(p, q), d, rtol=1e-5)


def test_near_the_rim():
    # points at distance 16 and 17 from the centre, on one ray, are 1 apart (1 - |z| ~ 2e-7)
    z, w = np.tanh(8.0) + 0j, np.tanh(8.5) + 0j
    np.testing.assert_allclose(hb.poincare_distance(z, w), 1.0, rtol=1e-6)


def test_pairs_and_complex_forms_agree(pts):
    z, w = pts
    zp = np.stack([z.real, z.imag], -1)
    wp = np.stack([w.real, w.imag], -1)
    np.testing.assert_allclose(hb.poincare_distance(zp, wp), hb.poincare_distance(z, w))
    out = hb.poincare_to_halfplane(zp)
    assert out.shape == zp.shape and out.dtype == np.float64


def test_round_trips(pts):
    z, _ = pts
    np.testing.assert_allclose(hb.halfplane_to_poincare(hb.poincare_to_halfplane(z)), z, atol=1e-12)
    np.testing.assert_allclose(hb.klein_to_poincare(hb.poincare_to_klein(z)), z, atol=1e-12)
    np.testing.assert_allclose(hb.hyperboloid_to_poincare(hb.poincare_to_hyperboloid(z)), z, atol=1e-12)
    p = hb.poincare_to_hyperboloid(z)
    np.testing.assert_allclose(hb.minkowski_dot(p, p), -1.0, rtol=1e-9)
    assert np.all(hb.poincare_to_halfplane(z).imag > 0)


def test_isometries_preserve_distance(pts):
    z, w = pts
    rng = np.random.default_rng(7)
    d = hb.poincare_distance(z, w)
    for _ in range(5):
        f = hb.random_disk_isometry(rng)
        np.testing.assert_allclose(hb.poincare_distance(f(z), f(w)), d, rtol=1e-8)
        assert np.all(np.abs(f(z)) < 1)
    zh, wh = hb.poincare_to_halfplane(z), hb.poincare_to_halfplane(w)
    for f in (hb.random_halfplane_isometry(rng), hb.halfplane_dilation(3.7), hb.halfplane_translation(-2.0), hb.halfplane_isometry(2, 1, 1, 1)):
        np.testing.assert_allclose(hb.halfplane_distance(f(zh), f(wh)), d, rtol=1e-8)


def test_mobius_algebra():
    rng = np.random.default_rng(3)
    f, g = hb.random_disk_isometry(rng), hb.random_disk_isometry(rng)
    z = random_disk_points(rng, 10)
    np.testing.assert_allclose((f @ g)(z), f(g(z)), atol=1e-12)
    np.testing.assert_allclose(f.inverse()(f(z)), z, atol=1e-12)
    a = 0.3 - 0.5j
    np.testing.assert_allclose(hb.disk_isometry(a, 0.7)(a), 0, atol=1e-14)
    np.testing.assert_allclose(hb.CAYLEY(1j), 0, atol=1e-15)
    with pytest.raises(ValueError):
        hb.halfplane_isometry(1, 2, 3, 4)  # det < 0


@settings(max_examples=60, deadline=None)
@given(st.lists(st.tuples(st.floats(0, 0.97), st.floats(0, 2 * np.pi)), min_size=3, max_size=3))
def test_triangle_inequality(points):
    a, b, c = (r * np.exp(1j * t) for r, t in points)
    d = hb.poincare_distance
    assert d(a, c) <= d(a, b) + d(b, c) + 1e-9 * (1 + d(a, c))


def test_distance_dispatcher():
    a, b = np.array([0.1 + 0.2j]), np.array([-0.3 + 0.1j])
    np.testing.assert_allclose(hb.distance("poincare_disk", a, b), hb.poincare_distance(a, b))
    np.testing.assert_allclose(hb.distance("euclidean_plane", a, b, curvature=0), np.abs(a - b))
    # stereographic from the pole opposite 0: 0 and 1 are a quarter of a great circle apart
    np.testing.assert_allclose(hb.distance("sphere_stereographic", 0j, 1 + 0j, curvature=1), np.pi / 2)
    np.testing.assert_allclose(hb.distance("sphere_stereographic", 0j, np.tan(1.2) + 0j, curvature=1), 2.4)
    with pytest.raises(ValueError, match="curvature"):
        hb.distance("poincare_disk", a, b, curvature=0)
    with pytest.raises(ValueError, match="unknown model"):
        hb.distance("klein", a, b)


def test_sphere_distance_matches_chord():
    rng = np.random.default_rng(5)
    z = rng.normal(size=20) + 1j * rng.normal(size=20)
    w = rng.normal(size=20) + 1j * rng.normal(size=20)
    p, q = hb.stereographic_to_sphere(z), hb.stereographic_to_sphere(w)
    np.testing.assert_allclose(hb.distance("sphere_stereographic", z, w, 1), np.arccos(np.clip((p * q).sum(-1), -1, 1)), atol=1e-7)


def test_quotient_distance():
    P = {"type": "translation_x", "value": 2 * np.pi}
    a, b = 0.01 + 1j, 2 * np.pi - 0.01 + 1j
    np.testing.assert_allclose(hb.quotient_distance("upper_half_plane", a, b, P), hb.halfplane_distance(a, b - 2 * np.pi))
    D = {"type": "dilation", "value": np.e**3}
    a, b = 1j * 1.01, 1j * np.e**3 / 1.01
    np.testing.assert_allclose(hb.quotient_distance("upper_half_plane", a, b, D), 2 * np.log(1.01), rtol=1e-12)
