"""The tiling kind against closed forms: tile sides and areas (Gauss-Bonnet), patch area and
topology, the soccer balls of the three geometries, labels, tile edges, springs from uv."""

import numpy as np
import pydantic
import pytest

import fabkit.hyperbolic as hb
from fabkit.artifact import from_bytes, to_bytes
from fabkit.mesh import BEND, EDGE, SHEAR, IntrinsicMesh
from fabkit.surfaces import estimate_faces, tiling

CASES = {
    "soccer-h": dict(pattern="soccer", depth=3, edge_length=0.08),
    "soccer-e": dict(pattern="soccer", curvature=0, depth=3, edge_length=0.08),
    "soccer-s": dict(pattern="soccer", curvature=1, edge_length=0.1),
    "soccer-s-cap": dict(pattern="soccer", curvature=1, depth=2, edge_length=0.1),
    "237-depth": dict(pattern="2,3,7", depth=2, edge_length=0.06),
    "237-radius": dict(pattern="2,3,7", radius=1.5, edge_length=0.1),
    "235": dict(pattern="2,3,5", curvature=1, edge_length=0.1),
    "225": dict(pattern="2,2,5", curvature=1, edge_length=0.15),  # tiles from pole to equator: the chart spaces their edges' points unevenly
    "236": dict(pattern="2,3,6", curvature=0, depth=3, edge_length=0.08),
}


@pytest.fixture(scope="module")
def meshes():
    return {k: (tiling.Section(**kw), tiling.generate(tiling.Section(**kw))) for k, kw in CASES.items()}


def z_of(mesh):
    return mesh.uv[:, 0] + 1j * mesh.uv[:, 1]


def polygon_angle(K, n, s):
    """Interior angle of the regular n-gon of side s: cos(pi/n) = cosh(s/2) sin(A/2) (cos(s/2) on the sphere)."""
    c = np.cosh(s / 2) if K < 0 else np.cos(s / 2)
    return 2 * np.arcsin(np.cos(np.pi / n) / c)


def polygon_area(K, n, s):
    if K == 0:
        return n * s**2 / (4 * np.tan(np.pi / n))
    d = (n - 2) * np.pi - n * polygon_angle(K, n, s)
    return d if K < 0 else -d


SIDES = {"hexagon": 6, "heptagon": 7, "pentagon": 5, "hexagon_6fold": 6}


def test_237_triangle_sides_and_area():
    from fabkit.surfaces.tiling.group import triangle_sides

    # FIELD-NOTES: sides 0.62067 (opposite pi/2), 0.54527 (opposite pi/3), 0.28313 (opposite pi/7)
    np.testing.assert_allclose(triangle_sides(-1, 2, 3, 7), [0.62067, 0.54527, 0.28313], atol=6e-6)
    sec = tiling.Section(pattern="2,3,7", depth=1, edge_length=0.3)
    mesh = tiling.generate(sec)
    # 14 triangles about the 7-fold point, area pi/42 each
    assert mesh.info["tile_counts"] == {"triangle_even": 7, "triangle_odd": 7}
    np.testing.assert_allclose(tiling.exact_area(sec), 14 * np.pi / 42, rtol=1e-12)
    # each tile's corners (the vertices where the tile's edges turn) are 0.62067 / 0.54527 / 0.28313 apart
    p = tiling.patch(sec)
    space = p.pattern.space
    for ids in p.corner_ids:
        c = p.corner_points[ids]
        d = np.sort(space.distance(c, np.roll(c, -1, axis=0)))
        np.testing.assert_allclose(d, [0.28313, 0.54527, 0.62067], atol=6e-6)


@pytest.mark.parametrize("K,n", [(-1, 7), (0, 6), (1, 5)])
def test_soccer_edge_closes_the_vertex(K, n):
    """Regular faces, vertex figure n.6.6: the n-gon's angle plus two hexagon angles is 2 pi."""
    from fabkit.surfaces.tiling.patterns import soccer_geometry

    n_, _, s = soccer_geometry(K)
    assert n_ == n
    if K == -1:
        np.testing.assert_allclose(s, 0.33440, atol=1e-5)  # FIELD-NOTES
    if K != 0:
        np.testing.assert_allclose(polygon_angle(K, n, s) + 2 * polygon_angle(K, 6, s), 2 * np.pi, rtol=1e-12)
    if K == 1:
        # truncated icosahedron inscribed in the unit sphere: chord edge 4 / sqrt(58 + 18 sqrt 5)
        chord = 4 / np.sqrt(58 + 18 * np.sqrt(5))
        np.testing.assert_allclose(2 * np.arcsin(chord / 2), s, rtol=1e-12)


