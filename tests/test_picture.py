"""A user's mesh whose lengths come from the file: its x, y only draw it, and any drawing must embed the same.

With ``surface.lengths: file`` the vertices' model coordinates are a
picture; the embed stage must measure the surface along its springs, not in
the model. A picture drawn three times too large once made the barrier hold
neighbours apart (the embedding stalled at rms 0.26), and one drawn three
times too small let far parts of the sheet cross.
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from fabkit.embedding import driver, intrinsic
from fabkit.embedding.driver import EmbedOptions, embed
from fabkit.mesh import BEND, EDGE
from fabkit.meshops.intersect import intersecting_faces
from fabkit.surfaces import disk, generate, usermesh
from test_usermesh import write_ply


def pictured(tmp_path, mesh, draw, curvature):
    """The mesh written with its lengths, its vertices drawn at ``draw(uv)``, and read back."""
    e = mesh.spring_kind == EDGE
    edges = [(int(i), int(j), float(v)) for (i, j), v in zip(mesh.springs[e], mesh.rest[e])]
    path = write_ply(tmp_path / "pictured.ply", draw(mesh.uv), mesh.faces, edges)
    return usermesh.generate(usermesh.Section(path=str(path), lengths="file", curvature=curvature))


def test_distance_along_the_springs_is_the_surface_distance():
    mesh = generate(disk.Section(radius=1.5, edge_length=0.15))
    sel = (mesh.spring_kind == EDGE) | (mesh.spring_kind == BEND)
    reach = 0.5
    d = intrinsic.SurfaceDistance(mesh.n_vertices, mesh.springs[sel], mesh.rest[sel], reach)
    # every spring measures its own length
    np.testing.assert_allclose(d(mesh.springs[sel, 0], mesh.springs[sel, 1]), mesh.rest[sel], rtol=1e-12)
    rng = np.random.default_rng(1)
    a, b = rng.integers(0, mesh.n_vertices, (2, 20000))
    true = intrinsic.distance(mesh.uv[a], mesh.uv[b], mesh.model)
    got = d(a, b)
    near = np.isfinite(got)
    assert near.sum() > 100
    # paths are never shorter than the geodesic, and on this mesh at most 10 % longer
    assert np.all(got[near] >= true[near] * (1 - 1e-9) - 1e-7)
    assert np.all(got[near] <= true[near] * 1.10 + 1e-12)
    # beyond the reach nothing is kept; everything well inside it is
    assert np.all(got[~near] > 0) and np.all(true[~near] > reach / 1.10)
    assert np.all(near[true < reach / 1.10])
    d.extend(1.0)
    assert np.isfinite(d(a, b)[(true > 0.6) & (true < 0.9)]).all()


@pytest.mark.parametrize(
    "curvature, radius, draw",
    [
        (0, 1.5, lambda uv: 3.0 * uv),  # drawn too large
        (0, 1.5, lambda uv: uv / 3.0),  # too small
        (0, 1.5, lambda uv: np.column_stack([uv[:, 0] + 0.4 * uv[:, 1] ** 2, uv[:, 1]])),  # warped
        (-1, 1.25, lambda uv: uv / 3.0),  # a hyperbolic disk drawn small in the Poincaré disk
    ],
    ids=["flat-large", "flat-small", "flat-warped", "hyperbolic-small"],
)
def test_any_picture_embeds_like_the_true_one(tmp_path, curvature, radius, draw):
    true = generate(disk.Section(radius=radius, edge_length=0.15, curvature=curvature))
    mesh = pictured(tmp_path, true, draw, curvature)
    assert driver.is_picture(mesh)
    emb = embed(mesh, EmbedOptions(seed=0, time_limit_s=120))
    assert emb.info["residual_rms"] <= 1e-3 and emb.info["residual_max"] <= 2e-2, emb.info
    assert len(intersecting_faces(emb.positions, mesh.faces)) == 0
    # the clearance the embed reports is measured on the surface: far parts are at least the gap apart
    assert emb.info["min_clearance"] is None or emb.info["min_clearance"] >= 0.9 * emb.info["gap"]


@pytest.mark.slow
def test_a_picture_hung_under_gravity_has_pairs_beyond_reach_and_no_nan(tmp_path):
    """Hung from its centre, the sheet folds far parts of it near each other in space: their distance on the
    surface lies beyond the shortest paths' reach, infinitely far, and must not turn the barrier's floors to NaN."""
    true = generate(disk.Section(radius=2.0, edge_length=0.15))
    mesh = pictured(tmp_path, true, lambda uv: uv / 3.0, -1)
    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)
        emb = embed(mesh, EmbedOptions(seed=0, gravity=0.001, pins=["centre"], time_limit_s=300))
    assert emb.info["residual_rms"] <= 1e-3 and emb.info["stop_reason"] == "converged", emb.info
    assert len(intersecting_faces(emb.positions, mesh.faces)) == 0
