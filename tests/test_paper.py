"""Paper templates: pieces that lie flat within 2 %, that glue back into the mesh from their labels alone, and the stage."""

import json

import numpy as np
import pytest

from fabkit.paper.reassemble import glue, reassemble, topology
from fabkit.paper.template import Options, make_pieces
from fabkit.surfaces import disk, generate, pseudosphere, strip, tiling

A4 = Options(scale_mm=30, fit_mm=(190.0, 277.0))


def _labels(pieces, seams):
    """What is printed: per seam number, the two pieces and the run of each piece's boundary that carries it."""
    out = {}
    for s in seams:
        for side in (0, 1):
            out.setdefault(s.number, []).append((s.pieces[side], pieces[s.pieces[side]].local_ids(s.chains[side])))
    return out


def _check_reassembly(mesh, pieces, seams):
    labels = _labels(pieces, seams)
    assert all(len(v) == 2 for v in labels.values()), "every seam number is printed on exactly two pieces"
    glued = glue([p.faces for p in pieces], labels)
    assert topology(glued) == topology(mesh.faces)
    assert topology(glued)["euler_characteristic"] == mesh.info["euler_characteristic"]
    # and the gluing is the mesh itself: each glued vertex is one mesh vertex, each face the mesh's face
    mesh_ids = np.concatenate([p.vertices[p.faces] for p in pieces])
    pairs = {}
    for g, m in zip(glued.ravel(), mesh_ids.ravel()):
        assert pairs.setdefault(int(g), int(m)) == int(m)
    assert len(set(pairs.values())) == len(pairs) == mesh.n_vertices
    assert sorted(map(tuple, np.sort(mesh_ids, axis=1))) == sorted(map(tuple, np.sort(mesh.faces, axis=1)))


def test_strip_pieces_are_bands_within_2_percent_and_reassemble():
    mesh = generate(strip.Section(length=3.0, width=0.6, edge_length=0.15))
    pieces, seams, width = make_pieces(mesh, "strip", A4)
    assert width == A4.strip_width and len(pieces) == 4  # 1.2 across in bands of at most 0.3
    worst = max(np.abs(p.error).max() for p in pieces)
    assert worst < 0.02, worst
    _check_reassembly(mesh, pieces, seams)


def test_soccer_ball_is_cut_into_its_tiles_within_2_percent_and_reassembles():
    mesh = generate(tiling.Section(pattern="soccer", depth=2))
    pieces, seams, width = make_pieces(mesh, "tiling", Options(scale_mm=60, fit_mm=(190.0, 277.0)))
    assert width is None
    assert len(pieces) == mesh.info["n_tiles"]
    assert sorted(p.label for p in pieces) == sorted(np.repeat(np.arange(len(mesh.label_names)), [
        mesh.info["tile_counts"][n] for n in mesh.label_names]).tolist())
    worst = max(np.abs(p.error).max() for p in pieces)
    assert worst < 0.02, worst
    # the seams are the tile edges shared by two tiles, one number each
    shared = {tuple(e) for e in mesh.info["tile_edges"]}
    on_seams = {tuple(sorted(e)) for s in seams for e in zip(s.chains[0][:-1], s.chains[0][1:])}
    assert on_seams <= shared
    _check_reassembly(mesh, pieces, seams)


def test_disk_is_cut_into_annular_strips_that_reassemble():
    mesh = generate(disk.Section(radius=1.5, edge_length=0.2))
    pieces, seams, _ = make_pieces(mesh, "disk", A4)
    assert len({p.band for p in pieces}) == 5  # 1.5 in strips of at most 0.3
    assert sum(p.band == 0 for p in pieces) == 1, "the centre is one disk"
    assert max(np.abs(p.error).max() for p in pieces) < 0.02
    _check_reassembly(mesh, pieces, seams)


