"""fabkit's exceptions.

``FabkitError`` is the base. A ``RecipeError`` means the recipe or the command
line is wrong (exit 2); a ``StageFailed`` means a stage ran and said no (the
surface self-intersects, the mesh input is broken: exit 1); ``CacheCorrupt``
is caught by the runner, which rebuilds the stage.
"""

from __future__ import annotations


class FabkitError(Exception):
    """Base of fabkit's own errors."""

    exit_code = 1


class RecipeError(FabkitError):
    """The recipe or an override is invalid: one line naming file, key, value and expectation."""

    exit_code = 2

    def __init__(self, source: str, key: str | None, message: str):
        self.source = source
        self.key = key
        self.message = message
        where = f"{source}: {key}" if key else source
        super().__init__(f"{where}: {message}")


class InputError(FabkitError):
    """A file given on the command line cannot be used (not a mesh, unreadable)."""

    exit_code = 2


class StageFailed(FabkitError):
    """A stage ran and refused its input; ``hint`` names the recipe key that helps."""

    exit_code = 1

    def __init__(self, message: str, hint: str | None = None):
        self.message = message
        self.hint = hint
        super().__init__(message if not hint else f"{message}\n  hint: {hint}")


class CacheCorrupt(FabkitError):
    """A cache entry is unreadable or fails its digest."""
