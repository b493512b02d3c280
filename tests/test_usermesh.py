"""The mesh kind: a user's file in any model, targets from the metric or the file, checked
against closed forms, and every kind of broken input refused with a message naming it."""

import os
from pathlib import Path

import numpy as np
import pydantic
import pytest

import fabkit.hyperbolic as hb
from fabkit import surfaces
from fabkit.errors import RecipeError, StageFailed
from fabkit.mesh import BEND, EDGE
from fabkit.surfaces import tiling, usermesh


def write_obj(path: Path, xy, faces) -> Path:
    with open(path, "w") as fh:
        for x, y in np.asarray(xy, float):
            fh.write(f"v {float(x)!r} {float(y)!r} 0\n")
        for f in np.asarray(faces) + 1:
            fh.write("f {} {} {}\n".format(*f))
    return path


def write_ply(path: Path, xy, faces, edges=None, prop="length") -> Path:
    xy = np.asarray(xy, float)
    lines = ["ply", "format ascii 1.0", f"element vertex {len(xy)}", "property double x", "property double y", "property double z"]
    lines += [f"element face {len(faces)}", "property list uchar int vertex_indices"]
    if edges is not None:
        lines += [f"element edge {len(edges)}", "property int vertex1", "property int vertex2", f"property double {prop}"]
    lines.append("end_header")
    lines += [f"{float(x)!r} {float(y)!r} 0" for x, y in xy]
    lines += ["3 {} {} {}".format(*f) for f in faces]
    if edges is not None:
        lines += [f"{i} {j} {float(v)!r}" for i, j, v in edges]
    path.write_text("\n".join(lines) + "\n")
    return path


def triangle_xy(K, side):
    """An equilateral geodesic triangle centred at 0 in the curvature's model (side in intrinsic units)."""
    # circumradius R of the equilateral triangle: sinh(s/2) = sinh R sin(pi/3) (sin for the sphere, R sin for flat)
    if K < 0:
        R = np.arcsinh(np.sinh(side / 2) / np.sin(np.pi / 3))
        r = np.tanh(R / 2)
    elif K > 0:
        R = np.arcsin(np.sin(side / 2) / np.sin(np.pi / 3))
        r = np.tan(R / 2)
    else:
        r = side / 2 / np.sin(np.pi / 3)
    t = np.pi / 2 + 2 * np.pi * np.arange(3) / 3
    return np.stack([r * np.cos(t), r * np.sin(t)], -1)


def springs_from_uv(mesh):
    z = mesh.uv[:, 0] + 1j * mesh.uv[:, 1]
    s = mesh.springs
    return hb.distance(mesh.model, z[s[:, 0]], z[s[:, 1]], mesh.curvature)


@pytest.mark.parametrize("K", [-1, 0, 1])
def test_equilateral_triangle_split_to_edge_length(tmp_path, K):
    side = 1.2
    path = write_obj(tmp_path / "tri.obj", triangle_xy(K, side), [[0, 1, 2]])
    sec = usermesh.Section(path=str(path), curvature=K, edge_length=0.1)
    mesh = usermesh.generate(sec)
    exact = float(hb.equilateral_triangle_area(side, K))
    np.testing.assert_allclose(usermesh.exact_area(sec), exact, rtol=1e-12)
    np.testing.assert_allclose(mesh.info["mesh_area"], exact, rtol=1e-9)  # splitting at geodesic midpoints keeps the region
    np.testing.assert_allclose(mesh.info["boundary_length"], 3 * side, rtol=1e-12)
    np.testing.assert_allclose(mesh.info["mesh_boundary_length"], 3 * side, rtol=1e-9)
    assert mesh.info["split_levels"] == 4 and len(mesh.faces) == 4**4
    assert mesh.info["euler_characteristic"] == 1
    e = mesh.rest[mesh.spring_kind == EDGE]
    assert e.max() <= 0.1 and e.min() > 0.04
    np.testing.assert_allclose(mesh.rest, springs_from_uv(mesh), rtol=1e-12)
    assert (mesh.spring_kind == BEND).sum() > 0
    assert surfaces.estimate_faces(sec) == len(mesh.faces)


