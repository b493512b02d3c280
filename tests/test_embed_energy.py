"""Analytic gradients of every embedding energy term against central finite differences."""

from __future__ import annotations

import numpy as np
import pytest

from fabkit.embedding import intrinsic, quality
from fabkit.embedding.energy import Energy, Floor, Gravity, Hinge, Rising, Springs, Steepness, face_areas, vertex_areas
from fabkit.embedding.repulsion import BarrierRepulsion, CoulombRepulsion, CutoffRepulsion
from fabkit.surfaces import disk, generate


@pytest.fixture(scope="module")
def mesh():
    return generate(disk.Section(radius=0.6, edge_length=0.15))


def _config(mesh, seed=3):
    """A crumpled configuration: the Poincaré disk, squeezed so far parts come close, plus noise."""
    rng = np.random.default_rng(seed)
    uv = mesh.uv * 1.5
    x = np.column_stack([uv, 0.2 * np.sin(6 * uv[:, 0])])
    return x + rng.normal(0, 0.02, x.shape)


def _pair_distance(mesh):
    return lambda a, b: intrinsic.distance(mesh.uv[a], mesh.uv[b], mesh.model, mesh.period)


def _terms(mesh):
    fa, fb = quality.interior_edges(mesh.faces)
    pd = _pair_distance(mesh)
    sides = np.column_stack([pd(mesh.faces[:, 1], mesh.faces[:, 2]), pd(mesh.faces[:, 2], mesh.faces[:, 0]), pd(mesh.faces[:, 0], mesh.faces[:, 1])])
    return {
        "springs": Springs(mesh.springs[:, 0], mesh.springs[:, 1], mesh.rest, 1.0 / mesh.rest**2),
        "hinge": Hinge(mesh.faces, fa, fb, 0.3),
        "hinge_regularised": Hinge(mesh.faces, fa, fb, 0.3, eps=0.01),
        "gravity": Gravity(2.0 * vertex_areas(mesh.n_vertices, mesh.faces, sides, -1.0)),
        "floor": Floor(z0=0.05, weight=7.0),
        "repulsion_cutoff": CutoffRepulsion(0.12, 0.2, 1.0, pd),
        "repulsion_coulomb": CoulombRepulsion(0.12, 0.2, 1.0, pd),
        # its floors set at a gentler start, so that the crumpled configuration lies within the band, above them
        "repulsion_barrier": BarrierRepulsion(0.08, 0.2, 1.0, pd, 1.3 * _config(mesh)),
        "steepness": Steepness(mesh.faces, face_areas(sides, -1.0), np.sin(np.radians(40.0)), -0.3, 0.4, 5.0, eps=1e-3),
        "steepness_everywhere": Steepness(mesh.faces, face_areas(sides, -1.0), np.sin(np.radians(30.0)), 0.0, 0.0, 5.0),
        "rising": Rising(mesh.edges[:, 0], mesh.edges[:, 1], np.full(len(mesh.edges), 0.02), np.full(len(mesh.edges), 3.0)),
    }


@pytest.mark.parametrize(
    "name",
    [
        "springs", "hinge", "hinge_regularised", "gravity", "floor", "repulsion_cutoff", "repulsion_coulomb",
        "repulsion_barrier", "steepness", "steepness_everywhere", "rising",
    ],
)
def test_gradient_matches_finite_differences(mesh, name):
    term = _terms(mesh)[name]
    x = _config(mesh)
    e0, g = term.value_grad(x)
    assert e0 != 0.0, "the configuration must exercise the term"
    rng = np.random.default_rng(7)
    eps = 1e-6
    for _ in range(3):
        d = rng.normal(size=x.shape)
        fd = (term.value_grad(x + eps * d)[0] - term.value_grad(x - eps * d)[0]) / (2 * eps)
        np.testing.assert_allclose(np.sum(g * d), fd, rtol=1e-5, atol=1e-8)
    # and per coordinate for a few vertices
    for i in rng.choice(len(x), 4, replace=False):
        for c in range(3):
            dx = np.zeros_like(x)
            dx[i, c] = eps
            fd = (term.value_grad(x + dx)[0] - term.value_grad(x - dx)[0]) / (2 * eps)
            np.testing.assert_allclose(g[i, c], fd, rtol=1e-4, atol=1e-7)


def test_sum_of_terms_is_the_sum(mesh):
    terms = _terms(mesh)
    x = _config(mesh)
    total, grad = Energy(list(terms.values())).value_grad(x)
    np.testing.assert_allclose(total, sum(t.value_grad(x)[0] for t in terms.values()))
    np.testing.assert_allclose(grad, sum(t.value_grad(x)[1] for t in terms.values()))


