"""Ctrl-C held back while a compiled library loads.

An import of an extension module (VTK, loaded by pyvista for the pictures)
that a KeyboardInterrupt cuts short does not stop: the module's
initialisation turns it into an ImportError, which looks like a missing
library, or the process crashes. :func:`held_interrupt` keeps the signal
until the block ends and then raises the interrupt, so the build stops
cleanly right after.
"""

from __future__ import annotations

import signal
import threading
from contextlib import contextmanager
from typing import Iterator


@contextmanager
def held_interrupt() -> Iterator[None]:
    """Run the block with SIGINT held; raise KeyboardInterrupt after it if one came.

    Outside the main thread (where signals cannot be handled) the block runs as it is.
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    came: list[int] = []

    def hold(signum, frame) -> None:
        came.append(signum)

    before = signal.signal(signal.SIGINT, hold)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, before)
    if came:
        raise KeyboardInterrupt
