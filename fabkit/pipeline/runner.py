"""The Makefile-style runner.

Call flow: ``build`` loads the recipe, then ``plan`` computes, per stage in
order, the cache key (stage name, version, effective parameters, upstream
artifacts' digests) and the reason it would run; ``execute`` walks the plan,
loading cached artifacts (rebuilding any that fail their digest) and running
the stages whose entry is missing; ``publish`` replaces prints/NAME/ as a whole
from the artifacts. Only the stages that the recipe's ``make`` targets need
are planned (``make: [crochet]`` runs the crochet stage alone, ``paper``
surface and paper). The cache is content-addressed: ``CACHE/<stage>/<key>.art``
holds the artifact and ``<key>.json`` its digest, size and timing; a record
per recipe (``CACHE/recipes/<name>.json``) remembers what was built last, so
``--explain`` can say *why* a stage reruns.
"""

from __future__ import annotations

import hashlib
import json
import os
import time
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable

from fabkit.artifact import Artifact, canonical_json
from fabkit.pipeline.cache import Cache
from fabkit.pipeline.folders import require_writable
from fabkit.errors import CacheCorrupt, FabkitError, OutputError, RecipeError, StageFailed
from fabkit.progress import NullProgress, Progress
from fabkit.recipe import Recipe, load_recipe
from fabkit.stages import BY_NAME, STAGE_NAMES, STAGES, stages_for

CACHE_DIR = Path(".fabkit-cache")
PRINTS_DIR = Path("prints")


@dataclass
class StagePlan:
    """What the runner knows of one stage before running it."""

    name: str
    key: str | None  # None when an upstream stage must run first (its digest is unknown)
    params: dict
    version: int
    inputs: dict[str, str | None]
    run: bool
    reason: str
    digest: str | None = None  # of the cached artifact, when there is one
    seconds: float | None = None  # how long it ran (this build or when cached)
    status: str = "pending"  # cached | ran | rebuilt | failed | skipped
    corrupt: bool = False  # its cache entry was found damaged: it is rebuilt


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

    @property
    def ran(self) -> list[str]:
        return [s.name for s in self.stages if s.status in ("ran", "rebuilt")]


def _stage_key(name: str, version: int, params: dict, inputs: dict[str, str]) -> str:
    text = canonical_json({"stage": name, "version": version, "params": params, "inputs": inputs})
    return hashlib.sha256(text.encode()).hexdigest()[:32]


def _changed_keys(old: Any, new: Any, prefix: str = "") -> list[str]:
    if isinstance(old, dict) and isinstance(new, dict):
        out: list[str] = []
        for k in sorted(set(old) | set(new)):
            out += _changed_keys(old.get(k), new.get(k), f"{prefix}{k}.")
        return out
    return [] if old == new else [prefix.rstrip(".")]


def _why(stage: str, params: dict, version: int, inputs: dict, last: dict) -> str:
    """The reason a stage with no cache entry must run, from what was built last."""
    prev = last.get(stage)
    if not prev:
        return "missing (never built)"
    if prev.get("version") != version:
        return f"code version changed ({prev.get('version')} -> {version})"
    changed = _changed_keys(prev.get("params", {}), params)
    if changed:
        shown = ", ".join(changed[:4]) + (", ..." if len(changed) > 4 else "")
        return f"parameters changed: {shown}"
    moved = [k for k in inputs if prev.get("inputs", {}).get(k) != inputs[k]]
    if moved:
        return f"upstream changed: {', '.join(moved)}"
    return "missing (cache entry removed)"


def plan(recipe: Recipe, cache: Cache, *, force: bool = False, until: str | None = None) -> list[StagePlan]:
    """Per stage that the recipe's ``make`` targets need, its key and whether it must run, and why."""
    last = cache.last_record(recipe.name)
    plans: dict[str, StagePlan] = {}
    stop = STAGE_NAMES.index(until) + 1 if until else len(STAGES)
    needed = set(stages_for(recipe.make))
    for spec in STAGES[:stop]:
        if spec.name not in needed:
            continue
        mod = spec.module
        params = mod.params(recipe)
        params = json.loads(canonical_json(params))
        inputs = {n: plans[n].digest if not plans[n].run else None for n in spec.needs}
        version = int(mod.VERSION)
        pending = [n for n, d in inputs.items() if d is None]
        if pending:
            reason = f"upstream reruns: {', '.join(pending)}" if last.get(spec.name) else "missing (never built)"
            plans[spec.name] = StagePlan(spec.name, None, params, version, inputs, True, reason)
            continue
        key = _stage_key(spec.name, version, params, inputs)
        meta = cache.meta(spec.name, key)
        corrupt = False
        if force:
            run, reason = True, "forced (--force)"
        elif meta is not None:
            run, reason = False, "up to date"
        elif cache.exists_but_damaged(spec.name, key):
            run, reason, corrupt = True, "cache entry corrupt (truncated or altered): rebuilding", True
        else:
            run, reason = True, _why(spec.name, params, version, inputs, last)
        p = StagePlan(spec.name, key, params, version, inputs, run, reason, corrupt=corrupt)
        if meta is not None and not force:
            p.digest = meta["digest"]
            p.seconds = meta.get("seconds")
        plans[spec.name] = p
    return list(plans.values())


