"""Tree supports: branches that keep clear of the model, lean no more than allowed, merge, and stand on the bed."""

from __future__ import annotations

import numpy as np
import pytest

from fabkit.meshops.distance import points_to_mesh
from fabkit.fab.support.stand import StandOptions, stand
from fabkit.fab.support.trees import TreeOptions, chains, plan_trees
from fabkit.meshops import manifold as m3
from fabkit.mesh import Solid


def _arrays(man):
    return m3.to_arrays(man, precision="float32")


def _slab(size, at):
    return m3.cube(size).translate(at)


def _segments(tree):
    a, b = tree.points[tree.edges[:, 0]], tree.points[tree.edges[:, 1]]
    return a, b


def test_a_grid_of_points_under_a_roof_merges_into_few_trunks():
    """A roof 20 mm up, held at 25 points 5 mm apart: the branches meet on their way down."""
    V, F = _arrays(_slab((30.0, 30.0, 2.0), (-15.0, -15.0, 20.0)))
    g = np.linspace(-10.0, 10.0, 5)
    pts = np.array([(x, y, 20.0) for x in g for y in g])
    o = TreeOptions()
    tree = plan_trees(V, F, pts, options=o)
    assert len(tree.tips) == 25 and len(tree.held) == 25
    ends = tree.landing()
    assert ends["model"] == 0 and ends["base"] == 0
    assert 1 <= ends["bed"] <= 6  # 25 tips, a handful of trunks
    # every segment leans no more than the angle allowed (the last step onto the bed is upright)
    a, b = _segments(tree)
    d = a - b
    lean = np.degrees(np.arctan2(np.linalg.norm(d[:, :2], axis=1), d[:, 2]))
    assert np.all(d[:, 2] >= -1e-9)  # always downwards
    assert lean.max() <= o.angle_deg + 1.0
    # merged branches are wider than a tip's branch, never wider than a trunk (but for the feet, flared)
    feet = [n for n, kind in tree.ends.items() if kind == "bed"]
    branch = np.setdiff1d(np.arange(len(tree.points)), feet)
    assert tree.radius[branch].max() <= 0.5 * o.trunk_mm + 1e-9
    assert tree.radius[branch].max() > 0.5 * o.branch_mm
    assert np.all(tree.radius[feet] <= 2 * 0.5 * o.trunk_mm + 1e-9)
    np.testing.assert_allclose(tree.points[feet, 2], 0.0)  # the feet stand on the bed


def test_branches_keep_clear_of_the_model():
    """Under a roof with a shelf below it, no branch node comes nearer the model than its clearance allows."""
    roof = _slab((40.0, 40.0, 2.0), (-20.0, -20.0, 30.0))
    shelf = _slab((12.0, 40.0, 2.0), (-6.0, -20.0, 18.0))
    stem = _slab((4.0, 4.0, 30.0), (14.0, 14.0, 0.0))  # roof and shelf as one part, standing on the bed
    arm = _slab((20.0, 4.0, 2.0), (-6.0, 14.0, 18.0))
    V, F = _arrays(m3.union([roof, shelf, stem, arm]))
    g = np.linspace(-16.0, 10.0, 6)
    pts = np.array([(x, y, 30.0) for x in g for y in np.linspace(-16.0, 10.0, 6)])
    o = TreeOptions()
    tree = plan_trees(V, F, pts, options=o)
    # the branches start at tips on the model; from a head below each tip on they keep clear
    heads = set(tree.tips.tolist())
    child = dict(tree.edges.tolist())
    for t in tree.tips:
        heads.add(child.get(int(t), -1))
    ends = set(tree.ends)
    parents = {b: a for a, b in tree.edges.tolist()}
    landing = {parents.get(e) for e, k in tree.ends.items() if k == "model"}
    free = [i for i in range(len(tree.points)) if i not in heads and i not in ends and i not in landing]
    d = points_to_mesh(tree.points[free], V, F)
    slack = 0.5 * o.sample_mm + 1e-6  # distances are measured to surface samples this far apart
    assert np.all(d >= tree.radius[free] + o.clearance_mm - slack), d.min()


def test_a_shelf_in_the_way_is_gone_round_when_the_bed_can_be_reached():
    """Tips over a narrow shelf reach the bed round its sides: none lands on the shelf's top."""
    roof = _slab((40.0, 40.0, 2.0), (-20.0, -20.0, 40.0))
    shelf = _slab((8.0, 40.0, 2.0), (-4.0, -20.0, 25.0))
    post = _slab((4.0, 4.0, 25.0), (-2.0, 16.0, 0.0))
    V, F = _arrays(m3.union([roof, shelf, post]))
    pts = np.array([(0.0, y, 40.0) for y in np.linspace(-12.0, 8.0, 6)])  # straight over the shelf
    tree = plan_trees(V, F, pts, model=m3.from_arrays(V, F))
    assert tree.landing()["model"] == 0
    assert tree.landing()["bed"] >= 1


