"""fabkit's print-time estimate against PrusaSlicer's, print by print, and the fit of its constants.

    python benchmarks/estimate.py                 # every gallery print built in prints/
    python benchmarks/estimate.py disk-r1 strip   # only these
    python benchmarks/estimate.py --fit           # also fit MOTION_FACTOR, REGION_S, LAYER_S, and leave one out

For each print built in prints/NAME/ (``fabkit build recipes/NAME.yaml``):
the layer table the island check slices (regions, area, loop lengths per
layer), fabkit's estimate from it (:func:`fabkit.report.checks.material.estimate_print`)
and PrusaSlicer 2.5's own G-code estimate at the same layer height, the
printer profile's (0.2 mm for fdm), as the validate stage slices it
(:func:`fabkit.report.checks.material.slice_with_prusaslicer`, PrusaSlicer's
defaults otherwise). PrusaSlicer's figures are kept in
``.fabkit-cache/estimate/NAME.json`` with the STL's sha256, so a print is
sliced again only when it changed (``--timeout`` seconds at most each; the
largest prints take 10-15 minutes on 2 cores).

``--fit`` finds the three constants that make the log of fabkit's time over
PrusaSlicer's smallest in the least-squares sense over the prints (scipy's
``least_squares``), and prints the table with them beside the table with
the constants in fabkit/report/checks/material.py; then it fits again without
each print in turn and gives that print's ratio, the error to expect on a
print the constants were not fitted to.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(Path(__file__).resolve().parent))

from _common import machine, revision  # noqa: E402


def layer_data(stl: Path, printer: dict):
    """The print as a PrintMesh, its layer table and its skin per layer (mm^2), as the material check makes them."""
    from fabkit.io.stl import read_stl
    from fabkit.report.checks.layers import find_islands, layer_table
    from fabkit.report.checks.material import skin_per_layer
    from fabkit.report.meshdata import PrintMesh

    V, F = read_stl(stl)[:2]
    pm = PrintMesh(V, F)
    lo, hi = pm.bounds
    rows: list = []
    _, step, _ = find_islands(pm.manifold, printer["layer_mm"], float(lo[2]), float(hi[2]), figures=rows)
    table = layer_table(rows, step / printer["layer_mm"])
    return pm, table, skin_per_layer(pm, len(table), printer["layer_mm"])


def slicer_figures(name: str, stl: Path, pm, printer: dict, material: dict, timeout_s: float) -> dict:
    """PrusaSlicer's figures for this STL at the printer's layer height, from the cache or by slicing."""
    from fabkit.report.checks.material import slice_with_prusaslicer

    digest = hashlib.sha256(stl.read_bytes()).hexdigest()
    cache = ROOT / ".fabkit-cache" / "estimate" / f"{name}.json"
    if cache.exists():
        kept = json.loads(cache.read_text())
        if kept.get("sha256") == digest and kept.get("layer_mm") == printer["layer_mm"] and (kept.get("ok") or kept.get("timeout_s", 0) >= timeout_s):
            return kept
    t0 = time.monotonic()
    res = slice_with_prusaslicer(pm, printer, material, timeout_s=timeout_s)
    res.update(sha256=digest, layer_mm=printer["layer_mm"], slice_s=round(time.monotonic() - t0, 1), timeout_s=timeout_s)
    cache.parent.mkdir(parents=True, exist_ok=True)
    cache.write_text(json.dumps(res, indent=1, sort_keys=True) + "\n")
    return res


def slice_gallery_print(name: str, timeout_s: float = 1800.0) -> dict:
    """PrusaSlicer's figures for prints/NAME/NAME.stl at the fdm profile's layer height (cached, see :func:`slicer_figures`)."""
    from fabkit.io.stl import read_stl
    from fabkit.report.limits import resolve_material, resolve_printer
    from fabkit.report.meshdata import PrintMesh

    stl = ROOT / "prints" / name / f"{name}.stl"
    V, F = read_stl(stl)[:2]
    return slicer_figures(name, stl, PrintMesh(V, F), resolve_printer("fdm"), resolve_material("pla"), timeout_s)


def gallery_estimate_s(name: str) -> float:
    """fabkit's estimate (s) of prints/NAME/NAME.stl at the fdm profile's layer height, with the code as it is now.

    The same figure the material check gives when the print is built, but
    from the published STL, so a change to the estimate shows without a rebuild.
    """
    from fabkit.report.checks.material import layer_times
    from fabkit.report.limits import resolve_printer

    printer = resolve_printer("fdm")
    _, layers, skin = layer_data(ROOT / "prints" / name / f"{name}.stl", printer)
    return float(layer_times(layers, printer["layer_mm"], printer["nozzle_mm"], skin)["time_s"].sum())


def hours(seconds: float) -> str:
    m = int(round(seconds / 60))
    return f"{m // 60} h {m % 60:02d} min"


def table(prints: list[dict], constants, printer: dict, title: str) -> list[float]:
    """Print one row per print with these constants; returns the ratios fabkit / PrusaSlicer."""
    from fabkit.report.checks.material import layer_times

    print(f"\n{title}")
    head = (
        f"{'print':20s} {'layers':>6s} {'regions/layer':>13s} {'fabkit':>11s} {'PrusaSlicer':>11s} {'ratio':>6s} "
        f"{'filament fabkit':>15s} {'PrusaSlicer':>11s} {'slicing took':>12s}"
    )
    print(head)
    print("-" * len(head))
    ratios = []
    for p in prints:
        parts = layer_times(p["layers"], printer["layer_mm"], printer["nozzle_mm"], p["skin"], constants)
        t = float(parts["time_s"].sum())
        fil = parts["printed_mm3"] / (np.pi * 0.875**2) / 1000.0
        ratio = t / p["slicer"]["time_s"]
        ratios.append(ratio)
        print(
            f"{p['name']:20s} {len(p['layers']):6d} {p['layers'][:, 0].mean():13.0f} {hours(t):>11s} {hours(p['slicer']['time_s']):>11s} "
            f"{ratio:6.3f} {fil:13.2f} m {p['slicer'].get('filament_mm', float('nan')) / 1000:9.2f} m {p['slicer'].get('slice_s', float('nan')):10.0f} s"
        )
    r = np.asarray(ratios)
    if len(r):
        print(f"ratio: median {np.median(r):.3f}, lowest {r.min():.3f}, highest {r.max():.3f}, rms of log {np.sqrt(np.mean(np.log(r) ** 2)):.3f}")
    return ratios


def fit(prints: list[dict], printer: dict, start) -> np.ndarray:
    """The (motion factor, s per region per layer, s per layer) that fit PrusaSlicer's times best (log ratios)."""
    from scipy.optimize import least_squares

    from fabkit.report.checks.material import layer_times

    def residuals(c):
        return [
            np.log(layer_times(p["layers"], printer["layer_mm"], printer["nozzle_mm"], p["skin"], tuple(c))["time_s"].sum() / p["slicer"]["time_s"])
            for p in prints
        ]

    return least_squares(residuals, np.asarray(start, dtype=np.float64), bounds=([0.5, 0.0, 0.0], [3.0, 5.0, 20.0])).x


