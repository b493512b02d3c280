"""The build around the engine: ``fabkit build`` and ``fabkit clean``.

Call flow: ``build`` loads the recipe, picks the stages that the recipe's
``make`` targets need (``make: [crochet]`` runs the crochet stage alone,
``paper`` surface and paper; ``--until`` cuts the list), has
:func:`fabkit.pipeline.engine.plan` plan them over the cache and an
:class:`~fabkit.pipeline.engine.Engine` run them, writes the recipe's build
record, and hands the keys and the engine's artifacts to
:func:`fabkit.pipeline.publish.publish`, which replaces prints/NAME/ as a
whole. The cache is content-addressed: ``CACHE/<stage>/<key>.art`` holds the
artifact and ``<key>.json`` its digest, size and timing; a record per recipe
(``CACHE/recipes/<name>.json``) remembers what was built last, so
``--explain`` can say *why* a stage reruns.
"""

from __future__ import annotations

import os
import warnings
from dataclasses import dataclass, field
from pathlib import Path

from fabkit.errors import FabkitError, OutputError, RecipeError, StageFailed
from fabkit.pipeline.cache import Cache
from fabkit.pipeline.engine import Engine, StagePlan, Status, no_progress, plan, records
from fabkit.pipeline.folders import require_writable
from fabkit.recipe import Recipe, load_recipe
from fabkit.stages import BY_NAME, STAGE_NAMES, StageSpec, stages_for

CACHE_DIR = Path(".fabkit-cache")
PRINTS_DIR = Path("prints")


@dataclass
class BuildResult:
    recipe: str
    name: str
    stages: list[StagePlan] = field(default_factory=list)
    outputs: list[Path] = field(default_factory=list)
    report: dict | None = None
    ok: bool = True
    error: str | None = None
    exit_code: int = 0
    published: bool = False
    notes: list[str] = field(default_factory=list)
    folder: Path | None = None  # prints/NAME/, where the outputs go
    #: --explain: why prints/NAME/ would be written ("" when it already holds this build, None when nothing is published)
    publish_why: str | None = None

    @property
    def ran(self) -> list[str]:
        return [s.name for s in self.stages if s.status in (Status.RAN, Status.REBUILT)]


def stages_to_build(recipe: Recipe, until: str | None = None) -> list[StageSpec]:
    """The stages the recipe's ``make`` targets need, in order, up to ``until`` when given."""
    names = stages_for(recipe.make)
    stop = STAGE_NAMES.index(until) if until is not None else len(STAGE_NAMES)
    return [BY_NAME[n] for n in names if STAGE_NAMES.index(n) <= stop]


