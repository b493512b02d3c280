"""The embedding against closed forms: tractricoid, flat patch, sphere cap, hanging, floor, repulsion, determinism."""

from __future__ import annotations

import numpy as np
import pytest

from fabkit.embedding.driver import EmbedOptions, embed, select_pins
from fabkit.embedding.quality import relative_residual, rms_max
from fabkit.meshops.intersect import intersecting_faces
from fabkit.mesh import EDGE
from fabkit.surfaces import annulus, disk, generate, pseudosphere


def _axis_fit(x: np.ndarray, rows: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Axis of a surface of revolution: the line through the centres of its circles (one per row)."""
    centres = np.array([x[rows == r].mean(axis=0) for r in np.unique(rows)])
    c = centres.mean(axis=0)
    _, _, vt = np.linalg.svd(centres - c)
    return c, vt[0]


def _distance_to_line(x, c, d):
    w = x - c
    return np.linalg.norm(w - np.outer(w @ d, d), axis=1)


def test_pseudosphere_band_embeds_as_the_tractricoid():
    """Band 1 <= y <= 4 of the half-plane mod 2 pi: every vertex at distance 1/y from one axis (1 %).

    A row of n vertices on the horocycle at height y is, embedded, a regular
    n-gon whose sides are the hyperbolic chords 2 asinh(pi / (n y)): its
    circumradius asinh(pi / (n y)) / sin(pi / n) tends to 1/y as n grows; the
    test compares with both.
    """
    m = generate(pseudosphere.Section(y_min=1.0, y_max=4.0, edge_length=0.12))
    # springs only: the hinge and bending springs would trade length error for flatness
    e = embed(m, EmbedOptions(rms=1e-5, max=1e-4, seed=1, hinge=0.0, bending=0.0))
    assert e.info["residual_rms"] <= 1e-5
    y = m.uv[:, 1]
    rows = np.round(np.log(y), 6)
    c, d = _axis_fit(e.positions, rows)
    r = _distance_to_line(e.positions, c, d)
    _, row_index, count = np.unique(rows, return_inverse=True, return_counts=True)
    n = count[row_index]
    polygon = np.arcsinh(np.pi / (n * y)) / np.sin(np.pi / n)
    np.testing.assert_allclose(r, polygon, rtol=0.01)
    np.testing.assert_allclose(r, 1.0 / y, rtol=0.02)
    np.testing.assert_allclose(polygon, 1.0 / y, rtol=0.01)


def test_euclidean_patch_embeds_flat():
    m = generate(disk.Section(radius=1.0, curvature=0, edge_length=0.1))
    e = embed(m, EmbedOptions(rms=1e-4, max=1e-3))
    x = e.positions
    c = x.mean(axis=0)
    _, s, vt = np.linalg.svd(x - c)
    off_plane = np.abs((x - c) @ vt[2])
    diameter = np.ptp(x, axis=0).max()
    np.testing.assert_allclose(diameter, 2.0, rtol=0.01)
    assert off_plane.max() < 1e-3 * diameter, off_plane.max()
    assert e.info["dihedral_max_deg"] < 1.0


@pytest.mark.slow
def test_spherical_cap_embeds_on_the_unit_sphere():
    m = generate(disk.Section(radius=1.0, curvature=1, edge_length=0.1))
    e = embed(m, EmbedOptions(rms=1e-4, max=1e-3))
    x = e.positions
    # least-squares sphere |x|^2 = 2 c.x + k
    A = np.column_stack([2 * x, np.ones(len(x))])
    sol = np.linalg.lstsq(A, np.einsum("ij,ij->i", x, x), rcond=None)[0]
    centre = sol[:3]
    radius = np.sqrt(sol[3] + centre @ centre)
    np.testing.assert_allclose(radius, 1.0, rtol=0.02)
    np.testing.assert_allclose(np.linalg.norm(x - centre, axis=1), 1.0, rtol=0.03)


@pytest.mark.slow  # the settle under gravity runs to the energy's minimum
def test_annulus_hangs_from_its_pinned_inner_ring():
    m = generate(annulus.Section(inner_radius=0.5, outer_radius=1.3, edge_length=0.12))
    pins = select_pins(m, ["boundary_inner"])
    # (a time limit far off: the settle's end, not a busy machine's clock, decides where it stops)
    e = embed(m, EmbedOptions(gravity=0.02, pins=["boundary_inner"], rms=2e-3, max=3e-2, time_limit_s=600))
    z = e.positions[:, 2]
    z_pins = z[pins]
    np.testing.assert_allclose(z_pins, 0.0, atol=1e-3)  # the pinned ring stays put, a flat circle
    assert z.min() < z_pins.max() - 0.3, (z.min(), z_pins.max())
    assert e.info["residual_rms"] <= 2e-3


@pytest.mark.slow  # the settle under gravity runs to the energy's minimum
def test_disk_hung_from_its_centre_hangs_below_it():
    """Gravity with a pinned centre: the rim ends well below the centre, the lengths still within tolerance.

    The start, grown flat about the centre, meets the tolerance long before
    gravity has swung the disk down; only the settle phase (on by default
    with gravity) goes on to the energy's minimum, where it hangs.
    """
    radius = 1.5
    m = generate(disk.Section(radius=radius, edge_length=0.2))
    centre = select_pins(m, ["centre"])
    rim = _boundary(m)
    e = embed(m, EmbedOptions(gravity=0.005, pins=["centre"]))
    z = e.positions[:, 2]
    z_centre = float(z[centre][0])
    assert z[rim].mean() < z_centre - 0.3 * radius, (z[rim].mean(), z_centre)
    assert np.mean(z < z_centre) > 0.9  # the centre is (nearly) the highest point
    assert e.info["residual_rms"] <= 1e-3 and e.info["residual_max"] <= 2e-2, e.info
    assert e.info["stop_reason"] == "converged"


def _boundary(m) -> np.ndarray:
    from fabkit.embedding.intrinsic import boundary_loops

    return np.concatenate(boundary_loops(m.faces))


@pytest.mark.slow
def test_floor_is_never_crossed():
    m = generate(disk.Section(radius=1.2, edge_length=0.12))
    floor = -0.1
    for solver in ("default", "dynamics"):
        e = embed(m, EmbedOptions(solver=solver, gravity=1.0, floor=floor, rms=2e-3, max=5e-2, max_iterations=3000, time_limit_s=600))
        assert e.positions[:, 2].min() >= floor, (solver, e.positions[:, 2].min())
        # the floor binds: gravity put the surface on it
        assert e.positions[:, 2].min() < floor + 1e-6


def _folded_sheet(m, height):
    """A flat Euclidean disk folded over itself along x = 0.2 by a half-cylinder, the flap ``height`` above the base."""
    u, v = m.uv[:, 0], m.uv[:, 1]
    a, rho = 0.2, height / 2
    x = np.column_stack([u, v, np.zeros(len(u))])
    arc = (u > a) & (u <= a + np.pi * rho)
    phi = (u[arc] - a) / rho
    x[arc] = np.column_stack([a + rho * np.sin(phi), v[arc], rho * (1 - np.cos(phi))])
    flap = u > a + np.pi * rho
    x[flap] = np.column_stack([a - (u[flap] - a - np.pi * rho), v[flap], np.full(flap.sum(), 2 * rho)])
    return x, flap


def test_repulsion_removes_a_planted_self_intersection():
    m = generate(disk.Section(radius=1.0, curvature=0, edge_length=0.1))
    gap = 0.2
    x0, flap = _folded_sheet(m, height=0.12)
    # plant: push one flap vertex over the base through it
    target = np.array([-0.2, 0.0, 0.0])
    k = np.nonzero(flap)[0][np.argmin(np.linalg.norm(x0[flap] - target, axis=1))]
    x0[k, 2] = -0.06
    assert len(intersecting_faces(x0, m.faces)) > 0
    opts = dict(solver="lbfgs", gap=gap, rms=1e-3, max=2e-2, hinge=0.0, bending=0.0, max_iterations=3000, time_limit_s=600)
    with_rep = embed(m, EmbedOptions(repulsion=1.0, **opts), start_positions=x0)
    assert len(intersecting_faces(with_rep.positions, m.faces)) == 0
    assert with_rep.info["min_clearance"] >= 0.9 * gap, with_rep.info["min_clearance"]
    without = embed(m, EmbedOptions(repulsion=0.0, **opts), start_positions=x0)
    assert without.info["min_clearance"] < 0.7 * gap  # the flap stays where it was without repulsion


def test_same_seed_same_positions_bit_for_bit():
    m = generate(disk.Section(radius=1.5, edge_length=0.12))
    a = embed(m, EmbedOptions(seed=5))
    b = embed(m, EmbedOptions(seed=5))
    assert np.array_equal(a.positions, b.positions)
    c = embed(m, EmbedOptions(seed=6))
    assert not np.array_equal(a.positions, c.positions)


@pytest.mark.slow  # the settle under gravity runs to the energy's minimum
def test_same_seed_same_hanging_positions_bit_for_bit():
    """Settling under gravity (the preconditioned L-BFGS) is as deterministic."""
    small = generate(disk.Section(radius=1.0, edge_length=0.2))
    hung = [embed(small, EmbedOptions(seed=5, gravity=0.005, pins=["centre"])) for _ in range(2)]
    assert hung[0].info["iterations"] > 0
    assert np.array_equal(hung[0].positions, hung[1].positions)


def test_default_embedding_of_a_disk_is_good_and_reports_itself():
    m = generate(disk.Section(radius=2.0, edge_length=0.12))
    e = embed(m, EmbedOptions(size_mm=100.0))
    res = relative_residual(e.positions, m.springs, m.rest)
    np.testing.assert_allclose(e.residual, res)
    rms, mx = rms_max(res[m.spring_kind == EDGE])
    assert e.info["residual_rms"] == pytest.approx(rms) and rms <= 1e-3 and mx <= 2e-2
    assert e.info["stop_reason"] == "converged"
    assert e.info["dihedral_p99_deg"] <= 30
    assert len(intersecting_faces(e.positions, m.faces)) == 0
    for key in ("seconds", "iterations", "min_clearance_mm", "solver"):
        assert key in e.info
    assert e.info["min_clearance_mm"] is not None and e.info["min_clearance_mm"] > 0


@pytest.mark.slow  # the paper's fixed-step solvers take seconds each
@pytest.mark.parametrize("solver", ["gradient_descent", "dynamics", "lbfgs"])
def test_paper_solvers_reduce_the_residual(solver):
    m = generate(disk.Section(radius=0.8, edge_length=0.15))
    e = embed(m, EmbedOptions(solver=solver, rms=1e-3, max=2e-2, max_iterations=20000, time_limit_s=600))
    start = embed(m, EmbedOptions(solver=solver, max_iterations=1, time_limit_s=600))
    assert e.info["residual_rms"] < 0.2 * start.info["residual_rms"]
    assert e.info["stop_reason"] in ("converged", "max_iterations", "time_limit", "stalled")


def _steep_fraction(x: np.ndarray, faces: np.ndarray, limit_deg: float = 45.0) -> float:
    """Share of the embedded area whose faces lean further from vertical than ``limit_deg`` (either side down)."""
    n = np.cross(x[faces[:, 1]] - x[faces[:, 0]], x[faces[:, 2]] - x[faces[:, 0]])
    area = np.linalg.norm(n, axis=1)
    steep = np.abs(n[:, 2]) / area > np.sin(np.radians(limit_deg))
    return float(area[steep].sum() / area.sum())


@pytest.mark.slow  # six embeddings of a radius-2 disk, about a minute
def test_printable_walls_cut_the_area_a_printer_cannot_hold():
    """embed.printable: walls within the overhang limit over a floor at z = 0, lengths still within tolerance.

    At radius 2 the effect is a few per cent and one seed's pair of
    embeddings can go either way (measured on one machine: 0.183 against
    0.172 for seed 0, 0.138 against 0.172 for seed 1, 0.143 against 0.185 for
    seed 2), so the test compares the means over three seeds.
    """
    # (a smaller disk is no test: nearly flat, it prints standing on its edge)
    mesh = generate(disk.Section(radius=2.0, edge_length=0.3))
    angles = np.radians([0, 30, 60, 90])

    def turned(x, a, b):
        ca, sa, cb, sb = np.cos(a), np.sin(a), np.cos(b), np.sin(b)
        rx = np.array([[1, 0, 0], [0, ca, -sa], [0, sa, ca]])
        ry = np.array([[cb, 0, sb], [0, 1, 0], [-sb, 0, cb]])
        return x @ (ry @ rx).T

    plain_best, grown = [], []
    for seed in (0, 1, 2):
        # the soft repulsion, as recipes/disk-r3-coral.yaml has it (with the barrier the walls fold tighter than the wall)
        plain = embed(mesh, EmbedOptions(seed=seed, repulsion_kind="cutoff"))
        printable = embed(mesh, EmbedOptions(seed=seed, steep=0.03, steep_deg=35.0, repulsion_kind="cutoff"))
        assert printable.info["residual_rms"] <= 1e-3 and printable.info["residual_max"] <= 2e-2
        assert printable.positions[:, 2].min() >= -1e-9  # the floor is at z = 0
        # the plain embedding in its best pose of a dozen turned about x and y; the printable one as grown
        plain_best.append(min(_steep_fraction(turned(plain.positions, a, b), mesh.faces) for a in angles for b in angles[:3]))
        grown.append(_steep_fraction(printable.positions, mesh.faces))
    # (measured: 0.155 against 0.176; the radius-3 disk's print shows the larger effect, README)
    assert np.mean(grown) < 0.95 * np.mean(plain_best)


def test_a_centre_pin_needs_a_surface_with_one_boundary():
    ring = generate(annulus.Section(inner_radius=1.0, outer_radius=1.5, edge_length=0.2))
    with pytest.raises(ValueError, match="pin 'centre': the surface has 2 boundaries and no centre"):
        select_pins(ring, ["centre"])
    assert len(select_pins(generate(disk.Section(radius=1.0, edge_length=0.2)), ["centre"])) == 1
