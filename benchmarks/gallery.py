"""Build the gallery and record it in prints/README.md.

    python benchmarks/gallery.py                  # build every recipe, slice, write the table
    python benchmarks/gallery.py disk-r1 strip    # only these recipes
    python benchmarks/gallery.py --table-only     # rewrite the table from the last builds

For each recipe: build it (the cache makes a rebuild cheap), copy a small
render of the print to docs/gallery/NAME.png and write one row of the table
between the gallery markers in prints/README.md: faces, build time from an
empty cache (the sum of the stages' own seconds, as the cache recorded them),
print size, the verdict, and what PrusaSlicer makes of the print three ways,
from the last run of ``python benchmarks/supports.py`` (benchmarks/supports.json):
with fabkit's supports, bare, and bare with the slicer's own supports. A recipe
that run has not measured is sliced by validate instead
(``--set validate.slicer=prusaslicer``, which reruns only that stage).
"""

from __future__ import annotations

import argparse
import io
import json
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(Path(__file__).resolve().parent))

from _common import machine  # noqa: E402

BEGIN, END = "<!-- gallery:begin -->", "<!-- gallery:end -->"
THUMB_PX = 360


def stage_seconds(recipe_path: Path, cache_dir: Path) -> dict[str, float]:
    """Each stage's own run time, as recorded in the cache when it ran."""
    from fabkit.recipe import load_recipe
    from fabkit.runner import Cache, plan

    cache = Cache(cache_dir)
    out = {}
    for p in plan(load_recipe(recipe_path), cache):
        meta = cache.meta(p.name, p.key) if p.key else None
        if meta is not None:
            out[p.name] = float(meta.get("seconds", 0.0))
    return out


def thumbnail(png: Path, dest: Path) -> None:
    """A small copy of a render, so the committed gallery stays light."""
    from PIL import Image  # pyvista's own dependency

    img = Image.open(png).convert("RGB")
    img.thumbnail((THUMB_PX, THUMB_PX))
    buf = io.BytesIO()
    img.save(buf, format="PNG", optimize=True)
    dest.parent.mkdir(parents=True, exist_ok=True)
    dest.write_bytes(buf.getvalue())


def hours(seconds) -> str:
    if seconds is None:
        return "n/a"
    m = int(round(float(seconds) / 60))
    return f"{m // 60} h {m % 60:02d} min" if m >= 60 else f"{m} min"


SUPPORTS = ROOT / "benchmarks" / "supports.json"


def _sliced(f: dict | None) -> str:
    """One PrusaSlicer result of benchmarks/supports.json as a table cell."""
    if not f:
        return "not sliced"
    if not f.get("ok"):
        return str(f.get("error", "failed"))
    return f"{hours(f['time_s'])}, {f['filament_mm'] / 1000:.1f} m"


def row(name: str, prints: Path, seconds: dict[str, float], measured: dict | None = None) -> str:
    report = json.loads((prints / name / "report.json").read_text())
    checks = {c["name"]: c for c in report["checks"]}
    slicer = checks.get("slicer", {})
    ext = report["print"]["extents_mm"]
    # a slicer that ran out of time says nothing about the print: it is reported as such, not as a failed check
    timed_out = "longer than" in str(slicer.get("slicer", {}).get("error", ""))
    checks_run = [c for c in report["checks"] if not (c["name"] == "slicer" and timed_out)]
    warn = [c["name"] for c in checks_run if c["status"] == "warn"]
    fail = [c["name"] for c in checks_run if c["status"] == "fail"]
    verdict = "fail: " + ", ".join(fail) if fail else ("pass" + (f" (warn: {', '.join(warn)})" if warn else ""))
    total = sum(seconds.values())
    embed = seconds.get("embed", 0.0)
    if measured:
        sliced = " | ".join(_sliced(measured.get(v)) for v in ("fabkit", "bare", "slicer"))
    else:
        sliced = f"{_slicer_cell(slicer, timed_out)} | not sliced | not sliced"
    return (
        f"| ![{name}](../docs/gallery/{name}.png) | `{name}` | {report['surface']['faces']:,} | {report['print']['faces']:,} "
        f"| {total:.0f} s ({embed:.{0 if embed >= 1 else 1}f} s embed) | {ext[0]:.0f} × {ext[1]:.0f} × {ext[2]:.0f} mm "
        f"| {sliced} | {verdict} |"
    )


