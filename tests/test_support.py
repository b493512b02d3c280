"""The support stage: orientation, base kinds, struts; one manifold body standing on z = 0."""

from __future__ import annotations

import numpy as np
import pytest

from fabkit.artifact import Artifact
from fabkit.errors import StageFailed
from fabkit.fab.support.base import BaseOptions
from fabkit.meshops.intersect import intersecting_pairs
from fabkit.fab.support.struts import StrutOptions
from fabkit.fab.support.stand import StandOptions, stand
from fabkit.mesh import Solid
from fabkit.progress import NullProgress
from fabkit.stages import support as stage


def _solid(man, labels_by_z: float | None = None, names=None) -> Solid:
    from fabkit.meshops import manifold as m3

    V, F = m3.to_arrays(man, precision="float32")
    labels = None
    if labels_by_z is not None:
        labels = (V[F].mean(axis=1)[:, 2] > labels_by_z).astype(np.int32)
    info = {"label_names": names} if names else {}
    return Solid(V, F, face_labels=labels, info=info)


@pytest.fixture(scope="module")
def mushroom() -> Solid:
    """A cap (radius 15, 4 high) on a stem (radius 4, 12 high): the cap's underside overhangs."""
    from fabkit.meshops import manifold as m3

    cap = m3.cylinder(4, 15, 15, 48).translate((0, 0, 12))
    stem = m3.cylinder(13, 4, 4, 32)
    return _solid(cap + stem, labels_by_z=12.5, names=["stem", "cap"])


@pytest.fixture(scope="module")
def tube() -> Solid:
    """A tube (radii 10 and 8, 20 high) flaring to radius 14 at the top: stands on its rim."""
    from fabkit.meshops import manifold as m3

    outer = m3.cylinder(20, 10, 14, 48)
    inner = m3.cylinder(20.2, 8, 12.1, 48).translate((0, 0, -0.1))
    return _solid(outer - inner)


def check_body(s: Solid, self_intersections: bool = False) -> "object":
    """Assert what the stage promises of every output; returns the manifold.

    The self-intersection test is optional: it takes seconds on meshes with
    long thin triangles (plates, struts).
    """
    from fabkit.meshops import manifold as m3

    man = m3.from_arrays(s.vertices, s.faces, precision="float32")  # raises unless it is a closed manifold
    assert len(m3.shells(man)) == 1
    assert s.vertices[:, 2].min() == 0.0
    # an STL stores float32: no two vertices may weld together there
    assert len(np.unique(s.vertices.astype(np.float32), axis=0)) == len(s.vertices)
    # no slivers: every face stands taller than the weld tolerance over its longest edge
    from fabkit.constants import TOL
    from fabkit.meshops.repair import needle_faces

    assert len(needle_faces(s.vertices, s.faces, TOL.weld_mm)) == 0
    if self_intersections:
        assert len(intersecting_pairs(s.vertices, s.faces)) == 0
    assert len(s.face_labels) == len(s.faces)
    return man


@pytest.mark.parametrize("base", ["plate", "pedestal", "rim", "none"])
def test_mushroom_gets_struts_and_stays_one_body(mushroom, base):
    opts = StandOptions(base=base, supports="struts", orient="none")
    s = stand(mushroom, opts)
    man = check_body(s)
    assert s.info["supports"] >= 10
    assert s.info["overhang_area_mm2"]["before"] > 600
    # struts reach every 4 mm cube of the overhang: little is left unsupported
    assert s.info["overhang_area_mm2"]["unsupported"] < 0.1 * s.info["overhang_area_mm2"]["before"]
    assert man.volume() > np.pi * (15**2 * 4 + 4**2 * 12) * 0.98
    names = s.info["label_names"]
    assert names[:2] == ["stem", "cap"] and names[-1] == "supports"
    assert ("base" in names) == (base != "none")
    # the model's faces keep their labels; the base and supports get their own
    counts = np.bincount(s.face_labels, minlength=len(names))
    assert (counts > 0).all()
    cap_faces = s.face_labels == 1
    assert s.vertices[s.faces[cap_faces], 2].min() >= s.vertices[s.faces[s.face_labels == 0], 2].min()


@pytest.mark.slow
@pytest.mark.parametrize("base", ["plate", "pedestal", "rim", "none"])
def test_struts_and_base_do_not_self_intersect(mushroom, base):
    s = stand(mushroom, StandOptions(base=base, supports="struts", orient="none"))
    check_body(s, self_intersections=True)


def test_struts_start_under_the_overhang_and_reach_down(mushroom):
    s = stand(mushroom, StandOptions(base="none", supports="struts", orient="none", strut_options=StrutOptions(tip_mm=0.4)))
    strut = s.face_labels == s.info["label_names"].index("supports")
    zs = s.vertices[s.faces[strut], 2]
    r = np.linalg.norm(s.vertices[s.faces[strut]][..., :2], axis=-1)
    assert zs.min() == 0.0  # on the bed
    # the cap's underside is at 12 (the stem stands on z = 0); tips sink 0.2 mm into it
    assert zs.max() == pytest.approx(12.0 + 0.2, abs=1e-3)
    assert r.max() <= 15.0 + 1.0  # under the cap (feet are 2 pillar diameters wide)
    assert s.info["supports_landing"]["bed"] == s.info["supports"]