def test_halfplane_model_gives_the_same_lengths(tmp_path):
    xy = triangle_xy(-1, 0.9)
    w = hb.poincare_to_halfplane(xy[:, 0] + 1j * xy[:, 1])
    disk = usermesh.generate(usermesh.Section(path=str(write_obj(tmp_path / "d.obj", xy, [[0, 1, 2]])), edge_length=0.2))
    half = usermesh.generate(
        usermesh.Section(path=str(write_obj(tmp_path / "h.obj", np.stack([w.real, w.imag], -1), [[0, 1, 2]])), model="upper_half_plane", edge_length=0.2)
    )
    assert half.model == "upper_half_plane"
    np.testing.assert_allclose(np.sort(half.rest), np.sort(disk.rest), rtol=1e-9)
    np.testing.assert_allclose(half.info["mesh_area"], float(hb.equilateral_triangle_area(0.9)), rtol=1e-9)
    np.testing.assert_allclose(half.rest, springs_from_uv(half), rtol=1e-12)


def test_a_tiling_read_back_from_its_obj(tmp_path):
    """The (2,3,7) patch written as OBJ and read as a mesh: area 14 pi / 42, the same springs."""
    src = tiling.generate(tiling.Section(pattern="2,3,7", depth=1, edge_length=0.1))
    path = write_obj(tmp_path / "t237.obj", src.uv, src.faces)
    mesh = usermesh.generate(usermesh.Section(path=str(path)))
    np.testing.assert_allclose(mesh.info["mesh_area"], 14 * np.pi / 42, rtol=1e-9)
    np.testing.assert_array_equal(mesh.faces, src.faces)
    np.testing.assert_allclose(mesh.rest, src.rest, rtol=1e-12)
    assert mesh.info["euler_characteristic"] == 1
    assert mesh.info["source"] == "t237.obj" and len(mesh.info["source_sha256"]) == 64


def test_octant_of_the_sphere(tmp_path):
    # (1,0,0), (0,1,0), (0,0,1) in stereographic coordinates from (0,0,-1): area pi/2, sides pi/2
    path = write_obj(tmp_path / "oct.obj", [[1, 0], [0, 1], [0, 0]], [[0, 1, 2]])
    sec = usermesh.Section(path=str(path), curvature=1, edge_length=0.15)
    mesh = usermesh.generate(sec)
    np.testing.assert_allclose(mesh.info["mesh_area"], np.pi / 2, rtol=1e-9)
    np.testing.assert_allclose(mesh.info["boundary_length"], 3 * np.pi / 2, rtol=1e-12)
    np.testing.assert_allclose(mesh.rest, springs_from_uv(mesh), rtol=1e-12)


def test_lengths_from_the_file(tmp_path):
    """A rhombus of two equilateral hyperbolic triangles of side s, drawn as a flat unit square."""
    s = 0.5
    xy = [[0, 0], [0.5, 0], [0.5, 0.5], [0, 0.5]]
    faces = [[0, 1, 2], [0, 2, 3]]
    edges = [(0, 1, s), (1, 2, s), (0, 2, s), (2, 3, s), (3, 0, s)]
    path = write_ply(tmp_path / "rh.ply", xy, faces, edges)
    mesh = usermesh.generate(usermesh.Section(path=str(path), lengths="file"))
    np.testing.assert_allclose(mesh.rest[mesh.spring_kind == EDGE], s)
    # the other diagonal: sides s, s and the angle 2 alpha of two equilateral corners
    alpha = np.arccos(np.cosh(s) / (1 + np.cosh(s)))
    long = np.arccosh(np.cosh(s) ** 2 - np.sinh(s) ** 2 * np.cos(2 * alpha))
    bend = mesh.rest[mesh.spring_kind == BEND]
    assert len(bend) == 1
    np.testing.assert_allclose(bend[0], long, rtol=1e-12)
    np.testing.assert_allclose(mesh.info["mesh_area"], 2 * float(hb.equilateral_triangle_area(s)), rtol=1e-12)
    np.testing.assert_allclose(mesh.info["boundary_length"], 4 * s, rtol=1e-12)
    # flat: the square's diagonal
    flat = write_ply(tmp_path / "sq.ply", xy, faces, [(0, 1, 1.0), (1, 2, 1.0), (0, 2, np.sqrt(2)), (2, 3, 1.0), (3, 0, 1.0)], prop="len")
    m0 = usermesh.generate(usermesh.Section(path=str(flat), lengths="file", curvature=0, length_property="len"))
    np.testing.assert_allclose(m0.rest[m0.spring_kind == BEND], [np.sqrt(2)], rtol=1e-12)
    np.testing.assert_allclose(m0.info["mesh_area"], 1.0, rtol=1e-12)


def test_relative_path_is_read_from_the_recipe_folder(tmp_path):
    sub = tmp_path / "recipes"
    sub.mkdir()
    write_obj(sub / "tri.obj", triangle_xy(-1, 0.5), [[0, 1, 2]])
    mesh = usermesh.generate(usermesh.Section(path="tri.obj"), base_dir=sub)
    assert len(mesh.faces) == 1
    assert usermesh.file_digest(usermesh.Section(path="tri.obj"), sub) == mesh.info["source_sha256"]
    with pytest.raises(RecipeError, match="no such file"):
        usermesh.generate(usermesh.Section(path="tri.obj"), base_dir=tmp_path)


