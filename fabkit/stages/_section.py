"""Base class of recipe sections."""

from __future__ import annotations

from pydantic import BaseModel, ConfigDict


class SectionModel(BaseModel):
    """A recipe section: unknown keys are refused, values are not coerced across types.

    Strict mode keeps ``thickness_mm: "2"`` an error rather than a silent
    conversion; an int is still accepted where a float is expected.
    """

    model_config = ConfigDict(extra="forbid", strict=True, frozen=True)
