"""Build the gallery and record it in prints/README.md.

    python benchmarks/gallery.py                  # build every recipe, slice, write the table
    python benchmarks/gallery.py disk-r1 strip    # only these recipes' rows (the table keeps the others)
    python benchmarks/gallery.py --table-only     # rewrite the table from the last builds

For each recipe: build it (the cache makes a rebuild cheap), slice the print
with PrusaSlicer as ``benchmarks/estimate.py`` does (validate's own slicing,
its default settings at the printer's 0.2 mm layers, up to ``--timeout``
seconds; kept in its cache with the STL's sha256, so an unchanged print is
not sliced again), copy a small render of the print to docs/gallery/NAME.png
and write one row of the table between the gallery markers in
prints/README.md: faces, build time from an empty cache (the sum of the
stages' own seconds, as the cache recorded them), print size, fabkit's
print-time estimate and PrusaSlicer's, both for 0.2 mm layers, what
PrusaSlicer makes of the print three ways, from the last run of
``python benchmarks/supports.py`` (benchmarks/supports.json, its own default
profile): with fabkit's supports, bare, and bare with the slicer's own
supports ("not sliced" for a recipe that run has not measured), and the
verdict of the checks. fabkit's estimate is worked out again from the
published STL with the code as it is (what the material check gives on a
build), so ``--table-only`` shows a change to the estimate without a rebuild.
"""

from __future__ import annotations

import argparse
import io
import json
import re
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(Path(__file__).resolve().parent))

from _common import machine  # noqa: E402

BEGIN, END = "<!-- gallery:begin -->", "<!-- gallery:end -->"
THUMB_PX = 360


def stage_seconds(recipe_path: Path, cache_dir: Path, prints_dir: Path | None = None) -> dict[str, float]:
    """Each stage's own run time, as recorded in the cache when it ran.

    The stages' keys are those of the build that published ``prints_dir/NAME``
    (its ``.fabkit-build.json``) where there is one, so the times are of the
    print in the table even when the code has changed since.
    """
    from fabkit.recipe import load_recipe
    from fabkit.pipeline.cache import Cache
    from fabkit.pipeline.engine import plan
    from fabkit.pipeline.runner import stages_to_build

    cache = Cache(cache_dir)
    record = (prints_dir / recipe_path.stem / ".fabkit-build.json") if prints_dir is not None else None
    built = json.loads(record.read_text()).get("keys", {}) if record is not None and record.exists() else {}
    out = {}
    recipe = load_recipe(recipe_path)
    for p in plan(recipe, cache, stages_to_build(recipe)):
        key = built.get(p.name, p.key)
        meta = cache.meta(p.name, key) if key else None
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
    warn = [c["name"] for c in report["checks"] if c["status"] == "warn"]
    fail = [c["name"] for c in report["checks"] if c["status"] == "fail"]
    verdict = "fail: " + ", ".join(fail) if fail else ("pass" + (f" (warn: {', '.join(warn)})" if warn else ""))
    total = sum(seconds.values())
    embed = seconds.get("embed", 0.0)
    # supports.py's three ways (its own profile); PrusaSlicer at 0.2 mm is the column beside fabkit's estimate
    sliced = " | ".join(_sliced((measured or {}).get(v)) for v in ("fabkit", "bare", "slicer"))
    return (
        f"| ![{name}](../docs/gallery/{name}.png) | `{name}` | {report['surface']['faces']:,} | {report['print']['faces']:,} "
        f"| {total:.0f} s ({embed:.{0 if embed >= 1 else 1}f} s embed) | {ext[0]:.0f} × {ext[1]:.0f} × {ext[2]:.0f} mm "
        f"| {hours(_estimate_s(name, prints, checks))} | {_slicer_cell(name, prints, slicer)} | {sliced} | {verdict} |"
    )


def _estimate_s(name: str, prints: Path, checks: dict) -> float | None:
    """fabkit's estimate for this STL with the current code (benchmarks/estimate.py), else the report's material check."""
    if (prints / name / f"{name}.stl").exists() and prints == ROOT / "prints":
        from estimate import gallery_estimate_s

        return gallery_estimate_s(name)
    return (checks.get("material") or {}).get("estimate", {}).get("time_s")


def _slicer_cell(name: str, prints: Path, slicer: dict) -> str:
    """PrusaSlicer's time for this STL: benchmarks/estimate.py's slicing, else the report's slicer check."""
    import hashlib

    cache = ROOT / ".fabkit-cache" / "estimate" / f"{name}.json"
    stl = prints / name / f"{name}.stl"
    if cache.exists() and stl.exists():
        kept = json.loads(cache.read_text())
        if kept.get("sha256") == hashlib.sha256(stl.read_bytes()).hexdigest():
            if kept.get("ok") and kept.get("time_s") is not None:
                return hours(kept["time_s"])
            if kept.get("timed_out"):
                return f"did not finish in {kept['timeout_s']:.0f} s"
    if slicer.get("status") in ("pass", "warn") and slicer.get("value") is not None:
        return hours(slicer["value"])
    return "not sliced"


