"""Read recipe YAML (files and ``--set`` values) safely and as a user means it.

* Numbers in scientific notation are numbers: ``1e-2`` and ``2E+3`` are
  floats, as in YAML 1.2 and JSON (YAML 1.1, which PyYAML follows, wants a
  dot, ``1.0e-2``, and reads ``1e-2`` as a string).
* A document is refused, before anything is built from it, when it would
  expand to more than :data:`MAX_VALUES` values. Aliases (``*name``) repeat
  what an anchor (``&name``) names, so nine levels of them make billions of
  values from a few lines ("alias bomb"); the count is made on the parsed
  graph, each anchored part counted once, so it takes as long as the text is
  long. Recursive aliases and nesting too deep for the parser are refused too.
"""

from __future__ import annotations

import re
from typing import Any

import yaml

from fabkit.errors import RecipeError

#: Most values (scalars, lists, mappings, after expanding aliases) a recipe may hold.
MAX_VALUES = 100_000

_FLOAT_E = re.compile(r"^[-+]?(?:[0-9][0-9_]*(?:\.[0-9_]*)?|\.[0-9_]+)[eE][-+]?[0-9]+$")


class _Loader(yaml.SafeLoader):
    """PyYAML's safe loader, with YAML 1.2's exponent floats."""


_Loader.add_implicit_resolver("tag:yaml.org,2002:float", _FLOAT_E, list("-+.0123456789"))


def load_yaml(text: str, source: str) -> Any:
    """The value of a YAML document (None when empty).

    Raises
    ------
    yaml.YAMLError
        Not valid YAML (the caller says where, from ``problem_mark``).
    RecipeError
        The document expands to too many values, holds a recursive alias or is
        nested too deeply.
    """
    loader = _Loader(text)
    try:
        try:
            node = loader.get_single_node()
        except RecursionError:
            raise RecipeError(source, None, "nested too deeply to be a recipe") from None
        if node is None:
            return None
        count = _expanded_size(node, source)
        if count > MAX_VALUES:
            raise RecipeError(source, None, f"expands to more than {MAX_VALUES:,} values through its aliases (*name); a recipe holds a few dozen")
        return loader.construct_document(node)
    finally:
        loader.dispose()


def _expanded_size(root: yaml.Node, source: str) -> int:
    """How many values the node stands for once its aliases are expanded (stops counting past the limit)."""
    sizes: dict[int, int] = {}
    on_path: set[int] = set()

    def size(node: yaml.Node) -> int:
        key = id(node)
        if key in sizes:
            return sizes[key]
        if key in on_path:
            raise RecipeError(source, None, f"{_where(node)}an alias refers to the list or mapping it is in (a recursive alias)")
        if isinstance(node, yaml.ScalarNode):
            return 1
        on_path.add(key)
        total = 1
        children = node.value if isinstance(node, yaml.SequenceNode) else [part for pair in node.value for part in pair]
        for child in children:
            total += size(child)
            if total > MAX_VALUES:
                break
        on_path.discard(key)
        sizes[key] = total
        return total

    try:
        return size(root)
    except RecursionError:
        raise RecipeError(source, None, "nested too deeply to be a recipe") from None


def _where(node: yaml.Node) -> str:
    mark = getattr(node, "start_mark", None)
    return f"line {mark.line + 1}, column {mark.column + 1}: " if mark is not None else ""
