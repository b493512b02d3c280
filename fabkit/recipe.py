"""Load and validate recipes.

A recipe is a YAML file with one section per stage (see the README's recipe
reference). :func:`load_recipe` reads it with a safe loader that takes
``1e-2`` for a number and refuses alias bombs (:mod:`fabkit.io.yamlload`), applies
``--set key.path=value`` overrides, validates it against the stages' pydantic
sections and checks the face budget, all before anything is built. Every
problem becomes one :class:`~fabkit.errors.RecipeError` line naming the file,
the key path, the value and what was expected.
"""

from __future__ import annotations

import math
import re
from functools import lru_cache
from pathlib import Path
from typing import Any, Literal

import yaml
from pydantic import BaseModel, ConfigDict, Field, ValidationError, create_model

from fabkit.constants import TOL
from fabkit.errors import RecipeError
from fabkit.stages import STAGE_NAMES, TARGETS
from fabkit.io.yamlload import load_yaml

NAME_RE = re.compile(r"^[A-Za-z0-9][A-Za-z0-9._-]*$")
#: Longest recipe name: it becomes prints/NAME/, NAME.3mf and .NAME.fabkit-new/, within every file system's 255.
MAX_NAME = 100
TOP_LEVEL_KEYS = ("name", "make", "face_budget", *STAGE_NAMES)


def _field_name(section: str) -> str:
    return f"{section}_" if section in ("validate",) else section


@lru_cache(maxsize=1)
def recipe_model() -> type[BaseModel]:
    """The pydantic model of a whole recipe, assembled from the stages' sections."""
    from fabkit.stages import STAGES

    fields: dict[str, Any] = {
        "name": (str, Field(description="output folder prints/<name>/; default: the recipe file's stem")),
        "make": (
            list[Literal.__getitem__(tuple(TARGETS))],
            Field(
                default_factory=lambda: ["print"],
                min_length=1,
                description="what to make: print (STL, 3MF and report; every stage), paper (a paper template: "
                "the surface and paper stages) and/or crochet (a crochet pattern: the crochet stage alone); "
                "a single name is a list of one",
            ),
        ),
        "face_budget": (
            int,
            Field(
                TOL.face_budget,
                gt=0,
                description="largest intrinsic mesh allowed, in faces, estimated from area and edge length before meshing",
            ),
        ),
    }
    for spec in STAGES:
        section = spec.module.Section
        if spec.name == "surface":
            fields["surface"] = (section, Field(description="the region to mesh; `kind` is required"))
        else:
            # a field may not be called `validate` (a BaseModel method): store it as validate_
            fields[_field_name(spec.name)] = (
                section,
                Field(default_factory=section, alias=spec.name, description=spec.summary),
            )
    return create_model(
        "Recipe",
        __config__=ConfigDict(extra="forbid", strict=True, frozen=True, populate_by_name=True, allow_inf_nan=False),
        **fields,
    )


class Recipe:
    """A validated recipe: the sections as attributes (``recipe.thicken.thickness_mm``).

    Attributes
    ----------
    name : str
    path : Path or None
        The file it was read from.
    data : pydantic model
        The validated sections, defaults filled in.
    """

    def __init__(self, model: BaseModel, path: Path | None):
        self.model = model
        self.path = path
        self.name = model.name

    def __getattr__(self, item: str) -> Any:
        if item in ("model", "path", "name"):
            raise AttributeError(item)
        return getattr(self.model, _field_name(item))

    @property
    def base_dir(self) -> Path:
        return self.path.parent if self.path is not None else Path.cwd()

    def dump(self) -> dict:
        return self.model.model_dump(mode="json", by_alias=True)


def parse_override(text: str, source: str = "--set") -> tuple[list[str], Any]:
    """``"thicken.thickness_mm=2.0"`` -> (["thicken", "thickness_mm"], 2.0); the value is read as YAML."""
    key, sep, value = text.partition("=")
    key = key.strip()
    if not sep or not key or any(not part for part in key.split(".")):
        raise RecipeError(source, text, "expected KEY.PATH=VALUE, e.g. thicken.thickness_mm=2.0")
    try:
        parsed = load_yaml(value, f"{source} {text}") if value.strip() else None
    except yaml.YAMLError:
        parsed = value
    return key.split("."), parsed


def apply_override(data: dict, path: list[str], value: Any, source: str) -> None:
    node = data
    for i, part in enumerate(path[:-1]):
        child = node.get(part)
        if child is None:
            child = node[part] = {}
        elif not isinstance(child, dict):
            raise RecipeError(source, ".".join(path[: i + 1]), f"is {child!r}, not a section; cannot set {'.'.join(path)}")
        node = child
    node[path[-1]] = value


#: Names pydantic gives the members of a union in an error's location (``support.orient.list[float].0``).
_UNION_TAGS = ("int", "float", "str", "bool", "none")