@pytest.mark.parametrize("case", list(CASES))
def test_area_topology_and_springs(meshes, case):
    sec, mesh = meshes[case]
    K = sec.curvature
    info = mesh.info
    z = z_of(mesh)
    f = mesh.faces
    # area: the mesh's geodesic triangles, recomputed from uv, against the tiles' closed forms
    area = hb.triangle_area(mesh.model, z[f[:, 0]], z[f[:, 1]], z[f[:, 2]], K).sum()
    counts = info["tile_counts"]
    if sec.pattern == "soccer":
        s = info["tile_edge_length"]
        expected = sum(c * polygon_area(K, SIDES[name], s) for name, c in counts.items())
    else:
        p, q, r = map(int, sec.pattern.split(","))
        if K == 0:
            tri = tiling.patch(sec).pattern.types[0].area  # flat: the shape is fixed, the size is a choice
            a, b, _ = (0.62067 * np.sin(np.pi / x) / np.sin(np.pi / 2) for x in (p, q, r))
            np.testing.assert_allclose(tri, 0.5 * a * b * np.sin(np.pi / r), rtol=1e-9)
        else:
            tri = abs(np.pi * (1 - 1 / p - 1 / q - 1 / r))
        expected = tri * sum(counts.values())
    np.testing.assert_allclose(area, expected, rtol=1e-9)
    np.testing.assert_allclose(info["area"], expected, rtol=1e-12)
    np.testing.assert_allclose(info["mesh_area"], expected, rtol=1e-9)
    # topology
    edges = np.unique(np.sort(np.concatenate([f[:, [0, 1]], f[:, [1, 2]], f[:, [2, 0]]]), axis=1), axis=0)
    chi = mesh.n_vertices - len(edges) + len(f)
    closed = K == 1 and sec.depth is None and sec.radius is None
    assert chi == info["euler_characteristic"] == (2 if closed else 1)
    directed = np.concatenate([f[:, [0, 1]], f[:, [1, 2]], f[:, [2, 0]]])
    assert len(np.unique(directed, axis=0)) == len(directed), "faces not consistently oriented"
    assert len(np.unique(f)) == mesh.n_vertices
    # counter-clockwise in uv; on the whole sphere, seen from outside (uv is far from straight by the pole)
    a, b, c = z[f[:, 0]], z[f[:, 1]], z[f[:, 2]]
    ccw = ((b - a) * np.conj(c - a)).imag < 0
    if closed:
        X = hb.stereographic_to_sphere(z)
        assert (np.einsum("ij,ij->i", X[f[:, 0]], np.cross(X[f[:, 1]], X[f[:, 2]])) > 0).all()
        near = np.abs(z[f]).max(axis=1) < 5.0
        assert ccw[near].all() and near.sum() > 0.9 * len(f)
        assert not ccw[info["pole_face"]]
    else:
        assert ccw.all()
    # springs: every mesh edge once as EDGE, a BEND per interior edge; targets from uv
    s = mesh.springs
    np.testing.assert_array_equal(np.unique(np.sort(s[mesh.spring_kind == EDGE], axis=1), axis=0), edges)
    d = hb.distance(mesh.model, z[s[:, 0]], z[s[:, 1]], K)
    np.testing.assert_allclose(mesh.rest, d, rtol=1e-12)
    interior = len(edges) - info["n_boundary_edges"]
    assert 0.95 * interior <= (mesh.spring_kind == BEND).sum() <= interior
    # the boundary: its length is the sum of the patch's outer tile edges
    np.testing.assert_allclose(info["mesh_boundary_length"], info["boundary_length"], rtol=1e-9)
    # edges stay near the target, triangles well shaped (the (2,3,7) tile itself has a 25.7 degree corner)
    assert 0.4 < info["edge_ratio_min"] and info["edge_ratio_max"] < 1.6
    assert info["min_angle_deg"] > 20


