"""Random regions of every kind: the mesh is a manifold of the right Euler characteristic,
consistently oriented, its area close to the exact one, and its springs' targets exact."""

import numpy as np
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

import fabkit.hyperbolic as hb
from fabkit.errors import StageFailed
from fabkit.surfaces import estimate_faces
from fabkit.surfaces import annulus, cylinder, disk, geodesics, pseudosphere, strip

pos = st.floats(0.2, 3.0)
frac = st.floats(0.04, 0.33)  # edge length as a fraction of the region's smallest size (at most 1)

# Edges at most a third of the region's smallest size: a chord of length e along a boundary of
# geodesic curvature k cuts off k e^3 / 12, and rows thinner than an edge make slivers.
SECTIONS = st.one_of(
    st.builds(lambda r, f, k: disk.Section(radius=r, edge_length=f * min(r, 1.0), curvature=k), pos, frac, st.sampled_from([-1, 0, 1])),
    st.builds(lambda a, d, f: annulus.Section(inner_radius=a, outer_radius=a + d, edge_length=f * min(a, d, 1.0)), pos, st.floats(0.1, 2.0), frac),
    st.builds(lambda l, w, f, k: strip.Section(length=l, width=w, edge_length=f * min(l, w, 1.0), curvature=k), pos, st.floats(0.1, 1.5), frac, st.sampled_from([-1, 0, 1])),
    st.builds(
        lambda a, g, f: pseudosphere.Section(y_min=a, y_max=a * g, edge_length=min(f * np.log(g), 0.8 / (a * g))),
        st.floats(0.3, 1.5), st.floats(1.3, 3.0), frac,
    ),
    st.builds(
        lambda l, w, f, k: cylinder.Section(core_length=l, width=w, edge_length=f * min(w, 1.0), curvature=k),
        st.floats(2.5, 5.0), st.floats(0.1, 1.5), frac, st.sampled_from([-1, 0]),
    ),
    st.builds(
        lambda n, gap, w, l, f, k: geodesics.Section(
            count=n, spacing=w + gap, ribbon_width=w, length=l if k != 1 else min(l, 1.5), base_width=w, edge_length=f * w, curvature=k
        ),
        st.integers(1, 3), st.floats(0.3, 0.8), st.floats(0.1, 0.5), st.floats(0.3, 3.0), frac, st.sampled_from([-1, 0, 1]),
    ),
)


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(SECTIONS)
def test_random_regions(section):
    mod = {"disk": disk, "annulus": annulus, "strip": strip, "pseudosphere": pseudosphere, "cylinder": cylinder, "geodesics": geodesics}[section.kind]
    assume(estimate_faces(section) < 6000)  # keep the fast set fast
    try:
        mesh = mod.generate(section)
    except StageFailed as exc:  # refusals are tested elsewhere; here only a lune-like spherical strip may be refused
        assert section.kind == "strip" and section.curvature == 1, exc
        assume(False)
    f = mesh.faces
    he = np.concatenate([f[:, [0, 1]], f[:, [1, 2]], f[:, [2, 0]]])
    assert len(np.unique(he, axis=0)) == len(he)  # oriented manifold
    edges, counts = np.unique(np.sort(he, axis=1), axis=0, return_counts=True)
    chi = mesh.n_vertices - len(edges) + len(f)
    assert chi == (0 if section.kind in ("annulus", "pseudosphere", "cylinder") else 1)
    z = mesh.uv[:, 0] + 1j * mesh.uv[:, 1]
    s = mesh.springs
    d = hb.quotient_distance(mesh.model, z[s[:, 0]], z[s[:, 1]], mesh.period, mesh.curvature)
    np.testing.assert_allclose(d, mesh.rest, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(mesh.info["mesh_area"], mod.exact_area(section), rtol=0.03)
    assert mesh.info["min_angle_deg"] > 25
    assert 0.6 < mesh.info["edge_ratio_min"] and mesh.info["edge_ratio_max"] < 1.6
