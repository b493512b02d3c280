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
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any, Literal

import yaml
from pydantic import BaseModel, ConfigDict, Field, ValidationError

from fabkit.constants import TOL
from fabkit.errors import RecipeError
from fabkit.io.yamlload import load_yaml
from fabkit.stages import BY_NAME, STAGE_NAMES
from fabkit.stages import check as check_stage
from fabkit.stages import crochet as crochet_stage
from fabkit.stages import embed as embed_stage
from fabkit.stages import paper as paper_stage
from fabkit.stages import simplify as simplify_stage
from fabkit.stages import support as support_stage
from fabkit.stages import surface as surface_stage
from fabkit.stages import thicken as thicken_stage
from fabkit.stages import validate as validate_stage

NAME_RE = re.compile(r"^[A-Za-z0-9][A-Za-z0-9._-]*$")
#: Longest recipe name: it becomes prints/NAME/, NAME.3mf and .NAME.fabkit-new/, within every file system's 255.
MAX_NAME = 100
TOP_LEVEL_KEYS = ("name", "make", "face_budget", *STAGE_NAMES)


def _section(stage: str) -> Any:
    """The recipe field of a stage's section: its Section, defaults filled in, described by the stage's summary."""
    spec = BY_NAME[stage]
    return Field(default_factory=spec.module.Section, description=spec.summary)


class RecipeModel(BaseModel):
    """The validated recipe: one field per stage's section, in pipeline order (the recipe reference follows it)."""

    model_config = ConfigDict(extra="forbid", strict=True, frozen=True, populate_by_name=True, allow_inf_nan=False)

    name: str = Field(description="output folder prints/<name>/; default (or null): the recipe file's stem")
    make: list[Literal["print", "paper", "crochet"]] = Field(
        default_factory=lambda: ["print"],  # type: ignore[arg-type]  # mypy reads the lambda's list as list[str]
        min_length=1,
        description="what to make: print (STL, 3MF and report; every stage), paper (a paper template: "
        "the surface and paper stages) and/or crochet (a crochet pattern: the crochet stage alone); "
        "a single name is a list of one",
    )
    face_budget: int = Field(
        TOL.face_budget,
        gt=0,
        description="largest intrinsic mesh allowed, in faces, estimated from area and edge length before meshing",
    )
    surface: surface_stage.Section = Field(description="the region to mesh; `kind` is required")  # type: ignore[valid-type]  # a union built at run time
    embed: embed_stage.Section = _section("embed")
    check: check_stage.Section = _section("check")
    thicken: thicken_stage.Section = _section("thicken")
    simplify: simplify_stage.Section = _section("simplify")
    support: support_stage.Section = _section("support")
    # a field may not be called `validate` (a BaseModel method): it is validate_, read as `validate`
    validate_: validate_stage.Section = Field(
        # mypy reads Field(None, ...) as no default, so it takes the Section for one that needs arguments
        default_factory=validate_stage.Section, alias="validate", description=BY_NAME["validate"].summary  # type: ignore[arg-type]
    )
    paper: paper_stage.Section = _section("paper")
    crochet: crochet_stage.Section = _section("crochet")


def recipe_model() -> type[RecipeModel]:
    """The pydantic model of a whole recipe."""
    return RecipeModel


class Recipe:
    """A validated recipe: the sections as typed attributes (``recipe.thicken.thickness_mm``).

    Attributes
    ----------
    name : str
    path : Path or None
        The file it was read from.
    model : RecipeModel
        The validated sections, defaults filled in.
    """

    def __init__(self, model: RecipeModel, path: Path | None):
        self.model = model
        self.path = path
        self.name = model.name

    make = property(lambda self: self.model.make)
    face_budget = property(lambda self: self.model.face_budget)

    @property
    def surface(self) -> Any:  # one kind's Section (a union told apart by `kind`)
        return self.model.surface

    @property
    def embed(self) -> embed_stage.Section:
        return self.model.embed

    @property
    def check(self) -> check_stage.Section:
        return self.model.check

    @property
    def thicken(self) -> thicken_stage.Section:
        return self.model.thicken

    @property
    def simplify(self) -> simplify_stage.Section:
        return self.model.simplify

    @property
    def support(self) -> support_stage.Section:
        return self.model.support

    @property
    def validate(self) -> validate_stage.Section:
        return self.model.validate_

    @property
    def paper(self) -> paper_stage.Section:
        return self.model.paper

    @property
    def crochet(self) -> crochet_stage.Section:
        return self.model.crochet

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
_UNION_TAGS = ("int", "float", "str", "bool", "none", "constrained-float", "constrained-int")


def _loc_to_key(loc: tuple, data: dict) -> str:
    """Dotted key path from a pydantic error location, without the union tags."""
    parts = [str(p) for p in loc]
    if len(parts) >= 2 and parts[0] == "surface":
        kind = data.get("surface", {}).get("kind") if isinstance(data.get("surface"), dict) else None
        if parts[1] == str(kind):
            parts.pop(1)
    parts = [p for p in parts if "[" not in p and p not in _UNION_TAGS]
    return ".".join(parts)


def validation_error(source: str, exc: ValidationError, data: dict, model: type[BaseModel]) -> RecipeError:
    """The one-line RecipeError for pydantic's refusal of ``data`` as ``model``: the most telling error, its key path, value and expectation."""
    return _error_line(source, _most_telling(exc.errors()), data, model)


def _most_telling(errors: Sequence[Mapping[str, Any]]) -> Mapping[str, Any]:
    """The error to show: for a value a union refused, the member the value's type was meant for.

    ``orient: [.nan, 0, 0]`` fails both as one of 'auto', 'flat', 'none' and
    as a list of finite floats; the second says what is wrong.
    """

    def rank(err: Mapping[str, Any]) -> int:
        if err["type"] == "literal_error" and not isinstance(err.get("input"), str):
            return 2
        return 1 if err["type"].endswith("_type") else 0

    return min(errors, key=rank)


def _short(value: Any, limit: int = 60) -> str:
    text = repr(value)
    return text if len(text) <= limit else text[: limit - 3] + "..."


def _error_line(source: str, err: Mapping[str, Any], data: dict, model: type[BaseModel]) -> RecipeError:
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
        p = Path(path)  # type: ignore[arg-type]  # path is None only with data given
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
    if data.get("name") is None:  # left out, or null (`name:` with nothing after it): the file's stem
        data["name"] = Path(path).stem if path is not None else "recipe"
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
    model = RecipeModel
    try:
        validated = model.model_validate(data)
    except ValidationError as exc:
        raise validation_error(source, exc, data, model) from None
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
