"""The ``fabkit`` command line: parses, calls :mod:`fabkit.pipeline.runner` / :mod:`fabkit.checkfile`, prints, exits."""

from __future__ import annotations

import os
import sys
import traceback
from enum import IntEnum
from pathlib import Path
from typing import Callable, NoReturn

import click

from fabkit import __version__


class ExitCode(IntEnum):
    OK = 0
    FAILED = 1  # a stage or a printability check failed
    USAGE = 2  # the recipe, an option or an input file is unusable
    INTERNAL = 3  # a bug in fabkit
    INTERRUPTED = 130  # Ctrl-C (128 + SIGINT), as a shell reports it


def _console(quiet: bool = False, stderr: bool = False):
    from rich.console import Console

    console = Console(stderr=stderr, quiet=quiet, highlight=False)
    if not console.is_terminal:
        console.width = 120  # logs: wide enough for the summary table's messages
    return console


def _err(text: str) -> None:
    click.echo(text, err=True)


def _internal(where: str, exc: BaseException) -> None:
    if os.environ.get("FABKIT_DEBUG"):
        traceback.print_exc()
    _err(f"fabkit: internal error in {where}: {type(exc).__name__}: {exc}")
    _err("  (this is a bug in fabkit; rerun with FABKIT_DEBUG=1 for the traceback)")


STATUS_MARK = {"cached": "[dim]cached[/]", "ran": "[green]ran[/]", "rebuilt": "[yellow]rebuilt[/]", "failed": "[red]failed[/]"}


def recipe_paths() -> list[Path]:
    """The ready recipes: ./recipes/*.yaml."""
    return sorted(Path("recipes").glob("*.yaml"))