def test_no_base_no_supports_is_the_input_moved(mushroom):
    s = stand(mushroom, StandOptions(base="none", supports="none", orient="none"))
    check_body(s)
    assert len(s.faces) == len(mushroom.faces)
    np.testing.assert_allclose(np.sort(s.vertices[:, 2]), np.sort(mushroom.vertices[:, 2] - mushroom.vertices[:, 2].min()), atol=1e-5)
    np.testing.assert_array_equal(np.bincount(s.face_labels), np.bincount(mushroom.face_labels))
    assert s.info["supports"] == 0 and s.info["label_names"] == ["stem", "cap"]


def test_input_is_not_modified(mushroom):
    before = (mushroom.vertices.copy(), mushroom.faces.copy(), mushroom.face_labels.copy(), dict(mushroom.info))
    stand(mushroom, StandOptions(base="plate", supports="auto", orient="auto"))
    np.testing.assert_array_equal(mushroom.vertices, before[0])
    np.testing.assert_array_equal(mushroom.faces, before[1])
    np.testing.assert_array_equal(mushroom.face_labels, before[2])
    assert mushroom.info == before[3]


def test_auto_orientation_flips_the_mushroom_and_needs_no_struts(mushroom):
    s = stand(mushroom, StandOptions(base="plate", supports="auto", orient="auto"))
    check_body(s)
    R = np.array(s.info["orientation"]["matrix"])
    np.testing.assert_allclose(R @ [0, 0, 1], [0, 0, -1], atol=1e-6)
    assert s.info["supports"] == 0
    assert s.info["overhang_area_mm2"]["before"] == pytest.approx(0.0, abs=1e-6)


def test_orientation_in_degrees(mushroom):
    s = stand(mushroom, StandOptions(base="none", supports="none", orient=(90.0, 0.0, 0.0)))
    check_body(s)
    ext = s.info["extents_mm"]
    # stem along -y after 90 degrees about x: the print is 30 (cap) by 16 (height) by 30
    np.testing.assert_allclose(ext, [30.0, 16.0, 30.0], atol=0.1)
    np.testing.assert_allclose(s.info["orientation"]["euler_deg"], [90.0, 0.0, 0.0], atol=1e-9)


def test_plate_is_under_the_shadow_and_the_model_sinks_into_it(mushroom):
    bo = BaseOptions(base_height_mm=2.0, base_margin_mm=3.0)
    s = stand(mushroom, StandOptions(base="plate", supports="none", orient="none", base_options=bo))
    check_body(s)
    info = s.info["base"]
    # convex hull of the 48-gon of radius 15, widened by 3 mm: close to a disk of radius 18
    assert info["area_mm2"] == pytest.approx(np.pi * 18**2, rel=0.01)
    # the model's faces inside the plate are gone: what remains starts at the plate's top
    model = s.face_labels < 2
    assert s.vertices[s.faces[model], 2].min() == pytest.approx(2.0, abs=1e-4)
    assert info["overlap_mm"] > 0
    assert s.info["extents_mm"][2] == pytest.approx(16.0 + 2.0 - info["overlap_mm"], abs=1e-4)


def test_base_sink_mm_sinks_the_model_deeper_into_a_thicker_plate(mushroom):
    """support.base_sink_mm: the plate holds the model's lowest part; the sink is at most half the plate."""
    for height, sink, expected in ((5.0, 2.5, 2.5), (4.0, 3.0, 2.0)):
        params = stage.Section(base="plate", supports="none", orient="none", base_height_mm=height, base_sink_mm=sink).model_dump(mode="json")
        s = Solid.from_artifact(stage.run(params, {"simplify": mushroom.to_artifact()}, NullProgress()))
        check_body(s)
        assert s.info["base"]["overlap_mm"] == pytest.approx(expected)
        assert s.info["extents_mm"][2] == pytest.approx(16.0 + height - expected, abs=1e-4)


def test_pedestal_column_reaches_the_model(mushroom):
    bo = BaseOptions(base_height_mm=2.0, column_height_mm=10.0, column_diameter_mm=5.0, foot_diameter_mm=25.0)
    s = stand(mushroom, StandOptions(base="pedestal", supports="none", orient="none", base_options=bo))
    man = check_body(s)  # one body: the column has merged into the stem
    model = s.face_labels < 2
    assert s.vertices[s.faces[model], 2].min() == pytest.approx(12.0, abs=1e-4)
    assert s.info["extents_mm"][2] == pytest.approx(12.0 + 16.0, abs=1e-4)
    assert s.info["extents_mm"][0] == pytest.approx(30.0, abs=1e-3)  # the cap is wider than the 25 mm foot
    col = np.pi * 2.5**2
    expected = np.pi * (15**2 * 4 + 4**2 * 12) + np.pi * 12.5**2 * 2 + col * 10
    assert man.volume() == pytest.approx(expected, rel=0.02)


def test_rim_is_a_ring_under_the_lowest_boundary(tube):
    bo = BaseOptions(base_height_mm=1.5, base_margin_mm=2.0, rim_probe_mm=0.5)
    s = stand(tube, StandOptions(base="rim", supports="none", orient="none", base_options=bo))
    check_body(s)
    # the tube's foot is the annulus between radii 8 and 10; widened by 2 mm: 6 to 12
    area = s.info["base"]["area_mm2"]
    assert area == pytest.approx(np.pi * (12**2 - 6**2), rel=0.03)
    # nothing of the ring inside radius 6 - 0.1 mm: the tube stays open
    base = s.face_labels == s.info["label_names"].index("base")
    r = np.linalg.norm(s.vertices[s.faces[base]][..., :2], axis=-1)
    assert r.min() > 5.9 and r.max() < 12.1


