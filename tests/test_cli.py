"""The command line: help for every command, version, recipes, clean."""

import shutil
import subprocess
import sys

import pytest
from click.testing import CliRunner

from fabkit import __version__
from fabkit.cli import cli


@pytest.mark.parametrize("args", [["--help"], ["build", "--help"], ["check", "--help"], ["recipes", "--help"], ["clean", "--help"]])
def test_every_command_has_help(args):
    res = CliRunner().invoke(cli, args)
    assert res.exit_code == 0
    assert "Usage:" in res.output
    if args[0] == "build":
        for option in ("--set", "--explain", "--dry-run", "--force", "--until", "--jobs", "--quiet"):
            assert option in res.output


def test_version_and_module_entry_point():
    proc = subprocess.run([sys.executable, "-m", "fabkit", "--version"], capture_output=True, encoding="utf-8", errors="replace")
    assert proc.returncode == 0
    assert proc.stdout.strip() == f"fabkit, version {__version__}"


def test_recipes_lists_every_ready_recipe(repo_root):
    proc = subprocess.run([sys.executable, "-m", "fabkit", "recipes"], cwd=repo_root, capture_output=True, encoding="utf-8", errors="replace")
    assert proc.returncode == 0
    lines = proc.stdout.strip().splitlines()
    assert len(lines) == len(list((repo_root / "recipes").glob("*.yaml")))
    assert any(line.startswith("recipes/pseudosphere.yaml") and "pseudosphere" in line for line in lines)


def test_recipes_says_which_do_not_build_and_why(tmp_path, repo_root):
    (tmp_path / "recipes").mkdir()
    shutil.copy(repo_root / "recipes" / "disk-r1.yaml", tmp_path / "recipes")
    (tmp_path / "recipes" / "broken.yaml").write_text("name: [\n")
    (tmp_path / "recipes" / "nokind.yaml").write_text("name: x\nsurface: {kind: nope}\n")
    proc = subprocess.run([sys.executable, "-m", "fabkit", "recipes"], cwd=tmp_path, capture_output=True, encoding="utf-8", errors="replace")
    assert proc.returncode == 0, proc.stderr
    lines = {line.split()[0]: line for line in proc.stdout.strip().splitlines()}
    assert "not a valid recipe" not in lines["recipes/disk-r1.yaml"] and "Hyperbolic disk of radius 1" in lines["recipes/disk-r1.yaml"]
    assert "not a valid recipe: line 2, column 1: not valid YAML" in lines["recipes/broken.yaml"]
    assert "not a valid recipe: surface.kind: 'nope': expected one of: disk" in lines["recipes/nokind.yaml"]


def test_recipes_outside_the_project_says_so(tmp_path):
    proc = subprocess.run([sys.executable, "-m", "fabkit", "recipes"], cwd=tmp_path, capture_output=True, encoding="utf-8", errors="replace")
    assert proc.returncode == 2
    assert "no recipes" in proc.stderr


def test_clean_removes_one_print_and_refuses_paths(tmp_path):
    (tmp_path / "prints" / "a").mkdir(parents=True)
    (tmp_path / "prints" / "a" / "a.stl").write_bytes(b"x")
    (tmp_path / "prints" / "a" / ".fabkit-build.json").write_text('{"keys": {}, "files": {"a.stl": {"size": 1, "sha256": ""}}}')
    (tmp_path / "prints" / "b").mkdir()
    res = CliRunner().invoke(cli, ["clean", "a", "--prints", str(tmp_path / "prints"), "--cache", str(tmp_path / "c")])
    assert res.exit_code == 0
    assert not (tmp_path / "prints" / "a").exists()
    assert (tmp_path / "prints" / "b").exists()
    res = CliRunner().invoke(cli, ["clean", "../b", "--prints", str(tmp_path / "prints"), "--cache", str(tmp_path / "c")])
    assert res.exit_code == 2
    assert (tmp_path / "prints" / "b").exists()


def test_bad_until_is_one_line(tmp_path, tiny_recipe):
    proc = subprocess.run(
        [sys.executable, "-m", "fabkit", "build", str(tiny_recipe), "--until", "paint"], cwd=tmp_path, capture_output=True, encoding="utf-8", errors="replace"
    )
    assert proc.returncode == 2
    assert proc.stderr.strip().count("\n") == 0
    assert "expected one of: surface" in proc.stderr


def test_check_on_a_text_file_is_one_line(tmp_path):
    bad = tmp_path / "notes.stl"
    bad.write_text("this is not a mesh\n")
    proc = subprocess.run([sys.executable, "-m", "fabkit", "check", str(bad)], capture_output=True, encoding="utf-8", errors="replace")
    assert proc.returncode == 2
    assert len(proc.stderr.strip().splitlines()) == 1
    assert "Traceback" not in proc.stderr


def test_ctrl_c_during_a_held_block_waits_for_its_end():
    """held_interrupt keeps SIGINT until the block is done (a library's import finishes whole), then stops."""
    import os
    import signal

    import pytest

    from fabkit.report.render import held_interrupt

    done = []
    with pytest.raises(KeyboardInterrupt):
        with held_interrupt():
            os.kill(os.getpid(), signal.SIGINT)
            done.append("after the signal")
    assert done == ["after the signal"]
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler
    with held_interrupt():  # nothing came: nothing raised
        done.append("quiet")
    assert done[-1] == "quiet"


def test_ctrl_c_outside_a_commands_own_handling_is_exit_130(monkeypatch, capsys):
    """Click turns a KeyboardInterrupt into 'Aborted!' and exit 1, which fabkit documents as a failing check."""
    import pytest

    from fabkit import cli

    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(cli.cli.commands["recipes"], "callback", interrupted)
    monkeypatch.setattr("sys.argv", ["fabkit", "recipes"])
    with pytest.raises(SystemExit) as exit_:
        cli.main()
    assert exit_.value.code == 130
    assert capsys.readouterr().err.strip().splitlines()[-1] == "fabkit: interrupted"
    for argv, code in ((["fabkit", "--version"], 0), (["fabkit", "no-such-command"], 2)):
        monkeypatch.setattr("sys.argv", argv)
        with pytest.raises(SystemExit) as exit_:
            cli.main()
        assert exit_.value.code == code
