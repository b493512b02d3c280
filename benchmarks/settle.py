"""How the settle under gravity scales with the load: the step law behind the coral's slow settle.

    python benchmarks/settle.py                    # recipes/coral.yaml, loads 1, 10 and 100
    python benchmarks/settle.py --loads 1,10       # only these
    python benchmarks/settle.py --recipe recipes/annulus-dress.yaml

The recipe's surface is grown once with the settle off (``embed.settle:
off``). From that sheet the settle is run at each load k, with gravity and
hinge both k times the recipe's (the same minimum as springs k times
softer) and the residual tolerance relaxed (a stretched sheet does not meet
it); the settle's own test (``settle_rtol`` over ``settle_window``) is the
recipe's. A straight step in the curved valley of nearly isometric motions
reaches about ``(g A L^4 / w)^(1/3)`` (benchmarks/README.md, "embed"), so
the iterations should fall as ``k^(-1/3)``: the table gives each load's
iterations, seconds and final residual, and the exponent fitted between the
first load and each other one.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from dataclasses import replace
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(Path(__file__).resolve().parent))

from _common import machine, revision  # noqa: E402


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--recipe", default=str(ROOT / "recipes" / "coral.yaml"))
    ap.add_argument("--loads", default="1,10,100", help="comma-separated multiples of the recipe's gravity and hinge")
    args = ap.parse_args(argv)

    from fabkit.embedding import driver
    from fabkit.recipe import load_recipe
    from fabkit.stages import embed as embed_stage
    from fabkit.surfaces import generate

    loads = [float(v) for v in args.loads.split(",")]
    recipe = load_recipe(args.recipe)
    options = embed_stage.options_from_params(embed_stage.params(recipe))
    if not options.gravity:
        print(f"{args.recipe}: embed.gravity is 0: nothing settles under a load", file=sys.stderr)
        return 2
    mesh = generate(recipe.surface)
    print(f"machine: {machine()}")
    print(f"{revision()}, {Path(args.recipe).name}: {mesh.n_vertices} vertices, gravity {options.gravity:g}, hinge {options.hinge:g}")
    t = time.monotonic()
    grown = driver.embed(mesh, replace(options, settle="off"))
    print(f"grown (settle off): {time.monotonic() - t:.1f} s, {grown.info['iterations']} iterations")
    print(f"{'load':>6} {'iterations':>11} {'seconds':>9} {'rms':>10} {'stop':>10} {'exponent':>9}")
    first = None
    for k in loads:
        settle = replace(options, settle="on", gravity=options.gravity * k, hinge=options.hinge * k, rms=0.05, max=0.5)
        t = time.monotonic()
        emb = driver.embed(mesh, settle, start_positions=grown.positions)
        seconds = time.monotonic() - t
        its = int(emb.info["iterations"])
        exponent = ""
        if first is None:
            first = (k, its)
        elif k != first[0] and its > 0:
            exponent = f"{math.log(its / first[1]) / math.log(k / first[0]):+.2f}"
        print(f"{k:>6g} {its:>11d} {seconds:>9.1f} {emb.info['residual_rms']:>10.2e} {emb.info['stop_reason']:>10} {exponent:>9}", flush=True)
    print("(exponent: log of the iterations' ratio over log of the loads' ratio, against the first load; the step law says -0.33)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
