"""thicken mode lattice: a tiling's wire model against closed forms (genus, strut volume, walls) and its refusals."""

from __future__ import annotations

import numpy as np
import pytest

from fabkit.errors import RecipeError, StageFailed
from fabkit.meshops.intersect import intersecting_pairs
from fabkit.constants import TOL
from fabkit.fab.thicken.lattice import AROUND, lattice_solid
from fabkit.meshops.solidify import inspect_solid
from thicken_samples import as_pipeline, height_field
from fabkit.mesh import Embedding
from fabkit.recipe import load_recipe
from fabkit.surfaces import tiling
from polytopes import convex_volume, prism_halfspaces

STRUT_MM = 2.0


def emb_points(mesh) -> np.ndarray:
    """The exact embedding of a flat or spherical tiling's mesh: the plane itself, or the unit sphere."""
    x, y = mesh.uv[:, 0], mesh.uv[:, 1]
    if mesh.curvature > 0:  # inverse of the stereographic projection from (0, 0, -1)
        d = 1 + x * x + y * y
        return np.c_[2 * x / d, 2 * y / d, (1 - x * x - y * y) / d]
    return np.c_[x, y, np.zeros_like(x)]


def _flat_or_sphere(**kw):
    """A tiling's mesh and its exact embedding."""
    mesh = tiling.generate(tiling.Section(**kw))
    return mesh, Embedding(positions=emb_points(mesh), residual=np.zeros(len(mesh.springs)))


@pytest.fixture(scope="module")
def hexagons():
    """Two layers of the flat hexagonal tiling (7 hexagons, 24 corners, 30 tile edges) as struts, 60 mm across."""
    mesh, emb = _flat_or_sphere(pattern="soccer", curvature=0, depth=2, edge_length=0.08)
    return mesh, lattice_solid(mesh, emb, strut_mm=STRUT_MM, size_mm=60.0)


@pytest.fixture(scope="module")
def ball():
    """The truncated icosahedron on a sphere of about 60 mm as struts: 60 vertices, 90 edges, 32 faces."""
    mesh, emb = _flat_or_sphere(pattern="soccer", curvature=1, edge_length=0.1)
    return mesh, lattice_solid(mesh, emb, strut_mm=STRUT_MM, size_mm=60.0)


def test_soccer_ball_lattice_is_one_body_of_genus_31(ball):
    mesh, sol = ball
    rep = inspect_solid(sol.vertices, sol.faces)
    assert rep.status == "NoError" and rep.bodies == 1 and rep.self_intersecting_pairs == 0
    # A thickened connected graph has genus edges - vertices + 1: 90 - 60 + 1 for the soccer ball.
    assert rep.genus == 31 == sol.info["genus"]
    assert (sol.info["struts"], sol.info["joints"]) == (90, 60)
    # The struts follow the sphere of radius scale_mm: every point within a strut radius of it
    # (less a chord's sag inside), the joints included: no ball stands out of them.
    s, r = sol.info["scale_mm"], STRUT_MM / 2
    radius = np.linalg.norm(sol.vertices, axis=1)
    assert s - r - 0.1 < radius.min() and radius.max() < s + r + 1e-6


def test_flat_lattice_volume_is_strut_length_times_section_less_the_joints(hexagons):
    """Volume against the polytopes it is made of.

    Each tile edge is straight here, so its strut is a prism of the regular
    AROUND-gon inscribed in the strut's circle (area kappa pi r^2, kappa =
    AROUND sin(2 pi / AROUND) / (2 pi)) from corner to corner; the two
    struts at a corner of the outline make one strut, mitred, which keeps
    that volume exactly (the section is symmetric about the bend). At each
    of the 12 corners where three struts meet at 120 degrees, they overlap
    two by two (nothing is in all three; each runs on past the corner inside
    the other two, adding nothing). So V = kappa pi r^2 L - 12 x 3 x (the
    overlap of two prisms leaving a point at 120 degrees), that overlap's
    volume by scipy's half-space intersection, not by manifold3d. For round
    struts it is (4/3) r^3 cot(60 deg), integrating over the wedge where both
    axial coordinates are positive: checked too. Leaving out a strut (3 %)
    or mixing up radius and diameter fails.
    """
    from fabkit.fab.thicken.lattice import strut_section

    mesh, sol = hexagons
    r = STRUT_MM / 2
    kappa = AROUND * np.sin(2 * np.pi / AROUND) / (2 * np.pi)
    s = sol.info["scale_mm"]
    P = np.c_[mesh.uv, np.zeros(len(mesh.uv))] * s
    paths = mesh.info["tile_edge_paths"]
    L = sum(np.linalg.norm(P[p[-1]] - P[p[0]]) for p in paths)  # straight: corner to corner
    np.testing.assert_allclose(L, sol.info["strut_length_mm"], rtol=1e-9)
    ends = np.array([[p[0], p[-1]] for p in paths])
    degree = np.bincount(ends.ravel())[np.unique(ends)]
    n3, n2 = int(np.sum(degree == 3)), int(np.sum(degree == 2))
    assert (n3, n2, len(paths)) == (12, 12, 30)
    up = np.array([0.0, 0.0, 1.0])
    X1 = np.array([1.0, 0.0, 0.0])
    X2 = np.array([-0.5, np.sqrt(0.75), 0.0])
    o = np.zeros(3)
    s1 = prism_halfspaces(strut_section(STRUT_MM), o, X1, np.cross(up, X1), up, 4 * r)
    s2 = prism_halfspaces(strut_section(STRUT_MM), o, X2, np.cross(up, X2), up, 4 * r)
    pair = convex_volume(np.r_[s1, s2], 0.2 * r * (X1 + X2))
    np.testing.assert_allclose(pair, 4.0 / 3.0 * r**3 / np.tan(np.radians(60.0)), rtol=0.08)  # the round struts' figure
    expected = kappa * np.pi * r * r * L - n3 * 3 * pair
    np.testing.assert_allclose(sol.info["volume_mm3"], expected, rtol=0.002)
    # ... within 8 % of the brief's figure, the struts' length times pi r^2 (the polygon's 4.5 %, the joints' 2 %).
    assert 0.92 < sol.info["volume_mm3"] / (np.pi * r * r * L) < kappa