def test_inconsistent_winding_is_repaired(tmp_path):
    xy = [[0, 0], [0.3, 0], [0.3, 0.3], [0, 0.3]]
    mesh = usermesh.generate(usermesh.Section(path=str(write_obj(tmp_path / "w.obj", xy, [[0, 1, 2], [0, 3, 2]]))))
    he = np.concatenate([mesh.faces[:, [0, 1]], mesh.faces[:, [1, 2]], mesh.faces[:, [2, 0]]])
    assert len(np.unique(he, axis=0)) == 6


SQUARE = [[0, 0], [0.3, 0], [0.3, 0.3], [0, 0.3]]
BAD = {
    "nan": (SQUARE[:3] + [[np.nan, 0.1]], [[0, 1, 2], [0, 2, 3]], "NaN"),
    "duplicate": (SQUARE, [[0, 1, 2], [0, 2, 3], [2, 0, 1]], "duplicate faces"),
    "nonmanifold-edge": (SQUARE + [[0.1, -0.2]], [[0, 1, 2], [0, 2, 3], [0, 4, 2]], "non-manifold edges"),
    "bowtie": (
        [[0, 0], [0.2, 0.05], [0.2, -0.05], [-0.2, 0.05], [-0.2, -0.05]],
        [[0, 2, 1], [0, 3, 4]],
        "non-manifold vertices",
    ),
    "repeat": (SQUARE, [[0, 1, 1], [0, 2, 3]], "repeat a vertex"),
    "outside": ([[0, 0], [1.2, 0], [0, 0.3]], [[0, 1, 2]], "outside the Poincaré disk"),
    "coincident": ([[0, 0], [0.3, 0], [0.3, 0], [0, 0.3]], [[0, 1, 3], [1, 2, 3]], "same x, y"),
    "flat-face": ([[0, 0], [0.1, 0], [0.2, 0]], [[0, 1, 2]], "zero area"),
    "folded": ([[0, 0], [0.3, 0], [0.3, 0.3], [0.2, 0.1]], [[0, 1, 2], [1, 2, 3]], "fold"),
}


@pytest.mark.parametrize("case", list(BAD))
def test_broken_meshes_are_refused_by_name(tmp_path, case):
    xy, faces, words = BAD[case]
    path = write_obj(tmp_path / f"{case}.obj", xy, faces)
    with pytest.raises(StageFailed, match=words) as info:
        usermesh.generate(usermesh.Section(path=str(path)))
    msg = str(info.value)
    assert msg.startswith(f"{case}.obj: ") and "Traceback" not in msg
    assert "surface.path" in msg  # the hint
    assert surfaces.estimate_faces(usermesh.Section(path=str(path))) == 0 or case in ("outside", "coincident", "flat-face", "folded")


def test_an_obj_with_uv_seams_stays_one_sheet(tmp_path):
    """Texture coordinates that differ across an edge (a UV seam) do not cut the surface there."""
    xy = [[0, 0], [0.3, 0], [0.3, 0.3], [0, 0.3]]
    text = "".join(f"v {x} {y} 0\n" for x, y in xy) + "vt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nvt 0.5 0.5\nvn 0 0 1\n"
    text += "f 1/1/1 2/2/1 3/3/1\nf 1/5/1 3/5/1 4/4/1\n"  # vertices 1 and 3 take other texture coordinates in the second face
    (tmp_path / "seam.obj").write_text(text)
    mesh = usermesh.generate(usermesh.Section(path=str(tmp_path / "seam.obj")))
    assert len(mesh.uv) == 4 and len(mesh.faces) == 2
    assert (mesh.spring_kind == BEND).sum() == 1  # the diagonal is shared: one hinge across it


def test_obj_reader_reads_what_exporters_write(tmp_path):
    """Blender-style files: relative corners, v/vt/vn corners, polygons as fans, a material library that is not there."""
    from fabkit.io.obj import read_obj

    text = "# exported\nmtllib missing.mtl\no Plane\nv -0.3 -0.3 0\nv 0.3 -0.3 0\nv 0.3 0.3 0 1.0\nv -0.3 0.3 0 0.5 0.5 0.5\n"
    text += "vt 0 0\nvn 0 0 1\nusemtl Material\ns 0\nf -4/1/1 -3/1/1 -2/1/1 \\\n -1/1/1\nl 1 3\n"
    (tmp_path / "plane.obj").write_text(text)
    vertices, faces = read_obj(tmp_path / "plane.obj")
    assert vertices.shape == (4, 3) and vertices[3].tolist() == [-0.3, 0.3, 0.0]
    assert faces.tolist() == [[0, 1, 2], [0, 2, 3]]
    mesh = usermesh.generate(usermesh.Section(path=str(tmp_path / "plane.obj")))
    assert len(mesh.faces) == 2 and (mesh.spring_kind == BEND).sum() == 1


