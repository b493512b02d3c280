"""Stage modules import only numpy and pydantic (and light fabkit modules) at top level, so an up-to-date build starts fast."""

import subprocess
import sys

import pytest

from fabkit.stages import STAGE_NAMES

HEAVY = ("scipy", "matplotlib", "trimesh", "manifold3d", "pyvista", "vtk", "fast_simplification")


@pytest.mark.parametrize("name", STAGE_NAMES)
def test_importing_a_stage_loads_no_heavy_library(name):
    code = (
        f"import sys, fabkit.stages.{name}, fabkit.recipe; fabkit.recipe.recipe_model(); "
        f"print(' '.join(m for m in {HEAVY!r} if m in sys.modules))"
    )
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, encoding="utf-8", errors="replace")
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip() == "", f"fabkit.stages.{name} imports at top level: {proc.stdout.strip()}"
