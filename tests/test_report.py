"""Pictures (off-screen, no display), report.html and the terminal summary."""

from __future__ import annotations

import base64
import io
import re
from pathlib import Path

import numpy as np
import pytest
import trimesh

from fabkit.checkfile import check_file
from fabkit.report import render
import specimens as S
from fabkit.report.html import render_html
from fabkit.report.summary import summary_rows, summary_table, verdict

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


def decode(png: bytes) -> np.ndarray:
    from PIL import Image

    assert png.startswith(PNG_MAGIC)
    return np.asarray(Image.open(io.BytesIO(png)).convert("RGB"))


def hue_fraction(img: np.ndarray, rgb, tol_deg: float = 15.0) -> float:
    """Fraction of saturated pixels of the hue of ``rgb`` (within ``tol_deg``), whatever the shading."""
    from matplotlib.colors import rgb_to_hsv

    hsv = rgb_to_hsv(img.astype(float) / 255.0)
    ref = rgb_to_hsv(np.asarray(rgb, float) / 255.0)
    dh = np.abs(hsv[..., 0] - ref[0])
    dh = np.minimum(dh, 1.0 - dh) * 360.0
    return float(np.mean((dh < tol_deg) & (hsv[..., 1] > 0.4) & (hsv[..., 2] > 0.25)))


@pytest.fixture(scope="module")
def mushroom_report(tmp_path_factory):
    path = tmp_path_factory.mktemp("m") / "mushroom.stl"
    v, f = S.mushroom()
    trimesh.Trimesh(v, f, process=False).export(path)
    return check_file(path, renders=True)


def test_print_views_mark_the_overhang_in_red(mushroom_report):
    images = mushroom_report["images"]
    assert set(images) == {"print"}
    img = decode(images["print"])
    assert img.shape == (450, 1200, 3)
    assert np.mean(np.any(img < 250, axis=2)) > 0.05  # not blank
    assert hue_fraction(img, render.COLOURS["overhang"]) > 0.005  # the cap's underside, seen from below
    assert hue_fraction(img, render.COLOURS["island"]) == 0.0


def test_island_picture_only_when_there_are_islands():
    from fabkit.report.checks import run_checks
    from fabkit.report.limits import resolve_material, resolve_printer
    from fabkit.report.meshdata import PrintMesh

    printer = resolve_printer()
    pm = PrintMesh(*S.floating_part())
    run = run_checks(pm, printer, resolve_material())
    images = render.render_print_views(pm, run.marks, printer)
    assert set(images) == {"print", "islands"}
    img = decode(images["islands"])
    assert img.shape == (600, 800, 3)
    assert hue_fraction(img, render.COLOURS["island"]) > 0.0005