def build(
    recipe_path: str | Path,
    *,
    overrides: list[str] | tuple[str, ...] = (),
    force: bool = False,
    explain: bool = False,
    until: str | None = None,
    cache_dir: str | Path | None = None,
    prints_dir: str | Path | None = None,
    progress_factory=None,
    on_stage=None,
) -> BuildResult:
    """Build one recipe; the Python face of ``fabkit build``.

    Parameters
    ----------
    recipe_path : the recipe's YAML file.
    overrides : ``KEY.PATH=VALUE`` strings (``--set``).
    force : rerun every stage.
    explain : plan only: say per stage whether it would run and why; run nothing.
    until : stop after this stage (nothing is published then).
    cache_dir, prints_dir : default ``.fabkit-cache`` and ``prints`` in the current folder.
    progress_factory : ``name -> context manager yielding a Progress`` for live status.
    on_stage : called with each StagePlan as it is resolved (cached or ran).

    Returns
    -------
    BuildResult
        ``exit_code`` 0 (built, every check passed), 1 (a stage failed or a
        check failed), 2 (the recipe is invalid).
    """
    result = BuildResult(recipe=str(recipe_path), name=Path(recipe_path).stem)
    try:
        recipe = load_recipe(recipe_path, overrides)
    except RecipeError as exc:
        result.ok, result.error, result.exit_code = False, str(exc), 2
        return result
    result.name = recipe.name
    if until is not None and until not in STAGE_NAMES:
        result.ok, result.exit_code = False, 2
        result.error = f"--until: {until!r}: expected one of: {', '.join(STAGE_NAMES)}"
        return result
    if until is not None and until not in stages_for(recipe.make):
        result.ok, result.exit_code = False, 2
        result.error = f"{recipe.path}: --until: {until!r}: make: {list(recipe.make)} does not build it; expected one of: {', '.join(stages_for(recipe.make))}"
        return result
    cache = Cache(Path(cache_dir) if cache_dir else CACHE_DIR)
    prints = Path(prints_dir) if prints_dir else PRINTS_DIR
    try:
        stages = stages_to_build(recipe, until)
        plans = plan(recipe, cache, stages, force=force)
    except FabkitError as exc:
        result.ok, result.error, result.exit_code = False, str(exc), exc.exit_code
        return result
    result.stages = plans
    result.folder = prints / recipe.name
    if explain:
        if until is None:
            published = _published(plans, until, result.folder)
            result.publish_why = "the stages that run make a new print" if published is None else (published[0] or "")
        return result
    try:
        if any(p.run for p in plans):  # a build with nothing to run writes nothing to the cache
            require_writable(cache.root)
            if until is None:
                require_writable(prints)
        if until is None:
            from fabkit.pipeline import printfolder
            from fabkit.pipeline.publish import written_by

            printfolder.require_publishable(prints, recipe.name, written_by(recipe.name))
    except OutputError as exc:
        result.ok, result.exit_code, result.error = False, exc.exit_code, f"{recipe.path}: {exc}; nothing was built"
        return result
    engine = Engine(cache, plans, stages, force=force, progress_factory=progress_factory or no_progress, on_stage=on_stage or (lambda plan: None))
    try:
        published = _published(plans, until, result.folder)
        # cached artifacts are read when a stage runs or the outputs must be written
        engine.execute(load_cached=any(p.run for p in plans) or (published is not None and published[0] is not None))
    except OutputError as exc:
        result.ok, result.exit_code, result.error = False, exc.exit_code, f"{recipe.path}: {exc}"
        _finish(cache, recipe, plans, engine, result)
        return result
    except StageFailed as exc:
        failed = next((p.name for p in plans if p.status is Status.FAILED), "?")
        result.ok, result.exit_code = False, 1
        result.error = f"{recipe.path}: stage {failed} failed: {exc}"
        _finish(cache, recipe, plans, engine, result)
        return result
    except FabkitError as exc:
        failed = next((p.name for p in plans if p.status is Status.FAILED), "?")
        result.ok, result.exit_code = False, exc.exit_code
        result.error = f"{recipe.path}: stage {failed}: {exc}"
        _finish(cache, recipe, plans, engine, result)
        return result
    _finish(cache, recipe, plans, engine, result)
    if until is not None:
        result.notes.append(f"stopped after {until} (--until): {result.folder}/ left as it was")
        return result
    from fabkit.pipeline.publish import publish

    seen = len(engine.notes)
    try:
        result.outputs, result.report, result.published = publish(recipe, engine.keys, engine.artifact, prints / recipe.name, verified=published, notes=engine.notes)
    except OutputError as exc:
        result.ok, result.exit_code, result.error = False, exc.exit_code, f"{recipe.path}: {exc}"
        return result
    finally:
        result.notes.extend(engine.notes[seen:])
    result.ok = bool(result.report.get("ok", False))
    result.exit_code = 0 if result.ok else 1
    if not result.ok:
        failing = [c["name"] for c in result.report.get("checks", []) if c.get("status") == "fail"]
        result.error = f"{recipe.path}: the print fails these checks: {', '.join(failing)} (see {result.folder}/report.html)"
    return result


def _published(plans: list[StagePlan], until: str | None, folder: Path) -> tuple[str | None, bytes | None] | None:
    """When no stage runs, whether prints/NAME/ already holds this build: :func:`fabkit.pipeline.printfolder.verify`'s
    (why not, report.json's bytes); None when a stage runs or nothing is to be published."""
    if any(p.run for p in plans) or until is not None:
        return None
    from fabkit.pipeline.printfolder import verify

    return verify(folder, {p.name: p.key for p in plans}, read="report.json")


