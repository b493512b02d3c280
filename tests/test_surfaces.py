"""Surface generators against closed forms: area, boundary length, Euler characteristic,
edge spread, shape, boundary vertices on the boundary curve, and every spring's target
recomputed from ``uv`` in the named model (with the period across seams)."""

import numpy as np
import pytest

import fabkit.hyperbolic as hb
from fabkit import surfaces
from fabkit.mesh import BEND, EDGE
from fabkit.surfaces import annulus, cylinder, disk, geodesics, pseudosphere, strip

# Small regions / coarse edges for the fast set: (module, kwargs, euler characteristic, boundary loops)
FAST = [
    (disk, dict(radius=2.0, edge_length=0.15), 1, 1),
    (disk, dict(radius=3.0, edge_length=0.2, rings=[1, 2, 3]), 1, 1),
    (disk, dict(radius=2.0, edge_length=0.1, curvature=0), 1, 1),
    (disk, dict(radius=1.2, edge_length=0.05, curvature=1), 1, 1),
    (annulus, dict(inner_radius=0.5, outer_radius=2.0, edge_length=0.12), 0, 2),
    (annulus, dict(inner_radius=0.5, outer_radius=2.0, edge_length=0.12, curvature=1), 0, 2),
    (strip, dict(length=4.0, width=1.0, edge_length=0.1), 1, 1),
    (strip, dict(length=4.0, width=1.0, edge_length=0.1, curvature=0), 1, 1),
    (strip, dict(length=3.0, width=0.8, edge_length=0.05, curvature=1), 1, 1),
    (pseudosphere, dict(y_min=0.7, y_max=3.0, edge_length=0.08), 0, 2),
    (cylinder, dict(core_length=3.0, width=1.0, edge_length=0.1), 0, 2),
    (cylinder, dict(core_length=3.0, width=1.0, edge_length=0.1, curvature=0), 0, 2),
    (geodesics, dict(count=3, spacing=0.8, ribbon_width=0.3, length=2.0, base_width=0.3, edge_length=0.05), 1, 1),
    (geodesics, dict(count=3, spacing=0.8, ribbon_width=0.3, length=1.4, base_width=0.3, edge_length=0.05, curvature=0), 1, 1),
    (geodesics, dict(count=3, spacing=0.8, ribbon_width=0.3, length=1.4, base_width=0.3, edge_length=0.05, curvature=1), 1, 1),
]
IDS = [f"{m.KIND}-{i}" for i, (m, *_rest) in enumerate(FAST)]


def case_id(kind, n=0):
    """The id of the n-th FAST case of a kind."""
    return [i for i in IDS if i.startswith(kind + "-")][n]


@pytest.fixture(scope="module")
def meshes():
    return {i: (m, m.Section(**kw), m.generate(m.Section(**kw)), chi, loops) for i, (m, kw, chi, loops) in zip(IDS, FAST)}


def shifted(z, period, k):
    if period is None:
        return z
    if period["type"] == "translation_x":
        return z + k * period["value"]
    assert period["type"] == "dilation"
    return z * period["value"] ** k


def true_distance(mesh, i, j):
    """Distance between vertices i and j from uv, in the model, the least over the period's shifts."""
    z = mesh.uv[:, 0] + 1j * mesh.uv[:, 1]
    shifts = (-1, 0, 1) if mesh.period else (0,)
    return np.min([hb.distance(mesh.model, z[i], shifted(z[j], mesh.period, k), mesh.curvature) for k in shifts], axis=0)


def boundary_edges(faces):
    he = np.concatenate([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]]])
    key = np.sort(he, axis=1)
    uniq, counts = np.unique(key, axis=0, return_counts=True)
    return uniq[counts == 1], he


def count_loops(bedges):
    parent = {}

    def find(a):
        while parent.setdefault(a, a) != a:
            a = parent[a]
        return a

    for a, b in bedges:
        parent[find(a)] = find(b)
    return len({find(a) for a in parent})


@pytest.mark.parametrize("case", IDS)
def test_area_and_boundary_against_closed_forms(meshes, case):
    mod, sec, mesh, _, _ = meshes[case]
    z = mesh.uv[:, 0] + 1j * mesh.uv[:, 1]
    f = mesh.faces
    a = z[f[:, 0]]
    # move the other corners to the copy nearest the first (quotients)
    corners = []
    for col in (1, 2):
        cand = np.stack([shifted(z[f[:, col]], mesh.period, k) for k in ((-1, 0, 1) if mesh.period else (0,))])
        d = hb.distance(mesh.model, a[None], cand, mesh.curvature)
        corners.append(np.take_along_axis(cand, d.argmin(0)[None], 0)[0])
    area = hb.triangle_area(mesh.model, a, *corners, curvature=mesh.curvature).sum()
    exact = mod.exact_area(sec)
    np.testing.assert_allclose(area, exact, rtol=0.01)
    np.testing.assert_allclose(mesh.info["mesh_area"], area, rtol=1e-9)
    np.testing.assert_allclose(mesh.info["area"], exact)
    bedges, _ = boundary_edges(f)
    blen = true_distance(mesh, bedges[:, 0], bedges[:, 1]).sum()
    np.testing.assert_allclose(blen, mesh.info["boundary_length"], rtol=0.01)