@pytest.mark.parametrize("case", list(CASES))
def test_labels_tiles_and_tile_edges(meshes, case):
    sec, mesh = meshes[case]
    K = sec.curvature
    info = mesh.info
    z = z_of(mesh)
    f = mesh.faces
    face_tile = np.asarray(info["face_tile"])
    assert len(face_tile) == len(f) and len(mesh.face_labels) == len(f)
    p = tiling.patch(sec)
    names = mesh.label_names
    assert names == [t.name for t in p.pattern.types]
    # each tile's faces carry one label, and add up to the area of its type
    fa = hb.triangle_area(mesh.model, z[f[:, 0]], z[f[:, 1]], z[f[:, 2]], K)
    tile_area = np.bincount(face_tile, weights=fa)
    for t in range(info["n_tiles"]):
        labels = np.unique(mesh.face_labels[face_tile == t])
        assert len(labels) == 1
        np.testing.assert_allclose(tile_area[t], p.pattern.types[labels[0]].area, rtol=1e-9)
    # the marked edges are exactly the mesh edges between two tiles, or on the patch's rim
    he = np.concatenate([f[:, [0, 1]], f[:, [1, 2]], f[:, [2, 0]]])
    owner = np.tile(face_tile, 3)
    key = np.sort(he, axis=1)
    edges, inv = np.unique(key, axis=0, return_inverse=True)
    inv = inv.ravel()
    lo = np.full(len(edges), 10**9)
    hi = np.full(len(edges), -1)
    np.minimum.at(lo, inv, owner)
    np.maximum.at(hi, inv, owner)
    n_faces = np.bincount(inv, minlength=len(edges))
    between = (lo != hi) | (n_faces == 1)
    marked = {tuple(e) for e in info["tile_edges"]}
    assert marked == {tuple(e) for e in edges[between]}
    # and their total length is the patch's tile edges' total length
    tl = np.asarray(info["tile_edges"])
    total = hb.distance(mesh.model, z[tl[:, 0]], z[tl[:, 1]], K).sum()
    c = p.corner_points[p.tile_edges]
    np.testing.assert_allclose(total, p.pattern.space.distance(c[:, 0], c[:, 1]).sum(), rtol=1e-9)
    if sec.pattern == "soccer":
        np.testing.assert_allclose(total, len(p.tile_edges) * info["tile_edge_length"], rtol=1e-9)


def test_truncated_icosahedron_is_the_soccer_ball(meshes):
    sec, mesh = meshes["soccer-s"]
    info = mesh.info
    assert info["tile_counts"] == {"hexagon": 20, "pentagon": 12}
    assert info["closed"] and info["euler_characteristic"] == 2
    np.testing.assert_allclose(info["mesh_area"], 4 * np.pi, rtol=1e-9)
    assert info["n_boundary_edges"] == 0 and info["boundary_length"] == 0
    # tile level: 60 corners, 90 edges, 32 faces
    p = tiling.patch(sec)
    assert (len(p.corner_points), len(p.tile_edges), len(p.tile_type)) == (60, 90, 32)
    # every corner of the ball is on one pentagon and two hexagons
    penta = [set(ids) for ids, t in zip(p.corner_ids, p.tile_type) if p.pattern.types[t].name == "pentagon"]
    seen = np.zeros(60, int)
    for s in penta:
        seen[list(s)] += 1
    assert (seen == 1).all()
    # the mesh back on the sphere: unit vectors, and the pole face covers (0, 0, -1)
    z = z_of(mesh)
    X = hb.stereographic_to_sphere(z)
    np.testing.assert_allclose(np.linalg.norm(X, axis=1), 1.0, rtol=1e-12)
    tri = X[mesh.faces[info["pole_face"]]]
    w = np.linalg.solve(tri.T, np.array([0.0, 0.0, -1.0]))
    assert (w > 0).all()