def _loc_to_key(loc: tuple, data: dict) -> str:
    """Dotted key path from a pydantic error location, without the union tags."""
    parts = [str(p) for p in loc]
    if len(parts) >= 2 and parts[0] == "surface":
        kind = data.get("surface", {}).get("kind") if isinstance(data.get("surface"), dict) else None
        if parts[1] == str(kind):
            parts.pop(1)
    parts = [p for p in parts if "[" not in p and p not in _UNION_TAGS]
    return ".".join(parts)


def _most_telling(errors: list[dict]) -> dict:
    """The error to show: for a value a union refused, the member the value's type was meant for.

    ``orient: [.nan, 0, 0]`` fails both as one of 'auto', 'flat', 'none' and
    as a list of finite floats; the second says what is wrong.
    """

    def rank(err: dict) -> int:
        if err["type"] == "literal_error" and not isinstance(err.get("input"), str):
            return 2
        return 1 if err["type"].endswith("_type") else 0

    return min(errors, key=rank)


def _short(value: Any, limit: int = 60) -> str:
    text = repr(value)
    return text if len(text) <= limit else text[: limit - 3] + "..."


def _error_line(source: str, err: dict, data: dict, model: type[BaseModel]) -> RecipeError:
    key = _loc_to_key(err["loc"], data)
    kind = err["type"]
    if kind == "extra_forbidden":
        allowed = _allowed_keys(model, err["loc"][:-1], data)
        hint = f"; expected one of: {', '.join(allowed)}" if allowed else ""
        return RecipeError(source, key, f"unknown key{hint}")
    if kind == "missing":
        return RecipeError(source, key, "is required")
    msg = err["msg"]
    if msg.startswith("Input should be "):
        msg = "expected " + msg[len("Input should be ") :]
    elif msg.startswith("Value error, "):
        msg = msg[len("Value error, ") :]
    if "input" in err and kind not in ("union_tag_invalid",):
        return RecipeError(source, key, f"{_short(err['input'])}: {msg}")
    return RecipeError(source, key, msg)


def _allowed_keys(model: type[BaseModel], loc: tuple, data: dict) -> list[str]:
    """The keys a section accepts, for 'unknown key' messages."""
    node: Any = model
    for part in loc:
        fields = getattr(node, "model_fields", None)
        if fields is None:
            return []
        if part in fields:
            node = fields[part].annotation
            node = _resolve_section(node, data.get("surface", {}) if part == "surface" else {})
        elif isinstance(part, str):
            # a union tag such as 'disk' in ('surface', 'disk', 'radius')
            continue
        else:
            return []
    fields = getattr(node, "model_fields", None)
    # the recipe's own names: `validate`, not the attribute validate_ that stands for it
    return sorted(f.alias or name for name, f in fields.items()) if fields else []


def _resolve_section(annotation: Any, data: Any) -> Any:
    """Pick the member of a discriminated union that the data's ``kind`` names."""
    from typing import get_args

    if hasattr(annotation, "model_fields"):
        return annotation
    for arg in get_args(annotation):
        resolved = _resolve_section(arg, data)
        if resolved is None or not hasattr(resolved, "model_fields"):
            continue
        kind_field = resolved.model_fields.get("kind")
        if kind_field is None:
            return resolved
        if isinstance(data, dict) and get_args(kind_field.annotation) == (data.get("kind"),):
            return resolved
        if isinstance(data, dict) and kind_field.default == data.get("kind"):
            return resolved
    for arg in get_args(annotation):
        if hasattr(arg, "model_fields"):
            return arg
    return annotation


