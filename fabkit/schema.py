"""Base class of recipe sections, and the options of an implementation derived from one."""

from __future__ import annotations

import dataclasses
from typing import Any, Mapping, TypeVar

from pydantic import BaseModel, ConfigDict

T = TypeVar("T")


class SectionModel(BaseModel):
    """A recipe section: unknown keys are refused, values are not coerced across types, every float is finite.

    Strict mode keeps ``thickness_mm: "2"`` an error rather than a silent
    conversion; an int is still accepted where a float is expected. ``.nan``
    and ``.inf`` are refused wherever a float is expected (in lists too), so a
    value that is a number only in name is a recipe error when the recipe
    loads, not a failure in a late stage.
    """

    model_config = ConfigDict(extra="forbid", strict=True, frozen=True, allow_inf_nan=False)


def shared_fields(section: type[BaseModel] | Mapping[str, Any], options: type) -> set[str]:
    """The names a Section (its class or its values) and an options dataclass have in common: what :func:`derive` copies."""
    names = section.model_fields if isinstance(section, type) else section
    return set(names) & {f.name for f in dataclasses.fields(options)}


def derive(options: type[T], section: BaseModel | Mapping[str, Any], /, **given: Any) -> T:
    """The options dataclass of an implementation, filled from a recipe section by field name.

    Every field of ``options`` takes the value of the section's key of the
    same name (``section`` a Section, or its params dict), or of ``given``,
    which wins; a field neither names keeps its default. So a key that the
    Section and the implementation both call ``tip_mm`` goes through without
    being written out again; ``given`` holds only what is renamed or
    computed. :func:`shared_fields` tells which names pass.
    """
    # a Section's values as they are (nested sections stay models)
    values = {k: getattr(section, k) for k in type(section).model_fields} if isinstance(section, BaseModel) else section
    unknown = set(given) - {f.name for f in dataclasses.fields(options)}  # type: ignore[arg-type]
    if unknown:
        raise TypeError(f"{options.__name__} has no field {', '.join(sorted(unknown))}")
    kwargs = {name: values[name] for name in shared_fields(dict(values), options)}
    kwargs.update(given)
    return options(**kwargs)