@pytest.mark.parametrize(
    "text, words",
    [
        ("v 0 0 0\nv 1 0\n", "line 2: a vertex needs three numbers"),
        ("v 0 0 0\nv 0.1 0 0\nf 1 2\n", "line 3: a face needs at least three corners"),
        ("v 0 0 0\nv 0.1 0 0\nf 1 2 3\nv 0 0.1 0\n", "line 3: face corner '3' names no vertex .the file has 2 before this line"),
        ("v 0 0 0\nv 0.1 0 0\nv 0 0.1 0\nf 1 2 x\n", "line 4: a face corner must start with a vertex number, got 'x'"),
        ("v 0 0 0\nf 0 1 2\n", "line 2: face corner '0' names no vertex"),
    ],
)
def test_a_malformed_obj_line_is_named(tmp_path, text, words):
    (tmp_path / "bad.obj").write_text(text)
    with pytest.raises(StageFailed, match=words) as info:
        usermesh.generate(usermesh.Section(path=str(tmp_path / "bad.obj")))
    assert str(info.value).startswith("bad.obj: cannot read the file as a mesh (line ")


def test_a_bad_vertex_is_named_as_the_file_numbers_it(tmp_path):
    """OBJ counts vertices from 1, PLY from 0; a vertex no face uses does not shift the count."""
    xy = [[0.5, 0.5], [0, 0], [1.2, 0], [0, 0.3]]  # the first is unused, the third outside the disk
    faces = [[1, 2, 3]]
    with pytest.raises(StageFailed, match=r"first: vertex 3 at \(1.2, 0\)"):
        usermesh.generate(usermesh.Section(path=str(write_obj(tmp_path / "m.obj", xy, faces))))
    with pytest.raises(StageFailed, match=r"first: vertex 2 at \(1.2, 0\)"):
        usermesh.generate(usermesh.Section(path=str(write_ply(tmp_path / "m.ply", xy, faces))))


def test_file_problems_are_named(tmp_path):
    with pytest.raises(RecipeError, match="surface.path: is required"):
        usermesh.generate(usermesh.Section())
    with pytest.raises(RecipeError, match="no such file"):
        usermesh.generate(usermesh.Section(path=str(tmp_path / "missing.obj")))
    (tmp_path / "m.stl").write_text("solid x\nendsolid x\n")
    with pytest.raises(RecipeError, match="OBJ, PLY or OFF"):
        usermesh.generate(usermesh.Section(path=str(tmp_path / "m.stl")))
    (tmp_path / "garbage.ply").write_text("this is not a mesh\n")
    with pytest.raises(StageFailed, match="cannot read"):
        usermesh.generate(usermesh.Section(path=str(tmp_path / "garbage.ply")))
    (tmp_path / "empty.obj").write_text("# nothing here\n")
    with pytest.raises(StageFailed, match="no triangles"):
        usermesh.generate(usermesh.Section(path=str(tmp_path / "empty.obj")))


def test_file_length_problems_are_named(tmp_path):
    xy = [[0, 0], [0.5, 0], [0.5, 0.5], [0, 0.5]]
    faces = [[0, 1, 2], [0, 2, 3]]
    obj = write_obj(tmp_path / "a.obj", xy, faces)
    with pytest.raises(StageFailed, match="PLY file with an 'edge' element"):
        usermesh.generate(usermesh.Section(path=str(obj), lengths="file"))
    some = write_ply(tmp_path / "some.ply", xy, faces, [(0, 1, 0.5), (1, 2, 0.5), (0, 2, 0.5)])
    with pytest.raises(StageFailed, match="2 mesh edges have no length"):
        usermesh.generate(usermesh.Section(path=str(some), lengths="file"))
    impossible = write_ply(tmp_path / "imp.ply", xy, faces, [(0, 1, 0.1), (1, 2, 0.1), (0, 2, 0.5), (2, 3, 0.5), (3, 0, 0.5)])
    with pytest.raises(StageFailed, match="make no triangle"):
        usermesh.generate(usermesh.Section(path=str(impossible), lengths="file"))
    negative = write_ply(tmp_path / "neg.ply", xy, faces, [(0, 1, -0.1), (1, 2, 0.1), (0, 2, 0.5), (2, 3, 0.5), (3, 0, 0.5)])
    with pytest.raises(StageFailed, match="not positive finite"):
        usermesh.generate(usermesh.Section(path=str(negative), lengths="file"))
    wrong = write_ply(tmp_path / "wrong.ply", xy, faces, [(0, 1, 0.5)], prop="weight")
    with pytest.raises(StageFailed, match="lacks the properties"):
        usermesh.generate(usermesh.Section(path=str(wrong), lengths="file"))


