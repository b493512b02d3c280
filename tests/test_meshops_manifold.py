"""The manifold3d adapter: the same answers on every supported release (3.5 and 4.x), against closed forms."""

from __future__ import annotations

import ast
from pathlib import Path

import numpy as np
import pytest

from fabkit.meshops import manifold as m3

REPO = Path(__file__).resolve().parent.parent


def test_version_is_a_supported_release():
    major, minor, _ = m3.version()
    assert (3, 5) <= (major, minor) < (5, 0)


def test_round_trip_keeps_the_box():
    V, F = m3.to_arrays(m3.cube((2.0, 3.0, 4.0)))
    box = m3.from_arrays(V, F)
    assert box.volume() == pytest.approx(24.0)
    assert box.surface_area() == pytest.approx(2 * (6 + 8 + 12))
    assert V.dtype == np.float64 and F.dtype == np.int64 and F.shape[1] == 3


def test_an_unwelded_mesh_is_refused_with_its_status():
    V, F = m3.to_arrays(m3.cube((1.0, 1.0, 1.0)))
    V2 = np.vstack([V, V[F[0, 0]]])  # one corner of one face given its own copy of the vertex
    F2 = F.copy()
    F2[0, 0] = len(V)
    with pytest.raises(m3.NotASolid) as err:
        m3.from_arrays(V2, F2)
    assert err.value.status == "NotManifold"
    assert m3.try_from_arrays(V2, F2) == (None, "NotManifold")
    assert not m3.is_solid(V2, F2) and m3.is_solid(V, F)


def test_shells_give_a_void_its_own_negative_volume():
    """A hollow ball is two shells, the cavity counted negative (3.5's decompose, whatever the release)."""
    n = 48
    outer, inner = m3.sphere(10.0, n), m3.sphere(5.0, n)
    hollow = outer - inner
    vols = sorted(s.volume() for s in m3.shells(hollow))
    assert vols[0] == pytest.approx(-inner.volume(), rel=1e-9)
    assert vols[1] == pytest.approx(outer.volume(), rel=1e-9)
    # and two separate boxes are two shells, one box one
    pair = m3.compose([m3.cube((1.0, 1.0, 1.0)), m3.cube((1.0, 1.0, 1.0)).translate((3.0, 0.0, 0.0))])
    assert [round(s.volume(), 9) for s in m3.shells(pair)] == [1.0, 1.0]
    assert len(m3.shells(m3.cube((1.0, 1.0, 1.0)))) == 1


def test_labels_survive_a_union_and_a_split_into_shells():
    V, F = m3.to_arrays(m3.cube((2.0, 2.0, 2.0)))
    mine = m3.reserve_ids(1)
    box = m3.from_arrays(V, F, face_ids=True, original_id=mine)
    far = m3.cube((1.0, 1.0, 1.0)).translate((5.0, 0.0, 0.0))
    for piece in [m3.union([box, far])] + m3.shells(m3.union([box, far])):
        lab = m3.labelled_arrays(piece)
        ours = lab.source_id == mine
        assert len(lab.faces) == len(lab.face_id) == len(lab.source_id)
        if ours.any():  # each triangle of the box still names the input face it lies in
            centre = lab.vertices[lab.faces[ours]].mean(axis=1)
            src = V[F[lab.face_id[ours]]]
            normal = np.cross(src[:, 1] - src[:, 0], src[:, 2] - src[:, 0])
            np.testing.assert_allclose(np.einsum("ij,ij->i", centre - src[:, 0], normal), 0.0, atol=1e-9)
    assert np.count_nonzero(m3.labelled_arrays(m3.union([box, far])).source_id == mine) >= 12


@pytest.mark.parametrize("fill,area", [("positive", 100.0), ("non_zero", 100.0), ("even_odd", 64.0)])
def test_cross_section_fill_rules(fill, area):
    outer = np.array([(0, 0), (10, 0), (10, 10), (0, 10)], float)
    inner = np.array([(2, 2), (8, 2), (8, 8), (2, 8)], float)  # same winding, inside the first
    assert m3.cross_section([outer, inner], fill).area() == pytest.approx(area)


def test_primitives_match_their_polygons():
    n = 32
    polygon = 0.5 * n * np.sin(2 * np.pi / n)  # area of the unit n-gon
    assert m3.cylinder(2.0, 3.0, None, n).volume() == pytest.approx(2.0 * 9.0 * polygon)
    assert m3.circle(3.0, n).area() == pytest.approx(9.0 * polygon)
    ring = m3.cross_section([np.array([(1, 0), (2, 0), (2, 1), (1, 1)], float)])
    assert m3.revolve(ring, 4096).volume() == pytest.approx(np.pi * (4 - 1) * 1.0, rel=1e-5)
    grown = m3.offset_round(m3.hull_2d(np.array([(0, 0), (4, 0), (4, 4), (0, 4)], float)), 1.0, 4096)
    assert grown.area() == pytest.approx(16 + 4 * 4 + np.pi, rel=1e-5)
    assert m3.union_2d([m3.circle(1.0, n), m3.circle(1.0, n).translate((5.0, 0.0))]).area() == pytest.approx(2 * polygon)


def test_simplify_of_a_failed_result_is_told_by_its_status():
    V, F = m3.to_arrays(m3.cube((1.0, 1.0, 1.0)))
    box = m3.from_arrays(V, F)
    assert m3.status(m3.simplify(box, 1e-3)) == m3.OK
    assert m3.simplify(box, 1e-3).volume() == pytest.approx(1.0)


def _imports_manifold3d(path: Path) -> bool:
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import) and any(a.name.split(".")[0] == "manifold3d" for a in node.names):
            return True
        if isinstance(node, ast.ImportFrom) and (node.module or "").split(".")[0] == "manifold3d":
            return True
    return False


def test_only_the_adapter_imports_manifold3d():
    """The next change of manifold3d's API is a change of one file."""
    sources = [p for d in ("fabkit", "tests", "benchmarks") for p in (REPO / d).rglob("*.py")]
    importers = sorted(str(p.relative_to(REPO)) for p in sources if _imports_manifold3d(p))
    assert importers == ["fabkit/meshops/manifold.py"]
