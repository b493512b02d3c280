"""Progress reporting handed to stages.

Stages call ``progress.update("iter 120  rms 3.1e-03", fraction=0.4)``. On a
terminal the runner shows it as a live status line; in logs (stdout not a
terminal, or ``--quiet``) nothing is shown.
"""

from __future__ import annotations

import time
from typing import Any


class Progress:
    """Receives a stage's status; the base class drops it (quiet builds, tests)."""

    def update(self, text: str, fraction: float | None = None) -> None:  # noqa: D401
        """Report the figure that matters now; ``fraction`` in [0, 1] when known."""


class NullProgress(Progress):
    pass


class LiveProgress(Progress):
    """A rich status line: stage name, elapsed time, the stage's latest text."""

    def __init__(self, console, label: str, min_interval_s: float = 0.1):
        self.console = console
        self.label = label
        self.min_interval_s = min_interval_s
        self._last = 0.0
        self._start = time.monotonic()
        self._status: Any = None  # the console's status while inside the with block

    def __enter__(self) -> "LiveProgress":
        self._status = self.console.status(f"[bold]{self.label}[/]")
        self._status.__enter__()
        return self

    def __exit__(self, *exc) -> None:
        if self._status is not None:
            self._status.__exit__(*exc)

    def update(self, text: str, fraction: float | None = None) -> None:
        now = time.monotonic()
        if now - self._last < self.min_interval_s or self._status is None:
            return
        self._last = now
        pct = f" {100 * fraction:3.0f}%" if fraction is not None else ""
        self._status.update(f"[bold]{self.label}[/]{pct}  {now - self._start:6.1f} s  {text}")
