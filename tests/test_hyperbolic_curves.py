"""Curves and areas against closed forms: disk area, circle length, hypercycle length,
horocycle length, triangle areas by the angle defect."""

import numpy as np
import pytest

import fabkit.hyperbolic as hb


@pytest.mark.parametrize("r", [0.5, 1.0, 2.0, 4.0])
def test_circle_length_by_polyline(r):
    theta = np.linspace(0, 2 * np.pi, 20001)[:-1]
    length = hb.polyline_length(hb.circle_points(r, theta, centre=0.2 - 0.3j), closed=True)
    np.testing.assert_allclose(length, 2 * np.pi * np.sinh(r), rtol=1e-5)  # chord error ~ (l coth r)^2 / 24
    np.testing.assert_allclose(hb.circle_length(r), 2 * np.pi * np.sinh(r))


def test_circle_points_at_radius():
    c = 0.4 + 0.1j
    z = hb.circle_points(1.7, np.linspace(0, 6, 13), centre=c)
    np.testing.assert_allclose(hb.poincare_distance(c, z), 1.7, rtol=1e-12)


@pytest.mark.parametrize("r", [0.3, 1.0, 3.0])
def test_disk_area_by_integration(r):
    # area element of the disk model: 4 / (1 - |z|^2)^2 dA, integrated over rho in [0, tanh(r/2)]
    rho = np.linspace(0, np.tanh(r / 2), 200001)
    f = 2 * np.pi * rho * 4 / (1 - rho**2) ** 2
    area = np.sum(0.5 * (f[1:] + f[:-1]) * np.diff(rho))
    np.testing.assert_allclose(area, 2 * np.pi * (np.cosh(r) - 1), rtol=1e-8)
    np.testing.assert_allclose(hb.disk_area(r), 2 * np.pi * (np.cosh(r) - 1), rtol=1e-12)


def test_disk_area_other_curvatures():
    np.testing.assert_allclose(hb.disk_area(2.0, 0), 4 * np.pi)
    np.testing.assert_allclose(hb.disk_area(np.pi / 2, 1), 2 * np.pi)  # hemisphere
    np.testing.assert_allclose(hb.circle_length(np.pi / 2, 1), 2 * np.pi)


@pytest.mark.parametrize("d", [0.0, 0.5, 1.5, 3.0])
def test_hypercycle_length(d):
    L = 2.5
    s = np.linspace(-L / 2, L / 2, 20001)
    for model in ("poincare_disk", "upper_half_plane"):
        length = hb.polyline_length(hb.hypercycle_points(s, d, model), model)
        np.testing.assert_allclose(length, L * np.cosh(d), rtol=1e-7)


def test_fermi_coordinates_are_distances():
    s, r = np.array([-1.0, 0.0, 2.0]), np.array([0.7, -1.2, 2.5])
    z = hb.fermi_to_poincare(s, r)
    foot = hb.fermi_to_poincare(s, 0 * r)
    np.testing.assert_allclose(hb.poincare_distance(z, foot), np.abs(r), rtol=1e-12)
    np.testing.assert_allclose(hb.poincare_distance(foot, 0j), np.abs(s), rtol=1e-12)
    h = hb.fermi_to_halfplane(s, r)
    np.testing.assert_allclose(hb.halfplane_distance(h, 1j * np.exp(s)), np.abs(r), rtol=1e-12)
    s2, r2 = hb.halfplane_to_fermi(h)
    np.testing.assert_allclose(s2, s, atol=1e-12)
    np.testing.assert_allclose(r2, r, atol=1e-12)


def test_geodesic_point():
    rng = np.random.default_rng(2)
    z = 0.5 * (rng.uniform(-1, 1, 10) + 1j * rng.uniform(-1, 1, 10))
    w = 0.5 * (rng.uniform(-1, 1, 10) + 1j * rng.uniform(-1, 1, 10))
    d = hb.poincare_distance(z, w)
    np.testing.assert_allclose(hb.geodesic_point(z, w, d), w, atol=1e-12)
    m = hb.geodesic_point(z, w, 0.3 * d)
    np.testing.assert_allclose(hb.poincare_distance(z, m) + hb.poincare_distance(m, w), d, rtol=1e-10)


