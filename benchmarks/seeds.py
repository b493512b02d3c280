"""Does any seed work? Each recipe built up to thicken with seeds 0 to 9, and what check and thicken say.

    python benchmarks/seeds.py                          # disk-r3 disk-r4 soccer-hyperbolic tiling-237, seeds 0-9
    python benchmarks/seeds.py disk-r3 --seeds 0-4      # only these
    python benchmarks/seeds.py --table-only             # the table of the last run (benchmarks/seeds.json)

A seed passes when the embedding does not cross itself (the check stage)
and its clearance holds the wall (the thicken stage): what a user who
changes ``embed.seed`` needs for a print. For each build the table gives the
embed stage's seconds, the clearance found at print scale and, for a seed
that fails, the first line of what fabkit said. The builds share the
repository's cache (``.fabkit-cache``), so a seed already built is not
embedded again; the figures go to benchmarks/seeds.json (a run of some
recipes replaces theirs and keeps the others').
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(Path(__file__).resolve().parent))

from _common import machine  # noqa: E402

RESULTS = ROOT / "benchmarks" / "seeds.json"
RECIPES = ("disk-r3", "disk-r4", "soccer-hyperbolic", "tiling-237")


def seed_range(text: str) -> list[int]:
    """``0-9`` or ``0,3,5`` as a list of seeds."""
    out: list[int] = []
    for part in text.split(","):
        lo, _, hi = part.partition("-")
        out += list(range(int(lo), int(hi or lo) + 1))
    return out


def run_one(name: str, seed: int) -> dict:
    """Build ``name`` with ``embed.seed = seed`` up to thicken; what came of it."""
    from fabkit.artifact import load
    from fabkit.pipeline.runner import build

    cache = ROOT / ".fabkit-cache"
    t0 = time.perf_counter()
    result = build(
        str(ROOT / "recipes" / f"{name}.yaml"),
        overrides=[f"embed.seed={seed}"],
        until="thicken",
        cache_dir=cache,
        prints_dir=ROOT / "prints",
    )
    stages = {s.name: s for s in result.stages}
    out: dict = {"seed": seed, "ok": result.exit_code == 0, "seconds": round(time.perf_counter() - t0, 1)}
    embed = stages.get("embed")
    if embed is not None and embed.seconds is not None:
        out["embed_s"] = round(float(embed.seconds), 1)
    check = stages.get("check")
    if check is not None and check.key and (cache / "check" / f"{check.key}.art").exists():
        info = load(cache / "check" / f"{check.key}.art").info
        out["crossing_faces"] = info.get("intersecting_faces")
        out["clearance_mm"] = info.get("min_clearance_mm")
    if not out["ok"]:
        out["error"] = (result.error or "failed").splitlines()[0]  # whole: _why reads the wall off its end
    return out


def _why(run: dict) -> str:
    """A failed seed in a few words: it crosses itself, or how close its parts came against the wall."""
    import re

    text = run.get("error", "failed")
    if "crosses itself" in text:
        m = re.search(r"(\d+) face pairs", text)
        return f"crosses itself ({m.group(1)} face pairs)" if m else "crosses itself"
    m = re.search(r"come ([0-9.]+) mm close .* the ([0-9.]+) mm", text)
    if m:
        return f"{m.group(1)} mm apart, the wall needs {m.group(2)}"
    m = re.search(r"come ([0-9.]+) mm close", text)
    return f"{m.group(1)} mm apart, under the wall" if m else text.split(": ", 1)[-1]


def table(saved: dict) -> str:
    lines = [
        "| recipe | seeds that pass | embed s (median) | seeds that fail, and why |",
        "|---|---|---|---|",
    ]
    for name, runs in saved["recipes"].items():
        passed = [r["seed"] for r in runs if r["ok"]]
        times = sorted(r["embed_s"] for r in runs if "embed_s" in r)
        median = f"{times[len(times) // 2]:.1f}" if times else "-"
        fails = "; ".join(f"{r['seed']}: {_why(r)}" for r in runs if not r["ok"]) or "none"
        lines.append(f"| `{name}` | {len(passed)} of {len(runs)} | {median} | {fails} |")
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("names", nargs="*", default=list(RECIPES))
    ap.add_argument("--seeds", default="0-9", help="seeds to build, e.g. 0-9 or 0,3,5 (default 0-9)")
    ap.add_argument("--table-only", action="store_true", help="print the table of the last run")
    args = ap.parse_args(argv)
    if args.table_only:
        print(table(json.loads(RESULTS.read_text())))
        return 0
    saved: dict = json.loads(RESULTS.read_text()) if RESULTS.exists() else {"recipes": {}}  # other recipes' last runs stay
    saved["machine"] = machine()
    for name in args.names:
        runs = []
        for seed in seed_range(args.seeds):
            got = run_one(name, seed)
            print(f"  {name} seed {seed}: {'pass' if got['ok'] else 'FAIL ' + got.get('error', '')} ({got['seconds']} s)", flush=True)
            runs.append(got)
        saved["recipes"][name] = runs
    RESULTS.write_text(json.dumps(saved, indent=1) + "\n")
    print(f"\n{saved['machine']}\n")
    print(table(saved))
    return 0


if __name__ == "__main__":
    sys.exit(main())