def _finish(cache: Cache, recipe: Recipe, plans: list[StagePlan], engine: Engine, result: BuildResult) -> None:
    try:
        cache.write_record(recipe.name, records(plans))
    except OutputError as exc:  # the record only explains reruns; the build's own error, if any, says more
        engine.notes.append(f"the build record was not updated: {exc}")
    result.notes.extend(engine.notes)


def build_many(recipes: list[str], jobs: int, **kwargs) -> list[BuildResult]:
    """Build several recipes, ``jobs`` at a time in separate processes; results in input order.

    A recipe whose build breaks inside fabkit (a bug, a worker process that
    died) gets a result of its own with exit code 3; the others' results are
    kept.
    """
    if jobs <= 1 or len(recipes) <= 1:
        return [build_guarded(r, **kwargs) for r in recipes]
    from concurrent.futures import ProcessPoolExecutor

    kwargs = {k: v for k, v in kwargs.items() if k not in ("progress_factory", "on_stage")}
    with ProcessPoolExecutor(max_workers=jobs, initializer=_take_warning_filters, initargs=(list(warnings.filters),)) as pool:
        futures = [pool.submit(build_guarded, r, **kwargs) for r in recipes]
        results = []
        for r, f in zip(recipes, futures):
            try:
                results.append(f.result())
            except Exception as exc:  # the worker itself died (killed, out of memory)
                results.append(internal_error_result(r, exc))
        return results


def _take_warning_filters(filters: list) -> None:
    """In a worker of :func:`build_many`: the parent's warning filters (the CLI hides numpy's RuntimeWarnings)."""
    warnings.filters[:] = filters  # type: ignore[index]  # a list at run time; typeshed types it as a Sequence


def build_guarded(recipe_path, **kwargs) -> BuildResult:
    """:func:`build`, with an internal error turned into a result of exit code 3 instead of an exception."""
    try:
        return build(recipe_path, **kwargs)
    except Exception as exc:  # a bug in fabkit: this recipe's result says so, the others go on
        return internal_error_result(recipe_path, exc)


def internal_error_result(recipe_path, exc: BaseException) -> BuildResult:
    name = Path(str(recipe_path)).stem
    result = BuildResult(recipe=str(recipe_path), name=name, ok=False, exit_code=3)
    result.error = f"{recipe_path}: internal error: {type(exc).__name__}: {exc} (this is a bug in fabkit; rerun with FABKIT_DEBUG=1 and -j 1 for the traceback)"
    if os.environ.get("FABKIT_DEBUG"):
        import traceback

        result.error += "\n" + "".join(traceback.format_exception(type(exc), exc, exc.__traceback__))
    return result


def clean(name: str | None = None, *, cache_dir: str | Path | None = None, prints_dir: str | Path | None = None) -> list[Path]:
    """Remove what fabkit published in prints/NAME/ and the recipe's build record (or, with no name, the whole cache).

    Only a folder holding its build record is a print fabkit published; files
    in it that fabkit did not write are kept, and so is the folder then.
    Returns what was removed.

    Raises
    ------
    RecipeError
        ``name`` is not a print's name (empty, ``.``, a path), or prints/NAME
        is not a folder fabkit published (a file, a link, no build record), or
        the cache folder holds what fabkit did not write.
    """
    from fabkit.pipeline import printfolder
    from fabkit.recipe import NAME_RE

    cache = Cache(Path(cache_dir) if cache_dir else CACHE_DIR)
    prints = Path(prints_dir) if prints_dir else PRINTS_DIR
    if name is None:
        return cache.remove()
    if not NAME_RE.match(name) or ".." in name:
        raise RecipeError("fabkit clean", "NAME", f"{name!r}: expected the name of a print in {prints}/ (letters, digits, '.', '_', '-'), not a path")
    removed = printfolder.remove(prints, name)
    record = cache.record_path(name)
    # the record is the recipe's, whichever prints folder it was published in: kept when this one held no print
    if removed and record.is_file() and not record.is_symlink():
        try:
            record.unlink()
        except OSError as exc:
            raise OutputError(record, exc) from None
        removed.append(record)
    return removed
