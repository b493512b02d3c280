"""thicken.emboss: ridges along the lines between tiles, on a flat hexagon patch and on the soccer ball.

The flat patch has closed forms: the wall is the plane thickened to z in
[-T/2, T/2], so a ridge's top is at |z| = T/2 + height, its volume its
length times its cross-section, and where it runs is known from the tiles.
"""

from __future__ import annotations

import numpy as np
import pytest

from fabkit.fab.thicken.emboss import ARC_STEP_DEG
from fabkit.meshops.solidify import inspect_solid
from fabkit.fab.thicken.stage import thicken_surface
from fabkit.meshops.walls import inward_thickness
from fabkit.mesh import Embedding
from fabkit.surfaces import tiling

T_MM, H_MM, W_MM = 1.6, 0.8, 1.6
SCALE = 20.0  # mm per unit: hexagon edges of 0.3344 become 6.7 mm


def _between_tiles(mesh) -> np.ndarray:
    """(s, 2) mesh edges whose two faces lie in different tiles, counted from the faces (independently of fabkit)."""
    sides: dict[tuple[int, int], list[int]] = {}
    for f, tile in zip(mesh.faces.tolist(), mesh.info["face_tile"]):
        for a, b in ((f[0], f[1]), (f[1], f[2]), (f[2], f[0])):
            sides.setdefault((min(a, b), max(a, b)), []).append(tile)
    return np.array([e for e, t in sides.items() if len(t) == 2 and t[0] != t[1]])


