"""The folders a build writes, checked before any stage runs.

A cache or prints folder that is a file, sits under a file, or cannot be
written (read-only, no permission) would otherwise fail at the first write,
after minutes of stages, as an internal error. :func:`require_writable`
names the folder and the reason in one line first (an
:class:`~fabkit.errors.OutputError`, exit 2). A full disk can only show at a
write; :func:`fabkit.artifact.atomic_write_bytes` raises the same error then.
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

from fabkit.errors import OutputError


def require_writable(folder: Path) -> None:
    """Raise OutputError unless ``folder`` is, or can be made, a folder fabkit can write in.

    Nothing is created: the nearest existing folder on the way is probed with a
    temporary file, removed at once.
    """
    folder = Path(folder)
    probe = folder
    while not os.path.lexists(probe):
        if probe.parent == probe:
            break
        probe = probe.parent
    if not probe.is_dir():
        what = "is a file, not a folder" if probe == folder else f"cannot be made: {probe} is a file, not a folder"
        raise OutputError(folder, what)
    try:
        fd, tmp = tempfile.mkstemp(prefix=".fabkit-probe-", dir=probe)
    except OSError as exc:
        raise OutputError(folder if probe == folder else probe, exc) from None
    os.close(fd)
    try:
        os.unlink(tmp)
    except OSError:
        pass