@pytest.mark.parametrize("case", IDS)
def test_topology(meshes, case):
    _, _, mesh, chi, loops = meshes[case]
    f = mesh.faces
    bedges, he = boundary_edges(f)
    n_edges = len(np.unique(np.sort(he, axis=1), axis=0))
    assert mesh.n_vertices - n_edges + len(f) == chi == mesh.info["euler_characteristic"]
    # manifold and consistently oriented: every directed edge at most once
    assert len(np.unique(he, axis=0)) == len(he)
    assert count_loops(bedges) == loops
    # every vertex is used; no face repeats a vertex
    assert np.array_equal(np.unique(f), np.arange(mesh.n_vertices))
    assert np.all((f[:, 0] != f[:, 1]) & (f[:, 1] != f[:, 2]) & (f[:, 0] != f[:, 2]))
    # each boundary vertex has exactly two boundary edges (the boundary is a union of simple loops)
    assert np.all(np.bincount(bedges.ravel())[np.unique(bedges)] == 2)


@pytest.mark.parametrize("case", IDS)
def test_springs_recomputed_from_uv(meshes, case):
    _, _, mesh, _, _ = meshes[case]
    s = mesh.springs
    np.testing.assert_allclose(true_distance(mesh, s[:, 0], s[:, 1]), mesh.rest, rtol=1e-9, atol=1e-12)
    edges = np.unique(np.sort(np.concatenate([mesh.faces[:, [0, 1]], mesh.faces[:, [1, 2]], mesh.faces[:, [2, 0]]]), axis=1), axis=0)
    got = np.unique(np.sort(mesh.springs[mesh.spring_kind == EDGE], axis=1), axis=0)
    assert np.array_equal(got, edges) and (mesh.spring_kind == EDGE).sum() == len(edges)
    n_interior = len(edges) - mesh.info["n_boundary_edges"]
    assert (mesh.spring_kind == BEND).sum() == n_interior
    # a bending spring spans two triangles: longer than an edge, shorter than two
    bend = mesh.rest[mesh.spring_kind == BEND]
    e = mesh.info["edge_length"]
    assert bend.min() > 0.9 * e and bend.max() < 2.6 * e


@pytest.mark.parametrize("case", IDS)
def test_cells_do_not_shrink(meshes, case):
    _, _, mesh, _, _ = meshes[case]
    ratio = mesh.rest[mesh.spring_kind == EDGE] / mesh.info["edge_length"]
    assert ratio.min() > 0.75 and ratio.max() < 1.4
    np.testing.assert_allclose([ratio.min(), ratio.max()], [mesh.info["edge_ratio_min"], mesh.info["edge_ratio_max"]])
    assert mesh.info["min_angle_deg"] > 35.0
    # the spread does not depend on where the cell is: edges far from the model's centre
    # (near the rim of the Poincaré picture) are as long as those near it
    z = mesh.uv[:, 0] + 1j * mesh.uv[:, 1]
    s = mesh.springs[mesh.spring_kind == EDGE]
    centre = 1j if mesh.model == "upper_half_plane" else 0j
    dist = hb.distance(mesh.model, centre, z[s[:, 0]], mesh.curvature)
    far = dist > np.quantile(dist, 0.9)
    np.testing.assert_allclose(np.median(ratio[far]), np.median(ratio[~far]), rtol=0.05)


@pytest.mark.parametrize("case", IDS)
def test_faces_counter_clockwise(meshes, case):
    _, _, mesh, _, _ = meshes[case]
    z = mesh.uv[:, 0] + 1j * mesh.uv[:, 1]
    f = mesh.faces
    a = z[f[:, 0]]
    cs = []
    for col in (1, 2):
        cand = np.stack([shifted(z[f[:, col]], mesh.period, k) for k in ((-1, 0, 1) if mesh.period else (0,))])
        d = hb.distance(mesh.model, a[None], cand, mesh.curvature)
        cs.append(np.take_along_axis(cand, d.argmin(0)[None], 0)[0])
    cross = ((cs[0] - a).real * (cs[1] - a).imag - (cs[0] - a).imag * (cs[1] - a).real)
    assert np.all(cross > 0)


