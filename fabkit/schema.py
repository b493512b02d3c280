"""Base class of recipe sections."""

from __future__ import annotations

from pydantic import BaseModel, ConfigDict


class SectionModel(BaseModel):
    """A recipe section: unknown keys are refused, values are not coerced across types, every float is finite.

    Strict mode keeps ``thickness_mm: "2"`` an error rather than a silent
    conversion; an int is still accepted where a float is expected. ``.nan``
    and ``.inf`` are refused wherever a float is expected (in lists too), so a
    value that is a number only in name is a recipe error when the recipe
    loads, not a failure in a late stage.
    """

    model_config = ConfigDict(extra="forbid", strict=True, frozen=True, allow_inf_nan=False)
