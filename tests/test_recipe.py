"""Recipe loading: every malformed recipe gives one line naming file, key and expectation, exit 2, nothing written."""

import subprocess
import sys
from pathlib import Path

import pytest

from fabkit.errors import RecipeError
from fabkit.recipe import load_recipe, parse_override

GOOD = "surface: {kind: disk, radius: 1.0}\n"


def write(tmp_path: Path, text: str, name: str = "r.yaml") -> Path:
    p = tmp_path / name
    p.write_text(text)
    return p


def test_defaults_fill_in(tmp_path):
    r = load_recipe(write(tmp_path, GOOD, "my-disk.yaml"))
    assert r.name == "my-disk"
    assert r.surface.kind == "disk"
    assert r.thicken.thickness_mm > 0
    assert r.embed.seed == 0


def test_override_sets_nested_keys(tmp_path):
    r = load_recipe(write(tmp_path, GOOD), ["thicken.thickness_mm=2.0", "surface.radius=1.5", "embed.tolerance.rms=0.002"])
    assert r.thicken.thickness_mm == 2.0
    assert r.surface.radius == 1.5
    assert r.embed.tolerance.rms == 0.002


@pytest.mark.parametrize(
    "text, overrides, key, expect",
    [
        ("surface: {kind: disk}\nthickn: {}\n", [], "thickn", "unknown key"),
        ("surface: {kind: disk, radius: 1, colour: red}\n", [], "surface.colour", "unknown key"),
        ("surface: {kind: disk}\nthicken: {thickness_mm: thick}\n", [], "thicken.thickness_mm", "'thick'"),
        ("surface: {kind: disk}\nthicken: {thickness_mm: -1}\n", [], "thicken.thickness_mm", "-1"),
        ("surface: {kind: disk}\n", ["thicken.thickness_mm=0"], "thicken.thickness_mm", "0"),
        ("surface: {kind: teapot}\n", [], "surface.kind", "expected one of"),
        ("surface: {radius: 2}\n", [], "surface.kind", "required"),
        ("embed: {}\n", [], "surface", "required"),
        ("name: ../escape\nsurface: {kind: disk}\n", [], "name", "no '/'"),
        ("name: a/b\nsurface: {kind: disk}\n", [], "name", "no '/'"),
        ("surface: {kind: disk, radius: 6, edge_length: 0.02}\n", [], "surface.edge_length", "budget"),
        ("surface: {kind: disk}\n", ["nosuch.key=1"], "nosuch", "unknown key"),
    ],
)
def test_malformed_recipe_names_file_and_key(tmp_path, text, overrides, key, expect):
    path = write(tmp_path, text)
    with pytest.raises(RecipeError) as info:
        load_recipe(path, overrides)
    line = str(info.value)
    assert "\n" not in line
    assert line.startswith(str(path))
    assert key in line
    assert expect in line


def test_missing_file(tmp_path):
    with pytest.raises(RecipeError, match="no such recipe file"):
        load_recipe(tmp_path / "absent.yaml")


def test_bad_yaml_says_where(tmp_path):
    with pytest.raises(RecipeError, match=r"line \d+, column \d+: not valid YAML"):
        load_recipe(write(tmp_path, "surface: {kind: disk\nembed: [\n"))


def test_not_a_mapping(tmp_path):
    with pytest.raises(RecipeError, match="expected a mapping"):
        load_recipe(write(tmp_path, "- just\n- a list\n"))


def test_override_syntax():
    assert parse_override("a.b=[1, 2]") == (["a", "b"], [1, 2])
    with pytest.raises(RecipeError):
        parse_override("no-equals-sign")
    with pytest.raises(RecipeError):
        parse_override("a..b=1")


@pytest.mark.parametrize(
    "text",
    [
        "surface: {kind: disk}\nthicken: {thickness_mm: thick}\n",
        "surface: {kind: teapot}\n",
        "surface: {kind: disk\n",
    ],
)
def test_cli_exits_2_with_one_line_and_writes_nothing(tmp_path, text):
    path = write(tmp_path, text)
    proc = subprocess.run(
        [sys.executable, "-m", "fabkit", "build", str(path)],
        cwd=tmp_path,
        capture_output=True,
        encoding="utf-8", errors="replace",
    )
    assert proc.returncode == 2
    err = proc.stderr.strip().splitlines()
    assert len(err) == 1, proc.stderr
    assert str(path) in err[0]
    assert "Traceback" not in proc.stderr + proc.stdout
    assert not (tmp_path / ".fabkit-cache").exists()
    assert not (tmp_path / "prints").exists()


def test_cli_missing_recipe_file(tmp_path):
    proc = subprocess.run([sys.executable, "-m", "fabkit", "build", "nope.yaml"], cwd=tmp_path, capture_output=True, encoding="utf-8", errors="replace")
    assert proc.returncode == 2
    assert proc.stderr.strip() == "fabkit: nope.yaml: no such recipe file"