def test_stage_run_returns_a_solid_artifact(mushroom):
    params = stage.params(type("R", (), {"support": stage.Section(orient="none", base="plate")})())
    art = stage.run(params, {"simplify": mushroom.to_artifact()}, NullProgress())
    assert isinstance(art, Artifact)
    s = Solid.from_artifact(art)
    check_body(s)
    for key in ("orientation", "base", "supports", "overhang_area_mm2", "contact_area_mm2", "extents_mm", "label_names"):
        assert key in s.info
    assert s.info["supports"] > 0  # supports default to auto


def test_section_refuses_bad_values():
    from pydantic import ValidationError

    with pytest.raises(ValidationError):
        stage.Section(base="raft")
    with pytest.raises(ValidationError):
        stage.Section(orient=[0, 90])
    with pytest.raises(ValidationError):
        stage.Section(overhang_deg=90)
    assert stage.Section(orient=[0, 90, 0]).orient == [0.0, 90.0, 0.0]


@pytest.mark.parametrize(
    "settings, expected",
    [
        ({}, 45.0),  # fdm's limit
        ({"validate": {"printer": {"profile": "resin"}}}, 30.0),  # resin's: validate checks at 30
        ({"validate": {"printer": {"overhang_deg": 55}}}, 55.0),  # an overridden printer limit
        ({"validate": {"printer": {"profile": "resin"}}, "support": {"overhang_deg": 40}}, 40.0),  # the recipe's own
    ],
)
def test_supports_hold_what_validate_calls_an_overhang(settings, expected):
    from fabkit.recipe import load_recipe
    from fabkit.stages import validate

    data = {"name": "t", "surface": {"kind": "disk", "radius": 1, "edge_length": 0.2}, **settings}
    recipe = load_recipe(None, data=data)
    assert stage.params(recipe)["overhang_deg"] == expected
    assert validate.params(recipe)["handoff_overhang_deg"] is None
    slicer = load_recipe(None, overrides=["support.supports=slicer"], data=data)
    assert validate.params(slicer)["handoff_overhang_deg"] == expected


def test_open_mesh_is_refused():
    V = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]], float)
    F = np.array([[0, 2, 1], [0, 1, 3], [0, 3, 2]])  # one face missing
    with pytest.raises(StageFailed, match="not a closed manifold"):
        stand(Solid(V, F), StandOptions(base="none", supports="none", orient="none"))


def test_local_minimum_gets_a_strut():
    """A cone hanging tip-down over a plate: no face overhangs at 45 degrees, but the tip needs holding."""
    from fabkit.meshops import manifold as m3

    cone = m3.cylinder(10, 0.0, 8.0, 32).translate((0, 0, 5))  # sides 38.7 degrees from vertical
    block = m3.cube((4, 4, 30)).translate((20, -2, 0))
    arm = m3.cube((24, 4, 3)).translate((0, -2, 14))
    solid = _solid(cone + block + arm)
    lo, hi = solid.vertices.min(axis=0), solid.vertices.max(axis=0)
    tip_xy = -0.5 * (lo[:2] + hi[:2])  # the tip (0, 0) once the print is centred
    s = stand(solid, StandOptions(base="plate", supports="auto", orient="none"))
    check_body(s)
    strut = s.face_labels == s.info["label_names"].index("supports")
    xy = s.vertices[s.faces[strut]][..., :2].reshape(-1, 2)
    assert np.min(np.linalg.norm(xy - tip_xy, axis=1)) < 0.5


def _ruffled_disk():
    """A 2 mm thick disk of radius 30 whose height waves 5 times around: overhangs everywhere below."""
    from fabkit.meshops import manifold as m3

    def ruffle(v):
        x, y, z = v
        r, th = np.hypot(x, y), np.arctan2(y, x)
        return (x, y, z + 8 * (r / 30) ** 2 * np.sin(5 * th))

    return m3.cylinder(2, 30, 30, 96).refine_to_length(3.0).warp(ruffle)


def test_struts_can_land_on_the_model():
    """A tunnel: the roof's underside is held from the floor, where no branch can lean out to the bed.

    A torus standing upright, stretched along y to 36 mm deep: from the middle
    of its 18 mm high hole a branch at 44 degrees reaches 17 mm sideways, not
    out of it. (A thin torus's roof gets its branches round the tube to the bed.)
    """
    from fabkit.meshops import manifold as m3

    torus = m3.revolve(m3.circle(3, 24).translate((12, 0)), 48).rotate((90, 0, 0)).scale((1, 6, 1))
    s = stand(_solid(torus), StandOptions(base="none", supports="auto", orient="none"))
    check_body(s)
    assert s.info["supports_landing"]["model"] > 0
    assert s.info["supports_landing"]["bed"] > 0


@pytest.mark.parametrize("base", ["pedestal", "rim"])
def test_pedestal_and_rim_auto_keep_the_model_upright_or_flip_it(base):
    s = stand(_solid(_ruffled_disk()), StandOptions(base=base, supports="none", orient="auto"))
    R = np.array(s.info["orientation"]["matrix"])
    assert abs((R @ [0, 0, 1])[2]) == pytest.approx(1.0)


def test_rim_auto_stands_a_flared_tube_on_its_wide_end(tube):
    """Neither end overhangs (the walls lean 11 degrees): the wider ring, more contact, goes down."""
    s = stand(tube, StandOptions(base="rim", supports="none", orient="auto"))
    R = np.array(s.info["orientation"]["matrix"])
    np.testing.assert_allclose(R @ [0, 0, 1], [0, 0, -1], atol=1e-9)  # turned over: flare down
    assert s.info["overhang_area_mm2"]["before"] == pytest.approx(0.0, abs=1e-6)
    # the ring under it: the flare's annulus (radii 12.1 and 14) widened by 3 mm on each side
    assert s.info["base"]["area_mm2"] == pytest.approx(np.pi * (17**2 - 9.1**2), rel=0.04)


