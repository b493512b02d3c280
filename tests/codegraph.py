"""fabkit's modules as source: the import graph (function-local imports included) and each stage's code.

Read with :mod:`ast` and :mod:`tokenize`, nothing of fabkit is imported.
``tests/test_structure.py`` checks the graph for cycles;
``tests/test_stage_versions.py`` holds each stage's code against
``tests/stage_code.json``, so that a stage whose code changes without a new
``VERSION`` fails a test instead of serving a stale cache as current.

After a change that leaves every stage's output as it was (a move, a
rename, a refactor), or after bumping the VERSION of the stages whose output
it changes, record the code anew::

    python tests/codegraph.py --update
"""

from __future__ import annotations

import ast
import hashlib
import io
import json
import re
import sys
import tokenize
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
PACKAGE = ROOT / "fabkit"
RECORD = Path(__file__).resolve().parent / "stage_code.json"

#: modules whose edits cannot change a stage's artifact: the package's face (its version string),
#: progress reporting and the error classes (a failed stage caches nothing)
NOT_STAGE_CODE = ("fabkit", "fabkit.progress", "fabkit.errors")

#: packages that load their modules by name (``importlib.import_module``): the surface kinds
LOADS_BY_NAME = ("fabkit.surfaces",)


def modules(package: Path = PACKAGE) -> dict[str, Path]:
    """Dotted module name -> its file, for every module of the package."""
    out = {}
    for path in package.rglob("*.py"):
        parts = list(path.relative_to(package.parent).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        out[".".join(parts)] = path
    return out


def import_graph(mods: dict[str, Path]) -> dict[str, set[str]]:
    """Module -> the package's modules it imports anywhere in its body; ``from P import x`` names P.x when that is a module."""

    def known(name: str) -> str | None:
        while name and name not in mods:
            name = name.rpartition(".")[0]
        return name or None

    top = next(iter(mods)).split(".")[0] if mods else "fabkit"
    graph: dict[str, set[str]] = {m: set() for m in mods}
    for mod, path in mods.items():
        package = mod if path.name == "__init__.py" else mod.rpartition(".")[0]
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            targets: list[str] = []
            if isinstance(node, ast.Import):
                targets = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom):
                base = node.module or ""
                if node.level:
                    up = package.split(".")[: len(package.split(".")) - (node.level - 1)]
                    base = ".".join(up + ([node.module] if node.module else []))
                targets = [f"{base}.{a.name}" if f"{base}.{a.name}" in mods else base for a in node.names]
            for t in targets:
                if t.split(".")[0] == top and (found := known(t)) and found != mod:
                    graph[mod].add(found)
    return graph


def cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components of more than one module (Tarjan's algorithm, iterative)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    found = []
    for root in sorted(graph):
        if root in index:
            continue
        work = [(root, iter(sorted(graph[root])))]
        index[root] = low[root] = len(index)
        stack.append(root)
        on_stack.add(root)
        while work:
            node, children = work[-1]
            child = next(children, None)
            if child is not None:
                if child not in index:
                    index[child] = low[child] = len(index)
                    stack.append(child)
                    on_stack.add(child)
                    work.append((child, iter(sorted(graph[child]))))
                elif child in on_stack:
                    low[node] = min(low[node], index[child])
                continue
            work.pop()
            if work:
                low[work[-1][0]] = min(low[work[-1][0]], low[node])
            if low[node] == index[node]:
                comp = []
                while True:
                    top = stack.pop()
                    on_stack.discard(top)
                    comp.append(top)
                    if top == node:
                        break
                if len(comp) > 1:
                    found.append(sorted(comp))
    return found


def code_text(source: str) -> str:
    """The source without its comments, docstrings, blank lines and trailing spaces: what runs.

    Line-based (docstrings by their lines, comments by their tokens' columns),
    so the same source gives the same text on every Python version.
    """
    tree = ast.parse(source)
    lines = source.splitlines()
    drop: set[int] = set()
    for node in ast.walk(tree):
        if not isinstance(node, (ast.Module, ast.ClassDef, ast.FunctionDef, ast.AsyncFunctionDef)) or not node.body:
            continue
        first = node.body[0]
        if not (isinstance(first, ast.Expr) and isinstance(first.value, ast.Constant) and isinstance(first.value.value, str)):
            continue
        if isinstance(node, ast.Module) or first.lineno > node.lineno:  # a docstring on lines of its own
            drop.update(range(first.lineno, (first.end_lineno or first.lineno) + 1))
    for tok in tokenize.generate_tokens(io.StringIO(source).readline):
        if tok.type == tokenize.COMMENT:
            row, col = tok.start
            lines[row - 1] = lines[row - 1][:col]
    kept = [line.rstrip() for i, line in enumerate(lines, start=1) if i not in drop]
    return "\n".join(line for line in kept if line.strip())


def code_digest(path: Path) -> str:
    return hashlib.sha256(code_text(path.read_text(encoding="utf-8")).encode()).hexdigest()[:16]


def stage_names(mods: dict[str, Path]) -> list[str]:
    """The stages' names, from the registry's source (``StageSpec("name", ...)``)."""
    return re.findall(r'StageSpec\(\s*"(\w+)"', mods["fabkit.stages"].read_text(encoding="utf-8"))


def stage_code(mods: dict[str, Path], graph: dict[str, set[str]], stage: str) -> list[str]:
    """The modules a stage's module reaches through its imports, itself included, in name order."""
    seen = {f"fabkit.stages.{stage}"}
    todo = list(seen)
    while todo:
        mod = todo.pop()
        loaded = [m for m in mods if mod in LOADS_BY_NAME and m.startswith(mod + ".")]
        for dep in [*graph[mod], *loaded]:
            if dep not in seen and dep not in NOT_STAGE_CODE:
                seen.add(dep)
                todo.append(dep)
    return sorted(seen)


def stage_version(mods: dict[str, Path], stage: str) -> int:
    found = re.search(r"^VERSION\s*=\s*(\d+)", mods[f"fabkit.stages.{stage}"].read_text(encoding="utf-8"), re.M)
    if found is None:
        raise ValueError(f"fabkit/stages/{stage}.py has no VERSION")
    return int(found.group(1))


def current(package: Path = PACKAGE) -> dict:
    """``{"modules": {module: digest}, "stages": {stage: {"version", "modules"}}}`` of the code as it is."""
    mods = modules(package)
    graph = import_graph(mods)
    stages = {s: {"version": stage_version(mods, s), "modules": stage_code(mods, graph, s)} for s in stage_names(mods)}
    used = sorted({m for s in stages.values() for m in s["modules"]})
    return {"modules": {m: code_digest(mods[m]) for m in used}, "stages": stages}


def stale(recorded: dict, now: dict) -> dict[str, list[str]]:
    """Stage -> the modules of its code changed, added or dropped since the record, for stages whose VERSION is the recorded one."""
    out = {}
    for stage, entry in now["stages"].items():
        old = recorded.get("stages", {}).get(stage)
        if old is None or old.get("version") != entry["version"]:
            continue
        mods = set(entry["modules"]) | set(old.get("modules", []))
        changed = sorted(m for m in mods if now["modules"].get(m) != recorded.get("modules", {}).get(m))
        if changed:
            out[stage] = changed
    return out


if __name__ == "__main__":
    if sys.argv[1:] != ["--update"]:
        sys.exit(f"usage: python {Path(__file__).name} --update   (records every stage's code and VERSION in {RECORD.name})")
    RECORD.write_text(json.dumps(current(), indent=1, sort_keys=True) + "\n")
    print(f"recorded {RECORD}")
