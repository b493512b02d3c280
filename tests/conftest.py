import os
from pathlib import Path

import pytest
from hypothesis import settings

os.environ.setdefault("PYVISTA_OFF_SCREEN", "true")

# Property tests draw the same examples on every run (a test run is as
# deterministic as a build); HYPOTHESIS_PROFILE=explore draws new ones.
settings.register_profile("default", derandomize=True, database=None)
settings.register_profile("explore", derandomize=False)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "default"))

REPO = Path(__file__).resolve().parent.parent


@pytest.fixture
def repo_root() -> Path:
    return REPO


TINY_PSEUDOSPHERE = """\
name: tiny
surface: {kind: pseudosphere, y_min: 0.8, y_max: 2.5, edge_length: 0.15}
embed: {seed: 0}
thicken: {size_mm: 40, thickness_mm: 1.6}
simplify: {max_faces: 20000}
support: {base: plate}
validate: {renders: false}
"""


@pytest.fixture
def tiny_recipe(tmp_path) -> Path:
    """A pseudosphere small enough to build end to end in seconds."""
    path = tmp_path / "tiny.yaml"
    path.write_text(TINY_PSEUDOSPHERE)
    return path


def pytest_collection_modifyitems(config, items):
    """The fast tests run first, then those marked slow (real builds, slicing): a plain ``pytest`` fails early."""
    items.sort(key=lambda item: item.get_closest_marker("slow") is not None)