def leave_one_out(prints: list[dict], printer: dict, start) -> None:
    """Fit without each print in turn and print that print's ratio: how the constants do on a print they were not fitted to."""
    from fabkit.report.checks.material import layer_times

    print("\nleave one out: each print's ratio with the constants fitted on the others")
    ratios = []
    for i, p in enumerate(prints):
        c = fit(prints[:i] + prints[i + 1 :], printer, start)
        t = float(layer_times(p["layers"], printer["layer_mm"], printer["nozzle_mm"], p["skin"], tuple(c))["time_s"].sum())
        ratios.append(t / p["slicer"]["time_s"])
        print(f"{p['name']:20s} {ratios[-1]:6.3f}   (MOTION_FACTOR {c[0]:.3f}, REGION_S {c[1]:.3f} s, LAYER_S {c[2]:.3f} s)")
    r = np.asarray(ratios)
    print(f"ratio: median {np.median(r):.3f}, lowest {r.min():.3f}, highest {r.max():.3f}, rms of log {np.sqrt(np.mean(np.log(r) ** 2)):.3f}")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("names", nargs="*", help="print names (default: every gallery print built in prints/)")
    ap.add_argument("--fit", action="store_true", help="fit the three constants and print the table with them too")
    ap.add_argument("--timeout", type=float, default=1800.0, help="seconds PrusaSlicer may take per print (default 1800)")
    args = ap.parse_args(argv)

    from fabkit.recipe import load_recipe
    from fabkit.report.checks import material as CM
    from fabkit.report.limits import resolve_material, resolve_printer

    printer, material = resolve_printer("fdm"), resolve_material("pla")
    names = args.names or [r.stem for r in sorted((ROOT / "recipes").glob("*.yaml")) if "print" in load_recipe(r).make]
    print(f"{machine()}\n{revision()}; PrusaSlicer defaults at {printer['layer_mm']:.2f} mm layers (first layer too)")
    prints = []
    for name in names:
        stl = ROOT / "prints" / name / f"{name}.stl"
        if not stl.exists():
            print(f"{name}: not built (fabkit build recipes/{name}.yaml)")
            continue
        pm, layers, skin = layer_data(stl, printer)
        res = slicer_figures(name, stl, pm, printer, material, args.timeout)
        if not res.get("ok") or "time_s" not in res:
            print(f"{name}: PrusaSlicer gave no estimate ({res.get('error')})")
            continue
        prints.append({"name": name, "layers": layers, "skin": skin, "slicer": res})
    current = (CM.MOTION_FACTOR, CM.REGION_S, CM.LAYER_S)
    table(prints, current, printer, f"with fabkit's constants: MOTION_FACTOR {current[0]:g}, REGION_S {current[1]:g} s, LAYER_S {current[2]:g} s")
    if args.fit and prints:
        c = fit(prints, printer, current)
        table(prints, tuple(c), printer, f"fitted: MOTION_FACTOR {c[0]:.3f}, REGION_S {c[1]:.3f} s, LAYER_S {c[2]:.3f} s")
        if len(prints) > 3:
            leave_one_out(prints, printer, current)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