def table_rows(readme: Path) -> dict[str, str]:
    """The gallery table's rows in ``readme``, by recipe name, in their order."""
    text = readme.read_text() if readme.exists() else ""
    if BEGIN not in text or END not in text:
        return {}
    out = {}
    for line in text[text.index(BEGIN) : text.index(END)].splitlines():
        m = re.match(r"\| !\[([^\]]+)\]", line)
        if m:
            out[m.group(1)] = line
    return out


def merge_rows(before: dict[str, str], fresh: dict[str, str]) -> list[str]:
    """The table's rows with ``fresh`` ones in place of the rows they replace, new recipes last."""
    return [fresh.get(name, line) for name, line in before.items()] + [line for name, line in fresh.items() if name not in before]


def write_table(rows: list[str], readme: Path, header: str) -> None:
    text = readme.read_text()
    table = "\n".join(
        [
            BEGIN,
            "",
            header,
            "",
            "| print | recipe | surface faces | print faces | build (empty cache) | size "
            "| fabkit's time estimate (0.2 mm layers) | PrusaSlicer's (0.2 mm layers) "
            "| PrusaSlicer: with fabkit's supports | bare | bare, slicer's supports | checks |",
            "|---|---|---|---|---|---|---|---|---|---|---|---|",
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
    ap.add_argument("--timeout", type=float, default=1800.0, help="seconds PrusaSlicer may take per print (default 1800)")
    args = ap.parse_args(argv)

    from fabkit.pipeline.runner import build_many

    from fabkit.recipe import load_recipe

    # the print gallery: recipes that make a print (paper and crochet have their own section in prints/README.md)
    recipes = [r for r in sorted((ROOT / "recipes").glob("*.yaml")) if "print" in load_recipe(r).make]
    printing = len(recipes)
    if args.names:
        recipes = [r for r in recipes if r.stem in args.names]
    cache, prints = ROOT / ".fabkit-cache", ROOT / "prints"
    measured = json.loads(SUPPORTS.read_text()).get("prints", {}) if SUPPORTS.exists() else {}
    if not args.table_only:
        print(f"== building {len(recipes)} recipes, {args.jobs} at a time", flush=True)
        results = build_many([str(r) for r in recipes], args.jobs, cache_dir=cache, prints_dir=prints)
        for r, result in zip(recipes, results):
            print(f"{r.stem}: {'ok' if result.ok else 'FAILED: ' + str(result.error)}", flush=True)
        from estimate import slice_gallery_print

        for r in recipes:
            if (prints / r.stem / f"{r.stem}.stl").exists():
                res = slice_gallery_print(r.stem, args.timeout)
                print(f"{r.stem}: PrusaSlicer {hours(res.get('time_s')) if res.get('ok') else res.get('error')}", flush=True)
    fresh: dict[str, str] = {}
    for r in recipes:
        if not (prints / r.stem / "report.json").exists():
            print(f"{r.stem}: no report (the build failed before validate)")
            continue
        png = prints / r.stem / "print.png"
        if png.exists():
            thumbnail(png, ROOT / "docs" / "gallery" / f"{r.stem}.png")
        fresh[r.stem] = row(r.stem, prints, stage_seconds(r, cache, prints), measured.get(r.stem))
        print(fresh[r.stem], flush=True)
    rows = list(fresh.values())
    total = printing
    kept = ""
    if args.names:
        # only these recipes were asked for: the other rows stay as the last run left them
        before = table_rows(prints / "README.md")
        if before:
            rows = merge_rows(before, fresh)
            kept = f"; rows {', '.join(fresh)} now, the others from an earlier run"
    which = ("" if len(rows) == total else f" (this table holds {len(rows)} of {total} recipes)") + kept
    sliced = ""
    if measured:
        saved = json.loads(SUPPORTS.read_text())
        sliced = (
            f" The three PrusaSlicer columns after the two time estimates (estimated time, filament) are from "
            "`python benchmarks/supports.py`: "
            f"PrusaSlicer {saved.get('prusaslicer', '?')} with its own default profile (0.3 mm layers), "
            "the print with fabkit's supports, the same recipe with `support.supports: none`, and that bare print with "
            "`--support-material --support-material-auto`."
        )
    if args.table_only:
        import time

        built = [(prints / r.stem / "report.json").stat().st_mtime for r in recipes if (prints / r.stem / "report.json").exists()]
        span = " to ".join(dict.fromkeys(time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime(t)) for t in (min(built), max(built)))) if built else "n/a"
        header = f"Tabulated by `python benchmarks/gallery.py --table-only` on {machine()}{which}, from the prints built {span}."
    else:
        header = f"Built by `python benchmarks/gallery.py` on {machine()}{which}."
    write_table(rows, prints / "README.md", header + sliced)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