def _slicer_cell(slicer: dict, timed_out: bool) -> str:
    if not slicer or slicer.get("status") == "not checked":
        return "not sliced"
    if timed_out:
        return "did not finish in " + slicer["slicer"]["error"].split("longer than ")[-1]
    return hours(slicer.get("value"))


def write_table(rows: list[str], readme: Path, header: str) -> None:
    text = readme.read_text()
    table = "\n".join(
        [
            BEGIN,
            "",
            header,
            "",
            "| print | recipe | surface faces | print faces | build (empty cache) | size "
            "| PrusaSlicer: with fabkit's supports | bare | bare, slicer's supports | checks |",
            "|---|---|---|---|---|---|---|---|---|---|",
            *rows,
            "",
            END,
        ]
    )
    if BEGIN in text and END in text:
        text = text[: text.index(BEGIN)] + table + text[text.index(END) + len(END) :]
    else:
        text = text.rstrip("\n") + "\n\n## The gallery\n\n" + table + "\n"
    readme.write_text(text)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("names", nargs="*", help="recipe names (default: every recipe in recipes/)")
    ap.add_argument("--table-only", action="store_true", help="do not build; tabulate the last builds")
    ap.add_argument("-j", "--jobs", type=int, default=2, help="recipes built at once (default 2)")
    args = ap.parse_args(argv)

    from fabkit.runner import build_many

    from fabkit.recipe import load_recipe

    # the print gallery: recipes that make a print (paper and crochet have their own section in prints/README.md)
    recipes = [r for r in sorted((ROOT / "recipes").glob("*.yaml")) if "print" in load_recipe(r).make]
    printing = len(recipes)
    if args.names:
        recipes = [r for r in recipes if r.stem in args.names]
    cache, prints = ROOT / ".fabkit-cache", ROOT / "prints"
    measured = json.loads(SUPPORTS.read_text()).get("prints", {}) if SUPPORTS.exists() else {}
    if not args.table_only:
        # the default build, then the prints that built and supports.py has not measured sliced (only validate reruns)
        todo = recipes
        for overrides in ([], ["validate.slicer=prusaslicer"]):
            if overrides:
                todo = [r for r in todo if r.stem not in measured]
            if not todo:
                break
            print(f"== building {len(todo)} recipes{' with the slicer' if overrides else ''}, {args.jobs} at a time", flush=True)
            results = build_many([str(r) for r in todo], args.jobs, overrides=overrides, cache_dir=cache, prints_dir=prints)
            for r, result in zip(todo, results):
                print(f"{r.stem}: {'ok' if result.ok else 'FAILED: ' + str(result.error)}", flush=True)
            todo = [r for r, result in zip(todo, results) if result.ok]
    rows = []
    for r in recipes:
        if not (prints / r.stem / "report.json").exists():
            print(f"{r.stem}: no report (the build failed before validate)")
            continue
        png = prints / r.stem / "print.png"
        if png.exists():
            thumbnail(png, ROOT / "docs" / "gallery" / f"{r.stem}.png")
        line = row(r.stem, prints, stage_seconds(r, cache), measured.get(r.stem))
        print(line, flush=True)
        rows.append(line)
    total = printing
    which = "" if len(rows) == total else f" (this table holds {len(rows)} of {total} recipes)"
    sliced = ""
    if measured:
        saved = json.loads(SUPPORTS.read_text())
        sliced = (
            f" The three PrusaSlicer columns (estimated time, filament) are from `python benchmarks/supports.py`: "
            f"PrusaSlicer {saved.get('prusaslicer', '?')} with its own default profile (0.3 mm layers), "
            "the print with fabkit's supports, the same recipe with `support.supports: none`, and that bare print with "
            "`--support-material --support-material-auto`."
        )
    write_table(rows, prints / "README.md", f"Built by `python benchmarks/gallery.py` on {machine()}{which}.{sliced}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