def test_a_piece_larger_than_the_page_is_cut_smaller():
    mesh = generate(pseudosphere.Section(y_min=0.5, y_max=2.0, edge_length=0.15))
    small = Options(scale_mm=30, fit_mm=(60.0, 90.0))
    pieces, seams, _ = make_pieces(mesh, "pseudosphere", small)
    from fabkit.paper.template import fits

    assert all(fits(p, small) for p in pieces)
    big = max(pieces, key=lambda p: np.ptp(p.flat, axis=0).max())
    assert np.ptp(big.flat, axis=0).max() * 30 <= 90.0
    _check_reassembly(mesh, pieces, seams)


def test_narrower_strips_lie_flatter():
    mesh = generate(disk.Section(radius=1.5, edge_length=0.15))
    worst = []
    for w in (0.5, 0.25):
        pieces, _, _ = make_pieces(mesh, "disk", Options(scale_mm=30, fit_mm=(190.0, 277.0), strip_width=w, tolerance=0.5))
        worst.append(max(np.abs(p.error).max() for p in pieces))
    assert worst[1] < worst[0] / 2, worst


def test_tabs_lie_outside_their_piece():
    from fabkit.paper.layout import tab_polygon

    square = np.array([[0.0, 0.0], [10.0, 0.0], [10.0, 10.0], [0.0, 10.0]])  # counter-clockwise
    tab = tab_polygon(square[:2], 3.0)  # the bottom edge, run left to right
    assert tab[:, 1].min() == pytest.approx(-3.0) and tab[:, 1].max() == pytest.approx(0.0)
    assert len(tab) == 4 and tab[2, 0] == pytest.approx(7.0) and tab[3, 0] == pytest.approx(3.0)  # 45 degree ends


def test_a_torn_gluing_is_seen():
    mesh = generate(strip.Section(length=2.0, width=0.3, edge_length=0.15))
    pieces, seams, _ = make_pieces(mesh, "strip", A4)
    labels = _labels(pieces, seams)
    labels.pop(seams[0].number)
    assert topology(glue([p.faces for p in pieces], labels)) != topology(mesh.faces)
    assert reassemble(pieces, seams) == topology(mesh.faces)


def test_make_paper_runs_surface_and_paper_only_and_writes_pdf_and_svg(tmp_path):
    from fabkit.pipeline.runner import build
    from fabkit.io.sheets import pdf_page_count

    recipe = tmp_path / "pstrip.yaml"
    recipe.write_text("name: pstrip\nmake: [paper]\nsurface: {kind: strip, length: 3, width: 0.3, edge_length: 0.15}\n")
    res = build(recipe, cache_dir=tmp_path / "cache", prints_dir=tmp_path / "prints")
    assert res.exit_code == 0, res.error
    assert [p.name for p in res.stages] == ["surface", "paper"]
    out = tmp_path / "prints" / "pstrip"
    assert sorted(p.name for p in res.outputs) == ["pstrip-paper.pdf", "pstrip-paper.png", "pstrip-paper.svg", "report.json"]
    report = json.loads((out / "report.json").read_text())
    paper = report["paper"]
    pdf = (out / "pstrip-paper.pdf").read_bytes()
    assert pdf.startswith(b"%PDF-") and pdf_page_count(pdf) == paper["pages"] >= 1
    assert paper["pieces"] == 2 and paper["length_error_max"] < 0.02 and paper["reassembles"] is True
    svg = (out / "pstrip-paper.svg").read_text()
    assert svg.startswith("<?xml") and svg.rstrip().endswith("</svg>")
    from lxml import etree

    etree.fromstring(svg.encode())  # well-formed
    assert report["surface"]["faces"] > 0 and "embed" not in report


def test_paper_of_a_kind_without_a_template_is_refused(tmp_path):
    from fabkit.errors import RecipeError
    from fabkit.recipe import load_recipe

    path = tmp_path / "r.yaml"
    path.write_text("make: [paper]\nsurface: {kind: geodesics}\n")
    with pytest.raises(RecipeError) as err:
        load_recipe(path)
    assert err.value.key == "surface.kind"