def test_output_is_slicer_ready(tmp_path):
    """Ruffled disk on a plate with struts: what PrusaSlicer, admesh and trimesh say of the STL."""
    import shutil
    import subprocess
    import re

    import trimesh

    from fabkit.io.stl import stl_bytes

    s = stand(_solid(_ruffled_disk()), StandOptions(base="plate", supports="auto", orient="none"))
    check_body(s)
    assert s.info["supports"] > 100
    path = tmp_path / "ruffle.stl"
    path.write_bytes(stl_bytes(s.vertices, s.faces))
    mesh = trimesh.load_mesh(path, process=True)
    assert mesh.is_volume
    assert mesh.bounds[0, 2] == 0.0
    if shutil.which("prusa-slicer"):
        out = subprocess.run(["prusa-slicer", "--info", str(path)], capture_output=True, encoding="utf-8", errors="replace", timeout=120).stdout
        info = dict(re.findall(r"^(\w+) = +(.*)$", out, flags=re.M))
        assert info["manifold"] == "yes" and int(info["number_of_parts"]) == 1
        assert float(info["min_z"]) == 0.0
    if shutil.which("admesh"):
        out = subprocess.run(["admesh", str(path)], capture_output=True, encoding="utf-8", errors="replace", timeout=120).stdout
        stats = dict(re.findall(r"^([A-Za-z][A-Za-z ]*?)\s*:\s+(\d+)(?:\s|$)", out, flags=re.M))
        for key in ("Edges fixed", "Facets reversed", "Backwards edges", "Degenerate facets"):
            assert int(stats[key]) == 0, (key, stats[key])


@pytest.mark.slow
def test_prusaslicer_slices_a_supported_print(tmp_path):
    import shutil
    import subprocess

    from fabkit.meshops import manifold as m3

    from fabkit.io.stl import stl_bytes

    if shutil.which("prusa-slicer") is None:
        pytest.skip("prusa-slicer not installed")
    cap = m3.cylinder(2, 8, 8, 32).translate((0, 0, 6))
    stem = m3.cylinder(7, 2.5, 2.5, 24)
    s = stand(_solid(cap + stem), StandOptions(base="plate", supports="auto", orient="none"))
    assert s.info["supports"] > 5
    stl, gcode = tmp_path / "mini.stl", tmp_path / "mini.gcode"
    stl.write_bytes(stl_bytes(s.vertices, s.faces))
    out = subprocess.run(
        ["prusa-slicer", "--export-gcode", "--output", str(gcode), str(stl)], capture_output=True, encoding="utf-8", errors="replace", timeout=300
    )
    assert out.returncode == 0, out.stderr[-2000:]
    text = gcode.read_text(errors="replace")
    assert "; estimated printing time" in text
    import re

    layer = float(re.search(r"^; layer_height = ([0-9.]+)", text, flags=re.M).group(1))
    height = s.info["extents_mm"][2]
    assert abs(text.count(";LAYER_CHANGE") - height / layer) <= 2  # every layer of the print is sliced


@pytest.mark.parametrize("bottom,z_bottom", [("bed", 0.0), ("base", 2.0), ("model", 3.0)])
@pytest.mark.parametrize("z_top", [0.3, 1.0, 4.0, 20.0])
def test_strut_profile_is_a_proper_outline(bottom, z_bottom, z_top):
    """Revolved, the outline is one solid whose volume matches Pappus' theorem."""
    from fabkit.meshops import manifold as m3

    from fabkit.fab.support.struts import strut_profile, strut_solid

    z_top = z_bottom + z_top
    so = StrutOptions(circular_segments=64)
    prof = strut_profile(z_top, z_bottom, bottom, so)
    assert (prof[:, 0] >= 0).all()
    x, y = prof[:, 0], prof[:, 1]
    signed = 0.5 * np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y)
    assert signed > 0  # counter-clockwise
    cx = np.sum((x + np.roll(x, -1)) * (x * np.roll(y, -1) - np.roll(x, -1) * y)) / (6 * signed)
    solid = strut_solid(np.array([1.0, 2.0, z_top]), z_bottom, bottom, so)
    assert m3.status(solid) == m3.OK and len(m3.shells(solid)) == 1
    polygon = 0.5 * 64 * np.sin(2 * np.pi / 64) / np.pi  # 64-gon against the circle
    assert solid.volume() == pytest.approx(2 * np.pi * cx * signed * polygon, rel=2e-3)
    lo = solid.bounding_box()
    assert lo[5] == pytest.approx(z_top + 0.5 * so.tip_mm)  # the tip sinks half its diameter in
    if bottom == "bed":
        assert lo[2] == 0.0


def test_inside_polygons_even_odd():
    from fabkit.fab.support.base import inside_polygons

    outer = np.array([[0, 0], [10, 0], [10, 10], [0, 10]], float)
    hole = np.array([[3, 3], [3, 7], [7, 7], [7, 3]], float)
    pts = np.array([[1, 1], [5, 5], [9, 5], [11, 5], [-1, -1], [5, 2.9]])
    np.testing.assert_array_equal(inside_polygons(pts, [outer, hole]), [True, False, True, False, False, True])


