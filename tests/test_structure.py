"""The package's shape: no import cycle (function-local and type-checking imports included) and small folders.

Read from the source with :mod:`ast`, so an import inside a function counts
as much as one at the top: a cycle there still ties two modules together.
"""

from __future__ import annotations

from codegraph import PACKAGE, cycles, import_graph, modules

#: the most modules a package folder holds directly (``__init__.py`` included)
MAX_MODULES = 12


def test_no_import_cycle():
    graph = import_graph(modules())
    found = cycles(graph)
    assert not found, "import cycles: " + "; ".join(" <-> ".join(c) for c in found)


def test_the_cycle_finder_finds_a_cycle_and_a_function_local_import():
    graph = {"fabkit.a": {"fabkit.b"}, "fabkit.b": {"fabkit.c"}, "fabkit.c": {"fabkit.a"}, "fabkit.d": {"fabkit.a"}}
    assert cycles(graph) == [["fabkit.a", "fabkit.b", "fabkit.c"]]
    # the graph counts an import inside a function
    graph = import_graph(modules())
    assert "fabkit.report.validate" in graph["fabkit.stages.validate"]  # imported inside run()


def test_no_folder_holds_more_than_12_modules():
    crowded = {}
    for folder in [PACKAGE, *(p for p in PACKAGE.rglob("*") if p.is_dir() and p.name != "__pycache__")]:
        n = len(list(folder.glob("*.py")))
        if n > MAX_MODULES:
            crowded[str(folder.relative_to(PACKAGE.parent))] = n
    assert not crowded, f"folders with more than {MAX_MODULES} modules: {crowded}"