def test_euclidean_soccer_is_regular_hexagons(meshes):
    sec, mesh = meshes["soccer-e"]
    info = mesh.info
    assert set(info["tile_counts"]) == {"hexagon", "hexagon_6fold"}
    s = info["tile_edge_length"]
    assert s == pytest.approx(0.3344)
    n = sum(info["tile_counts"].values())
    np.testing.assert_allclose(info["mesh_area"], n * 1.5 * np.sqrt(3) * s**2, rtol=1e-12)
    # the 6-fold hexagons are the ones where the ball has its pentagons: none two share an edge
    p = tiling.patch(sec)
    t6 = [i for i, t in enumerate(p.pattern.types) if t.name == "hexagon_6fold"][0]
    both = (p.edge_tiles >= 0).all(axis=1)
    et = p.edge_tiles[both]
    assert not ((p.tile_type[et[:, 0]] == t6) & (p.tile_type[et[:, 1]] == t6)).any()
    # scale follows tile_edge
    m2 = tiling.generate(tiling.Section(curvature=0, depth=2, tile_edge=1.0, edge_length=0.2))
    assert m2.info["tile_edge_length"] == pytest.approx(1.0)


def test_depth_layers_of_the_hyperbolic_ball():
    one = tiling.patch(tiling.Section(depth=1))
    two = tiling.patch(tiling.Section(depth=2))
    assert one.counts() == {"hexagon": 0, "heptagon": 1}
    assert two.counts() == {"hexagon": 7, "heptagon": 1}
    s = 0.3343951728664
    np.testing.assert_allclose(two.area, polygon_area(-1, 7, s) + 7 * polygon_area(-1, 6, s), rtol=1e-9)
    np.testing.assert_allclose(two.boundary_length, 21 * s, rtol=1e-9)  # 7 hexagons x 3 outer edges


def test_radius_keeps_the_tiles_whose_centre_is_inside():
    sec = tiling.Section(pattern="2,3,7", radius=1.5, edge_length=0.1)
    p = tiling.patch(sec)
    space = p.pattern.space
    d = space.distance(space.origin, p.centres)
    assert d.max() <= 1.5 + 1e-9
    wider = tiling.patch(tiling.Section(pattern="2,3,7", radius=2.0))
    assert len(wider.tile_type) > len(p.tile_type)
    # the patch is a disk, however ragged the rim
    assert p.euler_characteristic == wider.euler_characteristic == 1


def test_estimate_and_default_size(meshes):
    for key in ("soccer-h", "237-depth", "soccer-s"):
        sec, mesh = meshes[key]
        est = estimate_faces(sec)
        assert abs(est - len(mesh.faces)) < 0.12 * len(mesh.faces)
    for kw in (dict(), dict(curvature=0), dict(curvature=1), dict(pattern="2,3,7")):
        assert 5_000 < estimate_faces(tiling.Section(**kw)) <= 50_000


def test_artifact_round_trip(meshes):
    _, mesh = meshes["soccer-s-cap"]
    back = IntrinsicMesh.from_artifact(from_bytes(to_bytes(mesh.to_artifact())))
    np.testing.assert_array_equal(back.faces, mesh.faces)
    assert back.info["tile_edges"] == mesh.info["tile_edges"]
    assert back.info["face_tile"] == mesh.info["face_tile"]
    assert back.label_names == mesh.label_names and back.model == "sphere_stereographic"


def test_sections_refuse_bad_input():
    with pytest.raises(pydantic.ValidationError, match="radius or depth"):
        tiling.Section(radius=2.0, depth=3)
    with pytest.raises(pydantic.ValidationError, match="curvature -1"):
        tiling.Section(pattern="2,3,7", curvature=0)
    with pytest.raises(pydantic.ValidationError, match="curvature 0"):
        tiling.Section(pattern="2,3,6")
    with pytest.raises(pydantic.ValidationError, match="soccer"):
        tiling.Section(pattern="football")
    with pytest.raises(pydantic.ValidationError, match="flat tiling"):
        tiling.Section(tile_edge=0.5)
    with pytest.raises(pydantic.ValidationError):
        tiling.Section(depth=0)