def test_boundary_on_the_curves(meshes):
    # disk: boundary at distance radius from the centre, in each geometry
    for case in (case_id("disk", 0), case_id("disk", 2), case_id("disk", 3)):
        _, sec, mesh, _, _ = meshes[case]
        bv = np.unique(boundary_edges(mesh.faces)[0])
        z = mesh.uv[bv, 0] + 1j * mesh.uv[bv, 1]
        np.testing.assert_allclose(hb.distance(mesh.model, 0j, z, mesh.curvature), sec.radius, rtol=1e-12)
    # annulus: two circles
    _, sec, mesh, _, _ = meshes[case_id("annulus")]
    bv = np.unique(boundary_edges(mesh.faces)[0])
    d = hb.poincare_distance(0j, mesh.uv[bv, 0] + 1j * mesh.uv[bv, 1])
    assert np.all(np.isclose(d, sec.inner_radius, rtol=1e-12) | np.isclose(d, sec.outer_radius, rtol=1e-12))
    # pseudosphere: the two horocycles
    _, sec, mesh, _, _ = meshes[case_id("pseudosphere")]
    bv = np.unique(boundary_edges(mesh.faces)[0])
    y = mesh.uv[bv, 1]
    assert np.all(np.isclose(y, sec.y_min, rtol=1e-14) | np.isclose(y, sec.y_max, rtol=1e-14))
    # cylinder: the hypercycles at distance width from the imaginary axis
    _, sec, mesh, _, _ = meshes[case_id("cylinder")]
    bv = np.unique(boundary_edges(mesh.faces)[0])
    _, r = hb.halfplane_to_fermi(mesh.uv[bv, 0] + 1j * mesh.uv[bv, 1])
    np.testing.assert_allclose(np.abs(r), sec.width, rtol=1e-10)
    # strip: hypercycles at distance width, or the end perpendiculars at s = +-length/2
    _, sec, mesh, _, _ = meshes[case_id("strip")]
    bv = np.unique(boundary_edges(mesh.faces)[0])
    assert mesh.model == "upper_half_plane"
    s, r = hb.halfplane_to_fermi(mesh.uv[bv, 0] + 1j * mesh.uv[bv, 1])
    on = np.isclose(np.abs(r), sec.width, rtol=1e-10) | np.isclose(np.abs(s), sec.length / 2, rtol=1e-10)
    assert np.all(on)


def test_rings_label_faces_by_disk(meshes):
    _, sec, mesh, _, _ = meshes[case_id("disk", 1)]
    assert mesh.label_names == ["r<=1", "1<r<=2", "2<r<=3"]
    z = mesh.uv[:, 0] + 1j * mesh.uv[:, 1]
    r = hb.poincare_distance(0j, z)[mesh.faces]
    for label, (lo, hi) in enumerate([(0, 1), (1, 2), (2, 3)]):
        rf = r[mesh.face_labels == label]
        assert rf.min() >= lo - 1e-9 and rf.max() <= hi + 1e-9
        # the labelled area is the area between the circles
        f = mesh.faces[mesh.face_labels == label]
        area = hb.triangle_area("poincare_disk", z[f[:, 0]], z[f[:, 1]], z[f[:, 2]]).sum()
        np.testing.assert_allclose(area, hb.disk_area(hi) - hb.disk_area(lo), rtol=0.02)


def test_quotient_seams_are_glued(meshes):
    for case in (case_id("pseudosphere"), case_id("cylinder"), case_id("cylinder", 1)):
        _, _, mesh, _, _ = meshes[case]
        assert mesh.period is not None
        # no vertex repeated across the seam: the nearest other vertex (in the quotient) is at least ~an edge away
        from scipy.spatial import cKDTree

        z = mesh.uv[:, 0] + 1j * mesh.uv[:, 1]
        ext = np.concatenate([shifted(z, mesh.period, k) for k in (-1, 0, 1)])
        pts = np.stack([ext.real, ext.imag], -1)
        tree = cKDTree(pts)
        d, j = tree.query(np.stack([z.real, z.imag], -1), k=4)
        jj = j % len(z)
        hyp = hb.distance(mesh.model, z[:, None], ext[j], mesh.curvature)
        hyp[jj == np.arange(len(z))[:, None]] = np.inf
        assert hyp.min() > 0.7 * mesh.info["edge_length"]
        # springs that cross the seam exist and are short
        direct = hb.distance(mesh.model, z[mesh.springs[:, 0]], z[mesh.springs[:, 1]], mesh.curvature)
        crossing = direct > 3 * mesh.info["edge_length"]
        assert crossing.sum() > 0 and np.all(mesh.rest[crossing] < 3 * mesh.info["edge_length"])


