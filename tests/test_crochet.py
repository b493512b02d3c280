"""Crochet patterns against the closed forms of their curves, instructions that do what they say, and the stage."""

import json
import re

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from fabkit.crochet.instructions import actions, consumed, describe, round_texts
from fabkit.crochet.rounds import plan
from fabkit.surfaces import annulus, cylinder, disk, pseudosphere, strip


def test_disk_radius_2_rounds_are_the_circles_2_pi_sinh_r():
    """The issue's disk: radius 2 at 30 mm per unit, 5 mm stitches and rows."""
    p = plan(disk.Section(radius=2.0), scale_mm=30, stitch_mm=5, row_mm=5)
    assert len(p.rounds) == 12
    r = 2.0 * (np.arange(1, 13) - 0.5) / 12  # the middle of round k lies k - 1/2 rows (1/6 unit) from the centre
    np.testing.assert_array_equal(p.rounds, np.rint(2 * np.pi * np.sinh(r) * 30 / 5))
    last = 2 * np.pi * np.sinh(2.0) * 30 / 5  # 136.7, the boundary circle
    assert abs(p.rounds[-1] - last) <= 0.1 * last
    assert p.rounds[0] == 3  # 2 pi x 2.5 mm in the magic ring
    assert p.total_stitches == sum(p.rounds)
    area = 2 * np.pi * (np.cosh(2.0) - 1) * 30**2 / 5**2  # 624.6 stitch areas
    assert abs(p.total_stitches - area) <= 0.1 * area


def test_disk_fabric_area_is_2_pi_cosh_r_minus_1():
    """Every stitch covers one stitch area; they add up to the disk's area (the midpoint rule)."""
    for radius in (1.0, 2.0, 3.0):
        p = plan(disk.Section(radius=radius), scale_mm=30, stitch_mm=5, row_mm=5)
        exact = 2 * np.pi * (np.cosh(radius) - 1) * 30**2
        np.testing.assert_allclose(p.fabric_area_mm2, exact, rtol=0.01)
        np.testing.assert_allclose(p.total_stitches, exact / 25, rtol=0.01)


def test_flat_and_spherical_disks_follow_2_pi_r_and_2_pi_sin_r():
    flat = plan(disk.Section(radius=2.0, curvature=0), scale_mm=30, stitch_mm=5, row_mm=5)
    np.testing.assert_array_equal(flat.rounds, np.rint(2 * np.pi * 2.0 * (np.arange(1, 13) - 0.5) / 12 * 6))
    cap = plan(disk.Section(radius=2.5, curvature=1), scale_mm=30, stitch_mm=5, row_mm=5)
    r = cap.distances
    np.testing.assert_array_equal(cap.rounds, np.maximum(3, np.rint(2 * np.pi * np.sin(r) * 6)))
    assert max(cap.rounds) > cap.rounds[-1], "past the equator a sphere cap decreases"


def test_pseudosphere_rounds_are_horocycles_from_the_narrow_end():
    p = plan(pseudosphere.Section(y_min=0.5, y_max=4.0), scale_mm=30, stitch_mm=5, row_mm=5)
    n = len(p.rounds)
    assert n == round(np.log(8.0) * 30 / 5)
    y = 4.0 * np.exp(-p.distances)
    np.testing.assert_allclose(4.0 * np.exp(-(p.distances[-1] + np.log(8.0) / (2 * n))), 0.5)  # the last top: y_min
    np.testing.assert_array_equal(p.rounds, np.rint(2 * np.pi / y * 30 / 5))
    assert p.foundation == round(2 * np.pi / 4.0 * 6)
    np.testing.assert_allclose(p.fabric_area_mm2, 2 * np.pi * (1 / 0.5 - 1 / 4.0) * 900, rtol=0.01)