@pytest.mark.parametrize("case", ["soccer-h", "soccer-s", "237-radius"])
def test_tile_edge_paths_join_corners(meshes, case):
    sec, mesh = meshes[case]
    info = mesh.info
    p = tiling.patch(sec)
    paths = info["tile_edge_paths"]
    corners = set(info["tile_corners"])
    assert len(paths) == len(p.tile_edges) and len(corners) == len(p.corner_points)
    segs = set()
    z = z_of(mesh)
    for q in paths:
        assert q[0] in corners and q[-1] in corners and not corners & set(q[1:-1])
        segs |= {tuple(sorted(e)) for e in zip(q[:-1], q[1:])}
        # the path runs along one geodesic: its length is the distance of its ends
        length = hb.distance(mesh.model, z[q[:-1]], z[q[1:]], sec.curvature).sum()
        np.testing.assert_allclose(length, hb.distance(mesh.model, z[q[0]], z[q[-1]], sec.curvature), rtol=1e-9)
    assert segs == {tuple(e) for e in info["tile_edges"]}
    # three tiles at every corner of the soccer balls' interior
    if sec.pattern == "soccer":
        deg = np.bincount(np.array([[q[0], q[-1]] for q in paths]).ravel())
        assert set(deg[list(corners)]) <= {2, 3}
        if info["closed"]:
            assert (deg[list(corners)] == 3).all()


@pytest.mark.parametrize("pattern", ["soccer", "2,3,7"])
def test_every_radius_gives_a_manifold_disk(pattern):
    """Coarse meshes of many radii: one boundary loop, every vertex a single fan, Euler characteristic 1."""
    for r in np.arange(0.5, 2.76, 0.25):
        mesh = tiling.generate(tiling.Section(pattern=pattern, radius=float(r), edge_length=0.7))
        f = mesh.faces
        he = np.concatenate([f[:, [0, 1]], f[:, [1, 2]], f[:, [2, 0]]])
        assert len(np.unique(he, axis=0)) == len(he)
        edges, counts = np.unique(np.sort(he, axis=1), axis=0, return_counts=True)
        assert counts.max() <= 2
        bnd = edges[counts == 1]
        # the boundary is one closed loop through distinct vertices
        deg = np.bincount(bnd.ravel(), minlength=mesh.n_vertices)
        assert set(np.unique(deg[deg > 0])) == {2}
        from scipy.sparse import coo_matrix
        from scipy.sparse.csgraph import connected_components

        g = coo_matrix((np.ones(len(bnd)), (bnd[:, 0], bnd[:, 1])), shape=(mesh.n_vertices,) * 2)
        ncomp, lab = connected_components(g, directed=False)
        assert len(np.unique(lab[deg > 0])) == 1
        assert mesh.n_vertices - len(edges) + len(f) == 1


def test_an_empty_region_is_a_recipe_error():
    from fabkit.errors import RecipeError

    with pytest.raises(RecipeError, match="surface.radius: no tile centre lies within radius 0.25"):
        tiling.generate(tiling.Section(pattern="2,3,7", radius=0.25))


@pytest.mark.parametrize(
    "pattern,K,centre,counts",
    [
        ("soccer", -1, "ngon", {"heptagon": 1}),
        ("soccer", -1, "hexagon", {"hexagon": 1}),
        ("soccer", -1, "vertex", {"hexagon": 2, "heptagon": 1}),
        ("soccer", 1, "vertex", {"hexagon": 2, "pentagon": 1}),
        ("soccer", 0, "edge", {"hexagon": 2}),
        ("2,3,7", -1, "vertex_r", {"triangle_even": 7, "triangle_odd": 7}),
        ("2,3,7", -1, "vertex_q", {"triangle_even": 3, "triangle_odd": 3}),
        ("2,3,7", -1, "vertex_p", {"triangle_even": 2, "triangle_odd": 2}),
        ("2,3,7", -1, "triangle", {"triangle_even": 1}),
    ],
)
def test_centre_chooses_the_tiles_at_the_origin(pattern, K, centre, counts):
    sec = tiling.Section(pattern=pattern, curvature=K, centre=centre, depth=1, edge_length=0.1)
    mesh = tiling.generate(sec)
    got = {k: v for k, v in mesh.info["tile_counts"].items() if v}
    assert got == counts
    z = z_of(mesh)
    corners = np.abs(z[mesh.info["tile_corners"]])
    if centre.startswith("vertex"):
        assert corners.min() < 1e-12  # a tile corner at the origin
    else:
        assert corners.min() > 0.05
    if centre == "edge":
        # the origin is the midpoint of the edge the two hexagons share
        ends = np.array([[q[0], q[-1]] for q in mesh.info["tile_edge_paths"]])
        d = hb.distance(mesh.model, z[ends[:, 0]], z[ends[:, 1]] * 0, K)
        d2 = hb.distance(mesh.model, z[ends[:, 1]], 0 * z[ends[:, 1]], K)
        both = np.isclose(d, d2, rtol=1e-9) & np.isclose(d, mesh.info["tile_edge_length"] / 2, rtol=1e-9)
        assert both.sum() == 1