def test_pseudosphere_period_and_model():
    mesh = pseudosphere.generate(pseudosphere.Section(y_min=1.0, y_max=2.0, edge_length=0.2))
    assert mesh.model == "upper_half_plane"
    assert mesh.period == {"type": "translation_x", "value": 2 * np.pi}
    assert np.all((mesh.uv[:, 0] >= 0) & (mesh.uv[:, 0] < 2 * np.pi))


def test_cylinder_period():
    sec = cylinder.Section(core_length=2.5, width=0.5, edge_length=0.1)
    mesh = cylinder.generate(sec)
    assert mesh.period == {"type": "dilation", "value": pytest.approx(np.exp(2.5))}
    # the core geodesic's closed length is core_length: the dilation moves i by it
    np.testing.assert_allclose(hb.halfplane_distance(1j, 1j * mesh.period["value"]), 2.5)


@pytest.mark.parametrize("k", [-1, 0, 1])
def test_geodesics_diverge_stay_parallel_or_converge(k):
    """Two perpendiculars to one geodesic, feet ``p`` apart, at distance ``t`` along both:
    sinh(D/2) = cosh t sinh(p/2) (k = -1), D = p (k = 0), sin(D/2) = cos t sin(p/2) (k = +1)."""
    from fabkit.surfaces.geodesics import _ribbon_point

    p, t, w = 0.8, 1.4, 0.2
    sec = geodesics.Section(count=2, spacing=p, ribbon_width=w, length=t, base_width=0.2, edge_length=0.05, curvature=k)
    mesh = geodesics.generate(sec)
    assert mesh.label_names == ["base", "geodesic 1", "geodesic 2"]
    a, b = (_ribbon_point(f, np.array([t]), np.array([0.0]), k) for f in (-p / 2, p / 2))
    D = float(hb.distance(mesh.model, a, b, k)[0])
    expected = {-1: 2 * np.arcsinh(np.cosh(t) * np.sinh(p / 2)), 0: p, 1: 2 * np.arcsin(np.cos(t) * np.sin(p / 2))}[k]
    np.testing.assert_allclose(D, expected, rtol=1e-12)
    z = mesh.uv[:, 0] + 1j * mesh.uv[:, 1]
    for label, foot in ((1, -p / 2), (2, p / 2)):
        v = np.unique(mesh.faces[mesh.face_labels == label])
        d = hb.distance(mesh.model, _ribbon_point(foot, np.array([0.0]), np.array([0.0]), k), z[v], k)
        # the far corners: Pythagoras with legs t and w/2
        far = {-1: np.arccosh(np.cosh(t) * np.cosh(w / 2)), 0: np.hypot(t, w / 2), 1: np.arccos(np.cos(t) * np.cos(w / 2))}[k]
        np.testing.assert_allclose(d.max(), far, rtol=1e-10)
        f = mesh.faces[mesh.face_labels == label]
        area = hb.triangle_area(mesh.model, z[f[:, 0]], z[f[:, 1]], z[f[:, 2]], k).sum()
        np.testing.assert_allclose(area, hb.band_area(t, w / 2, k), rtol=0.01)


def test_registry_and_estimate():
    assert set(surfaces.KIND_MODULES) >= {"disk", "strip", "pseudosphere", "annulus", "cylinder", "geodesics", "tiling", "mesh"}
    kinds = {t.model_fields["kind"].default for t in surfaces.section_types()}
    assert {"disk", "strip", "pseudosphere", "annulus", "cylinder", "geodesics"} <= kinds
    for mod, kw, _, _ in FAST:
        sec = mod.Section(**kw)
        mesh = surfaces.generate(sec)
        est = surfaces.estimate_faces(sec)
        assert abs(est - len(mesh.faces)) < 0.12 * len(mesh.faces) + 20, (mod.KIND, est, len(mesh.faces))


def test_default_estimates_near_50000():
    for mod in (disk, annulus, strip, pseudosphere, cylinder, geodesics):
        est = surfaces.estimate_faces(mod.Section())
        assert 40_000 < est < 60_000, (mod.KIND, est)