def load_recipe(path: str | Path | None, overrides: list[str] | tuple[str, ...] = (), data: dict | None = None) -> Recipe:
    """Read, override, validate and budget-check a recipe.

    Parameters
    ----------
    path : path of the YAML file, or None with ``data`` given.
    overrides : ``KEY.PATH=VALUE`` strings, applied in order after reading.
    data : the recipe as a dict (instead of a file).

    Raises
    ------
    RecipeError
        One line: file, key path, value, what was expected.
    """
    source = str(path) if path is not None else "<recipe>"
    if data is None:
        p = Path(path)
        if not p.is_file():
            raise RecipeError(source, None, "no such recipe file" if not p.exists() else "is not a file")
        try:
            text = p.read_text(encoding="utf-8")
        except (OSError, UnicodeDecodeError) as exc:
            raise RecipeError(source, None, f"cannot be read ({exc})") from None
        try:
            data = load_yaml(text, source)
        except yaml.YAMLError as exc:
            mark = getattr(exc, "problem_mark", None)
            where = f"line {mark.line + 1}, column {mark.column + 1}: " if mark is not None else ""
            problem = getattr(exc, "problem", None) or str(exc).splitlines()[0]
            raise RecipeError(source, None, f"{where}not valid YAML ({problem})") from None
        if data is None:
            data = {}
    else:
        data = _deep_copy(data)
    if not isinstance(data, dict):
        raise RecipeError(source, None, f"expected a mapping of sections (name, surface, embed, ...), got {type(data).__name__}")
    for key in data:
        if not isinstance(key, str):
            raise RecipeError(source, _short(key), f"section names are strings; expected one of: {', '.join(TOP_LEVEL_KEYS)}")
    for text in overrides:
        keypath, value = parse_override(text)
        apply_override(data, keypath, value, f"{source} (--set {text})")
    data.setdefault("name", Path(path).stem if path is not None else "recipe")
    if isinstance(data.get("make"), str):
        data["make"] = [data["make"]]
    make = data.get("make")
    if isinstance(make, list) and len(set(map(repr, make))) < len(make):
        raise RecipeError(source, "make", f"{_short(make)}: expected each target once")
    name = data["name"]
    if not isinstance(name, str) or not NAME_RE.match(name) or ".." in name:
        raise RecipeError(
            source, "name", f"{_short(name)}: expected a folder name of letters, digits, '.', '_' or '-' (no '/', no '..')"
        )
    if len(name) > MAX_NAME:
        raise RecipeError(
            source, "name", f"{_short(name)} ({len(name)} characters): expected at most {MAX_NAME}, as it names the print's folder and files"
        )
    if "surface" not in data:
        raise RecipeError(source, "surface", "is required (with at least `kind`, e.g. surface: {kind: disk})")
    surface = data["surface"]
    if not isinstance(surface, dict):
        raise RecipeError(source, "surface", f"{_short(surface)}: expected a section with `kind`")
    if "kind" not in surface:
        raise RecipeError(source, "surface.kind", f"is required; expected one of: {', '.join(surface_kinds())}")
    if surface["kind"] not in surface_kinds():
        raise RecipeError(source, "surface.kind", f"{_short(surface['kind'])}: expected one of: {', '.join(surface_kinds())}")
    model = recipe_model()
    try:
        validated = model.model_validate(data)
    except ValidationError as exc:
        raise _error_line(source, _most_telling(exc.errors()), data, model) from None
    recipe = Recipe(validated, Path(path) if path is not None else None)
    _check_across_sections(recipe, source)
    from fabkit.stages import stages_for

    if "surface" in stages_for(recipe.make):  # a crochet pattern meshes nothing
        _check_budget(recipe, source)
    return recipe


def _check_across_sections(recipe: Recipe, source: str) -> None:
    """Each stage's ``check_recipe(recipe, source)``, where it has one: rules that read other sections.

    A stage's section alone cannot say, for instance, that ``thicken.mode:
    lattice`` needs ``surface.kind: tiling``; the stage's hook raises the
    RecipeError.
    """
    from fabkit.stages import STAGES

    for spec in STAGES:
        hook = getattr(spec.module, "check_recipe", None)
        if hook is not None:
            hook(recipe, source)


def surface_kinds() -> list[str]:
    from fabkit.surfaces import KIND_MODULES

    return list(KIND_MODULES)


def _check_budget(recipe: Recipe, source: str) -> None:
    """Refuse a mesh estimated past ``face_budget`` before anything is meshed (extreme sizes included, without numpy's warnings)."""
    import numpy as np

    from fabkit.surfaces import estimate_faces

    with np.errstate(all="ignore"):
        try:
            estimate = estimate_faces(recipe.surface, base_dir=recipe.base_dir)
        except (OverflowError, ZeroDivisionError):
            estimate = math.inf
        except (ValueError, ArithmeticError) as exc:
            raise RecipeError(source, "surface", f"cannot estimate the mesh size ({exc})") from None
    if estimate != estimate:  # NaN
        raise RecipeError(source, "surface", "cannot estimate the mesh size: the region's size or the edge length is out of range")
    if estimate > recipe.face_budget:
        raise RecipeError(
            source,
            "surface.edge_length",
            f"the mesh would have {count_text(estimate)} faces, over the budget of {recipe.face_budget:,}; "
            "raise surface.edge_length, shrink the region, or raise face_budget",
        )


def count_text(n: int | float) -> str:
    """An estimated count for a message: ``about 1,234,567``, ``about 1.2e+300`` past a billion (an int of any
    size), ``more than 1e+308`` for inf."""
    if n == math.inf:
        return "more than 1e+308"
    if n < 10**9:
        return f"about {int(n):,}"
    digits = str(int(n))
    return f"about {digits[0]}.{digits[1]}e+{len(digits) - 1}"


def _deep_copy(obj: Any) -> Any:
    if isinstance(obj, dict):
        return {k: _deep_copy(v) for k, v in obj.items()}
    if isinstance(obj, list):
        return [_deep_copy(v) for v in obj]
    return obj