def _segment_distance(points: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """(p,) distance from each point to the nearest of the segments a[i] -> b[i] (2D)."""
    d = b - a
    t = np.clip(np.einsum("psk,sk->ps", points[:, None, :] - a[None], d) / np.einsum("sk,sk->s", d, d), 0, 1)
    near = a[None] + t[:, :, None] * d[None]
    return np.linalg.norm(points[:, None, :] - near, axis=2).min(axis=1)


@pytest.fixture(scope="module")
def flat():
    mesh = tiling.generate(tiling.Section(pattern="soccer", curvature=0, depth=2, edge_length=0.05))
    emb = Embedding(positions=np.c_[mesh.uv, np.zeros(len(mesh.uv))], residual=np.zeros(len(mesh.springs)))
    plain = thicken_surface(mesh, emb, thickness_mm=T_MM, scale_mm=SCALE)
    embossed = thicken_surface(mesh, emb, thickness_mm=T_MM, scale_mm=SCALE, emboss_height_mm=H_MM, emboss_width_mm=W_MM)
    return mesh, plain, embossed


def test_embossed_wall_is_one_valid_body(flat):
    _, plain, sol = flat
    rep = inspect_solid(sol.vertices, sol.faces)
    assert rep.status == "NoError" and rep.bodies == 1 and rep.self_intersecting_pairs == 0
    assert rep.genus == plain.info["genus"] == 0
    assert sol.info["label_names"][-1] == "tile_edges"


def test_emboss_adds_ridge_length_times_cross_section_less_the_corners(flat):
    """The ridges' volume against the polytopes they are made of.

    On each face of the wall: the ridge's cross-section above the sheet
    (the profile's polygon clipped at the sheet) times the length of the 12
    lines between tiles, less, at each of the 6 corners where three lines
    meet at 120 degrees, the three pairwise overlaps of their ends (nothing
    is in all three; each end runs on past the corner inside the other two,
    adding nothing). Every polytope's volume by scipy's half-space
    intersection, not by manifold3d. Where a line meets the rim it runs on
    past the wall's edge by TOL.sweep_extend of its width: at most its whole section
    times that, the upper bound. Dropping one of the 12 lines (8 %) fails.
    """
    from fabkit.constants import TOL
    from fabkit.fab.thicken.emboss import DEPTH_FRACTION, profile_area, ridge_profile
    from fabkit.meshops.sweep import ring
    from polytopes import convex_volume, prism_halfspaces

    mesh, plain, sol = flat
    edges = _between_tiles(mesh)
    assert len(edges) == sol.info["emboss_segments"]
    P = mesh.uv * SCALE
    length = 2 * np.linalg.norm(P[edges[:, 0]] - P[edges[:, 1]], axis=1).sum()
    np.testing.assert_allclose(sol.info["emboss_length_mm"], length, rtol=1e-9)
    profile = ridge_profile(H_MM, W_MM, DEPTH_FRACTION * T_MM)
    section = profile_area(*profile)
    n = int(np.ceil(90.0 / ARC_STEP_DEG))  # the half-round drawn in facets of 90 / (n - 1/2) degrees, above the sheet
    assert section == pytest.approx(0.5 * H_MM**2 * (2 * n - 1) * np.sin(np.pi / (2 * n - 1)), rel=0.02)
    up = np.array([0.0, 0.0, 1.0])
    sheet = np.r_[-up, T_MM / 2]  # z >= T/2: above the top sheet (the bottom face is its mirror image)
    Q = np.c_[P, np.full(len(P), T_MM / 2)]
    kept = set(map(tuple, edges.tolist()))
    lines = [p for p in mesh.info["tile_edge_paths"] if (min(p[0], p[1]), max(p[0], p[1])) in kept]
    assert len(lines) == 12 == sol.info["emboss_lines"]
    leaving: dict[int, list] = {}
    for p in lines:
        for a, b in ((p[0], p[1]), (p[-1], p[-2])):
            leaving.setdefault(a, []).append((Q[b] - Q[a]) / np.linalg.norm(Q[b] - Q[a]))
    corners = {v: d for v, d in leaving.items() if len(d) == 3}
    rim = [v for v, d in leaving.items() if len(d) == 1]
    assert (len(corners), len(rim)) == (6, 6)
    overlap = 0.0
    for v, dirs in corners.items():
        for i in range(3):
            for j in range(i + 1, 3):
                X1, X2 = dirs[i], dirs[j]
                np.testing.assert_allclose(X1 @ X2, -0.5, atol=1e-9)
                s1 = prism_halfspaces(ring(*profile), Q[v], X1, np.cross(up, X1), up, 2 * W_MM)
                s2 = prism_halfspaces(ring(*profile), Q[v], X2, np.cross(up, X2), up, 2 * W_MM)
                inside = Q[v] + 0.1 * (X1 + X2) + 0.3 * up
                overlap += convex_volume(np.r_[s1, s2, [sheet]], inside)
    lower = length * section - 2 * overlap
    R = ring(*profile)
    full = 0.5 * abs(np.dot(R[:, 0], np.roll(R[:, 1], -1)) - np.dot(R[:, 1], np.roll(R[:, 0], -1)))  # above and below
    upper = lower + 2 * len(rim) * full * TOL.sweep_extend * W_MM
    added = sol.info["volume_mm3"] - plain.info["volume_mm3"]
    assert lower * (1 - 1e-6) <= added <= upper
    assert upper - lower < 0.03 * lower
    np.testing.assert_allclose(sol.info["emboss_volume_mm3"], added, rtol=1e-9)


def _heights(solid, xy: np.ndarray, side: int) -> np.ndarray:
    """(p,) the solid's surface height seen from above (side 1) or below (-1) at each (x, y): rays cast along z."""
    from fabkit.meshops.solidify import to_manifold

    m = to_manifold(solid.vertices, solid.faces)
    out = np.full(len(xy), np.nan)
    for i, (x, y) in enumerate(xy):
        hits = m.ray_cast((x, y, side * 10.0), (x, y, -side * 10.0))
        if hits:
            out[i] = max(side * float(h.position[2]) for h in hits)
    return out


def test_ridges_stand_on_the_lines_between_tiles_and_only_there(flat):
    """Seen from above and below (rays along z): the full height on every line between tiles (corners
    included: no bumps there), the plain wall away from them, nothing raised more than half a ridge's
    width from them."""
    mesh, _, sol = flat
    edges = _between_tiles(mesh)
    P = mesh.uv * SCALE
    a, b = P[edges[:, 0]], P[edges[:, 1]]
    rng = np.random.default_rng(0)
    on_line = np.concatenate([a + rng.random(len(edges))[:, None] * (b - a), a, b])
    inside = rng.uniform(P.min(axis=0), P.max(axis=0), size=(1500, 2))
    F = mesh.faces
    E = np.sort(np.concatenate([F[:, [0, 1]], F[:, [1, 2]], F[:, [2, 0]]]), axis=1)
    e, count = np.unique(E, axis=0, return_counts=True)
    outline = P[e[count == 1, 0]], P[e[count == 1, 1]]  # the rim, rounded: left out below
    for side in (1, -1):
        top = _heights(sol, on_line, side)
        np.testing.assert_allclose(top, T_MM / 2 + H_MM, atol=0.02)  # chords of the arc: a hair under
        z = _heights(sol, inside, side)
        hit = np.isfinite(z)  # a point outside the patch's outline sees nothing
        dist = _segment_distance(inside, a, b)
        raised = hit & (z > T_MM / 2 + 0.9 * H_MM)
        assert raised.sum() > 10 and dist[raised].max() <= 0.5 * W_MM
        away = hit & (dist > 0.5 * W_MM) & (_segment_distance(inside, *outline) > T_MM)
        assert away.sum() > 500
        np.testing.assert_allclose(z[away], T_MM / 2, atol=1e-6)
    assert np.abs(sol.vertices[:, 2]).max() == pytest.approx(T_MM / 2 + H_MM, abs=1e-6)


def test_embossed_walls_by_inward_rays_stay_at_least_the_thickness(flat):
    _, _, sol = flat
    walls, _ = inward_thickness(sol.vertices, sol.faces, samples=3000, max_mm=5 * T_MM)
    assert np.quantile(walls, 0.05) >= 0.99 * T_MM
    assert np.quantile(walls, 0.01) >= 0.9 * T_MM
    assert sol.info["wall_p01_mm"] >= 0.9 * T_MM


def test_emboss_on_the_soccer_ball_raises_the_outside_only():
    """A closed surface shows one face of its wall: ridges go on the outside only.

    (The thicken stage refuses the closed ball itself, a hollow shell of two
    bodies, so this builds the shell and the ridges directly.)
    """
    from fabkit.fab.thicken.emboss import ridges_on_shell, shell_sheets
    from fabkit.meshops.sweep import union_labelled
    from fabkit.fab.thicken.offset import thicken_offset
    from fabkit.fab.thicken.tile_edges import tile_edges

    mesh = tiling.generate(tiling.Section(pattern="soccer", curvature=1, edge_length=0.12))
    x, y = mesh.uv[:, 0], mesh.uv[:, 1]
    d = 1 + x * x + y * y
    s = 20.0
    V = s * np.c_[2 * x / d, 2 * y / d, (1 - x * x - y * y) / d]
    shell = thicken_offset(V, mesh.faces, T_MM)
    edges = tile_edges(mesh, between_tiles_only=True)
    assert len(edges.segments) == len(_between_tiles(mesh)) == len(tile_edges(mesh).segments)  # no outline
    sheets = shell_sheets(shell.vertices, len(V), one_side=True)
    ridges = ridges_on_shell(sheets, edges.paths, height_mm=H_MM, width_mm=W_MM)
    assert ridges.sides == 1
    labels = np.zeros(len(shell.faces), np.int32)
    Vu, Fu, Lu, status = union_labelled(shell.vertices, shell.faces, labels, ridges.parts, 1)
    assert status == "NoError"
    rep = inspect_solid(Vu, Fu)
    assert rep.bodies == 2 and rep.self_intersecting_pairs == 0  # the ball and its hollow
    radius = np.linalg.norm(Vu, axis=1)
    assert radius.max() >= s + T_MM / 2 + 0.95 * H_MM  # ridges outside
    assert radius.min() >= s - T_MM / 2 - 0.05  # a smooth inside (chords sag a hair)
    assert radius[np.unique(Fu[Lu == 1])].min() >= s - T_MM / 2 - 0.05


def test_emboss_on_the_outer_face_only_leaves_the_other_flat(flat):
    """emboss_sides: outer (a sheet lying on the bed): ridges on the side the normals point to, none on the other."""
    mesh, plain, both = flat
    emb = Embedding(positions=np.c_[mesh.uv, np.zeros(len(mesh.uv))], residual=np.zeros(len(mesh.springs)))
    sol = thicken_surface(
        mesh, emb, thickness_mm=T_MM, scale_mm=SCALE, emboss_height_mm=H_MM, emboss_width_mm=W_MM, emboss_sides="outer"
    )
    assert sol.info["emboss_sides"] == 1 and inspect_solid(sol.vertices, sol.faces).ok
    z = sol.vertices[:, 2]
    up = 1.0 if z.max() > -z.min() else -1.0  # the outer side: where the normals of the uv-plane's faces point
    assert up * z.max() == pytest.approx(T_MM / 2 + H_MM, abs=1e-6)
    assert -up * z.min() <= T_MM / 2 + 1e-6  # the other face is the plain wall's
    np.testing.assert_allclose(
        sol.info["volume_mm3"] - plain.info["volume_mm3"], 0.5 * (both.info["volume_mm3"] - plain.info["volume_mm3"]), rtol=1e-3
    )


def test_a_tube_of_convex_pieces_does_not_fold_through_itself_where_a_swept_tube_does():
    """A ridge whose path turns tighter than its section is wide: the swept tube's sides cross each
    other at the turn, the union of its segments' convex hulls does not; on a straight path the two
    tubes are the same solid (the section is convex)."""
    from fabkit.meshops.intersect import intersecting_pairs
    from fabkit.meshops.sweep import ring, tube, tube_of_hulls
    from fabkit.fab.thicken.emboss import ridge_profile

    section = ring(*ridge_profile(0.6, 1.2, 0.3))

    def mesh(solid):
        m = solid.to_mesh()
        return np.asarray(m.vert_properties)[:, :3].astype(np.float64), np.asarray(m.tri_verts).astype(np.int64)

    straight = np.column_stack([np.linspace(0, 10, 11), np.zeros(11), np.zeros(11)])
    up = np.tile([0.0, 0.0, 1.0], (11, 1))
    a, b = tube(straight, up, section), tube_of_hulls(straight, up, section)
    assert b.volume() == pytest.approx(a.volume(), rel=1e-9)

    # a hairpin: out along x, a turn of radius 0.2 mm (the section is 1.2 mm wide), back
    t = np.linspace(-np.pi / 2, np.pi / 2, 7)
    hairpin = np.concatenate([
        np.column_stack([np.linspace(-5, 0, 6)[:-1], np.full(5, -0.2), np.zeros(5)]),
        np.column_stack([0.2 * np.cos(t), 0.2 * np.sin(t), np.zeros(7)]),
        np.column_stack([np.linspace(0, -5, 6)[1:], np.full(5, 0.2), np.zeros(5)]),
    ])
    up = np.tile([0.0, 0.0, 1.0], (len(hairpin), 1))
    swept = tube(hairpin, up, section)
    assert len(intersecting_pairs(*mesh(swept))) > 0  # what the convex pieces are for
    hulls = tube_of_hulls(hairpin, up, section)
    assert hulls.status().name == "NoError" and len(hulls.decompose()) == 1
    assert len(intersecting_pairs(*mesh(hulls))) == 0