class Runner:
    """Executes a plan: loads what is cached, runs what is not, in stage order."""

    def __init__(self, recipe: Recipe, cache: Cache, plans: list[StagePlan], *, force=False, progress_factory=None, on_stage=None):
        self.recipe = recipe
        self.force = force
        self.cache = cache
        self.plans = {p.name: p for p in plans}
        self.order = [p.name for p in plans]
        self.artifacts: dict[str, Artifact] = {}
        self.progress_factory: Callable[[str], Any] = progress_factory or (lambda name: _NullCtx())
        self.on_stage = on_stage or (lambda plan: None)
        self.notes: list[str] = []

    def artifact(self, name: str) -> Artifact:
        """The stage's artifact, from memory, the cache, or by running it."""
        if name in self.artifacts:
            return self.artifacts[name]
        p = self.plans[name]
        if not p.run and p.key is not None:
            try:
                art = self.cache.load(name, p.key)
                self.artifacts[name] = art
                return art
            except CacheCorrupt as exc:
                self.notes.append(f"{name}: cache entry corrupt ({exc}); rebuilt")
                p.run, p.reason, p.corrupt = True, "cache entry corrupt: rebuilt", True
        self._run(p)
        return self.artifacts[name]

    def _run(self, p: StagePlan) -> None:
        spec = BY_NAME[p.name]
        inputs = {n: self.artifact(n) for n in spec.needs}
        digests = {n: self.plans[n].digest for n in spec.needs}
        if p.key is None or digests != p.inputs:
            p.inputs = digests
            p.key = _stage_key(p.name, p.version, p.params, digests)
            meta = self.cache.meta(p.name, p.key)
            if meta is not None and not self.force:
                # early cutoff: the upstream rebuilt to the same content as before
                try:
                    self.artifacts[p.name] = self.cache.load(p.name, p.key)
                    p.digest, p.run, p.status, p.reason = meta["digest"], False, "cached", "up to date (upstream unchanged)"
                    p.seconds = meta.get("seconds")
                    self.on_stage(p)
                    return
                except CacheCorrupt:
                    pass
        t0 = time.perf_counter()
        with self.progress_factory(p.name) as progress:
            try:
                art = spec.module.run(p.params, inputs, progress)
            except FabkitError:
                p.status = "failed"
                raise
        p.seconds = time.perf_counter() - t0
        p.digest = self.cache.store(p.name, p.key, art, p.seconds)
        p.status = "rebuilt" if p.corrupt else "ran"
        self.artifacts[p.name] = art
        self.on_stage(p)

    def execute(self, load_cached: bool = True) -> None:
        """Resolve every stage in order, reporting each once through ``on_stage``.

        With ``load_cached`` (whenever a stage runs or the outputs must be
        written), a cached stage's artifact is loaded, and so checked against
        its digest, before the stage is reported: an entry found damaged is
        rebuilt and reported once, as rebuilt, not first as cached.
        """
        for name in self.order:
            p = self.plans[name]
            if p.run or load_cached:
                self.artifact(name)
            if p.status == "pending":  # came from the cache (a run reports itself)
                p.status = "cached"
                self.on_stage(p)


class _NullCtx(NullProgress):
    def __enter__(self) -> Progress:
        return self

    def __exit__(self, *exc) -> None:
        return None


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
        plans = plan(recipe, cache, force=force, until=until)
    except FabkitError as exc:
        result.ok, result.error, result.exit_code = False, str(exc), exc.exit_code
        return result
    result.stages = plans
    result.folder = prints / recipe.name
    if explain:
        return result
    try:
        if any(p.run for p in plans):  # a build with nothing to run writes nothing to the cache
            require_writable(cache.root)
            if until is None:
                require_writable(prints)
    except OutputError as exc:
        result.ok, result.exit_code, result.error = False, exc.exit_code, f"{recipe.path}: {exc}; nothing was built"
        return result
    runner = Runner(recipe, cache, plans, force=force, progress_factory=progress_factory, on_stage=on_stage)
    try:
        published = _published(plans, until, result.folder)
        # cached artifacts are read when a stage runs or the outputs must be written
        runner.execute(load_cached=any(p.run for p in plans) or (published is not None and published[0] is not None))
    except OutputError as exc:
        result.ok, result.exit_code, result.error = False, exc.exit_code, f"{recipe.path}: {exc}"
        _finish(cache, recipe, plans, runner, result)
        return result
    except StageFailed as exc:
        failed = next((p.name for p in plans if p.status == "failed"), "?")
        result.ok, result.exit_code = False, 1
        result.error = f"{recipe.path}: stage {failed} failed: {exc}"
        _finish(cache, recipe, plans, runner, result)
        return result
    except FabkitError as exc:
        failed = next((p.name for p in plans if p.status == "failed"), "?")
        result.ok, result.exit_code = False, exc.exit_code
        result.error = f"{recipe.path}: stage {failed}: {exc}"
        _finish(cache, recipe, plans, runner, result)
        return result
    _finish(cache, recipe, plans, runner, result)
    if until is not None:
        result.notes.append(f"stopped after {until} (--until): {result.folder}/ left as it was")
        return result
    from fabkit.pipeline.publish import publish

    seen = len(runner.notes)
    try:
        result.outputs, result.report, result.published = publish(recipe, runner, prints / recipe.name, verified=published)
    except OutputError as exc:
        result.ok, result.exit_code, result.error = False, exc.exit_code, f"{recipe.path}: {exc}"
        return result
    finally:
        result.notes.extend(runner.notes[seen:])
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


def _finish(cache: Cache, recipe: Recipe, plans: list[StagePlan], runner: Runner, result: BuildResult) -> None:
    try:
        cache.write_record(recipe.name, plans)
    except OutputError as exc:  # the record only explains reruns; the build's own error, if any, says more
        runner.notes.append(f"the build record was not updated: {exc}")
    result.notes.extend(runner.notes)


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
    warnings.filters[:] = filters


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
    if record.is_file() and not record.is_symlink():
        try:
            record.unlink()
        except OSError as exc:
            raise OutputError(record, exc) from None
        removed.append(record)
    return removed