def test_strip_and_cylinder_rows_are_equidistant_curves_on_both_sides():
    s = plan(strip.Section(length=4.0, width=1.0), scale_mm=30, stitch_mm=5, row_mm=5)
    assert s.geometry.sides == 2 and len(s.rounds) == 2 * 6
    d = (np.arange(1, 7) - 0.5) / 6
    np.testing.assert_array_equal(s.rounds[:6], np.rint(4.0 * np.cosh(d) * 6))
    assert s.rounds[:6] == s.rounds[6:]
    assert s.foundation == 24
    np.testing.assert_allclose(s.fabric_area_mm2, 2 * 4.0 * np.sinh(1.0) * 900, rtol=0.01)
    c = plan(cylinder.Section(core_length=3.0, width=0.5), scale_mm=30, stitch_mm=5, row_mm=5)
    assert c.geometry.closed and c.foundation == 18
    np.testing.assert_array_equal(c.rounds[:3], np.rint(3.0 * np.cosh((np.arange(1, 4) - 0.5) / 6) * 6))


def test_annulus_starts_from_a_chain_ring_of_the_inner_circle():
    p = plan(annulus.Section(inner_radius=1.0, outer_radius=2.0), scale_mm=30, stitch_mm=5, row_mm=5)
    assert p.foundation == round(2 * np.pi * np.sinh(1.0) * 6)
    np.testing.assert_array_equal(p.rounds, np.rint(2 * np.pi * np.sinh(1.0 + p.distances) * 6))


def test_the_row_height_keeps_the_last_round_on_the_boundary():
    p = plan(disk.Section(radius=1.0), scale_mm=33, stitch_mm=5, row_mm=5)
    assert len(p.rounds) == round(33 / 5)
    np.testing.assert_allclose(p.distances[-1] + 0.5 / len(p.rounds), 1.0)  # its top, half a row up
    np.testing.assert_allclose(p.row_height_mm, 33 / len(p.rounds))


def _expand(text: str) -> list[int]:
    """Parse an instruction back into actions (+m into one stitch, -m worked together)."""
    out: list[int] = []
    parts, depth, cur = [], 0, ""
    for ch in text:
        depth += ch == "["
        depth -= ch == "]"
        if ch == "," and depth == 0:
            parts.append(cur.strip())
            cur = ""
        else:
            cur += ch
    parts.append(cur.strip())
    for part in parts:
        m = re.fullmatch(r"\[(.*)\] x(\d+)", part)
        if m:
            out += _expand(m.group(1)) * int(m.group(2))
            continue
        m = re.fullmatch(r"(.*?)(?: x(\d+))?", part)
        token, times = m.group(1), int(m.group(2) or 1)
        if token == "inc":
            acts = [2]
        elif token == "dec":
            acts = [-2]
        elif (mm := re.fullmatch(r"(\d+) sc in next st", token)) is not None:
            acts = [int(mm.group(1))]
        elif (mm := re.fullmatch(r"sc(\d+)tog", token)) is not None:
            acts = [-int(mm.group(1))]
        elif (mm := re.fullmatch(r"sc(?: (\d+))?", token)) is not None:
            acts = [1] * int(mm.group(1) or 1)
        else:
            raise AssertionError(f"unreadable instruction {token!r} in {text!r}")
        out += acts * times
    return out


@given(into=st.integers(1, 300), count=st.integers(1, 700), shift=st.booleans())
def test_a_round_uses_every_stitch_below_and_makes_its_count(into, count, shift):
    acts = actions(into, count, shift)
    assert consumed(acts) == (into, count)
    assert _expand(describe(acts)) == acts, describe(acts)


@given(into=st.integers(2, 300), extra=st.integers(1, 300), shift=st.booleans())
def test_increases_are_spread_evenly(into, extra, shift):
    """Between two increases lie m or m + 1 plain stitches (the split group at the round's ends excepted)."""
    extra = min(extra, into)
    acts = actions(into, into + extra, shift)
    where = [i for i, a in enumerate(acts) if a == 2]
    gaps = np.diff(where) - 1
    if len(gaps):
        assert gaps.max() - gaps.min() <= 1


def test_round_texts_in_uk_terms_and_from_a_magic_ring():
    texts = round_texts([6, 12, 18], 0, terms="UK")
    assert texts[0].text == "6 dc into the magic ring"
    assert texts[1].text == "inc x6" and texts[1].change == 6
    assert "dc" in texts[2].text and "sc" not in texts[2].text


