"""The engine: plan the stages a build needs over the cache, then run what is not cached.

``plan`` computes, per stage in order, the cache key (stage name, version,
effective parameters, upstream artifacts' digests) and the :class:`Reason` it
would run or not, from what the cache holds and what was built last; an
``Engine`` walks the plan, loading cached artifacts (rebuilding any that fail
their digest) and running the stages whose entry is missing. Both work over
the list of stages they are given (:data:`fabkit.stages.STAGES` by default),
and neither knows of recipes' files, prints/ or the command line: that is
:mod:`fabkit.pipeline.runner`'s.

Statuses and reasons are values, not text: the command line prints them,
the build record keeps them, tests compare them.
"""

from __future__ import annotations

import enum
import hashlib
import json
import time
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Callable, Sequence

from fabkit.artifact import Artifact, canonical_json
from fabkit.artifact import digest as artifact_digest
from fabkit.errors import CacheCorrupt, FabkitError
from fabkit.progress import NullProgress, Progress

if TYPE_CHECKING:
    from fabkit.pipeline.cache import Cache
    from fabkit.recipe import Recipe
    from fabkit.stages import StageSpec


class Status(str, enum.Enum):
    """Where a stage's artifact came from in this build."""

    PENDING = "pending"  # not resolved yet
    CACHED = "cached"  # loaded from the cache
    RAN = "ran"  # run in this build
    REBUILT = "rebuilt"  # run because its cache entry was damaged
    FAILED = "failed"  # run and raised

    def __str__(self) -> str:
        return self.value

    def __format__(self, spec: str) -> str:
        return format(self.value, spec)


class Why(enum.Enum):
    """The kinds of reason a stage runs or not."""

    UP_TO_DATE = "up to date"
    UPSTREAM_UNCHANGED = "up to date (upstream unchanged)"  # an upstream stage reran to the same content
    FORCED = "forced (--force)"
    CORRUPT = "cache entry corrupt"
    NEVER_BUILT = "missing (never built)"
    REMOVED = "missing (cache entry removed)"
    VERSION = "code version changed"
    PARAMETERS = "parameters changed"
    UPSTREAM_CHANGED = "upstream changed"
    UPSTREAM_RERUNS = "upstream reruns"


@dataclass(frozen=True)
class Reason:
    """Why a stage runs or not: the kind, and what it names.

    ``names``: the parameters (dotted keys) or upstream stages that changed
    or rerun; ``versions``: (last built, now) for :attr:`Why.VERSION`;
    ``detail``: for :attr:`Why.CORRUPT`, what was found.
    """

    why: Why
    names: tuple[str, ...] = ()
    versions: tuple[Any, int] | None = None
    detail: str = ""

    def __str__(self) -> str:
        if self.why is Why.VERSION and self.versions is not None:
            return f"{self.why.value} ({self.versions[0]} -> {self.versions[1]})"
        if self.why is Why.PARAMETERS:
            return f"{self.why.value}: " + ", ".join(self.names[:4]) + (", ..." if len(self.names) > 4 else "")
        if self.why in (Why.UPSTREAM_CHANGED, Why.UPSTREAM_RERUNS):
            return f"{self.why.value}: {', '.join(self.names)}"
        if self.why is Why.CORRUPT and self.detail:
            return f"{self.why.value} ({self.detail})"
        return self.why.value


@dataclass
class StagePlan:
    """What the engine knows of one stage before running it, and what became of it."""

    name: str
    key: str | None  # None when an upstream stage must run first (its digest is unknown)
    params: dict
    version: int
    inputs: dict[str, str | None]
    run: bool
    reason: Reason
    digest: str | None = None  # of the cached artifact, when there is one
    seconds: float | None = None  # how long it ran (this build or when cached)
    status: Status = Status.PENDING
    transient: bool = False  # its artifact was made despite a passing fault and not cached

    @property
    def corrupt(self) -> bool:
        """Its cache entry was found damaged: it is rebuilt."""
        return self.reason.why is Why.CORRUPT

    def record(self) -> dict:
        """The build record's entry: what ``plan`` compares the next build with."""
        return {"key": self.key, "version": self.version, "params": self.params, "inputs": self.inputs}


def stage_key(name: str, version: int, params: dict, inputs: dict[str, str]) -> str:
    text = canonical_json({"stage": name, "version": version, "params": params, "inputs": inputs})
    return hashlib.sha256(text.encode()).hexdigest()[:32]


def changed_keys(old: Any, new: Any, prefix: str = "") -> list[str]:
    """The dotted keys whose values differ between two nested dicts."""
    if isinstance(old, dict) and isinstance(new, dict):
        out: list[str] = []
        for k in sorted(set(old) | set(new)):
            out += changed_keys(old.get(k), new.get(k), f"{prefix}{k}.")
        return out
    return [] if old == new else [prefix.rstrip(".")]


def why_missing(stage: str, params: dict, version: int, inputs: dict, last: dict) -> Reason:
    """The reason a stage with no cache entry must run, from what was built last."""
    prev = last.get(stage)
    if not prev:
        return Reason(Why.NEVER_BUILT)
    if prev.get("version") != version:
        return Reason(Why.VERSION, versions=(prev.get("version"), version))
    changed = changed_keys(prev.get("params", {}), params)
    if changed:
        return Reason(Why.PARAMETERS, names=tuple(changed))
    moved = [k for k in inputs if prev.get("inputs", {}).get(k) != inputs[k]]
    if moved:
        return Reason(Why.UPSTREAM_CHANGED, names=tuple(moved))
    return Reason(Why.REMOVED)


