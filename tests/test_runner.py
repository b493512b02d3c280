"""The runner on a real (tiny) recipe: reruns only what changed, explains why, survives damage."""

import hashlib
import json
import re
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

from fabkit.pipeline.engine import Reason, Why
from fabkit.pipeline.runner import build

ALL = ["surface", "embed", "check", "thicken", "simplify", "support", "validate"]


def run(recipe, tmp_path, **kw):
    return build(recipe, cache_dir=tmp_path / "cache", prints_dir=tmp_path / "prints", **kw)


def sha(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


@pytest.fixture(scope="module")
def built(tmp_path_factory):
    """One tiny build shared by the tests that only read it."""
    from tests.conftest import TINY_PSEUDOSPHERE

    tmp = tmp_path_factory.mktemp("built")
    recipe = tmp / "tiny.yaml"
    recipe.write_text(TINY_PSEUDOSPHERE)
    first = build(recipe, cache_dir=tmp / "cache", prints_dir=tmp / "prints")
    return tmp, recipe, first


def test_first_build_runs_every_stage_and_writes_the_outputs(built):
    tmp, recipe, first = built
    assert first.error is None or "fails these checks" in first.error, first.error
    assert first.ran == ALL
    out = tmp / "prints" / "tiny"
    for name in ["tiny.stl", "tiny.3mf", "surface.ply", "report.json", "report.html"]:
        assert (out / name).is_file(), name
    report = json.loads((out / "report.json").read_text())
    assert report["surface"]["model"] == "upper_half_plane"
    assert report["surface"]["period"]["type"] == "translation_x"
    for key in ("residual_rms", "residual_max", "seconds", "iterations", "stop_reason"):
        assert key in report["embed"]
    assert report["print"]["scale_mm"] > 0
    assert report["print"]["thickness_mm"] == 1.6
    # the 3MF paints the model's two regions with a filament each, not the base and the supports
    assert report["print"]["colour_regions"] == ["tractricoid (y>=1)", "past the rim (y<1)"]
    assert report["print"]["filaments"] == 2
    model = zipfile.ZipFile(out / "tiny.3mf").read("3D/3dmodel.model").decode("utf-8", "replace")
    assert set(re.findall(r'paint_color="(\w+)"', model)) == {"4", "8"}
    assert set(re.findall(r'mmu_segmentation="(\w+)"', model)) == {"4", "8"}
    assert isinstance(report["checks"], list) and report["checks"]
    assert {"name", "status", "value", "limit", "unit", "message"} <= set(report["checks"][0])
    assert report["ok"] == all(c["status"] != "fail" for c in report["checks"])
    assert not list(out.glob("*.tmp")), "no temporary file is left behind"


def test_second_build_reruns_nothing(built):
    tmp, recipe, first = built
    before = sha(tmp / "prints" / "tiny" / "tiny.stl")
    second = run(recipe, tmp)
    assert second.ran == []
    assert not second.published
    assert sha(tmp / "prints" / "tiny" / "tiny.stl") == before


def test_thickness_change_reruns_thicken_and_later_only(built):
    tmp, recipe, first = built
    explained = run(recipe, tmp, overrides=["thicken.thickness_mm=2"], explain=True)
    would = {p.name: p for p in explained.stages}
    assert not would["surface"].run and not would["embed"].run
    assert would["thicken"].run and would["thicken"].reason == Reason(Why.PARAMETERS, names=("thickness_mm",))
    assert str(would["thicken"].reason) == "parameters changed: thickness_mm"
    changed = run(recipe, tmp, overrides=["thicken.thickness_mm=2"])
    assert changed.ran == ["thicken", "simplify", "support", "validate"]
    report = json.loads((tmp / "prints" / "tiny" / "report.json").read_text())
    assert report["print"]["thickness_mm"] == 2
    # and back: everything is cached again
    back = run(recipe, tmp)
    assert back.ran == []
    assert back.published  # the folder is rewritten to the 1.6 mm print


def test_explain_reports_reasons_without_running(tmp_path, tiny_recipe):
    res = run(tiny_recipe, tmp_path, explain=True)
    assert [p.name for p in res.stages] == ALL
    assert all(p.run for p in res.stages)
    assert res.stages[0].reason.why is Why.NEVER_BUILT and str(res.stages[0].reason) == "missing (never built)"
    assert not (tmp_path / "prints").exists()


def test_corrupt_cache_entry_is_rebuilt_and_said(built):
    tmp, recipe, first = built
    stl_before = sha(tmp / "prints" / "tiny" / "tiny.stl")
    key = next(p.key for p in first.stages if p.name == "thicken")
    art = tmp / "cache" / "thicken" / f"{key}.art"
    data = art.read_bytes()
    art.write_bytes(data[: len(data) // 2])
    explained = run(recipe, tmp, explain=True)
    assert {p.name: p for p in explained.stages}["thicken"].reason.why is Why.CORRUPT
    res = run(recipe, tmp, force=False)
    assert "thicken" in res.ran
    assert {p.name: p for p in res.stages}["thicken"].status == "rebuilt"
    assert sha(tmp / "prints" / "tiny" / "tiny.stl") == stl_before


def test_failing_stage_keeps_earlier_cache_and_the_last_print(built, monkeypatch):
    tmp, recipe, first = built
    stl = tmp / "prints" / "tiny" / "tiny.stl"
    before = sha(stl)
    import fabkit.stages.support as support
    from fabkit.errors import StageFailed

    def refuse(params, inputs, progress):
        raise StageFailed("planted failure", hint="support.base")

    monkeypatch.setattr(support, "run", refuse)
    res = run(recipe, tmp, overrides=["support.base=none"])
    assert res.exit_code == 1
    assert "stage support failed: planted failure" in res.error
    assert sha(stl) == before
    assert {p.name: p.status for p in res.stages}["thicken"] == "cached"


def test_a_picture_that_failed_is_not_cached(built, monkeypatch):
    """A render that fails (a library cut short by Ctrl-C, a display that was busy) leaves the checks, and the
    validate stage runs again next time instead of serving a report without pictures as current."""
    tmp, recipe, first = built
    from fabkit.report import render

    def fail(*args, **kwargs):
        raise ImportError("initialization failed")

    monkeypatch.setattr(render, "render_residual", fail)
    res = run(recipe, tmp, overrides=["validate.renders=true"])
    assert "validate" in res.ran
    report = json.loads((tmp / "prints" / "tiny" / "report.json").read_text())
    assert report["validate"]["render_errors"] == {"residual": "ImportError: initialization failed"}
    assert any(n.startswith("validate: pictures not made: residual (ImportError") and "not cached" in n for n in res.notes), res.notes
    monkeypatch.undo()
    again = run(recipe, tmp, overrides=["validate.renders=true"])
    assert again.ran == ["validate"]
    report = json.loads((tmp / "prints" / "tiny" / "report.json").read_text())
    assert "render_errors" not in report["validate"], report["validate"]["render_errors"]
    assert (tmp / "prints" / "tiny" / "residual.png").is_file()
    assert run(recipe, tmp, overrides=["validate.renders=true"]).ran == []
    assert run(recipe, tmp).ran == []  # the recipe's own print is back in the folder


def test_cli_build_twice_and_dry_run(tmp_path, tiny_recipe):
    cmd = [sys.executable, "-m", "fabkit", "build", str(tiny_recipe)]
    first = subprocess.run(cmd, cwd=tmp_path, capture_output=True, encoding="utf-8", errors="replace")
    assert first.returncode in (0, 1), first.stderr
    assert "Traceback" not in first.stderr
    assert (tmp_path / "prints" / "tiny" / "tiny.stl").exists()
    dry = subprocess.run(cmd + ["-n"], cwd=tmp_path, capture_output=True, encoding="utf-8", errors="replace")
    assert dry.returncode == 0
    assert dry.stdout.count("up to date") == len(ALL) + 1  # every stage, and the folder
    assert "prints/tiny/ holds this print" in dry.stdout
    forced = subprocess.run(cmd + ["--force", "--until", "surface", "-q"], cwd=tmp_path, capture_output=True, encoding="utf-8", errors="replace")
    assert forced.returncode == 0, forced.stderr


def test_same_recipe_twice_from_clean_cache_gives_identical_stl_and_cache_keys(tmp_path, tiny_recipe):
    a = run(tiny_recipe, tmp_path / "a")
    b = run(tiny_recipe, tmp_path / "b")
    assert a.outputs and b.outputs
    assert sha(tmp_path / "a" / "prints" / "tiny" / "tiny.stl") == sha(tmp_path / "b" / "prints" / "tiny" / "tiny.stl")
    # run times are not part of any artifact's digest, so every stage has the same key in both caches
    assert [(p.name, p.key, p.digest) for p in a.stages] == [(p.name, p.key, p.digest) for p in b.stages]


def test_a_rebuilt_embedding_equal_to_the_last_stops_the_rebuild_there(built, tmp_path):
    """Early cutoff: the embed entry is removed and rebuilt to the same bytes, so nothing after it reruns."""
    tmp, recipe, first = built
    cache = tmp_path / "cache"
    shutil.copytree(tmp / "cache", cache)
    key = next(p.key for p in first.stages if p.name == "embed")
    for suffix in (".art", ".json"):
        (cache / "embed" / f"{key}{suffix}").unlink()
    res = build(recipe, cache_dir=cache, prints_dir=tmp_path / "prints")
    status = {p.name: p.status for p in res.stages}
    assert status["embed"] == "ran"
    assert [s for s in ALL if status[s] != "cached"] == ["embed"], status
    assert {p.name: p.reason for p in res.stages}["thicken"] == Reason(Why.UPSTREAM_UNCHANGED)
    report = json.loads((tmp_path / "prints" / "tiny" / "report.json").read_text())
    assert report["embed"]["seconds"] > 0 and report["thicken"]["seconds"] >= 0  # the timings still reach the report


def test_parallel_builds(tmp_path, tiny_recipe):
    from fabkit.pipeline.runner import build_many

    other = tmp_path / "other.yaml"
    other.write_text(tiny_recipe.read_text().replace("name: tiny", "name: other"))
    results = build_many([str(tiny_recipe), str(other)], 2, cache_dir=tmp_path / "cache", prints_dir=tmp_path / "prints")
    assert [r.name for r in results] == ["tiny", "other"]
    assert (tmp_path / "prints" / "other" / "other.stl").exists()
    assert (tmp_path / "prints" / "tiny" / "tiny.stl").exists()


def test_an_internal_error_in_one_recipe_keeps_the_others_result(built):
    """With -j 2, an exception in one build used to propagate out of build_many and lose every result."""
    from fabkit.pipeline.runner import build_many

    tmp, recipe, first = built
    results = build_many([str(recipe), None], 2, cache_dir=tmp / "cache", prints_dir=tmp / "prints")
    assert [r.exit_code for r in results] == [first.exit_code, 3]
    assert results[0].ran == [] and results[0].report is not None
    assert "internal error: TypeError" in results[1].error and "bug in fabkit" in results[1].error


def test_a_damaged_cache_entry_found_when_loading_is_reported_once(built, tmp_path):
    """An entry of the right size but altered bytes is only found when loaded: its stage is reported once, as rebuilt."""
    tmp, recipe, first = built
    cache, prints = tmp_path / "cache", tmp_path / "prints"
    shutil.copytree(tmp / "cache", cache)
    shutil.copytree(tmp / "prints", prints)
    stl = sha(prints / "tiny" / "tiny.stl")
    run_b = build(recipe, overrides=["thicken.thickness_mm=2"], cache_dir=cache, prints_dir=prints)
    assert run_b.published  # the folder now holds the other variant, so building A again must load A's entries
    key = next(p.key for p in first.stages if p.name == "support")
    art = cache / "support" / f"{key}.art"
    data = bytearray(art.read_bytes())
    data[-1] ^= 0xFF
    art.write_bytes(bytes(data))
    seen = []
    res = build(recipe, cache_dir=cache, prints_dir=prints, on_stage=lambda p: seen.append((p.name, p.status)))
    assert res.exit_code == first.exit_code and res.published
    assert [name for name, _ in seen] == ALL, seen
    assert dict(seen)["support"] == "rebuilt"
    assert sha(prints / "tiny" / "tiny.stl") == stl


def test_explain_names_the_prints_folder_it_was_given(built, tmp_path):
    from click.testing import CliRunner

    from fabkit.cli import cli

    tmp, recipe, _ = built
    res = CliRunner().invoke(cli, ["build", str(recipe), "-n", "--cache", str(tmp / "cache"), "--prints", str(tmp_path / "elsewhere")])
    assert res.exit_code == 0, res.output
    assert f"({tmp_path / 'elsewhere' / 'tiny'}/)" in res.output
    assert "(prints/tiny/)" not in res.output


def test_explain_says_whether_the_print_folder_would_be_written(built, tmp_path):
    tmp, recipe, first = built
    assert run(recipe, tmp).ran == []
    assert run(recipe, tmp, explain=True).publish_why == ""  # holds this print
    assert run(recipe, tmp, explain=True, overrides=["thicken.thickness_mm=1.9"]).publish_why == "the stages that run make a new print"
    assert run(recipe, tmp, explain=True, overrides=["thicken.thickness_mm=2"]).publish_why == "built from other stage results"  # cached, not published
    elsewhere = build(recipe, cache_dir=tmp / "cache", prints_dir=tmp_path / "prints", explain=True)
    assert elsewhere.publish_why == "not published yet" and not (tmp_path / "prints").exists()
    shutil.copytree(tmp / "prints", tmp_path / "prints")
    (tmp_path / "prints" / "tiny" / "tiny.3mf").unlink()
    missing = build(recipe, cache_dir=tmp / "cache", prints_dir=tmp_path / "prints", explain=True)
    assert missing.publish_why == "tiny.3mf is missing"
    assert not (tmp_path / "prints" / "tiny" / "tiny.3mf").exists()  # explaining writes nothing
    proc = subprocess.run(
        [sys.executable, "-m", "fabkit", "build", str(recipe), "-n", "--cache", str(tmp / "cache"), "--prints", str(tmp_path / "prints")],
        capture_output=True, encoding="utf-8", errors="replace", timeout=120,
    )
    assert proc.returncode == 0, proc.stderr
    said = " ".join(proc.stdout.split())  # long paths wrap
    assert re.search(r"publish would write \S*tiny/ \(tiny\.3mf is missing\)", said), proc.stdout