def test_residual_and_disk_pictures_colour_edges_by_error():
    rng = np.random.default_rng(3)
    from scipy.spatial import Delaunay

    uv = rng.uniform(-0.6, 0.6, (200, 2))
    faces = Delaunay(uv).simplices
    edges = np.unique(np.sort(np.r_[faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]]], axis=1), axis=0)
    good = np.zeros(len(edges))
    bad = np.full(len(edges), 0.05)
    bad[: len(edges) // 2] = 0.0
    pos = np.c_[uv, 0.2 * np.sin(3 * uv[:, 0])]
    green = decode(render.render_residual(pos, faces, edges, good))
    mixed = decode(render.render_residual(pos, faces, edges, bad))
    assert green.shape == (600, 800, 3)
    red = (165, 0, 38)  # the red end of RdYlGn_r
    assert hue_fraction(mixed, red) > 0.002
    assert hue_fraction(green, red) < 0.2 * hue_fraction(mixed, red)
    disk = decode(render.render_model(uv, "poincare_disk", edges, bad))
    assert np.mean(np.any(disk < 200, axis=2)) > 0.01


def test_half_plane_meshes_are_drawn_in_the_disk():
    xy, title = render.to_disk(np.array([[0.0, 1.0], [1.0, 1.0], [0.0, 3.0]]), "upper_half_plane")
    np.testing.assert_allclose(xy[0], [0.0, 0.0], atol=1e-15)  # i -> 0
    assert np.all(np.hypot(xy[:, 0], xy[:, 1]) < 1.0)
    np.testing.assert_allclose(xy[2], [0.5, 0.0], atol=1e-15)  # 3i -> (3i - i) / (3i + i) = 1/2
    assert "Poincare disk" in title
    same, title = render.to_disk(np.array([[0.3, 0.1]]), "euclidean_plane")
    np.testing.assert_allclose(same, [[0.3, 0.1]])
    assert "model coordinates" in title


def test_png_arrays_round_trip():
    images = {"a": PNG_MAGIC + b"123", "b": PNG_MAGIC}
    arrays = render.png_arrays(images)
    assert set(arrays) == {"png_a", "png_b"} and arrays["png_a"].dtype == np.uint8
    assert render.images_from_arrays({**arrays, "other": np.zeros(3)}) == images


def test_html_has_the_verdict_the_table_and_the_images(mushroom_report):
    report = dict(mushroom_report)
    images = report.pop("images")
    page = render_html(report, images)
    assert page.startswith("<!DOCTYPE html>")
    assert "not printable: fails overhang" in page
    assert "class='verdict bad'" in page
    assert page.count("<tr class='fail'>") == 1 and page.count("<tr class='pass'>") >= 7
    for c in report["checks"]:
        assert f"<td>{c['name']}</td>" in page
    uris = re.findall(r"src='data:image/png;base64,([A-Za-z0-9+/=]+)'", page)
    assert [base64.b64decode(u) for u in uris] == [images["print"]]
    assert "src='http" not in page and "href='http" not in page  # self-contained: nothing fetched


def test_html_reflects_every_stage_section():
    report = {
        "recipe": {"name": "disk-r2", "file": "recipes/disk-r2.yaml", "settings": {"surface": {"kind": "disk", "radius": 2.0}}},
        "surface": {"area": 23.0, "vertices": 1853},
        "embed": {"residual_rms": 2e-4, "iterations": 40},
        "check": {"intersecting_faces": 0, "min_clearance_mm": 1.3},
        "thicken": {"scale_mm": 20.0, "thickness_mm": 1.6},
        "simplify": {"faces_before": 90000, "faces_after": 40000},
        "support": {"base": {"kind": "plate"}, "supports": 12},
        "print": {"file": "disk-r2.stl", "extents_mm": [120.0, 118.0, 40.0]},
        "validate": {"printer": {"profile": "fdm"}},
        "checks": [{"name": "solid", "status": "pass", "value": 1, "limit": 1, "unit": "bodies", "message": "closed"}],
        "ok": True,
        "fabkit_version": "0.1.0",
    }
    page = render_html(report, {})
    assert "class='verdict ok'" in page and "printable" in page
    for key in ("surface", "embed", "check", "thicken", "simplify", "support", "print", "validate"):
        assert f"id='stage-{key}'" in page
    for text in ("1853", "0.0002", "min_clearance_mm", "faces_after", "base.kind", "plate", "120"):
        assert text in page
    assert "recipes/disk-r2.yaml" in page and "&quot;radius&quot;: 2.0" in page


def test_html_escapes_messages():
    report = {"checks": [{"name": "x<y", "status": "warn", "value": None, "limit": None, "unit": "", "message": "<script>"}], "ok": True}
    page = render_html(report, {})
    assert "<script>" not in page and "&lt;script&gt;" in page


def test_summary_rows_and_table(mushroom_report):
    rows = summary_rows(mushroom_report)
    assert [r[1] for r in rows] == [c["name"] for c in mushroom_report["checks"]]
    over = next(r for r in rows if r[1] == "overhang")
    assert over[0] == "fail" and over[2].endswith("mm^2") and "z 20.0..20.0" in over[3]
    fit = next(r for r in rows if r[1] == "fit")
    assert fit[2] == "30 x 30 x 25 mm"
    assert verdict(mushroom_report) == "not printable: fails overhang"
    supported = {
        **mushroom_report,
        "support": {"supports": 311, "support_share": 0.312, "supports_landing": {"bed": 10, "base": 0, "model": 41}},
        "checks": [*mushroom_report["checks"], {"name": "slicer", "status": "pass", "slicer": {"time_s": 13080.0, "slice_s": 29.0}}],
    }
    assert verdict(supported) == (
        "not printable: fails overhang; supports: 31 % of the material, 311 tips (41 on the model); PrusaSlicer 3 h 38 min, sliced in 29 s"
    )
    from rich.console import Console

    console = Console(record=True, width=160)
    console.print(summary_table(mushroom_report))
    text = console.export_text()
    assert "not printable" in text and "overhang" in text and "fail" in text


def test_values_read_as_people_write_them():
    from fabkit.report.summary import fmt_value

    assert fmt_value(1, "bodies") == "1"
    assert fmt_value(656.24, "mm^2") == "656 mm^2"
    assert fmt_value([30.0, 30.0, 25.0], "mm") == "30 x 30 x 25 mm"
    assert fmt_value(3725.0, "s") == "1 h 02 min"
    assert fmt_value(0.00123, "relative") == "0.123 %"
    assert fmt_value(None, "mm") == "-"


def test_recentring_a_half_plane_region_is_an_isometry():
    from fabkit.hyperbolic.models import halfplane_distance, poincare_distance

    rng = np.random.default_rng(5)
    uv = np.c_[rng.uniform(0.0, 2 * np.pi, 50), rng.uniform(0.6, 8.0, 50)]
    xy, _ = render.to_disk(uv, "upper_half_plane", recentre=True)
    z = xy[:, 0] + 1j * xy[:, 1]
    w = uv[:, 0] + 1j * uv[:, 1]
    i, j = np.triu_indices(50, 1)
    np.testing.assert_allclose(poincare_distance(z[i], z[j]), halfplane_distance(w[i], w[j]), rtol=1e-9)
    centre, _ = render.to_disk(np.array([[np.pi, np.sqrt(0.6 * 8.0)], [0.0, 0.6], [2 * np.pi, 8.0]]), "upper_half_plane", recentre=True)
    np.testing.assert_allclose(centre[0], [0.0, 0.0], atol=1e-12)  # the middle of the band goes to the disk's centre


def test_renders_need_no_display(tmp_path):
    import os
    import subprocess
    import sys

    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY", "XAUTHORITY")}
    code = (
        f"import sys; sys.path.insert(0, {str(Path(__file__).parent)!r})\n"
        "import specimens as S\n"
        "from fabkit.report import render\n"
        "from fabkit.report.meshdata import PrintMesh\n"
        "import sys\n"
        "png = render.render_print_views(PrintMesh(*S.box()), {})['print']\n"
        "sys.stdout.buffer.write(png)\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, env=env, timeout=120, cwd=tmp_path)
    assert out.returncode == 0, out.stderr.decode("utf-8", "replace")[-500:]
    img = decode(out.stdout)
    assert img.shape == (450, 1200, 3) and np.mean(np.any(img < 250, axis=2)) > 0.05


def test_huge_prints_are_decimated_for_drawing_but_keep_their_marks(monkeypatch):
    from fabkit.report.checks import run_checks
    from fabkit.report.limits import resolve_material, resolve_printer
    from fabkit.report.meshdata import PrintMesh

    pm = PrintMesh(*S.mushroom())
    printer = resolve_printer()
    run = run_checks(pm, printer, resolve_material())
    monkeypatch.setattr(render, "DRAW_MAX_FACES", len(pm.faces) // 4)
    img = decode(render.render_print_views(pm, run.marks, printer)["print"])
    assert hue_fraction(img, render.COLOURS["overhang"]) > 0.005
    assert np.mean(np.any(img < 250, axis=2)) > 0.05


def test_key_figures_lead_the_page_and_the_table(mushroom_report):
    from fabkit.report.summary import key_figures

    line = key_figures(mushroom_report)
    est = {c["name"]: c for c in mushroom_report["checks"]}["material"]["estimate"]
    assert line.startswith("30 x 30 x 25 mm")
    assert f"{est['mass_g']:.1f} g PLA" in line and "m filament" in line and "about" in line
    assert "at 0.20 mm layers" in line  # the layer height the estimate is for
    report = {k: v for k, v in mushroom_report.items() if k != "images"}
    page = render_html(report, {})
    assert page.index("id='figures'") < page.index("<h2>Checks</h2>")


def test_the_print_caption_names_only_the_markings_the_picture_has():
    from fabkit.report.html import render_html

    png = b"\x89PNG fake"
    plain = render_html({"checks": [], "ok": True, "validate": {"print_legend": []}}, {"print": png})
    marked = render_html({"checks": [], "ok": True, "validate": {"print_legend": ["supports", "overhang"]}}, {"print": png})
    assert "Nothing is marked" in plain and "magenta" not in plain and "purple" not in plain
    assert "overhangs with nothing below red" in marked and "supports pale blue" in marked
    assert "orange" not in marked and "magenta" not in marked and "purple" not in marked