def plan(recipe: Recipe, cache: Cache, stages: Sequence[StageSpec], *, force: bool = False) -> list[StagePlan]:
    """Per stage of ``stages`` (in order; each one's ``needs`` among the earlier), its key and whether it must run, and why."""
    last = cache.last_record(recipe.name)
    plans: dict[str, StagePlan] = {}
    for spec in stages:
        mod = spec.module
        params = json.loads(canonical_json(mod.params(recipe)))
        inputs = {n: plans[n].digest if not plans[n].run else None for n in spec.needs}
        version = int(mod.VERSION)
        pending = tuple(n for n, d in inputs.items() if d is None)
        if pending:
            reason = Reason(Why.UPSTREAM_RERUNS, names=pending) if last.get(spec.name) else Reason(Why.NEVER_BUILT)
            plans[spec.name] = StagePlan(spec.name, None, params, version, inputs, True, reason)
            continue
        key = stage_key(spec.name, version, params, inputs)  # type: ignore[arg-type]  # no input is None here
        meta = cache.meta(spec.name, key)
        if force:
            run, reason = True, Reason(Why.FORCED)
        elif meta is not None:
            run, reason = False, Reason(Why.UP_TO_DATE)
        elif cache.exists_but_damaged(spec.name, key):
            run, reason = True, Reason(Why.CORRUPT, detail="truncated or altered")
        else:
            run, reason = True, why_missing(spec.name, params, version, inputs, last)
        p = StagePlan(spec.name, key, params, version, inputs, run, reason)
        if meta is not None and not force:
            p.digest = meta["digest"]
            p.seconds = meta.get("seconds")
        plans[spec.name] = p
    return list(plans.values())


class _NullCtx(NullProgress):
    def __enter__(self) -> Progress:
        return self

    def __exit__(self, *exc) -> None:
        return None


def no_progress(name: str) -> _NullCtx:
    """A progress factory that reports nothing."""
    return _NullCtx()


@dataclass
class Engine:
    """Executes a plan over the given stages: loads what is cached, runs what is not, in order.

    ``progress_factory``: ``name -> context manager yielding a Progress``;
    ``on_stage``: called with each StagePlan once it is resolved (cached or
    ran); ``notes``: what the build should tell the user (entries rebuilt).
    """

    cache: Cache
    plans: list[StagePlan]
    stages: Sequence[StageSpec]
    force: bool = False
    progress_factory: Callable[[str], Any] = no_progress
    on_stage: Callable[[StagePlan], None] = lambda plan: None
    notes: list[str] = field(default_factory=list)
    artifacts: dict[str, Artifact] = field(default_factory=dict)

    def __post_init__(self) -> None:
        self.by_name = {p.name: p for p in self.plans}
        self.specs = {s.name: s for s in self.stages}

    @property
    def keys(self) -> dict[str, str | None]:
        """Each planned stage's cache key, in order (what the published print is recorded with).

        A stage that was not cached (:attr:`fabkit.artifact.Artifact.transient`) is recorded under a key no
        build has, so that the next build, which runs it again, also publishes what it makes.
        """
        return {p.name: f"{p.key} not cached" if p.transient else p.key for p in self.plans}

    def artifact(self, name: str) -> Artifact:
        """The stage's artifact, from memory, the cache, or by running it."""
        if name in self.artifacts:
            return self.artifacts[name]
        p = self.by_name[name]
        if not p.run and p.key is not None:
            try:
                art = self.cache.load(name, p.key)
                self.artifacts[name] = art
                return art
            except CacheCorrupt as exc:
                self.notes.append(f"{name}: cache entry corrupt ({exc}); rebuilt")
                p.run, p.reason = True, Reason(Why.CORRUPT)
        self._run(p)
        return self.artifacts[name]

    def _run(self, p: StagePlan) -> None:
        spec = self.specs[p.name]
        inputs = {n: self.artifact(n) for n in spec.needs}
        digests = {n: self.by_name[n].digest for n in spec.needs}
        if p.key is None or digests != p.inputs:
            p.inputs = digests
            p.key = stage_key(p.name, p.version, p.params, digests)  # type: ignore[arg-type]  # every input is resolved
            meta = self.cache.meta(p.name, p.key)
            if meta is not None and not self.force:
                # early cutoff: the upstream rebuilt to the same content as before
                try:
                    self.artifacts[p.name] = self.cache.load(p.name, p.key)
                    p.digest, p.run, p.status, p.reason = meta["digest"], False, Status.CACHED, Reason(Why.UPSTREAM_UNCHANGED)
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
                p.status = Status.FAILED
                raise
        p.seconds = time.perf_counter() - t0
        p.transient = bool(art.transient)
        if p.transient:
            p.digest = artifact_digest(art)
            self.notes.append(f"{p.name}: {art.transient}; not cached, so the next build runs it again")
        else:
            p.digest = self.cache.store(p.name, p.key, art, p.seconds)
        p.status = Status.REBUILT if p.corrupt else Status.RAN
        self.artifacts[p.name] = art
        self.on_stage(p)

    def execute(self, load_cached: bool = True) -> None:
        """Resolve every stage in order, reporting each once through ``on_stage``.

        With ``load_cached`` (whenever a stage runs or the outputs must be
        written), a cached stage's artifact is loaded, and so checked against
        its digest, before the stage is reported: an entry found damaged is
        rebuilt and reported once, as rebuilt, not first as cached.
        """
        for p in self.plans:
            if p.run or load_cached:
                self.artifact(p.name)
            if p.status is Status.PENDING:  # came from the cache (a run reports itself)
                p.status = Status.CACHED
                self.on_stage(p)


def records(plans: Sequence[StagePlan]) -> dict[str, dict]:
    """The build record's entries of the stages resolved in this build."""
    return {p.name: p.record() for p in plans if p.key is not None and p.status in (Status.CACHED, Status.RAN, Status.REBUILT)}
