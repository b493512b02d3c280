"""What supports cost, as PrusaSlicer sees it: fabkit's supports, none, and the slicer's own.

    python benchmarks/supports.py                  # every print recipe
    python benchmarks/supports.py disk-r3 coral    # only these
    python benchmarks/supports.py --table-only     # the table from the last run (benchmarks/supports.json)

For each recipe that makes a print, three STLs are sliced with PrusaSlicer's
defaults (its own profile: 0.3 mm layers, 0.4 mm nozzle), one at a time:

* ``fabkit``: the print as ``fabkit build`` publishes it, with fabkit's supports;
* ``bare``: the same recipe with ``support.supports: none`` (the base stays);
* ``slicer``: the bare print sliced with ``--support-material --support-material-auto``.

Each gives PrusaSlicer's estimated printing time, the filament it uses
(mm and cm^3) and how long slicing took. The figures go to
benchmarks/supports.json; prints/README.md's gallery table and
benchmarks/README.md quote them. One slicing runs at a time by default, so
that PrusaSlicer has the machine's cores as a user's would (``-j 2`` halves
the wall time and roughly doubles every slicing's seconds on 2 cores).
"""

from __future__ import annotations

import argparse
import json
import re
import subprocess
import sys
import tempfile
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(Path(__file__).resolve().parent))

from _common import machine  # noqa: E402

RESULTS = ROOT / "benchmarks" / "supports.json"

#: Slicing longer than this (s) is given up and reported as such.
SLICE_LIMIT_S = 1800

VARIANTS = ("fabkit", "bare", "slicer")


def parse_gcode(text: str) -> dict:
    """PrusaSlicer's figures from the comments at the end of its G-code."""
    out: dict = {}
    m = re.search(r"^; estimated printing time \(normal mode\) = (.+)$", text, flags=re.M)
    if m:
        out["time_s"] = _seconds(m.group(1))
    for key, name in (("filament used [mm]", "filament_mm"), ("filament used [cm3]", "filament_cm3")):
        m = re.search(r"^; " + re.escape(key) + r" = ([0-9.]+)", text, flags=re.M)
        if m:
            out[name] = float(m.group(1))
    m = re.search(r"^; layer_height = ([0-9.]+)", text, flags=re.M)
    if m:
        out["layer_mm"] = float(m.group(1))
    return out


def _seconds(text: str) -> float:
    """``1d 2h 3m 4s`` as seconds."""
    units = {"d": 86400, "h": 3600, "m": 60, "s": 1}
    return float(sum(int(n) * units[u] for n, u in re.findall(r"(\d+)([dhms])", text)))


def slice_stl(stl: Path, slicer_supports: bool) -> dict:
    """Slice ``stl`` with PrusaSlicer's defaults (and its auto supports when asked); its figures and the seconds it took."""
    with tempfile.TemporaryDirectory() as tmp:
        gcode = Path(tmp) / "out.gcode"
        cmd = ["prusa-slicer", "--export-gcode", "--output", str(gcode)]
        if slicer_supports:
            cmd += ["--support-material", "--support-material-auto"]
        cmd.append(str(stl))
        t0 = time.perf_counter()
        try:
            proc = subprocess.run(cmd, capture_output=True, encoding="utf-8", errors="replace", timeout=SLICE_LIMIT_S, cwd=tmp)
        except subprocess.TimeoutExpired:
            return {"ok": False, "error": f"did not finish in {SLICE_LIMIT_S} s", "slice_s": float(SLICE_LIMIT_S)}
        seconds = time.perf_counter() - t0
        if proc.returncode != 0 or not gcode.exists():
            tail = " / ".join(ln for ln in (proc.stderr + proc.stdout).splitlines()[-3:] if ln.strip())
            return {"ok": False, "error": tail or f"exit code {proc.returncode}", "slice_s": seconds}
        return {"ok": True, "slice_s": round(seconds, 1), **parse_gcode(gcode.read_text(errors="replace"))}


def build_variants(recipes: list[Path], jobs: int, workdir: Path) -> dict[str, dict[str, Path]]:
    """The published STL of each recipe, with fabkit's supports and bare."""
    from fabkit.pipeline.runner import build_many

    cache = ROOT / ".fabkit-cache"
    out: dict[str, dict[str, Path]] = {r.stem: {} for r in recipes}
    plans = (
        ("fabkit", [], ROOT / "prints"),
        ("bare", ["support.supports=none"], workdir / "bare"),
        # a model the base does not reach without supports (a dress hung above its pedestal) stands on the bed
        ("bare", ["support.supports=none", "support.base=none"], workdir / "bed"),
    )
    for variant, overrides, prints in plans:
        todo = [r for r in recipes if variant not in out[r.stem]]
        if not todo:
            continue
        print(f"== building {len(todo)} recipes ({variant}: {' '.join(overrides) or 'as the recipe says'})", flush=True)
        results = build_many([str(r) for r in todo], jobs, overrides=overrides, cache_dir=cache, prints_dir=prints)
        for r, result in zip(todo, results):
            stl = prints / r.stem / f"{r.stem}.stl"
            if stl.exists():
                out[r.stem][variant] = stl
            print(f"  {r.stem}: {'ok' if result.ok else 'not ok: ' + str(result.error)}", flush=True)
    return out