def test_horocycle_length():
    x = np.linspace(0, 2 * np.pi, 10001)
    for y in (0.5, 1.0, 4.0):
        np.testing.assert_allclose(hb.polyline_length(hb.horocycle_points(x, y), "upper_half_plane"), 2 * np.pi / y, rtol=1e-6)
        np.testing.assert_allclose(
            hb.polyline_length(hb.horocycle_points(x, y, "poincare_disk")), 2 * np.pi / y, rtol=1e-6
        )


def _angle_defect(a, b, c):
    x, y, w = hb.poincare_distance(b, c), hb.poincare_distance(c, a), hb.poincare_distance(a, b)

    def ang(opp, s1, s2):
        return np.arccos((np.cosh(s1) * np.cosh(s2) - np.cosh(opp)) / (np.sinh(s1) * np.sinh(s2)))

    return np.pi - ang(x, y, w) - ang(y, w, x) - ang(w, x, y)


def test_triangle_area_is_angle_defect():
    rng = np.random.default_rng(4)
    a, b, c = (0.8 * np.sqrt(rng.uniform(size=50)) * np.exp(2j * np.pi * rng.uniform(size=50)) for _ in range(3))
    area = hb.triangle_area("poincare_disk", a, b, c)
    np.testing.assert_allclose(area, _angle_defect(a, b, c), rtol=1e-8, atol=1e-12)
    f = hb.random_disk_isometry(rng)
    np.testing.assert_allclose(hb.triangle_area("poincare_disk", f(a), f(b), f(c)), area, rtol=1e-8, atol=1e-12)
    h = [hb.poincare_to_halfplane(t) for t in (a, b, c)]
    np.testing.assert_allclose(hb.triangle_area("upper_half_plane", *h), area, rtol=1e-8, atol=1e-12)


def test_triangle_area_known_triangles():
    # a large equilateral triangle (vertices 8 from the centre): its area approaches pi
    t = np.exp(2j * np.pi * np.arange(3) / 3) * np.tanh(4.0)
    area = hb.triangle_area("poincare_disk", *t)
    np.testing.assert_allclose(area, hb.equilateral_triangle_area(hb.poincare_distance(t[0], t[1])), rtol=1e-9)
    assert np.pi - 0.01 < area < np.pi
    # octant of the unit sphere: area pi/2 (vertices 0, 1, i in stereographic coordinates)
    np.testing.assert_allclose(hb.triangle_area("sphere_stereographic", 0j, 1 + 0j, 1j, curvature=1), np.pi / 2)
    np.testing.assert_allclose(hb.equilateral_triangle_area(np.pi / 2, 1), np.pi / 2)
    np.testing.assert_allclose(hb.triangle_area("euclidean_plane", 0j, 2 + 0j, 1j, curvature=0), 1.0)
    np.testing.assert_allclose(hb.equilateral_triangle_area(2.0, 0), np.sqrt(3))


def test_equilateral_area_matches_vertices():
    e = 0.37
    # equilateral triangle about 0: circumradius R with side e
    R = np.arcsinh(np.sinh(e / 2) / np.sin(np.pi / 3))
    v = hb.circle_points(R, 2 * np.pi * np.arange(3) / 3)
    np.testing.assert_allclose(hb.poincare_distance(v[0], v[1]), e, rtol=1e-12)
    np.testing.assert_allclose(hb.triangle_area("poincare_disk", *v), hb.equilateral_triangle_area(e), rtol=1e-10)


def test_band_areas():
    # band about a geodesic: integrate cosh r dr ds over |r| <= w
    L, w = 3.0, 1.2
    np.testing.assert_allclose(hb.band_area(L, w), L * 2 * np.sinh(w))
    np.testing.assert_allclose(hb.horocyclic_band_area(2 * np.pi, 1.0, np.inf), 2 * np.pi)


