"""fabkit's exceptions.

``FabkitError`` is the base. A ``RecipeError`` means the recipe or the command
line is wrong (exit 2); a ``StageFailed`` means a stage ran and said no (the
surface self-intersects, the mesh input is broken: exit 1); an ``InputError``
is a file given on the command line that cannot be used, an ``OutputError`` a
folder fabkit must write that it cannot (read-only, full, a file in the way:
exit 2, the environment's problem, not fabkit's); ``CacheCorrupt`` is caught by
the runner, which rebuilds the stage.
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
        where = f"{_one_line(source)}: {_one_line(key)}" if key else _one_line(source)
        super().__init__(f"{where}: {_one_line(message)}")


def _one_line(text: str) -> str:
    """``text`` with line breaks and other control characters escaped, so an error stays one line."""
    return "".join(c if c.isprintable() or c == " " else repr(c)[1:-1] for c in str(text))


class InputError(FabkitError):
    """A file given on the command line cannot be used (not a mesh, unreadable)."""

    exit_code = 2


class OutputError(FabkitError):
    """A file or folder fabkit writes cannot be written: one line naming the path and the reason (exit 2).

    ``reason`` is the OSError (its ``strerror`` is shown: "Read-only file
    system", "No space left on device", ...) or a sentence.
    """

    exit_code = 2

    def __init__(self, path, reason):
        self.path = str(path)
        if isinstance(reason, OSError):
            reason = reason.strerror or str(reason) or type(reason).__name__
        self.reason = str(reason)
        super().__init__(f"{_one_line(self.path)}: cannot write ({_one_line(self.reason)})")


class StageFailed(FabkitError):
    """A stage ran and refused its input; ``hint`` names the recipe key that helps."""

    exit_code = 1

    def __init__(self, message: str, hint: str | None = None):
        self.message = message
        self.hint = hint
        super().__init__(message if not hint else f"{message}\n  hint: {hint}")


class CacheCorrupt(FabkitError):
    """A cache entry is unreadable or fails its digest."""