def measure(names: list[str], stls: dict[str, dict[str, Path]], jobs: int) -> dict[str, dict]:
    jobs_list = []
    for name in names:
        for variant in VARIANTS:
            src = stls[name].get("bare" if variant == "slicer" else variant)
            if src is not None:
                jobs_list.append((name, variant, src))
    results: dict[str, dict] = {name: {} for name in names}

    def run(job):
        name, variant, src = job
        got = slice_stl(src, slicer_supports=(variant == "slicer"))
        print(f"  {name} {variant}: {describe(got)}", flush=True)
        return name, variant, got

    with ThreadPoolExecutor(max_workers=jobs) as pool:
        for name, variant, got in pool.map(run, jobs_list):
            results[name][variant] = got
    return results


def hours(seconds) -> str:
    m = int(round(float(seconds) / 60))
    return f"{m // 60} h {m % 60:02d} min" if m >= 60 else f"{m} min"


def describe(f: dict | None) -> str:
    if not f:
        return "n/a"
    if not f.get("ok"):
        return f.get("error", "failed")
    return f"{hours(f['time_s'])}, {f['filament_mm'] / 1000:.1f} m ({f['slice_s']:.0f} s to slice)"


def ratio(a: dict | None, b: dict | None, key: str) -> str:
    if not (a and b and a.get("ok") and b.get("ok") and b.get(key)):
        return ""
    return f"{a[key] / b[key]:.2f}×"


def table(results: dict[str, dict]) -> list[str]:
    rows = [
        "| recipe | fabkit's supports | bare (no supports) | slicer's supports on the bare print | fabkit ÷ bare (time, filament) | fabkit ÷ slicer (time, filament) |",
        "|---|---|---|---|---|---|",
    ]
    for name in sorted(results):
        r = results[name]
        fk, bare, sl = r.get("fabkit"), r.get("bare"), r.get("slicer")
        rows.append(
            f"| `{name}` | {describe(fk)} | {describe(bare)} | {describe(sl)} "
            f"| {ratio(fk, bare, 'time_s')}, {ratio(fk, bare, 'filament_mm')} "
            f"| {ratio(fk, sl, 'time_s')}, {ratio(fk, sl, 'filament_mm')} |"
        )
    return rows


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("names", nargs="*", help="recipe names (default: every recipe that makes a print)")
    ap.add_argument("--table-only", action="store_true", help="print the table of the last run")
    ap.add_argument("-j", "--jobs", type=int, default=1, help="builds and slicings at once (default 1: slicing times as a user sees them)")
    args = ap.parse_args(argv)
    from fabkit.recipe import load_recipe

    recipes = [r for r in sorted((ROOT / "recipes").glob("*.yaml")) if "print" in load_recipe(r).make]
    if args.names:
        recipes = [r for r in recipes if r.stem in args.names]
    saved = json.loads(RESULTS.read_text()) if RESULTS.exists() else {"prints": {}}
    if not args.table_only:
        with tempfile.TemporaryDirectory() as tmp:
            stls = build_variants(recipes, args.jobs, Path(tmp))
            print(f"== slicing, {args.jobs} at a time", flush=True)
            got = measure([r.stem for r in recipes], stls, args.jobs)
        saved["prints"].update(got)
        saved["machine"] = machine()
        saved["prusaslicer"] = _prusaslicer_version()
        RESULTS.write_text(json.dumps(saved, indent=1, sort_keys=True) + "\n")
    print(f"Sliced with PrusaSlicer {saved.get('prusaslicer', '?')} defaults on {saved.get('machine', '?')}.\n")
    print("\n".join(table(saved["prints"])))
    return 0


def _prusaslicer_version() -> str:
    try:
        out = subprocess.run(["prusa-slicer", "--help"], capture_output=True, encoding="utf-8", errors="replace", timeout=60).stdout
    except (OSError, subprocess.SubprocessError):
        return "?"
    m = re.search(r"PrusaSlicer-([0-9.]+)", out)
    return m.group(1) if m else "?"


if __name__ == "__main__":
    raise SystemExit(main())
