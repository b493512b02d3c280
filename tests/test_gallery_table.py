"""benchmarks/gallery.py NAME rebuilds some rows of prints/README.md's table and keeps the others."""

from __future__ import annotations

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "benchmarks"))

import gallery  # noqa: E402


def _readme(tmp_path: Path, rows: list[str]) -> Path:
    path = tmp_path / "README.md"
    path.write_text("# prints\n")
    gallery.write_table(rows, path, "header")
    return path


def test_table_rows_reads_back_what_write_table_wrote(tmp_path):
    rows = ["| ![disk-r1](a.png) | `disk-r1` | 1 |", "| ![strip](b.png) | `strip` | 2 |"]
    assert gallery.table_rows(_readme(tmp_path, rows)) == {"disk-r1": rows[0], "strip": rows[1]}


def test_table_rows_without_a_table_is_empty(tmp_path):
    path = tmp_path / "README.md"
    path.write_text("# prints\n\nno table yet\n")
    assert gallery.table_rows(path) == {}


def test_merge_replaces_named_rows_in_place_and_appends_new_ones():
    before = {"a": "| ![a] old |", "b": "| ![b] old |", "c": "| ![c] old |"}
    fresh = {"b": "| ![b] new |", "d": "| ![d] new |"}
    assert gallery.merge_rows(before, fresh) == ["| ![a] old |", "| ![b] new |", "| ![c] old |", "| ![d] new |"]
