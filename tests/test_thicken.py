"""Thicken: closed forms on a flat patch and a sphere cap, and surfaces too tight for naive offsetting."""

from __future__ import annotations

import numpy as np
import pytest

from fabkit.errors import StageFailed
from fabkit.meshops.intersect import intersecting_pairs
from fabkit.meshops.solidify import inspect_solid, mesh_area
from fabkit.fab.thicken.offset import build_shell
from fabkit.fab.thicken.geometry import directed_boundary, face_normals, vertex_normals
from thicken_samples import as_pipeline, height_field, ridge, spherical_cap, tube
from fabkit.fab.thicken.stage import thicken_surface
from fabkit.meshops.walls import inward_thickness

T_MM = 1.6


def _naive_pairs(V, F, t=T_MM):
    """Self-intersections of the plain symmetric offset (the method that fails on tight surfaces)."""
    fn, _ = face_normals(V, F)
    vn = vertex_normals(V, F, fn)
    h = np.full(len(V), t / 2)
    sh = build_shell(V, F, vn, h, h, directed_boundary(F), "flat")
    return len(intersecting_pairs(sh.vertices, sh.faces))


def _solid(V, F, rim="flat", labels=None):
    s, e = as_pipeline(V, F, labels)
    return thicken_surface(s, e, thickness_mm=T_MM, scale_mm=1.0, rim=rim)


def test_flat_patch_volume_and_walls():
    V, F = height_field(np.linspace(0, 10, 21), np.linspace(0, 6, 13), lambda x, y: 0 * x)
    sol = _solid(V, F, rim="flat")
    np.testing.assert_allclose(sol.info["volume_mm3"], 60.0 * T_MM, rtol=1e-3)
    rep = inspect_solid(sol.vertices, sol.faces)
    assert rep.ok and rep.genus == 0
    top = np.flatnonzero(np.abs(sol.vertices[sol.faces][:, :, 2].mean(axis=1) - T_MM / 2) < 1e-9)
    walls, _ = inward_thickness(sol.vertices, sol.faces, samples=300, face_ids=top)
    np.testing.assert_allclose(walls, T_MM, rtol=1e-3)


def test_round_rim_adds_half_cylinder():
    V, F = height_field(np.linspace(0, 10, 21), np.linspace(0, 6, 13), lambda x, y: 0 * x)
    sol = _solid(V, F, rim="round")
    # A polygonal half-disk of 8 segments per unit of boundary, swept along the 32 mm rim
    # (corners add wedges that this leaves out: compare loosely).
    r = T_MM / 2
    half_polygon = 0.5 * 8 * r * r * np.sin(np.pi / 8)  # 8 segments of the half-disk
    expected = 60.0 * T_MM + half_polygon * 32.0
    np.testing.assert_allclose(sol.info["volume_mm3"], expected, rtol=0.03)
    assert inspect_solid(sol.vertices, sol.faces).ok


def test_sphere_cap_matches_shell_sector():
    R, theta = 20.0, 0.8
    V, F = spherical_cap(R, theta, rings=20)
    sol = _solid(V, F, rim="flat")
    h = T_MM / 2
    omega = 2 * np.pi * (1 - np.cos(theta))
    expected = omega / 3 * ((R + h) ** 3 - (R - h) ** 3)
    np.testing.assert_allclose(sol.info["volume_mm3"], expected, rtol=1e-2)
    rep = inspect_solid(sol.vertices, sol.faces)
    assert rep.ok and rep.genus == 0
    walls, _ = inward_thickness(sol.vertices, sol.faces, samples=500)
    assert walls.min() >= 0.9 * T_MM


def test_tube_thinner_than_the_wall():
    """A cylinder of radius 0.6 mm < t/2: the inner offset must not pass the axis."""
    V, F = tube(0.6, 6.0, n_around=40, n_along=25)
    assert _naive_pairs(V, F) > 0
    sol = _solid(V, F, rim="round")
    rep = inspect_solid(sol.vertices, sol.faces)
    assert rep.ok, rep
    assert rep.genus == 1
    walls, _ = inward_thickness(sol.vertices, sol.faces, samples=500)
    assert walls.min() >= 0.9 * T_MM


@pytest.mark.slow
def test_ridge_tighter_than_half_the_wall():
    V, F = ridge()
    assert _naive_pairs(V, F) > 0
    sol = _solid(V, F, rim="round")
    rep = inspect_solid(sol.vertices, sol.faces)
    assert rep.ok, rep
    assert sol.info["moved_vertices"] > 0
    walls, _ = inward_thickness(sol.vertices, sol.faces, samples=1000)
    # Measured on 10 000 rays: minimum 0.91 t, 1st percentile 0.98 t.
    assert walls.min() >= 0.9 * T_MM


def test_stage_run_carries_labels_and_refuses_lattice():
    from fabkit.stages import check, thicken

    V, F = height_field(np.linspace(0, 4, 9), np.linspace(0, 4, 9), lambda x, y: 0.2 * x)
    labels = (V[F].mean(axis=1)[:, 0] > 2).astype(np.int32)
    s, e = as_pipeline(V, F, labels)
    inputs = {"surface": s.to_artifact(), "embed": e.to_artifact()}
    cp = {**check.Section().model_dump(mode="json"), "size_mm": 40.0, "scale_mm": None}
    inputs["check"] = check.run(cp, inputs, None)
    p = thicken.Section(size_mm=40.0, thickness_mm=1.0, rim="flat").model_dump(mode="json")
    art = thicken.run(p, inputs, None)
    ext = art.info["size_mm"]
    assert max(ext) == pytest.approx(40.0, rel=0.05)  # mid-surface 40 mm, plus the wall's lean
    assert set(np.unique(art.arrays["face_labels"])) == {0, 1}
    assert art.info["faces"] == len(art.arrays["faces"])
    with pytest.raises(StageFailed, match="lattice"):
        thicken.run({**p, "mode": "lattice"}, inputs, None)


def test_input_not_mutated():
    V, F = spherical_cap(10.0, 0.5, rings=6)
    s, e = as_pipeline(V, F)
    before = e.positions.copy(), s.faces.copy()
    thicken_surface(s, e, thickness_mm=1.0, scale_mm=2.0)
    np.testing.assert_array_equal(e.positions, before[0])
    np.testing.assert_array_equal(s.faces, before[1])
    assert mesh_area(V, F) > 0


@pytest.mark.parametrize("sigma", [0.02, 0.04, 0.16])
def test_rough_sheet_valid_or_refused(sigma):
    """A wavy sheet with random bumps: either a valid solid with full walls, or a clear refusal."""
    rng = np.random.default_rng(1)
    V, F = height_field(np.linspace(0, 20, 41), np.linspace(0, 20, 41), lambda x, y: 1.5 * np.sin(x / 1.5) * np.cos(y / 2))
    V = V + rng.normal(0, sigma, V.shape)
    s, e = as_pipeline(V, F)
    try:
        sol = thicken_surface(s, e, thickness_mm=T_MM, scale_mm=1.0)
    except StageFailed as exc:
        assert sigma > 0.1, exc  # measured: bumps of 0.02-0.04 mm thicken, 0.16 mm on 0.5 mm edges do not
        assert "thicken.thickness_mm" in exc.hint
        return
    rep = inspect_solid(sol.vertices, sol.faces)
    assert rep.ok, rep
    assert sol.info["wall_min_mm"] >= 0.9 * T_MM