def test_sections_refuse_bad_combinations():
    with pytest.raises(pydantic.ValidationError, match="curvature -1"):
        usermesh.Section(path="a.obj", model="upper_half_plane", curvature=0)
    with pytest.raises(pydantic.ValidationError, match="lengths: file"):
        usermesh.Section(path="a.ply", lengths="file", edge_length=0.1)
    with pytest.raises(StageFailed, match="surface.mesh"):
        usermesh.generate(usermesh.Section(path="a.obj", mesh="quad"))


def test_sphere_lengths_from_the_file(tmp_path):
    """The octant of the unit sphere given by its side lengths pi/2: area pi/2."""
    xy = [[0.5, 0], [0, 0.5], [0, 0]]
    path = write_ply(tmp_path / "oct.ply", xy, [[0, 1, 2]], [(0, 1, np.pi / 2), (1, 2, np.pi / 2), (2, 0, np.pi / 2)])
    mesh = usermesh.generate(usermesh.Section(path=str(path), lengths="file", curvature=1))
    np.testing.assert_allclose(mesh.info["mesh_area"], np.pi / 2, rtol=1e-12)
    np.testing.assert_allclose(mesh.info["min_angle_deg"], 90.0, rtol=1e-12)
    assert mesh.model == "sphere_stereographic"


def test_any_small_obj_gives_a_mesh_or_one_clear_error(tmp_path):
    """Random vertices (some NaN, some far out) and random faces (some out of range): never a traceback."""
    from hypothesis import HealthCheck, given, settings
    from hypothesis import strategies as st

    coord = st.one_of(st.floats(-0.9, 0.9), st.just(float("nan")), st.floats(-5, 5))
    counter = iter(range(10**6))

    @settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
    @given(
        xy=st.lists(st.tuples(coord, coord), min_size=0, max_size=7),
        faces=st.lists(st.tuples(st.integers(0, 7), st.integers(0, 7), st.integers(0, 7)), min_size=0, max_size=8),
    )
    def check(xy, faces):
        path = tmp_path / f"f{next(counter)}.obj"
        text = "".join(f"v {x!r} {y!r} 0\n" for x, y in xy) + "".join(f"f {a + 1} {b + 1} {c + 1}\n" for a, b, c in faces)
        path.write_text(text)
        try:
            mesh = usermesh.generate(usermesh.Section(path=str(path)))
        except (StageFailed, RecipeError) as exc:
            assert "\n" not in exc.message and exc.message.startswith(path.name)
            return
        assert mesh.info["euler_characteristic"] <= 2 and len(mesh.faces) >= 1
        np.testing.assert_allclose(mesh.rest, springs_from_uv(mesh), rtol=1e-12)

    check()


def test_a_tiny_edge_length_is_refused_by_the_face_budget_before_splitting(repo_root):
    """0.001 on the heptagon needs 12 splits; the old estimate stopped counting at 8 and the build ran for minutes."""
    from fabkit.recipe import load_recipe

    recipe = repo_root / "recipes" / "heptagon-mesh.yaml"
    with pytest.raises(RecipeError, match="over the budget") as info:
        load_recipe(recipe, ["surface.edge_length=0.001"])
    assert str(info.value).startswith(f"{recipe}: surface.edge_length: ")
    assert load_recipe(recipe).surface.edge_length == 0.1  # the gallery's own is well within it


def test_mesh_file_errors_name_the_recipe_file(tmp_path):
    from fabkit.recipe import load_recipe

    (tmp_path / "folder.obj").mkdir()
    os.mkfifo(tmp_path / "fifo.obj")
    for path, words in (("folder.obj", "is a folder"), ("missing.obj", "no such file"), ("fifo.obj", "not a regular file")):
        recipe = tmp_path / f"r-{words.split()[-1]}.yaml"
        recipe.write_text(f"surface: {{kind: mesh, path: {path}}}\n")
        with pytest.raises(RecipeError) as info:
            load_recipe(recipe)
        assert str(info.value).startswith(f"{recipe}: surface.path: '{path}': {words}"), str(info.value)