def test_make_crochet_builds_the_pattern_alone_and_reruns_only_it(tmp_path):
    from fabkit.pipeline.runner import build
    from fabkit.io.sheets import pdf_page_count

    recipe = tmp_path / "cdisk.yaml"
    recipe.write_text("name: cdisk\nmake: [crochet]\nsurface: {kind: disk, radius: 1}\ncrochet: {scale_mm: 30}\n")
    kw = dict(cache_dir=tmp_path / "cache", prints_dir=tmp_path / "prints")
    first = build(recipe, **kw)
    assert first.exit_code == 0, first.error
    assert [p.name for p in first.stages] == ["crochet"], "no surface, no embed: the lengths are closed forms"
    out = tmp_path / "prints" / "cdisk"
    assert sorted(p.name for p in first.outputs) == ["cdisk-crochet.pdf", "cdisk-crochet.png", "cdisk-crochet.txt", "report.json"]
    pdf = (out / "cdisk-crochet.pdf").read_bytes()
    assert pdf.startswith(b"%PDF-") and pdf.rstrip().endswith(b"%%EOF")
    report = json.loads((out / "report.json").read_text())
    assert pdf_page_count(pdf) == report["crochet"]["pages"] >= 1
    assert report["crochet"]["rounds"] == np.rint(2 * np.pi * np.sinh((np.arange(1, 7) - 0.5) / 6) * 6).astype(int).tolist()
    assert report["crochet"]["total_stitches"] == sum(report["crochet"]["rounds"])
    assert report["make"] == ["crochet"] and report["ok"] is True
    text = (out / "cdisk-crochet.txt").read_text()
    assert "R6:" in text and "magic" in text and "US terms" in text
    assert (out / "cdisk-crochet.png").read_bytes().startswith(b"\x89PNG")
    again = build(recipe, **kw)
    assert again.ran == [] and not again.published
    terms = build(recipe, overrides=["crochet.terms=UK"], **kw)
    assert terms.ran == ["crochet"]
    assert "UK terms" in (out / "cdisk-crochet.txt").read_text()
    other = build(recipe, overrides=["crochet.terms=UK"], cache_dir=tmp_path / "cache2", prints_dir=tmp_path / "prints2")
    assert (tmp_path / "prints2" / "cdisk" / "cdisk-crochet.pdf").read_bytes() == (out / "cdisk-crochet.pdf").read_bytes()
    assert other.exit_code == 0


@pytest.mark.parametrize(
    "recipe, key",
    [
        ("make: [crochet]\nsurface: {kind: tiling}\n", "surface.kind"),
        ("make: [crochet]\nsurface: {kind: pseudosphere, curvature: 0}\n", "surface.kind"),
        ("make: [crochet, crochet]\nsurface: {kind: disk}\n", "make"),
        ("make: [knit]\nsurface: {kind: disk}\n", "make.0"),
        ("make: []\nsurface: {kind: disk}\n", "make"),
        ("make: [crochet]\nsurface: {kind: disk, radius: 10}\n", "crochet.scale_mm"),
        ("make: crochet\nsurface: {kind: disk}\ncrochet: {stitch_mm: 0}\n", "crochet.stitch_mm"),
    ],
)
def test_bad_crochet_recipes_are_one_line(tmp_path, recipe, key):
    from fabkit.errors import RecipeError
    from fabkit.recipe import load_recipe

    path = tmp_path / "r.yaml"
    path.write_text(recipe)
    with pytest.raises(RecipeError) as err:
        load_recipe(path)
    assert err.value.key == key, str(err.value)
    assert "\n" not in str(err.value)


def test_a_single_target_name_is_a_list_of_one(tmp_path):
    from fabkit.recipe import load_recipe

    path = tmp_path / "r.yaml"
    path.write_text("make: crochet\nsurface: {kind: disk}\n")
    assert load_recipe(path).make == ["crochet"]
    path.write_text("surface: {kind: disk}\n")
    assert load_recipe(path).make == ["print"]
