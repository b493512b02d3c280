"""A real build of a small recipe: its report.html reflects every stage, with the verdict, the table and the pictures."""

from __future__ import annotations

import base64
import json
import re

import pytest

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"

RECIPE = """\
name: small-disk
surface:  {kind: disk, radius: 1.2, edge_length: 0.2}
thicken:  {size_mm: 50, thickness_mm: 1.6}
validate: {printer: {profile: fdm, min_wall_mm: 0.8}}
"""


@pytest.mark.slow
def test_report_html_of_a_built_recipe(tmp_path):
    from fabkit.pipeline.runner import build

    recipe = tmp_path / "small-disk.yaml"
    recipe.write_text(RECIPE)
    result = build(recipe, cache_dir=tmp_path / "cache", prints_dir=tmp_path / "prints")
    assert result.error is None or "fails these checks" in result.error, result.error
    folder = tmp_path / "prints" / "small-disk"
    report = json.loads((folder / "report.json").read_text())
    page = (folder / "report.html").read_text()

    names = [c["name"] for c in report["checks"]]
    for name in ("solid", "intersections", "degenerate", "thickness", "overhang", "islands", "fit", "stability", "material", "fidelity"):
        assert name in names
        assert f"<td>{name}</td>" in page
    verdict = "printable" if report["ok"] else "not printable"
    assert re.search(rf"id='verdict'>[^<]*{verdict}", page)
    assert result.ok == report["ok"]
    for c in report["checks"]:
        assert f"<tr class='{c['status']}'>" in page

    for stage in ("surface", "embed", "check", "thicken", "simplify", "support", "print", "validate"):
        assert f"id='stage-{stage}'" in page
    # a figure from each stage's info is on the page
    assert str(report["surface"]["vertices"]) in page
    assert f"{report['thicken']['scale_mm']:.6g}" in page

    uris = re.findall(r"src='data:image/png;base64,([A-Za-z0-9+/=]+)'", page)
    pictures = [base64.b64decode(u) for u in uris]
    assert len(pictures) >= 3
    assert all(p.startswith(PNG_MAGIC) for p in pictures)
    for name in ("residual", "poincare", "print"):
        assert (folder / f"{name}.png").read_bytes() in pictures
