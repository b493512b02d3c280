"""Other programs' output is decoded tolerantly everywhere (admesh prints bytes past the STL header).

A strict decode of PrusaSlicer's or admesh's output raises UnicodeDecodeError
depending on what memory held; every call in fabkit/, tests/ and benchmarks/
that captures a program's output as text must say ``errors=``.
"""

from __future__ import annotations

import ast
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
SOURCES = sorted(p for d in ("fabkit", "tests", "benchmarks") for p in (REPO / d).rglob("*.py"))
RUNNERS = {"run", "Popen", "check_output", "check_call", "call"}


def _keywords(call: ast.Call) -> dict[str, ast.expr]:
    return {k.arg: k.value for k in call.keywords if k.arg}


def strict_decodes(tree: ast.AST) -> list[tuple[int, str]]:
    """(line, why) of each subprocess call that decodes text without ``errors=``, and each bare ``.decode()`` of a captured stream."""
    found = []
    for node in ast.walk(tree):
        if not isinstance(node, ast.Call) or not isinstance(node.func, ast.Attribute):
            continue
        f = node.func
        kw = _keywords(node)
        if isinstance(f.value, ast.Name) and f.value.id == "subprocess" and f.attr in RUNNERS:
            text = any(k in kw for k in ("text", "universal_newlines", "encoding"))
            if text and "errors" not in kw:
                found.append((node.lineno, f"subprocess.{f.attr} decodes its output strictly"))
        elif f.attr == "decode" and isinstance(f.value, ast.Attribute) and f.value.attr in ("stdout", "stderr", "output"):
            if len(node.args) < 2 and "errors" not in kw:
                found.append((node.lineno, f".{f.value.attr}.decode() without errors="))
    return found


def test_the_scan_finds_a_strict_decode():
    bad = ast.parse("import subprocess\nsubprocess.run(['admesh', 'x.stl'], capture_output=True, text=True)\np.stdout.decode()\n")
    good = ast.parse("import subprocess\nsubprocess.run(['admesh'], capture_output=True, text=True, errors='replace')\np.stdout.decode('utf-8', 'replace')\n")
    assert [line for line, _ in strict_decodes(bad)] == [2, 3]
    assert strict_decodes(good) == []


def test_no_strict_decode_of_a_program_output():
    found = [
        f"{path.relative_to(REPO)}:{line}: {why}"
        for path in SOURCES
        for line, why in strict_decodes(ast.parse(path.read_text(encoding="utf-8"), filename=str(path)))
    ]
    assert len(SOURCES) > 50 and not found, found