def test_inside_polygons_on_a_grid_is_the_pointwise_test_row_by_row():
    """A grid's points (the tree supports' reach map asks for 240 000 a level) are cut row by row: the same answer.

    The rows run through the polygons' vertices and along their edges, where
    an even-odd test is most easily off by one.
    """
    from fabkit.fab.support.base import inside_polygons

    t = np.linspace(0.0, 2 * np.pi, 37)[:-1]
    star = np.column_stack([(6 + 3 * np.cos(5 * t)) * np.cos(t), (6 + 3 * np.sin(7 * t)) * np.sin(t)])
    hole = np.array([[-2, -2], [-2, 2], [2, 2], [2, -2]], float)
    g = np.arange(-10.0, 10.25, 0.25)
    gx, gy = np.meshgrid(g, np.r_[g, star[:5, 1]])
    grid = np.column_stack([gx.ravel(), gy.ravel()])
    rowwise = inside_polygons(grid, [star, hole])
    pointwise = np.array([inside_polygons(q[None], [star, hole])[0] for q in grid])
    np.testing.assert_array_equal(rowwise, pointwise)
    assert 0.2 < rowwise.mean() < 0.6  # the star, less its hole, covers part of the grid


def test_struts_beside_a_pedestal_foot_stay_clear_of_it(mushroom):
    """A foot on the bed must not share the pedestal foot's bottom plane: struts there move off it."""
    bo = BaseOptions(foot_diameter_mm=24.0)  # the cap (radius 15) reaches 3 mm past the foot
    s = stand(mushroom, StandOptions(base="pedestal", supports="struts", orient="none", base_options=bo))
    check_body(s)
    assert s.info["supports_landing"]["bed"] > 0
    strut = s.face_labels == s.info["label_names"].index("supports")
    on_bed = strut[:, None] & (s.vertices[s.faces][..., 2] == 0.0)
    r = np.linalg.norm(s.vertices[s.faces][on_bed][:, :2] - np.array(s.info["base"]["column_xy_mm"]), axis=1)
    assert len(r) and r.min() > 12.0  # no strut foot within the pedestal's foot (radius 12)


def test_collapse_tiny_edges_restores_a_float32_safe_tetrahedron():
    from fabkit.meshops.repair import collapse_tiny_edges, float32_collisions, is_manifold

    V = np.array([[0, 0, 0], [10, 0, 0], [0, 10, 0], [0, 0, 10]], float) + 20.0
    # split edge 0-1 half a micrometre from vertex 0: faces (0, 2, 1) and (0, 1, 3) each become two
    V5 = np.vstack([V, V[0] + [5e-7, 0, 0]])
    F5 = np.array([[0, 2, 4], [4, 2, 1], [0, 4, 3], [4, 1, 3], [0, 3, 2], [1, 2, 3]])
    assert is_manifold(V5, F5)
    assert len(float32_collisions(V5)) == 2
    Vc, Fc, kept = collapse_tiny_edges(V5, F5)
    assert len(Vc) == 4 and len(Fc) == 4 and is_manifold(Vc, Fc)
    assert not len(float32_collisions(Vc))
    np.testing.assert_array_equal(kept, [1, 3, 4, 5])  # the two faces on the tiny edge are gone


def test_repair_slivers_flips_a_needle():
    from fabkit.meshops.repair import _repair_rounds, is_manifold, needle_faces, repair_slivers

    V = np.array([[0, 0, 0], [10, 0, 0], [0, 10, 0], [0, 0, 10]], float) + 20.0
    # face (1, 2, 3) split at p, a micrometre off its edge 1-2: (1, 2, p) is a needle
    p = 0.5 * (V[1] + V[2]) + 1e-4 * (V[3] - 0.5 * (V[1] + V[2])) / np.linalg.norm(V[3] - 0.5 * (V[1] + V[2]))
    V5 = np.vstack([V, p])
    F5 = np.array([[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 4], [2, 3, 4], [3, 1, 4]])
    assert is_manifold(V5, F5)
    assert needle_faces(V5, F5, 1e-3).tolist() == [3]
    Vr, Fr, kept = repair_slivers(V5, F5, 1e-3)
    assert len(Fr) == 6 and is_manifold(Vr, Fr)
    assert len(needle_faces(Vr, Fr, 1e-3)) == 0
    np.testing.assert_array_equal(np.sort(kept), np.arange(6))

    def vol(V, F):
        return np.einsum("ij,ij->i", V[F[:, 0]], np.cross(V[F[:, 1]], V[F[:, 2]])).sum() / 6

    assert vol(Vr, Fr) == pytest.approx(1000 / 6, rel=1e-5)  # the tetrahedron, moved by a micrometre at most
    # the vertices round a place the repair must leave alone are not touched
    Vf, Ff, _ = _repair_rounds(V5, F5, 1e-3, 4, frozen=np.array([False, False, False, False, True]))
    np.testing.assert_array_equal(Ff, F5)
    np.testing.assert_array_equal(Vf, V5)