def test_triangle_area_far_out_in_the_half_plane():
    # the same small triangle moved by dilations of e^{+-35}: the area does not change
    tri = np.array([1j, 0.05 + 1.02j, -0.01 + 1.06j])
    ref = hb.triangle_area("upper_half_plane", *tri)
    for lam in (np.exp(35.0), np.exp(-35.0)):
        np.testing.assert_allclose(hb.triangle_area("upper_half_plane", *(lam * tri + 3.0 * lam)), ref, rtol=1e-9)


def test_fermi_disk_is_the_reflected_cayley_image():
    s, r = np.array([-1.3, 0.2, 2.0]), np.array([0.4, -0.9, 1.1])
    np.testing.assert_allclose(hb.fermi_to_poincare(s, r), np.conj(hb.halfplane_to_poincare(hb.fermi_to_halfplane(s, r))), atol=1e-14)


def test_geodesic_arc_is_a_geodesic():
    z, w = 0.6 + 0.1j, -0.2 - 0.7j
    pts = hb.geodesic_arc(z, w, 101)
    assert pts[0] == z and pts[-1] == w
    steps = hb.poincare_distance(pts[:-1], pts[1:])
    np.testing.assert_allclose(steps, hb.poincare_distance(np.complex128(z), np.complex128(w)) / 100, rtol=1e-9)
    # on the circle orthogonal to the unit circle: in the Klein model the arc is a straight chord
    k = hb.poincare_to_klein(pts)
    cross = ((k[1:] - k[0]) * np.conj(k[-1] - k[0])).imag
    np.testing.assert_allclose(cross, 0, atol=1e-12)


def test_hypercycle_about_any_geodesic():
    z, w = 0.3 - 0.2j, -0.1 + 0.6j
    f = hb.geodesic_frame(z, w)
    d = float(hb.poincare_distance(np.complex128(z), np.complex128(w)))
    np.testing.assert_allclose(f(np.complex128(0)), z, atol=1e-14)
    np.testing.assert_allclose(f(np.complex128(np.tanh(d / 2))), w, atol=1e-12)
    # the hypercycle at distance 0.7 over the segment z-w: length d cosh 0.7, every point 0.7 from the geodesic
    s = np.linspace(0, d, 20001)
    h = f(hb.fermi_to_poincare(s, 0.7))
    np.testing.assert_allclose(hb.polyline_length(h), d * np.cosh(0.7), rtol=1e-7)
    feet = f(hb.fermi_to_poincare(s, 0.0))
    np.testing.assert_allclose(hb.poincare_distance(h, feet), 0.7, rtol=1e-10)


@pytest.mark.parametrize("curvature", [-1, 1])
@pytest.mark.parametrize("edge", [1e-3, 1e-5, 1e-8, 1e-12, 1e-150])
def test_a_small_equilateral_triangle_has_the_euclidean_area(curvature, edge):
    """Area sqrt(3)/4 e^2 (1 - K e^2 / 8 ...): the direct form pi - 3 alpha cancelled to 0 or below e = 1e-8."""
    area = float(hb.equilateral_triangle_area(edge, curvature))
    np.testing.assert_allclose(area, np.sqrt(3) / 4 * edge**2 * (1 + curvature * edge**2 / 8), rtol=1e-9)


@pytest.mark.parametrize("curvature", [-1, 0, 1])
def test_the_face_budget_refuses_a_tiny_edge_length_in_every_curvature(tmp_path, curvature):
    from fabkit.errors import RecipeError
    from fabkit.recipe import load_recipe

    path = tmp_path / "r.yaml"
    path.write_text(f"surface: {{kind: disk, radius: 1.0, curvature: {curvature}}}\n")
    for edge in ("1.0e-8", "1.0e-150", "1.0e-300"):
        with pytest.raises(RecipeError, match="surface.edge_length") as info:
            load_recipe(path, [f"surface.edge_length={edge}"])
        line = str(info.value)
        assert len(line) < 250, line  # a count of 300 digits is written 7.8e+300