@pytest.mark.parametrize("scale", [1.0, 0.3])
def test_the_value_alone_is_value_grads_value_to_the_bit(mesh, scale):
    """The line search's trials take :meth:`Energy.value` and the accepted point ``value_grad``: the two must give
    the same number, or an accepted trial's energy would not be the one L-BFGS goes on from (at 0.3 the crumpled
    sheet is squeezed through the barrier's floors: infinite both ways)."""
    terms = _terms(mesh)
    x = scale * _config(mesh)
    for name, term in terms.items():
        assert Energy([term]).value(x) == term.value_grad(x)[0], name
    both = Energy(list(terms.values()))
    assert both.value(x) == both.value_grad(x)[0]
    assert scale == 1.0 or both.value(x) == float("inf")


def test_springs_vanish_at_rest_lengths(mesh):
    """A spring energy at the exact lengths is zero (use a flat Euclidean patch, which is exactly isometric)."""
    flat = generate(disk.Section(radius=1.0, curvature=0, edge_length=0.2))
    x = np.column_stack([flat.uv, np.zeros(flat.n_vertices)])
    e, g = Springs(flat.springs[:, 0], flat.springs[:, 1], flat.rest, np.ones(len(flat.rest))).value_grad(x)
    assert e < 1e-20
    assert np.abs(g).max() < 1e-9


def test_vertex_areas_sum_to_exact_area():
    for curvature, radius in ((-1, 1.5), (0, 1.0), (1, 1.0)):
        m = generate(disk.Section(radius=radius, curvature=curvature, edge_length=0.1))
        pd = _pair_distance(m)
        f = m.faces
        sides = np.column_stack([pd(f[:, 1], f[:, 2]), pd(f[:, 2], f[:, 0]), pd(f[:, 0], f[:, 1])])
        exact = {-1: 2 * np.pi * (np.cosh(radius) - 1), 0: np.pi * radius**2, 1: 2 * np.pi * (1 - np.cos(radius))}[curvature]
        # geodesic triangles inscribed in the disk fall short of it by the thin boundary segments
        np.testing.assert_allclose(vertex_areas(m.n_vertices, f, sides, float(curvature)).sum(), exact, rtol=0.01)


def test_cutoff_repulsion_is_zero_beyond_cutoff_and_skips_near_pairs(mesh):
    pd = _pair_distance(mesh)
    x = np.column_stack([mesh.uv * 10, np.zeros(mesh.n_vertices)])  # everything far apart in R^3
    rep = CutoffRepulsion(0.1, 0.3, 1.0, pd)
    assert rep.value_grad(x)[0] == 0.0
    # squash everything to a point: only pairs at least `exclusion` apart on the surface repel
    y = x * 1e-6
    pairs = rep.pairs(y)
    assert len(pairs) > 0
    assert np.all(pd(pairs[:, 0], pairs[:, 1]) >= 0.3)


def test_lbfgs_stops_on_a_plateau_instead_of_running_to_the_limit():
    """Six points at unit distance from each other do not fit in R^3: the residual levels off."""
    import itertools

    from fabkit.embedding.solvers import Stop, lbfgs

    pairs = np.array(list(itertools.combinations(range(6), 2)))
    rest = np.ones(len(pairs))
    energy = Energy([Springs(pairs[:, 0], pairs[:, 1], rest, np.ones(len(rest)))])
    x0 = np.random.default_rng(0).normal(size=(6, 3))
    res = lbfgs(energy, x0, np.arange(6), Stop(pairs, rest, 1e-3, 2e-2, 100_000, plateau=200))
    assert res.stop_reason == "stalled"
    assert res.iterations < 1000
    assert res.rms > 0.1  # the lengths really cannot be met


def _pendulum():
    """A bob of weight 0.5 on a spring (rest 1, stiffness 100) from a pin at the origin, started level at rest length."""
    energy = Energy([Springs(np.array([0]), np.array([1]), np.array([1.0]), np.array([100.0])), Gravity(np.array([0.0, 0.5]))])
    x0 = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0]])
    return energy, x0