@click.group(context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(__version__, "--version", prog_name="fabkit")
def cli() -> None:
    """fabkit: turn a region of the hyperbolic plane into a slicer-ready print.

    \b
    fabkit build recipes/pseudosphere.yaml     build a print (STL + report) in prints/pseudosphere/
    fabkit build R --explain                   say which stages would run, and why
    fabkit check model.stl                     printability report for any STL
    fabkit recipes                             list the ready recipes
    """
    _quiet_numerics()


def _quiet_numerics() -> None:
    """numpy's RuntimeWarnings (overflow, invalid value) say nothing a user can act on; FABKIT_DEBUG=1 shows them.

    The processes of ``-j`` take the same filters (:func:`fabkit.pipeline.runner.build_many`).
    """
    if os.environ.get("FABKIT_DEBUG"):
        return
    import warnings

    warnings.simplefilter("ignore", RuntimeWarning)


@cli.command()
@click.argument("recipes", nargs=-1, required=True, type=click.Path(dir_okay=False, path_type=str))
@click.option("--set", "overrides", multiple=True, metavar="KEY.PATH=VALUE", help="Override a recipe key, e.g. --set thicken.thickness_mm=2.0 (repeatable; VALUE is read as YAML).")
@click.option("-n", "--explain", "--dry-run", "explain", is_flag=True, help="Say per stage whether it would run and why; run nothing.")
@click.option("--force", is_flag=True, help="Rerun every stage, cached or not.")
@click.option("--until", metavar="STAGE", help="Stop after this stage (surface, embed, check, thicken, simplify, support, validate, paper, crochet); nothing is published.")
@click.option("-j", "--jobs", default=1, show_default=True, type=click.IntRange(1, 64), help="Build this many recipes at once, in separate processes.")
@click.option("-q", "--quiet", is_flag=True, help="Print only errors and the final verdict line.")
@click.option("--cache", "cache_dir", type=click.Path(file_okay=False), default=None, help="Cache folder [default: .fabkit-cache].")
@click.option("--prints", "prints_dir", type=click.Path(file_okay=False), default=None, help="Output folder [default: prints].")
def build(recipes, overrides, explain, force, until, jobs, quiet, cache_dir, prints_dir) -> None:
    """Build each RECIPE (YAML) into prints/NAME/: NAME.stl, NAME.3mf, surface.ply, report.json, report.html
    (and, as its `make` key asks, NAME-paper.pdf/.svg, NAME-crochet.pdf/.txt).

    Only the stages whose inputs changed rerun; the rest come from the cache.
    """
    from fabkit.progress import LiveProgress
    from fabkit.pipeline.runner import build_guarded, build_many

    console = _console(quiet)
    live = console.is_terminal and not quiet

    def progress_factory(name):
        if live:
            return LiveProgress(console, f"{name:9s}")
        from fabkit.pipeline.engine import no_progress

        return no_progress(name)

    def on_stage(p):
        secs = f"{p.seconds:7.1f} s" if p.seconds is not None and p.status != "cached" else " " * 9
        why = "" if p.status == "cached" else f"  [dim]({p.reason})[/]"
        console.print(f"  {p.name:9s} {STATUS_MARK.get(p.status, p.status):>8s} {secs}{why}")

    kwargs = dict(overrides=list(overrides), force=force, explain=explain, until=until, cache_dir=cache_dir, prints_dir=prints_dir)
    try:
        if len(recipes) == 1 or jobs == 1:
            results = []
            for r in recipes:
                if not explain and not quiet:
                    console.print(f"[bold]{r}[/]")
                results.append(build_guarded(r, progress_factory=progress_factory, on_stage=on_stage, **kwargs))
                _report_result(console, results[-1], explain, quiet, show_stages=False)
        else:
            results = build_many(list(recipes), jobs, **kwargs)
            for res in results:
                if not quiet and not explain:
                    console.print(f"[bold]{res.recipe}[/]")
                _report_result(console, res, explain, quiet, show_stages=True)
    except KeyboardInterrupt:
        _err("fabkit: interrupted; finished stages stay cached")
        sys.exit(130)
    except Exception as exc:  # a bug, not bad input: one readable block, then exit 3
        _internal("fabkit build", exc)
        sys.exit(ExitCode.INTERNAL)
    sys.exit(max(r.exit_code for r in results))


def _report_result(console, res, explain: bool, quiet: bool, show_stages: bool) -> None:
    if res.exit_code == 2 and not res.stages:
        _err(f"fabkit: {res.error}")
        return
    if explain:
        console.print(f"[bold]{res.recipe}[/] ({res.folder or Path('prints') / res.name}/)")
        for p in res.stages:
            if p.run:
                console.print(f"  {p.name:9s} [yellow]would run[/]   {p.reason}")
            else:
                console.print(f"  {p.name:9s} [dim]up to date[/]")
        if res.publish_why:
            console.print(f"  {'publish':9s} [yellow]would write[/] {res.folder}/ ({res.publish_why})")
        elif res.publish_why == "":
            console.print(f"  {'publish':9s} [dim]up to date[/]  {res.folder}/ holds this print")
        return
    if show_stages and not quiet:
        for p in res.stages:
            console.print(f"  {p.name:9s} {STATUS_MARK.get(p.status, p.status)}")
    for note in res.notes:
        console.print(f"  [yellow]note[/]: {note}")
    if res.error:
        _err(f"fabkit: {res.error}")
    if res.report is not None and not quiet:
        from fabkit.report.summary import print_summary

        made = res.report.get("make", ["print"])
        if "print" in made:
            print_summary(console, res.report)
        for target in made:
            if target != "print" and (res.report.get(target) or {}).get("summary"):
                console.print(f"  {target}: {res.report[target]['summary']}")
    if res.outputs and not quiet:
        where = res.outputs[0].parent
        state = "written" if res.published else "up to date"
        console.print(f"  outputs {state} in {where}/: " + ", ".join(p.name for p in res.outputs))
    if quiet and res.exit_code == 0 and res.report is not None:
        click.echo(f"{res.name}: ok")


@cli.command()
@click.argument("mesh", type=click.Path(path_type=str))
@click.option("--printer", "profile", default="fdm", show_default=True, type=click.Choice(["fdm", "resin"]), help="Printer profile whose limits apply.")
@click.option("--set", "overrides", multiple=True, metavar="KEY=VALUE", help="Override a printer limit: bed_mm, nozzle_mm, layer_mm, min_wall_mm or overhang_deg, e.g. --set min_wall_mm=1.0 or --set bed_mm=[200,200,200] (same bounds as a recipe's validate.printer).")
@click.option("--material", default=None, help="Material for mass and filament figures (pla, petg, abs, resin) [default: pla for fdm, resin for resin].")
@click.option("--slicer", default="none", type=click.Choice(["none", "prusaslicer"]), show_default=True, help="Also slice with this slicer and report its figures.")
@click.option("--json", "as_json", is_flag=True, help='Print the report as JSON; an unusable input prints {"file", "error", "exit_code"} instead.')
def check(mesh, profile, overrides, material, slicer, as_json) -> None:
    """Printability report for any MESH file (STL, 3MF, OBJ, PLY), placed on the bed as a slicer places it:
    exit 0 pass, 1 a check fails, 2 unusable input, 130 interrupted."""
    import json

    def refuse(message: str, code: int, shown: bool = True) -> NoReturn:
        """One line on stderr (unless ``shown`` is False: already said) and, with --json, the error as JSON on stdout; then exit."""
        if shown:
            _err(f"fabkit: {message}")
        if as_json:
            click.echo(json.dumps({"file": mesh, "error": message, "exit_code": int(code)}, indent=2))
        sys.exit(code)

    try:
        report = _check(mesh, profile, overrides, material, slicer, refuse)
    except KeyboardInterrupt:
        refuse("interrupted", ExitCode.INTERRUPTED)
    console = _console()
    if as_json:
        click.echo(json.dumps(report, indent=2, default=str))
    else:
        from fabkit.report.summary import print_summary

        for note in report.get("notes", []):
            console.print(f"  [yellow]note[/]: {note}")
        print_summary(console, report)
    sys.exit(ExitCode.OK if report.get("ok") else ExitCode.FAILED)


def _check(mesh, profile, overrides, material, slicer, refuse: Callable[..., NoReturn]) -> dict:
    """Parse ``--set`` and run :func:`fabkit.checkfile.check_file`; ``refuse(message, code)`` exits on anything unusable."""
    import yaml

    from fabkit.errors import FabkitError
    from fabkit.io.yamlload import load_yaml

    printer = {}
    for item in overrides:
        key, sep, value = item.partition("=")
        if not sep or not key.strip():
            refuse(f"--set {item}: expected KEY=VALUE, e.g. min_wall_mm=1.0", ExitCode.USAGE)
        try:
            printer[key.strip()] = load_yaml(value, f"--set {item}")
        except yaml.YAMLError as exc:
            problem = getattr(exc, "problem", None) or str(exc).splitlines()[0]
            refuse(f"--set {item}: not a valid value ({problem}); e.g. bed_mm=[200,200,200]", ExitCode.USAGE)
        except FabkitError as exc:
            refuse(str(exc), exc.exit_code)
    try:
        from fabkit.checkfile import check_file

        return check_file(mesh, printer=printer or None, profile=profile, material=material, slicer=slicer)
    except FabkitError as exc:
        refuse(str(exc), exc.exit_code)
    except Exception as exc:
        _internal("fabkit check", exc)
        refuse(f"internal error in fabkit check: {type(exc).__name__}: {exc}", ExitCode.INTERNAL, shown=False)


@cli.command("recipes")
def list_recipes() -> None:
    """List the ready recipes in ./recipes with one line each."""
    import yaml

    from fabkit.errors import FabkitError
    from fabkit.io.yamlload import load_yaml
    from fabkit.recipe import load_recipe

    paths = recipe_paths()
    if not paths:
        _err("fabkit: no recipes/*.yaml here (run from the fabkit folder, or pass a recipe path to fabkit build)")
        sys.exit(ExitCode.USAGE)
    for p in paths:
        first = ""
        for line in p.read_text(encoding="utf-8").splitlines():
            if line.startswith("#"):
                first = line.lstrip("# ").strip()
                break
        kind = ""
        try:
            data = load_yaml(p.read_text(encoding="utf-8"), str(p)) or {}
            kind = (data.get("surface") or {}).get("kind", "")
            make = data.get("make", ["print"])
            make = [make] if isinstance(make, str) else make
            if make != ["print"]:
                kind = f"{kind} ({', '.join(map(str, make))})"
        except (yaml.YAMLError, FabkitError, AttributeError, TypeError):
            kind = "?"
        try:
            load_recipe(p)
        except FabkitError as exc:  # listed, with why it does not build (the path is the line's first column)
            first = f"not a valid recipe: {str(exc).removeprefix(f'{p}: ')}"
        click.echo(f"{str(p):34s} {kind:22s} {first}")


@cli.command()
@click.argument("name", required=False)
@click.option("--cache", "cache_dir", type=click.Path(file_okay=False), default=None, help="Cache folder [default: .fabkit-cache].")
@click.option("--prints", "prints_dir", type=click.Path(file_okay=False), default=None, help="Output folder [default: prints].")
def clean(name, cache_dir, prints_dir) -> None:
    """Remove the print fabkit published in prints/NAME/ and its build record; with no NAME, remove the whole cache.

    Only a folder holding fabkit's build record is removed; files in it that
    fabkit did not write are kept. Anything else is refused (exit 2).
    """
    from fabkit.pipeline import printfolder
    from fabkit.errors import FabkitError
    from fabkit.pipeline.runner import PRINTS_DIR
    from fabkit.pipeline.runner import clean as run_clean

    try:
        removed = run_clean(name, cache_dir=cache_dir, prints_dir=prints_dir)
    except FabkitError as exc:
        _err(f"fabkit: {exc}")
        sys.exit(exc.exit_code)
    for path in removed:
        click.echo(f"removed {path}")
    if name is not None:
        folder = Path(prints_dir or PRINTS_DIR) / name
        kept = printfolder.kept_files(folder)
        if kept:
            click.echo(f"kept {folder}/: it holds files fabkit did not write ({', '.join(kept[:5])}{', ...' if len(kept) > 5 else ''})")
    if not removed:
        click.echo("nothing to remove")


def main() -> None:
    """The ``fabkit`` command. Ctrl-C anywhere (while modules load, before a command's own handling) is
    ``fabkit: interrupted`` and exit 130, not click's ``Aborted!`` and exit 1, which means a check failed."""
    try:
        code = cli.main(prog_name="fabkit", standalone_mode=False)
    except click.exceptions.Abort:  # click's name for a KeyboardInterrupt
        _err("fabkit: interrupted")
        sys.exit(130)
    except click.ClickException as exc:
        exc.show()
        sys.exit(exc.exit_code)
    sys.exit(code if isinstance(code, int) else 0)


if __name__ == "__main__":
    main()
