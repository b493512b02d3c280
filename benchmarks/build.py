"""Benchmark a whole build: from an empty cache, then again with nothing to do.

    python benchmarks/build.py                                  # recipes/pseudosphere.yaml
    python benchmarks/build.py --recipe recipes/disk-r2.yaml --repeat 5

Runs ``fabkit build RECIPE`` as a user would (a separate process) in a
temporary folder that holds a copy of ``recipes/``, with its own cache and
prints folders (``--cache`` and ``--prints``), so neither your
``.fabkit-cache/`` nor your ``prints/`` is touched:

1. the first build, every stage run (wall seconds, once);
2. the second build, which runs no stage (median of ``--repeat``);
3. ``python -c "import fabkit"``, ``python -c "import fabkit.cli,
   fabkit.pipeline.runner"`` (the modules every build loads: numpy, pydantic, click,
   the recipe schema), ``fabkit --version`` and a bare ``python -c pass``
   (median of ``--repeat`` each): the floors under a no-op build.

Per stage it prints the seconds the runner measured (kept beside each cache
entry, ``CACHE/<stage>/<key>.json``) and the stage's own figure where
``prints/NAME/report.json`` has one (``embed.seconds``, ``thicken.seconds``,
``simplify.simplify_seconds``). Times are wall seconds on a machine that
others share: the load average is printed with them.
"""

from __future__ import annotations

import argparse
import json
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import load, machine, revision  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent


def fabkit_command() -> list[str]:
    """The installed ``fabkit`` script, or ``python -m fabkit`` without one."""
    exe = shutil.which("fabkit")
    return [exe] if exe else [sys.executable, "-m", "fabkit"]


def timed(cmd: list[str], cwd: Path) -> tuple[float, subprocess.CompletedProcess]:
    t0 = time.perf_counter()
    proc = subprocess.run(cmd, cwd=cwd, capture_output=True, encoding="utf-8", errors="replace")
    return time.perf_counter() - t0, proc


def median_of(cmd: list[str], cwd: Path, repeat: int) -> tuple[float, list[float], subprocess.CompletedProcess]:
    times, proc = [], None
    for _ in range(max(1, repeat)):
        t, proc = timed(cmd, cwd)
        times.append(t)
    return statistics.median(times), times, proc


def stage_seconds(cache: Path, name: str) -> dict[str, float | None]:
    """Seconds per stage as the runner stored them beside the cache entries of recipe ``name``."""
    record = json.loads((cache / "recipes" / f"{name}.json").read_text())
    out = {}
    for stage, entry in record.items():
        try:
            meta = json.loads((cache / stage / f"{entry['key']}.json").read_text())
            out[stage] = meta.get("seconds")
        except (OSError, ValueError, KeyError):
            out[stage] = None
    return out


def report_seconds(report: dict) -> dict[str, float]:
    """The stages' own timings in report.json, where they report one."""
    found = {}
    for stage, key in (("embed", "seconds"), ("thicken", "seconds"), ("simplify", "simplify_seconds")):
        value = report.get(stage, {}).get(key)
        if isinstance(value, (int, float)):
            found[stage] = float(value)
    return found


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--recipe", default="recipes/pseudosphere.yaml", help="recipe, relative to the repository (default: %(default)s)")
    ap.add_argument("--repeat", type=int, default=3, help="runs of the no-op build and of the import (default: %(default)s)")
    ap.add_argument("--keep", action="store_true", help="keep the temporary folder and say where it is")
    args = ap.parse_args()

    from fabkit.recipe import load_recipe
    from fabkit.stages import STAGE_NAMES

    recipe_rel = Path(args.recipe)
    name = load_recipe(ROOT / recipe_rel).name
    fabkit = fabkit_command()
    print(f"machine: {machine()}")
    print(f"fabkit: {revision()}; command: {' '.join(Path(c).name for c in fabkit)} build {recipe_rel}")

    tmp = Path(tempfile.mkdtemp(prefix="fabkit-build-bench-"))
    try:
        shutil.copytree(ROOT / "recipes", tmp / "recipes")
        cache, prints = tmp / "cache", tmp / "prints"
        build = fabkit + ["build", str(recipe_rel), "--cache", str(cache), "--prints", str(prints)]

        load_full = load()
        t_full, proc = timed(build, tmp)
        if proc.returncode != 0:
            print(proc.stdout[-2000:], proc.stderr[-2000:], sep="\n")
            print(f"(the first build exited {proc.returncode}; figures below are of what it did)")
        per_stage = stage_seconds(cache, name)
        report_path = prints / name / "report.json"
        report = json.loads(report_path.read_text()) if report_path.exists() else {}
        own = report_seconds(report)

        load_noop = load()
        t_noop, noop_times, proc2 = median_of(build, tmp, args.repeat)
        ran_again = [w[0] for w in (line.split() for line in proc2.stdout.splitlines()) if len(w) > 1 and w[0] in STAGE_NAMES and w[1] in ("ran", "rebuilt")]
        t_import, import_times, _ = median_of([sys.executable, "-c", "import fabkit"], tmp, args.repeat)
        t_modules, modules_times, _ = median_of([sys.executable, "-c", "import fabkit.cli, fabkit.pipeline.runner"], tmp, args.repeat)
        t_version, version_times, _ = median_of(fabkit + ["--version"], tmp, args.repeat)
        t_python, python_times, _ = median_of([sys.executable, "-c", "pass"], tmp, args.repeat)

        print()
        print(f"## first build, empty cache (load {load_full:.1f} before it)")
        head = f"{'stage':10s} {'runner s':>9s} {'report s':>9s}"
        print(head)
        print("-" * len(head))
        for stage in STAGE_NAMES:
            s = per_stage.get(stage)
            r = own.get(stage)
            print(f"{stage:10s} {'-' if s is None else f'{s:9.2f}':>9s} {'-' if r is None else f'{r:9.2f}':>9s}")
        total = sum(v for v in per_stage.values() if v)
        print(f"{'stages':10s} {total:9.2f}")
        print(f"{'wall':10s} {t_full:9.2f}   (the whole command: start-up, stages, publishing prints/{name}/)")
        faces = report.get("print", {}).get("faces")
        print(f"exit {proc.returncode}, print {faces} faces, verdict ok={report.get('ok')}")

        print()
        print(f"## second build, nothing to do (load {load_noop:.1f} before it; median of {len(noop_times)})")
        head = f"{'command':44s} {'median s':>9s} {'runs':>28s} {'x import':>9s}"
        print(head)
        print("-" * len(head))
        for label, t, ts in (
            ("fabkit build (no-op)", t_noop, noop_times),
            ('python -c "import fabkit"', t_import, import_times),
            ('python -c "import fabkit.cli, fabkit.pipeline.runner"', t_modules, modules_times),
            ("fabkit --version", t_version, version_times),
            ('python -c "pass"', t_python, python_times),
        ):
            runs = " ".join(f"{x:.2f}" for x in ts)
            print(f"{label:44s} {t:9.3f} {runs:>28s} {t / t_import:9.2f}")
        print(f"no-op exit {proc2.returncode}; stages run again: {', '.join(ran_again) if ran_again else 'none'}")
        print(f"no-op minus import: {t_noop - t_import:.3f} s")
        print(f"load average at end: {load():.1f}")
    finally:
        if args.keep:
            print(f"(kept {tmp})")
        else:
            shutil.rmtree(tmp, ignore_errors=True)


if __name__ == "__main__":
    main()