def test_centre_must_belong_to_the_pattern():
    with pytest.raises(pydantic.ValidationError, match="expected one of vertex_r"):
        tiling.Section(pattern="2,3,7", centre="hexagon")
    with pytest.raises(pydantic.ValidationError, match="expected one of ngon"):
        tiling.Section(centre="vertex_p")


@pytest.mark.parametrize(
    "kw",
    [dict(depth=2, edge_length=0.05), dict(curvature=1, edge_length=0.1), dict(pattern="2,3,7", depth=1, edge_length=0.04)],
    ids=["soccer-h", "ball", "237"],
)
def test_quad_meshes_of_tilings(kw):
    sec = tiling.Section(mesh="quad", **kw)
    mesh = tiling.generate(sec)
    info = mesh.info
    K = sec.curvature
    z = z_of(mesh)
    f = mesh.faces
    nq = info["n_quads"]
    assert len(f) == 2 * nq and (mesh.spring_kind == SHEAR).sum() == 2 * nq
    # the quads tile the patch exactly
    fa = hb.triangle_area(mesh.model, z[f[:, 0]], z[f[:, 1]], z[f[:, 2]], K)
    np.testing.assert_allclose(fa.sum(), info["area"], rtol=1e-9)
    closed = info["closed"]
    assert info["euler_characteristic"] == (2 if closed else 1)
    directed = np.concatenate([f[:, [0, 1]], f[:, [1, 2]], f[:, [2, 0]]])
    assert len(np.unique(directed, axis=0)) == len(directed)
    if closed:
        X = hb.stereographic_to_sphere(z)
        assert (np.einsum("ij,ij->i", X[f[:, 0]], np.cross(X[f[:, 1]], X[f[:, 2]])) > 0).all()
    # targets from uv; a bending spring spans two cells
    s = mesh.springs
    np.testing.assert_allclose(mesh.rest, hb.distance(mesh.model, z[s[:, 0]], z[s[:, 1]], K), rtol=1e-12)
    e = mesh.rest[mesh.spring_kind == EDGE]
    b = mesh.rest[mesh.spring_kind == BEND]
    assert b.min() > e.min() and b.max() <= 2 * e.max() + 1e-12
    # each tile's faces carry its label and add up to its type's area
    p = tiling.patch(sec)
    face_tile = np.asarray(info["face_tile"])
    tile_area = np.bincount(face_tile, weights=fa)
    for t in range(info["n_tiles"]):
        labels = np.unique(mesh.face_labels[face_tile == t])
        assert len(labels) == 1
        np.testing.assert_allclose(tile_area[t], p.pattern.types[labels[0]].area, rtol=1e-9)
    # tile edges: quad sides (EDGE springs), their length the patch's tile edges'
    edge_set = {tuple(x) for x in np.sort(s[mesh.spring_kind == EDGE], axis=1)}
    assert {tuple(x) for x in info["tile_edges"]} <= edge_set
    tl = np.asarray(info["tile_edges"])
    c = p.corner_points[p.tile_edges]
    np.testing.assert_allclose(
        hb.distance(mesh.model, z[tl[:, 0]], z[tl[:, 1]], K).sum(), p.pattern.space.distance(c[:, 0], c[:, 1]).sum(), rtol=1e-9
    )
    assert abs(estimate_faces(sec) - len(f)) < 0.35 * len(f)  # coarse: the tiles round the segment counts


def test_the_same_section_gives_the_same_bytes():
    sec = tiling.Section(curvature=1, edge_length=0.12)
    first = to_bytes(tiling.generate(sec).to_artifact())
    tiling._patch.cache_clear()
    assert to_bytes(tiling.generate(sec).to_artifact()) == first