def test_lattice_walls_are_the_strut_across_its_flats(hexagons):
    _, sol = hexagons
    across_flats = STRUT_MM * np.cos(np.pi / AROUND)
    # Almost everywhere the wall is the polygon across its flats; only where a strut's
    # end, narrowed by TOL.sweep_taper, comes out of a joint may a ray find it thinner.
    assert sol.info["wall_p01_mm"] >= 0.99 * across_flats
    assert sol.info["wall_min_mm"] >= 0.99 * TOL.sweep_taper * across_flats
    assert sol.info["wall_min_mm"] >= 0.9 * STRUT_MM
    assert len(intersecting_pairs(sol.vertices, sol.faces)) == 0


def test_lattice_faces_are_labelled_struts(hexagons):
    _, sol = hexagons
    assert sol.info["label_names"] == ["struts"] and np.all(sol.face_labels == 0)
    assert sol.info["mode"] == "lattice" and sol.info["thickness_mm"] == STRUT_MM


def test_lattice_on_a_disk_recipe_is_refused_naming_the_key():
    data = {"name": "d", "surface": {"kind": "disk", "radius": 1.0}, "thicken": {"mode": "lattice"}}
    with pytest.raises(RecipeError) as err:
        load_recipe(None, data=data)
    assert err.value.key == "thicken.mode"
    assert "surface.kind: tiling" in err.value.message and "'disk'" in err.value.message
    assert "\n" not in str(err.value)


def test_lattice_refusal_on_the_command_line_is_one_line_and_exit_2(tmp_path):
    from click.testing import CliRunner

    from fabkit.cli import cli

    recipe = tmp_path / "disk.yaml"
    recipe.write_text("surface: {kind: disk, radius: 1.0}\nthicken: {mode: lattice}\n")
    res = CliRunner().invoke(cli, ["build", str(recipe), "--cache", str(tmp_path / "c"), "--prints", str(tmp_path / "p")])
    assert res.exit_code == 2
    lines = [ln for ln in res.output.splitlines() if "thicken.mode" in ln]
    assert len(lines) == 1 and "needs surface.kind: tiling" in lines[0]
    assert not (tmp_path / "c").exists()  # refused before anything was built


def test_lattice_stage_refuses_a_mesh_without_tile_edges():
    V, F = height_field(np.linspace(0, 4, 5), np.linspace(0, 4, 5), lambda x, y: 0 * x)
    surface, emb = as_pipeline(V, F)
    with pytest.raises(StageFailed, match="tile edges") as err:
        lattice_solid(surface, emb, strut_mm=STRUT_MM, scale_mm=10.0)
    assert "thicken.mode" in str(err.value)


def test_emboss_defaults_on_for_tilings_only_and_lattice_turns_it_off():
    from fabkit.stages import thicken

    def p(surface, **th):
        return thicken.params(load_recipe(None, data={"name": "t", "surface": surface, "thicken": th}))

    assert p({"kind": "tiling", "depth": 1})["emboss"] is True
    assert p({"kind": "tiling", "depth": 1}, emboss=False)["emboss"] is False
    assert p({"kind": "tiling", "depth": 1}, mode="lattice")["emboss"] is False
    assert p({"kind": "disk", "radius": 1.0})["emboss"] is False
    with pytest.raises(RecipeError) as err:
        p({"kind": "disk", "radius": 1.0}, emboss=True)
    assert err.value.key == "thicken.emboss"