def test_crossings_made_counts_only_what_a_repair_changed():
    """A face the repair moved through another is found; a crossing already there is not."""
    from fabkit.meshops.repair import crossings_made

    # two separate squares 1 apart in z, and a triangle already piercing the lower one
    sq = np.array([[0, 0, 0], [4, 0, 0], [4, 4, 0], [0, 4, 0]], float)
    V = np.vstack([sq, sq + [0, 0, 1], [[8, 1, -1], [9, 1, 1], [8, 2, 1]], sq + [6, 0, 0]])
    F = np.array([[0, 1, 2], [0, 2, 3], [4, 5, 6], [4, 6, 7], [8, 9, 10], [11, 12, 13], [11, 13, 14]])
    kept = np.arange(len(F))
    assert len(crossings_made(V, F, V.copy(), F.copy(), kept)) == 0  # nothing changed, nothing counted
    moved = V.copy()
    moved[6] = (3, 3, -1)  # a corner of the upper square pushed through the lower one
    pairs = crossings_made(V, F, moved, F.copy(), kept)
    assert len(pairs) > 0 and set(pairs.ravel()) & {2, 3} and set(pairs.ravel()) & {0, 1}
    assert not set(pairs.ravel()) & {4, 5, 6}  # the old crossing of the triangle is not the repair's


def test_union_problem_names_thin_faces_and_float32_twins():
    from fabkit.fab.support.stand import _union_problem

    V = np.array([[0, 0, 0], [10, 0, 0], [0, 10, 0], [0, 0, 10]], float)
    F = np.array([[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]])
    assert _union_problem(V, F) is None
    needle = np.vstack([V, [[5, 5, 1e-6], [20, 0, 0]]])
    msg = _union_problem(needle, np.vstack([F, [[1, 2, 4]]]))
    assert msg is not None and "thinner than" in msg
    twins = np.vstack([V, V[1] + [1e-9, 0, 0]])  # the same point once stored as float32
    msg = _union_problem(twins, F)
    assert msg is not None and "float32" in msg


@pytest.mark.slow
@pytest.mark.parametrize("base", ["plate", "pedestal", "none"])
def test_validate_finds_nothing_hanging_free(base):
    """The report's own overhang and island checks pass on a supported ruffled disk."""
    from fabkit.constants import PRINTER_PROFILES
    from fabkit.report.checks.layers import check_islands
    from fabkit.report.checks.walls import check_overhang
    from fabkit.report.validate import print_mesh

    opts = StandOptions(base=base, supports="auto", orient="none")
    s = stand(_solid(_ruffled_disk()), opts)
    pm = print_mesh(s)
    pm.anchor_reach_mm = opts.strut_options.spacing_mm
    printer = PRINTER_PROFILES["fdm"]
    over = check_overhang(pm, printer).entry
    # nothing fails; at most a few probes beside the contacts (where the union turned the model's faces
    # a degree or two steeper, and manifold3d 3.5 and 4 cut them differently) hang free, under 1 mm^2 in all
    assert over["status"] in ("pass", "warn") and over["value"] < 1.0, over["message"]
    assert check_islands(pm, printer).entry["status"] == "pass"
    # and without struts the same checks do fail: they can tell
    bare = print_mesh(stand(_solid(_ruffled_disk()), StandOptions(base=base, supports="none", orient="none")))
    assert check_overhang(bare, printer).entry["status"] == "fail"


def test_recipe_section_round_trips_through_the_loader():
    """A recipe's support section, as YAML gives it, reaches the stage unchanged (its overhang limit resolved)."""
    import json

    from fabkit.errors import RecipeError
    from fabkit.recipe import load_recipe

    data = {"surface": {"kind": "disk", "radius": 1.0, "edge_length": 0.2}, "support": {"orient": [0, 90, 0], "base": "rim"}}
    recipe = load_recipe(None, data=data)
    params = json.loads(json.dumps(stage.params(recipe)))
    assert params["orient"] == [0.0, 90.0, 0.0] and params["base"] == "rim" and params["supports"] == "auto"
    assert recipe.support.overhang_deg is None and params["overhang_deg"] == 45.0
    assert stage.Section(**params) == recipe.support.model_copy(update={"overhang_deg": 45.0})
    with pytest.raises(RecipeError, match="support.base"):
        load_recipe(None, data={**data, "support": {"base": "raft"}})
    recipe = load_recipe(None, data=data, overrides=["support.orient=none"])
    assert stage.params(recipe)["orient"] == "none"


def test_flat_lays_a_ruffled_disk_down():
    s = stand(_solid(_ruffled_disk()), StandOptions(base="plate", supports="auto", orient="flat"))
    check_body(s)
    ext = s.info["extents_mm"]
    # the disk (60 mm across, waving 16 mm) lies flat on its 2 mm plate: low, not standing on edge
    assert ext[2] < 22 and min(ext[0], ext[1]) > 55


def test_bed_feet_are_kept_apart_so_their_union_has_no_slivers():
    """Feet that would touch in the bed's plane shrink; pillars that would touch lose the higher strut."""
    from fabkit.meshops import manifold as m3

    from fabkit.meshops.intersect import intersecting_pairs
    from fabkit.fab.support.struts import StrutOptions, strut_solid
    from fabkit.fab.support.stand import FOOT_GAP_MM, Strut, space_bed_feet

    so = StrutOptions(pillar_mm=2.0)
    struts = [
        Strut(np.array([0.0, 0.0, 10.0]), 0.0, "bed"),
        Strut(np.array([3.0, 0.0, 12.0]), 0.0, "bed"),  # feet of radius 2 would overlap by 1 mm
        Strut(np.array([3.5, 1.0, 15.0]), 0.0, "bed"),  # its pillar would touch the one above: dropped
        Strut(np.array([20.0, 0.0, 8.0]), 0.0, "bed"),  # alone: full foot
        Strut(np.array([0.5, 0.5, 20.0]), 10.0, "model"),  # not on the bed: untouched
    ]
    kept, dropped = space_bed_feet(struts, so)
    assert dropped == 1
    tops = [tuple(s.top) for s in kept]
    assert (3.5, 1.0, 15.0) not in tops and len(kept) == 4
    feet = {tuple(s.top): s.foot_mm for s in kept if s.bottom == "bed"}
    assert feet[(20.0, 0.0, 8.0)] == so.pillar_mm
    assert feet[(0.0, 0.0, 10.0)] + feet[(3.0, 0.0, 12.0)] <= 3.0 - 2 * FOOT_GAP_MM + 1e-9
    bed = [s for s in kept if s.bottom == "bed"]
    united = m3.union([strut_solid(s.top, s.bottom_z, s.bottom, so, foot_mm=s.foot_mm) for s in bed])
    V, F = m3.to_arrays(united)
    assert len(intersecting_pairs(V, F)) == 0
    assert len(m3.shells(united)) == 3  # three separate struts: the feet do not meet


