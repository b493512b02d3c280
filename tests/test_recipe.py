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
        # numbers only in name: refused when the recipe loads, not in the stage that reads them
        "surface: {kind: disk, radius: 1.0}\nsupport: {orient: [.nan, 0, 0]}\n",
        "surface: {kind: disk, radius: 1.0}\nvalidate: {printer: {bed_mm: [0, 0, 0]}}\n",
        "surface: {kind: disk, radius: 1.0}\nthicken: {thickness_mm: .nan}\n",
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


def alias_bomb(levels: int) -> str:
    """A recipe of a few lines whose embed.seed expands to 10**levels values through nested aliases."""
    rungs = ["&l0 [0, 0, 0, 0, 0, 0, 0, 0, 0, 0]"]
    rungs += [f"&l{i} [" + ", ".join([f"*l{i - 1}"] * 10) + "]" for i in range(1, levels)]
    return "surface: {kind: disk, radius: 1.0}\nembed:\n  seed: [" + ", ".join(rungs) + "]\n"


@pytest.mark.parametrize("levels", [9, 10])
def test_an_alias_bomb_is_refused_before_it_is_expanded(tmp_path, levels):
    """9 levels took 128 s and 3.1 GB before a one-line error; 10 exhausted memory. The timeout only guards the test run."""
    path = write(tmp_path, alias_bomb(levels))
    proc = subprocess.run(
        [sys.executable, "-m", "fabkit", "build", str(path), "-n"], cwd=tmp_path, capture_output=True, encoding="utf-8", errors="replace", timeout=60
    )
    assert proc.returncode == 2, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and str(path) in lines[0] and "aliases" in lines[0], proc.stderr


def test_a_few_aliases_are_fine_and_a_recursive_one_is_refused(tmp_path):
    ok = load_recipe(write(tmp_path, "surface: {kind: disk, radius: &r 1.0}\nembed: {pins: [0, 1]}\nthicken: {size_mm: 40}\n"))
    assert ok.surface.radius == 1.0
    shared = load_recipe(write(tmp_path, "surface: &s {kind: disk, radius: 1.0}\nname: x\nembed: {pins: &p [0, 1]}\n"))
    assert shared.embed.pins == [0, 1]
    with pytest.raises(RecipeError, match="recursive alias"):
        load_recipe(write(tmp_path, "surface: {kind: disk}\nembed: {pins: &p [0, *p]}\n"))
    with pytest.raises(RecipeError, match="expands to more than"):
        parse_override("embed.pins=[&a [1,1,1,1,1,1,1,1,1,1], &b [*a,*a,*a,*a,*a,*a,*a,*a,*a,*a], &c [*b,*b,*b,*b,*b,*b,*b,*b,*b,*b], "
                       "&d [*c,*c,*c,*c,*c,*c,*c,*c,*c,*c], &e [*d,*d,*d,*d,*d,*d,*d,*d,*d,*d], [*e,*e,*e,*e,*e,*e,*e,*e,*e,*e]]")


@pytest.mark.parametrize(
    "text, overrides",
    [
        ("surface: {kind: disk, radius: 1.0, edge_length: 2e-1}\n", []),
        ("surface: {kind: disk, radius: 1.0}\n", ["surface.edge_length=2e-1"]),
        ("surface: {kind: disk, radius: 1.0}\n", ["surface.edge_length=+2.0E-1"]),
        ("surface: {kind: disk, radius: 1.0}\n", ["surface.edge_length=.2e0"]),
    ],
)
def test_scientific_notation_is_a_number_in_files_and_in_set(tmp_path, text, overrides):
    r = load_recipe(write(tmp_path, text), overrides)
    assert r.surface.edge_length == 0.2
    assert isinstance(r.surface.edge_length, float)


def test_scientific_notation_of_a_count_is_still_refused_where_an_integer_is_expected(tmp_path):
    with pytest.raises(RecipeError, match="face_budget"):
        load_recipe(write(tmp_path, "face_budget: 2e6\nsurface: {kind: disk, radius: 1.0}\n"))


@pytest.mark.parametrize(
    "override, key, expect",
    [
        ("support.orient=[.nan, 0, 0]", "support.orient.0", "finite"),
        ("support.orient=[0, .inf, 0]", "support.orient.1", "finite"),
        ("validate.printer.bed_mm=[0, 0, 0]", "validate.printer.bed_mm.0", "greater than 0"),
        ("validate.printer.bed_mm=[200, -1, 200]", "validate.printer.bed_mm.1", "greater than 0"),
        ("validate.printer.bed_mm=[200, 200, .inf]", "validate.printer.bed_mm.2", "finite"),
        ("thicken.thickness_mm=.nan", "thicken.thickness_mm", "expected a finite number"),
        ("embed.time_limit_s=.inf", "embed.time_limit_s", "finite"),
        ("embed.gravity=.nan", "embed.gravity", "finite"),
        ("embed.floor=.inf", "embed.floor", "finite"),
        ("surface.radius=.nan", "surface.radius", "finite"),
        ("validate.printer.nozzle_mm=.nan", "validate.printer.nozzle_mm", "finite"),
    ],
)
def test_every_float_is_finite_and_in_range_when_the_recipe_loads(tmp_path, override, key, expect):
    with pytest.raises(RecipeError) as info:
        load_recipe(write(tmp_path, GOOD), [override])
    line = str(info.value)
    assert f": {key}: " in line, line
    message = line.split(f": {key}: ", 1)[1]
    assert expect in message and "less than or equal" not in message, line


@pytest.mark.parametrize("value, expect", [("1.5", "1.5: expected less than or equal to 0.9"), ("sometimes", "'sometimes': expected 'auto'")])
def test_a_key_that_takes_a_word_or_a_number_is_named_without_pydantics_member_tags(tmp_path, value, expect):
    """``embed.fold`` is ``auto`` or a fraction: the line names the key as the recipe spells it."""
    with pytest.raises(RecipeError) as info:
        load_recipe(write(tmp_path, GOOD), [f"embed.fold={value}"])
    assert f": embed.fold: {expect}" in str(info.value), str(info.value)


def test_unknown_top_level_key_lists_the_recipe_names(tmp_path):
    with pytest.raises(RecipeError, match="unknown key") as info:
        load_recipe(write(tmp_path, GOOD + "validat: {}\n"))
    allowed = str(info.value).split("expected one of: ", 1)[1].split(", ")
    assert "validate" in allowed and "validate_" not in allowed


@pytest.mark.parametrize("override", ["surface.radius=800", "surface.radius=1.0e300"])
def test_a_region_too_large_to_count_is_one_line_without_numpy_warnings(tmp_path, override):
    path = write(tmp_path, GOOD)
    proc = subprocess.run(
        [sys.executable, "-m", "fabkit", "build", str(path), "-n", "--set", override],
        cwd=tmp_path, capture_output=True, encoding="utf-8", errors="replace", timeout=120,
    )
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and "Warning" not in proc.stderr, proc.stderr
    assert "more than 1e+308 faces, over the budget" in lines[0]


def test_a_null_name_is_the_files_stem(tmp_path):
    from fabkit.recipe import load_recipe

    path = tmp_path / "my-disk.yaml"
    path.write_text("name:\nsurface: {kind: disk, radius: 1, edge_length: 0.2}\n")
    assert load_recipe(path).name == "my-disk"
    assert load_recipe(path, overrides=["name=null"]).name == "my-disk"
    assert load_recipe(path, overrides=["name=other"]).name == "other"
