"""Quad meshes (strip, cylinder, pseudosphere): a grid with shear diagonals and bending
springs two cells apart, exact targets, right topology and area."""

import numpy as np
import pytest

import fabkit.hyperbolic as hb
from fabkit import surfaces
from fabkit.mesh import BEND, EDGE, SHEAR
from fabkit.surfaces import cylinder, disk, pseudosphere, strip

CASES = [
    (strip, dict(length=4.0, width=1.0, edge_length=0.1), 1),
    (cylinder, dict(core_length=3.0, width=1.0, edge_length=0.1), 0),
    (pseudosphere, dict(y_min=1.0, y_max=3.0, edge_length=0.08), 0),
]


@pytest.mark.parametrize("mod,kw,chi", CASES, ids=[c[0].KIND for c in CASES])
def test_quad_grid(mod, kw, chi):
    sec = mod.Section(mesh="quad", **kw)
    mesh = mod.generate(sec)
    info = mesh.info
    np.testing.assert_allclose(info["mesh_area"], mod.exact_area(sec), rtol=0.01)
    np.testing.assert_allclose(info["mesh_boundary_length"], info["boundary_length"], rtol=0.01)
    assert info["euler_characteristic"] == chi
    assert 85 < info["min_angle_deg"] <= 90 <= info["max_angle_deg"] < 95  # near-rectangular cells
    z = mesh.uv[:, 0] + 1j * mesh.uv[:, 1]
    s = mesh.springs
    d = hb.quotient_distance(mesh.model, z[s[:, 0]], z[s[:, 1]], mesh.period, mesh.curvature)
    np.testing.assert_allclose(d, mesh.rest, rtol=1e-9)
    n_quads = info["n_quads"]
    assert len(mesh.faces) == 2 * n_quads
    assert (mesh.spring_kind == SHEAR).sum() == 2 * n_quads
    e = mesh.rest[mesh.spring_kind == EDGE]
    sh = mesh.rest[mesh.spring_kind == SHEAR]
    bd = mesh.rest[mesh.spring_kind == BEND]
    # a diagonal is longer than the sides, a bend spring spans two sides (and is a bit shorter than their sum)
    assert sh.min() > e.min() and bd.min() > 1.5 * e.min() and bd.max() <= 2 * e.max() + 1e-12
    # every quad side is an EDGE spring, every triangle edge is a spring of kind EDGE or SHEAR
    he = np.sort(np.concatenate([mesh.faces[:, [0, 1]], mesh.faces[:, [1, 2]], mesh.faces[:, [2, 0]]]), axis=1)
    tri_edges = {tuple(x) for x in np.unique(he, axis=0)}
    springs = {tuple(x) for x in np.sort(s[mesh.spring_kind != BEND], axis=1)}
    assert tri_edges <= springs
    # faces oriented consistently (each directed edge once)
    directed = np.concatenate([mesh.faces[:, [0, 1]], mesh.faces[:, [1, 2]], mesh.faces[:, [2, 0]]])
    assert len(np.unique(directed, axis=0)) == len(directed)


def test_quad_estimate_and_refusal():
    from fabkit.errors import StageFailed

    sec = strip.Section(mesh="quad", length=4.0, width=1.0, edge_length=0.1)
    est = surfaces.estimate_faces(sec)
    assert abs(est - len(strip.generate(sec).faces)) < 0.15 * est
    with pytest.raises(StageFailed, match="surface.mesh"):
        disk.generate(disk.Section(mesh="quad"))