def test_a_drip_just_beside_the_pedestal_foot_is_held_at_its_tip():
    """A trough's lowest point must be held where it is: the strut leans onto the foot rather than moving off the tip."""
    from fabkit.meshops import manifold as m3

    from fabkit.meshops.repair import to_manifold
    from fabkit.report.checks.layers import find_islands

    slab = m3.cube((40, 40, 2), True).translate((0, 0, 16))
    drip = m3.cylinder(3.0, 0.5, 2.0, 24).translate((12.8, 0.0, 12.5))  # blunt, just past the foot (radius 12)
    model = _solid(slab + drip + m3.cylinder(4, 4, 4, 24).translate((0, 0, 14)))
    bo = BaseOptions(foot_diameter_mm=24.0, column_height_mm=10.0)
    so = StrutOptions(pillar_mm=2.0)
    s = stand(model, StandOptions(base="pedestal", supports="struts", orient="none", base_options=bo, strut_options=so))
    check_body(s, self_intersections=True)
    V = s.vertices
    islands, _, _ = find_islands(to_manifold(V, s.faces), 0.2, float(V[:, 2].min()), float(V[:, 2].max()))
    assert islands == []
    assert s.info["supports_landing"]["base"] >= 1


def test_two_troughs_closer_than_two_pillars_are_both_held_one_strut_leaning():
    """Each trough's lowest point keeps its strut: the second leans its foot clear of the first."""
    from fabkit.meshops import manifold as m3

    from fabkit.meshops.intersect import intersecting_pairs
    from fabkit.fab.support.struts import StrutOptions, strut_solid
    from fabkit.fab.support.stand import FOOT_GAP_MM, MAX_LEAN, Strut, space_bed_feet

    so = StrutOptions(pillar_mm=2.0)
    a = Strut(np.array([0.0, 0.0, 10.0]), 0.0, "bed", minimum=True)
    b = Strut(np.array([1.5, 0.0, 10.5]), 0.0, "bed", minimum=True)
    kept, dropped = space_bed_feet([a, b], so)
    assert dropped == 0 and len(kept) == 2
    tops = {tuple(s.top): s for s in kept}
    assert tops[(0.0, 0.0, 10.0)].bottom_xy is None  # the lower one stands straight
    leaned = tops[(1.5, 0.0, 10.5)]
    run = np.linalg.norm(leaned.bottom_xy - leaned.top[:2])
    assert np.linalg.norm(leaned.bottom_xy) >= so.pillar_mm + FOOT_GAP_MM - 1e-9
    assert run <= MAX_LEAN * 10.5
    united = m3.union([strut_solid(s.top, s.bottom_z, s.bottom, so, foot_mm=s.foot_mm, bottom_xy=s.bottom_xy) for s in kept])
    assert m3.status(united) == m3.OK
    V, F = m3.to_arrays(united)
    assert len(intersecting_pairs(V, F)) == 0
    bottom = V[:, 2] < 1e-9
    # the feet on the bed stay apart: the footprint is two discs, not one
    from scipy.sparse.csgraph import connected_components
    from scipy.sparse import coo_matrix

    on = np.flatnonzero(bottom)
    fb = F[np.all(bottom[F], axis=1)]
    g = coo_matrix((np.ones(2 * len(fb)), (np.r_[fb[:, 0], fb[:, 1]], np.r_[fb[:, 1], fb[:, 2]])), shape=(len(V), len(V)))
    n, lab = connected_components(g, directed=False)
    assert len(set(lab[on])) == 2


def test_two_level_dips_apart_each_get_a_strut():
    """Two troughs at one height 1.5 mm apart (the dips of a ridge) are two islands: each gets a strut."""
    trimesh = pytest.importorskip("trimesh")
    from fabkit.fab.support.struts import support_points

    box = trimesh.creation.box(extents=(10.0, 10.0, 4.0)).subdivide().subdivide().subdivide().subdivide()  # 0.625 mm grid
    V = np.array(box.vertices) + (0.0, 0.0, 20.0)
    bottom = np.flatnonzero(np.isclose(V[:, 2], 18.0) & (np.abs(V[:, 0]) < 5) & (np.abs(V[:, 1]) < 1))
    a = bottom[np.argmin(np.abs(V[bottom, 0] + 0.0) + np.abs(V[bottom, 1]))]
    b = bottom[np.argmin(np.abs(V[bottom, 0] - 1.25) + np.abs(V[bottom, 1]))]
    assert 1.0 < np.linalg.norm(V[a] - V[b]) < 2.0  # closer than half a strut spacing (2 mm), not neighbours
    V[[a, b], 2] -= 0.5
    sp = support_points(V, np.array(box.faces), StrutOptions(), rest_z_mm=None)
    held = sp.points[sp.kinds == 1]
    for v in (a, b):
        assert np.min(np.linalg.norm(held - V[v], axis=1)) < 1e-9
    # a flat ceiling's level vertices are one trough: one strut for the whole bottom, not one per vertex
    flat = np.array(box.vertices) + (0.0, 0.0, 20.0)
    sp = support_points(flat, np.array(box.faces), StrutOptions(), rest_z_mm=None)
    assert (sp.kinds == 1).sum() <= 1


