"""Any seed works: gallery recipes with other seeds than their own embed without crossing and hold their wall.

benchmarks/seeds.py builds seeds 0 to 9 of four recipes; this covers a
sample of them at the recipes' own resolution (a seed's embedding is only
the same at the same mesh): two of the radius-3 disk, and the two seeds of
soccer-hyperbolic and tiling-237 that came closest to failing, or failed,
before the barrier repulsion (soccer 4: 2.81 mm apart against its 3.20 mm
embossed wall, then a ridge that folded through itself; tiling 5: 1.93 mm
against 2.80).
"""

from __future__ import annotations

from pathlib import Path

import pytest

from fabkit.artifact import load

pytestmark = pytest.mark.slow

REPO = Path(__file__).resolve().parent.parent


@pytest.mark.parametrize("name, seed", [("disk-r3", 3), ("disk-r3", 7), ("soccer-hyperbolic", 4), ("tiling-237", 5)])
def test_another_seed_passes_check_and_thicken(name, seed, tmp_path):
    from fabkit.pipeline.runner import build

    cache = tmp_path / "cache"
    result = build(
        REPO / "recipes" / f"{name}.yaml",
        overrides=[f"embed.seed={seed}"],
        until="thicken",
        cache_dir=cache,
        prints_dir=tmp_path / "prints",
    )
    assert result.exit_code == 0, result.error
    stages = {s.name: s for s in result.stages}
    check = load(cache / "check" / f"{stages['check'].key}.art").info
    assert check["intersecting_faces"] == 0
    thicken = load(cache / "thicken" / f"{stages['thicken'].key}.art").info
    # the wall with its ridges: on both faces, two walls can meet ridge to ridge
    wall = thicken["thickness_mm"] + min(thicken.get("emboss_sides", 0), 2) * (thicken.get("emboss_height_mm") or 0.0)
    assert check["min_clearance_mm"] is None or check["min_clearance_mm"] >= wall