def test_a_point_just_above_the_model_gets_a_short_strut_onto_it():
    """With another sheet 3 mm below there is no way down: a short strut stands on that sheet, and says so."""
    upper = _slab((20.0, 20.0, 2.0), (-10.0, -10.0, 13.0))
    lower = _slab((60.0, 60.0, 2.0), (-30.0, -30.0, 8.0))
    wall = _slab((2.0, 20.0, 7.0), (9.0, -10.0, 8.0))
    V, F = _arrays(m3.union([upper, lower, wall]))
    tree = plan_trees(V, F, np.array([[0.0, 0.0, 13.0]]), model=m3.from_arrays(V, F))
    assert tree.landing() == {"bed": 0, "base": 0, "model": 1}
    end = next(n for n, k in tree.ends.items() if k == "model")
    assert tree.points[end, 2] < 10.0  # into the lower sheet's top (z 10)
    assert tree.points[end, 2] > 8.0


def test_chains_cover_every_segment_once():
    V, F = _arrays(_slab((30.0, 30.0, 2.0), (-15.0, -15.0, 20.0)))
    g = np.linspace(-10.0, 10.0, 4)
    tree = plan_trees(V, F, np.array([(x, y, 20.0) for x in g for y in g]))
    runs = chains(tree)
    covered = sorted((int(p[i]), int(p[i + 1])) for p in runs for i in range(len(p) - 1))
    assert covered == sorted(map(tuple, tree.edges.tolist()))


@pytest.mark.parametrize("base", ["plate", "pedestal", "none"])
def test_tree_supports_make_one_clean_body(base):
    """A mushroom held by trees: one closed body on the bed, every contact under the cap, fewer feet than tips."""
    from tests.test_support import check_body

    cap = m3.cylinder(4, 15, 15, 48).translate((0, 0, 12))
    stem = m3.cylinder(13, 4, 4, 32)
    V, F = _arrays(cap + stem)
    s = stand(Solid(V, F), StandOptions(base=base, supports="auto", orient="none"))
    check_body(s)
    contacts = np.array(s.info["contacts_mm"])
    assert len(contacts) == s.info["supports"] > 10
    lift = s.vertices[:, 2].max() - 16.0  # how far the mushroom (cap top at 16) was raised onto its base
    under_cap = np.isclose(contacts[:, 2], 12.0 + lift)
    under_stem = np.isclose(contacts[:, 2], lift) & (np.linalg.norm(contacts[:, :2], axis=1) > 2.9)  # round a pedestal's column
    assert np.all(under_cap | under_stem) and under_cap.sum() > 10
    landing = s.info["supports_landing"]
    assert landing["model"] == 0
    assert 0 < landing["bed"] + landing["base"] < len(contacts)
    assert s.info["overhang_area_mm2"]["unsupported"] < 0.1 * s.info["overhang_area_mm2"]["before"]


def test_a_straight_branch_is_one_tube_and_a_bend_keeps_its_ring():
    """_fewer_rings keeps both ends, the bend and where the taper changes; drops the rest."""
    from fabkit.fab.support.trees import RING_TOLERANCE_MM, _fewer_rings

    z = np.linspace(0.0, 50.0, 101)
    straight = np.column_stack([np.zeros_like(z), np.zeros_like(z), z])
    np.testing.assert_array_equal(_fewer_rings(straight, np.full(101, 0.5)), [0, 100])
    np.testing.assert_array_equal(_fewer_rings(straight, np.linspace(1.0, 0.5, 101)), [0, 100])  # a linear taper
    bent = straight.copy()
    bent[50:, 0] = 0.5 * (z[50:] - 25.0)  # leans from node 50 on
    assert set(_fewer_rings(bent, np.full(101, 0.5))) == {0, 50, 100}
    kinked = np.full(101, 0.5)
    kinked[60:] = 0.5 + 10 * RING_TOLERANCE_MM  # the radius steps at node 60
    assert {59, 60} <= set(_fewer_rings(straight, kinked))


def test_a_thick_branch_leaning_into_its_foot_stops_at_the_bed():
    """A trunk 3.5 mm wide that steps 0.06 mm sideways just above its foot tilts that ring 44 degrees.

    Its low side would reach 0.09 mm below the bed and the whole print would
    stand on it, the base lifted off the bed. The parts are cut at z = 0.
    """
    from fabkit.fab.support.trees import Tree, tree_parts

    tree = Tree(
        points=np.array([(0.0, 0.0, 10.0), (0.0, 0.0, 1.066), (0.063, 0.0, 1.0), (0.063, 0.0, 0.0)]),
        radius=np.array([0.5, 1.75, 1.75, 3.5]),
        edges=np.array([(0, 1), (1, 2), (2, 3)]),
        tips=np.array([0]),
        ends={3: "bed"},
    )
    united = m3.union(tree_parts(tree, segments=8))
    lo = united.bounding_box()
    assert lo[2] == pytest.approx(0.0, abs=1e-6)
    V, F = _arrays(united)
    flat = np.all(np.abs(V[F, 2]) < 1e-6, axis=1)
    assert flat.sum() >= 6  # the foot stands on the bed on a face of its own