def test_a_flat_ceiling_is_held_everywhere_by_fewer_tips_than_one_per_spacing_square():
    """The tips are a set cover of the underside: every point within a spacing of one, with few to spare.

    A 60 x 60 mm ceiling at spacing 6 mm: one tip per spacing square would be
    100 (one per spacing cube, as the tips were chosen before, gave more). Discs of radius 0.9 x 6 mm cover the plane at best in a hexagonal
    lattice, (3 sqrt 3 / 2) r^2 each (Kershner), so no cover has fewer than 47.5.
    """
    trimesh = pytest.importorskip("trimesh")
    from fabkit.fab.support.struts import COVER, support_points

    box = trimesh.creation.box(extents=(60.0, 60.0, 4.0)).subdivide().subdivide()
    V = np.array(box.vertices) + (0.0, 0.0, 20.0)
    opts = StrutOptions(spacing_mm=6.0)
    sp = support_points(V, np.array(box.faces), opts, rest_z_mm=None)
    tips = sp.points[sp.kinds == 0]
    assert np.allclose(tips[:, 2], 18.0)  # on the ceiling
    r = COVER * opts.spacing_mm
    assert 3600.0 / (1.5 * np.sqrt(3.0) * r * r) <= len(tips) < (60.0 / opts.spacing_mm) ** 2
    g = np.linspace(-30.0, 30.0, 121)
    gx, gy = np.meshgrid(g, g)
    d = np.linalg.norm(np.column_stack([gx.ravel(), gy.ravel()])[:, None, :] - tips[None, :, :2], axis=2).min(axis=1)
    assert np.quantile(d, 0.99) <= opts.spacing_mm  # what validate counts as held
    assert d.max() <= r + 0.125 * opts.spacing_mm  # the corners, past the last samples (an eighth of a spacing apart)


def test_base_outline_has_no_spike_or_slit_a_micrometre_wide():
    """The plate and the rim are extruded from an offset outline; a hair of it would print as a fin or a crack."""
    from fabkit.fab.support.base import OPEN_MM, _outline
    from fabkit.meshops import manifold as m3

    square = np.array([(0, 0), (10, 0), (10, 10), (0, 10)], float)
    spike = np.array([(10, 5.0), (15, 5.0), (15, 5.01), (10, 5.01)], float)  # 10 um wide
    slit = np.array([(3, -1), (3.01, -1), (3.01, 6), (3, 6)], float)
    with_spike = m3.cross_section([square, spike])
    with_slit = m3.cross_section([square]) - m3.cross_section([slit])
    opt = BaseOptions(base_margin_mm=0.0, circular_segments=64)
    grown = _outline(with_spike, opt)
    assert grown.bounds()[2] <= 10.0 + 2 * OPEN_MM  # the 5 mm spike is gone (a fillet of OPEN_MM stays at its root)
    np.testing.assert_allclose(grown.area(), 100.0, rtol=1e-3)
    closed = _outline(with_slit, opt)
    assert len(closed.to_polygons()) == 1 and closed.area() == pytest.approx(100.0, rel=1e-3)  # the slit is shut
    assert OPEN_MM < 0.1  # far below what a nozzle draws: the outline keeps its shape


def test_a_printable_embedding_stays_upright_under_orient_auto():
    """embed.printable grows the walls upright: support.orient auto keeps that pose; a given orient still wins."""
    from fabkit.recipe import load_recipe
    from fabkit.stages import support as support_stage

    base = {"surface": {"kind": "disk", "radius": 1.0, "edge_length": 0.2}}
    plain = load_recipe(None, data=base)
    printable = load_recipe(None, data={**base, "embed": {"printable": 0.03}})
    turned = load_recipe(None, data={**base, "embed": {"printable": 0.03}, "support": {"orient": "flat"}})
    assert support_stage.params(plain)["orient"] == "auto"
    assert support_stage.params(printable)["orient"] == "none"
    assert support_stage.params(turned)["orient"] == "flat"


def test_every_island_of_the_model_gets_a_support_point():
    """island_points: a box hanging in mid air starts an island; it gets a point at its underside, unless one is there."""
    from fabkit.fab.support.struts import StrutOptions
    from fabkit.fab.support.stand import island_points
    from fabkit.meshops import manifold as m3

    ground = m3.cube((20.0, 20.0, 2.0))
    hanging = m3.cube((4.0, 4.0, 2.0)).translate((8.0, 8.0, 10.0))
    model = m3.union([ground, hanging])
    V, _ = m3.to_arrays(model, precision="float64")
    so = StrutOptions()
    got = island_points(model, V, np.zeros((0, 3)), so)
    assert len(got) == 1
    assert 8.0 <= got[0, 0] <= 12.0 and 8.0 <= got[0, 1] <= 12.0 and got[0, 2] == pytest.approx(10.0)
    assert len(island_points(model, V, got, so)) == 0  # held already
    assert len(island_points(ground, m3.to_arrays(ground, precision="float64")[0], np.zeros((0, 3)), so)) == 0
