"""The recipe reference, made from the stages' pydantic sections.

``python -m fabkit.docs`` prints the Markdown that README.md carries between
the ``<!-- recipe-reference:begin/end -->`` markers, ``python -m fabkit.docs
--write`` puts it there; a test keeps the two in step.
"""

from __future__ import annotations

import json
import typing
from typing import Any, TypeGuard, get_args, get_origin

from pydantic import BaseModel
from pydantic_core import PydanticUndefined

BEGIN = "<!-- recipe-reference:begin -->"
END = "<!-- recipe-reference:end -->"


def _type_name(annotation: Any) -> str:
    origin = get_origin(annotation)
    if origin is typing.Literal:
        return " \\| ".join(f"`{a}`" for a in get_args(annotation))
    if origin in (typing.Union, getattr(__import__("types"), "UnionType", None)):
        return " or ".join(_type_name(a) for a in get_args(annotation) if a is not type(None)) + (
            " or null" if type(None) in get_args(annotation) else ""
        )
    if origin in (list, tuple):
        args = get_args(annotation)
        return f"list of {_type_name(args[0])}" if args else "list"
    if origin is typing.Annotated:
        return _type_name(get_args(annotation)[0])
    if _is_model(annotation):
        return "section"
    return getattr(annotation, "__name__", str(annotation))


def _default(field) -> str:
    if field.default is PydanticUndefined and field.default_factory is None:
        return "required"
    value = field.default_factory() if field.default_factory is not None else field.default
    if isinstance(value, BaseModel):
        return "(section)"
    return f"`{json.dumps(value)}`"


def _is_model(annotation) -> TypeGuard[type[BaseModel]]:
    """Whether ``annotation`` is a pydantic model class (``list[float]`` passes ``isinstance(_, type)`` on Python 3.10)."""
    return isinstance(annotation, type) and get_origin(annotation) is None and issubclass(annotation, BaseModel)


def _rows(model: type[BaseModel], prefix: str) -> list[str]:
    rows = []
    for name, field in model.model_fields.items():
        ann = field.annotation
        sub = ann if _is_model(ann) else None
        if sub is None:
            for arg in get_args(ann):
                if _is_model(arg):
                    sub = arg
        desc = (field.description or "").replace("|", "\\|").replace("\n", " ")
        if sub is not None and get_origin(ann) is None:
            rows.append(f"| `{prefix}{name}` | section | | {desc} |")
            rows += _rows(sub, f"{prefix}{name}.")
        else:
            rows.append(f"| `{prefix}{name}` | {_type_name(ann)} | {_default(field)} | {desc} |")
            if sub is not None:
                rows += _rows(sub, f"{prefix}{name}.")
    return rows


def reference() -> str:
    """The whole recipe reference as Markdown."""
    from fabkit.recipe import recipe_model
    from fabkit.stages import STAGES
    from fabkit.surfaces import section_types

    out = [BEGIN, ""]
    top = recipe_model()
    out += ["### Top level", "", "| key | type | default | meaning |", "|---|---|---|---|"]
    for name in ("name", "make", "face_budget"):
        f = top.model_fields[name]
        default = "file stem" if name == "name" else _default(f)
        out.append(f"| `{name}` | {_type_name(f.annotation)} | {default} | {f.description or ''} |")
    out.append("")
    out += ["### `surface`: one of these kinds", ""]
    for section in section_types():
        kind = get_args(section.model_fields["kind"].annotation)[0]
        doc = (section.__doc__ or "").strip().splitlines()[0] if section.__doc__ else ""
        out += [f"#### `kind: {kind}`", "", doc, "", "| key | type | default | meaning |", "|---|---|---|---|"]
        out += [r for r in _rows(section, "surface.") if not r.startswith("| `surface.kind`")]
        out.append("")
    for spec in STAGES:
        if spec.name == "surface":
            continue
        out += [f"### `{spec.name}`: {spec.summary}", "", "| key | type | default | meaning |", "|---|---|---|---|"]
        out += _rows(spec.module.Section, f"{spec.name}.")
        out.append("")
    out.append(END)
    return "\n".join(out)


def update_readme(path: str = "README.md") -> bool:
    """Replace the reference between the markers in ``path``; returns whether it changed."""
    from pathlib import Path

    text = Path(path).read_text(encoding="utf-8")
    start, end = text.index(BEGIN), text.index(END) + len(END)
    new = text[:start] + reference() + text[end:]
    if new != text:
        Path(path).write_text(new, encoding="utf-8")
    return new != text


def readme_reference(path: str = "README.md") -> str:
    """The reference as README.md carries it now."""
    from pathlib import Path

    text = Path(path).read_text(encoding="utf-8")
    return text[text.index(BEGIN) : text.index(END) + len(END)]


if __name__ == "__main__":
    import sys

    if sys.argv[1:2] == ["--write"]:
        target = sys.argv[2] if len(sys.argv) > 2 else "README.md"
        print(f"{target}: {'updated' if update_readme(target) else 'already up to date'}")
    else:
        print(reference())