@pytest.mark.parametrize("precondition", ["none", "laplacian", "hessian"])
def test_settling_hangs_the_pendulum_where_the_residual_alone_stops_at_once(precondition):
    """Closed form: the bob hangs straight down, the spring stretched by weight / stiffness = 0.005.

    The start already meets the length tolerance, so a solve that stops on the
    residual alone never moves; settling goes on to the energy's minimum.
    """
    from fabkit.embedding.solvers import Stop, lbfgs

    energy, x0 = _pendulum()
    edges, rest = np.array([[0, 1]]), np.array([1.0])
    early = lbfgs(energy, x0, np.array([1]), Stop(edges, rest, 1e-2, 2e-2, 10_000))
    assert early.iterations == 0 and early.stop_reason == "converged"
    np.testing.assert_array_equal(early.x, x0)
    stop = Stop(edges, rest, 1e-2, 2e-2, 10_000, settle=True, settle_rtol=1e-12)
    res = lbfgs(energy, x0, np.array([1]), stop, precondition=precondition)
    assert res.stop_reason == "converged" and res.iterations > 0
    np.testing.assert_allclose(res.x[1], [0.0, 0.0, -1.005], atol=1e-6)
    np.testing.assert_array_equal(res.x[0], x0[0])  # the pin stays


def test_spring_laplacian_solver_inverts_the_stiffness_laplacian(mesh):
    from fabkit.embedding.solvers import spring_laplacian_solver

    k = 1.0 / mesh.rest**2
    energy = Energy([Springs(mesh.springs[:, 0], mesh.springs[:, 1], mesh.rest, k), Gravity(np.ones(mesh.n_vertices))])
    n = mesh.n_vertices
    free = np.arange(1, n)  # vertex 0 held
    L = np.zeros((n, n))
    np.add.at(L, (mesh.springs[:, 0], mesh.springs[:, 0]), k)
    np.add.at(L, (mesh.springs[:, 1], mesh.springs[:, 1]), k)
    np.add.at(L, (mesh.springs[:, 0], mesh.springs[:, 1]), -k)
    np.add.at(L, (mesh.springs[:, 1], mesh.springs[:, 0]), -k)
    L = L[np.ix_(free, free)] + 1e-6 * np.mean(np.diag(L[np.ix_(free, free)])) * np.eye(n - 1)
    q = np.random.default_rng(1).normal(size=(n - 1, 3))
    z = spring_laplacian_solver(energy, n, free)(q.ravel()).reshape(-1, 3)
    np.testing.assert_allclose(L @ z, q, rtol=1e-8, atol=1e-8)


def _dense(blocks, n):
    H = np.zeros((3 * n, 3 * n))
    for r, c, b in blocks:
        for i, j, blk in zip(r, c, b):
            H[3 * i : 3 * i + 3, 3 * j : 3 * j + 3] += blk
    return H


def _fd_hessian(term, x, h=1e-6):
    n = len(x)
    H = np.zeros((3 * n, 3 * n))
    for k in range(3 * n):
        d = np.zeros(3 * n)
        d[k] = h
        H[:, k] = (term.value_grad((x.ravel() + d).reshape(n, 3))[1] - term.value_grad((x.ravel() - d).reshape(n, 3))[1]).ravel() / (2 * h)
    return H


def test_hessian_blocks_match_finite_differences_where_nothing_is_projected_away():
    """Stretched springs, a floor below which a vertex sits, a barrier pair inside its band: their Hessians are convex
    there, so the projected blocks are the exact Hessian."""
    from fabkit.embedding.energy import Floor
    from fabkit.embedding.repulsion import BarrierRepulsion

    rng = np.random.default_rng(3)
    x = rng.normal(size=(5, 3))
    i, j = np.array([0, 1, 2, 3]), np.array([1, 2, 3, 4])
    d = np.linalg.norm(x[i] - x[j], axis=1)
    springs = Springs(i, j, 0.8 * d, rng.uniform(1, 2, 4))  # every spring stretched
    floor = Floor(float(np.sort(x[:, 2])[:2].mean()), weight=3.0)  # the lowest vertex below it, the others above
    for term in (springs, floor):
        np.testing.assert_allclose(_dense([term.hessian_blocks(x)], 5), _fd_hessian(term, x), atol=1e-5)
    pair = np.array([[0.0, 0.0, 0.0], [1.2, 0.1, 0.0]])
    barrier = BarrierRepulsion(1.0, 0.5, 1.0, lambda a, b: np.full(len(a), 10.0), pair)
    H = _dense([barrier.hessian_blocks(pair)], 2)
    u = pair[1] - pair[0]
    u /= np.linalg.norm(u)
    both = np.concatenate([-u, u])
    # along the pair the blocks hold the barrier's whole second derivative; across it, nothing (its part there pushes apart)
    assert both @ H @ both == pytest.approx(both @ _fd_hessian(barrier, pair) @ both, rel=1e-5)
    assert both @ H @ both > 0


