"""Exact embeddings: the mesh's targets match the embedded lengths to second order in the edge,
and the embedded area matches the exact area."""

import numpy as np
import pytest

import fabkit.hyperbolic as hb
from fabkit import surfaces
from fabkit.surfaces import disk, pseudosphere


def _embedded_area(x, faces):
    return 0.5 * np.linalg.norm(np.cross(x[faces[:, 1]] - x[faces[:, 0]], x[faces[:, 2]] - x[faces[:, 0]]), axis=1).sum()


@pytest.mark.parametrize(
    "section",
    [
        pseudosphere.Section(y_min=1.0, y_max=4.0, edge_length=0.05),
        disk.Section(radius=1.2, edge_length=0.05, curvature=1),
        disk.Section(radius=2.0, edge_length=0.1, curvature=0),
    ],
    ids=["tractricoid", "cap", "flat"],
)
def test_exact_embedding_realises_the_targets(section):
    mesh = surfaces.generate(section)
    x = hb.exact_embedding(mesh.model, mesh.uv, mesh.period)
    s = mesh.springs
    chord = np.linalg.norm(x[s[:, 0]] - x[s[:, 1]], axis=1)
    rel = chord / mesh.rest - 1
    # chords of curves of curvature <= k are shorter than arcs by ~ (k l)^2 / 24
    kmax = 1.0 if mesh.model != "upper_half_plane" else 4.0  # tractrix curvature grows toward the rim
    assert rel.max() < 1e-9
    assert rel.min() > -(kmax * 2.6 * section.edge_length) ** 2 / 20
    if mesh.curvature == 0:
        np.testing.assert_allclose(chord, mesh.rest, rtol=1e-12)
    np.testing.assert_allclose(_embedded_area(x, mesh.faces), mesh.info["mesh_area"], rtol=5e-3)


def test_tractricoid_closed_forms():
    # the rim y = 1 is the unit circle at height 0; the horocycle at y is a circle of radius 1/y
    x = hb.tractricoid(np.array([0.0 + 1j, np.pi / 2 + 2j]))
    np.testing.assert_allclose(x[0], [1, 0, 0], atol=1e-15)
    np.testing.assert_allclose(np.hypot(x[1, 0], x[1, 1]), 0.5)
    # the meridian from y = 1 to y = b is a tractrix of length log b
    y = np.linspace(1, 5, 200001)
    m = hb.tractricoid(1j * y)
    np.testing.assert_allclose(np.linalg.norm(np.diff(m, axis=0), axis=1).sum(), np.log(5), rtol=1e-6)
    with pytest.raises(ValueError, match="y >= 1"):
        hb.tractricoid(np.array([0.5j]))
    with pytest.raises(ValueError, match="no exact embedding"):
        hb.exact_embedding("poincare_disk", np.zeros((1, 2)))
