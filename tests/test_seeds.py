"""Any seed works: the gallery's disk of radius 3 with other seeds than its own embeds without crossing and holds its wall.

benchmarks/seeds.py builds seeds 0 to 9 of four recipes; this covers a
sample of them at the recipe's own resolution (a seed's embedding is only
the same at the same mesh).
"""

from __future__ import annotations

from pathlib import Path

import pytest

from fabkit.artifact import load

pytestmark = pytest.mark.slow

REPO = Path(__file__).resolve().parent.parent


@pytest.mark.parametrize("seed", [3, 7])
def test_disk_r3_with_another_seed_passes_check_and_thicken(seed, tmp_path):
    from fabkit.pipeline.runner import build

    cache = tmp_path / "cache"
    result = build(
        REPO / "recipes" / "disk-r3.yaml",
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
    wall = thicken["thickness_mm"]
    assert check["min_clearance_mm"] is None or check["min_clearance_mm"] >= wall