def test_sections_refuse_bad_input():
    import pydantic

    with pytest.raises(pydantic.ValidationError):
        disk.Section(radius=2.0, rings=[1, 3])
    with pytest.raises(pydantic.ValidationError):
        disk.Section(radius=2.0, colour="red")
    with pytest.raises(pydantic.ValidationError):
        disk.Section(radius="2")
    with pytest.raises(pydantic.ValidationError):
        disk.Section(curvature=1, radius=3.2)
    with pytest.raises(pydantic.ValidationError):
        annulus.Section(inner_radius=2, outer_radius=1)
    with pytest.raises(pydantic.ValidationError):
        pseudosphere.Section(y_min=3, y_max=2)
    with pytest.raises(pydantic.ValidationError):
        geodesics.Section(spacing=0.3, ribbon_width=0.4)
    for t in surfaces.section_types():
        assert t.__doc__ and t.__doc__.strip(), t  # the recipe reference's line for the kind
        for name, field in t.model_fields.items():
            assert field.description, (t, name)


def test_generation_refuses_what_it_cannot_mesh():
    from fabkit.errors import StageFailed

    with pytest.raises(StageFailed, match="y_max"):
        pseudosphere.generate(pseudosphere.Section(y_min=1, y_max=100, edge_length=0.05))
    with pytest.raises(StageFailed, match="surface.mesh"):
        annulus.generate(annulus.Section(mesh="quad"))
    with pytest.raises(StageFailed, match="curvature"):
        pseudosphere.generate(pseudosphere.Section(curvature=0))
    with pytest.raises(StageFailed, match="curvature"):
        cylinder.generate(cylinder.Section(curvature=1))


def test_flat_disk_and_spherical_cap_vertices():
    flat = disk.generate(disk.Section(radius=1.0, edge_length=0.1, curvature=0))
    assert flat.model == "euclidean_plane" and flat.curvature == 0
    np.testing.assert_allclose(np.hypot(*flat.uv.T).max(), 1.0)
    cap = disk.generate(disk.Section(radius=np.pi / 2, edge_length=0.1, curvature=1))
    assert cap.model == "sphere_stereographic" and cap.curvature == 1
    # the hemisphere: boundary at |z| = tan(pi/4) = 1, area 2 pi
    np.testing.assert_allclose(np.hypot(*cap.uv.T).max(), 1.0)
    np.testing.assert_allclose(cap.info["mesh_area"], 2 * np.pi, rtol=0.01)


def test_refuses_meshes_too_large_or_too_far_out():
    from fabkit.errors import StageFailed

    with pytest.raises(StageFailed, match="vertices"):
        disk.generate(disk.Section(radius=30.0, edge_length=5.0))  # 2 pi sinh 30 / 5 ~ 7e12 vertices
    with pytest.raises(StageFailed, match="double precision"):
        geodesics.generate(geodesics.Section(count=2, spacing=2.0, ribbon_width=1.0, base_width=1.0, length=25.0, edge_length=0.5))


def test_long_strip_keeps_exact_targets():
    # 80 long: the ends lie e^40 apart in the half-plane; rounding there is still relative
    sec = strip.Section(length=80.0, width=0.5, edge_length=0.25)
    mesh = strip.generate(sec)
    assert mesh.info["target_precision"] < 1e-12
    np.testing.assert_allclose(mesh.info["mesh_area"], strip.exact_area(sec), rtol=0.01)
    e = mesh.rest[mesh.spring_kind == EDGE] / 0.25
    assert 0.75 < e.min() and e.max() < 1.4


def test_pseudosphere_labels_the_part_past_the_rim():
    sec = pseudosphere.Section(y_min=0.5, y_max=3.0, edge_length=0.1)
    mesh = pseudosphere.generate(sec)
    assert mesh.label_names == ["tractricoid (y>=1)", "past the rim (y<1)"]
    z = mesh.uv[:, 0] + 1j * mesh.uv[:, 1]
    y = mesh.uv[:, 1][mesh.faces]
    assert np.all(y[mesh.face_labels == 0] >= 1 - 1e-12) and np.all(y[mesh.face_labels == 1] <= 1 + 1e-12)
    for label, (a, b) in enumerate([(1.0, 3.0), (0.5, 1.0)]):
        f = mesh.faces[mesh.face_labels == label]
        corners = [z[f[:, 0]]]
        for col in (1, 2):
            w = z[f[:, col]]
            corners.append(np.where(np.abs(w - corners[0]) > np.pi, w - np.sign((w - corners[0]).real) * 2 * np.pi, w))
        area = hb.triangle_area("upper_half_plane", *corners).sum()
        np.testing.assert_allclose(area, hb.horocyclic_band_area(2 * np.pi, a, b), rtol=0.01)
    # inside the rim the band is the tractricoid: its exact embedding realises the targets
    v = np.unique(mesh.faces[mesh.face_labels == 0])
    assert hb.tractricoid(z[v]).shape == (len(v), 3)