def test_compressed_springs_lose_their_negative_transverse_part():
    x = np.array([[0.0, 0.0, 0.0], [0.5, 0.0, 0.0]])
    s = Springs(np.array([0]), np.array([1]), np.array([1.0]), np.array([2.0]))
    H = _dense([s.hessian_blocks(x)], 2)
    assert np.linalg.eigvalsh(H).min() >= -1e-12  # the exact Hessian has -2 (1/0.5 - 1) across the spring
    np.testing.assert_allclose(H[0, 0], 2.0)  # along it: the stiffness
    np.testing.assert_allclose(H[1, 1], 0.0)


def test_hinge_blocks_are_the_gauss_newton_hessian_of_the_normals():
    from fabkit.embedding.energy import Hinge, _unit_normals
    from fabkit.embedding.quality import interior_edges

    x = np.random.default_rng(1).normal(size=(4, 3))
    faces = np.array([[0, 1, 2], [0, 2, 3]])
    fa, fb = interior_edges(faces)
    hinge = Hinge(faces, fa, fb, 0.7, eps=0.01)

    def residual(v):
        n = _unit_normals(v.reshape(4, 3), faces, 0.01)[3]
        return (n[fa] - n[fb]).ravel()

    J = np.zeros((3, 12))
    for k in range(12):
        d = np.zeros(12)
        d[k] = 1e-6
        J[:, k] = (residual(x.ravel() + d) - residual(x.ravel() - d)) / 2e-6
    np.testing.assert_allclose(_dense([hinge.hessian_blocks(x)], 4), 0.7 * J.T @ J, atol=1e-7)


def test_hessian_solver_inverts_the_blocks_on_the_free_vertices(mesh):
    from fabkit.embedding.solvers import hessian_solver

    n = mesh.n_vertices
    x = np.random.default_rng(2).normal(size=(n, 3))
    energy = Energy([Springs(mesh.springs[:, 0], mesh.springs[:, 1], mesh.rest, 1.0 / mesh.rest**2), Gravity(np.ones(n))])
    free = np.arange(1, n)
    H = _dense(energy.hessian_blocks(x), n)
    keep = (3 * free[:, None] + np.arange(3)).ravel()
    H = H[np.ix_(keep, keep)]
    H += 1e-6 * np.mean(np.diag(H)) * np.eye(len(keep))
    q = np.random.default_rng(1).normal(size=len(keep))
    np.testing.assert_allclose(H @ hessian_solver(energy, x, free)(q), q, rtol=1e-7, atol=1e-7)


@pytest.mark.parametrize("tilt_deg, expected", [(0.0, 1.0), (30.0, None), (50.0, 0.0), (90.0, 0.0)])
def test_steepness_of_a_tilted_square_against_its_closed_form(tilt_deg, expected):
    """A square tilted by t from the horizontal has |n_z| = cos t: energy w/2 A (cos^2 t - c^2)^2 while cos t > c, else 0."""
    t = np.radians(tilt_deg)
    x = np.array([[0, 0, 0], [1, 0, 0], [1, np.cos(t), np.sin(t)], [0, np.cos(t), np.sin(t)]], float) + [0, 0, 5.0]
    faces = np.array([[0, 1, 2], [0, 2, 3]])
    c = np.sin(np.radians(45.0))
    term = Steepness(faces, np.array([0.5, 0.5]), c, floor=0.0, band=0.0, weight=2.0)
    e, _ = term.value_grad(x)
    closed = 0.5 * 2.0 * 1.0 * max(np.cos(t) ** 2 - c**2, 0.0) ** 2
    np.testing.assert_allclose(e, closed, atol=1e-15)
    if expected is not None:
        assert (e > 0) == (expected > 0)
    resting = Steepness(faces, np.array([0.5, 0.5]), c, floor=0.0, band=0.5, weight=2.0)
    assert resting.value_grad(x - [0, 0, 5.0 + np.sin(t)])[0] == 0.0  # on the floor: left alone


def test_rising_holds_only_edges_that_do_not_climb_enough():
    """Rising: zero where the far end is higher by the rise, the squared shortfall where it is not."""
    x = np.array([[0, 0, 0.0], [1, 0, 0.5], [2, 0, 0.4]])
    term = Rising(np.array([0, 1]), np.array([1, 2]), np.array([0.2, 0.2]), np.array([1.0, 4.0]))
    e, g = term.value_grad(x)
    np.testing.assert_allclose(e, 0.5 * 4.0 * (0.5 - 0.4 + 0.2) ** 2)
    np.testing.assert_allclose(g[:, 2], [0.0, 4.0 * 0.3, -4.0 * 0.3])
